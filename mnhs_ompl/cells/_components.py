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
from numba import njit


@njit(cache=True)
def label_chunks(blocked, sat, c, label, stack, k0, k1, ncomp, size, sx, sy, chunk_of, area):
    """Label the free 4-connected components of chunks ``k0 .. k1 - 1`` (row-major chunk index).

    Resumable: the map is labelled in slices of chunks, ``stop()`` asked between them (issue 15).
    Components are numbered chunk by chunk from ``ncomp`` (cells row-major inside a chunk), so the
    components of one chunk have consecutive ids. A chunk the summed-area table ``sat`` shows fully free
    is one component without a flood fill; a fully blocked one has none. ``stack`` needs c * c entries.
    Per component: ``size`` cell count, ``sx``/``sy`` sums of cell-centre coordinates, ``chunk_of``
    chunk index, ``area`` chunk area (unit cells). Stops before a chunk when fewer than c * c entries of
    those arrays are left (the caller grows them and calls again). Returns (next chunk, ncomp).
    """
    ny, nx = blocked.shape
    mx = (nx + c - 1) // c
    cap = size.shape[0]
    for ck in range(k0, k1):
        if ncomp + c * c > cap:
            return ck, ncomp
        cy0 = (ck // mx) * c
        cx0 = (ck % mx) * c
        cy1 = min(cy0 + c, ny)
        cx1 = min(cx0 + c, nx)
        nb = sat[cy1, cx1] - sat[cy0, cx1] - sat[cy1, cx0] + sat[cy0, cx0]
        ar = (cx1 - cx0) * (cy1 - cy0)
        if nb == ar:
            for y in range(cy0, cy1):
                label[y * nx + cx0:y * nx + cx1] = -1
            continue
        if nb == 0:
            for y in range(cy0, cy1):
                label[y * nx + cx0:y * nx + cx1] = ncomp
            size[ncomp] = ar
            sx[ncomp] = ar * 0.5 * (cx0 + cx1)
            sy[ncomp] = ar * 0.5 * (cy0 + cy1)
            chunk_of[ncomp] = ck
            area[ncomp] = ar
            ncomp += 1
            continue
        for y in range(cy0, cy1):
            for x in range(cx0, cx1):
                label[y * nx + x] = -1 if blocked[y, x] else -2  # -2: free, not yet labelled
        for y in range(cy0, cy1):
            for x in range(cx0, cx1):
                i = y * nx + x
                if label[i] != -2:
                    continue
                label[i] = ncomp
                top = 0
                stack[top] = i
                top += 1
                cnt = 0
                ax = 0.0
                ay = 0.0
                while top > 0:
                    top -= 1
                    j = stack[top]
                    jy = j // nx
                    jx = j - jy * nx
                    cnt += 1
                    ax += jx + 0.5
                    ay += jy + 0.5
                    if jx > cx0 and label[j - 1] == -2:
                        label[j - 1] = ncomp
                        stack[top] = j - 1
                        top += 1
                    if jx + 1 < cx1 and label[j + 1] == -2:
                        label[j + 1] = ncomp
                        stack[top] = j + 1
                        top += 1
                    if jy > cy0 and label[j - nx] == -2:
                        label[j - nx] = ncomp
                        stack[top] = j - nx
                        top += 1
                    if jy + 1 < cy1 and label[j + nx] == -2:
                        label[j + nx] = ncomp
                        stack[top] = j + nx
                        top += 1
                size[ncomp] = cnt
                sx[ncomp] = ax
                sy[ncomp] = ay
                chunk_of[ncomp] = ck
                area[ncomp] = ar
                ncomp += 1
    return k1, ncomp


@njit(cache=True)
def border_portals(label, nx, ny, c, out, k, l0, l1):
    """Portals across chunk border lines ``l0 .. l1 - 1``: rows (a, b, x0, y0, x1, y1) of ``out`` from
    row ``k``; returns the new row count.

    Lines 0 .. (nx - 1) // c - 1 are the vertical borders (x = c, 2c, ...), the next (ny - 1) // c the
    horizontal ones (y = c, 2c, ...): resumable line by line like ``label_chunks``.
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
