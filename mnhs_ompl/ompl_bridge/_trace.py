"""numba kernels of ``LazyValidityGrid.trace_obstacles``: one wave of the outline walk per call.

The walk alternates between these kernels and the user's checker (which numba cannot call): ``expand``
lists the unknown cells a wave needs, the grid evaluates them, ``advance`` picks the next wave. Arrays
are the grid's own ``blocked`` / ``known`` (ny x nx bool); ``done`` and ``mark`` are per-walk scratch.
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
