"""An exact, independent check of any-angle polylines on a unit grid (never used by the package).

Rule (Moving AI, any-angle): a point may be anywhere in the closed square of a free cell, a segment may
run along the edge between a free and a blocked cell and may graze a blocked cell's corner, but it may
not squeeze through the vertex between two diagonally blocked cells. Arithmetic is exact (``Fraction``
of the float coordinates), so a segment that dips into a blocked cell by 1e-12 is caught.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def _blocked(b: np.ndarray, x: int, y: int) -> bool:
    ny, nx = b.shape
    return not (0 <= x < nx and 0 <= y < ny) or bool(b[y, x])


def _crossings(a: Fraction, d: Fraction) -> list[Fraction]:
    """Parameters t in (0, 1) where a + t d is a whole number."""
    if d == 0:
        return []
    lo, hi = sorted((a, a + d))
    return [(k - a) / d for k in range(math.floor(lo) + 1, math.ceil(hi))]


def _side_cells(b, px: Fraction, py: Fraction, dx: Fraction, dy: Fraction) -> set[tuple[int, int]]:
    """Free cells touching the open piece of segment through midpoint (px, py), direction (dx, dy)."""
    on_x, on_y = px.denominator == 1, py.denominator == 1
    if on_x and on_y:
        raise AssertionError("a piece midpoint cannot be a vertex")
    if on_x:  # along the vertical grid line x = px
        cells = [(int(px) - 1, math.floor(py)), (int(px), math.floor(py))]
    elif on_y:
        cells = [(math.floor(px), int(py) - 1), (math.floor(px), int(py))]
    else:
        cells = [(math.floor(px), math.floor(py))]
    return {c for c in cells if not _blocked(b, *c)}


def _vertex_ok(b, vx: int, vy: int, s_in: set, s_out: set) -> bool:
    """May the path pass the grid vertex (vx, vy) from the free cells s_in to the free cells s_out?"""
    around = [(vx - 1, vy - 1), (vx, vy - 1), (vx, vy), (vx - 1, vy)]  # in cyclic order
    free = [not _blocked(b, *c) for c in around]
    comp = {}
    label = 0
    for i, c in enumerate(around):  # 4-adjacent around the vertex = cyclic neighbours
        if not free[i] or c in comp:
            continue
        stack = [i]
        while stack:
            j = stack.pop()
            if around[j] in comp:
                continue
            comp[around[j]] = label
            stack += [k for k in ((j + 1) % 4, (j - 1) % 4) if free[k] and around[k] not in comp]
        label += 1
    return any(comp.get(c) is not None and comp.get(c) == comp.get(e) for c in s_in for e in s_out)


def polyline_free_exact(blocked: np.ndarray, pts) -> tuple[bool, str]:
    """(ok, why not) for a polyline in grid units (x = column, y = row)."""
    b = np.asarray(blocked, bool)
    P = [(Fraction(float(x)), Fraction(float(y))) for x, y in np.asarray(pts, float)]
    if len(P) == 1:
        P = P * 2
    last_out: set | None = None  # free cells touching the previous segment's last piece
    for (ax, ay), (bx, by) in zip(P[:-1], P[1:]):
        dx, dy = bx - ax, by - ay
        if dx == 0 and dy == 0:
            x, y = ax, ay
            near = {(math.floor(x) - (x.denominator == 1) * i, math.floor(y) - (y.denominator == 1) * j)
                    for i in (0, 1) for j in (0, 1)}
            if all(_blocked(b, *c) for c in near):
                return False, f"point ({float(x)}, {float(y)}) in a blocked cell"
            continue
        ts = sorted({Fraction(0), Fraction(1), *_crossings(ax, dx), *_crossings(ay, dy)})
        pieces = []
        for t0, t1 in zip(ts[:-1], ts[1:]):
            tm = (t0 + t1) / 2
            cells = _side_cells(b, ax + tm * dx, ay + tm * dy, dx, dy)
            if not cells:
                return False, (f"segment ({float(ax)}, {float(ay)})-({float(bx)}, {float(by)}) enters a "
                               f"blocked cell near t={float(tm):.6f}")
            pieces.append((t0, t1, cells))
        # vertices: where the segment starts (joint with the previous one), inside it, and nowhere else
        for k, (t0, _t1, cells) in enumerate(pieces):
            vx, vy = ax + t0 * dx, ay + t0 * dy
            s_in = pieces[k - 1][2] if k else last_out
            if s_in is None or vx.denominator != 1 or vy.denominator != 1:
                continue
            if not _vertex_ok(b, int(vx), int(vy), s_in, cells):
                return False, (f"squeezes through the vertex ({int(vx)}, {int(vy)}) between diagonally "
                               "blocked cells")
        last_out = pieces[-1][2]
    return True, ""
