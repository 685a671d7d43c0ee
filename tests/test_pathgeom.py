"""Exact segment test, funnel and shortening on the C-space unit grid (issue 3 part 4, issue 11)."""
import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl._pathgeom import orient
from mnhs_ompl.pathgeom import (funnel, polyline_free, polyline_length, portals, segment_free, segment_lengths,
                                shorten, tighten, yaw_along)
from reference import point_free, polyline_free_exact, polyline_free_sampled, random_map, segment_free_exact


def _random_point(rng, n):
    """Points where exactness matters: vertices, grid lines, half cells, anywhere (slightly outside too)."""
    r = rng.random()
    if r < 0.3:
        return rng.integers(0, n + 1, 2).astype(float)
    if r < 0.5:
        return np.array([rng.integers(0, n + 1), rng.uniform(0, n)])[::rng.choice([1, -1])]
    if r < 0.6:
        return rng.integers(0, 2 * n + 1, 2) / 2.0
    return rng.uniform(-0.2, n + 0.2, 2)


def test_segment_test_agrees_with_the_exact_reference():
    """Random small maps; segments through vertices, along edges, ending on corners, anywhere."""
    rng = np.random.default_rng(11)
    kinds = {"vertex": 0, "free": 0, "blocked": 0}
    for _ in range(2500):
        n = int(rng.integers(2, 9))
        b = rng.random((n, n)) < rng.uniform(0.1, 0.6)
        if rng.random() < 0.35:  # through (or, after rounding, just beside) a grid vertex
            v = rng.integers(0, n + 1, 2).astype(float)
            d = rng.integers(-3, 4, 2) * rng.choice([1.0, 0.1, 1 / 3])
            p, q = v + d * rng.integers(1, 3) / 2, v - d * rng.integers(1, 4) / 3
            kinds["vertex"] += 1
        else:
            p, q = _random_point(rng, n), _random_point(rng, n)
        ref = segment_free_exact(b, p, q)
        assert segment_free(b, p, q) == ref, (b.astype(int)[::-1], p, q, ref)
        assert segment_free(b, q, p) == ref
        kinds["free" if ref else "blocked"] += 1
    assert min(kinds.values()) > 300  # the sample covers each case


def test_segment_test_agrees_with_the_reference_on_a_clutter_map():
    """30 % clutter: segments between cell centres, vertices and edge midpoints, as paths use them."""
    rng = np.random.default_rng(12)
    b = rng.random((48, 48)) < 0.3
    n_free = 0
    for _ in range(400):
        p, q = (rng.integers(0, 49, 2) + rng.choice([0.0, 0.5], 2) for _ in range(2))
        q = np.clip(p + (q - p) * rng.uniform(0.05, 0.4), 0, 48)  # mostly short: some are free
        ref = segment_free_exact(b, p, q)
        assert segment_free(b, p, q) == ref, (p, q)
        n_free += ref
    assert n_free > 40


def test_vertical_segment_through_a_diagonal_pinch_is_rejected():
    """The issue's case: x = 564 through vertex (564, 418), cells (563, 417) and (564, 418) blocked."""
    b = np.zeros((1000, 1000), bool)
    b[417, 563] = b[418, 564] = True
    assert not segment_free(b, (564.0, 410.5), (564.0, 425.5))
    assert not segment_free(b, (564.0, 418.0), (564.0, 425.5))  # ending at the pinch vertex
    assert not segment_free(b, (563.5, 418.5), (564.5, 417.5))  # the diagonal squeeze
    assert segment_free(b, (564.5, 417.5), (570.0, 417.5))
    b[418, 564] = False  # one blocked cell: running along its edge and touching its corner is allowed
    assert segment_free(b, (564.0, 410.5), (564.0, 425.5))
    assert segment_free(b, (563.0, 419.0), (565.0, 417.0))
    assert not segment_free(b, (563.5, 410.5), (563.5, 425.5))  # through the blocked cell's interior


def test_segments_along_edges_and_through_vertices():
    b = np.zeros((4, 4), bool)
    b[1, 1] = b[1, 2] = True  # a wall of two cells: y in [1, 2], x in [1, 3]
    assert segment_free(b, (0.0, 1.0), (4.0, 1.0))  # along the wall's free side
    assert not segment_free(b, (1.5, 1.5), (2.5, 1.5))
    assert not segment_free(b, (2.0, 1.0), (2.0, 2.0))  # the edge between the two blocked cells
    assert segment_free(b, (2.0, 0.0), (2.0, 1.0))  # up to the wall's side, touching it
    assert segment_free(b, (0.0, 0.0), (1.0, 1.0)) and segment_free(b, (0.5, 2.5), (1.5, 0.5)) is False
    b2 = np.zeros((3, 3), bool)
    b2[0, 0] = b2[1, 1] = True  # pinch at (1, 1)
    for p, q in [((0.0, 2.0), (2.0, 0.0)), ((1.0, 1.0), (1.0, 3.0)), ((0.5, 1.5), (1.0, 1.0)),
                 ((1.0, 0.0), (1.0, 2.0)), ((0.0, 1.0), (3.0, 1.0))]:
        assert not segment_free(b2, p, q), (p, q)
        assert not segment_free_exact(b2, p, q)
    assert segment_free(b2, (0.5, 1.5), (1.0, 2.0)) and segment_free(b2, (2.0, 0.0), (3.0, 1.0))
    assert not polyline_free(b2, [(1.0, 1.0)]) and polyline_free(b2, [(1.0, 2.0)])


def test_orientation_is_exact_where_floating_point_is_not():
    """Points within a few ulps of the line through a and b: the sign agrees with exact fractions."""
    from fractions import Fraction as F

    rng = np.random.default_rng(9)
    wrong_naive = 0
    for _ in range(3000):
        a = rng.uniform(0, 8192, 2)
        c = rng.integers(0, 8193, 2).astype(float)
        b = c + (c - a) * rng.uniform(0.1, 3.0)  # b about on the line a-c, off by rounding only
        b = b + rng.integers(-2, 3, 2) * np.spacing(b)
        exact = (F(a[0]) - F(c[0])) * (F(b[1]) - F(c[1])) - (F(a[1]) - F(c[1])) * (F(b[0]) - F(c[0]))
        want = (exact > 0) - (exact < 0)
        assert orient(a[0], a[1], b[0], b[1], c[0], c[1]) == want
        naive = float((a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0]))
        wrong_naive += ((naive > 0) - (naive < 0)) != want
    assert wrong_naive > 100  # the cases are ones plain floating point gets wrong


def test_long_segments_on_a_large_grid():
    rng = np.random.default_rng(4)
    b = rng.random((3, 16384)) < 0.02
    b[1, :] = False
    for p, q in [((0.0, 1.0 + 1e-12), (16384.0, 2.0 - 1e-12)), ((0.1, 1.0), (16383.9, 2.0)),
                 ((0.0, 1.0), (16384.0, 2.0))]:
        assert segment_free(b, p, q) == segment_free_exact(b, p, q)
    assert segment_free(b, (0.0, 1.5), (16384.0, 1.5))


def test_polyline_length_and_heading():
    pts = [(0.0, 0.0), (3.0, 4.0), (3.0, 4.0), (3.0, 0.0)]
    assert segment_lengths(pts) == pytest.approx([5.0, 0.0, 4.0])
    assert polyline_length(pts) == pytest.approx(9.0) and polyline_length(pts[:1]) == 0.0
    assert yaw_along([(0, 0), (1, 1), (1, 3)]) == pytest.approx([np.pi / 4, np.pi / 2, np.pi / 2])


def _clutter_queries(seed, n_maps=6, side=64):
    rng = np.random.default_rng(seed)
    for _ in range(n_maps):
        b = rng.random((side, side)) < rng.uniform(0.25, 0.35)
        free = np.argwhere(~b)
        for _ in range(4):
            i, j = rng.choice(len(free), 2, replace=False)
            yield b, (free[i][1] + 0.5, free[i][0] + 0.5), (free[j][1] + 0.5, free[j][0] + 0.5)


@pytest.mark.parametrize("planner", ["hmnhs", "astar"])
def test_every_exact_path_on_random_clutter_passes_the_reference(planner):
    """What ``mnhs plan`` returns as exact on 25-35 % clutter is free under the exact reference."""
    from mnhs_ompl.planning import plan_grid

    n_exact = 0
    for b, s, g in _clutter_queries(7):
        grid = CSpaceGrid(b)
        out = plan_grid(grid, s, g, planner, time_limit=None)
        if out.status != "exact":
            assert out.status == "infeasible"
            continue
        n_exact += 1
        uv = np.array([grid.to_units(x, y) for x, y, _ in out.waypoints])
        assert polyline_free_exact(b, uv), (planner, s, g, uv)
    assert n_exact >= 10


def test_segment_check_agrees_with_dense_sampling():
    rng = np.random.default_rng(3)
    disagreements = 0
    for _ in range(600):
        b = rng.random((12, 12)) < 0.3
        p = rng.uniform(0, 12, 2)
        q = rng.uniform(0, 12, 2)
        # snap some endpoints onto grid lines and vertices, where exactness matters most
        if rng.random() < 0.3:
            p = np.round(p)
        if rng.random() < 0.3:
            q[0] = np.round(q[0])
        exact = segment_free(b, p, q)
        sampled = polyline_free_sampled(b, [p, q], step=0.005)
        if exact and not sampled:
            disagreements += 1  # exact says free where a sample is blocked: a real bug
        if sampled and not exact:
            # allowed only for the corner rule: passing a vertex between two diagonal blocked cells
            assert _passes_blocked_corner(b, p, q), (b.astype(int), p, q)
    assert disagreements == 0


def _passes_blocked_corner(b, p, q):
    ny, nx = b.shape
    for vx in range(nx + 1):
        for vy in range(ny + 1):
            d = q - p
            cr = d[0] * (vy - p[1]) - d[1] * (vx - p[0])
            t = np.dot(np.array([vx, vy]) - p, d) / max(np.dot(d, d), 1e-12)
            if abs(cr) < 1e-9 and 0 <= t <= 1:
                return True
    return False


def test_axis_aligned_segment_along_a_blocked_edge_is_free():
    b = np.zeros((4, 4), bool)
    b[2, :] = True  # row 2 blocked; the line y = 2 borders free row 1
    assert segment_free(b, (0.0, 2.0), (4.0, 2.0))
    assert not segment_free(b, (0.5, 2.5), (3.5, 2.5))


def test_corner_squeeze_between_two_blocked_cells_is_rejected():
    b = np.zeros((2, 2), bool)
    b[0, 1] = b[1, 0] = True  # cells (1,0) and (0,1) blocked, touching at (1,1)
    assert not segment_free(b, (0.5, 0.5), (1.5, 1.5))
    b[1, 0] = False
    assert segment_free(b, (0.5, 0.5), (1.5, 1.5))


def test_outside_the_grid_is_blocked():
    b = np.zeros((3, 3), bool)
    assert not segment_free(b, (-0.5, 1.0), (1.0, 1.0))
    assert point_free(b, 3.0, 3.0)
    assert segment_free(b, (0.0, 0.0), (3.0, 3.0))


def test_funnel_is_taut_and_stays_in_the_corridor():
    # an L-shaped corridor of unit cells
    b = np.ones((6, 6), bool)
    b[0, 0:5] = False
    b[0:6, 4] = False
    grid = CSpaceGrid(b)
    cm = CellMap(grid, 1)
    cells = [cm.leaf_at(x + 0.5, 0.5) for x in range(5)] + [cm.leaf_at(4.5, y + 0.5) for y in range(1, 6)]
    path = funnel((0.5, 0.5), (4.5, 5.5), portals(cm, cells))
    assert polyline_free(b, path)
    assert polyline_free_sampled(b, path)
    # taut: start -> inner corner (4, 1) -> goal
    assert len(path) == 3
    assert np.allclose(path[1], (4.0, 1.0))
    assert polyline_length(path) == pytest.approx(np.hypot(3.5, 0.5) + np.hypot(0.5, 4.5))


def test_shorten_never_lengthens_and_stays_free():
    rng = np.random.default_rng(5)
    b = rng.random((30, 30)) < 0.2
    b[0, 0] = False
    pts = [(0.5, 0.5)]
    x, y = 0, 0
    while (x, y) != (29, 29):  # a staircase walk of 4-connected steps, clearing its own way
        if y == 29 or (x < 29 and rng.random() < 0.5):
            x += 1
        else:
            y += 1
        b[y, x] = False
        pts.append((x + 0.5, y + 0.5))
    pts = np.array(pts)
    assert polyline_free(b, pts)
    s = shorten(b, pts)
    assert polyline_free(b, s) and polyline_free_sampled(b, s)
    assert polyline_length(s) <= polyline_length(pts) + 1e-9
    assert np.allclose(s[0], pts[0]) and np.allclose(s[-1], pts[-1])


def test_tighten_pulls_a_detour_taut_and_stays_free():
    b = np.zeros((40, 40), bool)
    b[10:30, 18:22] = True  # one block; a wide detour around it
    pts = np.array([(2.0, 20.0), (2.0, 38.0), (38.0, 38.0), (38.0, 20.0)])
    assert polyline_free(b, pts)
    t = tighten(b, pts)
    assert polyline_free(b, t) and polyline_free_sampled(b, t, step=0.01) and polyline_free_exact(b, t)
    assert np.allclose(t[0], pts[0]) and np.allclose(t[-1], pts[-1])
    # the taut path passes the block's top corners (18, 30) and (22, 30)
    taut = np.hypot(16, 10) + 4 + np.hypot(16, 10)
    assert polyline_length(t) <= polyline_length(pts)
    assert polyline_length(t) == pytest.approx(taut, rel=2e-3)


def test_first_blocked_and_the_valid_prefix_agree_with_segment_by_segment_tests():
    from mnhs_ompl.pathgeom import first_blocked
    from mnhs_ompl.planning import valid_prefix

    rng = np.random.default_rng(15)
    seen = set()
    for _ in range(300):
        b = random_map(rng, 20, 24, "random")
        pts = rng.uniform(0, 20, (int(rng.integers(1, 9)), 2))
        ref = next((i for i in range(len(pts) - 1) if not segment_free(b, pts[i], pts[i + 1])), -1)
        assert first_blocked(b, pts) == ref
        assert np.array_equal(valid_prefix(b, pts), pts if ref < 0 else pts[:ref + 1])
        seen.add(min(ref, 1))
    assert seen == {-1, 0, 1}  # free polylines, a broken first segment and later ones all occur


def test_drop_straight_keeps_the_turns_and_the_same_polyline():
    from mnhs_ompl.pathgeom import drop_straight

    pts = np.array([[0.2, 0.3], [1.5, 0.5], [2.5, 0.5], [3.5, 0.5], [4.5, 1.5], [5.5, 2.5], [5.5, 3.5],
                    [5.5, 2.5], [6.0, 2.5]])
    out = drop_straight(pts)
    assert out.tolist() == [[0.2, 0.3], [1.5, 0.5], [3.5, 0.5], [5.5, 2.5], [5.5, 3.5], [5.5, 2.5], [6.0, 2.5]]
    assert polyline_length(out) == pytest.approx(polyline_length(pts))
    assert drop_straight(pts[:2]).tolist() == pts[:2].tolist()


def test_shorten_in_slices_is_shorten_and_stops_between_slices():
    from mnhs_ompl.pathgeom import shorten_in_slices
    from mnhs_ompl.search.astar import grid_astar

    b = np.zeros((120, 120), bool)
    for i, x in enumerate(range(15, 120, 15)):  # walls with their gap at alternate ends: a winding path
        b[:-3, x] = True
        if i % 2:
            b[:, x] = b[::-1, x]
    cells = grid_astar(b, (0, 0), (119, 119)).cells
    raw = cells + 0.5
    ref = shorten(b, raw)
    polls = []
    got = shorten_in_slices(b, raw, lambda: polls.append(1) or False, 16)
    assert np.array_equal(got, ref) and len(polls) >= 2
    assert shorten_in_slices(b, raw, lambda: True, 16) is None
    assert np.array_equal(shorten_in_slices(b, raw[:2], lambda: True, 16), raw[:2])  # nothing to slice
