"""Independent plain-Python references for the search tests (never used by the package)."""
from __future__ import annotations

import heapq
import math
from fractions import Fraction

import numpy as np

OFFS = [(-1, -1), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0)]


def dijkstra(blocked: np.ndarray, s, g):
    """8-connected shortest length (diagonal sqrt 2, no corner cutting), or None."""
    ny, nx = blocked.shape
    if blocked[s[1], s[0]] or blocked[g[1], g[0]]:
        return None
    D = np.full(blocked.shape, np.inf)
    D[s[1], s[0]] = 0.0
    pq = [(0.0, s)]
    while pq:
        d, (x, y) = heapq.heappop(pq)
        if d > D[y, x]:
            continue
        if (x, y) == tuple(g):
            return d
        for dx, dy in OFFS:
            X, Y = x + dx, y + dy
            if not (0 <= X < nx and 0 <= Y < ny) or blocked[Y, X]:
                continue
            if dx and dy and (blocked[y, X] or blocked[Y, x]):
                continue
            nd = d + math.hypot(dx, dy)
            if nd < D[Y, X]:
                D[Y, X] = nd
                heapq.heappush(pq, (nd, (X, Y)))
    return None


def point_free(blocked: np.ndarray, x: float, y: float, eps: float = 1e-9) -> bool:
    """Is the point in the closed square of some free cell?"""
    ny, nx = blocked.shape
    xs = {math.floor(x)} | ({round(x) - 1, round(x)} if abs(x - round(x)) < eps else set())
    ys = {math.floor(y)} | ({round(y) - 1, round(y)} if abs(y - round(y)) < eps else set())
    for ix in xs:
        for iy in ys:
            if 0 <= ix < nx and 0 <= iy < ny and not blocked[iy, ix]:
                return True
    return False


def polyline_free_sampled(blocked: np.ndarray, pts, step: float = 0.02) -> bool:
    """Dense-sampling check of a polyline in grid units (independent of the package's exact check)."""
    pts = np.asarray(pts, float)
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(2, int(math.ceil(np.hypot(*(b - a)) / step)) + 1)
        for t in np.linspace(0.0, 1.0, n):
            p = a + t * (b - a)
            if not point_free(blocked, p[0], p[1]):
                return False
    return True


def random_map(rng, ny: int, nx: int, kind: str) -> np.ndarray:
    if kind == "random":
        return rng.random((ny, nx)) < rng.uniform(0.05, 0.4)
    if kind == "blocks":
        b = np.zeros((ny, nx), bool)
        for _ in range(rng.integers(1, 12)):
            x, y = rng.integers(0, nx), rng.integers(0, ny)
            w, h = rng.integers(1, max(2, nx // 3)), rng.integers(1, max(2, ny // 3))
            b[y:y + h, x:x + w] = True
        return b
    if kind == "wall":  # a wall with zero or more narrow gaps (start/goal may be in different parts)
        b = np.zeros((ny, nx), bool)
        x = nx // 2
        b[:, x] = True
        for _ in range(rng.integers(0, 3)):
            b[rng.integers(0, ny), x] = False
        return b
    if kind == "maze":
        from mnhs_ompl.worlds.generate import grid_maze

        return grid_maze(max((ny - 1) // 2, 1), max((nx - 1) // 2, 1), seed=int(rng.integers(1 << 30)))
    raise ValueError(kind)


def mnhs_reference(blocked: np.ndarray, s, g, alpha: int):
    """Plain-Python MNHS on the 8-connected unit grid, written from the paper's listing (section 2).

    Step 5: every round the open list's key range [k_min, k_max] is cut into alpha equal bands; neuron 1
    takes the best vertex, neuron i (i >= 2) the best vertex whose key lies in band i (the last band is
    closed above), a vertex taken once per round. Step 6: stop when a neuron holds the goal. Steps 10-15:
    a move to a vertex already open or closed with an equal or better key is discarded, otherwise the
    vertex is (re-)opened with the new parent, so a closed vertex reached more cheaply is expanded again.
    Ties between equal keys go to the earlier push. Key f = g + h, h Euclidean to the goal (eq. 1).
    Returns (order [row, col] of the last expansion step, expansions before the goal, path length) or None.
    """
    ny, nx = blocked.shape
    gx, gy = g
    key, gcost, tie, state = {}, {}, {}, {}  # state: 1 open, 2 closed
    counter = [0]

    def push(v, gv):
        gcost[v] = gv
        key[v] = gv + math.hypot(v[0] - gx, v[1] - gy)
        tie[v] = counter[0]
        counter[0] += 1
        state[v] = 1

    push(tuple(s), 0.0)
    order = np.zeros(blocked.shape, np.int32)
    step = 0
    while True:
        opened = sorted((v for v, st in state.items() if st == 1), key=lambda v: (key[v], tie[v]))
        if not opened:
            return None
        sel = [opened[0]]
        kmin, kmax = key[opened[0]], key[opened[-1]]
        width = (kmax - kmin) / alpha
        if alpha > 1 and width > 0:
            for b in range(1, alpha):
                lo = kmin + b * width
                inband = [v for v in opened if key[v] >= lo and (b == alpha - 1 or key[v] < lo + width)]
                if inband and inband[0] not in sel:
                    sel.append(inband[0])
        if tuple(g) in sel:
            return order, step, gcost[tuple(g)]
        for n in sel:
            if state.get(n) != 1:
                continue
            state[n] = 2
            step += 1
            order[n[1], n[0]] = step
            x, y = n
            for dx, dy in OFFS:
                X, Y = x + dx, y + dy
                if not (0 <= X < nx and 0 <= Y < ny) or blocked[Y, X]:
                    continue
                if dx and dy and (blocked[y, X] or blocked[Y, x]):
                    continue
                m = (X, Y)
                gm = gcost[n] + math.hypot(dx, dy)
                km = gm + math.hypot(X - gx, Y - gy)
                if m in state and key[m] <= km:
                    continue
                push(m, gm)


# --- exact segment reference (issue 11) ------------------------------------------------------------------
# The free set is F = (union of the closed free cells) minus the pinch vertices (a vertex whose two
# diagonally opposite cells are blocked and the other two free); outside the grid is blocked. A polyline
# is free iff it lies in F. Plain Python with exact fractions (a float is a dyadic rational, so
# Fraction(x) is x exactly): independent of the package's integer cell walk.

def _cell_blocked(blocked: np.ndarray, ix: int, iy: int) -> bool:
    ny, nx = blocked.shape
    return not (0 <= ix < nx and 0 <= iy < ny) or bool(blocked[iy, ix])


def is_pinch(blocked: np.ndarray, vx: int, vy: int) -> bool:
    sw, se = _cell_blocked(blocked, vx - 1, vy - 1), _cell_blocked(blocked, vx, vy - 1)
    nw, ne = _cell_blocked(blocked, vx - 1, vy), _cell_blocked(blocked, vx, vy)
    return (sw and ne and not se and not nw) or (se and nw and not sw and not ne)


def point_in_free_set(blocked: np.ndarray, x: Fraction, y: Fraction) -> bool:
    ny, nx = blocked.shape
    if not (0 <= x <= nx and 0 <= y <= ny):
        return False
    xi, yi = x.denominator == 1, y.denominator == 1
    if xi and yi and is_pinch(blocked, int(x), int(y)):
        return False
    xs = (int(x) - 1, int(x)) if xi else (math.floor(x),)
    ys = (int(y) - 1, int(y)) if yi else (math.floor(y),)
    return any(not _cell_blocked(blocked, ix, iy) for ix in xs for iy in ys)


def segment_free_exact(blocked: np.ndarray, p, q) -> bool:
    """Exact reference: every breakpoint (a crossing of an integer line, or an end) and the midpoint of
    every piece between two breakpoints lie in F. A piece crosses no grid line, so it lies in one open
    cell or on one open edge, where membership in F is constant."""
    px, py, qx, qy = (Fraction(float(v)) for v in (p[0], p[1], q[0], q[1]))
    dx, dy = qx - px, qy - py
    ts = {Fraction(0), Fraction(1)}
    for a, d in ((px, dx), (py, dy)):
        if d != 0:
            lo, hi = min(a, a + d), max(a, a + d)
            for k in range(math.ceil(lo), math.floor(hi) + 1):
                ts.add((k - a) / d)
    ts = sorted(ts)
    pts = [(px + t * dx, py + t * dy) for t in ts]
    pts += [(px + (a + b) / 2 * dx, py + (a + b) / 2 * dy) for a, b in zip(ts[:-1], ts[1:])]
    return all(point_in_free_set(blocked, x, y) for x, y in pts)


def polyline_free_exact(blocked: np.ndarray, pts) -> bool:
    pts = np.asarray(pts, float)
    if len(pts) == 1:
        return point_in_free_set(blocked, Fraction(float(pts[0, 0])), Fraction(float(pts[0, 1])))
    return all(segment_free_exact(blocked, a, b) for a, b in zip(pts[:-1], pts[1:]))
