"""Generation 1's second level (``HMNHSParams.route_regions``, ``hierarchy._regions``): regions of blocks of
chunks, the route over them first, then over the components of the regions on it and their neighbours
(issue 11: the growth of the route with the map's side; HPA*'s multi-level abstraction)."""
import numpy as np
import pytest

import mnhs_ompl.hierarchy.corridor as corridor
from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import NoPathError
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.search import grid_astar
from reference import random_map
from segments_reference import polyline_free_exact


def test_a_region_is_connected_inside_its_block():
    """Every region lies in one block of group x group chunks, its components are joined by crossings
    inside it (a flood over them from one component reaches all), and every crossing between two regions
    joins two blocks or two parts of one block that no inside crossing joins."""
    rng = np.random.default_rng(4)
    b = random_map(rng, 120, 120, "maze")
    cm = ComponentMap(CSpaceGrid(b), 6)
    lv = corridor._Regions(cm, 3)
    block = (cm.comp_chunk % cm.mx) // 3 + 1000 * ((cm.comp_chunk // cm.mx) // 3)
    inside = {}
    for a, c in cm.crossings[:, :2]:
        if block[a] == block[c]:
            inside.setdefault(int(a), []).append(int(c))
            inside.setdefault(int(c), []).append(int(a))
    for r in range(lv.nr):
        comps = lv.clist[lv.cindptr[r]:lv.cindptr[r + 1]]
        assert comps.size and (lv.region[comps] == r).all() and len(set(block[comps].tolist())) == 1
        seen, todo = {int(comps[0])}, [int(comps[0])]
        while todo:
            for c in inside.get(todo.pop(), []):
                if c not in seen:
                    seen.add(c)
                    todo.append(c)
        assert seen == set(comps.tolist())
    assert lv.nr < cm.n  # the level is coarser


@pytest.mark.parametrize("kind,seed", [("maze", 1), ("maze", 2), ("wall", 3), ("random", 4), ("blocks", 5)])
def test_two_levels_keep_every_promise(monkeypatch, kind, seed):
    """With the second level on every map (threshold 0): the same answers as one level where no path
    exists (NoPathError exactly when A* finds none), every path exact, within 1.05 x the 8-connected
    optimum; on mazes the route reads fewer crossings."""
    monkeypatch.setattr(corridor, "REGION_MIN_CROSSINGS", 0)
    rng = np.random.default_rng(seed)
    b = random_map(rng, 200, 200, kind)
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    one, two = HMNHSParams(chunk=10, route_regions=None), HMNHSParams(chunk=10, route_regions=3)
    exp1 = exp2 = 0
    for _ in range(10):
        (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
        s, g = (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5)
        try:
            opt = grid_astar(b, (int(sx), int(sy)), (int(gx), int(gy))).length
        except NoPathError:
            for p in (one, two):
                with pytest.raises(NoPathError):
                    hmnhs(grid, s, g, p)
            continue
        r1, r2 = hmnhs(grid, s, g, one), hmnhs(grid, s, g, two)
        for r in (r1, r2):
            ok, why = polyline_free_exact(b, r.path_uv)
            assert r.certain and ok, why
            assert np.allclose(r.path_uv[0], s) and np.allclose(r.path_uv[-1], g)
            assert r.length <= 1.05 * opt + 1e-9
        exp1 += r1.generations[0].expanded
        exp2 += r2.generations[0].expanded
    if kind == "maze":
        assert exp2 < exp1


def test_the_second_level_needs_a_large_component_map(monkeypatch):
    """Below ``REGION_MIN_CROSSINGS`` crossings the route is over the components alone (no regions built)."""
    rng = np.random.default_rng(7)
    b = random_map(rng, 120, 120, "maze")
    grid = CSpaceGrid(b)
    built = []
    real = corridor._Regions

    def counting(*a):
        built.append(a)
        return real(*a)

    monkeypatch.setattr(corridor, "_Regions", counting)
    free = np.argwhere(~b)
    (sy, sx), (gy, gx) = free[0], free[-1]
    s, g = (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5)
    p = HMNHSParams(chunk=6, route_regions=4)
    cm = ComponentMap(grid, 6)
    monkeypatch.setattr(corridor, "REGION_MIN_CROSSINGS", cm.ncross + 1)
    hmnhs(grid, s, g, p)
    assert not built
    monkeypatch.setattr(corridor, "REGION_MIN_CROSSINGS", cm.ncross)
    hmnhs(grid, s, g, p)
    assert len(built) == 1
