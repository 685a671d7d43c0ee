"""numba kernels of the connectivity-aware cell map (paper 3.1, eq. 2-3; issue 11).

A chunk of ``c x c`` unit cells is split into its free *4-connected components*; each component is a
vertex of the coarse graph. 4-connectivity is the reachability of 8-connected moves without corner
cutting (a diagonal step needs both orthogonal cells free, so it can be replaced by two straight steps),
so two cells are connected on the unit grid exactly when a chain of components joined by *crossings*
(pairs of free, 4-adjacent cells on either side of a chunk border) connects their components.

A *portal* is a maximal run of crossings along one chunk border between the same two components; it is
the shared boundary segment the coarse graph may cross, so the graph never claims a crossing the map
does not have (the leaf graph of ``_kernels`` joins any two gray cells that touch).

Kernels take arrays and scalars only; ``mnhs_ompl.cells.components`` validates and owns the arrays.
Cells are flat indices ``iy * nx + ix``; ``label[i]`` is the component of cell i, -1 when blocked.
"""
from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.cpython.unsafe.numbers import trailing_zeros
from numba.extending import intrinsic

_ZERO = np.uint64(0)
_ONE = np.uint64(1)
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)
#: the widest chunk ``label_bits`` labels (a chunk row is one 64-bit word); wider ones go to ``label_bands``
WORD_CHUNK = 64


@intrinsic
def _popcount(typingctx, x):
    """Set bits of a uint64 (LLVM's ctpop: one instruction on x86-64)."""
    sig = types.uint64(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])
    return sig, codegen


@njit(cache=True)
def label_bits(words, wy0, nx, ny, c, label, b0, b1, ncomp, size, sx, sy, chunk_of, area, mrow, rs, re, par, lid,
               acc, rowst):
    """``label_bands`` for chunks of at most ``WORD_CHUNK`` columns, from bit masks: the same labels,
    numbering and statistics.

    ``words[y - wy0, j]`` bit i is 1 when cell (64 j + i, y) is free (``free_words``; one spare zero word
    a row). A chunk row is one 64-bit mask; its runs are found with trailing-zero counts, not cell by
    cell, and a run's joins with the runs above are the runs of the two masks' overlap (the k-th run of
    a row is the one whose start is the k-th set bit of ``m & ~(m << 1)``: a popcount). Chunks are
    labelled one at a time (union-find over the chunk's runs, the root a set's least run, which comes
    first in row-major order). A component's sums (cells, 2x + 1, 2y + 1 in chunk coordinates: 13 + 19
    + 19 bits for c <= 64) are packed in one integer, one add a run. Fully free and fully blocked chunks
    are written without runs. Workspace: ``mrow`` c masks, ``rs``/``re``/``par``/``lid``/``acc``
    c * ceil(c / 2) + 2 entries (a chunk's runs and a spare), ``rowst`` c + 1. Same contract as ``label_bands`` otherwise (bands
    ``b0 .. b1 - 1``; returns (next band, ncomp); stops early when the per-component arrays are short).
    """
    mx = (nx + c - 1) // c
    cap = size.shape[0]
    bound = band_runs(nx, c)
    for bi in range(b0, b1):
        if ncomp + bound > cap:
            return bi, ncomp
        y0, h = _band_rows(bi, c, ny)
        for kx in range(mx):
            ck = bi * mx + kx
            x0 = kx * c
            w = min(x0 + c, nx) - x0
            full = _ALL if w == 64 else (_ONE << np.uint64(w)) - _ONE
            j = x0 >> 6
            o = np.uint64(x0 & 63)
            nfull = 0
            nempty = 0
            for r in range(h):
                wr = words[y0 + r - wy0]
                v = wr[j] >> o
                if o != _ZERO:
                    v |= wr[j + 1] << (np.uint64(64) - o)
                v &= full
                mrow[r] = v
                nfull += v == full
                nempty += v == _ZERO
            ar = w * h
            if nempty == h:
                for r in range(h):
                    base = (y0 + r) * nx + x0
                    _fill(label, base, base + w, -1)
                continue
            if nfull == h:
                k = ncomp
                ncomp += 1
                size[k] = ar
                sx[k] = x0 * ar + 0.5 * (h * w * w)
                sy[k] = y0 * ar + 0.5 * (w * h * h)
                chunk_of[k] = ck
                area[k] = ar
                for r in range(h):
                    base = (y0 + r) * nx + x0
                    _fill(label, base, base + w, k)
                continue
            nr = 0
            for r in range(h):
                rowst[r] = nr
                m = mrow[r]
                st = m & ~(m << _ONE)
                en = m & ~(m >> _ONE)
                r0 = nr - 1
                while st != _ZERO:
                    rs[nr] = trailing_zeros(st)
                    re[nr] = trailing_zeros(en) + 1
                    par[nr] = nr
                    nr += 1
                    st &= st - _ONE
                    en &= en - _ONE
                if r == 0:
                    continue
                mp = mrow[r - 1]
                ov = m & mp
                ovs = ov & ~(ov << _ONE)  # one bit per (run, run above) pair that overlap
                stc = m & ~(m << _ONE)
                stp = mp & ~(mp << _ONE)
                p0 = rowst[r - 1] - 1
                tcur = -1
                troot = -1
                while ovs != _ZERO:
                    x = trailing_zeros(ovs)
                    upto = ((_ONE << np.uint64(x)) << _ONE) - _ONE
                    t = r0 + np.int64(_popcount(stc & upto))
                    a = _root(par, p0 + np.int64(_popcount(stp & upto)))
                    if t != tcur:  # the run's first overlap: a run above has a smaller index than t
                        tcur = t
                        par[t] = a
                        troot = a
                    elif a < troot:
                        par[troot] = a
                        troot = a
                    elif troot < a:
                        par[a] = troot
                    ovs &= ovs - _ONE
            rowst[h] = nr
            # numbering: par[t] <= t, so a run's parent is numbered before it
            nl = 0
            for t in range(nr):
                p = par[t]
                isnew = p == t
                k = lid[p]
                k = ncomp + nl if isnew else k
                lid[t] = k
                nl += isnew
            _fill(acc, 0, nl, 0)
            for r in range(h):
                y2 = 2 * r + 1
                base = (y0 + r) * nx + x0
                t0 = rowst[r]
                t1 = rowst[r + 1]
                for t in range(t0, t1):
                    a = np.int64(rs[t])
                    b = np.int64(re[t])
                    n = b - a
                    acc[lid[t] - ncomp] += n + ((n * (a + b)) << 13) + ((n * y2) << 32)
                if 8 * (t1 - t0) > w:  # many short runs: one branch-free pass over the cells
                    m = mrow[r]
                    st = m & ~(m << _ONE)
                    rk = t0 - 1
                    for x in range(w):
                        f = (m >> np.uint64(x)) & _ONE
                        rk += np.int64((st >> np.uint64(x)) & _ONE)
                        v = lid[np.uint64(max(rk, 0))]
                        label[np.uint64(base + x)] = v if f != _ZERO else -1
                else:
                    prev = base
                    for t in range(t0, t1):
                        a = base + rs[t]
                        b = base + re[t]
                        _fill(label, prev, a, -1)
                        _fill(label, a, b, lid[t])
                        prev = b
                    _fill(label, prev, base + w, -1)
            for q in range(nl):  # unsigned indices, as in _fill
                v = acc[np.uint64(q)]
                n = v & 0x1FFF
                k = np.uint64(ncomp + q)
                size[k] = n
                sx[k] = x0 * n + 0.5 * ((v >> 13) & 0x7FFFF)
                sy[k] = y0 * n + 0.5 * (v >> 32)
                chunk_of[k] = ck
                area[k] = ar
            ncomp += nl
    return b1, ncomp


@njit(inline="always")
def _fill(a, lo, hi, v):
    """a[lo:hi] = v. Unsigned indices: numba's wrap-around of a negative signed index made LLVM write
    such a loop with AVX-512 scatters (~5 x slower than its vector stores)."""
    for i in range(np.uint64(lo), np.uint64(hi)):
        a[i] = v


@njit(cache=True)
def label_bands(blocked, sat, c, label, rx0, rx1, rpar, rid, rstart, b0, b1, ncomp, size, sx, sy, chunk_of, area):
    """Label the free 4-connected components of the chunks of bands ``b0 .. b1 - 1`` (a band is a row
    of chunks: grid rows ``b * c .. b * c + c - 1``).

    Run-based, one sequential pass over the band's rows (a flood fill per chunk jumped across rows
    and divided per cell: 15-45 ns a cell, against a few here): each row of a chunk is cut into runs
    of free cells, a run is joined (union-find, the root the run first in row-major order) to the runs
    of the row above in the same chunk it overlaps (4-connectivity), then each chunk's runs are
    numbered and written into ``label``. A chunk the summed-area table ``sat`` shows fully free has one
    run a row, a fully blocked one none, without a scan. Resumable band by band, ``stop()`` asked
    between slices of bands (issue 15).

    Components are numbered chunk by chunk (row-major chunk index) from ``ncomp``, inside a chunk in
    the row-major order of their first cell, so the components of one chunk have consecutive ids.
    Per component: ``size`` cell count, ``sx``/``sy`` sums of cell-centre coordinates (half-integers:
    exact in any order), ``chunk_of`` chunk index, ``area`` chunk area (unit cells). Workspace: ``rx0``,
    ``rx1``, ``rpar``, ``rid`` one entry per run of a band (``band_runs``), ``rstart`` c * mx + 1.
    Stops before a band when the per-component arrays have fewer entries left than the band can have
    runs (the caller grows them and calls again). Returns (next band, ncomp).
    """
    ny, nx = blocked.shape
    mx = (nx + c - 1) // c
    cap = size.shape[0]
    bound = band_runs(nx, c)
    whole = np.empty(mx, np.int8)  # per chunk of the band: 1 fully free, 2 fully blocked, 0 mixed
    for bi in range(b0, b1):
        if ncomp + bound > cap:
            return bi, ncomp
        y0, h = _band_rows(bi, c, ny)
        for kx in range(mx):
            x0 = kx * c
            x1 = min(x0 + c, nx)
            nb = sat[y0 + h, x1] - sat[y0, x1] - sat[y0 + h, x0] + sat[y0, x0]
            whole[kx] = 1 if nb == 0 else (2 if nb == (x1 - x0) * h else 0)
        nr = 0
        for r in range(h):
            row = blocked[y0 + r]
            for kx in range(mx):
                rstart[r * mx + kx] = nr
                x = kx * c
                xe = min(x + c, nx)
                if whole[kx] == 2:
                    continue
                if whole[kx] == 1:  # one run, under the one of the row above
                    rx0[nr] = x
                    rx1[nr] = xe
                    rpar[nr] = rstart[(r - 1) * mx + kx] if r > 0 else nr
                    nr += 1
                    continue
                # the runs of this row of the chunk, branch-free (clutter's runs are short: a branch per
                # cell mispredicts at random); rx0/rx1 have a spare entry for the write past the last
                r0 = nr
                ne = nr
                prev = 1
                for x in range(x, xe):
                    cur = 1 if row[x] else 0
                    rx0[nr] = x
                    nr += prev & (1 - cur)
                    rx1[ne] = x
                    ne += cur & (1 - prev)
                    prev = cur
                if prev == 0:
                    rx1[ne] = xe
                q = rstart[(r - 1) * mx + kx] if r > 0 else 0  # the runs of the row above, this chunk
                qe = rstart[(r - 1) * mx + kx + 1] if r > 0 else 0
                for t in range(r0, nr):
                    s = rx0[t]
                    e = rx1[t]
                    while q < qe and rx1[q] <= s:  # runs above ending before this one: done with them
                        q += 1
                    u = q
                    # overlaps: one component. The first one's root is the run's (every run above has
                    # a smaller index); a later one's set is joined to it
                    b = _root(rpar, u) if u < qe and rx0[u] < e else t
                    rpar[t] = b
                    u += 1
                    while u < qe and rx0[u] < e:
                        a = _root(rpar, u)
                        if a < b:
                            rpar[b] = a
                            b = a
                        elif b < a:
                            rpar[a] = b
                        u += 1
        rstart[h * mx] = nr
        for i in range(y0 * nx, (y0 + h) * nx):
            label[i] = -1
        for kx in range(mx):
            ck = bi * mx + kx
            cx0 = kx * c
            ar = (min(cx0 + c, nx) - cx0) * h
            for r in range(h):
                y = y0 + r
                base = y * nx
                for q in range(rstart[r * mx + kx], rstart[r * mx + kx + 1]):
                    root = _root(rpar, q)
                    if root == q:  # the component's first run (the least index of its set)
                        rid[q] = ncomp
                        size[ncomp] = 0
                        sx[ncomp] = 0.0
                        sy[ncomp] = 0.0
                        chunk_of[ncomp] = ck
                        area[ncomp] = ar
                        ncomp += 1
                    k = rid[root]
                    a = rx0[q]
                    b = rx1[q]
                    n = b - a
                    size[k] += n
                    sx[k] += 0.5 * (n * (a + b))
                    sy[k] += n * (y + 0.5)
                    for i in range(base + a, base + b):
                        label[i] = k
    return b1, ncomp


@njit(cache=True)
def _band_rows(bi, c, ny):
    """First grid row and row count of band ``bi`` (the last band may be cut by the grid's side)."""
    y0 = bi * c
    return y0, min(y0 + c, ny) - y0


@njit(cache=True)
def band_runs(nx, c):
    """Entries for the runs of free cells of one band: at most a run per two cells of a row and one
    more per chunk of it, c rows; and a spare."""
    mx = (nx + c - 1) // c
    return c * ((nx + 1) // 2 + mx) + 1


@njit(cache=True)
def _root(par, i):
    while par[i] != i:  # path halving
        par[i] = par[par[i]]
        i = par[i]
    return i


@njit(cache=True)
def border_portals(label, nx, ny, c, out, k, l0, l1):
    """Portals across chunk border lines ``l0 .. l1 - 1``: rows (a, b, x0, y0, x1, y1) of ``out`` from
    row ``k``; returns the new row count.

    Lines 0 .. (nx - 1) // c - 1 are the vertical borders (x = c, 2c, ...), the next (ny - 1) // c the
    horizontal ones (y = c, 2c, ...): resumable line by line like ``label_bands``.
    (x0, y0)-(x1, y1) is the shared boundary segment in grid units (a vertical border at x = x0 = x1,
    a horizontal one at y = y0 = y1). ``out`` needs one row per border cell pair.
    """
    nvert = (nx - 1) // c
    for line in range(l0, l1):
        # one call site with run-time values: literal arguments would compile _border_line once per literal
        vertical = line < nvert
        if vertical:  # vertical border between columns at - 1 and at
            at = (line + 1) * c
            first, stride, across, count = at - 1, nx, 1, ny
        else:  # horizontal border between rows at - 1 and at
            at = (line - nvert + 1) * c
            first, stride, across, count = (at - 1) * nx, 1, nx, nx
        k = _border_line(label, first, stride, across, count, at, vertical, out, k)
    return k


@njit(cache=True)
def _border_line(label, first, stride, across, count, at, vertical, out, k):
    """The portals of one border line: cell pairs (first + i * stride, + across) for i < count, the
    border at x = ``at`` (vertical) or y = ``at``; rows from ``k`` of ``out``, returns the new count."""
    pa = -1
    pb = -1
    start = 0
    for i in range(count + 1):
        a = -1
        b = -1
        if i < count:
            j = first + i * stride
            a = label[j]
            b = label[j + across]
            if a < 0 or b < 0:
                a = -1
                b = -1
        if a != pa or b != pb:
            if pa >= 0:
                out[k, 0], out[k, 1] = pa, pb
                if vertical:  # segment (x0, y0)-(x1, y1) on the border
                    out[k, 2], out[k, 3], out[k, 4], out[k, 5] = at, start, at, i
                else:
                    out[k, 2], out[k, 3], out[k, 4], out[k, 5] = start, at, i, at
                k += 1
            pa = a
            pb = b
            start = i
    return k


@njit(cache=True)
def merge_portals(portals, npor, gap, back, out):
    """Crossings: the portals joining the same two components along one border line, at most ``gap``
    cells apart, merged into one row (a, b, x0, y0, x1, y1) spanning them (the rows of ``out``); returns
    the row count. A portal is merged into one of the last ``back`` rows (the portals of one line come in
    order along it, other pairs' short runs in between)."""
    k = 0
    for p in range(npor):
        a = portals[p, 0]
        b = portals[p, 1]
        vertical = portals[p, 2] == portals[p, 4]
        done = False
        for q in range(k - 1, max(k - back, 0) - 1, -1):
            if out[q, 0] != a or out[q, 1] != b:
                continue
            if vertical and out[q, 2] == out[q, 4] and out[q, 2] == portals[p, 2] and \
                    portals[p, 3] - out[q, 5] <= gap:
                out[q, 5] = portals[p, 5]
                done = True
            elif not vertical and out[q, 3] == out[q, 5] and out[q, 3] == portals[p, 3] and \
                    out[q, 2] != out[q, 4] and portals[p, 2] - out[q, 4] <= gap:
                out[q, 4] = portals[p, 4]
                done = True
            break
        if not done:
            for j in range(6):
                out[k, j] = portals[p, j]
            k += 1
    return k


@njit(cache=True)
def build_csr(ncomp, portals, npor, indptr, nbr, pid):
    """Adjacency of the component graph in CSR form: each portal gives an edge both ways.

    ``indptr`` (ncomp + 1), ``nbr`` and ``pid`` (2 * npor: neighbour component and portal row).
    """
    for k in range(ncomp + 1):
        indptr[k] = 0
    for p in range(npor):
        indptr[portals[p, 0] + 1] += 1
        indptr[portals[p, 1] + 1] += 1
    for k in range(ncomp):
        indptr[k + 1] += indptr[k]
    fill = indptr[:ncomp].copy()
    for p in range(npor):
        a = portals[p, 0]
        b = portals[p, 1]
        nbr[fill[a]] = b
        pid[fill[a]] = p
        fill[a] += 1
        nbr[fill[b]] = a
        pid[fill[b]] = p
        fill[b] += 1
