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
#: float round-off: how far (in cells) a segment may enter a blocked cell (measured today: < 1e-8)
ROUND_OFF = 1e-7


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
        ok, why = polyline_free_exact(blocked, pts, tol=ROUND_OFF)
        assert ok, (k, q.start, q.goal, why)
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        assert math.isclose(length, res.length, rel_tol=1e-9), k
        assert length >= math.dist(s, g) - 1e-9, k
        ratios.append(length / q.optimal)
    assert len(ratios) == 200
    assert max(ratios) <= WORST_RATIO, max(ratios)
    assert statistics.median(ratios) < 1.0  # any-angle shortcuts beat the 8-connected optimum


@pytest.mark.xfail(strict=True, reason="issue 11: the package's segment test has a float tolerance; 8 of "
                   "the 200 paths enter a blocked cell by < 1e-8 cells (remove this mark when it passes)")
def test_hmnhs_paths_never_enter_a_blocked_cell_at_all(solved):
    blocked, results = solved
    bad = [k for k, (_q, _s, _g, res) in enumerate(results) if not polyline_free_exact(blocked, res.path_uv)[0]]
    assert bad == []
