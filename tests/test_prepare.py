"""``prepare``: a map's shared work (component map, route and per-cell search arrays) built before its
queries (issue 11: the first long query of a map built it inside its own time)."""
import numpy as np
import pytest

import mnhs_ompl
from mnhs_ompl.cells import components
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, corridor, hmnhs, prepare
from mnhs_ompl.planning import plan_grid
from reference import random_map
from test_time_limits import CountingStop, _maze


def _forget() -> None:
    components.clear_cache()
    for d in (corridor._route_spaces, corridor._cell_spaces):
        d.clear()


def _queries(b: np.ndarray, rng, n: int) -> list:
    free = np.argwhere(~b)
    out = []
    for _ in range(n):
        i, j = rng.choice(len(free), 2, replace=False)
        out.append(((free[i][1] + 0.5, free[i][0] + 0.5), (free[j][1] + 0.5, free[j][0] + 0.5)))
    return out


def _answers(grid: CSpaceGrid, qs: list, p: HMNHSParams) -> list:
    out = []
    for s, g in qs:
        try:
            r = hmnhs(grid, s, g, p)
            out.append((r.certain, r.path_uv))
        except NoPathError:
            out.append(None)
    return out


@pytest.mark.parametrize("kind", ["random", "maze", "blocks"])
def test_a_prepared_grid_answers_as_an_unprepared_one(kind):
    """The same queries in the same order give the same paths (and NoPathError) with or without prepare."""
    rng = np.random.default_rng(21)
    p = HMNHSParams(chunk=8, flat_below=12.0)
    for _ in range(3):
        b = random_map(rng, int(rng.integers(40, 90)), int(rng.integers(40, 90)), kind)
        qs = _queries(b, rng, 8)
        _forget()
        plain = _answers(CSpaceGrid(b), qs, p)
        _forget()
        grid = CSpaceGrid(b)
        prep = prepare(grid, p)
        assert prep.kept and prep.components > 0 and prep.nbytes > 0 and not prep.stopped
        assert components.cached_component_map(grid, p.chunk).n == prep.components
        ready = _answers(grid, qs, p)
        assert len(plain) == len(ready)
        for a, z in zip(plain, ready):
            assert (a is None) == (z is None)
            if a is not None:
                assert a[0] == z[0] and np.array_equal(a[1], z[1])
    _forget()


def test_queries_on_a_prepared_grid_build_nothing_of_the_map(monkeypatch):
    """After prepare, long and short queries build no component map, no route or per-cell arrays, and
    touch no fresh block of per-cell memory."""
    b = _maze(160)
    grid = CSpaceGrid(b)
    p = HMNHSParams(chunk=16)
    _forget()
    prepare(grid, p)
    built = []
    for cls in (components._Build, corridor._RouteSpace, corridor._CellSpace):
        init = cls.__init__

        def spy(self, *a, _init=init, _name=cls.__name__, **kw):
            built.append(_name)
            _init(self, *a, **kw)
        monkeypatch.setattr(cls, "__init__", spy)
    cs = corridor._cell_spaces[grid.nx * grid.ny]
    assert cs.faulted.all()
    for s, g in (((0.5, 0.5), (159.5, 159.5)), ((3.5, 150.5), (150.5, 3.5)), ((20.5, 20.5), (30.5, 22.5))):
        r = hmnhs(grid, s, g, p)
        assert r.certain
    assert built == []
    _forget()


def test_prepare_is_stopped_by_stop_and_resumed(monkeypatch):
    monkeypatch.setattr(components, "BUILD_SLICE", 4096)
    monkeypatch.setattr(corridor, "FAULT_SLICE", 4096)
    b = _maze(200)
    p = HMNHSParams(chunk=16)
    _forget()
    whole = CountingStop()
    ref = prepare(CSpaceGrid(b), p, stop=whole)
    assert whole.calls > 10
    _forget()
    grid = CSpaceGrid(b)
    stopped = 0
    while True:  # each call goes on from where the last one stopped: it ends
        stop = CountingStop(3)
        try:
            done = prepare(grid, p, stop=stop)
            break
        except SearchStopped:
            stopped += 1
            assert stop.calls == 3
        assert stopped < whole.calls
    assert stopped >= 3
    assert (done.components, done.crossings, done.nbytes) == (ref.components, ref.crossings, ref.nbytes)
    assert corridor._cell_spaces[grid.nx * grid.ny].faulted.all()
    _forget()


def test_planning_prepare_keeps_its_time_limit_and_says_what_it_did():
    b = _maze(240)
    _forget()
    grid = CSpaceGrid(b)
    cut = mnhs_ompl.prepare(grid, time_limit=1e-9)
    assert cut.stopped and not cut.kept
    full = mnhs_ompl.prepare(grid, chunk=50)
    assert full.kept and not full.stopped and full.components > 0
    assert not mnhs_ompl.prepare(grid, "astar").kept  # nothing to prepare
    assert not mnhs_ompl.prepare(grid, engine="leaves").kept  # the leaf engine refines its map per query
    out = plan_grid(grid, (0.5, 0.5), (239.5, 239.5), "hmnhs", chunk=50)
    assert out.status == "exact"
    with pytest.raises(mnhs_ompl.MnhsError, match="not a grid planner"):
        mnhs_ompl.prepare(grid, "rrtstar")
    _forget()


def test_the_ompl_planner_prepares_its_world_in_setup(monkeypatch):
    """issue 12: the map's work happens in setup(), not inside solve; a lazy grid (no world=) is not
    labelled there (its cells are learned during the solves)."""
    import ompl.base as ob

    from mnhs_ompl.ompl_bridge import HMNHS, make_problem
    from mnhs_ompl.worlds import load_world

    _forget()
    world = load_world("small")
    ss = make_problem(world)
    planner = HMNHS(ss.getSpaceInformation(), world=world, chunk=20)
    ss.setPlanner(planner)
    assert planner.preparation is None
    ss.setup()
    assert planner.preparation.kept and planner.preparation.components > 0
    assert components.cached_component_map(world.cspace, 20) is not None
    built = []
    init = components._Build.__init__
    def spy(self, *a, **kw):
        built.append(1)
        init(self, *a, **kw)
    monkeypatch.setattr(components._Build, "__init__", spy)
    assert ss.solve(10.0).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert built == []
    lazy = make_problem(world)
    lazy_planner = HMNHS(lazy.getSpaceInformation(), chunk=20)
    lazy.setPlanner(lazy_planner)
    lazy.setup()
    assert lazy_planner.preparation is None
    _forget()
