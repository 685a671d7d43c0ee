"""numba kernels of ``LazyValidityGrid``: the outline walk of ``trace_obstacles``, one wave per call, and
the bookkeeping of an evaluation (``record``).

The walk alternates between ``wave`` and the user's checker (which numba cannot call): ``wave`` picks the
next front from the neighbours the last wave listed (``advance``, after the grid evaluated the unknown
ones) and lists the front's neighbours, unknown ones first (``expand``). One kernel call per wave: the
walk is thousands of short waves on a large grid, where every extra numpy call per wave cost more than
the checker's calls (door: 1154 checker calls in 167 waves). Arrays are the grid's own ``blocked`` /
``known`` (ny x nx bool); ``done`` and ``mark`` are per-walk scratch.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hit_table(hx, hy, ny, nx):
    """Summed-area table (ny+1 x nx+1) of the cells (hx[k], hy[k]): the walk's allowed region is read
    from it (a cell is allowed when a hit lies within the radius, Chebyshev)."""
    t = np.zeros((ny + 1, nx + 1), np.int32)
    for k in range(hx.size):
        t[hy[k] + 1, hx[k] + 1] = 1
    for y in range(1, ny + 1):
        run = 0
        for x in range(1, nx + 1):
            run += t[y, x]
            t[y, x] = t[y - 1, x] + run
    return t


@njit(cache=True)
def expand(fx, fy, known, done, hits, radius, mark, stamp, nx_out, ny_out):
    """Mark the wave (fx, fy) done; write its allowed in-grid 8-neighbours, each once, to nx_out /
    ny_out. Returns (number of neighbours, number of them still unknown: they come first)."""
    ny, nx = known.shape
    for k in range(fx.size):
        done[fy[k], fx[k]] = True
    n = 0
    for k in range(fx.size):
        x = fx[k]
        y = fy[k]
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                if dx == 0 and dy == 0:
                    continue
                xx = x + dx
                yy = y + dy
                if xx < 0 or yy < 0 or xx >= nx or yy >= ny or mark[yy, xx] == stamp:
                    continue
                x0 = max(xx - radius, 0)
                y0 = max(yy - radius, 0)
                x1 = min(xx + radius + 1, nx)
                y1 = min(yy + radius + 1, ny)
                if hits[y1, x1] - hits[y0, x1] - hits[y1, x0] + hits[y0, x0] == 0:
                    continue
                mark[yy, xx] = stamp
                nx_out[n] = xx
                ny_out[n] = yy
                n += 1
    # unknown ones first, so the caller evaluates a prefix
    u = 0
    for k in range(n):
        if not known[ny_out[k], nx_out[k]]:
            nx_out[u], nx_out[k] = nx_out[k], nx_out[u]
            ny_out[u], ny_out[k] = ny_out[k], ny_out[u]
            u += 1
    return n, u


@njit(cache=True)
def advance(cx, cy, n, blocked, known, done, fx, fy):
    """The next wave from the neighbours (cx, cy)[:n]: blocked cells not done yet that have a known free
    8-neighbour (outline cells). A blocked cell whose 8-neighbours are all known and blocked is done
    (inside); one with unknown neighbours stays undecided, so that a later wave that learns its free
    neighbour takes it (the walk turns convex corners instead of stopping there). Returns the size."""
    ny, nx = blocked.shape
    m = 0
    for k in range(n):
        x = cx[k]
        y = cy[k]
        if not blocked[y, x] or done[y, x]:
            continue
        edge = False
        unknown = False
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                xx = x + dx
                yy = y + dy
                if 0 <= xx < nx and 0 <= yy < ny:
                    if not known[yy, xx]:
                        unknown = True
                    elif not blocked[yy, xx]:
                        edge = True
        if edge:
            fx[m] = x
            fy[m] = y
            m += 1
        elif not unknown:
            done[y, x] = True
    return m


@njit(cache=True)
def wave(cx, cy, n, blocked, known, done, hits, radius, mark, stamp):
    """``advance`` from the neighbours (cx, cy)[:n] (all known now), then ``expand`` the front it picks.
    Returns (neighbours x, y (new arrays), their number, how many of them are unknown: they come first);
    0 neighbours: the walk is over."""
    fx = np.empty(max(n, 1), np.int64)
    fy = np.empty(max(n, 1), np.int64)
    m = advance(cx, cy, n, blocked, known, done, fx, fy)
    ox = np.empty(8 * m, np.int64)
    oy = np.empty(8 * m, np.int64)
    if m == 0:
        return ox, oy, 0, 0
    k, u = expand(fx[:m], fy[:m], known, done, hits, radius, mark, stamp, ox, oy)
    return ox, oy, k, u


@njit(cache=True)
def eligible(cx, cy, u, known, blocked):
    """Of the neighbours (cx, cy)[:u], move the still unknown ones to the front and, first among them,
    those with a known free 8-neighbour (the only ones the walk evaluates: the outline of the free
    region it follows and its free layer; the obstacle's inner cells never get such a neighbour).
    Returns (how many are eligible, how many are still unknown)."""
    ny, nx = known.shape
    m = 0
    for k in range(u):
        if not known[cy[k], cx[k]]:
            cx[m], cx[k] = cx[k], cx[m]
            cy[m], cy[k] = cy[k], cy[m]
            m += 1
    e = 0
    for k in range(m):
        x = cx[k]
        y = cy[k]
        ok = False
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                xx = x + dx
                yy = y + dy
                if 0 <= xx < nx and 0 <= yy < ny and known[yy, xx] and not blocked[yy, xx]:
                    ok = True
        if ok:
            cx[e], cx[k] = cx[k], cx[e]
            cy[e], cy[k] = cy[k], cy[e]
            e += 1
    return e, m


@njit(cache=True)
def record(blocked, known, ix, iy, b):
    """Write evaluated cells (ix[k], iy[k]) -> blocked b[k], known. Returns (lowest row written, lowest
    row of a blocked cell written; the grid's row count when none), for the summed-area tables."""
    ny = known.shape[0]
    row = ny
    brow = ny
    for k in range(b.size):
        y = iy[k]
        known[y, ix[k]] = True
        blocked[y, ix[k]] = b[k]
        if y < row:
            row = y
        if b[k] and y < brow:
            brow = y
    return row, brow
