"""Per-query cost of the quadtree neighbour walk, timed in a numba loop (for ``benchmarks/profile_hmnhs.py``).

Every MNHS expansion asks for the neighbours of a leaf (``_kernels.neighbors``, paper section 3: the
cells sharing an edge or a corner); this is the private kernel's public, measured face.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from mnhs_ompl.cells._kernels import neighbors
from mnhs_ompl.cells.cellmap import CellMap

__all__ = ["neighbour_walk_cost"]


@njit
def _walk(ids, x0, y0, w, h, alive, fc, cx, cy, mx, blocked, mark, out, reps):
    tot = 0
    st = 1
    for _ in range(reps):
        for c in ids:
            st += 1
            tot += neighbors(c, x0, y0, w, h, alive, fc, cx, cy, mx, blocked, mark, st, out)
    return tot


def neighbour_walk_cost(cmap: CellMap, reps: int = 20) -> tuple[float, float]:
    """Nanoseconds per neighbour query of a leaf (every leaf of ``cmap``, ``reps`` times) and the mean
    number of neighbours a leaf has."""
    ids = cmap.leaf_ids()
    out = np.empty(4 * (int(cmap.w.max()) + int(cmap.h.max())) + 16, np.int32)

    def args():  # a fresh stamp array per call: the walk's stamps restart at 1
        return (cmap.x0, cmap.y0, cmap.w, cmap.h, cmap.alive, cmap.first_child, cmap.chunk[0],
                cmap.chunk[1], cmap.mx, cmap.grid.blocked, np.zeros(cmap.capacity, np.int64), out)

    _walk(ids[:10], *args(), 1)  # compile outside the timing
    fresh = args()
    t0 = time.perf_counter()
    tot = _walk(ids, *fresh, reps)
    dt = time.perf_counter() - t0
    return dt / (reps * len(ids)) * 1e9, tot / (reps * len(ids))
