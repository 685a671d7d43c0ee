"""numba kernels of the unit-grid A* baseline (issue 3, part 1): the A* of the paper's sections 2 and 6.

Kernels take flat arrays and scalars only; ``mnhs_ompl.search.astar`` validates inputs, allocates the
arrays and builds the result. Cell (ix, iy) has the flat index ``iy * nx + ix`` (arrays are [iy, ix]).

Conventions (fixed, because MNHS with alpha = 1 must reproduce these expansions one for one):

- Neighbour order, 8-connected: SW, S, SE, E, NE, N, NW, W, i.e. (dx, dy) = (-1,-1), (0,-1), (1,-1),
  (1,0), (1,1), (0,1), (-1,1), (-1,0). 4-connected: S, E, N, W. Straight step cost 1.0, diagonal
  ``SQRT2`` = math.sqrt(2.0). A diagonal step needs both orthogonal neighbours it passes free (no corner
  cutting, the Moving AI rule); cells outside the grid count as blocked.
- Open list: binary min-heap on the key (f, counter); counter starts at 0 for the start node and is
  incremented on every push, so among equal f the node pushed first is popped first (FIFO). An
  option (``lifo``, not the convention) pops the node pushed last first instead.
- Lazy deletion semantics: improving an open node acts as pushing a new entry with a fresh counter and
  skipping the old, stale entry when it would be popped (stale pops are not expansions). The kernel
  realises exactly this with an indexed heap: ``pos[cell]`` is the heap slot of an open cell, and an
  improvement gives the cell's single entry its new key (f_new, fresh counter) and sifts it up (f only
  falls). The live entries and their keys are those of lazy deletion and keys are unique, so the pops,
  and so the expansions, are the same one for one (``tests/test_astar.py`` checks this against a
  ``heapq`` reference with lazy deletion). Why: on the bundled 1000 x 1000 worlds 64-95 % of a lazy
  heap's entries were stale (79 000 entries for 3 900 open cells on "single"); with the indexed heap the
  search ran 1.2-1.4 times faster on three of them (0.9 times on "scatter"). It holds each open cell
  once, so it is sized to the grid once and never grows.
- Generating neighbour m of n with g_new = g(n) + step, f_new = g_new + h(m): if m is open with
  f(m) <= f_new, discard; if m is closed with f(m) <= f_new, discard; otherwise set g, f, parent and
  push m (a closed m is re-opened): steps 10-12 of the paper's listing.
- The search stops when the goal is popped; popping the goal counts as an expansion (the paper's
  figure 8 numbers the goal cell too). ``order[i]`` is the 1-based step of the last expansion of i.

Heuristics (``H_*`` codes, all functions of ax = |x - gx|, ay = |y - gy|):
- octile    ``max(ax, ay) + (SQRT2 - 1) * min(ax, ay)``: the exact shortest-path cost between two cells
  of an obstacle-free 8-connected grid. That cost is a metric d, and for every step n -> m the step
  cost equals d(n, m), so by the triangle inequality h(n) <= c(n, m) + h(m): consistent. Obstacles and
  the corner rule only delete edges, so true costs never fall below d: admissible. With 4-connectivity
  octile <= Manhattan (the free 4-connected metric) and c(n, m) = 1 >= d(n, m), so still consistent.
- euclidean ``sqrt(ax^2 + ay^2)``: a metric with euclid(n, m) = step cost for every unit step (1 or
  sqrt 2), hence consistent by the same argument, and <= octile <= true cost: admissible (weaker).
- manhattan ``ax + ay``: exact for the free 4-connected grid, so consistent there; with 8-connectivity
  it overestimates diagonals (admissible only for 4-connectivity; the result may then be suboptimal).
- zero: Dijkstra.
With a consistent heuristic no closed node is ever improved in exact arithmetic; the re-open branch is
kept because floating-point sums of 1 and sqrt 2 may differ in the last bit, and for manhattan on 8-conn.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

SQRT2 = math.sqrt(2.0)

H_OCTILE = 0
H_EUCLIDEAN = 1
H_MANHATTAN = 2
H_ZERO = 3
H_CHEBYSHEV = 4  # only for the unit-diagonal cost model (see ``astar_kernel``'s ``diag_cost``)

# Cell states. BLOCKED cells are never entered, so blocking and search state share one byte per cell.
UNSEEN = np.uint8(0)
OPEN = np.uint8(1)
CLOSED = np.uint8(2)
BLOCKED = np.uint8(3)

# Offsets in the order of generation (see the module docstring); used by tests and by MNHS.
DX8 = np.array([-1, 0, 1, 1, 1, 0, -1, -1], dtype=np.int64)
DY8 = np.array([-1, -1, -1, 0, 1, 1, 1, 0], dtype=np.int64)
DX4 = np.array([0, 1, 0, -1], dtype=np.int64)
DY4 = np.array([-1, 0, 1, 0], dtype=np.int64)

# Return codes of ``astar_kernel``
FOUND = 0  # the goal was popped
EXHAUSTED = 1  # the open list ran empty: no path
BUDGET = 2  # ``budget`` expansions were made: call again with the same arrays to resume

_IDX_MASK = np.int64(0xFFFFFFFF)
_BIG = np.int64(0x7FFFFFFFFFFFFFFF)
_LIFO_BASE = np.int64(0x7FFFFFFF)


@njit(cache=True)
def heuristic_value(code, ax, ay):
    """h for |dx| = ax, |dy| = ay (non-negative ints) under heuristic ``code``."""
    if code == 0:
        return max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)
    if code == 1:
        return math.sqrt(float(ax * ax + ay * ay))
    if code == 2:
        return float(ax + ay)
    if code == 4:
        return float(max(ax, ay))
    return 0.0


@njit(cache=True)
def _less(a0, a1, b0, b1):
    # Heap keys are pairs (f bits, counter << 32 | cell). The bit pattern of a non-negative float64,
    # read as int64, orders like the float, so comparing the int pairs compares (f, counter).
    # Tie-break: equal f -> smaller counter, i.e. the entry pushed first (FIFO). Counters are unique,
    # so the keys alone fix the order of pops, whatever the heap's internal arrangement.
    # Bitwise & | rather than and/or: no branches to mispredict in the sift loops.
    return (a0 < b0) | ((a0 == b0) & (a1 < b1))


@njit(cache=True)
def tie_key(counter, lifo, cell):
    """Second half of a heap key: FIFO packs ``counter << 32 | cell``; LIFO counts down instead."""
    if lifo:
        return ((_LIFO_BASE - counter) << 32) | cell
    return (counter << 32) | cell


@njit(cache=True)
def _sift_up(heap, pos, i, kf, kk):
    """Move the entry (kf, kk) up from slot ``i`` to its place and record the slots of what it passes."""
    while i > 0:
        p = (i - 1) >> 1
        if _less(kf, kk, heap[2 * p], heap[2 * p + 1]):
            heap[2 * i] = heap[2 * p]
            heap[2 * i + 1] = heap[2 * p + 1]
            pos[heap[2 * i + 1] & _IDX_MASK] = i
            i = p
        else:
            break
    heap[2 * i] = kf
    heap[2 * i + 1] = kk
    pos[kk & _IDX_MASK] = i


@njit(cache=True)
def astar_kernel(state, nx, ny, s, t, conn8, hcode, lifo, record, diag_cost, cut_corners,
                 g, f, parent, pos, heap, order, ctr, budget):
    """A* from flat index s to t over the nx * ny grid whose ``state`` (uint8) is UNSEEN or BLOCKED.

    Resumable: ``ctr`` (int64[4]) holds the scalars of the search, [open-list size, push counter,
    expansions, peak open-list size]; all zeros starts a new search from s. The kernel returns
    ``BUDGET`` after ``budget`` more expansions, with the search saved in the arrays and ``ctr``, so that a
    caller can ask its stop callback between calls (``search.astar``: the time limit of a 16 M-cell map);
    the expansions, and their order, do not depend on the budget. Returns ``FOUND`` or ``EXHAUSTED``
    otherwise.

    ``state`` is updated in place (OPEN, CLOSED). ``g``, ``f``, ``parent``, ``pos`` (nx * ny each) and
    ``heap`` (int64, 2 * (nx * ny + 1)) may be uninitialised: a cell's entries are read only once its
    state is OPEN or CLOSED. ``order`` is written only when ``record``. ``lifo`` reverses the
    tie-break (see ``tie_key``). ``diag_cost`` (SQRT2 for the model above) and ``cut_corners``
    (False) exist so that a benchmark can also solve the cost model of other grid planners (diagonal
    steps of cost 1, corners cut), with H_CHEBYSHEV.

    The heap routines are written out inside this one function on purpose: numba reference-counts
    arrays passed to helper functions (an atomic increment and decrement per call), which in this loop
    cost more than the search itself.
    """
    fb = f.view(np.int64)  # f as int64 bit patterns: the first half of a heap key
    if conn8:
        nk = 8
        dxs = DX8
        dys = DY8
    else:
        nk = 4
        dxs = DX4
        dys = DY4
    offs = dys * nx + dxs
    costs = np.empty(nk, dtype=np.float64)
    for k in range(nk):
        costs[k] = diag_cost if dxs[k] != 0 and dys[k] != 0 else 1.0
    gx = t % nx
    gy = t // nx
    if ctr[1] == 0:  # a new search: the start is the only open node
        sx = s % nx
        sy = s // nx
        g[s] = 0.0
        f[s] = heuristic_value(hcode, abs(sx - gx), abs(sy - gy))
        parent[s] = -1
        state[s] = OPEN
        heap[0] = fb[s]
        heap[1] = tie_key(0, lifo, s)
        pos[s] = 0
        ctr[0] = 1
        ctr[1] = 1
        ctr[2] = 0
        ctr[3] = 1
    size = ctr[0]
    counter = ctr[1]
    expanded = ctr[2]
    peak = ctr[3]
    until = expanded + budget
    while size > 0:
        if expanded >= until:
            ctr[0] = size
            ctr[1] = counter
            ctr[2] = expanded
            ctr[3] = peak
            return BUDGET
        # Pop the minimum. Bottom-up deletion (Floyd): the hole at the root goes down to a leaf along
        # the smaller children (one branch-free comparison per level), then the former last entry
        # is sifted up from there; it usually belongs near the bottom, so this needs about half
        # the comparisons of the textbook sift-down.
        n = heap[1] & _IDX_MASK
        size -= 1
        lf = heap[2 * size]
        lk = heap[2 * size + 1]
        heap[2 * size] = _BIG  # sentinel: a missing right child never wins the comparison
        heap[2 * size + 1] = _BIG
        i = 0
        c = 1
        while c < size:
            c += _less(heap[2 * c + 2], heap[2 * c + 3], heap[2 * c], heap[2 * c + 1])
            heap[2 * i] = heap[2 * c]
            heap[2 * i + 1] = heap[2 * c + 1]
            pos[heap[2 * i + 1] & _IDX_MASK] = i
            i = c
            c = 2 * i + 1
        if size > 0:
            _sift_up(heap, pos, i, lf, lk)

        state[n] = CLOSED
        expanded += 1
        if record:
            order[n] = expanded
        if n == t:
            ctr[0] = size
            ctr[1] = counter
            ctr[2] = expanded
            ctr[3] = peak
            return FOUND
        gn = g[n]
        y = n // nx
        x = n - y * nx
        for k in range(nk):  # the fixed generation order (do not reorder: MNHS reproduces it)
            dx = dxs[k]
            dy = dys[k]
            mx = x + dx
            my = y + dy
            if mx < 0 or mx >= nx or my < 0 or my >= ny:
                continue
            m = n + offs[k]
            sm = state[m]
            if sm == BLOCKED:
                continue
            if (dx != 0 and dy != 0 and not cut_corners
                    and (state[n + dx] == BLOCKED or state[n + dy * nx] == BLOCKED)):
                continue  # no corner cutting
            gm = gn + costs[k]
            fm = gm + heuristic_value(hcode, abs(mx - gx), abs(my - gy))
            if sm != UNSEEN and f[m] <= fm:
                continue  # steps 10-11: already open or closed with an equal or better f
            g[m] = gm
            f[m] = fm
            parent[m] = n
            state[m] = OPEN  # step 12: a closed m is re-opened
            if sm == OPEN:
                # Decrease-key instead of lazy deletion's second entry: f only falls, so the entry
                # moves up, and it takes a fresh counter exactly as the push would.
                i = np.int64(pos[m])
            else:
                i = size
                size += 1
            kf = fb[m]
            kk = tie_key(counter, lifo, m)
            counter += 1
            _sift_up(heap, pos, i, kf, kk)  # kk's low 32 bits are m
        peak = max(peak, size)
    ctr[0] = size
    ctr[1] = counter
    ctr[2] = expanded
    ctr[3] = peak
    return EXHAUSTED


@njit(cache=True)
def trace_part(parent, s, out, st, budget):
    """The walk back from the goal: the cells from st[1] towards s along ``parent`` into out[st[0]:]
    (goal first), at most ``budget`` of them; st = (cells written, next cell), which it updates. True
    once s is written. Each step is a cache miss on a large map (a 4000^2 maze's path of 2 x 10^5 cells
    took ~35 ms in one call), so a time-limited search traces in slices, asking stop() between them."""
    k = st[0]
    n = st[1]
    for _ in range(budget):
        out[k] = n
        k += 1
        if n == s:
            st[0] = k
            st[1] = n
            return True
        n = parent[n]
    st[0] = k
    st[1] = n
    return False


@njit(cache=True)
def path_cells(chain, k, nx, diag_cost):
    """Cells (ix, iy) of the traced chain ``chain[:k]`` (goal first: ``trace_part``) from s to the goal,
    and the sum of their step costs, added from s."""
    cells = np.empty((k, 2), dtype=np.int64)
    for i in range(k):
        n = chain[k - 1 - i]
        cells[i, 0] = n % nx
        cells[i, 1] = n // nx
    length = 0.0
    for i in range(1, k):
        if cells[i, 0] != cells[i - 1, 0] and cells[i, 1] != cells[i - 1, 1]:
            length += diag_cost
        else:
            length += 1.0
    return cells, length
