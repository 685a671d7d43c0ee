"""GridPlanner, the OMPL adapter of the grid searches: statuses, start/goal handling, lifetimes under
SimpleSetup and Benchmark, and the LazyValidityGrid cell source (issue 4, "The planner").

The search functions here are test-local (tests/ompl_helpers.py): they exercise the adapter, not the core.
"""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from ompl_helpers import bfs_search, broken_search, spin_until_stopped, straight_line

from mnhs_ompl.ompl_bridge import GridPlanner, LazyValidityGrid, make_problem
from mnhs_ompl.ompl_bridge.grid_planners import HMNHS, MNHS, GridAStar
from mnhs_ompl.ompl_bridge.spaces import se2_state
from mnhs_ompl.worlds import load_world, parse_world

HERE = Path(__file__).resolve().parent
S = ob.PlannerStatus


@pytest.fixture(scope="module")
def small():
    return load_world("small")


def _setup(world, search, **kw):
    ss = make_problem(world)
    planner = GridPlanner(ss.getSpaceInformation(), search, name="BFS", world=world, **kw)
    ss.setPlanner(planner)
    return ss, planner


def _poses(ss):
    path = ss.getSolutionPath()
    return [(s.getX(), s.getY(), s.getYaw()) for s in (path.getState(i) for i in range(path.getStateCount()))]


def _assert_motions_valid(ss):
    si = ss.getSpaceInformation()
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    assert all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))


def test_exact_solution_with_yaw_along_travel(small):
    ss, planner = _setup(small, bfs_search)
    st = ss.solve(5.0)
    assert st.getStatus() == S.EXACT_SOLUTION
    assert ss.haveExactSolutionPath()
    _assert_motions_valid(ss)
    poses = _poses(ss)
    assert poses[0] == pytest.approx((small.start.x, small.start.y, small.start.yaw))
    assert poses[-1][:2] == pytest.approx((small.goal.x, small.goal.y))
    drives = 0
    for a, b in zip(poses, poses[1:]):
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        if d > 1e-9:  # a driving segment: both ends face along it
            drives += 1
            h = math.atan2(b[1] - a[1], b[0] - a[0])
            assert math.remainder(a[2] - h, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
            assert math.remainder(b[2] - h, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert drives >= 2
    assert planner.last_info["status"] == "EXACT_SOLUTION"
    assert planner.getName() == "BFS"


def test_planner_data_of_the_last_solve(small):
    ss, planner = _setup(small, bfs_search)
    assert planner.planner_data().numVertices() == 0
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    pd = planner.planner_data()
    n = len(planner.last_result.path_uv)  # a flat search: the path's points, plus start and goal vertices
    assert pd.numVertices() == n + 2 and pd.numEdges() == n + 1
    assert pd.numStartVertices() == 1 and pd.numGoalVertices() == 1
    ss.clear()
    assert pd.numVertices() == n + 2  # decoupled: it owns its states


def test_repeated_solves_with_clear_do_not_crash(small):
    ss, _ = _setup(small, bfs_search)
    lengths = []
    for _ in range(4):
        assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
        lengths.append(ss.getSolutionPath().length())
        ss.clear()
    assert len(set(round(x, 9) for x in lengths)) == 1


@pytest.mark.parametrize("which", ["start", "goal"])
def test_invalid_start_and_goal(small, which):
    ss, _ = _setup(small, bfs_search)
    space = ss.getSpaceInformation().getStateSpace()
    inside_box = se2_state(space, 1.5, 1.5, 0.0)
    free = se2_state(space, small.start.x, small.start.y, 0.0)
    goal = se2_state(space, small.goal.x, small.goal.y, 0.0)
    if which == "start":
        ss.setStartAndGoalStates(inside_box, goal)
        expected = S.INVALID_START
    else:
        ss.setStartAndGoalStates(free, inside_box)
        expected = S.INVALID_GOAL
    assert ss.solve(1.0).getStatus() == expected
    assert not ss.haveSolutionPath()


def test_out_of_bounds_start_is_invalid(small):
    ss, _ = _setup(small, bfs_search)
    space = ss.getSpaceInformation().getStateSpace()
    ss.setStartAndGoalStates(se2_state(space, -1.0, 1.0), se2_state(space, small.goal.x, small.goal.y))
    assert ss.solve(1.0).getStatus() == S.INVALID_START


def test_infeasible_only_when_the_search_proves_no_path():
    data = {"workspace": {"width": 5.0, "height": 5.0, "resolution": 0.05}, "robot": {"radius": 0.25},
            "start": [1.0, 2.5], "goal": [4.0, 2.5],
            "obstacles": [{"type": "box", "center": [2.5, 2.5], "size": [0.2, 5.0]}]}
    world = parse_world(data, "<wall>")
    ss, planner = _setup(world, bfs_search)
    assert ss.solve(10.0).getStatus() == S.INFEASIBLE
    assert not ss.haveSolutionPath()


def test_timeout_when_the_condition_fires_before_any_path(small):
    ss, _ = _setup(small, spin_until_stopped)
    assert ss.solve(0.05).getStatus() == S.TIMEOUT


def test_a_path_checkMotion_rejects_is_never_returned_as_such(small):
    """The straight 'search' proposes a diagonal through the L polygon: the planner refines (a finer
    resolution, blocks the cells of invalid states) until the time is up and returns a *valid* prefix
    ending nearest to the goal, with its true goal distance as the difference."""
    ss, planner = _setup(small, straight_line(certain=False))
    st = ss.solve(0.5)
    assert st.getStatus() == S.APPROXIMATE_SOLUTION
    assert ss.haveSolutionPath() and not ss.haveExactSolutionPath()
    _assert_motions_valid(ss)
    end = _poses(ss)[-1]
    gap = math.hypot(end[0] - small.goal.x, end[1] - small.goal.y)
    assert gap > 0.1
    assert ss.getProblemDefinition().getSolutionDifference() == pytest.approx(gap, rel=1e-6)
    # a straight, uncertain path that is in fact collision-free is verified, hence exact
    space = ss.getSpaceInformation().getStateSpace()
    ss.clear()
    ss.setStartAndGoalStates(se2_state(space, 0.5, 4.5), se2_state(space, 4.5, 4.5))
    assert ss.solve(1.0).getStatus() == S.EXACT_SOLUTION


def test_a_search_that_raises_gives_crash_not_an_exception(small):
    ss, planner = _setup(small, broken_search)
    assert ss.solve(1.0).getStatus() == S.CRASH
    assert "a bug in the search" in planner.last_info["message"]


def test_all_starts_and_goal_states_are_read(small):
    ss, planner = _setup(small, bfs_search)
    si = ss.getSpaceInformation()
    space = si.getStateSpace()
    ss.clearStartStates()
    ss.addStartState(se2_state(space, 1.5, 1.5))  # inside the box: skipped
    ss.addStartState(se2_state(space, 0.5, 4.5))
    goals = ob.GoalStates(si)
    goals.addState(se2_state(space, 3.5, 1.5))  # inside the rotated box: skipped
    goals.addState(se2_state(space, 4.5, 0.5))
    ss.setGoal(goals)
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    poses = _poses(ss)
    assert poses[0][:2] == pytest.approx((0.5, 4.5))
    assert poses[-1][:2] == pytest.approx((4.5, 0.5))


def test_a_sampleable_goal_region(small):
    ss, _ = _setup(small, bfs_search)
    si = ss.getSpaceInformation()

    class DiscGoal(ob.GoalSampleableRegion):
        def __init__(self, si, x, y, r):
            super().__init__(si)
            self.c, self.r = (x, y), r
            self.setThreshold(r)

        def distanceGoal(self, s):
            return max(math.hypot(s.getX() - self.c[0], s.getY() - self.c[1]) - self.r, 0.0)

        def sampleGoal(self, s):
            s.setXY(self.c[0] + 0.1, self.c[1] - 0.05)
            s.setYaw(1.0)

        def maxSampleCount(self):
            return 2

    goal = DiscGoal(si, 4.4, 4.4, 0.2)
    ss.setGoal(goal)
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    _assert_motions_valid(ss)
    path = ss.getSolutionPath()
    # aimed at the sample (4.5, 4.35), cut where the path first enters the region (threshold honoured)
    assert goal.isSatisfied(path.getState(path.getStateCount() - 1))
    assert not any(goal.isSatisfied(path.getState(i)) for i in range(path.getStateCount() - 1))
    end = _poses(ss)[-1]
    assert 0.3 < math.hypot(end[0] - 4.4, end[1] - 4.4) < 0.4 + 1e-9


def test_start_in_a_conservatively_blocked_cell_is_snapped(small):
    """Valid for fcl but in a blocked C-space cell (the grid is conservative): the adapter moves to the
    nearest free cell it can reach with a checked motion and keeps the real start as the first state."""
    grid = small.cspace
    space_ok = None
    for ix in range(grid.nx):  # along the row of the start, find a blocked cell whose centre fcl accepts
        x, y = small.cspace.cell_center(ix, 20)
        from mnhs_ompl.collision import FclChecker

        if grid.blocked[20, ix] and FclChecker(small).is_valid(x, y):
            space_ok = (x, y)
            break
    assert space_ok is not None
    ss, _ = _setup(small, bfs_search)
    space = ss.getSpaceInformation().getStateSpace()
    ss.setStartAndGoalStates(se2_state(space, *space_ok), se2_state(space, small.goal.x, small.goal.y))
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    assert _poses(ss)[0][:2] == pytest.approx(space_ok)
    _assert_motions_valid(ss)


def test_grid_astar_adapter_speaks_the_cell_api_of_the_core(small, monkeypatch):
    """GridAStar calls ``grid_astar(blocked, start_cell, goal_cell, stop=stop)`` and reads ``cells``; here with a
    stand-in of that signature."""
    import ompl_helpers

    import mnhs_ompl.ompl_bridge.grid_planners as planner_mod

    monkeypatch.setattr(planner_mod, "grid_astar", ompl_helpers.bfs_cells)
    ss = make_problem(small)
    ss.setPlanner(GridAStar(ss.getSpaceInformation(), world=small))
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    poses = _poses(ss)
    assert poses[0][:2] == pytest.approx((small.start.x, small.start.y))
    assert poses[-1][:2] == pytest.approx((small.goal.x, small.goal.y))
    _assert_motions_valid(ss)


def test_planner_names_carry_the_settings(small):
    si = make_problem(small).getSpaceInformation()
    assert HMNHS(si, world=small).getName() == "HMNHS[a5,b10,c50]"
    assert HMNHS(si, alpha=3, beta=7, chunk=25, world=small).getName() == "HMNHS[a3,b7,c25]"
    assert MNHS(si, alpha=4, world=small).getName() == "MNHS[a4]"
    assert GridAStar(si, world=small).getName() == "GridAStar"
    assert HMNHS(si, resolution=0.1).getName() == "HMNHS[a5,b10,c50,r0.1]"
    with pytest.raises(ValueError, match="differs from the world"):
        HMNHS(si, resolution=0.1, world=small)
    with pytest.raises(TypeError, match=r"SE2StateSpace or ob.RealVectorStateSpace\(2\); got RealVectorStateSpace of dimension 3"):
        GridPlanner(ob.SpaceInformation(ob.RealVectorStateSpace(3)), bfs_search)


# -- cell map source (b): a validity checker that is not ours ------------------------------------------

def _unit_square_problem():
    """The unit square with an invalid disc of radius 0.2 at its centre, checked by a plain function."""
    space = ob.SE2StateSpace()
    b = ob.RealVectorBounds(2)
    b.setLow(0.0)
    b.setHigh(1.0)
    space.setBounds(b)
    calls = [0]

    def valid(state) -> bool:
        calls[0] += 1
        return (state.getX() - 0.5) ** 2 + (state.getY() - 0.5) ** 2 > 0.2 ** 2

    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(valid)
    ss.setStartAndGoalStates(se2_state(space, 0.1, 0.1), se2_state(space, 0.9, 0.9))
    return ss, calls


def test_lazy_grid_from_a_foreign_validity_checker_plans_around_the_disc():
    ss, calls = _unit_square_problem()
    si = ss.getSpaceInformation()
    planner = GridPlanner(si, bfs_search, name="BFS", resolution=0.01)
    ss.setPlanner(planner)
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    _assert_motions_valid(ss)
    poses = _poses(ss)
    assert all(math.hypot(x - 0.5, y - 0.5) > 0.2 for x, y, _ in poses)
    grid = planner.cell_source()
    assert isinstance(grid, LazyValidityGrid) and grid.shape == (100, 100)
    # the BFS reads the whole (optimistic) grid, but only cells near its proposed paths were checked
    assert grid.checks == grid.known_count < 100 * 100
    # every known cell is blocked exactly when its centre is inside the disc
    ix, iy = np.meshgrid(np.arange(100), np.arange(100))
    inside = (ix * 0.01 + 0.005 - 0.5) ** 2 + (iy * 0.01 + 0.005 - 0.5) ** 2 <= 0.04
    known = grid.known
    assert np.array_equal(grid.blocked[known], inside[known])
    assert not grid.blocked[~known].any()  # unknown reads as free (optimistic)
    before = calls[0]
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION  # without clear(): the path found is kept
    assert calls[0] - before < 50
    ss.clear()  # clear() drops the map learned from the checker: the next solve does the same work
    assert planner.cell_source() is not grid


def test_lazy_grid_grayness_is_sampled_for_coarse_blocks_and_exact_for_unit_cells():
    ss, _ = _unit_square_problem()
    grid = LazyValidityGrid.from_space_information(ss.getSpaceInformation(), max_cells=200, samples=36)
    assert grid.resolution == pytest.approx(0.005) and grid.shape == (200, 200)
    est = grid.grayness(np.array([0, 50, 0]), np.array([0, 50, 150]), np.array([50, 100, 50]),
                        np.array([50, 100, 50]))
    assert grid.checks <= 3 * grid.samples  # only the samples were checked
    assert np.all((est > 0.0) & (est < 1.0))  # never certain from samples
    assert est[1] < 0.7  # the central block is mostly disc (exact: 1 - pi*0.04/0.25 = 0.50)
    assert est[0] > 0.9 and est[2] > 0.9  # corner blocks are free
    # a unit cell is exact: one check at its centre
    assert grid.grayness(100, 100, 1, 1) == 0.0 and grid.grayness(0, 0, 1, 1) == 1.0
    # exact once known
    grid.ensure(50, 50, 100, 100)
    exact = 1.0 - grid.blocked_count(50, 50, 100, 100) / 10000
    assert grid.grayness(50, 50, 100, 100) == pytest.approx(exact)
    assert exact == pytest.approx(1 - math.pi * 0.04 / 0.25, abs=0.01)
    assert abs(est[1] - exact) < 0.25
    assert 0.0 < grid.known_fraction < 0.3
    # reading the arrays evaluates nothing: unknown cells read as free
    checks = grid.checks
    assert grid.blocked.shape == (200, 200) and grid.sat[-1, -1] == grid.blocked.sum()
    assert grid.checks == checks and grid.known_fraction < 0.3


def test_benchmark_runs_a_python_planner_more_than_once(tmp_path):
    """The lifetime pitfall: a Python planner under ompl.tools.Benchmark for 3 runs, next to RRTConnect.
    In a subprocess, so that a crash is a failed test with its output rather than a dead test session."""
    log = tmp_path / "bfs.log"
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})
        import ompl.geometric as og, ompl.tools as ot
        from ompl_helpers import bfs_search
        from mnhs_ompl.ompl_bridge import GridPlanner, make_problem, set_ompl_log_level
        from mnhs_ompl.worlds import load_world
        set_ompl_log_level("warn")
        w = load_world("small")
        ss = make_problem(w)
        si = ss.getSpaceInformation()
        bm = ot.Benchmark(ss, "small")
        planners = [GridPlanner(si, bfs_search, name="BFS", world=w), og.RRTConnect(si)]
        for p in planners:
            bm.addPlanner(p)
        bm.benchmark(ot.Request(2.0, 1024.0, 3, 0.05, False, False, False))
        assert bm.saveResultsToFile({str(log)!r})
        ss.clear()
        ss.setPlanner(planners[0])
        print(ss.solve(2.0).asString())
        print("done")
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-2:] == ["Exact solution", "done"]
    text = log.read_text()
    assert text.count("geometric_BFS") >= 1 and "3 runs" in text


def test_lazy_grid_tables_follow_the_knowledge_incrementally():
    """The summed-area tables the kernels read are updated from the first changed row only; they must
    equal tables built from scratch after any sequence of evaluations and marks."""
    from mnhs_ompl.cspace import summed_area_table

    rng = np.random.default_rng(7)
    grid = LazyValidityGrid(lambda x, y, a: bool(rng.random() > 0.3), (0.0, 0.0, 10.0, 7.0), resolution=0.1)
    for block in ((5, 3, 40, 30), (0, 60, 100, 10), (0, 0, 3, 3), (90, 0, 10, 70)):
        grid.ensure(*block)
        grid.mark_blocked(0.55, 6.55)
        assert np.array_equal(grid.sat, summed_area_table(grid.blocked))
        assert grid.known_count == int(grid.known.sum())
        assert grid.known_count_in(5, 3, 40, 30) == 40 * 30
