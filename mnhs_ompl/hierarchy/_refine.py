"""numba kernel of the components engine's first answer: generation 1's route refined component by
component into unit cells (HPA*'s path refinement, Botea, Mueller, Schaeffer 2004, section 3).

Generation 1's route is a chain of components joined by crossings, and every crossing holds real
portals (free 4-adjacent cell pairs) while every component is 4-connected: a unit path exists from any
cell of a route component to the cells of the next crossing without leaving the component. A small A*
per component, bounded by the component's size (at most a chunk), finds it; the segments joined by
the straight steps across the crossings are a complete path that is valid by construction (8-connected,
no corner cutting), found in time about its length (paper section 3: the best path so far when stopped).

Kernels take arrays and scalars only; ``hierarchy.corridor`` validates and owns the arrays.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from mnhs_ompl.hierarchy._corridor import _hole_down, _sift_up

SQRT2 = math.sqrt(2.0)
#: ``refine_route`` is not done yet (its budget ran out): call it again
MORE = -1
_DX = (-1, 0, 1, 1, 1, 0, -1, -1)
_DY = (-1, -1, -1, 0, 1, 1, 1, 0)


@njit(cache=True)
def refine_route(blocked, label, route, k, entered, crossings, xmx, xmy, comp_chunk, cmx, chunk, s, t, weight, seen,
                 stamp0, closed, g, parent, pos, hkey, hcell, out, ctr, budget, farena, flidx, eslot, indptr, nbr):
    """The unit path from flat cell ``s`` to ``t`` through the components ``route[0 .. k - 1]``: into ``out``,
    returns its cell count (0 if a component's search fails, which a valid route never does), or ``MORE``.

    ``entered[i]`` (i >= 1) is the crossing (a row of ``ComponentMap.crossings``, midpoints ``xmx, xmy``)
    from ``route[i - 1]`` into ``route[i]``. Component i's search is an A* over the cells labelled
    ``route[i]``, from the cell entered to the first cell with a 4-neighbour across the crossing in
    ``route[i + 1]`` (the last component: to ``t``); the step across starts the next. Its estimate is
    ``weight`` x the octile distance to the point after the crossing (the midpoint of the next crossing
    but one, or the goal), so with weight 1 it ends at the crossing cell that is best for the way on,
    not the nearest one (which pulled the path into a staircase along the chunk borders).
    The search state (``seen, closed, g, parent, pos, hkey, hcell``) is indexed by a cell's place in its
    component's chunk (``comp_chunk``, ``cmx`` chunks a row, ``chunk`` a side: chunk x chunk entries), so
    it is not the local A*'s: the first answer can be made while that search waits (``corridor``).
    Searches use stamps ``stamp0 + i`` of ``seen`` (a component may come twice); loops between two visits
    of one cell are cut at the end.
    A component (not the goal's) whose exact distances to its exit towards ``route[i + 1]`` a fields-guided
    local A* made on this map (``corridor_heuristic="fields"``, kept per map: ``eslot[e]``, the offset in
    ``farena`` of the field of the component graph's edge e, ``indptr, nbr``; cells numbered by
    ``flidx``; empty arrays: none) needs no search: its path is the descent along those distances
    (``_descend``), one step a cell.
    ``out``: room for the path (a grid's cells suffice unless the route comes back many times; 0 when
    full). Resumable (a time limit holds here too): after the component in which the expansions pass
    ``budget`` it returns ``MORE``; call again with the same arrays. ``ctr`` = [expansions, components
    done, the cell entered next, cells in ``out``]: zeros for a new path.
    """
    ny, nx = blocked.shape
    i0 = ctr[1]
    cur = s if i0 == 0 else ctr[2]
    m = ctr[3]
    expanded = 0
    for i in range(i0, k):
        if expanded >= budget:
            ctr[0] += expanded
            ctr[1] = i
            ctr[2] = cur
            ctr[3] = m
            return MORE
        c = route[i]
        off = -1
        if eslot.shape[0] > 0 and i + 1 < k:
            for e in range(indptr[c], indptr[c + 1]):
                if nbr[e] == route[i + 1]:  # the first such edge holds the pair's field (``make_field``)
                    off = eslot[e]
                    break
        if off >= 0:
            m2, across = _descend(blocked, label, c, route[i + 1], cur, farena, off, flidx, out, m)
            if m2 > 0:
                expanded += m2 - m
                m = m2
                cur = across
                continue
        stamp = stamp0 + i
        ch = comp_chunk[c]
        x0 = (ch % cmx) * chunk
        y0 = (ch // cmx) * chunk
        if i == k - 1:
            tx0 = t % nx
            ty0 = t // nx
            tx1 = tx0
            ty1 = ty0
            across = 0
            d = -2  # the goal segment ends at t
            wx = tx0 + 0.5
            wy = ty0 + 0.5
        else:
            x = entered[i + 1]
            d = route[i + 1]
            low = crossings[x, 0] == c  # c's cells are on the side of the smaller coordinate
            if crossings[x, 2] == crossings[x, 4]:  # a vertical border at x = crossings[x, 2]
                tx0 = crossings[x, 2] - 1 if low else crossings[x, 2]
                tx1 = tx0
                ty0 = crossings[x, 3]
                ty1 = crossings[x, 5] - 1
                across = 1 if low else -1
            else:
                ty0 = crossings[x, 3] - 1 if low else crossings[x, 3]
                ty1 = ty0
                tx0 = crossings[x, 2]
                tx1 = crossings[x, 4] - 1
                across = nx if low else -nx
            if i + 2 < k:
                wx = xmx[entered[i + 2]]
                wy = xmy[entered[i + 2]]
            else:
                wx = t % nx + 0.5
                wy = t // nx + 0.5
        # -- A* over the cells of c from cur to the crossing's cells (b: a cell's index in c's chunk) ----
        b = (cur // nx - y0) * chunk + cur % nx - x0
        seen[b] = stamp
        closed[b] = 0
        g[b] = 0.0
        parent[b] = -1
        ddx = abs(cur % nx + 0.5 - wx)
        ddy = abs(cur // nx + 0.5 - wy)
        hkey[0] = weight * (max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy))
        hcell[0] = b
        pos[b] = 0
        size = 1
        found = -1
        while size > 0:
            nb = hcell[0]
            size -= 1
            j = _hole_down(hkey, hcell, pos, size)
            _sift_up(hkey, hcell, pos, j, hkey[size], hcell[size])
            closed[nb] = 1
            expanded += 1
            ly = nb // chunk
            y = y0 + ly
            x = x0 + nb - ly * chunk
            n = y * nx + x
            if tx0 <= x <= tx1 and ty0 <= y <= ty1 and (d == -2 or label[n + across] == d):
                found = nb
                break
            gn = g[nb]
            for kk in range(8):  # the 8 neighbours; a corner step needs both edge neighbours free
                dx = _DX[kk]
                dy = _DY[kk]
                mx = x + dx
                my = y + dy
                if mx < 0 or mx >= nx or my < 0 or my >= ny:
                    continue
                if label[my * nx + mx] != c:  # so (mx, my) is in c's chunk
                    continue
                if dx != 0 and dy != 0 and (blocked[y, mx] or blocked[my, x]):
                    continue
                q = nb + dy * chunk + dx
                gq = gn + (1.0 if dx == 0 or dy == 0 else SQRT2)
                if seen[q] != stamp:
                    seen[q] = stamp
                    closed[q] = 0
                    j = size
                    size += 1
                elif closed[q] or gq >= g[q] - 1e-12:
                    continue
                else:
                    j = pos[q]
                ddx = abs(mx + 0.5 - wx)
                ddy = abs(my + 0.5 - wy)
                fq = gq + weight * (max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy)) - 1e-9 * gq
                g[q] = gq
                parent[q] = nb
                _sift_up(hkey, hcell, pos, j, fq, q)
        if found < 0:
            ctr[0] += expanded
            return 0
        # the segment cur .. found, written from its end
        ln = 0
        nb = found
        while nb != -1:
            ln += 1
            nb = parent[nb]
        if m + ln > out.shape[0]:  # only a route through components many times over fills a grid's worth
            ctr[0] += expanded
            return 0
        m += ln
        j = m
        nb = found
        while nb != -1:
            j -= 1
            ly = nb // chunk
            out[j] = (y0 + ly) * nx + x0 + nb - ly * chunk
            nb = parent[nb]
        cur = out[m - 1] + across
    ctr[0] += expanded
    ctr[1] = k
    return _cut_loops(route, k, out, m)


@njit(cache=True)
def _descend(blocked, label, c, nxt, cur, arena, off, lidx, out, m):
    """Cells of component c from ``cur`` down its distances (``arena[off + lidx[v]]``, exact to its exit:
    each step to the neighbour that keeps distance + step least) into ``out[m:]``, to a cell of distance
    0 (the goal, or with ``nxt >= 0`` a cell with a 4-neighbour in ``nxt``, which is returned as the cell
    across). Returns (the new count, the cell across), or (0, -1) if ``out`` is full."""
    ny, nx = blocked.shape
    v = cur
    d = arena[off + lidx[v]]
    while True:
        if m >= out.shape[0]:
            return 0, -1
        out[m] = v
        m += 1
        if d == 0.0:
            break
        y = v // nx
        x = v - y * nx
        best = -1
        bkey = np.inf
        bd = d
        for kk in range(8):
            dx = _DX[kk]
            dy = _DY[kk]
            wx = x + dx
            wy = y + dy
            if wx < 0 or wx >= nx or wy < 0 or wy >= ny:
                continue
            w = wy * nx + wx
            if label[w] != c:
                continue
            if dx != 0 and dy != 0 and (blocked[y, wx] or blocked[wy, x]):
                continue
            dw = arena[off + lidx[w]]
            key = dw + (1.0 if dx == 0 or dy == 0 else SQRT2)
            if dw < d and key < bkey:
                bkey = key
                best = w
                bd = dw
        if best < 0:  # cannot happen (exact distances fall along a shortest path)
            return 0, -1
        v = best
        d = bd
    if nxt < 0:
        return m, -1
    y = v // nx
    x = v - y * nx
    if y > 0 and label[v - nx] == nxt:
        return m, v - nx
    if y + 1 < ny and label[v + nx] == nxt:
        return m, v + nx
    if x > 0 and label[v - 1] == nxt:
        return m, v - 1
    if x + 1 < nx and label[v + 1] == nxt:
        return m, v + 1
    return 0, -1


@njit(cache=True)
def _cut_loops(route, k, out, m):
    """``out[:m]`` without the loops between two visits of one cell (only a component on the route twice
    gives one: else ``m``); returns the new count. Each cell jumps to its last visit."""
    again = False
    rs = np.sort(route[:k])
    for i in range(1, k):
        if rs[i] == rs[i - 1]:
            again = True
            break
    if not again:
        return m
    order = np.argsort(out[:m])
    last = np.empty(m, np.int64)
    i = 0
    while i < m:
        e = i
        hi = order[i]
        while e + 1 < m and out[order[e + 1]] == out[order[i]]:
            e += 1
            hi = max(hi, order[e])
        for j in range(i, e + 1):
            last[order[j]] = hi
        i = e + 1
    n = 0
    j = 0
    while j < m:
        j = last[j]
        out[n] = out[j]
        n += 1
        j += 1
    return n
