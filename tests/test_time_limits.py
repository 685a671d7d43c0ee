"""Issue 15: every grid planner honours its stop callback (the time limit, OMPL's termination condition).

Timed tests are flaky on a shared machine, so these check deterministic proxies: the stop callback is
consulted at least every K expansions (or K cells of setup), a stop that fires at once returns "timeout"
with no expansion, and a search cut into budgets expands exactly what an uncut one does. The wall-clock
check is ``benchmarks/time_limits.py`` (each planner's overshoot on a 4000 x 4000 map).
"""
from __future__ import annotations

import sys

import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cells.cellmap import UNIT_SLICE
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import SearchStopped
from mnhs_ompl.pathgeom import polyline_free
from mnhs_ompl.planning import plan_grid, plan_world
from mnhs_ompl.search.astar import SEARCH_BUDGET, STOP_EVERY, grid_astar
from mnhs_ompl.search.mnhs import mnhs_grid


def _maze(n: int = 240, seed: int = 3) -> np.ndarray:
    """Walls with gaps: the search from the bottom-left to the top-right corner expands most cells."""
    rng = np.random.default_rng(seed)
    b = np.zeros((n, n), bool)
    for x in range(8, n - 4, 8):
        b[:, x] = True
        for _ in range(2):
            y = int(rng.integers(1, n - 1))
            b[y - 1:y + 1, x] = False
    return b


class CountingStop:
    """A stop callback that says "stop" at its ``fire_at``-th call (never when None) and counts calls."""

    def __init__(self, fire_at: int | None = None):
        self.fire_at = fire_at
        self.calls = 0

    def __call__(self) -> bool:
        self.calls += 1
        return self.fire_at is not None and self.calls >= self.fire_at


def test_astar_asks_stop_every_k_expansions_and_resumes_exactly():
    b = _maze()
    free = grid_astar(b, (0, 0), (239, 239), record_order=True)
    assert free.expanded > 5 * SEARCH_BUDGET  # the search spans several budgets
    stop = CountingStop()
    cut = grid_astar(b, (0, 0), (239, 239), record_order=True, stop=stop)
    # once before the search, then after every SEARCH_BUDGET expansions until the goal
    assert stop.calls == 1 + free.expanded // SEARCH_BUDGET
    assert np.array_equal(cut.cells, free.cells) and cut.expanded == free.expanded
    assert np.array_equal(cut.order, free.order)  # the same expansions in the same order


@pytest.mark.parametrize("fire_at", [1, 2, 4])
def test_astar_stops_after_the_budgets_it_was_given(fire_at):
    stop = CountingStop(fire_at)
    with pytest.raises(SearchStopped, match=f"stopped after {(fire_at - 1) * SEARCH_BUDGET} expansions"):
        grid_astar(_maze(), (0, 0), (239, 239), stop=stop)
    assert stop.calls == fire_at


def test_astar_setup_asks_stop_between_slices(monkeypatch):
    # the per-query state is O(cells) to write: on a 16 M-cell map it cost ~30 ms of CPU before the
    # first expansion; it is written in slices of SETUP_SLICE cells with a call between two slices
    import mnhs_ompl.search.astar as astar

    b = _maze()
    free = grid_astar(b, (0, 0), (239, 239))
    monkeypatch.setattr(astar, "SETUP_SLICE", 4096)
    slices = -(-b.size // 4096)
    stop = CountingStop()
    cut = grid_astar(b, (0, 0), (239, 239), stop=stop)
    assert stop.calls == slices + free.expanded // SEARCH_BUDGET  # 1 before, slices - 1 between, the budgets
    assert np.array_equal(cut.cells, free.cells) and cut.expanded == free.expanded
    for fire_at in (2, slices):  # during the setup: no expansion yet
        stop = CountingStop(fire_at)
        with pytest.raises(SearchStopped, match="stopped after 0 expansions"):
            grid_astar(b, (0, 0), (239, 239), stop=stop)
        assert stop.calls == fire_at
    stop = CountingStop(slices + 1)  # the first budget is expanded
    with pytest.raises(SearchStopped, match=f"stopped after {SEARCH_BUDGET} expansions"):
        grid_astar(b, (0, 0), (239, 239), stop=stop)


def test_flat_mnhs_setup_and_search_ask_stop():
    b = _maze(300)
    stop = CountingStop()
    res = mnhs_grid(CSpaceGrid(b), (0, 0), (299, 299), alpha=5, stop=stop)
    # the unit map (90 000 cells) is filled in slices, each preceded by a call, then the search runs in
    # budgets of 256 rounds (at most 5 expansions each)
    slices = -(-b.size // (max(1, UNIT_SLICE // b.shape[1]) * b.shape[1]))
    assert stop.calls >= 1 + slices + res.expanded // (256 * 5)
    again = mnhs_grid(b, (0, 0), (299, 299), alpha=5)  # a bool array works too, without stop
    assert np.array_equal(again.cells, res.cells) and again.expanded == res.expanded
    for fire_at in (1, 2):
        with pytest.raises(SearchStopped, match=r"\(0 expansions\)"):
            mnhs_grid(CSpaceGrid(b), (0, 0), (299, 299), alpha=5, stop=CountingStop(fire_at))


def test_unit_map_is_filled_in_slices_under_stop():
    b = _maze(600)  # 360 000 cells: several slices
    rows = max(1, UNIT_SLICE // b.shape[1])
    stop = CountingStop()
    cm = CellMap(CSpaceGrid(b), 1, stop=stop)
    assert stop.calls == -(-b.shape[0] // rows) >= 2
    ref = CellMap(CSpaceGrid(b), 1)
    for name in ("x0", "y0", "w", "h", "gray", "alive", "first_child", "parent"):
        assert np.array_equal(getattr(cm, name)[: cm.n], getattr(ref, name)[: ref.n]), name
    iy, ix = np.divmod(np.arange(b.size), b.shape[1])
    assert np.array_equal(ref.x0[: ref.n], ix) and np.array_equal(ref.y0[: ref.n], iy)
    assert np.array_equal(ref.gray[: ref.n], 1.0 - b.ravel())
    with pytest.raises(SearchStopped):
        CellMap(CSpaceGrid(b), 1, stop=CountingStop(2))


def test_a_stopped_unit_map_is_kept_and_resumed_by_the_next_query():
    # a stop while the unit map is filled keeps the rows filled so far for the next query on the grid
    # (nothing of its O(cells) memory is filled twice or freed inside the time limit)
    b = _maze(600)
    rows = max(1, UNIT_SLICE // b.shape[1])
    slices = -(-b.shape[0] // rows)
    grid = CSpaceGrid(b)
    with pytest.raises(SearchStopped, match=r"\(0 expansions\)"):
        mnhs_grid(grid, (0, 0), (599, 599), alpha=5, stop=CountingStop(4))  # call 1 is before the map: 2 slices filled
    stop = CountingStop()
    res = mnhs_grid(grid, (0, 0), (599, 599), alpha=5, stop=stop)
    fresh = CountingStop()
    ref = mnhs_grid(CSpaceGrid(b), (0, 0), (599, 599), alpha=5, stop=fresh)
    assert fresh.calls - stop.calls == 2  # the resumed map asked only for the slices left
    assert np.array_equal(res.cells, ref.cells) and res.expanded == ref.expanded
    assert slices > 4
    stop = CountingStop()
    again = mnhs_grid(grid, (0, 0), (599, 599), alpha=5, stop=stop)  # complete: no slice at all
    assert fresh.calls - stop.calls == slices
    assert np.array_equal(again.cells, ref.cells) and again.expanded == ref.expanded


@pytest.mark.parametrize("planner", ["astar", "mnhs", "hmnhs"])
def test_a_stop_that_fires_at_once_is_a_timeout(planner):
    b = _maze()
    out = plan_grid(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), planner, time_limit=1e-9)
    assert out.status == "timeout" and not out.waypoints
    assert "0 expansions" in out.message or "before" in out.message


def test_after_the_search_out_of_time_the_cell_path_is_returned_unshortened(monkeypatch):
    """A* finds the goal, then the deadline passes: no line-of-sight shortening, the cell path (valid by
    construction) as an exact plan."""
    import mnhs_ompl.planning as planning

    b = _maze()
    full = plan_grid(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), "astar", time_limit=None)
    monkeypatch.setattr(planning, "_deadline", lambda limit: _after_search_stop())
    out = plan_grid(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), "astar", time_limit=5.0)
    assert out.status == "exact"
    assert len(out.waypoints) > len(full.waypoints)  # the unshortened cell path
    grid = CSpaceGrid(b)
    pts = np.array([grid.to_units(x, y) for x, y, _ in out.waypoints])
    assert polyline_free(b, pts)
    assert out.length == pytest.approx(full.raw_length, rel=1e-9)


def _caller() -> str:
    return sys._getframe(2).f_code.co_name


def _after_search_stop():
    """A stop callback that is False while A* searches and True when the planner asks it after the
    search, before shortening."""
    def stop() -> bool:
        return _caller() == "_unit_outcome"
    return stop


def test_hmnhs_leaves_engine_geometry_skips_shortening_when_out_of_time():
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()
    grid = CSpaceGrid(b)
    calls = {"geometry": 0}

    def stop() -> bool:
        if _caller() == "more":  # asked by the geometry's candidates: out of time there
            calls["geometry"] += 1
            return True
        return False

    p = HMNHSParams(engine="leaves")  # the paper's engine (the components engine is issue 11's)
    res = hmnhs(grid, (0.5, 0.5), (239.5, 239.5), p, stop=stop)
    assert calls["geometry"] >= 1
    ref = hmnhs(grid, (0.5, 0.5), (239.5, 239.5), p)
    assert res.certain and polyline_free(b, res.path_uv)
    assert res.length >= ref.length - 1e-9  # never shorter than the shortened path


@pytest.mark.parametrize("planner", ["astar", "mnhs", "hmnhs"])
def test_plan_world_timeout_on_a_bundled_world(planner):
    from mnhs_ompl.worlds import load_world

    out = plan_world(load_world("maze"), planner, time_limit=1e-9)
    assert out.status == "timeout"


def test_hmnhs_components_engine_stops_before_building_its_map():
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()
    stop = CountingStop(1)
    with pytest.raises(SearchStopped, match=r"\(0 expansions\)"):
        hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), HMNHSParams(engine="components", keep_map=False), stop=stop)
    assert stop.calls == 1


def test_hmnhs_components_engine_skips_shortening_when_out_of_time():
    import linecache

    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()
    p = HMNHSParams(engine="components")
    asked = {"geometry": 0}

    def stop() -> bool:  # True only when asked just before the line-of-sight shortening
        f = sys._getframe(1)
        if "shorten_now" in linecache.getline(f.f_code.co_filename, f.f_lineno):
            asked["geometry"] += 1
            return True
        return False

    ref = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p)
    res = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p, stop=stop)
    assert asked["geometry"] == 1
    assert res.certain and polyline_free(b, res.path_uv)
    assert res.length > ref.length + 1e-6  # the unshortened (taut) path: the maze makes it longer


class StopAfterGeneration:
    """A stop callback that says "stop" from its ``fire_at``-th call after generation ``gen`` was reported
    (``on_generation``), and counts those calls."""

    def __init__(self, gen: int, fire_at: int):
        self.gen, self.fire_at, self.after = gen, fire_at, 0
        self.seen: list[int] = []

    def on_generation(self, tr) -> None:
        self.seen.append(tr.index)

    def __call__(self) -> bool:
        if self.gen in self.seen:
            self.after += 1
        return self.after >= self.fire_at


def test_hmnhs_components_local_astar_asks_stop_and_resumes_exactly(monkeypatch):
    """Generation 2 (the unit-resolution local A*) runs in budgets of CELL_BUDGET expansions, asking stop()
    between them; cut into budgets it finds what the uncut search finds."""
    import mnhs_ompl.hierarchy.corridor as corridor
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()
    p = HMNHSParams(engine="components")
    ref = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p)
    exp2 = ref.generations[1].local_expanded
    monkeypatch.setattr(corridor, "CELL_BUDGET", 64)
    assert exp2 > 10 * 64
    stop = StopAfterGeneration(1, fire_at=10**9)
    cut = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p, stop=stop, on_generation=stop.on_generation)
    # after generation 1: once before generation 2, once per budget, once before the shortening
    assert stop.after >= 1 + exp2 // 64
    assert cut.generations[1].local_expanded == exp2 and np.array_equal(cut.cells, ref.cells)
    assert cut.certain and np.allclose(cut.path_uv, ref.path_uv)


@pytest.mark.parametrize("fire_at", [2, 5])
def test_hmnhs_components_stopped_in_the_local_astar_returns_a_valid_prefix(monkeypatch, fire_at):
    """Out of time inside generation 2 without a first answer: a valid path that stops short of the goal,
    never a colliding one, and plan_grid calls it approximate (with the first answer, tests/
    test_first_answer.py: that one, exact)."""
    import mnhs_ompl.hierarchy.corridor as corridor
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
    import mnhs_ompl.planning as planning

    b = _maze()
    monkeypatch.setattr(corridor, "CELL_BUDGET", 64)
    stop = StopAfterGeneration(1, fire_at)
    res = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), HMNHSParams(engine="components", first_answer=False),
                stop=stop, on_generation=stop.on_generation)
    assert stop.after == fire_at  # no call after the one that said stop
    assert res.stopped and not res.certain and stop.seen == [1, 2]
    assert 0 < res.generations[1].local_expanded <= (fire_at - 1) * 64
    assert polyline_free(b, res.path_uv) and np.allclose(res.path_uv[0], (0.5, 0.5))
    assert not np.allclose(res.path_uv[-1], (239.5, 239.5))
    stop2 = StopAfterGeneration(1, fire_at)
    real = planning.hmnhs

    def with_hook(*a, **k):
        return real(*a, on_generation=stop2.on_generation, **k)

    monkeypatch.setattr(planning, "hmnhs", with_hook)
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop2)
    out = plan_grid(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), "hmnhs", time_limit=5.0, first_answer=False)
    assert out.status == "approximate" and len(out.waypoints) >= 2
    pts = np.array([CSpaceGrid(b).to_units(x, y) for x, y, _ in out.waypoints])
    assert polyline_free(b, pts)


def test_hmnhs_components_short_query_asks_stop():
    """A query short as the crow flies (``flat_below``) but long to walk: the flat A* asks stop()."""
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = np.zeros((300, 300), bool)
    b[:-1, 150] = True  # a wall with its only gap at the far end
    p = HMNHSParams(engine="components")
    ref = hmnhs(CSpaceGrid(b), (145.5, 0.5), (155.5, 0.5), p)  # 10 cells apart, ~600 to walk
    assert ref.certain and ref.expanded > 3 * STOP_EVERY
    stop = CountingStop(2)
    with pytest.raises(SearchStopped, match=f"after {STOP_EVERY} expansions"):
        hmnhs(CSpaceGrid(b), (145.5, 0.5), (155.5, 0.5), p, stop=stop)
    assert stop.calls == 2


def _same_map(a, b) -> None:
    for name in ("label", "size", "cx", "cy", "gray", "comp_chunk", "portals", "indptr", "nbr", "pid"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_component_map_is_built_in_slices_under_stop(monkeypatch):
    import mnhs_ompl.cells.components as components

    monkeypatch.setattr(components, "BUILD_SLICE", 4096)
    grid = CSpaceGrid(_maze())
    stop = CountingStop()
    cm = components.ComponentMap(grid, 16, stop=stop)
    bands, lines = 15, 14 + 14  # a band is a row of chunks (16 x 240 cells)
    per_bands, per_lines = max(1, 4096 // (16 * 240)), 4096 // 240
    assert stop.calls == -(-bands // per_bands) + -(-lines // per_lines)
    _same_map(cm, components.ComponentMap(grid, 16))
    with pytest.raises(SearchStopped, match="component map"):
        components.ComponentMap(grid, 16, stop=CountingStop(3))


@pytest.mark.parametrize("fire_at", [1, 2, 9, 15, 16])
def test_an_interrupted_component_map_is_resumed_not_cached_half_built(monkeypatch, fire_at):
    """A stopped build never lands half-built in the per-grid cache; the next query goes on from where
    it stopped (each slice is done once) and ends with the map an uninterrupted build makes."""
    import mnhs_ompl.cells.components as components

    monkeypatch.setattr(components, "BUILD_SLICE", 4096)
    components.clear_cache()
    grid = CSpaceGrid(_maze())
    whole = CountingStop()
    ref = components.ComponentMap(grid, 16, stop=whole)
    first = CountingStop(fire_at)
    with pytest.raises(SearchStopped):
        components.component_map(grid, 16, stop=first)
    assert first.calls == fire_at
    assert 16 not in components._cache.get(grid, {})
    rest = CountingStop()
    cm = components.component_map(grid, 16, stop=rest)
    assert rest.calls == whole.calls - fire_at + 1
    _same_map(cm, ref)
    assert components.component_map(grid, 16) is cm  # now cached
    components.clear_cache()


def test_hmnhs_stopped_while_building_its_map_resumes_it_next_query(monkeypatch):
    import mnhs_ompl.cells.components as components
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    monkeypatch.setattr(components, "BUILD_SLICE", 4096)
    components.clear_cache()
    grid = CSpaceGrid(_maze())
    p = HMNHSParams(engine="components")
    with pytest.raises(SearchStopped, match=r"\(0 expansions\).*component map"):
        hmnhs(grid, (0.5, 0.5), (239.5, 239.5), p, stop=CountingStop(4))  # call 1 is before the build
    assert components._partial and p.chunk not in components._cache.get(grid, {})
    res = hmnhs(grid, (0.5, 0.5), (239.5, 239.5), p)
    ref = hmnhs(CSpaceGrid(_maze()), (0.5, 0.5), (239.5, 239.5), HMNHSParams(engine="components", keep_map=False))
    assert res.certain and np.allclose(res.path_uv, ref.path_uv)
    assert not components._partial
    with pytest.raises(SearchStopped):
        hmnhs(CSpaceGrid(_maze()), (0.5, 0.5), (239.5, 239.5), HMNHSParams(engine="components", keep_map=False),
              stop=CountingStop(4))
    assert not components._partial  # keep_map=False keeps nothing
    components.clear_cache()


def test_the_local_astars_memory_is_touched_in_slices_under_stop(monkeypatch):
    """The first query on a large grid zero-fills ~21 bytes a cell of fresh memory for the local A*: in
    blocks with stop() asked between them, resumed by the next query, and only the rows it needs."""
    import mnhs_ompl.hierarchy.corridor as corridor

    monkeypatch.setattr(corridor, "FAULT_SLICE", 1000)
    cs = corridor._CellSpace(10_000)
    stop = CountingStop(3)
    assert not cs.fault_in(2500, 9000, stop)  # blocks 2..8; asked after blocks 2, 3, 4: stop at the third
    assert stop.calls == 3 and cs.faulted.tolist() == [False, False, True, True, True] + [False] * 5
    stop = CountingStop()
    assert cs.fault_in(0, 9000, stop)
    assert stop.calls == 5 and cs.faulted.tolist() == [True] * 9 + [False]  # 6 blocks left, asked between
    stop = CountingStop(1)
    assert cs.fault_in(0, 9000, stop) and stop.calls == 0  # nothing left to do: stop is not asked


def test_hmnhs_components_out_of_time_in_the_geometry_returns_the_cell_path_unchecked():
    """Stopped during the any-angle steps (each O(path length)): the cell path without its straight runs'
    interior points, valid by construction, as the verified path (it is: checked here). (With the first
    answer, that one when it is shorter: tests/test_first_answer.py.)"""
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()

    def stop() -> bool:  # out of time as soon as the geometry asks
        return sys._getframe(2).f_code.co_name in ("_any_angle", "_any_angle_steps")

    res = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), HMNHSParams(engine="components", first_answer=False),
                stop=stop)
    assert res.certain and not res.stopped and polyline_free(b, res.path_uv)
    assert res.length == pytest.approx(res.raw_length, rel=1e-12)  # the cell path, not shortened
    assert len(res.path_uv) < len(res.raw_uv) / 2  # straight runs merged


#: the steps of a long query that ask stop() between slices (issue 15: each O(path length), 60-576 ms in
#: one call on a 4000 x 4000 maze; the local A*'s route fields 0.5-0.8 s on a map's first query)
GEOMETRY_STEPS = ("_cell_cost", "_points", "_taut", "_shortcut_steps", "polyline_free_in_slices", "_resolve_fields")


class StopInStep:
    """Counts the calls of each caller; says "stop" at the ``fire_at``-th call from ``where`` (never
    when None)."""

    def __init__(self, where: str | None = None, fire_at: int = 0):
        self.where, self.fire_at, self.fired = where, fire_at, False
        self.calls: dict[str, int] = {}

    def __call__(self) -> bool:
        name = sys._getframe(1).f_code.co_name
        self.calls[name] = self.calls.get(name, 0) + 1
        if name == self.where and self.calls[name] >= self.fire_at:
            self.fired = True
        return self.fired


def _small_slices(monkeypatch) -> None:
    """The slices of a 4000 x 4000 map's path, scaled to the test maze's (~900 cells)."""
    import mnhs_ompl.hierarchy.corridor as corridor

    for name, value in (("FUSED_CELLS", 16), ("FIRST_TAUT_CELLS", 16), ("PATH_SLICE", 64), ("FUNNEL_SLICE", 64),
                        ("TEST_SLICE", 256), ("FIELD_SLICE", 1), ("CELL_BUDGET", 1 << 20)):
        monkeypatch.setattr(corridor, name, value)


def test_a_long_paths_geometry_asks_stop_in_every_step_and_slicing_changes_nothing(monkeypatch):
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

    b = _maze()
    p = HMNHSParams(engine="components")
    ref = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p)
    _small_slices(monkeypatch)
    import mnhs_ompl.hierarchy.corridor as corridor

    fields = {"calls": 0}
    real = corridor.K.resolve_field_part

    def counted(*a):
        fields["calls"] += 1
        return real(*a)

    monkeypatch.setattr(corridor.K, "resolve_field_part", counted)
    stop = StopInStep()
    cut = hmnhs(CSpaceGrid(b), (0.5, 0.5), (239.5, 239.5), p, stop=stop)
    assert len(cut.cells) > 10 * 64
    # the route's fields one component at a time, a poll between two; then the local A* in one budget
    assert fields["calls"] >= 3 and stop.calls["_resolve_fields"] == fields["calls"] - 1
    for step in GEOMETRY_STEPS:
        assert stop.calls.get(step, 0) >= 2, (step, stop.calls)
    assert cut.certain and np.array_equal(cut.path_uv, ref.path_uv) and np.array_equal(cut.cells, ref.cells)


@pytest.mark.parametrize("fire_at", [2, 5])
@pytest.mark.parametrize("step", GEOMETRY_STEPS)
def test_a_stop_inside_a_long_paths_geometry_returns_a_valid_honest_answer(monkeypatch, step, fire_at):
    """Stopped between two slices of any step: "exact" only for a whole path to the goal that passes the
    exact test, "approximate" for a valid path that stops short, "timeout" with nothing."""
    import mnhs_ompl.planning as planning

    b = _maze()
    grid = CSpaceGrid(b)
    _small_slices(monkeypatch)
    stop = StopInStep(step, fire_at)
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop)
    out = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), "hmnhs", time_limit=5.0)
    assert stop.fired, stop.calls
    assert out.status in ("exact", "approximate", "timeout"), out.status
    if out.status == "timeout":  # nothing valid beyond the start
        assert len(out.waypoints) <= 1
        return
    pts = np.array([grid.to_units(x, y) for x, y, _ in out.waypoints])
    assert len(pts) >= 2 and polyline_free(b, pts) and np.allclose(pts[0], (0.5, 0.5))
    assert np.allclose(pts[-1], (239.5, 239.5)) == (out.status == "exact")


def test_astar_traces_a_long_path_in_slices_under_stop(monkeypatch):
    """The walk back along the parents is a cache miss a cell on a large map (~35 ms for a 4000^2
    maze's path in one call): TRACE_SLICE cells at a time, stop() between; the same path; stopped
    inside it, SearchStopped (the path is not made yet)."""
    import mnhs_ompl.search.astar as astar

    b = _maze()
    ref = grid_astar(b, (0, 0), (239, 239))
    monkeypatch.setattr(astar, "TRACE_SLICE", 64)
    slices = -(-len(ref.cells) // 64)
    assert slices >= 3
    budgets = 1 + ref.expanded // SEARCH_BUDGET
    stop = CountingStop()
    cut = grid_astar(b, (0, 0), (239, 239), stop=stop)
    assert stop.calls == budgets + slices - 1
    assert np.array_equal(cut.cells, ref.cells) and cut.length == ref.length and cut.expanded == ref.expanded
    with pytest.raises(SearchStopped, match="tracing the path"):
        grid_astar(b, (0, 0), (239, 239), stop=CountingStop(budgets + 1))
    one = grid_astar(b, (5, 5), (5, 5), stop=CountingStop())  # start == goal: a one-cell trace
    assert one.cells.tolist() == [[5, 5]] and one.length == 0.0


@pytest.mark.parametrize("planner", ["astar", "mnhs"])
def test_unit_planners_shorten_and_check_in_slices_the_same_path(monkeypatch, planner):
    import mnhs_ompl.planning as planning

    b = _maze()
    grid = CSpaceGrid(b)
    ref = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), planner, time_limit=None)
    monkeypatch.setattr(planning, "TEST_SLICE", 256)
    stop = StopInStep()
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop)
    out = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), planner, time_limit=5.0)
    assert stop.calls.get("shorten_in_slices", 0) >= 2 and stop.calls.get("polyline_free_in_slices", 0) >= 1
    assert out.status == ref.status == "exact"
    assert np.array_equal(np.asarray(out.waypoints), np.asarray(ref.waypoints)) and out.length == ref.length


@pytest.mark.parametrize("fire_at", [1, 3])
@pytest.mark.parametrize("step", ["shorten_in_slices", "polyline_free_in_slices"])
@pytest.mark.parametrize("planner", ["astar", "mnhs"])
def test_unit_planners_stopped_in_the_shortening_return_the_cell_path(monkeypatch, planner, step, fire_at):
    """Out of time between two slices of the shortening or its check: the cell path as found (valid by
    construction: edge steps and corner steps between two free edge neighbours), exact, to the goal."""
    import mnhs_ompl.planning as planning

    b = _maze()
    grid = CSpaceGrid(b)
    ref = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), planner, time_limit=None)
    monkeypatch.setattr(planning, "TEST_SLICE", 64)
    stop = StopInStep(step, fire_at)
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop)
    out = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), planner, time_limit=5.0)
    assert stop.fired, stop.calls
    assert out.status == "exact"
    pts = np.array([grid.to_units(x, y) for x, y, _ in out.waypoints])
    assert polyline_free(b, pts) and np.allclose(pts[0], (0.5, 0.5)) and np.allclose(pts[-1], (239.5, 239.5))
    assert len(pts) > len(ref.waypoints)  # not shortened
    assert out.length == pytest.approx(ref.raw_length, rel=1e-9)


@pytest.mark.parametrize("alpha", [64, 4096])
def test_many_neurons_poll_stop_as_often_as_few(alpha):
    """A round expands up to alpha cells: with many neurons the rounds between two polls shrink, so a
    time limit holds (alpha 1024 overshot a 0.5 s limit by 0.3 s, alpha 10^5 by 1.8 s)."""
    from mnhs_ompl.search.mnhs import POLL_ALPHA
    b = _maze(300)
    stop = CountingStop()
    res = mnhs_grid(CSpaceGrid(b), (0, 0), (299, 299), alpha=alpha, stop=stop)
    # at most 256 x POLL_ALPHA expansions between two polls, as with alpha = POLL_ALPHA
    assert stop.calls >= res.expanded // (256 * POLL_ALPHA)
    ref = mnhs_grid(CSpaceGrid(b), (0, 0), (299, 299), alpha=alpha)  # the cut search is the uncut one
    assert np.array_equal(ref.cells, res.cells) and ref.expanded == res.expanded


def test_alpha_beyond_the_bound_is_a_value_error():
    from mnhs_ompl.search.mnhs import MAX_ALPHA
    with pytest.raises(ValueError, match=f"alpha must be in 1..{MAX_ALPHA}"):
        mnhs_grid(CSpaceGrid(_maze(40)), (0, 0), (39, 39), alpha=MAX_ALPHA + 1)
