"""Exact segment check, funnel and shortening on the C-space unit grid (issue 3, part 4)."""
import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.paths import funnel, polyline_free, polyline_length, portals, segment_free, shorten
from reference import point_free, polyline_free_sampled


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
    from mnhs_ompl.paths import tighten

    b = np.zeros((40, 40), bool)
    b[10:30, 18:22] = True  # one block; a wide detour around it
    pts = np.array([(2.0, 20.0), (2.0, 38.0), (38.0, 38.0), (38.0, 20.0)])
    assert polyline_free(b, pts)
    t = tighten(b, pts)
    assert polyline_free(b, t) and polyline_free_sampled(b, t, step=0.01)
    assert np.allclose(t[0], pts[0]) and np.allclose(t[-1], pts[-1])
    # the taut path passes the block's top corners (18, 30) and (22, 30)
    taut = np.hypot(16, 10) + 4 + np.hypot(16, 10)
    assert polyline_length(t) <= polyline_length(pts)
    assert polyline_length(t) == pytest.approx(taut, rel=2e-3)
