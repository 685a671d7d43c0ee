"""numba skip list used as the MNHS open list (paper section 2, step 5).

MNHS needs, every round, the overall best node, the worst key (to split the cost range into alpha equal
bands) and "the best node with key >= a" for each band's lower bound a. A binary heap answers only the
first; a skip list ordered by (key, tie) answers all three in O(log n) expected time with plain arrays,
which numba compiles well (no recursion, no object nodes, no rebalancing). Node ids are the search-graph
vertex ids, so every vertex has at most one entry and removal needs no handle. Row ``head`` (= capacity)
of ``fwd`` is the list head; -1 is nil. ``tie`` is a push counter: among equal keys the earlier push
comes first (FIFO), exactly as a binary heap keyed on (f, counter) would order them.
"""
from __future__ import annotations

import numpy as np
from numba import njit

LEVELS = 24
#: the xorshift state of a new list (any non-zero value; fixed, so searches are reproducible)
RNG_SEED = 0x9E3779B97F4A7C15 & 0x7FFFFFFFFFFFFFFF


def new_skiplist(cap: int):
    """Arrays of an empty skip list over vertex ids 0..cap-1: (fwd, lvl, rng).

    ``rng[0]`` is the xorshift state; ``rng[1:]`` is scratch space for the insert path (kept here so
    that an insert allocates nothing).

    Only the head row is initialised: a vertex's row is written in full by ``sl_insert`` before anything
    reads it, so the rows of vertices never inserted cost no memory (the pages are never touched). On a
    16 M-cell unit grid filling every row took seconds and 1.5 GB before flat MNHS's first expansion.
    """
    fwd = np.empty((cap + 1, LEVELS), np.int32)
    fwd[cap, :] = -1
    lvl = np.zeros(cap + 1, np.int8)
    rng = np.zeros(LEVELS + 1, np.int64)
    rng[0] = RNG_SEED
    return fwd, lvl, rng


@njit(cache=True, inline="always")
def _less(key, tie, a, b):
    ka = key[a]
    kb = key[b]
    return ka < kb or (ka == kb and tie[a] < tie[b])


@njit(cache=True, inline="always")
def _random_level(rng):
    x = rng[0]
    x ^= (x << 13) & 0x7FFFFFFFFFFFFFFF
    x ^= x >> 7
    x ^= (x << 17) & 0x7FFFFFFFFFFFFFFF
    x &= 0x7FFFFFFFFFFFFFFF
    if x == 0:
        x = 88172645463325252
    rng[0] = x
    lv = 1
    while lv < LEVELS and (x & 1) == 1:
        lv += 1
        x >>= 1
    return lv


@njit(cache=True, inline="always")
def sl_insert(fwd, lvl, rng, key, tie, x):
    head = fwd.shape[0] - 1
    h = _random_level(rng)
    if h > lvl[head]:
        lvl[head] = h  # the head's level is the highest level in use: searches start there
    cur = head
    for lv in range(lvl[head] - 1, -1, -1):
        nxt = fwd[cur, lv]
        while nxt != -1 and _less(key, tie, nxt, x):
            cur = nxt
            nxt = fwd[cur, lv]
        rng[1 + lv] = cur
    for lv in range(h):
        u = rng[1 + lv]
        fwd[x, lv] = fwd[u, lv]
        fwd[u, lv] = x
    for lv in range(h, LEVELS):
        fwd[x, lv] = -1
    lvl[x] = h


@njit(cache=True, inline="always")
def sl_remove(fwd, lvl, key, tie, x):
    head = fwd.shape[0] - 1
    cur = head
    for lv in range(lvl[head] - 1, -1, -1):
        nxt = fwd[cur, lv]
        while nxt != -1 and nxt != x and _less(key, tie, nxt, x):
            cur = nxt
            nxt = fwd[cur, lv]
        if lv < lvl[x] and fwd[cur, lv] == x:
            fwd[cur, lv] = fwd[x, lv]
    lvl[x] = 0


@njit(cache=True, inline="always")
def sl_first(fwd):
    return fwd[fwd.shape[0] - 1, 0]


@njit(cache=True, inline="always")
def sl_last(fwd, lvl):
    cur = fwd.shape[0] - 1
    for lv in range(lvl[cur] - 1, -1, -1):
        nxt = fwd[cur, lv]
        while nxt != -1:
            cur = nxt
            nxt = fwd[cur, lv]
    if cur == fwd.shape[0] - 1:
        return -1
    return cur


@njit(cache=True, inline="always")
def sl_ceiling(fwd, lvl, key, a):
    """First vertex with key >= a (or -1)."""
    cur = fwd.shape[0] - 1
    for lv in range(lvl[cur] - 1, -1, -1):
        nxt = fwd[cur, lv]
        while nxt != -1 and key[nxt] < a:
            cur = nxt
            nxt = fwd[cur, lv]
    return fwd[cur, 0]


@njit(cache=True)
def sl_to_array(fwd, out):
    """Write the vertices in key order into ``out``; return how many."""
    n = 0
    cur = fwd[fwd.shape[0] - 1, 0]
    while cur != -1:
        out[n] = cur
        n += 1
        cur = fwd[cur, 0]
    return n


@njit(cache=True)
def sl_neurons(fwd, lvl, key, alpha, sel):
    """MNHS step 5 (paper section 2): ``sel[0]`` = the best vertex; then for each of the other alpha - 1
    equal cost bands of [k_min, k_max] the best vertex lying in that band (a band whose best key falls in
    a later band is empty; a vertex already selected is not taken twice). Returns the number of neurons
    selected: 0 when the list is empty."""
    first = sl_first(fwd)
    if first == -1:
        return 0
    ns = 1
    sel[0] = first
    if alpha > 1:
        last = sl_last(fwd, lvl)
        kmin = key[first]
        kmax = key[last]
        width = (kmax - kmin) / alpha
        if width > 0.0:
            for b in range(1, alpha):
                lo = kmin + b * width
                x = sl_ceiling(fwd, lvl, key, lo)
                if x == -1:
                    break
                if b < alpha - 1 and key[x] >= lo + width:
                    continue
                dup = False
                for q in range(ns):
                    if sel[q] == x:
                        dup = True
                if not dup:
                    sel[ns] = x
                    ns += 1
    return ns
