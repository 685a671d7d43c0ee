"""numba kernels of the component-graph engine (issue 11): MNHS over components, corridor A*.

1. ``route_search``: MNHS (paper section 2: alpha neurons over equal cost bands; alpha = 1 is A*) over
   the portal crossings of the component graph of ``cells._components`` (CSR arrays; HPA*'s abstract
   graph of entrances, Botea, Mueller, Schaeffer 2004), with the probability-based fitness of section 5
   (eq. 4-5 with the entered component's grayness, the same three key modes as ``search._mnhs``).
2. ``corridor_astar``: A* on the unit grid (8-connected, no corner cutting, octile heuristic) over the
   cells whose component is marked: the local A* over the reduced graph set (paper 3.4 and 4) at unit
   resolution. Per-cell arrays are reused between queries with a stamp (no per-query clearing), so a
   query costs what it touches.
3. ``component_field`` / ``resolve_field``: the estimate of the local A* on a winding route
   (``corridor_heuristic="fields"``): exact distances inside a component to its exit towards the next
   component of the route heuristic's tree (HPA*'s intra-cluster distances, per exit), plus the cost on
   from that exit; kept per component map, so later queries on the map reuse them.

Kernels take arrays and scalars only; ``hierarchy.corridor`` validates and owns the arrays.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from mnhs_ompl.search._expand import BUDGET, EXHAUSTED, FOUND, child_key, reopen, reverse, seed, trace
from mnhs_ompl.search._openlist import sl_first, sl_neurons, sl_remove

SQRT2 = math.sqrt(2.0)
# The module's one heap, for its three searches: a binary min-heap on ``hkey`` with nodes ``hnode``,
# indexed (``pos[node]`` is the node's slot), so a node is in it at most once and a smaller key is set
# in place (decrease-key). Removing the root takes two calls, ``_hole_down`` then ``_sift_up``.


@njit(cache=True)
def _sift_up(hkey, hnode, pos, i, key, node):
    """Put (key, node) into the hole at slot ``i`` (the end for a new node, its own slot for a smaller
    key) or, moving larger parents down, above it."""
    while i > 0:
        pp = (i - 1) >> 1
        if key < hkey[pp]:
            hkey[i] = hkey[pp]
            hnode[i] = hnode[pp]
            pos[hnode[i]] = i
            i = pp
        else:
            break
    hkey[i] = key
    hnode[i] = node
    pos[node] = i


@njit(cache=True)
def _heap_put(hkey, hnode, pos, size, held, key, node):
    """Insert ``node`` with ``key`` or, ``held`` (it is in the heap), lower its key to ``key``: the new size."""
    _sift_up(hkey, hnode, pos, pos[node] if held else size, key, node)
    return size if held else size + 1


@njit(cache=True)
def _hole_down(hkey, hnode, pos, size):
    """The first half of removing the root (read it first; ``size``: the size after the removal).

    Bottom-up deletion (Floyd, as in ``search._astar``): the hole the root leaves goes down to a leaf
    along the smaller children, one comparison a level; returns its slot. The caller fills it with the
    former last entry, ``_sift_up(hkey, hnode, pos, hole, hkey[size], hnode[size])``: that entry usually
    belongs near the bottom, so the two need about half the comparisons of the textbook sift-down (at
    size 0 the call rewrites the root in place). Two calls rather than one function calling the other:
    that nesting made the corridor loop ~18 % slower.
    """
    i = 0
    ch = 1
    while ch < size:
        if ch + 1 < size and hkey[ch + 1] < hkey[ch]:
            ch += 1
        hkey[i] = hkey[ch]
        hnode[i] = hnode[ch]
        pos[hnode[i]] = i
        i = ch
        ch = 2 * i + 1
    return i


@njit(cache=True, inline="always")
def _heap_pop(hkey, hnode, pos, size):
    """Remove the root (read it first); returns the new size (the kernels' hot loops spell the two calls
    out: a nested call there cost ~18 %, see ``_hole_down``)."""
    size -= 1
    i = _hole_down(hkey, hnode, pos, size)
    _sift_up(hkey, hnode, pos, i, hkey[size], hnode[size])
    return size


@njit(cache=True, inline="always")
def _point(c, t, gx, gy, cx, cy):
    """The point of component c in the coarse graph: the goal for the goal's component, else its centroid."""
    if c == t:
        return gx, gy
    return cx[c], cy[c]


@njit(cache=True)
def route_search(indptr, nbr, pid, pmx, pmy, gray, vcomp, sv, tv, gx, gy, alpha, mode, invk, fmax, hweight,
                 goal_best, max_rounds, g, lg, key, parent, state, tie, px, py, fwd, lvl, rng, ctr, sel):
    """MNHS from vertex ``sv`` (the start) to ``tv`` (the goal); state 0 unseen, 1 open, 2 closed.

    The vertices are crossings between components, as HPA*'s abstract graph (Botea, Mueller, Schaeffer
    2004: transitions at entrances, intra-cluster edges): vertex 2x + j crosses crossing x (CSR arrays
    ``indptr, nbr, pid`` over ``ComponentMap.crossings``: portals of one component pair close together
    on a border, merged) into component ``vcomp[2x + j]``, at the crossing's midpoint; ``sv`` and ``tv``
    are the start and goal points in their components. From a crossing into component c the search moves
    to every other crossing of c (cost: midpoint to midpoint) and, in the goal's component, to the goal.
    Distances between points where a path really passes, not through component centroids: a centroid
    in the middle of a large component (a city block's streets, a room) charged every route through it
    a detour to the centre and back, so the coarse route took a homotopy that wiggles and the corridor
    missed the short one (issue 11). The graph is static and the Euclidean heuristic consistent, so
    parent chains never loop whatever the reopen rule does. ``ctr``: [push counter, expansions].
    With ``goal_best`` the search ends only when neuron 1 (the best key) holds the goal; the other
    neurons still expand their bands (the backup paths) but a goal found in a worse band waits.
    Arrays must be initialised by ``route_init`` (only entries of touched vertices are read).
    """
    t = vcomp[tv]
    for _ in range(max_rounds):
        ns = sl_neurons(fwd, lvl, key, alpha, sel)
        if ns == 0:
            return EXHAUSTED
        for q in range(ns):
            if sel[q] == tv and (q == 0 or not goal_best):
                return FOUND
        for q in range(ns):
            n = sel[q]
            if state[n] != 1 or n == tv:
                continue
            sl_remove(fwd, lvl, key, tie, n)
            state[n] = 2
            ctr[1] += 1
            pxn = px[n]
            pyn = py[n]
            c = vcomp[n]
            if c == t:
                gnew = g[n] + math.hypot(gx - pxn, gy - pyn)
                lnew, knew = child_key(mode, lg[n], gray[t], gnew, 0.0, invk, fmax)
                if state[tv] == 0 or key[tv] > knew:
                    reopen(n, tv, gnew, lnew, knew, gx, gy, False, g, lg, key, parent, state, tie, px, py, fwd,
                           lvl, rng, ctr)
            back = n >> 1 if n != sv else -1
            for e in range(indptr[c], indptr[c + 1]):
                r = pid[e]
                if r == back:
                    continue  # back through the crossing it came in by
                m = nbr[e]
                v = 2 * r + 1 if vcomp[2 * r + 1] == m else 2 * r
                qx = pmx[r]
                qy = pmy[r]
                gnew = g[n] + math.hypot(qx - pxn, qy - pyn)
                hh = hweight * math.hypot(qx - gx, qy - gy)
                lnew, knew = child_key(mode, lg[n], gray[m], gnew, hh, invk, fmax)
                if state[v] != 0 and key[v] <= knew:
                    continue  # steps 10-11
                reopen(n, v, gnew, lnew, knew, qx, qy, False, g, lg, key, parent, state, tie, px, py, fwd, lvl,
                       rng, ctr)
    return EXHAUSTED if sl_first(fwd) == -1 else BUDGET


@njit(cache=True)
def route_init(sv, gray_s, sx, sy, gx, gy, mode, invk, fmax, g, lg, key, parent, state, tie, px, py, fwd, lvl,
               rng, ctr):
    seed(sv, gray_s, sx, sy, gx, gy, mode, invk, fmax, g, lg, key, parent, state, tie, px, py, fwd, lvl, rng,
         ctr)


@njit(cache=True)
def route_components(chain, nchain, vcomp, route, entered):
    """The component route of a traced vertex chain (start vertex ... goal vertex): ``route`` the
    component of every vertex but the goal's, ``entered`` the crossing each was entered by (-1 for the
    start's). Returns the route's length."""
    k = nchain - 1
    for i in range(k):
        v = chain[i]
        route[i] = vcomp[v]
        entered[i] = -1 if i == 0 else v >> 1
    return k


@njit(cache=True)
def route_heuristic(indptr, nbr, pid, portals, pmx, pmy, cx, cy, cmark, cstamp, t, gx, gy, hc, exit_box, hrest,
                    succ, hkey, hnode, hpos):
    """Cost-to-goal of every marked component over the marked components (Dijkstra from the goal's).

    ``hc[c]``: from c's centroid (the goal for the goal's component) to the goal along the coarse graph;
    ``succ[c]``: the next component of that route, ``exit_box[c]`` = (x0, y0, x1, y1): the bounding box
    of the portals from c to ``succ[c]`` (the goal point for the goal's component), ``hrest[c]``: the
    cost on from the midpoint of the portal the route crosses. The unit search then estimates a
    cell's cost-to-goal as octile(cell, nearest point of the exit portal) + hrest:
    the generation-1 route guides the generation-2 search (section 4: the reduced graph set and the
    information of the previous generation tell the next search where to go).
    ``hc`` entries of unmarked components are not touched; marked unreachable ones keep ``inf``.
    """
    for i in range(hc.shape[0]):
        if cmark[i] == cstamp:
            hc[i] = np.inf
    hc[t] = 0.0
    exit_box[t, 0] = gx
    exit_box[t, 1] = gy
    exit_box[t, 2] = gx
    exit_box[t, 3] = gy
    hrest[t] = 0.0
    hkey[0] = 0.0
    hnode[0] = t
    hpos[t] = 0
    size = 1
    while size > 0:
        c = hnode[0]
        size -= 1
        i = _hole_down(hkey, hnode, hpos, size)
        _sift_up(hkey, hnode, hpos, i, hkey[size], hnode[size])
        qx, qy = _point(c, t, gx, gy, cx, cy)
        for e in range(indptr[c], indptr[c + 1]):
            m = nbr[e]
            if cmark[m] != cstamp or m == t:
                continue
            p = pid[e]
            mpx = pmx[p]
            mpy = pmy[p]
            rest = math.hypot(qx - mpx, qy - mpy) + hc[c]
            hm = math.hypot(cx[m] - mpx, cy[m] - mpy) + rest
            if hm < hc[m]:  # never for a popped m: the costs popped do not fall
                size = _heap_put(hkey, hnode, hpos, size, hc[m] < np.inf, hm, m)
                hc[m] = hm
                succ[m] = c
                hrest[m] = rest
    # the exit of a component is its whole shared border with the next component towards the goal (all
    # portals between the two, not only the one the costs went through): in clutter a border is broken
    # into many short portals and a single one would pull the path sideways
    for c in range(hc.shape[0]):
        if cmark[c] != cstamp or c == t or hc[c] == np.inf:
            continue
        nx_ = succ[c]
        x0 = np.inf
        y0 = np.inf
        x1 = -np.inf
        y1 = -np.inf
        for e in range(indptr[c], indptr[c + 1]):
            if nbr[e] != nx_:
                continue
            p = pid[e]
            x0 = min(x0, portals[p, 2])
            y0 = min(y0, portals[p, 3])
            x1 = max(x1, portals[p, 4])
            y1 = max(y1, portals[p, 5])
        exit_box[c, 0] = x0
        exit_box[c, 1] = y0
        exit_box[c, 2] = x1
        exit_box[c, 3] = y1


# -- exact distances inside a component (corridor_heuristic="fields") ---------------------------------------
# ``fl``, the tuple of the field arrays (built and kept per component map by ``hierarchy.corridor``):
#   0 arena (float32): fields, each the distances of one component's cells (``lidx`` order) to its exit
#   1 eslot (int64, per CSR edge): arena offset of the field of (component, neighbour of the edge), -1 none
#   2 lidx (int32, per cell): index of a cell among its component's cells (scan order of its chunk)
#   3 foff (int64, per component): this query's field offset of the component (-1: none, octile estimate)
#   4 rest (float64, per component): this query's cost from the component's exit on to the goal
#   5 fst (int32, per component): fst == cstamp: foff and rest are this query's
#   6 succ (int32), 7 hc (float64): ``route_heuristic``'s next component and cost-to-goal
#   8 chain (int32, per component): scratch
#   9 fd (float64), 10 fkey (float64), 11 fnode (int32), 12 fpos (int32): chunk x chunk scratch
#   13 meta (int64): [next free arena offset, mx, chunk, goal cell, field token]
#   14 comp_chunk (int32), 15 nbr (int32): the component map's
#   16 want (uint8, per component): gets a field (its chunk is mostly blocked); 17 exit_box, 18 hrest:
#   ``route_heuristic``'s; 19 numbered (uint8, per component): its cells have ``lidx``; 20 fmark (int64,
#   chunk x chunk): scratch


@njit(cache=True, inline="always")
def _side(k, i, x0, y0, x1, y1, nx, ny):
    """Cell i of side k of the box [x0, x1) x [y0, y1) (0 top, 1 bottom, 2 left, 3 right) and its
    4-neighbour outside the box: (x, y, outer x, outer y, the outer cell is on the grid)."""
    if k == 0:
        return x0 + i, y0, x0 + i, y0 - 1, y0 > 0
    if k == 1:
        return x0 + i, y1 - 1, x0 + i, y1, y1 < ny
    if k == 2:
        return x0, y0 + i, x0 - 1, y0 + i, x0 > 0
    return x1 - 1, y0 + i, x1, y0 + i, x1 < nx


@njit(cache=True)
def component_field(blocked, label, c, s, tcell, comp_chunk, mx, chunk, lidx, numbered, arena, off, fd, fmark,
                    token, fkey, fnode, fpos):
    """Exact distances (8-connected, sqrt 2 diagonals, no corner cutting) inside component ``c`` from each
    of its cells to its exit towards component ``s`` (its cells with a 4-neighbour in ``s``), or to cell
    ``tcell`` when ``s < 0``; stored as ``arena[off + lidx[v]]``. HPA*'s intra-cluster distances (Botea,
    Mueller, Schaeffer 2004), per exit rather than per entrance pair. The first field of c numbers its
    cells (``lidx``, in the order this search closes them; ``numbered[c]`` set); ``fd`` is valid where
    ``fmark == token`` (the chunk's box, row-major), so no pass over the box. Returns c's cell count."""
    ny, nx = blocked.shape
    ch = comp_chunk[c]
    x0 = (ch % mx) * chunk
    y0 = (ch // mx) * chunk
    x1 = min(x0 + chunk, nx)
    y1 = min(y0 + chunk, ny)
    number = numbered[c] == 0
    size = 0
    if s < 0:
        b = (tcell // nx - y0) * chunk + (tcell % nx - x0)
        fmark[b] = token
        fd[b] = 0.0
        size = _heap_put(fkey, fnode, fpos, size, False, 0.0, b)
    else:
        for k in range(4):
            for i in range(x1 - x0 if k < 2 else y1 - y0):
                x, y, ox, oy, ok = _side(k, i, x0, y0, x1, y1, nx, ny)
                if ok and label[oy * nx + ox] == s and label[y * nx + x] == c:
                    b = (y - y0) * chunk + (x - x0)
                    if fmark[b] != token:
                        fmark[b] = token
                        fd[b] = 0.0
                        size = _heap_put(fkey, fnode, fpos, size, False, 0.0, b)
    k = 0
    while size > 0:
        b = fnode[0]
        d = fkey[0]
        size = _heap_pop(fkey, fnode, fpos, size)
        fpos[b] = -2  # closed
        ly = b // chunk
        lx = b - ly * chunk
        v = (y0 + ly) * nx + x0 + lx
        if number:
            lidx[v] = k
        arena[off + lidx[v]] = d
        k += 1
        for dy in range(-1, 2):
            yy = ly + dy
            if yy < 0 or y0 + yy >= y1:
                continue
            for dx in range(-1, 2):
                xx = lx + dx
                if (dx == 0 and dy == 0) or xx < 0 or x0 + xx >= x1:
                    continue
                bb = yy * chunk + xx
                seen = fmark[bb] == token
                if seen and fpos[bb] == -2:
                    continue
                if not seen and label[(y0 + yy) * nx + x0 + xx] != c:
                    continue
                if dx != 0 and dy != 0:
                    # both side cells free: inside the chunk they are c's (4-adjacent to a cell of c)
                    if blocked[y0 + ly, x0 + xx] or blocked[y0 + yy, x0 + lx]:
                        continue
                    nd = d + SQRT2
                else:
                    nd = d + 1.0
                if not seen:
                    fmark[bb] = token
                    fd[bb] = nd
                    size = _heap_put(fkey, fnode, fpos, size, False, nd, bb)
                elif nd < fd[bb]:
                    fd[bb] = nd
                    size = _heap_put(fkey, fnode, fpos, size, True, nd, bb)
    numbered[c] = 1
    return k


@njit(cache=True)
def _exit_rest(label, u, s, comp_chunk, mx, chunk, nx, ny, lidx, arena, soff, srest, exit_box):
    """The least 1 + (distance in ``s`` from a cell of s 4-adjacent to one of ``u``) + ``srest``: the cost
    on to the goal from u's exit towards s (the distance: s's field at ``soff``, or with ``soff < 0`` the
    octile distance to s's exit box)."""
    ch = comp_chunk[u]
    x0 = (ch % mx) * chunk
    y0 = (ch // mx) * chunk
    x1 = min(x0 + chunk, nx)
    y1 = min(y0 + chunk, ny)
    best = np.inf
    for k in range(4):
        for i in range(x1 - x0 if k < 2 else y1 - y0):
            x, y, ox, oy, ok = _side(k, i, x0, y0, x1, y1, nx, ny)
            if not ok or label[oy * nx + ox] != s or label[y * nx + x] != u:
                continue
            if soff >= 0:
                d = arena[soff + lidx[oy * nx + ox]]
            else:
                ddx = max(exit_box[s, 0] - (ox + 0.5), 0.0, (ox + 0.5) - exit_box[s, 2])
                ddy = max(exit_box[s, 1] - (oy + 0.5), 0.0, (oy + 0.5) - exit_box[s, 3])
                d = max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy)
            if d < best:
                best = d
    return 1.0 + best + srest


@njit(cache=True)
def make_field(blocked, label, indptr, t, u, fl):
    """Give component ``u`` its field for this query (``foff[u]``): the goal's component its distances to
    the goal cell (in the arena's tail), another its distances to its exit towards ``succ[u]``, taken
    from the arena when an earlier query computed it. Nothing when the arena is full."""
    arena, eslot, lidx, foff, succ = fl[0], fl[1], fl[2], fl[3], fl[6]
    fd, fkey, fnode, fpos, meta, comp_chunk, nbr = fl[9], fl[10], fl[11], fl[12], fl[13], fl[14], fl[15]
    numbered, fmark = fl[19], fl[20]
    chunk = meta[2]
    cap = arena.shape[0] - chunk * chunk  # the tail holds the goal's field
    meta[4] += 1
    if u == t:
        component_field(blocked, label, u, -1, meta[3], comp_chunk, meta[1], chunk, lidx, numbered, arena, cap, fd,
                        fmark, meta[4], fkey, fnode, fpos)
        foff[u] = cap
        return
    s = succ[u]
    e0 = -1
    for e in range(indptr[u], indptr[u + 1]):
        if nbr[e] == s:
            e0 = e
            break
    off = eslot[e0]
    if off < 0:
        if meta[0] + chunk * chunk > cap:
            return  # arena full (emptied between queries by the caller)
        off = meta[0]
        meta[0] += component_field(blocked, label, u, s, -1, comp_chunk, meta[1], chunk, lidx, numbered, arena, off,
                                   fd, fmark, meta[4], fkey, fnode, fpos)
        eslot[e0] = off
    foff[u] = off


@njit(cache=True)
def resolve_field(blocked, label, cmark, cstamp, indptr, t, c, fl):
    """Set ``foff[c]`` and ``rest[c]`` for this query (``fl``: see above), resolving c's chain of
    ``succ`` components to the goal's first: a component's estimate is its field (``make_field``) plus
    the cost on from its exit (``_exit_rest``), so a path that follows the route is costed exactly up to
    about half a cell per crossing. A component of a mostly free chunk (``want`` 0; the octile distance
    to its exit is near exact there), one whose field does not fit the arena, or one off the marked
    set's tree keeps the estimate of ``route`` (foff = -1)."""
    resolve_field_part(blocked, label, cmark, cstamp, indptr, t, c, fl, 1 << 62)


@njit(cache=True)
def resolve_field_part(blocked, label, cmark, cstamp, indptr, t, c, fl, budget):
    """``resolve_field`` of at most ``budget`` components of c's chain, those nearest the goal (each
    needs its successor's); True when c is resolved. The caller repeats it with stop() between calls:
    a first query on a 4000 x 4000 maze resolved ~10^4 components in one call (0.5-0.8 s)."""
    arena, lidx, foff, rest, fst, succ, hc, chain = fl[0], fl[2], fl[3], fl[4], fl[5], fl[6], fl[7], fl[8]
    meta, comp_chunk = fl[13], fl[14]
    want, exit_box, hrest = fl[16], fl[17], fl[18]
    ny, nx = blocked.shape
    mx = meta[1]
    chunk = meta[2]
    n = 0
    v = c
    while fst[v] != cstamp:
        chain[n] = v
        n += 1
        if v == t or cmark[v] != cstamp or hc[v] == np.inf:
            break
        v = succ[v]
    for i in range(n - 1, max(n - 1 - budget, -1), -1):
        u = chain[i]
        fst[u] = cstamp
        foff[u] = -1
        rest[u] = 0.0
        if u == t:
            if want[u]:
                make_field(blocked, label, indptr, t, u, fl)
            continue
        if cmark[u] != cstamp or hc[u] == np.inf:
            continue
        if not want[u]:
            rest[u] = hrest[u]  # a mostly free chunk's component: the estimate of ``route`` (octile to its exit)
            continue
        s = succ[u]
        make_field(blocked, label, indptr, t, u, fl)
        rest[u] = _exit_rest(label, u, s, comp_chunk, mx, chunk, nx, ny, lidx, arena, foff[s], rest[s], exit_box)
    return n <= budget


@njit(cache=True)
def portal_heuristic(indptr, nbr, pid, portals, cmark, cstamp, t, gx, gy, hp, toward, hkey, hnode, hpos):
    """Cost-to-goal of every portal between two marked components (Dijkstra from the goal's component).

    ``hp[p]``: estimated cost from portal p (a segment) to the goal, crossing p into component
    ``toward[p]``; a crossing of a component from portal q to portal r costs the distance between their
    midpoints, the goal's component is crossed straight from the midpoint to the goal.
    ``hp`` of portals not reached is inf. The unit search estimates a cell's cost-to-goal as the least
    octile(cell, r) + hp[r] over the portals r leaving the cell's component: the reduced graph set of
    generation 1 tells generation 2 which way the goal lies (section 4).
    """
    npor = portals.shape[0]
    for p in range(npor):
        hp[p] = np.inf
        toward[p] = -1
    size = 0
    for e in range(indptr[t], indptr[t + 1]):
        m = nbr[e]
        if cmark[m] != cstamp:
            continue
        p = pid[e]
        d = math.hypot(0.5 * (portals[p, 2] + portals[p, 4]) - gx, 0.5 * (portals[p, 3] + portals[p, 5]) - gy)
        if d < hp[p]:
            size = _heap_put(hkey, hnode, hpos, size, hp[p] < np.inf, d, p)
            hp[p] = d
            toward[p] = t
    while size > 0:
        kk = hkey[0]
        q = hnode[0]
        size -= 1
        i = _hole_down(hkey, hnode, hpos, size)
        _sift_up(hkey, hnode, hpos, i, hkey[size], hnode[size])
        # the component on the far side of q (away from the goal) is crossed to q
        c = portals[q, 0] if toward[q] == portals[q, 1] else portals[q, 1]
        if c == t:
            continue
        qx0 = portals[q, 2]
        qy0 = portals[q, 3]
        qx1 = portals[q, 4]
        qy1 = portals[q, 5]
        for e in range(indptr[c], indptr[c + 1]):
            r = pid[e]
            if r == q or cmark[nbr[e]] != cstamp:
                continue
            dx = 0.5 * (portals[r, 2] + portals[r, 4] - qx0 - qx1)
            dy = 0.5 * (portals[r, 3] + portals[r, 5] - qy0 - qy1)
            d = kk + math.hypot(dx, dy)
            if d < hp[r]:  # never for a popped r: the costs popped do not fall
                size = _heap_put(hkey, hnode, hpos, size, hp[r] < np.inf, d, r)
                hp[r] = d
                toward[r] = c


@njit(cache=True, inline="always")
def _portal_estimate(x, y, lm, t, gx, gy, indptr, pid, portals, hp, toward):
    best = np.inf
    if lm == t:
        ddx = abs(x - gx)
        ddy = abs(y - gy)
        best = max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy)
    for e in range(indptr[lm], indptr[lm + 1]):
        r = pid[e]
        hr = hp[r]
        if hr == np.inf or toward[r] == lm:
            continue
        ddx = max(portals[r, 2] - x, 0.0, x - portals[r, 4])
        ddy = max(portals[r, 3] - y, 0.0, y - portals[r, 5])
        v = max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy) + hr
        if v < best:
            best = v
    return best


@njit(cache=True)
def _field_estimate(blocked, label, cmark, cstamp, indptr, tcomp, m, x, y, lm, fl, exit_box, hrest):
    """``guided == 3``: the cell's exact distance to its component's exit plus the cost on from there
    (``resolve_field``); where the component has no field, the route estimate of ``guided == 1``."""
    if fl[5][lm] != cstamp:
        resolve_field(blocked, label, cmark, cstamp, indptr, tcomp, lm, fl)
    fo = fl[3][lm]
    if fo >= 0:
        return fl[0][fo + fl[2][m]] + fl[4][lm]
    ddx = max(exit_box[lm, 0] - x, 0.0, x - exit_box[lm, 2])
    ddy = max(exit_box[lm, 1] - y, 0.0, y - exit_box[lm, 3])
    return max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy) + (fl[4][lm] if fl[5][lm] == cstamp else hrest[lm])


@njit(cache=True)
def corridor_astar(blocked, label, cmark, cstamp, s, t, weight, guided, guide, exit_box, hrest, tcomp, gxf, gyf,
                   indptr, pid, portals, hp, toward, fl, tf, seen, sstamp, closed, g, parent, pos, hkey, hcell, ctr,
                   budget):
    """A* from flat cell s to t over the free cells whose component has ``cmark == cstamp``.

    8-connected, straight steps 1, diagonal sqrt 2, no corner cutting (judged on the grid itself, so a
    diagonal step may pass a free cell outside the corridor), octile heuristic times ``weight``
    (1: optimal inside the corridor; > 1: weighted A*, at most ``weight`` times the corridor optimum).
    With ``guided`` the estimate is the larger of that and ``guide`` x (octile(cell, exit portal of its
    component) + ``hrest`` of the component, see ``route_heuristic``): where the route of generation 1
    winds (mazes, rooms, a big obstacle) it guides the search, where it runs straight (clutter) the
    octile term does. ``guided == 3`` takes ``guide`` x (the cell's exact distance to its component's
    exit + the cost on from there, ``resolve_field``; ``fl`` its arrays) instead of the route term, made
    for a component the first time the search reaches it; ``guided == 4`` ``guide`` x the transit
    guidance's estimate (``hierarchy._transit``, ``tf`` its arrays; the octile term alone in the goal's
    component and in one it did not reach). Neither estimate is admissible with weights
    above 1, so closed cells are never re-opened and the path is near, not at, the corridor optimum.
    The open list is the module's indexed heap (``hkey``, ``hcell``, ``pos``: each open cell once, a
    smaller g sets its key in place); among equal keys the deeper cell (larger g) comes first.
    ``seen[i] == sstamp`` says the other per-cell arrays hold this query's values.
    Resumable (issue 15: a time limit holds in this phase too): at most ``budget`` expansions per call,
    then BUDGET; call again with the same arrays to go on. ``ctr`` = [expansions, open-list size, the
    expanded cell nearest the goal (octile), started]; set it to zeros for a new search. Returns FOUND,
    EXHAUSTED or BUDGET.
    """
    ny, nx = blocked.shape
    gxc = t % nx
    gyc = t // nx
    sxc = s % nx
    syc = s // nx
    if ctr[3] != 0:
        return _corridor_loop(blocked, label, cmark, cstamp, t, weight, guided, guide, exit_box, hrest, tcomp, gxf,
                              gyf, indptr, pid, portals, hp, toward, fl, tf, seen, sstamp, closed, g, parent, pos,
                              hkey, hcell, ctr, budget)
    ax = abs(sxc - gxc)
    ay = abs(syc - gyc)
    seen[s] = sstamp
    closed[s] = 0
    g[s] = 0.0
    parent[s] = -1
    # key = f - tiny * g: ties broken towards larger g without a second key
    hkey[0] = weight * (max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay))
    if guided == 2:
        hkey[0] = max(hkey[0], guide * _portal_estimate(sxc + 0.5, syc + 0.5, label[s], tcomp, gxf, gyf, indptr,
                                                         pid, portals, hp, toward))
    elif guided == 1:
        ls = label[s]
        ddx = max(exit_box[ls, 0] - (sxc + 0.5), 0.0, (sxc + 0.5) - exit_box[ls, 2])
        ddy = max(exit_box[ls, 1] - (syc + 0.5), 0.0, (syc + 0.5) - exit_box[ls, 3])
        hkey[0] = max(hkey[0], guide * (max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy) + hrest[ls]))
    elif guided == 3:
        hkey[0] = max(hkey[0], guide * _field_estimate(blocked, label, cmark, cstamp, indptr, tcomp, s, sxc + 0.5,
                                                        syc + 0.5, label[s], fl, exit_box, hrest))
    hcell[0] = s
    pos[s] = 0
    ctr[1] = 1
    ctr[2] = s
    ctr[3] = 1
    return _corridor_loop(blocked, label, cmark, cstamp, t, weight, guided, guide, exit_box, hrest, tcomp, gxf, gyf,
                          indptr, pid, portals, hp, toward, fl, tf, seen, sstamp, closed, g, parent, pos, hkey, hcell,
                          ctr, budget)


@njit(cache=True)
def _corridor_loop(blocked, label, cmark, cstamp, t, weight, guided, guide, exit_box, hrest, tcomp, gxf, gyf,
                   indptr, pid, portals, hp, toward, fl, tf, seen, sstamp, closed, g, parent, pos, hkey, hcell, ctr,
                   budget):
    ny, nx = blocked.shape
    gxc = t % nx
    gyc = t // nx
    size = ctr[1]
    best = ctr[2]
    by = best // nx
    ax = abs(best - by * nx - gxc)
    ay = abs(by - gyc)
    hbest = max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)
    farena, flidx, ffoff, frest, ffst = fl[0], fl[2], fl[3], fl[4], fl[5]
    tq, tlidx, tcst, tcoff, tccnt, tlst, th_, tvoff, tvcell, tarena = (tf[0], tf[1], tf[2], tf[3], tf[4], tf[5], tf[6],
                                                                      tf[7], tf[8], tf[9])
    tqs, ttc = tq[0], tq[1]
    expanded = 0
    code = EXHAUSTED
    while size > 0:
        if expanded >= budget:
            code = BUDGET
            break
        n = hcell[0]
        size -= 1
        i = _hole_down(hkey, hcell, pos, size)
        _sift_up(hkey, hcell, pos, i, hkey[size], hcell[size])
        closed[n] = 1
        expanded += 1
        if n == t:
            best = n
            code = FOUND
            break
        gn = g[n]
        y = n // nx
        x = n - y * nx
        ax = abs(x - gxc)
        ay = abs(y - gyc)
        hn = max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)
        if hn < hbest:
            hbest = hn
            best = n
        for k in range(8):
            if k == 0:
                dx, dy = -1, -1
            elif k == 1:
                dx, dy = 0, -1
            elif k == 2:
                dx, dy = 1, -1
            elif k == 3:
                dx, dy = 1, 0
            elif k == 4:
                dx, dy = 1, 1
            elif k == 5:
                dx, dy = 0, 1
            elif k == 6:
                dx, dy = -1, 1
            else:
                dx, dy = -1, 0
            mx = x + dx
            my = y + dy
            if mx < 0 or mx >= nx or my < 0 or my >= ny:
                continue
            m = my * nx + mx
            lm = label[m]
            if lm < 0 or cmark[lm] != cstamp:
                continue
            if dx != 0 and dy != 0:
                if blocked[y, mx] or blocked[my, x]:
                    continue
                gm = gn + SQRT2
            else:
                gm = gn + 1.0
            if seen[m] != sstamp:
                seen[m] = sstamp
                closed[m] = 0
                i = size
                size += 1
            elif closed[m] or gm >= g[m] - 1e-12:
                continue  # no re-opening: weighted / guided A* keeps its bound without it
            else:
                i = pos[m]
            ax = abs(mx - gxc)
            ay = abs(my - gyc)
            hm = weight * (max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay))
            if guided == 2:
                hm = max(hm, guide * _portal_estimate(mx + 0.5, my + 0.5, lm, tcomp, gxf, gyf, indptr, pid, portals,
                                                      hp, toward))
            elif guided == 1:
                ddx = max(exit_box[lm, 0] - (mx + 0.5), 0.0, (mx + 0.5) - exit_box[lm, 2])
                ddy = max(exit_box[lm, 1] - (my + 0.5), 0.0, (my + 0.5) - exit_box[lm, 3])
                hm = max(hm, guide * (max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy) + hrest[lm]))
            elif guided == 3:  # (unpacked above: a tuple passed to a helper per cell costs its refcounts)
                if ffst[lm] != cstamp:
                    resolve_field(blocked, label, cmark, cstamp, indptr, tcomp, lm, fl)
                fo = ffoff[lm]
                if fo >= 0:
                    hg = farena[fo + flidx[m]] + frest[lm]
                else:
                    ddx = max(exit_box[lm, 0] - (mx + 0.5), 0.0, (mx + 0.5) - exit_box[lm, 2])
                    ddy = max(exit_box[lm, 1] - (my + 0.5), 0.0, (my + 0.5) - exit_box[lm, 3])
                    hg = max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy) + frest[lm]
                hm = max(hm, guide * hg)
            elif guided == 4 and lm != ttc and tcst[lm] == tqs:
                # the transit guidance's estimate (``hierarchy._transit``): the least field value + H over the
                # component's undominated vertices, in order of H, so the loop ends at the first H above the
                # best (spelt out: a helper called per cell cost ~0.3 us in its arrays' refcounts). The goal's
                # component keeps the octile term: its vertices lie behind a path that ends inside it
                lx = tlidx[m]
                ht = np.inf
                for kk in range(tcoff[lm], tcoff[lm] + tccnt[lm]):
                    v = tlst[kk]
                    hv = th_[v]
                    if hv >= ht:
                        break
                    off = tvoff[v]
                    if off >= 0:
                        d = tarena[off + lx]
                    else:
                        vy = tvcell[v] // nx
                        ddx = abs(tvcell[v] - vy * nx - mx)
                        ddy = abs(vy - my)
                        d = max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy)
                    if d + hv < ht:
                        ht = d + hv
                hm = max(hm, guide * ht)
            fm = gm + hm - 1e-9 * gm
            g[m] = gm
            parent[m] = n
            _sift_up(hkey, hcell, pos, i, fm, m)
    ctr[0] += expanded
    ctr[1] = size
    ctr[2] = best
    return code


@njit(cache=True)
def rekey_open(blocked, label, cmark, cstamp, t, weight, guide, exit_box, hrest, tcomp, indptr, fl, g, pos, hkey,
               hcell, ctr, scratch):
    """Turn a ``corridor_astar`` paused on its budget (``ctr`` its counters) into a ``guided == 3`` one:
    every open cell's key is made again with the fields estimate (``_field_estimate``) and the heap
    rebuilt (``scratch``: room for the open cells). Its closed cells, g values and parents stay, so the
    search goes on from its frontier: call ``corridor_astar`` again with ``guided = 3``."""
    nx = blocked.shape[1]
    gxc = t % nx
    gyc = t // nx
    size = ctr[1]
    for i in range(size):
        scratch[i] = hcell[i]
    for i in range(size):
        m = scratch[i]
        my = m // nx
        mx = m - my * nx
        ax = abs(mx - gxc)
        ay = abs(my - gyc)
        hm = weight * (max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay))
        hm = max(hm, guide * _field_estimate(blocked, label, cmark, cstamp, indptr, tcomp, m, mx + 0.5, my + 0.5,
                                             label[m], fl, exit_box, hrest))
        gm = g[m]
        _sift_up(hkey, hcell, pos, i, gm + hm - 1e-9 * gm, m)


@njit(cache=True)
def trace_cells(parent, s, t, out):
    """Flat cells s -> t along ``parent`` into ``out``; returns the count."""
    k = 0
    n = t
    while True:
        out[k] = n
        k += 1
        if n == s:
            break
        n = parent[n]
    reverse(out, k)
    return k


@njit(cache=True)
def trace_part(parent, s, out, k, kmax):
    """``trace_cells`` in slices: ``out[:k]`` is the chain so far from t back (``out[0] = t``); at most
    ``kmax`` more steps along ``parent``. Returns the new count; the chain reaches s when
    ``out[count - 1] == s`` (goal first: the caller reverses it)."""
    n = out[k - 1]
    end = k + kmax
    while n != s and k < end:
        n = parent[n]
        out[k] = n
        k += 1
    return k


@njit(cache=True)
def reduced_set(fwd, parent, vcomp, route, nroute, goal, beta, indptr, nbr, ring, cmark, stamp, touched, order,
                picks):
    """The transfer (paper 3.4) in one pass: pick ``beta`` open vertices evenly spaced by rank from the
    best key to the worst (the goal skipped) into ``picks``, and mark (``cmark = stamp``) the route's
    components, the components (``vcomp`` of a vertex) on the picks' parent chains and, ``ring`` steps
    out, their neighbours: the reduced graph set. Returns (picks, marked components)."""
    n = 0
    cur = fwd[fwd.shape[0] - 1, 0]
    while cur != -1:
        if cur != goal:
            order[n] = cur
            n += 1
        cur = fwd[cur, 0]
    npk = 0
    if beta > 0 and n <= beta:
        for i in range(n):
            picks[i] = order[i]
        npk = n
    elif beta > 0:
        # the ranks of np.unique(np.round(np.linspace(0, n - 1, beta)))
        step = (n - 1) / (beta - 1) if beta > 1 else 0.0
        last = -1
        for i in range(beta):
            j = n - 1 if (beta > 1 and i == beta - 1) else int(round(i * step))
            if j != last:
                picks[npk] = order[j]
                npk += 1
                last = j
    k = 0
    for i in range(nroute):
        c = route[i]
        if cmark[c] != stamp:
            cmark[c] = stamp
            touched[k] = c
            k += 1
    for i in range(npk):
        v = picks[i]
        while v != -1:  # the whole chain: two crossings of one component can have different parents
            c = vcomp[v]
            if cmark[c] != stamp:
                cmark[c] = stamp
                touched[k] = c
                k += 1
            v = parent[v]
    lo = 0
    for _r in range(ring):
        hi = k
        for i in range(lo, hi):
            c = touched[i]
            for e in range(indptr[c], indptr[c + 1]):
                m = nbr[e]
                if cmark[m] != stamp:
                    cmark[m] = stamp
                    touched[k] = m
                    k += 1
        lo = hi
    return npk, k


@njit(cache=True)
def route_points(route, k, entered, pmx, pmy, gray, comp_chunk, mx, chunk, nx, ny, sx, sy, gx, gy, pts, rects):
    """Generation 1's path and cells: ``pts`` (k + 1, 2) start, the midpoints (``pmx, pmy``) of the
    crossings ``entered``, goal; ``rects`` (k, 4) each component's chunk (x0, y0, w, h). Returns (Grey(P),
    polyline length)."""
    pts[0, 0] = sx
    pts[0, 1] = sy
    for i in range(1, k):
        pp = entered[i]
        pts[i, 0] = pmx[pp]
        pts[i, 1] = pmy[pp]
    pts[k, 0] = gx
    pts[k, 1] = gy
    grey = 1.0
    for i in range(k):
        c = route[i]
        grey *= gray[c]
        ch = comp_chunk[c]
        x0 = (ch % mx) * chunk
        y0 = (ch // mx) * chunk
        rects[i, 0] = x0
        rects[i, 1] = y0
        rects[i, 2] = min(chunk, nx - x0)
        rects[i, 3] = min(chunk, ny - y0)
    length = 0.0
    for i in range(k):
        length += math.hypot(pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1])
    return grey, length


@njit(cache=True)
def cell_points(flat, nx, sx, sy, gx, gy, cells, raw, rects, i0, i1, length):
    """Generation 2's path: ``cells`` (m, 2) the unit cells (ix, iy) of ``flat``, ``raw`` their centres
    with the first and last replaced by the start and goal, ``rects`` (m, 4) the unit cells as
    rectangles; rows ``i0 <= i < i1`` of them (slices in order: a long path between two stop() asks).
    Returns ``length`` plus the polyline length of ``raw`` up to row ``i1 - 1``: over all slices, the
    same sum in the same order as one call (0, m, 0.0)."""
    m = flat.shape[0]
    for i in range(i0, i1):
        y = flat[i] // nx
        x = flat[i] - y * nx
        cells[i, 0] = x
        cells[i, 1] = y
        raw[i, 0] = x + 0.5
        raw[i, 1] = y + 0.5
        rects[i, 0] = x
        rects[i, 1] = y
        rects[i, 2] = 1
        rects[i, 3] = 1
    if i0 == 0:
        raw[0, 0] = sx
        raw[0, 1] = sy
    if i1 == m:
        raw[m - 1, 0] = gx
        raw[m - 1, 1] = gy
    for i in range(max(i0 - 1, 0), i1 - 1):
        length += math.hypot(raw[i + 1, 0] - raw[i, 0], raw[i + 1, 1] - raw[i, 1])
    return length
