"""The transit guidance of the local A* (``corridor_heuristic="transit"``, issue 11): HPA*'s transition
points with exact distances inside each component (``hierarchy._transit``, ``hierarchy.transit``)."""
from __future__ import annotations

import numpy as np
import pytest

from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.hierarchy import corridor as CO
from mnhs_ompl.hierarchy.transit import TransitSpace
from mnhs_ompl.search import grid_astar
from reference import polyline_free_exact, random_map

TRANSIT = dict(corridor_heuristic="transit", chunk=8, flat_below=0.0, direct_check=False)


def rooms(side: int, k: int, rng) -> np.ndarray:
    """Square rooms of side k behind 1-cell walls, a door in about two walls of three."""
    b = np.zeros((side, side), bool)
    b[k::k + 1, :] = True
    b[:, k::k + 1] = True
    for y in range(k, side, k + 1):
        for x0 in range(0, side, k + 1):
            if rng.random() < 0.7:
                b[y, min(x0 + int(rng.integers(0, k)), side - 1)] = False
    for x in range(k, side, k + 1):
        for y0 in range(0, side, k + 1):
            if rng.random() < 0.7:
                b[min(y0 + int(rng.integers(0, k)), side - 1), x] = False
    return b


def _map(kind: str, rng) -> np.ndarray:
    if kind == "rooms":
        return rooms(int(rng.integers(50, 90)), int(rng.integers(3, 9)), rng)
    return random_map(rng, int(rng.integers(40, 90)), int(rng.integers(40, 90)), kind)


@pytest.mark.parametrize("kind", ["random", "blocks", "maze", "rooms"])
def test_every_transit_point_is_a_crossing_of_its_two_components(kind):
    """A point's two vertices are free 4-adjacent cells on either side of a chunk border, in the two
    components its crossing joins; every crossing has a point, at most ``spacing`` border cells apart."""
    rng = np.random.default_rng(5)
    for _ in range(4):
        b = _map(kind, rng)
        ny, nx = b.shape
        cm = ComponentMap(CSpaceGrid(b), 8)
        ts = TransitSpace(cm, spacing=4)
        cells = ts.vcell.reshape(-1, 2)
        assert cells.shape[0] >= cm.ncross
        for p, q in cells:
            (py, px), (qy, qx) = divmod(int(p), nx), divmod(int(q), nx)
            assert abs(px - qx) + abs(py - qy) == 1 and not b[py, px] and not b[qy, qx]
            assert px // 8 != qx // 8 or py // 8 != qy // 8  # across a chunk border
            a, c = int(cm.label[p]), int(cm.label[q])
            assert a != c and any({a, c} == {int(x[0]), int(x[1])} for x in cm.crossings)
        for c in range(cm.n):  # the per-component lists hold exactly the component's vertices
            vs = ts.vlist[ts.vindptr[c]:ts.vindptr[c + 1]]
            assert all(int(cm.label[ts.vcell[v]]) == c for v in vs)
        assert ts.vindptr[-1] == ts.nv


@pytest.mark.parametrize("kind", ["random", "blocks", "maze", "rooms"])
def test_the_backward_search_costs_a_real_path_near_the_optimum(kind):
    """Over every component, the start's cost along the transition points is the length of a path
    (never below the 8-connected optimum) and near it (a point is at most half its spacing from where a
    shortest path crosses)."""
    rng = np.random.default_rng(17)
    checked = 0
    for _ in range(5):
        b = _map(kind, rng)
        cm = ComponentMap(CSpaceGrid(b), 8)
        ts = TransitSpace(cm)
        mark = np.zeros(cm.n, np.int32)  # every component at stamp 0
        free = np.argwhere(~b)
        for _ in range(6):
            s, g = free[rng.integers(len(free))], free[rng.integers(len(free))]
            try:
                opt = grid_astar(b, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))).length
            except NoPathError:
                continue
            nx = b.shape[1]
            cost = ts.search(cm, b, mark, 0, int(s[0] * nx + s[1]), int(g[0] * nx + g[1]), None)
            if cm.label[s[0] * nx + s[1]] == cm.label[g[0] * nx + g[1]] and cost == np.inf:
                continue  # one component and no point between: the local A* alone
            assert opt - 1e-9 <= cost <= 1.1 * opt + 8.0
            checked += 1
    assert checked >= 15


@pytest.mark.parametrize("kind", ["random", "blocks", "maze", "rooms"])
def test_transit_guided_paths_are_exact_and_short(kind):
    """Every answer guided by the transit points is exact (the independent fraction check), from the
    start to the goal, within 1.05 x the 8-connected optimum; its local A* expands about its path."""
    rng = np.random.default_rng(29)
    ratio = []
    for _ in range(5):
        b = _map(kind, rng)
        grid = CSpaceGrid(b)
        free = np.argwhere(~b)
        for _ in range(4):
            s, g = free[rng.integers(len(free))], free[rng.integers(len(free))]
            try:
                a = grid_astar(b, (int(s[1]), int(s[0])), (int(g[1]), int(g[0])))
            except NoPathError:
                with pytest.raises(NoPathError):
                    hmnhs(grid, (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5), HMNHSParams(**TRANSIT))
                continue
            su, gu = (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5)
            r = hmnhs(grid, su, gu, HMNHSParams(**TRANSIT))
            assert r.certain and polyline_free_exact(b, r.path_uv)
            assert np.allclose(r.path_uv[0], su) and np.allclose(r.path_uv[-1], gu)
            assert r.length <= 1.05 * a.length + 1e-9
            if a.length > 30 and len(r.generations) > 1:
                ratio.append(r.generations[-1].local_expanded / a.expanded)
    if kind in ("maze", "rooms"):  # winding maps: A* floods, the guided search follows its path
        assert ratio and float(np.median(ratio)) < 0.5


def test_fields_are_kept_for_later_queries_and_a_full_arena_still_answers(monkeypatch):
    """The fields are map knowledge: a second query on the map makes none it already has; an arena with
    room for one field at most falls back to octile distances between points and still answers exactly."""
    rng = np.random.default_rng(3)
    b = rooms(80, 6, rng)
    grid = CSpaceGrid(b)
    opt = grid_astar(b, (1, 1), (78, 77)).length
    p = HMNHSParams(**TRANSIT)
    hmnhs(grid, (1.5, 1.5), (78.5, 77.5), p)
    ts = next(rs.transit for cm, rs in CO._route_spaces.values() if cm.grid is grid)
    made = int(ts.meta[2])
    assert made > 0
    r = hmnhs(grid, (1.5, 1.5), (78.5, 77.5), p)
    assert int(ts.meta[2]) == made and r.length <= 1.05 * opt
    monkeypatch.setattr("mnhs_ompl.hierarchy.transit.TRANSIT_BYTES", 8)
    grid2 = CSpaceGrid(b.copy())
    r = hmnhs(grid2, (1.5, 1.5), (78.5, 77.5), p)
    ts2 = next(rs.transit for cm, rs in CO._route_spaces.values() if cm.grid is grid2)
    assert ts2.arena.shape[0] == 64 and r.certain and polyline_free_exact(b, r.path_uv)


def test_a_stop_in_the_backward_search_gives_an_honest_answer(monkeypatch):
    """stop() is asked every ``TRANSIT_SLICE`` fields: a stop there ends the query with a path that is
    valid (the first answer, a path that stops short, or the coarse route marked not certain), or
    SearchStopped before any."""
    monkeypatch.setattr("mnhs_ompl.hierarchy.transit.TRANSIT_SLICE", 1)
    search, cut = TransitSpace.search, []

    def recorded(self, *a):
        out = search(self, *a)
        cut.append(out is None)
        return out

    monkeypatch.setattr(TransitSpace, "search", recorded)
    rng = np.random.default_rng(8)
    b = rooms(90, 5, rng)
    stopped = 0
    for k in range(1, 8):
        grid = CSpaceGrid(b)  # a fresh map: its fields made anew
        calls = [0]

        def stop() -> bool:
            calls[0] += 1
            return calls[0] > k

        try:
            r = hmnhs(grid, (1.5, 1.5), (88.5, 87.5), HMNHSParams(**TRANSIT), stop=stop)
        except SearchStopped:
            stopped += 1
            continue
        if r.certain:
            assert polyline_free_exact(b, r.path_uv)
        stopped += bool(r.stopped)
    assert stopped >= 3 and sum(cut) >= 2  # some of them inside the backward search
