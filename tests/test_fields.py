"""The exact in-component distances of ``corridor_heuristic="fields"`` (issue 11, generation 2's estimate)."""
from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import NoPathError
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.hierarchy import _corridor as K
from mnhs_ompl.hierarchy import corridor as CO
from mnhs_ompl.search import grid_astar
from mnhs_ompl.worlds.generate import grid_maze
from reference import OFFS, polyline_free_exact, random_map


def _reference_field(b: np.ndarray, label: np.ndarray, c: int, sources: list[int]) -> dict[int, float]:
    """Dijkstra inside component c (8-connected, no corner cutting) from ``sources`` (flat cells)."""
    ny, nx = b.shape
    d = {v: 0.0 for v in sources}
    pq = [(0.0, v) for v in sources]
    while pq:
        dv, v = heapq.heappop(pq)
        if dv > d[v]:
            continue
        y, x = divmod(v, nx)
        for dx, dy in OFFS:
            X, Y = x + dx, y + dy
            if not (0 <= X < nx and 0 <= Y < ny) or label[Y * nx + X] != c:
                continue
            if dx and dy and (b[y, X] or b[Y, x]):
                continue
            nd = dv + math.hypot(dx, dy)
            if nd < d.get(Y * nx + X, math.inf):
                d[Y * nx + X] = nd
                heapq.heappush(pq, (nd, Y * nx + X))
    return d


@pytest.mark.parametrize("kind", ["random", "blocks", "maze"])
def test_a_field_is_the_exact_distance_inside_its_component(kind):
    """``component_field`` against a plain Dijkstra over the component's cells, to the exit towards a
    neighbour (the cells with a 4-neighbour in it) and to a goal cell."""
    rng = np.random.default_rng(11)
    chunk = 8
    checked = 0
    for _ in range(6):
        b = random_map(rng, int(rng.integers(20, 40)), int(rng.integers(20, 40)), kind)
        ny, nx = b.shape
        cm = ComponentMap(CSpaceGrid(b), chunk)
        lab = cm.label
        arena = np.empty(chunk * chunk)
        lidx = np.empty(nx * ny, np.int32)
        fd, fkey = np.empty(chunk * chunk), np.empty(chunk * chunk)
        fnode, fpos = np.empty(chunk * chunk, np.int32), np.empty(chunk * chunk, np.int32)
        numbered, fmark = np.zeros(cm.n, np.uint8), np.zeros(chunk * chunk, np.int64)
        token = 0
        for c in range(cm.n):
            cells = np.flatnonzero(lab == c)
            targets = [(int(s), None) for s in set(cm.neighbors(c).tolist())] + [(-1, int(rng.choice(cells)))]
            for s, goal in targets:
                if s >= 0:
                    src = [int(v) for v in cells if any(
                        0 <= v % nx + dx < nx and 0 <= v // nx + dy < ny and lab[v + dy * nx + dx] == s
                        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))]
                else:
                    src = [goal]
                token += 1
                k = K.component_field(b, lab, c, s, -1 if goal is None else goal, cm.comp_chunk, cm.mx, chunk, lidx,
                                      numbered, arena, 0, fd, fmark, token, fkey, fnode, fpos)
                assert k == cells.size
                ref = _reference_field(b, lab, c, src)
                assert sorted(lidx[cells]) == list(range(k))  # every cell of c has its own slot, kept
                for v in cells:
                    assert arena[lidx[v]] == pytest.approx(ref[int(v)], abs=1e-9)
                checked += 1
    assert checked > 20


def _maze(seed: int, rooms: int = 40) -> np.ndarray:
    return grid_maze(rooms, rooms, seed=seed)


def test_fields_lead_the_local_astar_along_a_maze():
    """On a maze (narrow corridors: every component of a chunk is mostly blocked) the fields estimate
    makes the local A* expand little besides its path (a perfect maze: its path alone), fewer cells than
    the route estimate, at the same length within 1 %; every path exact."""
    exp = {"fields": 0, "route": 0}
    cells = 0
    for seed in (3, 4, 5):
        b = _maze(seed)
        grid = CSpaceGrid(b)
        free = np.argwhere(~b)
        s, g = free[0], free[-1]
        su, gu = (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5)
        opt = grid_astar(b, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))).length
        lengths = {}
        for mode in exp:
            r = hmnhs(grid, su, gu, HMNHSParams(chunk=16, corridor_heuristic=mode))
            assert r.certain and polyline_free_exact(b, r.path_uv)
            assert r.generations[-1].cost <= 1.05 * opt + 1e-9
            exp[mode] += r.generations[-1].expanded
            lengths[mode] = r.length
            if mode == "fields":
                cells += len(r.cells)
        assert lengths["fields"] <= 1.01 * lengths["route"]
    assert exp["fields"] < exp["route"]
    assert exp["fields"] <= 1.1 * cells


def test_auto_takes_fields_on_a_winding_route_and_keeps_them_for_later_queries():
    """``auto`` guides a winding route by fields; the second query on the map reuses the fields of the
    first (no new arena entries) and finds the same path as with an empty arena."""
    b = _maze(7)
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    s, g = free[0], free[-1]
    su, gu = (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5)
    p = HMNHSParams(chunk=16)
    r1 = hmnhs(grid, su, gu, p)
    cm = [v for v in CO._route_spaces.values() if v[0].grid is grid][0]
    rs = cm[1]
    assert rs.fl is not None and rs.fl[13][0] > 0  # fields were computed
    used = int(rs.fl[13][0])
    r2 = hmnhs(grid, su, gu, p)
    assert int(rs.fl[13][0]) == used
    rs.fl = None
    r3 = hmnhs(grid, su, gu, p)
    for r in (r2, r3):
        assert np.array_equal(r.cells, r1.cells) and r.length == r1.length


def test_a_full_arena_falls_back_to_the_route_estimate(monkeypatch):
    """With room for one field only, the components without one take the route estimate: the path is
    still found, exact and no longer than the corridor bound."""
    monkeypatch.setattr(CO, "FIELD_BYTES", 8 * 2 * 16 * 16)
    b = _maze(8)
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    s, g = free[0], free[-1]
    r = hmnhs(grid, (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5), HMNHSParams(chunk=16, corridor_heuristic="fields"))
    opt = grid_astar(b, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))).length
    assert r.certain and polyline_free_exact(b, r.path_uv)
    assert r.generations[-1].cost <= 1.05 * opt + 1e-9


def test_an_octile_local_astar_stuck_before_a_wall_goes_on_with_the_fields():
    """Bundled single (one wall across the straight line; the route does not wind, so the local A* is
    octile-guided): past ``fields_after`` x the route's cost in expansions the search is filling the
    pocket before the wall; the fields take it round with a fraction of the expansions, at the same
    length, exact."""
    from mnhs_ompl.worlds import load_world

    w = load_world("single")
    grid = w.cspace
    su, gu = grid.to_units(*w.start.xy), grid.to_units(*w.goal.xy)
    opt = grid_astar(grid.blocked, grid.cell_of(*w.start.xy), grid.cell_of(*w.goal.xy)).length
    res = {fa: hmnhs(grid, su, gu, HMNHSParams(fields_after=fa)) for fa in (8.0, None)}
    for r in res.values():
        assert r.certain and polyline_free_exact(grid.blocked, r.path_uv)
        assert np.allclose(r.path_uv[0], su) and np.allclose(r.path_uv[-1], gu)
        assert r.length <= 1.05 * opt
    assert res[8.0].generations[-1].local_expanded * 4 < res[None].generations[-1].local_expanded
    assert res[8.0].length <= 1.01 * res[None].length


@pytest.mark.parametrize("kind", ["random", "blocks", "wall"])
def test_the_switch_to_the_fields_keeps_every_path_exact(kind, monkeypatch):
    """Switched after its first expansions (the open list keyed again, ``rekey_open``), the local A* still
    reaches the goal on every connected query, with an exact path within the length bound."""
    monkeypatch.setattr(CO, "FIELDS_AFTER_MIN", 1)
    switched = []
    rekey = K.rekey_open

    def counted(*a):
        switched.append(int(a[16][1]))  # the open cells keyed again
        rekey(*a)

    monkeypatch.setattr(K, "rekey_open", counted)
    rng = np.random.default_rng(23)
    for _ in range(8):
        b = random_map(rng, int(rng.integers(60, 120)), int(rng.integers(60, 120)), kind)
        grid = CSpaceGrid(b)
        free = np.argwhere(~b)
        for _ in range(3):
            s, g = free[rng.integers(len(free))], free[rng.integers(len(free))]
            try:
                opt = grid_astar(b, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))).length
            except NoPathError:
                continue
            su, gu = (s[1] + 0.5, s[0] + 0.5), (g[1] + 0.5, g[0] + 0.5)
            r = hmnhs(grid, su, gu, HMNHSParams(chunk=8, flat_below=0.0, direct_check=False, fields_after=1e-3))
            assert r.certain and polyline_free_exact(b, r.path_uv)
            assert np.allclose(r.path_uv[0], su) and np.allclose(r.path_uv[-1], gu)
            assert r.length <= 1.05 * opt + 1e-9
    assert sum(n > 0 for n in switched) >= 5
