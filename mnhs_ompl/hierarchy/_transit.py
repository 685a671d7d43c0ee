"""numba kernels of the transit guidance of the local A* (issue 11): HPA*'s transition points with exact
intra-cluster distances (Botea, Mueller, Schaeffer 2004, sections 3.1-3.2), cached per map.

The components engine's crossings (``cells.components``) are border segments, up to a chunk long. A
cost between two crossings measured midpoint to midpoint cuts through a non-convex component (a game
map's room, a rooms map's chunk of rooms): about 20 % under the true cost on Moving AI AR0500SR, so the
local A* guided by it floods (22k expansions against A*'s 23k). Here every crossing is cut into pieces
of at most ``spacing`` border cells and each piece gets a *transition point*, one free cell pair across
the border (its middle one): two vertices, one a side, each in its component. A vertex's *field* is the
exact distance (8-connected, sqrt 2 diagonals, no corner cutting) from it to every cell of its
component, made the first time a query needs it and kept (``arena``: a chunk's box of float32 per
vertex; the owner bounds it). The abstract graph joins the two vertices of a point (cost 1, the
straight step across) and any two vertices of one component (the field's value at the other's cell).

Per query ``transit_search`` runs A* backward from the goal over that graph, restricted to the marked
components (the reduced graph set), towards the start (octile estimate: consistent, as a field is never
below the octile distance), a little past the start's cost; each vertex it reaches gets ``H``, its cost
to the goal (a path through the points: near exact, a point being at most ``spacing / 2`` cells from
where a shortest path crosses). The local A* then estimates a cell's cost to the goal as the least
(field of v at the cell) + H[v] over the reached vertices v of its component (``transit_estimate``),
or in the goal's component its exact distance to the goal (``goal`` field, made per query): about the
true cost, so it expands about the path's cells.

Kernels take arrays and scalars only; ``hierarchy.transit`` validates and owns the arrays.
Cells are flat indices ``iy * nx + ix``; a cell's place in its chunk's box is ``(iy - y0) * chunk +
(ix - x0)``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from mnhs_ompl.hierarchy._corridor import _heap_put, _hole_down, _sift_up, component_field

SQRT2 = math.sqrt(2.0)
#: ``transit_search`` is done / its field budget ran out (call it again with the same arrays)
DONE = 0
MORE = 1


@njit(cache=True)
def count_points(label, crossings, ncross, nx, spacing):
    """How many transition points ``transit_points`` makes (to size its output)."""
    n = 0
    for x in range(ncross):
        n += _points_of(label, crossings, x, nx, spacing, np.empty((0, 2), np.int32), 0)
    return n


@njit(cache=True)
def transit_points(label, crossings, ncross, nx, spacing, cells):
    """The transition points of every crossing into ``cells`` (row i: the cell on the side of crossing
    column 0's component, then column 1's; vertices 2i and 2i + 1). Returns the count."""
    n = 0
    for x in range(ncross):
        n += _points_of(label, crossings, x, nx, spacing, cells, n)
    return n


@njit(cache=True, inline="always")
def _pair(vertical, x0, y0, i, nx):
    """The i-th cell pair across a border segment starting at (x0, y0): (left or upper cell, the other)."""
    if vertical:
        p = (y0 + i) * nx + x0 - 1
        return p, p + 1
    p = (y0 - 1) * nx + x0 + i
    return p, p + nx


@njit(cache=True)
def _points_of(label, crossings, x, nx, spacing, cells, k):
    """Points of crossing ``x``: its runs of free cell pairs between its two components, each cut into
    ceil(run / spacing) equal pieces, a piece's middle pair its point; written from row ``k`` of
    ``cells`` when it has room (a zero-row ``cells`` only counts)."""
    a = crossings[x, 0]
    b = crossings[x, 1]
    x0 = crossings[x, 2]
    y0 = crossings[x, 3]
    x1 = crossings[x, 4]
    y1 = crossings[x, 5]
    vertical = x0 == x1
    count = (y1 - y0) if vertical else (x1 - x0)
    n = 0
    run0 = -1
    for i in range(count + 1):
        ok = False
        if i < count:
            p, q = _pair(vertical, x0, y0, i, nx)
            lp = label[p]
            lq = label[q]
            ok = (lp == a and lq == b) or (lp == b and lq == a)
        if ok and run0 < 0:
            run0 = i
        elif not ok and run0 >= 0:
            length = i - run0
            pieces = (length + spacing - 1) // spacing
            for j in range(pieces):
                lo = run0 + j * length // pieces
                hi = run0 + (j + 1) * length // pieces
                mid = (lo + hi - 1) // 2
                if k + n < cells.shape[0]:
                    p, q = _pair(vertical, x0, y0, mid, nx)
                    if label[p] == a:
                        cells[k + n, 0] = p
                        cells[k + n, 1] = q
                    else:
                        cells[k + n, 0] = q
                        cells[k + n, 1] = p
                n += 1
            run0 = -1
    return n


@njit(cache=True)
def component_vertices(vcomp, ncomp, indptr, vlist):
    """CSR lists of the vertices of each component (``indptr`` ncomp + 1, ``vlist`` one per vertex)."""
    for c in range(ncomp + 1):
        indptr[c] = 0
    for v in range(vcomp.shape[0]):
        indptr[vcomp[v] + 1] += 1
    for c in range(ncomp):
        indptr[c + 1] += indptr[c]
    fill = indptr[:ncomp].copy()
    for v in range(vcomp.shape[0]):
        c = vcomp[v]
        vlist[fill[c]] = v
        fill[c] += 1


@njit(cache=True, inline="always")
def _octile(a, b, nx):
    ay = a // nx
    by = b // nx
    dx = abs((a - ay * nx) - (b - by * nx))
    dy = abs(ay - by)
    return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)


@njit(cache=True)
def _ensure(blocked, label, v, vcell, vcomp, voff, arena, meta, comp_chunk, mx, chunk, lidx, numbered, fd, fmark,
            fkey, fnode, fpos):
    """The arena offset of vertex v's field, made now if it has none (``_corridor.component_field``: the
    distances from v's cell to each cell of its component, at ``lidx`` of the cell); -1 when the arena
    has no room for it."""
    off = voff[v]
    if off >= 0:
        return off
    c = vcomp[v]
    if meta[0] + chunk * chunk > arena.shape[0]:
        return -1
    off = meta[0]
    meta[3] += 1
    meta[0] += component_field(blocked, label, c, -1, vcell[v], comp_chunk, mx, chunk, lidx, numbered, arena, off, fd,
                               fmark, meta[3], fkey, fnode, fpos)
    meta[2] += 1
    voff[v] = off
    return off


@njit(cache=True)
def transit_search(blocked, label, cmark, cstamp, comp_chunk, mx, chunk, vcell, vcomp, vindptr, vlist, voff, arena,
                   meta, lidx, numbered, s, t, weight, margin, H, hst, closed, via, qstamp, hkey, hnode, hpos, fd,
                   fmark, fkey, fnode, fpos, touched, res, budget):
    """A* backward from flat cell ``t`` (the goal) over the transit graph of the marked components
    (``cmark == cstamp``) towards flat cell ``s``, ``weight`` x the octile distance its estimate:
    ``H[v]`` (``hst[v] == qstamp``) the cost from vertex v to the goal along the points, ``closed[v] ==
    qstamp`` once final. It stops when the least key reaches ``(1 + margin)`` x the start's cost (+ 2
    cells), so the vertices beside a shortest path are final too. ``touched``: the vertices reached, in
    order; ``via[v]``: 1 when v's cost came from across its point (or from the goal), 0 when from a
    vertex u of its own component through u's field, H[v] = H[u] + field_u(v): then field_u(x) + H[u] <=
    field_v(x) + H[v] at every cell x of the component, so v adds nothing to the local A*'s estimate.
    A vertex's field is made when the search first needs it (``_ensure``; ``meta`` = [arena entries
    used, -, fields made, field token]); without room in the arena its octile distances stand in.
    ``res`` (float64) = [started, vertices reached, the start's cost, expansions, open-list size]: zeros
    for a new search. Makes at most ``budget`` fields per call, then returns MORE; DONE when finished
    (``res[2]``: inf when the marked set does not join s to t, which a valid corridor never does).
    """
    ny, nx = blocked.shape
    tc = label[t]
    sc = label[s]
    made0 = meta[2]
    size = int(res[4])
    n = int(res[1])
    if res[0] == 0:  # the goal's component's vertices, at their distance to the goal
        res[2] = np.inf
        for e in range(vindptr[tc], vindptr[tc + 1]):
            v = vlist[e]
            if voff[v] < 0 and meta[2] - made0 >= budget:
                res[1] = n
                return MORE
            if hst[v] == qstamp:
                continue
            off = _ensure(blocked, label, v, vcell, vcomp, voff, arena, meta, comp_chunk, mx, chunk, lidx, numbered,
                          fd, fmark, fkey, fnode, fpos)
            d = arena[off + lidx[t]] if off >= 0 else _octile(vcell[v], t, nx)
            H[v] = d
            hst[v] = qstamp
            via[v] = 1
            touched[n] = v
            n += 1
            size = _heap_put(hkey, hnode, hpos, size, False, d + weight * _octile(vcell[v], s, nx), v)
        res[0] = 1
    while size > 0:
        if hkey[0] >= (1.0 + margin) * res[2] + 2.0:
            break
        u = hnode[0]
        if voff[u] < 0 and meta[2] - made0 >= budget:
            res[1] = n
            res[4] = size
            return MORE
        size -= 1
        i = _hole_down(hkey, hnode, hpos, size)
        _sift_up(hkey, hnode, hpos, i, hkey[size], hnode[size])
        closed[u] = qstamp
        res[3] += 1
        hu = H[u]
        c = vcomp[u]
        off = _ensure(blocked, label, u, vcell, vcomp, voff, arena, meta, comp_chunk, mx, chunk, lidx, numbered, fd,
                      fmark, fkey, fnode, fpos)
        if c == sc:
            d = arena[off + lidx[s]] if off >= 0 else _octile(vcell[u], s, nx)
            if hu + d < res[2]:
                res[2] = hu + d
        # first the step across the point (the other vertex, in the neighbouring component), then the
        # other vertices of u's component through u's field
        for e in range(vindptr[c] - 1, vindptr[c + 1]):
            if e < vindptr[c]:
                w = u ^ 1
                if cmark[vcomp[w]] != cstamp:
                    continue
                nh = hu + 1.0
                flag = 1
            else:
                w = vlist[e]
                if w == u:
                    continue
                cw = vcell[w]
                nh = hu + (arena[off + lidx[cw]] if off >= 0 else _octile(vcell[u], cw, nx))
                flag = 0 if off >= 0 else 1  # through a sibling's exact field: dominated by it
            if closed[w] == qstamp:
                continue
            seen = hst[w] == qstamp
            if not seen or nh < H[w]:
                if not seen:
                    hst[w] = qstamp
                    touched[n] = w
                    n += 1
                H[w] = nh
                via[w] = flag
                size = _heap_put(hkey, hnode, hpos, size, seen, nh + weight * _octile(vcell[w], s, nx), w)
    res[1] = n
    res[4] = size
    return DONE


@njit(cache=True)
def component_lists(touched, n, vcomp, H, via, cst, coff, ccnt, qstamp, lst):
    """Per component, its reached vertices ``touched[:n]`` that are not dominated (``via`` 1, see
    ``transit_search``) sorted by ``H``: ``lst[coff[c] .. coff[c] + ccnt[c] - 1]`` where ``cst[c] ==
    qstamp`` (read by the local A*'s ``_corridor._transit_estimate``)."""
    m = 0
    for i in range(n):  # the undominated ones, in place
        if via[touched[i]]:
            touched[m] = touched[i]
            m += 1
    n = m
    for i in range(n):
        c = vcomp[touched[i]]
        if cst[c] != qstamp:
            cst[c] = qstamp
            ccnt[c] = 0
            coff[c] = -1
        ccnt[c] += 1
    k = 0
    for i in range(n):
        c = vcomp[touched[i]]
        if coff[c] < 0:
            coff[c] = k
            k += ccnt[c]
    for i in range(n):
        ccnt[vcomp[touched[i]]] = 0
    for i in range(n):
        v = touched[i]
        c = vcomp[v]
        j = coff[c] + ccnt[c]
        # insertion by H (a component holds a few dozen vertices)
        while j > coff[c] and H[lst[j - 1]] > H[v]:
            lst[j] = lst[j - 1]
            j -= 1
        lst[j] = v
        ccnt[c] += 1
