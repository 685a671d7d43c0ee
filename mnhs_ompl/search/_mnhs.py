"""numba kernel of MNHS over the leaf graph of a CellMap (paper section 2; fitness of section 5).

One kernel serves four uses: flat MNHS (alpha neurons), A* (alpha = 1), the hierarchy's generation
search and its *local A* over the reduced graph set* (section 3.4: ``restrict`` with a vertex mask; a
vertex outside the mask is generated and costed but *parked*, not expanded, and becomes an open vertex of
the next generation).

Priority ("key") by ``mode``:
- 0 distance: f = g + h (A*/MNHS of section 2; g and h Euclidean between vertex points)
- 1 log fitness (default): g/K + sum(-ln Grey(p_i)) + h/K. This orders vertices exactly as eq. 5 does
  when f is normalised by f_n = 1 - exp(-f/K): C = f_n Grey(P) + 1 - Grey(P) = 1 - exp(-(f/K - ln Grey(P))),
  a monotone function of the additive cost, so the discard rule of steps 10-11 stays sound.
- 2 literal eq. 5: f_n = min(1, (g + h) / f_max), C = f_n Grey(P) + (1 - Grey(P)), Grey(P) = prod Grey.
Vertex points are cell centres, except the start and goal leaves, whose points are the start and goal.

State per vertex: 0 unseen, 1 open, 2 closed, 3 parked. ``ctr``: [push counter, expansion step,
expansions, neighbour stamp]. Return codes: 0 goal popped, 1 open list exhausted, 2 round budget spent.
"""
from __future__ import annotations

import math

from numba import njit

from mnhs_ompl.cells._kernels import neighbors
from mnhs_ompl.search._openlist import sl_first, sl_insert, sl_neurons, sl_remove

FOUND = 0
EXHAUSTED = 1
BUDGET = 2


@njit(cache=True, inline="always")
def _point(m, x0, y0, w, h, start_leaf, goal_leaf, sx, sy, gx, gy):
    if m == start_leaf:
        return sx, sy
    if m == goal_leaf:
        return gx, gy
    return x0[m] + 0.5 * w[m], y0[m] + 0.5 * h[m]


@njit(cache=True, inline="always")
def _key(mode, g, lg, hh, invk, fmax):
    if mode == 0:
        return g + hh
    if mode == 1:
        return g * invk + lg + hh * invk
    fn = (g + hh) / fmax
    if fn > 1.0:
        fn = 1.0
    return fn * lg + 1.0 - lg


@njit(cache=True)
def init_start(start_leaf, x0, y0, w, h, gray, goal_leaf, sx, sy, gx, gy, mode, invk, fmax,
               g, lg, key, parent, state, tie, px, py, fwd, lvl, rng, ctr):
    px[start_leaf] = sx
    py[start_leaf] = sy
    g[start_leaf] = 0.0
    if mode == 2:
        lg[start_leaf] = gray[start_leaf]
    elif mode == 1:
        lg[start_leaf] = -math.log(gray[start_leaf])
    else:
        lg[start_leaf] = 0.0
    hh = math.hypot(sx - gx, sy - gy)
    key[start_leaf] = _key(mode, 0.0, lg[start_leaf], hh, invk, fmax)
    parent[start_leaf] = -1
    state[start_leaf] = 1
    tie[start_leaf] = ctr[0]
    ctr[0] += 1
    sl_insert(fwd, lvl, rng, key, tie, start_leaf)


@njit(cache=True)
def unpark(n, state, key, tie, fwd, lvl, rng):
    """Parked vertices (generated outside the reduced set) become ordinary open vertices."""
    k = 0
    for m in range(n):
        if state[m] == 3:
            state[m] = 1
            sl_insert(fwd, lvl, rng, key, tie, m)
            k += 1
    return k


@njit(cache=True)
def run(x0, y0, w, h, gray, alive, first_child, cx, cy, mx, blocked, mark, start_leaf, goal_leaf, sx, sy, gx, gy, alpha, mode,
        invk, fmax, restrict, mask, max_rounds,
        g, lg, key, parent, state, tie, px, py, order, fwd, lvl, rng, ctr, nbuf, sel):
    rounds = 0
    while True:
        first = sl_first(fwd)
        if first == -1:
            return EXHAUSTED
        if rounds >= max_rounds:
            return BUDGET
        rounds += 1
        # step 5: n1 is the best vertex; n2..n_alpha are the best of the other alpha-1 equal cost bands
        ns = sl_neurons(fwd, lvl, key, first, alpha, sel)
        # step 6: stop when any neuron holds the goal
        for t in range(ns):
            if sel[t] == goal_leaf:
                if restrict:
                    # the local A* of a transfer does not pass a goal vertex as closed
                    sl_remove(fwd, lvl, key, tie, goal_leaf)
                    state[goal_leaf] = 3
                    sel[t] = -1
                else:
                    return FOUND
        for t in range(ns):
            n = sel[t]
            if n == -1 or state[n] != 1:
                continue
            # steps 16-17
            sl_remove(fwd, lvl, key, tie, n)
            state[n] = 2
            ctr[1] += 1
            ctr[2] += 1
            order[n] = ctr[1]
            ctr[3] += 1
            k = neighbors(n, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, ctr[3], nbuf)
            pxn = px[n]
            pyn = py[n]
            for j in range(k):
                m = nbuf[j]
                gm = gray[m]
                if gm <= 0.0:
                    continue  # fully blocked cells are not entered
                qx, qy = _point(m, x0, y0, w, h, start_leaf, goal_leaf, sx, sy, gx, gy)
                gnew = g[n] + math.hypot(qx - pxn, qy - pyn)
                if mode == 2:
                    lnew = lg[n] * gm
                elif mode == 1:
                    lnew = lg[n] - math.log(gm)
                else:
                    lnew = 0.0
                hh = math.hypot(qx - gx, qy - gy)
                knew = _key(mode, gnew, lnew, hh, invk, fmax)
                st = state[m]
                # steps 10-11: discard a move to a vertex already open or closed that is as good or better
                if st != 0 and key[m] <= knew:
                    continue
                # step 12: delete m from open and closed
                if st == 1:
                    sl_remove(fwd, lvl, key, tie, m)
                # steps 13-15
                g[m] = gnew
                lg[m] = lnew
                key[m] = knew
                parent[m] = n
                px[m] = qx
                py[m] = qy
                tie[m] = ctr[0]
                ctr[0] += 1
                if restrict and mask[m] == 0:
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
    for i in range(k // 2):
        t = out[i]
        out[i] = out[k - 1 - i]
        out[k - 1 - i] = t
    return k
