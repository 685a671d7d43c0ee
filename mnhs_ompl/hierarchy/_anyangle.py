"""numba kernels: the taut (any-angle) path through a chain of unit cells (string pulling, issue 11).

The unit-cell path of the final generation is a chain of 8-connected cells without corner cutting. A
diagonal step a -> b passes the two orthogonal cells, both free; inserting one of them makes the chain
edge-connected, and the shared edges of consecutive cells are *portals*. The shortest path from start
to goal crossing those portals in order (the funnel algorithm, as in ``pathgeom.funnel``, which works on
the coarse leaf cells) lies inside the union of the chain's closed free squares, so it is never longer
than the cell path and is at most the any-angle shortest path of that channel. The caller verifies it
with the exact segment test (``pathgeom.polyline_free``) before calling it exact. ``final_path`` runs
the any-angle steps of a short path in one call.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from mnhs_ompl._pathgeom import first_blocked, segment_free, shortcut, tighten


@njit(cache=True)
def chain_portals(cells, nx, blocked, left, right):
    """Portals (left, right endpoints in the travel direction) along an 8-connected cell chain.

    ``left``/``right`` need 2 * (len(cells) - 1) rows. Returns the number of portals.
    """
    return chain_portals_part(cells, nx, blocked, left, right, 0, cells.shape[0] - 1, 0)


@njit(cache=True)
def chain_portals_part(cells, nx, blocked, left, right, i0, i1, k):
    """``chain_portals`` of the steps ``i0 <= i < i1`` (cell i to i + 1), written from portal ``k`` on;
    returns the portal count after them (slices in order give one call's portals)."""
    for i in range(i0, i1):
        a = cells[i]
        b = cells[i + 1]
        ay = a // nx
        ax = a - ay * nx
        by = b // nx
        bx = b - by * nx
        dx = bx - ax
        dy = by - ay
        if dx != 0 and dy != 0:
            # through the free orthogonal cell (ax + dx, ay) (both are free: no corner cutting)
            if not blocked[ay, ax + dx]:
                k = _edge(ax, ay, dx, 0, left, right, k)
                k = _edge(ax + dx, ay, 0, dy, left, right, k)
            else:
                k = _edge(ax, ay, 0, dy, left, right, k)
                k = _edge(ax, ay + dy, dx, 0, left, right, k)
        else:
            k = _edge(ax, ay, dx, dy, left, right, k)
    return k


@njit(cache=True, inline="always")
def _edge(x, y, dx, dy, left, right, k):
    # shared edge of cell (x, y) and (x + dx, y + dy); left/right as seen moving in (dx, dy)
    if dx == 1:
        left[k, 0] = x + 1.0
        left[k, 1] = y + 1.0
        right[k, 0] = x + 1.0
        right[k, 1] = y + 0.0
    elif dx == -1:
        left[k, 0] = x + 0.0
        left[k, 1] = y + 0.0
        right[k, 0] = x + 0.0
        right[k, 1] = y + 1.0
    elif dy == 1:
        left[k, 0] = x + 0.0
        left[k, 1] = y + 1.0
        right[k, 0] = x + 1.0
        right[k, 1] = y + 1.0
    else:
        left[k, 0] = x + 1.0
        left[k, 1] = y + 0.0
        right[k, 0] = x + 0.0
        right[k, 1] = y + 0.0
    return k + 1


@njit(cache=True, inline="always")
def _cross(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def funnel(sx, sy, gx, gy, left, right, npor, out):
    """Shortest path from (sx, sy) to (gx, gy) through portals 0..npor-1 in order; returns point count.

    ``out`` needs npor + 2 rows. Portal i is (left[i], right[i]); the start and goal are degenerate
    portals. The simple stupid funnel algorithm (Mononen): restart from the apex when a side crosses.
    """
    st, fs = funnel_start(sx, sy, gx, gy, out)
    funnel_part(left, right, npor, out, st, fs, 1 << 62)
    return st[0]


@njit(cache=True)
def funnel_start(sx, sy, gx, gy, out):
    """The state of a ``funnel`` run in slices (``funnel_part``): (st, fs); ``out`` gets the start.
    st = (points written, portal i, steps, fi[0], fi[1]), fs = (apex x, y, fx[0], fx[1], fy[0], fy[1],
    start x, y, goal x, y): the funnel's two sides end at (fx[side], fy[side]), portal fi[side]."""
    out[0, 0] = sx
    out[0, 1] = sy
    st = np.zeros(5, np.int64)
    st[0] = 1
    st[1] = 1
    fs = np.empty(10)
    fs[0] = sx
    fs[1] = sy
    fs[2] = sx
    fs[3] = sx
    fs[4] = sy
    fs[5] = sy
    fs[6] = sx
    fs[7] = sy
    fs[8] = gx
    fs[9] = gy
    return st, fs


@njit(cache=True, inline="always")
def _side_point(left, right, n, fs, side, i, d):
    # coordinate d of portal i's point on ``side`` (0 the right, 1 the left); 0 and n - 1 are the start
    # and goal (read in place: a copy of the portals was 32 bytes a portal of fresh memory)
    if i == 0:
        return fs[6 + d]
    if i == n - 1:
        return fs[8 + d]
    return right[i - 1, d] if side == 0 else left[i - 1, d]


@njit(cache=True)
def funnel_part(left, right, npor, out, st, fs, budget):
    """Up to ``budget`` steps of the funnel from the state (st, fs) of ``funnel_start``, which it
    updates; True when the path is complete (``st[0]`` points in ``out``, the goal last)."""
    n = npor + 2
    k = st[0]
    i = st[1]
    guard = st[2]
    apx = fs[0]
    apy = fs[1]
    fx = fs[2:4]  # views: the state is updated in place
    fy = fs[4:6]
    fi = st[3:5]
    spent = 0
    done = True
    while i < n:
        if spent >= budget:
            done = False
            break
        spent += 1
        guard += 1
        if guard > 64 * n + 1000:
            break
        restarted = False
        for side in range(2):
            # the right side narrows when the new point is not to its right (cross >= 0), the left one
            # when it is not to its left (cross <= 0): sg turns the second test into the first
            sg = 1.0 - 2.0 * side
            other = 1 - side
            px = _side_point(left, right, n, fs, side, i, 0)
            py = _side_point(left, right, n, fs, side, i, 1)
            if sg * _cross(apx, apy, fx[side], fy[side], px, py) >= 0.0:
                same = abs(apx - fx[side]) < 1e-12 and abs(apy - fy[side]) < 1e-12
                if same or sg * _cross(apx, apy, fx[other], fy[other], px, py) < 0.0:
                    fx[side] = px
                    fy[side] = py
                    fi[side] = i
                else:
                    # the side crossed the other one: its end is a corner of the path, the new apex
                    apx = fx[other]
                    apy = fy[other]
                    out[k, 0] = apx
                    out[k, 1] = apy
                    k += 1
                    ai = fi[other]
                    fx[side] = apx
                    fy[side] = apy
                    fi[side] = ai
                    i = ai + 1
                    restarted = True
                    break
        if not restarted:
            i += 1
    if done:
        gx = fs[8]
        gy = fs[9]
        if abs(out[k - 1, 0] - gx) > 1e-12 or abs(out[k - 1, 1] - gy) > 1e-12:
            out[k, 0] = gx
            out[k, 1] = gy
            k += 1
        i = n
    st[0] = k
    st[1] = i
    st[2] = guard
    fs[0] = apx
    fs[1] = apy
    return done


@njit(cache=True)
def shortcut_forward(blocked, pts, keep):
    """Line-of-sight string pulling: from each kept point go as far along the polyline as stays visible.

    Visibility is the exact segment test of ``pathgeom`` (``_pathgeom.segment_free``). The walk stops at the first
    point that is not visible, so the cost is the summed length of the segments tried, not quadratic in
    the number of points. Returns the count of kept indices written to ``keep``.
    """
    keep[0] = 0
    st = np.zeros(3, np.int64)
    st[1] = 1
    shortcut_forward_part(blocked, pts, keep, st, 1 << 62)
    return st[1]


@njit(cache=True)
def shortcut_forward_part(blocked, pts, keep, st, budget):
    """``shortcut_forward`` from the state st = (kept point i, indices kept, farthest visible j; start:
    keep[0] = 0, st = (0, 1, 0)), which it updates, until its segment tests have walked about ``budget``
    cells (each test costs its length in cells, plus 2); True when done, st[1] indices in ``keep``."""
    n = pts.shape[0]
    i = st[0]
    k = st[1]
    j = st[2]
    spent = 0
    while i < n - 1:
        if j <= i:
            j = i + 1
        while j + 1 < n:
            if spent >= budget:
                st[0] = i
                st[1] = k
                st[2] = j
                return False
            spent += 2 + int(abs(pts[j + 1, 0] - pts[i, 0]) + abs(pts[j + 1, 1] - pts[i, 1]))
            if not segment_free(blocked, pts[i, 0], pts[i, 1], pts[j + 1, 0], pts[j + 1, 1]):
                break
            j += 1
        keep[k] = j
        k += 1
        i = j
    st[0] = i
    st[1] = k
    st[2] = j
    return True


@njit(cache=True)
def final_path(blocked, cells, nx, sx, sy, gx, gy, shorten, tighten_max, passes, steps, min_gain, samples):
    """The any-angle steps of ``hierarchy.corridor._any_angle`` in one call: (points, rank).

    The taut path through the chain ``cells``; with ``shorten`` its line-of-sight shortcut and, when
    that has 1 to ``tighten_max`` interior vertices, the shortcut tightened (``_pathgeom.tighten``) and
    shortcut again (``pathgeom.tighten``). The first of (tightened, shortcut, taut) that passes the
    exact segment test is returned with its rank 0, 1, 2; rank 3 when none does. On a short path the
    Python between these steps cost more than the steps (~0.1-0.2 ms a query).
    """
    m = cells.shape[0]
    if m < 2:
        taut = np.empty((2, 2))
        taut[0, 0] = sx
        taut[0, 1] = sy
        taut[1, 0] = gx
        taut[1, 1] = gy
    else:
        left = np.empty((2 * (m - 1), 2))
        right = np.empty((2 * (m - 1), 2))
        npor = chain_portals(cells, nx, blocked, left, right)
        out = np.empty((npor + 2, 2))
        k = funnel(sx, sy, gx, gy, left, right, npor, out)
        taut = out[:k].copy()
    if shorten:
        keep = np.empty(taut.shape[0], np.int64)
        ks = shortcut_forward(blocked, taut, keep)
        short = np.empty((ks, 2))
        for i in range(ks):
            short[i, 0] = taut[keep[i], 0]
            short[i, 1] = taut[keep[i], 1]
        if 0 < ks - 2 <= tighten_max:
            t = tighten(blocked, short, passes, steps, min_gain)
            if t.shape[0] > 2:
                keep2 = np.empty(t.shape[0], np.int64)
                k2 = shortcut(blocked, t, keep2, samples)
                tt = np.empty((k2, 2))
                for i in range(k2):
                    tt[i, 0] = t[keep2[i], 0]
                    tt[i, 1] = t[keep2[i], 1]
                t = tt
            if first_blocked(blocked, t) == -1:
                return t, 0
        if first_blocked(blocked, short) == -1:
            return short, 1
    if first_blocked(blocked, taut) == -1:
        return taut, 2
    return taut, 3
