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
from mnhs_ompl.search._expand import BUDGET, EXHAUSTED, FOUND, child_key, reopen, seed, trace
from mnhs_ompl.search._openlist import sl_first, sl_insert, sl_neurons, sl_remove


@njit(cache=True, inline="always")
def _point(m, x0, y0, w, h, start_leaf, goal_leaf, sx, sy, gx, gy):
    if m == start_leaf:
        return sx, sy
    if m == goal_leaf:
        return gx, gy
    return x0[m] + 0.5 * w[m], y0[m] + 0.5 * h[m]


@njit(cache=True)
def init_start(start_leaf, x0, y0, w, h, gray, goal_leaf, sx, sy, gx, gy, mode, invk, fmax,
               g, lg, key, parent, state, tie, px, py, fwd, lvl, rng, ctr):
    seed(start_leaf, gray[start_leaf], sx, sy, gx, gy, mode, invk, fmax, g, lg, key, parent, state, tie, px, py,
         fwd, lvl, rng, ctr)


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
    for _ in range(max_rounds):
        # step 5: n1 is the best vertex; n2..n_alpha are the best of the other alpha-1 equal cost bands
        ns = sl_neurons(fwd, lvl, key, alpha, sel)
        if ns == 0:
            return EXHAUSTED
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
                lnew, knew = child_key(mode, lg[n], gm, gnew, math.hypot(qx - gx, qy - gy), invk, fmax)
                # steps 10-11: discard a move to a vertex already open or closed that is as good or better
                if state[m] != 0 and key[m] <= knew:
                    continue
                # steps 12-15; outside the reduced set of a transfer's local A* the vertex is parked
                park = restrict and mask[m] == 0
                reopen(n, m, gnew, lnew, knew, qx, qy, park, g, lg, key, parent, state, tie, px, py, fwd, lvl, rng,
                       ctr)
    return EXHAUSTED if sl_first(fwd) == -1 else BUDGET
