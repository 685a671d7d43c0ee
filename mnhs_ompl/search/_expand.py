"""numba steps of the MNHS listing (paper section 2; the fitness of section 5, eq. 4-5) that the leaf-graph
kernel (``search._mnhs``) and the component-graph kernel (``hierarchy._corridor``) share: the key of a vertex
in the three modes, seeding the start (steps 1-3), the key of a generated vertex (step 9), its re-opening
(steps 12-15) and the traced path.

A numba kernel composes only with numba functions, not through a Python facade: these building blocks (and
``_openlist``'s skip list) are what the search package offers kernels of other packages; Python code calls
the facades (``search.mnhs``, ``hierarchy.corridor``).

The two kernels differ in their graphs (leaf neighbours with cell-centre points; components joined by
portals) and in their goal tests, not in these steps. The per-vertex arrays are
``search.vertex_arrays.VertexArrays``: state 0 unseen, 1 open, 2 closed, 3 parked; ``ctr[0]`` is the push
counter (the tie-break of equal keys).
"""
from __future__ import annotations

import math

from numba import njit

from mnhs_ompl.search._openlist import sl_insert, sl_remove

FOUND = 0
EXHAUSTED = 1
BUDGET = 2


@njit(cache=True, inline="always")
def key_of(mode, g, lg, hh, invk, fmax):
    """The key by ``mode``: 0 f = g + h; 1 (g + h) / K + sum(-ln Grey); 2 eq. 5 with
    f_n = min(1, f / f_max)."""
    if mode == 0:
        return g + hh
    if mode == 1:
        return g * invk + lg + hh * invk
    fn = (g + hh) / fmax
    if fn > 1.0:
        fn = 1.0
    return fn * lg + 1.0 - lg


@njit(cache=True)
def seed(s, gray_s, sx, sy, gx, gy, mode, invk, fmax, g, lg, key, parent, state, tie, px, py, fwd, lvl, rng,
         ctr):
    """Open the start vertex ``s`` at point (sx, sy), its grayness ``gray_s``."""
    px[s] = sx
    py[s] = sy
    g[s] = 0.0
    if mode == 2:
        lg[s] = gray_s
    elif mode == 1:
        lg[s] = -math.log(gray_s)
    else:
        lg[s] = 0.0
    key[s] = key_of(mode, 0.0, lg[s], math.hypot(sx - gx, sy - gy), invk, fmax)
    parent[s] = -1
    state[s] = 1
    tie[s] = ctr[0]
    ctr[0] += 1
    sl_insert(fwd, lvl, rng, key, tie, s)


@njit(cache=True, inline="always")
def child_key(mode, lg_n, gray_m, gnew, hh, invk, fmax):
    """(lg, key) of a vertex of grayness ``gray_m`` generated at cost ``gnew`` from a vertex whose summed
    log-grayness is ``lg_n`` (step 9). Steps 10-11 then discard the move when the vertex is already open or
    closed with a key as good or better: ``state[m] != 0 and key[m] <= knew``."""
    if mode == 2:
        lnew = lg_n * gray_m
    elif mode == 1:
        lnew = lg_n - math.log(gray_m)
    else:
        lnew = 0.0
    return lnew, key_of(mode, gnew, lnew, hh, invk, fmax)


# Only for a move that is kept (most generated vertices are discarded by steps 10-11, in the caller: an
# inlined function with array arguments costs a reference count increment and decrement per array and
# call, 12 here, which cost the kernels 45 % of their time when the discard test was inside). Inlined all
# the same: as a call it cost the component route 18 %, inlined 8 % (benchmarks: kernel times, issue 14).
@njit(cache=True, inline="always")
def reopen(n, m, gnew, lnew, knew, qx, qy, park, g, lg, key, parent, state, tie, px, py, fwd, lvl, rng, ctr):
    """Steps 12-15 for vertex ``m`` generated from ``n``: out of open (step 12), then re-opened with
    parent n, cost ``gnew``, point (qx, qy) and the push counter as its tie-break; parked (state 3, not in
    the open list) with ``park``."""
    if state[m] == 1:
        sl_remove(fwd, lvl, key, tie, m)
    g[m] = gnew
    lg[m] = lnew
    key[m] = knew
    parent[m] = n
    px[m] = qx
    py[m] = qy
    tie[m] = ctr[0]
    ctr[0] += 1
    if park:
        state[m] = 3
    else:
        state[m] = 1
        sl_insert(fwd, lvl, rng, key, tie, m)


@njit(cache=True)
def trace(parent, node, out):
    """Write the vertex chain node -> start into ``out`` (reversed: start first); return its length."""
    k = 0
    x = node
    while x != -1 and k < out.shape[0]:
        out[k] = x
        k += 1
        x = parent[x]
    reverse(out, k)
    return k


@njit(cache=True)
def reverse(out, k):
    """Reverse ``out[:k]`` in place (a traced chain is written goal first)."""
    for i in range(k // 2):
        t = out[i]
        out[i] = out[k - 1 - i]
        out[k - 1 - i] = t
