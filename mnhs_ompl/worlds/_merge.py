"""numba kernel behind ``mnhs_ompl.worlds.merge``: greedy maximal rectangles of blocked cells."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def greedy_rectangles(blocked):
    """Cover the True cells of ``blocked[iy, ix]`` with disjoint axis-aligned rectangles.

    Rows are scanned from ``iy = 0`` upwards and left to right. At the first blocked cell not yet
    covered, the rectangle takes the longest run of uncovered blocked cells in that row, then grows
    upwards while the whole run is blocked and uncovered in the next row. Returns ``(k, 4)`` int32 rows
    ``(ix, iy, w, h)``.
    """
    ny, nx = blocked.shape
    used = np.zeros((ny, nx), np.bool_)
    cap = 64
    out = np.empty((cap, 4), np.int32)
    k = 0
    for iy in range(ny):
        ix = 0
        while ix < nx:
            if not blocked[iy, ix] or used[iy, ix]:
                ix += 1
                continue
            w = 1
            while ix + w < nx and blocked[iy, ix + w] and not used[iy, ix + w]:
                w += 1
            h = 1
            while iy + h < ny:
                ok = True
                for x in range(ix, ix + w):
                    if not blocked[iy + h, x] or used[iy + h, x]:
                        ok = False
                        break
                if not ok:
                    break
                h += 1
            for y in range(iy, iy + h):
                for x in range(ix, ix + w):
                    used[y, x] = True
            if k == cap:
                bigger = np.empty((2 * cap, 4), np.int32)
                # element by element: a slice assignment makes numba compile its shape-mismatch error
                # path (string formatting), 5.7 of the 7.1 s CPU a cold `mnhs worlds X.map` took
                for r in range(cap):
                    for c in range(4):
                        bigger[r, c] = out[r, c]
                out = bigger
                cap *= 2
            out[k, 0] = ix
            out[k, 1] = iy
            out[k, 2] = w
            out[k, 3] = h
            k += 1
            ix += w
    return out[:k].copy()
