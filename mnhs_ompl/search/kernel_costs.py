"""Per-operation costs of the MNHS open list, timed in numba loops (for ``benchmarks/profile_hmnhs.py``).

The skip-list open list (``_openlist``, section 2 step 5) that every MNHS round touches: remove the best
vertex and insert one (one expansion's bookkeeping) and the band selection of one round with five neurons.
The list is a private kernel; this is its public, measured face (the neighbour walk's is
``mnhs_ompl.cells.kernel_costs``).
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from mnhs_ompl.search._openlist import new_skiplist, sl_ceiling, sl_first, sl_insert, sl_last, sl_remove

__all__ = ["open_list_costs"]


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
