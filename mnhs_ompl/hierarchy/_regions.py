"""numba kernels of generation 1's second level: regions over the components (issue 11, growth).

HPA* (Botea, Mueller, Schaeffer 2004, section 4) stacks abstraction levels: clusters of clusters, whose
entrances are the lower level's entrances on the bigger clusters' borders. Here a *region* is a set of
components of one block of ``group x group`` chunks joined by crossings inside that block (a maze's
rooms, a free area's chunks), and the region graph's edges are the crossings between regions. Generation
1 routes over the regions first, then over the components of the regions on that route and of their
neighbours only: on a map whose component graph grows as the side squared (chunks of 50 cells whatever
the topology) the route then reads a corridor of regions instead of most of the map.

Kernels take arrays and scalars only; ``hierarchy.corridor`` validates and owns the arrays.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _find(par, a):
    while par[a] != a:
        par[a] = par[par[a]]
        a = par[a]
    return a


@njit(cache=True)
def build_regions(n, crossings, ncross, comp_chunk, mx, group, region):
    """``region[c]`` for the ``n`` components: components joined by a crossing whose two chunks lie in
    one block of ``group x group`` chunks (``mx`` chunks a row) share a region. Returns the count.
    A region is connected (through its own crossings) and lies in one block."""
    par = np.arange(n).astype(np.int32)
    for x in range(ncross):
        a = crossings[x, 0]
        b = crossings[x, 1]
        ca = comp_chunk[a]
        cb = comp_chunk[b]
        if (ca % mx) // group != (cb % mx) // group or (ca // mx) // group != (cb // mx) // group:
            continue
        ra = _find(par, a)
        rb = _find(par, b)
        if ra < rb:
            par[rb] = ra
        elif rb < ra:
            par[ra] = rb
    nr = 0
    for c in range(n):
        r = _find(par, c)
        if r == c:  # a root is its set's least index, so it is numbered before the rest of its set
            region[c] = nr
            nr += 1
        else:
            region[c] = region[r]
    return nr


@njit(cache=True)
def allow_route(chain, nchain, rvcomp, rindptr, rnbr, ring, rmark, rstamp, order, cindptr, clist, allow, astamp):
    """Mark (``allow[c] = astamp``) the components of the regions on a region route (the vertex chain
    ``chain[:nchain]``, regions ``rvcomp``) and of the regions up to ``ring`` steps from them in the
    region graph (``rmark``/``rstamp``: the regions seen; ``order``: room for every region). Returns
    the components marked."""
    n = 0
    for i in range(nchain):
        r = rvcomp[chain[i]]
        if rmark[r] != rstamp:
            rmark[r] = rstamp
            order[n] = r
            n += 1
    lo = 0
    for _ in range(ring):
        hi = n
        for i in range(lo, hi):
            r = order[i]
            for e in range(rindptr[r], rindptr[r + 1]):
                s = rnbr[e]
                if rmark[s] != rstamp:
                    rmark[s] = rstamp
                    order[n] = s
                    n += 1
        lo = hi
    m = 0
    for i in range(n):
        r = order[i]
        for j in range(cindptr[r], cindptr[r + 1]):
            allow[clist[j]] = astamp
            m += 1
    return m


@njit(cache=True)
def masked_csr(n, indptr, nbr, pid, allow, astamp, oindptr, onbr, opid):
    """The CSR arrays ``indptr, nbr, pid`` of the ``n`` components with only the edges between two
    marked components (``allow[c] == astamp``) into ``oindptr, onbr, opid``: the route search over
    them never leaves the marked components. Returns the edges kept."""
    k = 0
    for c in range(n):
        oindptr[c] = k
        if allow[c] != astamp:
            continue
        for e in range(indptr[c], indptr[c + 1]):
            m = nbr[e]
            if allow[m] == astamp:
                onbr[k] = m
                opid[k] = pid[e]
                k += 1
    oindptr[n] = k
    return k
