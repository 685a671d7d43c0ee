"""numba kernels for path geometry on the unit C-space grid: exact segment test, shortcutting, tightening.

Cell (ix, iy) is the closed square [ix, ix+1] x [iy, iy+1] in grid units; everything outside the grid is
blocked. The free set is

    F = (union of the closed squares of the free cells) minus the *pinch vertices*,

a pinch vertex being a grid vertex whose four cells are blocked in a diagonal pattern (the two cells of
one diagonal blocked, the other two free). A segment (or polyline) is free iff it lies in F, that is:
- it never enters the interior of a blocked cell;
- it never runs along an edge between two blocked cells (or a blocked cell and the outside);
- it never touches a pinch vertex, not even with an endpoint, so no path squeezes between two diagonally
  blocked cells (the Moving AI rule);
- running along an edge between a free and a blocked cell, or touching the corner of a single blocked
  cell, is allowed: the convention of any-angle planning on Moving AI maps ("an agent can move along the
  boundary of blocked cells but cannot squeeze between blocked cells that share only a corner", Uras and
  Koenig 2015, the setting of Theta* and ANYA), and what the C-space rasterisation guarantees (a point of
  a closed free cell has the robot's clearance). The 8-connected no-corner-cutting moves of Moving AI
  are all free: a straight move along a free/blocked edge is allowed there too, and a diagonal move,
  which needs its two side cells free, touches no blocked cell. The converse does not hold: a straight
  segment through a vertex with one blocked side cell (a staircase corridor cut diagonally) is free
  here, which is why any-angle paths can be much shorter than the 8-connected optimum in 1-2 cell mazes.
F has the connectivity of 8-connected moves without corner cutting (4-connectivity of free cells), and a
polyline lies in F iff each of its segments does, so the test composes.

Exactness, for any float endpoints (no tolerance, no rounding): the cell walk compares coordinates with
integers (exact in floating point) and asks on which side of the segment's line a grid vertex lies. That
orientation is computed with Shewchuk's filter (the plain floating-point determinant when it exceeds its
error bound) and otherwise exactly, as a sum of error-free products (Dekker) and sums (Knuth) whose sign is
that of the largest component of the resulting non-overlapping expansion (Shewchuk 1997, "Adaptive
Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates"). The only precondition is that
no product underflows: coordinates closer to 0 than 2**-256 are taken as 0 (``_flush``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_EPS = 2.0 ** -53
_CCW_A = (3.0 + 16.0 * _EPS) * _EPS  # Shewchuk's ccwerrboundA
_SPLITTER = 134217729.0  # 2**27 + 1
_TINY = 2.0 ** -256


@njit(cache=True)
def _blocked(blocked, ix, iy):
    ny, nx = blocked.shape
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return True
    return blocked[iy, ix]


@njit(cache=True)
def _pinch(blocked, vx, vy):
    """Is grid vertex (vx, vy) between two diagonally blocked cells whose other two cells are free?"""
    sw = _blocked(blocked, vx - 1, vy - 1)
    se = _blocked(blocked, vx, vy - 1)
    nw = _blocked(blocked, vx - 1, vy)
    ne = _blocked(blocked, vx, vy)
    return (sw and ne and not se and not nw) or (se and nw and not sw and not ne)


@njit(cache=True)
def _two_sum(a, b):
    x = a + b
    bv = x - a
    av = x - bv
    return x, (a - av) + (b - bv)


@njit(cache=True)
def _split(a):
    c = _SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


@njit(cache=True)
def _two_prod(a, b):
    x = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return x, al * bl - (((x - ah * bh) - al * bh) - ah * bl)


@njit(cache=True)
def _two_one_diff(a1, a0, b):
    i, x0 = _two_sum(a0, -b)
    x2, x1 = _two_sum(a1, i)
    return x2, x1, x0


@njit(cache=True)
def _sign4(x3, x2, x1, x0):
    """Sign of a non-overlapping expansion x3 + x2 + x1 + x0 (x3 the largest)."""
    for v in (x3, x2, x1, x0):
        if v > 0.0:
            return 1
        if v < 0.0:
            return -1
    return 0


@njit(cache=True)
def _orient_exact(ax, ay, bx, by, cx, cy):
    """Exact sign of (a - c) x (b - c) (the slow path of ``orient``).

    When the four differences are exact in floating point (grid-aligned and half-cell points, the common
    case) the two products are expanded exactly (Two-Two-Diff, 4 terms); otherwise all 16 partial
    products of the differences' two-term expansions are summed exactly (Grow-Expansion)."""
    a1, a0 = _two_sum(ax, -cx)
    b1, b0 = _two_sum(by, -cy)
    c1, c0 = _two_sum(ay, -cy)
    d1, d0 = _two_sum(bx, -cx)
    if a0 == 0.0 and b0 == 0.0 and c0 == 0.0 and d0 == 0.0:
        l1, l0 = _two_prod(a1, b1)
        r1, r0 = _two_prod(c1, d1)
        j, _0, x0 = _two_one_diff(l1, l0, r0)
        x3, x2, x1 = _two_one_diff(j, _0, r1)
        return _sign4(x3, x2, x1, x0)
    terms = np.empty(16)
    k = 0
    for u, v, sg in ((a1, b1, 1.0), (a1, b0, 1.0), (a0, b1, 1.0), (a0, b0, 1.0),
                     (c1, d1, -1.0), (c1, d0, -1.0), (c0, d1, -1.0), (c0, d0, -1.0)):
        x, y = _two_prod(u, v)
        terms[k] = sg * x
        terms[k + 1] = sg * y
        k += 2
    e = np.zeros(16)
    m = 0
    for i in range(16):  # Grow-Expansion: e stays non-overlapping, increasing magnitude, exact sum
        q = terms[i]
        if q == 0.0:
            continue
        for j in range(m):
            q, h = _two_sum(q, e[j])
            e[j] = h
        e[m] = q
        m += 1
    for j in range(m - 1, -1, -1):
        if e[j] > 0.0:
            return 1
        if e[j] < 0.0:
            return -1
    return 0


@njit(cache=True)
def orient(ax, ay, bx, by, cx, cy):
    """Exact sign of the cross product (a - c) x (b - c): > 0 when c is left of the directed line a -> b.

    A rounded difference or product keeps the sign of the exact one (no underflow, see ``_flush``), so
    the cases where the two products' signs decide are exact; otherwise the filter or the expansion."""
    detleft = (ax - cx) * (by - cy)
    detright = (ay - cy) * (bx - cx)
    if detleft > 0.0:
        if detright <= 0.0:
            return 1
        detsum = detleft + detright
    elif detleft < 0.0:
        if detright >= 0.0:
            return -1
        detsum = -detleft - detright
    else:
        return -1 if detright > 0.0 else (1 if detright < 0.0 else 0)
    det = detleft - detright
    bound = _CCW_A * detsum
    if det >= bound:
        return 1
    if -det >= bound:
        return -1
    return _orient_exact(ax, ay, bx, by, cx, cy)


@njit(cache=True)
def _flush(x):
    return 0.0 if abs(x) < _TINY else x


@njit(cache=True)
def point_free(blocked, x, y):
    """Is (x, y) in F (a closed free cell, and not a pinch vertex)?"""
    ny, nx = blocked.shape
    if not (x >= 0.0 and y >= 0.0 and x <= nx and y <= ny):  # also False for NaN
        return False
    cx = int(math.floor(x))
    cy = int(math.floor(y))
    onx = x == cx
    ony = y == cy
    if onx and ony:
        if _pinch(blocked, cx, cy):
            return False
        return not (_blocked(blocked, cx - 1, cy - 1) and _blocked(blocked, cx, cy - 1)
                    and _blocked(blocked, cx - 1, cy) and _blocked(blocked, cx, cy))
    if onx:
        return not (_blocked(blocked, cx - 1, cy) and _blocked(blocked, cx, cy))
    if ony:
        return not (_blocked(blocked, cx, cy - 1) and _blocked(blocked, cx, cy))
    return not _blocked(blocked, cx, cy)


@njit(cache=True)
def _vertex_pinch(blocked, x, y):
    return x == math.floor(x) and y == math.floor(y) and _pinch(blocked, int(x), int(y))


@njit(cache=True)
def _along_line_free(blocked, c, lo, hi, vertical):
    """Open segment on grid line x = c (vertical) or y = c between lo < hi."""
    j0 = int(math.floor(lo))
    j1 = int(math.ceil(hi)) - 1
    for j in range(j0, j1 + 1):
        if vertical:
            if _blocked(blocked, c - 1, j) and _blocked(blocked, c, j):
                return False
        elif _blocked(blocked, j, c - 1) and _blocked(blocked, j, c):
            return False
        if j > j0:  # the vertex at the start of unit interval j lies strictly inside (lo, hi)
            if (vertical and _pinch(blocked, c, j)) or (not vertical and _pinch(blocked, j, c)):
                return False
    return True


@njit(cache=True)
def _in_strip_free(blocked, c, lo, hi, vertical):
    """Open segment inside column (vertical) or row c, off the grid lines, between lo < hi."""
    for j in range(int(math.floor(lo)), int(math.ceil(hi))):
        if (vertical and _blocked(blocked, c, j)) or (not vertical and _blocked(blocked, j, c)):
            return False
    return True


@njit(cache=True)
def segment_free(blocked, x0, y0, x1, y1):
    """Exact test of the segment (x0, y0)-(x1, y1), grid units (see the module docstring for the rule)."""
    ny, nx = blocked.shape
    x0 = _flush(x0)
    y0 = _flush(y0)
    x1 = _flush(x1)
    y1 = _flush(y1)
    if not (x0 >= 0.0 and y0 >= 0.0 and x1 >= 0.0 and y1 >= 0.0 and x0 <= nx and x1 <= nx and y0 <= ny
            and y1 <= ny):  # also False for NaN
        return False
    if x0 == x1 and y0 == y1:
        return point_free(blocked, x0, y0)
    if _vertex_pinch(blocked, x0, y0) or _vertex_pinch(blocked, x1, y1):
        return False
    vertical = x0 == x1
    if vertical or y0 == y1:
        # one call site with a run-time ``vertical``: literal True / False would compile each helper twice
        at = x0 if vertical else y0
        lo = min(y0, y1) if vertical else min(x0, x1)
        hi = max(y0, y1) if vertical else max(x0, x1)
        c = math.floor(at)
        if at == c:
            return _along_line_free(blocked, int(c), lo, hi, vertical)
        return _in_strip_free(blocked, int(c), lo, hi, vertical)
    sx = 1 if x1 > x0 else -1
    sy = 1 if y1 > y0 else -1
    # the cell the segment enters from its start (a start on a grid line belongs to the cell ahead)
    cx = int(math.floor(x0))
    if sx < 0 and x0 == cx:
        cx -= 1
    cy = int(math.floor(y0))
    if sy < 0 and y0 == cy:
        cy -= 1
    sxy = sx * sy
    while True:
        if _blocked(blocked, cx, cy):
            return False
        xl = cx + 1 if sx > 0 else cx  # next vertical grid line ahead
        yl = cy + 1 if sy > 0 else cy
        endx = x1 <= xl if sx > 0 else x1 >= xl
        endy = y1 <= yl if sy > 0 else y1 >= yl
        if endx and endy:
            return True  # the segment ends in (the closure of) this cell
        # the line x = xl comes first iff the vertex (xl, yl) is on the side sx * sy of the line
        o = orient(x0, y0, x1, y1, float(xl), float(yl)) * sxy
        if o == 0:  # through the vertex (xl, yl) into the diagonal cell
            if _pinch(blocked, xl, yl):
                return False
            cx += sx
            cy += sy
        elif o > 0:
            cx += sx
        else:
            cy += sy


@njit(cache=True)
def polyline_length(pts):
    """Summed length of the segments of ``pts`` (k x 2 or more columns, the first two are x, y)."""
    s = 0.0
    for i in range(pts.shape[0] - 1):
        s += math.hypot(pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1])
    return s


@njit(cache=True)
def polyline_free(blocked, pts):
    return first_blocked(blocked, pts) == -1


@njit(cache=True)
def first_blocked(blocked, pts):
    """Index of the first segment of ``pts`` that fails ``segment_free``; -1 when none does."""
    for i in range(pts.shape[0] - 1):
        if not segment_free(blocked, pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1]):
            return i
    return -1


@njit(cache=True)
def first_blocked_from(blocked, pts, i, budget):
    """``first_blocked`` from segment ``i`` on, until the segments tested span about ``budget`` cells
    (each its length in cells plus 2): (index of the first failing segment or -1, the segment to go on
    from; ``pts.shape[0] - 1`` when every segment was tested). A long path is checked in slices this
    way with a stop condition asked between them."""
    spent = 0
    while i < pts.shape[0] - 1 and spent < budget:
        if not segment_free(blocked, pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1]):
            return i, i
        spent += 2 + int(abs(pts[i + 1, 0] - pts[i, 0]) + abs(pts[i + 1, 1] - pts[i, 1]))
        i += 1
    return -1, i


@njit(cache=True)
def turning_points(pts, out):
    """The first and last point of ``pts`` and every point where the polyline turns
    (``pathgeom.drop_straight``), in order, into ``out``; returns their count. One pass: numpy's version
    made ~10 temporaries of the path's length (tens of milliseconds on a 10^5-cell path, after a stop)."""
    n = pts.shape[0]
    out[0, 0] = pts[0, 0]
    out[0, 1] = pts[0, 1]
    k = 1
    for i in range(1, n - 1):
        ax = pts[i, 0] - pts[i - 1, 0]
        ay = pts[i, 1] - pts[i - 1, 1]
        bx = pts[i + 1, 0] - pts[i, 0]
        by = pts[i + 1, 1] - pts[i, 1]
        cross = ax * by - ay * bx  # |cross| > 1e-12 |a| |b|, squared (no hypot)
        if cross * cross > 1e-24 * (ax * ax + ay * ay) * (bx * bx + by * by) or ax * bx + ay * by <= 0.0:
            out[k, 0] = pts[i, 0]
            out[k, 1] = pts[i, 1]
            k += 1
    out[k, 0] = pts[n - 1, 0]
    out[k, 1] = pts[n - 1, 1]
    return k + 1


@njit(cache=True)
def _visible(blocked, pts, i, j, spent):
    """The segment test of points i and j; adds its cost (cells it may walk, plus 2) to spent[0]."""
    spent[0] += 2 + int(abs(pts[j, 0] - pts[i, 0]) + abs(pts[j, 1] - pts[i, 1]))
    return segment_free(blocked, pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1])


@njit(cache=True)
def _last_visible(blocked, pts, i, lo, hi, spent):
    """Binary search for a visible point in (lo, hi), lo visible from i and hi hidden."""
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _visible(blocked, pts, i, mid, spent):
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True)
def shortcut(blocked, pts, keep, samples):
    """Greedy line-of-sight shortening: from each kept point i jump to the farthest visible point j.

    The end when visible; else the end of the first visible run (galloping i+2, i+4, ... then a binary
    search), and then the points beyond it from the far end down: every one when at most ``samples``
    remain (the exact farthest visible point, as a full scan finds it), else ``samples`` evenly spaced
    ones, the farthest visible one refined by binary search against its hidden neighbour sample. So a
    kept point costs O(samples + log n) segment tests, where the full scan cost O(n) (seconds on the
    10^4-point paths of long maze routes), and a detour that comes back into view is still cut.
    Consecutive points are assumed visible (the input is a free polyline). Returns the count of kept
    indices written to ``keep``.
    """
    st = np.zeros(3, np.int64)
    shortcut_part(blocked, pts, keep, samples, st, 1 << 62)
    return st[1]


@njit(cache=True)
def shortcut_part(blocked, pts, keep, samples, st, budget):
    """``shortcut`` from the state st = (kept point i, indices kept, unused; start: zeros), which it
    updates, until its segment tests have cost about ``budget`` cells (``_visible``); True when done,
    st[1] indices in ``keep``. A long path is shortened in slices this way, a stop condition asked
    between them (issue 15: A*'s 1.7 x 10^5-point maze path took ~0.4 s in one call)."""
    n = pts.shape[0]
    i = st[0]
    k = st[1]
    if k == 0:
        keep[0] = 0
        k = 1
    spent = np.zeros(1, np.int64)
    while i < n - 1:
        if spent[0] >= budget:
            st[0] = i
            st[1] = k
            return False
        if _visible(blocked, pts, i, n - 1, spent):
            j = n - 1
        else:
            lo = i + 1  # visible
            step = 1
            hi = n - 1  # hidden
            while True:
                t = i + 2 * step
                if t >= hi:
                    break
                if _visible(blocked, pts, i, t, spent):
                    lo = t
                    step *= 2
                else:
                    hi = t
                    break
            j = _last_visible(blocked, pts, i, lo, hi, spent)
            stride = max(1, (n - 2 - j) // samples) if n - 2 - j > samples else 1
            above = n - 1  # hidden
            t = n - 2
            while t > j:
                if _visible(blocked, pts, i, t, spent):
                    j = t if stride == 1 else _last_visible(blocked, pts, i, t, above, spent)
                    break
                above = t
                t -= stride
        keep[k] = j
        k += 1
        i = j
    st[0] = i
    st[1] = k
    return True


@njit(cache=True)
def tighten(blocked, pts, passes, steps, min_gain):
    """Pull a free polyline taut: at each interior vertex cut the corner as deep as the grid allows.

    The vertex v between u and w is replaced by a = v + t(u - v) and b = v + t(w - v) (in floating point)
    for the largest t in [0, 1] found by binary search with a-b free; the rounded a and b may leave the
    segments u-v and v-w by a rounding error, so u-a and b-w are tested too. t = 1 drops v.
    Every segment of the result has passed the exact test. Repeated passes converge towards the
    shortest path of the same homotopy class.

    A vertex kept (not cut, not dropped) is a function of itself and its two neighbours only, so a
    vertex kept in the last pass whose neighbours are the same points again is kept without its ~18
    segment tests: most vertices of a nearly taut path, and every vertex of the final pass, which
    changes nothing (the result is the one of testing every vertex every pass).
    """
    cur = pts.copy()
    n = cur.shape[0]
    # kept[i]: vertex i of ``cur`` was kept in the last pass between the points nb[i, 0:2] and nb[i, 2:4]
    kept = np.zeros(n, np.bool_)
    nb = np.empty((n, 4))
    for _ in range(passes):
        n = cur.shape[0]
        if n <= 2:
            break
        out = np.empty((2 * n, 2))
        okept = np.zeros(2 * n, np.bool_)
        onb = np.empty((2 * n, 4))
        out[0, 0] = cur[0, 0]  # element by element: a row assignment compiles numba's shape-error text
        out[0, 1] = cur[0, 1]
        k = 1
        gained = 0.0
        for i in range(1, n - 1):
            ux = out[k - 1, 0]
            uy = out[k - 1, 1]
            vx = cur[i, 0]
            vy = cur[i, 1]
            wx = cur[i + 1, 0]
            wy = cur[i + 1, 1]
            if kept[i] and nb[i, 0] == ux and nb[i, 1] == uy and nb[i, 2] == wx and nb[i, 3] == wy:
                out[k, 0] = vx
                out[k, 1] = vy
                okept[k] = True
                for d in range(4):
                    onb[k, d] = nb[i, d]
                k += 1
                continue
            if segment_free(blocked, ux, uy, wx, wy):
                gained += math.hypot(vx - ux, vy - uy) + math.hypot(wx - vx, wy - vy) - math.hypot(wx - ux, wy - uy)
                continue
            lo = 0.0
            hi = 1.0
            for _s in range(steps):
                mid = 0.5 * (lo + hi)
                if segment_free(blocked, vx + mid * (ux - vx), vy + mid * (uy - vy), vx + mid * (wx - vx),
                                vy + mid * (wy - vy)):
                    lo = mid
                else:
                    hi = mid
            ax = vx + lo * (ux - vx)
            ay = vy + lo * (uy - vy)
            bx = vx + lo * (wx - vx)
            by = vy + lo * (wy - vy)
            g = math.hypot(vx - ax, vy - ay) + math.hypot(bx - vx, by - vy) - math.hypot(bx - ax, by - ay)
            if (g > min_gain and segment_free(blocked, ax, ay, bx, by) and segment_free(blocked, ux, uy, ax, ay)
                    and segment_free(blocked, bx, by, wx, wy)):
                out[k, 0] = ax
                out[k, 1] = ay
                out[k + 1, 0] = bx
                out[k + 1, 1] = by
                k += 2
                gained += g
            else:
                out[k, 0] = vx
                out[k, 1] = vy
                okept[k] = True
                onb[k, 0] = ux
                onb[k, 1] = uy
                onb[k, 2] = wx
                onb[k, 3] = wy
                k += 1
        out[k, 0] = cur[n - 1, 0]
        out[k, 1] = cur[n - 1, 1]
        k += 1
        cur = out[:k].copy()
        kept = okept[:k].copy()
        nb = onb[:k].copy()
        if gained < min_gain:
            break
    return cur
