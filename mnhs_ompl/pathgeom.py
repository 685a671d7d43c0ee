"""Geometric paths through leaf cells (issue 3, part 4): portals, funnel, line-of-sight shortening.

A leaf path (a chain of adjacent cells) becomes geometry in three steps:
1. *raw*: start, the midpoint of every portal (shared boundary of consecutive cells), goal;
2. *taut*: the shortest path through the portal sequence (the "simple stupid funnel" string pulling),
   which stays inside the union of the path's cells because each of its segments crosses the portals in
   order and a cell is convex;
3. *shortened*: greedy line-of-sight shortcuts checked exactly on the C-space unit grid, which may leave
   the corridor where the grid allows, then corner cutting (``tighten``) that pulls the polyline taut
   against the grid's blocked cells.
Every output is verified with ``polyline_free``; a failed check falls back to the previous stage.

The segment test is exact for any float endpoints (exact orientation predicate, no tolerance): a path is
free iff it stays in the closed free cells, never runs along an edge between two blocked cells and never
touches a grid vertex between two diagonally blocked cells (the Moving AI rule; the full statement is in
``_pathgeom``).

This module is also the package's one home of polyline length and heading along a path.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mnhs_ompl import _pathgeom as K
from mnhs_ompl.cells import CellMap


#: points beyond the first visible run that ``shorten`` tests from each kept point (all of them when
#: fewer remain); bounds its cost on very long paths (see ``_pathgeom.shortcut``)
SHORTCUT_SAMPLES = 64
#: binary-search steps of ``tighten``'s corner cut (the cut is found to 2**-14 of its depth)
TIGHTEN_STEPS = 14
#: ``tighten`` stops once a pass shortens the path by less than this (grid units)
TIGHTEN_MIN_GAIN = 1e-3


def segment_lengths(pts) -> np.ndarray:
    """Length of each segment of a polyline (k points -> k - 1 lengths)."""
    p = np.asarray(pts, dtype=float)
    if p.shape[0] < 2:
        return np.zeros(0)
    return np.hypot(*np.diff(p[:, :2], axis=0).T)


def polyline_length(pts) -> float:
    """Length of a polyline (its first two columns; k < 2 points: 0). One kernel call: numpy's diff,
    hypot and sum cost ~10-30 us, a sizeable share of a short query (issue 11)."""
    p = np.asarray(pts, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2:
        return float(segment_lengths(p).sum())  # the same error or value as the segments give
    return float(K.polyline_length(np.ascontiguousarray(p)))


def segment_free(blocked: np.ndarray, p, q) -> bool:
    """Exact test of segment p-q (grid units) against the C-space grid.

    Free iff the segment stays in the closed free cells, never runs along an edge between two blocked
    cells (or a blocked cell and the outside) and never touches a grid vertex whose two diagonally
    opposite cells are blocked while the other two are free (no squeezing between diagonal blocks, the
    Moving AI rule). Running along an edge between a free and a blocked cell, or touching the corner of
    one blocked cell, is allowed.
    """
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    return bool(K.segment_free(b, float(p[0]), float(p[1]), float(q[0]), float(q[1])))


def polyline_free(blocked: np.ndarray, pts) -> bool:
    """Every segment passes ``segment_free`` (a single point: it lies in the free set)."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] == 0:
        raise ValueError(f"expected a (k, 2) array of points, got shape {p.shape}")
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    if p.shape[0] == 1:
        return bool(K.segment_free(b, p[0, 0], p[0, 1], p[0, 0], p[0, 1]))
    return bool(K.polyline_free(b, p))


def polyline_free_in_slices(blocked: np.ndarray, pts, stop: Callable[[], bool], slice_cells: int) -> bool | None:
    """``polyline_free`` of a long polyline in slices of segments spanning about ``slice_cells`` cells,
    ``stop()`` asked between them (issue 15: a time limit + 50 ms); None when it said stop."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 2:
        return polyline_free(blocked, p)
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    i = 0
    while True:
        bad, i = K.first_blocked_from(b, p, i, slice_cells)
        if bad >= 0:
            return False
        if i >= p.shape[0] - 1:
            return True
        if stop():
            return None


def first_blocked(blocked: np.ndarray, pts) -> int:
    """Index of the first segment of the polyline ``pts`` (k x 2, grid units) that fails
    ``segment_free``; -1 when every segment passes."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"expected a (k, 2) array of points, got shape {p.shape}")
    return int(K.first_blocked(np.ascontiguousarray(blocked, dtype=np.bool_), p))


def drop_straight(pts: np.ndarray) -> np.ndarray:
    """The polyline without the interior points of its straight runs (the same set of points in the
    plane, so as valid as ``pts``): a unit-cell path has one point a cell, few of them turns."""
    pts = np.asarray(pts, dtype=float)
    if pts.shape[0] <= 2:
        return pts
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"expected a (k, 2) array of points, got shape {pts.shape}")
    out = np.empty_like(pts)
    return out[:K.turning_points(np.ascontiguousarray(pts), out)]


def portals(cmap: CellMap, cells) -> list[tuple[np.ndarray, np.ndarray]]:
    """(left, right) endpoints of each portal along the cell chain, as seen in the direction of travel."""
    left, right = cmap.portal_chain(cells)
    return list(zip(left, right))


def raw_path(cmap: CellMap, cells, start, goal) -> np.ndarray:
    """Start, the midpoint of every portal along the cells, goal."""
    left, right = cmap.portal_chain(cells)
    pts = np.vstack([np.asarray(start, float)[None, :], 0.5 * (left + right), np.asarray(goal, float)[None, :]])
    return _dedupe(pts)


def _cross(a, b, c) -> float:
    """> 0 when c is to the left of the directed line a -> b."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _close(a, b) -> bool:
    return abs(a[0] - b[0]) < 1e-12 and abs(a[1] - b[1]) < 1e-12


def funnel(start, goal, ports: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Shortest path from start to goal through the portal segments, in order (funnel algorithm)."""
    s = (float(start[0]), float(start[1]))
    g = (float(goal[0]), float(goal[1]))
    P = [(s, s)] + [((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in ports] + [(g, g)]
    path = [s]
    apex = s
    left = s
    right = s
    ai = li = ri = 0
    i = 1
    n = len(P)
    guard = 0
    while i < n:
        guard += 1
        if guard > 4 * n * n + 100:
            break
        pl, pr = P[i]
        # tighten the right side: pr must not be to the right of the current right edge
        if _cross(apex, right, pr) >= 0.0:
            if _close(apex, right) or _cross(apex, left, pr) < 0.0:
                right = pr
                ri = i
            else:
                path.append(left)
                apex = left
                ai = li
                right = apex
                ri = ai
                i = ai + 1
                continue
        if _cross(apex, left, pl) <= 0.0:
            if _close(apex, left) or _cross(apex, right, pl) > 0.0:
                left = pl
                li = i
            else:
                path.append(right)
                apex = right
                ai = ri
                left = apex
                li = ai
                i = ai + 1
                continue
        i += 1
    if not _close(path[-1], g):
        path.append(g)
    return _dedupe(np.array(path))


def _dedupe(pts: np.ndarray) -> np.ndarray:
    if pts.shape[0] < 2:
        return pts
    keep = np.ones(pts.shape[0], bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-12
    return pts[keep]


def shorten(blocked: np.ndarray, pts) -> np.ndarray:
    """Greedy line-of-sight shortcuts on the C-space grid (never longer than the input)."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.shape[0] <= 2:
        return p.copy()
    keep = np.empty(p.shape[0], np.int64)
    k = K.shortcut(np.ascontiguousarray(blocked, dtype=np.bool_), p, keep, SHORTCUT_SAMPLES)
    return p[keep[:k]].copy()


def shorten_in_slices(blocked: np.ndarray, pts, stop: Callable[[], bool], slice_cells: int) -> np.ndarray | None:
    """``shorten`` (the same path) in slices of segment tests costing about ``slice_cells`` cells,
    ``stop()`` asked between them (issue 15: a time limit + 50 ms); None when it said stop."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.shape[0] <= 2:
        return p.copy()
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    keep = np.empty(p.shape[0], np.int64)
    st = np.zeros(3, np.int64)
    while not K.shortcut_part(b, p, keep, SHORTCUT_SAMPLES, st, slice_cells):
        if stop():
            return None
    return p[keep[:st[1]]].copy()


def tighten(blocked: np.ndarray, pts, *, passes: int = 12, min_gain: float = TIGHTEN_MIN_GAIN) -> np.ndarray:
    """Cut corners as deep as the grid allows (see ``_pathgeom.tighten``), then drop needless vertices."""
    p = np.ascontiguousarray(pts, dtype=np.float64)
    if p.shape[0] <= 2:
        return p.copy()
    t = K.tighten(np.ascontiguousarray(blocked, dtype=np.bool_), p, passes, TIGHTEN_STEPS, min_gain)
    return shorten(blocked, t)


def geometric_path(cmap: CellMap, cells, start, goal, *, shorten_los: bool = True,
                   stop: Callable[[], bool] | None = None):
    """(raw, final) polylines in grid units for a leaf path; ``final`` is verified free when possible.

    Returns ``(raw, final, verified)``; ``verified`` says whether ``final`` passed the exact grid check.
    ``stop`` (a time limit) is asked before each candidate: once it says so, only the taut and the raw
    path are still tried (no shortening: on a long route that costs seconds).
    """
    blocked = cmap.grid.blocked
    raw = raw_path(cmap, cells, start, goal)
    taut = funnel(start, goal, portals(cmap, cells))
    for c in _candidates(blocked, raw, taut, shorten_los, stop):
        if polyline_free(blocked, c):
            return raw, c, True
    return raw, raw, False


def _candidates(blocked, raw, taut, shorten_los: bool, stop: Callable[[], bool] | None = None):
    """Best first, each computed only when the ones before it failed the exact test (shortening the raw
    path of a long maze route costs seconds, and it is needed only when the taut path fails); with
    ``stop`` fired, the shortened candidates are skipped."""
    def more() -> bool:
        return shorten_los and not (stop is not None and stop())

    if more():
        short = shorten(blocked, taut)
        if more():
            yield tighten(blocked, short)
        yield short
    yield taut
    if more():
        yield shorten(blocked, raw)
    yield raw


def yaw_along(pts) -> np.ndarray:
    """Heading of travel at each waypoint (the last one keeps the last segment's heading)."""
    p = np.asarray(pts, float)
    if p.shape[0] < 2:
        return np.zeros(p.shape[0])
    d = np.diff(p[:, :2], axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    return np.append(yaw, yaw[-1])


__all__ = ["segment_lengths", "polyline_length", "segment_free", "polyline_free", "polyline_free_in_slices",
           "portals", "raw_path", "funnel", "shorten", "shorten_in_slices", "geometric_path", "tighten", "yaw_along"]
