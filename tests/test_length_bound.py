"""The bounded second look of the components engine (``HMNHSParams.length_bound``, issue 11's length
target): an unweighted A* whose lower bound proves the final path within the bound of the 8-connected
optimum, or finds the optimum, whose any-angle path then replaces a longer one."""
import sys
from pathlib import Path

import numpy as np
import pytest

from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, corridor, hmnhs
from mnhs_ompl.pathgeom import polyline_free
from mnhs_ompl.search import grid_astar
from reference import polyline_free_exact

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import maps as M  # noqa: E402

# kinds where the octile-guided local A* runs (the route does not wind); 128 a side: the second look
# never reaches its expansion cap (``corridor.SECOND_MIN`` = 128^2), so with every query tried
# (``SECOND_SPAN`` unbounded) the bound always holds
KINDS = [("rooms", {"k": 12}), ("clutter", {"density": 0.25}), ("caves", {}), ("city", {})]


def _queries(b: np.ndarray, rng, n: int):
    free = np.argwhere(~b)
    out = []
    while len(out) < n:
        i, j = rng.choice(len(free), 2, replace=False)
        s, g = (int(free[i][1]), int(free[i][0])), (int(free[j][1]), int(free[j][0]))
        try:
            out.append((s, g, grid_astar(b, s, g).length))
        except NoPathError:
            continue
    return out


def _ratios(b: np.ndarray, queries, p: HMNHSParams) -> list[float]:
    grid = CSpaceGrid(b)
    out = []
    for s, g, opt in queries:
        r = hmnhs(grid, (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5), p)
        assert r.certain and not r.stopped and polyline_free_exact(b, r.path_uv)
        out.append(r.length / opt)
    return out


def test_bound_one_gives_at_most_the_8_connected_optimum(monkeypatch):
    """length_bound = 1, every query tried: every path is at most the 8-connected optimum (any-angle
    paths are shorter), never longer than without the second look and on some queries shorter."""
    monkeypatch.setattr(corridor, "SECOND_SPAN", np.inf)
    rng = np.random.default_rng(7)
    common = dict(chunk=16, flat_below=0, corridor_heuristic="octile", corridor_weight=2.0)
    improved = 0
    for kind, params in KINDS:
        for seed in (11, 12):
            b = M.generate(kind, 128, seed, **params)
            qs = _queries(b, rng, 6)
            off = _ratios(b, qs, HMNHSParams(length_bound=None, **common))
            on = _ratios(b, qs, HMNHSParams(length_bound=1.0, **common))
            assert max(on) <= 1.0 + 1e-9, (kind, seed)
            assert all(a <= b + 1e-9 for a, b in zip(on, off))
            improved += sum(a < b - 1e-9 for a, b in zip(on, off))
    assert improved >= 3  # the weighted (2) local A* alone was longer there


def test_default_bound_on_the_city_miss():
    """fresh seed 202's city1408, query 18: the weighted local A* (1.3) took a staircase 1.144 x the
    optimum, 1.061 x after the any-angle step; the second look finds the optimum (0.956 x)."""
    b = M.generate("city", 1408, 854808107)
    s, g = (1061, 533), (442, 881)
    opt = grid_astar(b, s, g).length
    grid = CSpaceGrid(b)
    sg = ((s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5))
    old = hmnhs(grid, *sg, HMNHSParams(length_bound=None))
    new = hmnhs(grid, *sg, HMNHSParams())
    assert old.length > 1.05 * opt  # the miss is still there without the second look
    assert new.certain and polyline_free_exact(b, new.path_uv)
    assert new.length <= 1.05 * opt and new.length < old.length
    assert new.generations[-1].cost == pytest.approx(opt)  # the cell path is the 8-connected optimum


def test_second_look_keeps_the_stop_promise(monkeypatch):
    """A stop anywhere (also inside the second look) gives SearchStopped before a first path, or a valid
    path; a complete one after the local A* (the first path stays when the second look is cut)."""
    monkeypatch.setattr(corridor, "SECOND_SPAN", np.inf)
    b = M.generate("city", 128, 3)
    rng = np.random.default_rng(5)
    grid = CSpaceGrid(b)
    p = HMNHSParams(chunk=16, flat_below=0, corridor_heuristic="octile", length_bound=1.0)
    (s, g, opt), = _queries(b, rng, 1)
    sg = ((s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5))
    calls = [0]

    def count():
        calls[0] += 1
        return False

    full = hmnhs(grid, *sg, p, stop=count)
    n = calls[0]
    assert n > 2 and full.length <= opt + 1e-9
    for k in range(1, n + 1):
        left = [k]

        def stop():
            left[0] -= 1
            return left[0] < 0

        try:
            r = hmnhs(grid, *sg, p, stop=stop)
        except SearchStopped:
            continue
        assert polyline_free(b, r.path_uv) and np.allclose(r.path_uv[0], sg[0])
        if r.certain:
            assert polyline_free_exact(b, r.path_uv) and np.allclose(r.path_uv[-1], sg[1])


def test_length_bound_is_checked():
    with pytest.raises(ValueError, match="length_bound"):
        HMNHSParams(length_bound=0.9)
    assert "bound=None" in HMNHSParams(length_bound=None).tag()
