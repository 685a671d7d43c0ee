"""Per-operation costs of the search kernels, timed in numba loops (for ``benchmarks/profile_hmnhs.py``).

The two data structures every MNHS round touches (section 2, steps 5-17): the skip-list open list
(``_openlist``: remove the best vertex and insert one, i.e. one expansion's bookkeeping; the band
selection of one round with five neurons) and the quadtree neighbour walk over a cell map's leaves
(``cells._kernels.neighbors``). They are private kernels; this is their public, measured face.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cells._kernels import neighbors
from mnhs_ompl.search._openlist import new_skiplist, sl_ceiling, sl_first, sl_insert, sl_last, sl_remove

__all__ = ["neighbour_walk_cost", "open_list_costs"]


@njit
def _churn(fwd, lvl, rng, key, tie, n, ops):
    for i in range(n):
        sl_insert(fwd, lvl, rng, key, tie, i)
    t = n
    s = 0
    for k in range(ops):
        f = sl_first(fwd)
        sl_remove(fwd, lvl, key, tie, f)
        key[f] = key[f] + 1.0 + (k % 7) * 0.37
        tie[f] = t
        t += 1
        sl_insert(fwd, lvl, rng, key, tie, f)
        s += f
    return s


@njit
def _bands(fwd, lvl, key, ops):
    s = 0
    for _ in range(ops):
        f = sl_first(fwd)
        last = sl_last(fwd, lvl)
        kmin = key[f]
        wd = (key[last] - kmin) / 5
        for b in range(1, 5):
            s += sl_ceiling(fwd, lvl, key, kmin + b * wd)
    return s


@njit
def _walk(ids, x0, y0, w, h, alive, fc, cx, cy, mx, blocked, mark, out, reps):
    tot = 0
    st = 1
    for _ in range(reps):
        for c in ids:
            st += 1
            tot += neighbors(c, x0, y0, w, h, alive, fc, cx, cy, mx, blocked, mark, st, out)
    return tot


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def open_list_costs(n: int, ops: int = 200_000) -> tuple[float, float]:
    """Nanoseconds per (remove the first + re-insert it) and per band selection (the last + 4 ceilings)
    on an open list of ``n`` vertices with random keys."""
    key = np.random.default_rng(0).random(n + 1) * 1000
    tie = np.arange(n + 1, dtype=np.int64)
    fwd, lvl, rng = new_skiplist(n + 1)
    _churn(fwd, lvl, rng, key.copy(), tie.copy(), 10, 10)  # compile outside the timing
    _bands(fwd, lvl, key, 10)
    fwd, lvl, rng = new_skiplist(n + 1)
    dt, _ = _timed(_churn, fwd, lvl, rng, key, tie, n, ops)
    db, _ = _timed(_bands, fwd, lvl, key, ops)
    return dt / ops * 1e9, db / ops * 1e9


def neighbour_walk_cost(cmap: CellMap, reps: int = 20) -> tuple[float, float]:
    """Nanoseconds per neighbour query of a leaf (every leaf of ``cmap``, ``reps`` times) and the mean
    number of neighbours a leaf has."""
    ids = cmap.leaf_ids()
    mark = np.zeros(cmap.capacity, np.int64)
    out = np.empty(4 * (int(cmap.w.max()) + int(cmap.h.max())) + 16, np.int32)
    args = (cmap.x0, cmap.y0, cmap.w, cmap.h, cmap.alive, cmap.first_child, cmap.chunk[0], cmap.chunk[1],
            cmap.mx, cmap.grid.blocked, mark, out)
    _walk(ids[:10], *args, 1)
    dt, tot = _timed(_walk, ids, *args, reps)
    return dt / (reps * len(ids)) * 1e9, tot / (reps * len(ids))
