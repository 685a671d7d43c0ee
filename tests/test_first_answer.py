"""The anytime first answer of the components engine (issue 11: "anytime answers after that only get
shorter"; paper section 3: stopped at any time, the robot moves along the best path generated so far).

Before the local A*, generation 1's route is refined component by component into unit cells
(``HMNHSParams.first_answer``, ``_refine.refine_route``); that path is the first collision-free answer,
a stop after it returns it complete and exact, and the final path replaces it only when shorter.
"""
from dataclasses import replace

import numpy as np
import pytest

import mnhs_ompl.hierarchy.corridor as corridor
import mnhs_ompl.planning as planning
from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.hierarchy import _refine as R
from mnhs_ompl.planning import plan_grid
from reference import random_map
from segments_reference import polyline_free_exact

START, GOAL = (10.5, 10.5), (230.5, 230.5)


def _pocket() -> np.ndarray:
    """240 x 240: a wall across the diagonal from START to GOAL (the bundled world "single", smaller)."""
    y, x = np.mgrid[0:240, 0:240] + 0.5
    return (np.abs(x + y - 240) / 2**0.5 <= 5) & (np.abs(x - y) / 2**0.5 <= 60)


def _exact(b, path, start, goal) -> bool:
    ok, why = polyline_free_exact(b, path)
    return ok and np.allclose(path[0], start) and np.allclose(path[-1], goal)


def _valid_chain(b: np.ndarray, flat: np.ndarray, s_cell: int, t_cell: int) -> bool:
    """Free cells from s_cell to t_cell, each step to one of the 8 neighbours, a corner step only with both
    edge neighbours free (the Moving AI rule), no cell twice."""
    ny, nx = b.shape
    xs, ys = flat % nx, flat // nx
    if flat[0] != s_cell or flat[-1] != t_cell or len(set(flat.tolist())) != flat.size or b[ys, xs].any():
        return False
    for x0, y0, x1, y1 in zip(xs[:-1], ys[:-1], xs[1:], ys[1:]):
        if max(abs(x1 - x0), abs(y1 - y0)) != 1:
            return False
        if x0 != x1 and y0 != y1 and (b[y0, x1] or b[y1, x0]):
            return False
    return True


def _recording(monkeypatch, grid):
    firsts = []
    real = corridor._first_path

    def rec(*a, **k):
        out = real(*a, **k)
        if a[0] is grid:  # not a warm-up query (plan_grid loads the kernels on small maps first)
            firsts.append(out)
        return out

    monkeypatch.setattr(corridor, "_first_path", rec)
    return firsts


def test_the_first_answer_is_exact_and_the_final_path_is_the_one_without_it(monkeypatch):
    b = _pocket()
    grid = CSpaceGrid(b)
    firsts = _recording(monkeypatch, grid)
    res = hmnhs(grid, START, GOAL)
    plain = hmnhs(grid, START, GOAL, HMNHSParams(first_answer=False))
    assert len(firsts) == 1 and res.first_free_length is not None and plain.first_free_length is None
    flat, path, length = firsts[0][:3]
    assert _valid_chain(b, flat, 10 * 240 + 10, 230 * 240 + 230) and _exact(b, path, START, GOAL)
    assert res.certain and not res.stopped and _exact(b, res.path_uv, START, GOAL)
    assert res.length <= res.first_free_length == pytest.approx(length)
    assert res.length == pytest.approx(plain.length, abs=1e-9)  # the local A* is not changed by it
    assert res.time_to_first_free_s is not None and res.time_to_first_free_s <= res.time_s


def test_a_stop_right_after_the_first_answer_returns_it_complete_and_exact(monkeypatch):
    b = _pocket()
    grid = CSpaceGrid(b)
    ready = _recording(monkeypatch, grid)
    asked_after = []

    def stop() -> bool:
        if ready:
            asked_after.append(1)
        return bool(ready)

    res = hmnhs(grid, START, GOAL, stop=stop)
    assert len(ready) == 1 and ready[0] is not None and len(asked_after) == 1  # stopped at its first ask
    assert res.stopped and res.certain and _exact(b, res.path_uv, START, GOAL)
    assert res.length == pytest.approx(ready[0][2]) and res.first_free_length == pytest.approx(res.length)
    final = hmnhs(grid, START, GOAL)
    assert final.length < res.length  # the stop cut a longer search short: the first answer is all there is
    ready.clear()
    asked_after.clear()
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop)
    out = plan_grid(grid, START, GOAL, "hmnhs", time_limit=5.0)
    assert out.status == "exact" and len(ready) == 1
    assert out.length == pytest.approx(res.length * grid.resolution)


def test_a_stop_inside_the_refinement_returns_the_coarse_route(monkeypatch):
    """Out of time between two components of the refinement (a budget of one expansion): generation 1's
    path through the crossings, not verified, flagged stopped."""
    grid = CSpaceGrid(_pocket())
    monkeypatch.setattr(corridor, "CELL_BUDGET", 1)
    calls = []
    real = R.refine_route

    def counting(*a):
        calls.append(1)
        return real(*a)

    monkeypatch.setattr(R, "refine_route", counting)
    res = hmnhs(grid, START, GOAL, stop=lambda: bool(calls))
    assert len(calls) == 1 and res.stopped and not res.certain and res.from_generation == 1
    assert np.allclose(res.path_uv[0], START) and np.allclose(res.path_uv[-1], GOAL)


@pytest.mark.parametrize("kind,seed", [("random", 3), ("random", 5), ("blocks", 7), ("blocks", 11), ("maze", 13),
                                       ("maze", 17)])
def test_the_final_path_is_never_longer_than_the_first_answer(monkeypatch, kind, seed):
    """Every long query of a random map: the first answer a valid cell chain and exact, the final path
    exact and the shorter of the first answer and the path without it (mazes: route components walked
    down the exact distances the local A* made, ``_refine._descend``)."""
    rng = np.random.default_rng(seed)
    b = random_map(rng, 160, 160, kind)
    grid = CSpaceGrid(b)
    firsts = _recording(monkeypatch, grid)
    monkeypatch.setattr(corridor, "FIRST_AFTER", 1)  # made for every query the local A* does not end at once
    free = np.argwhere(~b)
    plain = HMNHSParams(first_answer=False)
    refined = 0
    for _ in range(12):
        (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
        s, g = (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5)
        try:
            ref = hmnhs(grid, s, g, plain)
        except Exception as e:  # noqa: BLE001 - the same answer (NoPathError) is required of both
            with pytest.raises(type(e)):
                hmnhs(grid, s, g)
            continue
        firsts.clear()
        res = hmnhs(grid, s, g)
        assert res.certain and _exact(b, res.path_uv, s, g)
        if not firsts:  # a short query (the flat search) or the straight segment
            assert res.length == pytest.approx(ref.length, abs=1e-9)
            continue
        refined += 1
        flat, path, length = firsts[0][:3]
        assert _valid_chain(b, flat, int(sy) * b.shape[1] + int(sx), int(gy) * b.shape[1] + int(gx))
        assert _exact(b, path, s, g) and res.first_free_length == pytest.approx(length)
        # the local A*'s path unless the first answer is shorter (then that one stays)
        assert res.length == pytest.approx(min(ref.length, length), abs=1e-9)
    assert refined > 0


def test_a_map_s_kept_fields_are_walked_down_instead_of_searched(monkeypatch):
    """A maze query asked again: the route components whose exact distances a fields-guided local A*
    made on this map are walked down them (``_refine._descend``, one step a cell, no search), so the
    second first answer expands fewer cells; it stays a valid cell chain and exact."""
    rng = np.random.default_rng(23)
    b = random_map(rng, 160, 160, "maze")
    grid = CSpaceGrid(b)
    firsts = _recording(monkeypatch, grid)
    monkeypatch.setattr(corridor, "FIRST_AFTER", 1)
    p = HMNHSParams(corridor_heuristic="fields")
    free = np.argwhere(~b)
    (sy, sx), (gy, gx) = free[0], free[-1]
    s, g = (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5)
    for _ in range(2):
        res = hmnhs(grid, s, g, p)
        assert res.certain and _exact(b, res.path_uv, s, g)
    assert len(firsts) == 2
    for flat, path, length, *_ in firsts:
        nx = b.shape[1]  # 159: grid_maze's odd side
        assert _valid_chain(b, flat, int(sy) * nx + int(sx), int(gy) * nx + int(gx)) and _exact(b, path, s, g)
    assert firsts[1][3] < firsts[0][3]


def test_the_first_answer_is_made_only_for_a_local_astar_that_runs_past_first_after(monkeypatch):
    """The local A* waits for the first answer after FIRST_AFTER expansions: a query it answers sooner
    makes none (its own path is the first one), a longer one makes it exactly once; the final path is
    the same either way."""
    b = _pocket()
    grid = CSpaceGrid(b)
    firsts = _recording(monkeypatch, grid)
    long = hmnhs(grid, START, GOAL)
    assert len(firsts) == 1 and long.generations[-1].local_expanded > corridor.FIRST_AFTER
    monkeypatch.setattr(corridor, "FIRST_AFTER", long.generations[-1].local_expanded + 1)
    firsts.clear()
    sooner = hmnhs(grid, START, GOAL)
    assert not firsts and sooner.first_free_length is None and sooner.time_to_first_free_s is not None
    assert sooner.length == pytest.approx(long.length, abs=1e-9) and sooner.certain


@pytest.mark.parametrize("heuristic,first_then_search", [("fields", True), ("octile", False)])
def test_a_fields_guided_local_astar_waits_for_the_first_answer_before_it_starts(monkeypatch, heuristic,
                                                                                 first_then_search):
    """Guided by fields (a winding route), the local A* makes its fields as it starts, which costs
    milliseconds: the first answer comes before it. Guided by the octile distance it starts first and
    waits for the first answer after FIRST_AFTER expansions."""
    grid = CSpaceGrid(_pocket())
    order = []
    real_first, real_search = corridor._first_path, corridor.K.corridor_astar

    def first(*a):
        order.append("first")
        return real_first(*a)

    def search(*a):
        order.append("search")
        return real_search(*a)

    monkeypatch.setattr(corridor, "_first_path", first)
    monkeypatch.setattr(corridor.K, "corridor_astar", search)
    res = hmnhs(grid, START, GOAL, HMNHSParams(corridor_heuristic=heuristic))
    assert res.certain and res.first_free_length is not None and "first" in order and "search" in order
    assert (order.index("first") < order.index("search")) == first_then_search


def test_a_route_through_a_component_twice_gives_a_simple_path():
    """A route a -> b -> a -> b (a detour generation 1 could take) refines to a path without the loop."""
    b = np.zeros((12, 24), bool)
    b[:, 12] = True
    b[5:7, 12] = False  # one gap: the left and right chunks (chunk 12) meet there
    cm = ComponentMap(CSpaceGrid(b), 12)
    left, right = cm.label[2 * 24 + 2], cm.label[2 * 24 + 20]
    x = next(i for i in range(cm.ncross) if {int(cm.crossings[i, 0]), int(cm.crossings[i, 1])} == {left, right})
    route = np.array([left, right, left, right], np.int32)
    entered = np.array([-1, x, x, x], np.int32)
    n = 12 * 12  # the search arrays hold a chunk
    seen = np.zeros(n, np.int32)
    out = np.empty(b.size, np.int32)
    ctr = np.zeros(4, np.int64)
    s_cell, t_cell = 2 * 24 + 2, 9 * 24 + 20
    k = R.refine_route(b, cm.label, route, 4, entered, cm.crossings, cm.xmx, cm.xmy, cm.comp_chunk, cm.mx, cm.chunk,
                       s_cell, t_cell, 1.5, seen, 1, np.empty(n, np.uint8), np.empty(n), np.empty(n, np.int32),
                       np.empty(n, np.int32), np.empty(n), np.empty(n, np.int32), out, ctr, 1 << 62, np.empty(0),
                       np.empty(0, np.int32), np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int32))
    assert k > 0 and _valid_chain(b, out[:k], s_cell, t_cell)


def test_warm_up_runs_the_first_answer(monkeypatch):
    """warm_up reaches the refinement of the first answer (loading kernels inside a time limit costs tens
    of milliseconds, issue 15), which its small map's local A* ends too soon to wait for."""
    calls = []
    real = R.refine_route

    def counting(*a):
        calls.append(real(*a))
        return calls[-1]

    monkeypatch.setattr(R, "refine_route", counting)
    corridor.warm_up_steps()
    assert len(calls) == 1 and calls[0] > 0
