"""numba kernel of ``proof``: 8-connected flood fill over the cells that are not certainly blocked."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def reaches(blocked, sx, sy, gx, gy):
    """True when cell (gx, gy) is 8-connected to (sx, sy) through cells with ``blocked`` False.

    Diagonal moves are allowed even between two blocked cells: a looser connectivity than any path can
    have, which is what makes "not reached" a proof."""
    ny, nx = blocked.shape
    if blocked[sy, sx] or blocked[gy, gx]:
        return False
    seen = np.zeros((ny, nx), np.bool_)
    stack = np.empty(ny * nx, np.int64)
    top = 0
    stack[top] = sy * nx + sx
    top += 1
    seen[sy, sx] = True
    while top > 0:
        top -= 1
        c = stack[top]
        y = c // nx
        x = c - y * nx
        if x == gx and y == gy:
            return True
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                xx = x + dx
                yy = y + dy
                if 0 <= xx < nx and 0 <= yy < ny and not seen[yy, xx] and not blocked[yy, xx]:
                    seen[yy, xx] = True
                    stack[top] = yy * nx + xx
                    top += 1
    return False
