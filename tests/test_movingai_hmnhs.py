"""HMNHS on a real Moving AI map (tests/data/AR0500SR, 200 queries; issue 15): every query gets an exact
path that an independent exact check accepts (no squeezing between diagonally blocked cells), from the
start cell centre to the goal cell centre, never shorter than the straight line; any-angle paths are
shorter than the 8-connected optimum on most queries."""
from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.movingai import read_map, read_scenario
from movingai_data import BUNDLED_MAP, BUNDLED_SCEN
from segments_reference import polyline_free_exact

#: today's worst query is 1.73 x the 8-connected optimum (issue 11 tightens this to 1.05)
WORST_RATIO = 2.0


@pytest.fixture(scope="module")
def solved():
    blocked = read_map(BUNDLED_MAP)
    grid = load_world(BUNDLED_MAP).cspace
    assert np.array_equal(grid.blocked, blocked)  # a point agent: the C-space is the map itself
    out = []
    for q in read_scenario(BUNDLED_SCEN):
        s = (q.start[0] + 0.5, q.start[1] + 0.5)
        g = (q.goal[0] + 0.5, q.goal[1] + 0.5)
        out.append((q, s, g, hmnhs(grid, s, g, HMNHSParams(chunk=32))))
    return blocked, out


def test_hmnhs_on_every_query_of_the_shipped_map(solved):
    blocked, results = solved
    ratios = []
    for k, (q, s, g, res) in enumerate(results):
        assert res.certain and not res.stopped, k
        pts = np.asarray(res.path_uv, float)
        assert np.allclose(pts[0], s) and np.allclose(pts[-1], g), k
        ok, why = polyline_free_exact(blocked, pts)
        assert ok, (k, q.start, q.goal, why)
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        assert math.isclose(length, res.length, rel_tol=1e-9), k
        assert length >= math.dist(s, g) - 1e-9, k
        ratios.append(length / q.optimal)
    assert len(ratios) == 200
    assert max(ratios) <= WORST_RATIO, max(ratios)
    assert statistics.median(ratios) < 1.0  # any-angle shortcuts beat the 8-connected optimum



def test_the_exact_reference_catches_dips_and_squeezes():
    """The reference itself: a segment 1e-12 into a blocked cell and one through a pinch vertex fail."""
    b = np.zeros((4, 4), bool)
    b[1, 2] = True  # cell (x=2, y=1)
    assert polyline_free_exact(b, [(0.5, 0.5), (3.5, 3.5)])[0]  # grazes the corner (2, 2)
    assert polyline_free_exact(b, [(0.5, 1.0), (3.5, 1.0)])[0]  # along its top edge
    assert not polyline_free_exact(b, [(0.5, 1.0 + 1e-12), (3.5, 1.0 + 1e-12)])[0]
    b[2, 1] = True  # (x=1, y=2): now (2, 2) is a pinch between diagonally blocked cells
    ok, why = polyline_free_exact(b, [(0.5, 0.5), (3.5, 3.5)])
    assert not ok and "squeezes through the vertex (2, 2)" in why
    assert not polyline_free_exact(b, [(0.5, 2.0), (3.5, 2.0)])[0]  # along y = 2 through the pinch
    assert not polyline_free_exact(b, [(1.5, 1.5), (2.0, 2.0), (2.5, 2.5)])[0]  # a joint at the pinch
