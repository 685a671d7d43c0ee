"""numba kernels for path geometry on the unit C-space grid: exact segment check, shortcutting.

A point is collision-free when it lies in the closed square of some free C-space cell (the C-space
rasterisation guarantees clearance >= the inflation radius there). A segment is free when every point
is, and it does not pass through a grid vertex diagonally between two blocked cells (the Moving AI
no-corner-cutting rule, which also keeps point agents from squeezing through touching corners).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS = 1e-9


@njit(cache=True)
def _blocked(blocked, ix, iy):
    ny, nx = blocked.shape
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return True
    return blocked[iy, ix]


@njit(cache=True)
def _point_free(blocked, x, y):
    """Is (x, y) in the closure of a free cell?"""
    fx = math.floor(x)
    fy = math.floor(y)
    onx = abs(x - round(x)) < EPS
    ony = abs(y - round(y)) < EPS
    xs0 = int(round(x)) - 1 if onx else int(fx)
    xs1 = int(round(x)) if onx else int(fx)
    ys0 = int(round(y)) - 1 if ony else int(fy)
    ys1 = int(round(y)) if ony else int(fy)
    for ix in range(xs0, xs1 + 1):
        for iy in range(ys0, ys1 + 1):
            if not _blocked(blocked, ix, iy):
                return True
    return False


@njit(cache=True)
def segment_free(blocked, x0, y0, x1, y1):
    ny, nx = blocked.shape
    if (x0 < -EPS or y0 < -EPS or x1 < -EPS or y1 < -EPS or x0 > nx + EPS or x1 > nx + EPS
            or y0 > ny + EPS or y1 > ny + EPS):
        return False
    dx = x1 - x0
    dy = y1 - y0
    if abs(dx) < EPS and abs(dy) < EPS:
        return _point_free(blocked, x0, y0)
    # breakpoints: parameters where the segment crosses integer x or integer y
    if abs(dx) >= EPS:
        sx = 1 if dx > 0 else -1
        kx = math.floor(x0) + 1 if dx > 0 else math.ceil(x0) - 1
        tx = (kx - x0) / dx
        stx = 1.0 / abs(dx)
    else:
        sx = 0
        tx = 2.0
        stx = 0.0
    if abs(dy) >= EPS:
        sy = 1 if dy > 0 else -1
        ky = math.floor(y0) + 1 if dy > 0 else math.ceil(y0) - 1
        ty = (ky - y0) / dy
        sty = 1.0 / abs(dy)
    else:
        sy = 0
        ty = 2.0
        sty = 0.0
    t_prev = 0.0
    while True:
        t_next = min(tx, ty, 1.0)
        if t_next - t_prev > 1e-12:
            tm = 0.5 * (t_prev + t_next)
            if not _point_free(blocked, x0 + tm * dx, y0 + tm * dy):
                return False
        if t_next >= 1.0:
            break
        if abs(tx - ty) < 1e-12 and sx != 0 and sy != 0:
            # through a grid vertex transversally: the two side cells must not both be blocked
            vx = int(round(x0 + tx * dx))
            vy = int(round(y0 + tx * dy))
            ax = vx if sx > 0 else vx - 1  # quadrant (+sx, -sy)
            ay = vy - 1 if sy > 0 else vy
            bx = vx - 1 if sx > 0 else vx  # quadrant (-sx, +sy)
            by = vy if sy > 0 else vy - 1
            if _blocked(blocked, ax, ay) and _blocked(blocked, bx, by):
                return False
            tx += stx
            ty += sty
        elif tx < ty:
            tx += stx
        else:
            ty += sty
        t_prev = t_next
    return True


@njit(cache=True)
def polyline_free(blocked, pts):
    for i in range(pts.shape[0] - 1):
        if not segment_free(blocked, pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1]):
            return False
    return True


@njit(cache=True)
def shortcut(blocked, pts, keep):
    """Greedy line-of-sight shortening: from each kept point jump to the farthest visible point."""
    n = pts.shape[0]
    k = 0
    i = 0
    keep[k] = 0
    k += 1
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not segment_free(blocked, pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1]):
            j -= 1
        keep[k] = j
        k += 1
        i = j
    return k


@njit(cache=True)
def tighten(blocked, pts, passes, steps, min_gain):
    """Pull a free polyline taut: at each interior vertex cut the corner as deep as the grid allows.

    The vertex v between u and w is replaced by a = v + t(u - v) and b = v + t(w - v) for the largest
    t in [0, 1] (binary search) with a-b free; a-u and b-w are parts of free segments, so the result stays
    free. t = 1 drops v. Repeated passes converge towards the shortest path of the same homotopy class.
    """
    cur = pts.copy()
    for _ in range(passes):
        n = cur.shape[0]
        if n <= 2:
            break
        out = np.empty((2 * n, 2))
        out[0] = cur[0]
        k = 1
        gained = 0.0
        for i in range(1, n - 1):
            ux = out[k - 1, 0]
            uy = out[k - 1, 1]
            vx = cur[i, 0]
            vy = cur[i, 1]
            wx = cur[i + 1, 0]
            wy = cur[i + 1, 1]
            if segment_free(blocked, ux, uy, wx, wy):
                gained += math.hypot(vx - ux, vy - uy) + math.hypot(wx - vx, wy - vy) - math.hypot(wx - ux, wy - uy)
                continue
            lo = 0.0
            hi = 1.0
            for _s in range(steps):
                mid = 0.5 * (lo + hi)
                if segment_free(blocked, vx + mid * (ux - vx), vy + mid * (uy - vy), vx + mid * (wx - vx),
                                vy + mid * (wy - vy)):
                    lo = mid
                else:
                    hi = mid
            ax = vx + lo * (ux - vx)
            ay = vy + lo * (uy - vy)
            bx = vx + lo * (wx - vx)
            by = vy + lo * (wy - vy)
            g = math.hypot(vx - ax, vy - ay) + math.hypot(bx - vx, by - vy) - math.hypot(bx - ax, by - ay)
            if g > min_gain:
                out[k, 0] = ax
                out[k, 1] = ay
                out[k + 1, 0] = bx
                out[k + 1, 1] = by
                k += 2
                gained += g
            else:
                out[k, 0] = vx
                out[k, 1] = vy
                k += 1
        out[k] = cur[n - 1]
        k += 1
        cur = out[:k].copy()
        if gained < min_gain:
            break
    return cur
