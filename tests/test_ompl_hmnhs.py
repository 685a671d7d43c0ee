"""Issue 4's "done" tests for the real planners: HMNHS (and flat MNHS, grid A*) as OMPL planners on every
bundled world, and in one ompl.tools.Benchmark with RRT* and PRM.

They use the real search core (``mnhs_ompl.hierarchy.hmnhs``, ``mnhs_ompl.search.mnhs.mnhs_grid``,
``mnhs_ompl.search.astar.grid_astar``).
"""
from __future__ import annotations

import ompl.base as ob
import pytest

from mnhs_ompl.bench import run_benchmark
from mnhs_ompl.bench.stats import runs_per_planner
from mnhs_ompl.ompl_bridge import HMNHS, MNHS, GridAStar, make_problem
from mnhs_ompl.worlds import bundled_worlds, load_world


@pytest.mark.parametrize("name", bundled_worlds())
def test_hmnhs_exact_on_every_bundled_world(name):
    world = load_world(name)
    ss = make_problem(world)
    si = ss.getSpaceInformation()
    ss.setPlanner(HMNHS(si, world=world))
    st = ss.solve(30.0)
    assert st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION, st.asString()
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    assert all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))


@pytest.mark.parametrize("cls", [MNHS, GridAStar])
def test_flat_grid_planners_exact_on_small(cls):
    world = load_world("small")
    ss = make_problem(world)
    ss.setPlanner(cls(ss.getSpaceInformation(), world=world))
    assert ss.solve(10.0).getStatus() == ob.PlannerStatus.EXACT_SOLUTION


def test_benchmark_hmnhs_rrtstar_prm(tmp_path):
    res = run_benchmark([load_world("small")], ["hmnhs", "rrtstar", "prm"], runs=2, time_limit=0.5,
                        out_dir=tmp_path, plots=False)
    counts = runs_per_planner(res.database)
    assert counts == {("small", "HMNHS[a5,b10,c50]"): 2, ("small", "RRTstar"): 2, ("small", "PRM"): 2}
    hm = next(s for s in res.summaries["small"] if s.planner.startswith("HMNHS"))
    assert hm.successes == 2


def _walled_goal_world():
    from mnhs_ompl.worlds import parse_world

    g = (4.0, 4.0)
    walls = [{"type": "box", "center": [g[0], g[1] + 0.6], "size": [1.4, 0.2]},
             {"type": "box", "center": [g[0], g[1] - 0.6], "size": [1.4, 0.2]},
             {"type": "box", "center": [g[0] + 0.6, g[1]], "size": [0.2, 1.4]},
             {"type": "box", "center": [g[0] - 0.6, g[1]], "size": [0.2, 1.4]}]
    return parse_world({"workspace": {"width": 5.0, "height": 5.0, "resolution": 0.05},
                        "robot": {"radius": 0.1}, "start": [0.5, 0.5, 0.0], "goal": [g[0], g[1], 0.0],
                        "obstacles": walls}, "<enclosed goal>")


def test_unreachable_goal_is_infeasible_in_finite_time():
    world = _walled_goal_world()
    ss = make_problem(world)
    ss.setPlanner(HMNHS(ss.getSpaceInformation(), world=world, chunk=10))
    st = ss.solve(30.0)
    assert st.getStatus() == ob.PlannerStatus.INFEASIBLE, st.asString()


def test_solve_honours_the_termination_condition():
    from mnhs_ompl.hierarchy import HMNHSParams

    world = load_world("maze")
    ss = make_problem(world)
    planner = HMNHS(ss.getSpaceInformation(), world=world, params=HMNHSParams.paper_literal())
    ss.setPlanner(planner)
    st = ss.solve(0.3)
    # the paper-literal variant needs tens of seconds on the maze (benchmarks/literal_vs_default.py):
    # the condition stops it with the best path so far (approximate, or exact if every segment happens
    # to pass checkMotion) or with none (timeout)
    res = planner.last_result
    if st.getStatus() == ob.PlannerStatus.TIMEOUT:
        assert res is None or getattr(res, "stopped", True)
    else:
        assert st.getStatus() in (ob.PlannerStatus.APPROXIMATE_SOLUTION, ob.PlannerStatus.EXACT_SOLUTION)
        # stopped: its best verified path (certain, issue 13) or the last raw path (not certain)
        assert res.stopped


def test_a_gap_the_conservative_grid_closes_is_not_infeasible():
    """A 0.54 m gap for a 0.5 m robot: the world's C-space grid (conservative by up to a cell) closes it,
    fcl does not. Exhausting that grid proves nothing (proof.py finds the certainly-blocked cells do not
    separate start and goal), so the planner goes on at half the resolution with the checker and
    finds the gap (issue 12)."""
    from mnhs_ompl.ompl_bridge.proof import proved_disconnected
    from mnhs_ompl.worlds import parse_world

    world = parse_world({"workspace": {"width": 5.0, "height": 5.0, "resolution": 0.05},
                         "robot": {"radius": 0.25}, "start": [1.0, 2.5], "goal": [4.0, 2.5],
                         "obstacles": [{"type": "box", "center": [2.5, 1.115], "size": [0.2, 2.23]},
                                       {"type": "box", "center": [2.5, 3.885], "size": [0.2, 2.23]}]},
                        "<gap>")
    iy = int(2.5 / 0.05)
    assert world.cspace.blocked[iy - 2:iy + 2, int(2.5 / 0.05)].all()  # the grid closes the gap
    assert not proved_disconnected(world, (1.0, 2.5), (4.0, 2.5))
    ss = make_problem(world)
    si = ss.getSpaceInformation()
    planner = HMNHS(si, world=world, chunk=10)
    ss.setPlanner(planner)
    st = ss.solve(20.0)
    assert st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION, st.asString()
    assert planner.last_info.get("refinements", 0) >= 1
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    assert all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))


def test_an_enclosed_goal_is_proved_infeasible_by_the_certain_cells():
    from mnhs_ompl.ompl_bridge.proof import certainly_blocked, proved_disconnected

    world = _walled_goal_world()
    cert = certainly_blocked(world)
    assert cert is not None and cert.sum() < world.cspace.blocked.sum()  # certain cells are fewer
    assert proved_disconnected(world, (0.5, 0.5), (4.0, 4.0))
    assert not proved_disconnected(world, (0.5, 0.5), (0.5, 4.5))


def _stopped_in_the_local_astar(monkeypatch, world_name: str, first_answer: bool, chunk: int):
    """Solve ``world_name`` with a termination condition that fires the second time the local A* asks
    (after one budget of 16 expansions): (status, path states, the planner, its space information)."""
    import linecache
    import sys

    import mnhs_ompl.hierarchy.corridor as corridor
    from mnhs_ompl.hierarchy import HMNHSParams

    monkeypatch.setattr(corridor, "CELL_BUDGET", 16)
    world = load_world(world_name)
    ss = make_problem(world)
    si = ss.getSpaceInformation()
    planner = HMNHS(si, world=world, params=HMNHSParams(chunk=chunk, first_answer=first_answer))
    ss.setPlanner(planner)
    asked = {"local": 0}

    def ptc() -> bool:
        f = sys._getframe(2)
        if "code != K.BUDGET" in linecache.getline(f.f_code.co_filename, f.f_lineno):
            asked["local"] += 1
        return asked["local"] >= 2

    ss.setup()
    st = planner.solve(ptc)
    assert asked["local"] == 2
    pdef = ss.getProblemDefinition()
    states = []
    if pdef.hasSolution():
        path = pdef.getSolutionPath()
        states = [path.getState(i) for i in range(path.getStateCount())]
    assert all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))  # whatever is offered is valid
    return st, states, planner, ss


def test_stopped_inside_the_local_astar_is_approximate_never_exact(monkeypatch):
    """The OMPL planner goes through the same stop callback: a termination condition that fires inside
    generation 2 gives the valid beginning of its path as an approximate solution (a stopped search's
    path used to be taken for a final one: its end pinned to the goal, rejected by checkMotion, a timeout).
    Without the anytime first answer, which would be complete."""
    st, states, planner, ss = _stopped_in_the_local_astar(monkeypatch, "maze", False, 10)
    assert st.getStatus() == ob.PlannerStatus.APPROXIMATE_SOLUTION, st.asString()
    assert planner.last_result.stopped and not planner.last_result.certain
    assert len(states) >= 2 and not ss.getProblemDefinition().getGoal().isSatisfied(states[-1])


def test_stopped_after_the_first_answer_gives_it_as_an_exact_solution(monkeypatch):
    """The anytime first answer (complete, exact on the grid, before the local A*) is checked with
    checkMotion past the stop like a stopped search's beginning; passing whole, it is an exact solution
    (single at chunk 50: a path of a few dozen vertices, within the segments checked past a stop; the
    grace for that check is widened here, so that the test does not depend on this machine's speed)."""
    import mnhs_ompl.ompl_bridge.grid_planners as G

    monkeypatch.setattr(G, "STOPPED_GRACE_S", 60.0)
    st, states, planner, ss = _stopped_in_the_local_astar(monkeypatch, "single", True, 50)
    assert st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION, st.asString()
    assert len(states) >= 2
    assert planner.last_result.stopped and planner.last_result.certain
    assert ss.getProblemDefinition().getGoal().isSatisfied(states[-1])


def test_a_stopped_first_answer_not_checked_within_the_grace_is_not_exact(monkeypatch):
    """The check past a stop ends after STOPPED_GRACE_S (the time limit + 50 ms holds whatever the
    checker's speed): a first answer not checked whole in it is never an exact solution; whatever is
    offered is valid."""
    import mnhs_ompl.ompl_bridge.grid_planners as G

    monkeypatch.setattr(G, "STOPPED_GRACE_S", 0.0)
    st, states, planner, ss = _stopped_in_the_local_astar(monkeypatch, "single", True, 50)
    assert planner.last_result.stopped and planner.last_result.certain  # the first answer was there
    assert st.getStatus() != ob.PlannerStatus.EXACT_SOLUTION, st.asString()