"""Independent plain-Python references for the search tests (never used by the package)."""
from __future__ import annotations

import heapq
import math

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
        from mnhs_ompl.experiments import grid_maze

        return grid_maze(max((ny - 1) // 2, 1), max((nx - 1) // 2, 1), seed=int(rng.integers(1 << 30)))
    raise ValueError(kind)
