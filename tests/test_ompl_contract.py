"""HMNHS as a drop-in OMPL planner with the user's own validity checker (issue 12): one test per row of the
issue's table, each with a checker the test writes itself (plain Python or python-fcl, tests/ompl_helpers.py),
asserting OMPL's contract rather than this project's conventions.
"""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import ompl.base as ob
import pytest
from ompl_helpers import (
    DOOR,
    DOOR_BOXES,
    FENCE,
    FENCE_BOXES,
    ROOM,
    ROOM_BOXES,
    SERPENT,
    SERPENT_BOXES,
    SLALOM,
    SLALOM_BOXES,
    FclBoxChecker,
    PyBoxChecker,
    path_is_valid,
    path_xy,
    user_setup,
)

from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.ompl_bridge import HMNHS
from mnhs_ompl.ompl_bridge.lazygrid import LazyValidityGrid

HERE = Path(__file__).resolve().parent
S = ob.PlannerStatus
#: the time-limit contract: a solve returns within its limit plus this
SLACK = 0.05
CHECKERS = [PyBoxChecker, FclBoxChecker]


def _hmnhs(bounds, boxes, start, goal, checker=PyBoxChecker, delay=0.0, params=None, **kw):
    chk = checker(boxes, 0.25, bounds, delay=delay)
    ss, state = user_setup(bounds, chk, start, goal, **kw)
    planner = HMNHS(ss.getSpaceInformation(), params=params)
    ss.setPlanner(planner)
    return ss, planner, chk, state


# -- row 1: default settings, own checker, ss.solve(1.0) returns about 1 s later -----------------------

@pytest.mark.parametrize("checker", CHECKERS)
def test_first_solve_returns_within_its_time_limit_even_with_a_slow_checker(checker):
    """A checker of 0.2 ms per call: reading the whole 71 x 71 default grid would take 1 s, the 1000 x
    1000 grid of the old default 200 s. Every solve, the first included, ends within its limit."""
    ss, planner, chk, _ = _hmnhs(SERPENT, SERPENT_BOXES, (2, 2), (28, 28), checker, delay=2e-4)
    ss.setup()  # SimpleSetup.solve runs it before starting the clock, as OMPL's planners expect
    for limit in (0.3, 0.3, 0.5):
        t = time.perf_counter()
        st = ss.solve(limit)
        assert time.perf_counter() - t <= limit + SLACK + 0.02, st.asString()  # + SimpleSetup's own work
        assert planner.last_info["time_s"] <= limit + SLACK
        if ss.haveSolutionPath():
            assert path_is_valid(ss)


def test_direct_planner_solve_without_setup_keeps_the_limit():
    chk = PyBoxChecker(ROOM_BOXES, 0.25, ROOM, delay=2e-4)
    ss, _ = user_setup(ROOM, chk, (1, 1), (19, 19))
    si = ss.getSpaceInformation()
    planner = HMNHS(si)
    planner.setProblemDefinition(ss.getProblemDefinition())
    st = planner.solve(0.4)  # setup() runs first, outside the limit (as SimpleSetup.solve does)
    assert planner.last_info["time_s"] <= 0.4 + SLACK, st.asString()


def test_benchmark_first_run_keeps_the_limit(tmp_path):
    """Under ompl.tools.Benchmark (setup once, clear() before every run) every run, the first included,
    returns within 50 ms of the moment Benchmark's condition says stop. (Benchmark evaluates its condition
    in a thread every 0.1 s, so that moment is itself up to 0.1 s late, for every planner.)"""
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})
        import ompl.tools as ot, ompl.util as ou
        from ompl_helpers import PyBoxChecker, user_setup, SERPENT, SERPENT_BOXES
        from mnhs_ompl.ompl_bridge import HMNHS
        ou.setLogLevel(ou.LOG_WARN)
        chk = PyBoxChecker(SERPENT_BOXES, 0.25, SERPENT, delay=2e-4)
        ss, _ = user_setup(SERPENT, chk, (2, 2), (28, 28))
        bm = ot.Benchmark(ss, "serpent")
        p = HMNHS(ss.getSpaceInformation())
        lat = []
        bm.setPostRunEvent(lambda planner, run: lat.append(p.last_info.get("stop_latency_s", 0.0)))
        bm.addPlanner(p)
        bm.benchmark(ot.Request(0.3, 1024.0, 3, 0.05, False, False, False))
        bm.saveResultsToFile({str(tmp_path / 'b.log')!r})
        print("latency", max(lat), len(lat))
        del bm
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = (tmp_path / "b.log").read_text().splitlines()
    at = next(i for i, x in enumerate(lines) if x.endswith("properties for each run"))
    props = lines[at + 1:at + 1 + int(lines[at].split()[0])]
    col = props.index("time REAL")
    start = at + 1 + len(props)
    assert lines[start] == "3 runs"
    times = [float(row.split(";")[col]) for row in lines[start + 1:start + 4]]
    assert len(times) == 3 and max(times) <= 0.3 + 0.1 + 0.25, times  # was 1.17 s for 0.5 s
    lat = proc.stdout.split("latency")[-1].split()
    assert int(lat[1]) == 3 and float(lat[0]) <= SLACK, proc.stdout


# -- row 2: a status that converts to True means a valid path ------------------------------------------

@pytest.mark.parametrize("checker", CHECKERS)
@pytest.mark.parametrize("problem", ["slalom", "fence", "serpent"])
@pytest.mark.parametrize("limit", [0.02, 0.1, 0.5])
def test_every_returned_path_is_valid_and_approximate_reports_its_true_gap(checker, problem, limit):
    bounds, boxes, start, goal = {
        "slalom": (SLALOM, SLALOM_BOXES, (1, 2.5), (39, 2.5)),
        "fence": (FENCE, FENCE_BOXES, (5, 2), (15, 2)),
        "serpent": (SERPENT, SERPENT_BOXES, (2, 2), (28, 28)),
    }[problem]
    ss, planner, chk, state = _hmnhs(bounds, boxes, start, goal, checker)
    ss.setup()
    st = ss.solve(limit)
    if st.getStatus() in (S.EXACT_SOLUTION, S.APPROXIMATE_SOLUTION):
        assert path_is_valid(ss)
        end = path_xy(ss)[-1]
        gap = math.hypot(end[0] - goal[0], end[1] - goal[1])
        pdef = ss.getProblemDefinition()
        if st.getStatus() == S.EXACT_SOLUTION:
            assert pdef.getGoal().isSatisfied(state((*end, 0.0)))
        else:  # the difference is the goal's own distance of the last state (SE2: yaw included)
            path = ss.getSolutionPath()
            d = pdef.getGoal().distanceGoal(path.getState(path.getStateCount() - 1))
            assert gap > 0 and pdef.getSolutionDifference() == pytest.approx(d, rel=1e-6, abs=1e-9)
    else:
        assert st.getStatus() == S.TIMEOUT and not ss.haveSolutionPath()


# -- row 3: a door that checkMotion accepts is not INFEASIBLE -------------------------------------------

@pytest.mark.parametrize("checker", CHECKERS)
def test_a_door_finer_than_the_default_grid_is_found_not_declared_infeasible(checker):
    ss, planner, chk, state = _hmnhs(DOOR, DOOR_BOXES, (2, 2), (18, 18), checker)
    si = ss.getSpaceInformation()
    hand = [state(p) for p in ((2, 2, 0), (10, 10, 0), (18, 18, 0))]
    assert all(si.checkMotion(a, b) for a, b in zip(hand, hand[1:]))  # the door is passable
    ss.setup()
    r0 = planner.cell_source().resolution
    assert r0 > 0.64 / 4  # the default grid: C-space door 0.14 m, narrower than a cell
    st = ss.solve(10.0)
    assert st.getStatus() == S.EXACT_SOLUTION, st.asString()
    assert path_is_valid(ss)


def test_a_door_between_the_default_grid_cell_centres_is_found_by_refining_the_resolution():
    """The C-space door (0.10 m) lies between two cell centres of the default grid, on a centre of the
    grid refined to a third of that resolution: the default grid cannot see it, the refined one must."""
    probe, _, _, _ = _hmnhs(DOOR, DOOR_BOXES, (2, 2), (18, 18))
    probe_planner = probe.getPlanner()
    probe.setup()
    r0 = probe_planner.cell_source().resolution  # the default resolution of this space and checker
    # on a centre of the grid refined by 3, a third of a cell from the default grid's centres
    y = DOOR[1] + (math.floor(10.0 / r0) + 5.0 / 6.0) * r0
    half = 0.25 + 0.05  # robot radius + half the C-space door
    boxes = [(9.8, 0.0, 10.2, y - half), (9.8, y + half, 10.2, 20.0)]
    ss, planner, _, state = _hmnhs(DOOR, boxes, (2, 2), (18, 18))
    ss.setup()
    grid = planner.cell_source()
    assert grid.resolution == r0
    centres = DOOR[1] + (np.arange(grid.ny) + 0.5) * r0
    assert not np.any(np.abs(centres - y) < 0.05)  # no default cell centre inside the C-space door
    assert ss.getSpaceInformation().checkMotion(state((9.0, y, 0.0)), state((11.0, y, 0.0)))  # passable
    st = ss.solve(20.0)
    assert st.getStatus() == S.EXACT_SOLUTION, st.asString()
    assert path_is_valid(ss)
    assert planner.last_info.get("refinements", 0) >= 1 and planner.last_info["resolution"] < r0


def test_a_closed_wall_is_never_infeasible_from_a_sampled_checker():
    """No door at all: a grid read from a checker proves nothing, so the planner keeps refining until the
    limit and answers with the best valid path towards the goal, or TIMEOUT (docs/ompl-bridge.md,
    "When INFEASIBLE")."""
    ss, planner, _, _ = _hmnhs(DOOR, [(9.8, 0.0, 10.2, 20.0)], (2, 2), (18, 18))
    ss.setup()
    st = ss.solve(1.0)
    assert st.getStatus() in (S.TIMEOUT, S.APPROXIMATE_SOLUTION), st.asString()
    if st.getStatus() == S.APPROXIMATE_SOLUTION:
        assert path_is_valid(ss) and all(x < 9.8 for x, _ in path_xy(ss))
    assert planner.last_info.get("refinements", 0) >= 1



def test_a_motion_rejected_along_the_edge_of_blocked_cells_blocks_the_free_cells_beside_it():
    """An any-angle path may run along the shared edge of a blocked and a free column (the grid allows
    it); when checkMotion rejects it there, every cell the segment crosses is already blocked, so the
    free cells whose squares hold the invalid state are blocked instead (before, the planner gave the
    grid up and refined the resolution)."""
    from mnhs_ompl.ompl_bridge.grid_planners import GridPlanner

    grid = LazyValidityGrid(lambda x, y, a: True, (0, 0, 10, 10), resolution=1.0)
    grid.ensure(0, 0, 10, 10)
    for y in (2.5, 3.5, 4.5):  # column 5: free by its centres, blocked by earlier rejected motions
        grid.mark_blocked(5.5, y)
    assert GridPlanner._block_before(grid, (5.0, 2.0, 0.0), (5.0, 4.0, 0.0))
    assert grid.blocked[3:5, 4].all() and not grid.blocked[2, 4] and not grid.blocked[5, 4]
    # nothing free touches the invalid state any more: nothing is learned, the caller refines
    assert not GridPlanner._block_before(grid, (5.0, 2.0, 0.0), (5.0, 4.0, 0.0))


def test_a_pose_heading_exactly_west_is_within_the_space_bounds():
    """atan2(0, -1) = +pi, which OMPL's SO2 bounds [-pi, pi) reject: the planner's states wrap it to -pi,
    so a path segment driving west is not taken for an invalid state (it was, and blocked free cells)."""
    import math

    from mnhs_ompl.ompl_bridge.spaces import new_state, wrap_yaw
    from mnhs_ompl.ompl_bridge.verify import PathVerifier

    ss, _ = user_setup(ROOM, PyBoxChecker([], 0.25, ROOM), (1, 1), (19, 19))
    ss.setup()
    si = ss.getSpaceInformation()
    assert wrap_yaw(math.pi) == -math.pi and wrap_yaw(-math.pi) == -math.pi and wrap_yaw(3 * math.pi) == -math.pi
    assert abs(wrap_yaw(0.5 + 2 * math.pi) - 0.5) < 1e-12
    assert si.satisfiesBounds(new_state(si.getStateSpace(), 10.0, 10.0, math.pi))
    assert PathVerifier(si).valid((10.0, 10.0, math.atan2(0.0, -1.0)))


def test_invalid_corners_of_a_lazy_grid_path_are_learned_before_its_motions_are_checked():
    """A path through known-free cells whose bend lies inside an obstacle (between cell centres): the
    bend is probed on its own and its cell blocked, without checkMotion on the whole path."""
    from mnhs_ompl.ompl_bridge.verify import PathVerifier

    chk = PyBoxChecker([(9.6, 9.6, 10.4, 10.4)], 0.25, ROOM)
    ss, _ = user_setup(ROOM, chk, (1, 1), (19, 19))
    planner = HMNHS(ss.getSpaceInformation())
    ss.setPlanner(planner)
    ss.setup()
    planner._verifier = PathVerifier(ss.getSpaceInformation())
    grid = planner.cell_source()
    poses = [(2.0, 2.0, 0.0), (10.0, 10.0, 0.0), (18.0, 2.0, 0.0)]
    ix, iy = grid.cell_of(10.0, 10.0)
    before = chk.calls
    assert planner._learn_invalid_corners(grid, poses, lambda: False)
    # a few probes near each end of the two segments, not the motions (2 x 11 m at the validity step)
    assert chk.calls - before <= 2 * 2 * len(planner.CORNER_PROBES)
    assert grid.blocked[iy, ix]
    assert not planner._learn_invalid_corners(grid, [(2.0, 2.0, 0.0), (2.0, 18.0, 0.0), (18.0, 18.0, 0.0)],
                                              lambda: False)


def test_a_lazy_grid_path_turns_while_it_drives_not_in_place():
    """OMPL's default SE2 settings check a rotation finely (pi times the validity fraction per state):
    a path read from the user's checker spreads the turn from the start yaw to the goal yaw over its
    length, where checkMotion checks it with the drive, instead of turning in place at every bend."""
    chk = PyBoxChecker(SLALOM_BOXES, 0.25, SLALOM)
    ss, state = user_setup(SLALOM, chk, (1, 2.5, 0.5), (39, 2.5, -2.0))
    planner = HMNHS(ss.getSpaceInformation())
    ss.setPlanner(planner)
    assert ss.solve(10.0).getStatus() == S.EXACT_SOLUTION
    assert path_is_valid(ss)
    path = ss.getSolutionPath()
    poses = [(s.getX(), s.getY(), s.getYaw()) for s in (path.getState(i) for i in range(path.getStateCount()))]
    assert len(poses) >= 4  # the slalom bends
    assert poses[0][2] == pytest.approx(0.5) and poses[-1][2] == pytest.approx(-2.0)
    total = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))
    turn = math.remainder(-2.0 - 0.5, 2 * math.pi)
    for a, b in zip(poses, poses[1:]):
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        assert d > 1e-9  # no turn in place
        assert math.remainder(b[2] - a[2], 2 * math.pi) == pytest.approx(turn * d / total, abs=1e-9)


def test_the_maze_on_a_coarse_grid_is_solved_without_refining():
    """The maze's any-angle paths hug its walls; on a 125 x 125 grid checkMotion rejects some of them
    along the edge of cells already blocked. Those are repaired on the grid (above), not by refining."""
    from mnhs_ompl.collision import FclChecker
    from mnhs_ompl.ompl_bridge import make_problem
    from mnhs_ompl.worlds import load_world

    world = load_world("maze")
    fcl = FclChecker(world)
    ss = make_problem(world)
    ss.setStateValidityChecker(lambda s: fcl.is_valid(s.getX(), s.getY(), s.getYaw()))
    planner = HMNHS(ss.getSpaceInformation(), max_cells=125)
    ss.setPlanner(planner)
    st = ss.solve(60.0)
    assert st.getStatus() == S.EXACT_SOLUTION, st.asString()
    assert path_is_valid(ss)
    assert planner.last_info.get("marked", 0) >= 1  # rejected motions were repaired on the grid
    assert planner.last_info.get("refinements", 0) == 0 and planner.last_info["cells"] == 125 * 125

# -- row 4: planner.solve(1.0), the idiom of OMPL's demos ----------------------------------------------

def test_planner_solve_with_a_float_and_with_a_ptc():
    ss, planner, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    planner.setProblemDefinition(ss.getProblemDefinition())
    assert planner.solve(1.0).getStatus() == S.EXACT_SOLUTION
    planner.clear()
    ss.getProblemDefinition().clearSolutionPaths()
    assert planner.solve(ob.timedPlannerTerminationCondition(1.0)).getStatus() == S.EXACT_SOLUTION
    assert path_is_valid(ss)


# -- row 5: successive solves continue; clear() resets ----------------------------------------------------

def test_successive_short_solves_continue_where_the_last_one_stopped():
    """Each solve may call the checker 400 times (a termination condition counting the calls, so the test
    does not depend on the machine's speed): one solve cannot finish the serpentine; successive ones keep
    what the previous ones learned (same grid, knowledge only grows) and reach an exact path."""
    ss, planner, chk, _ = _hmnhs(SERPENT, SERPENT_BOXES, (2, 2), (28, 28))
    ss.setup()

    def budget(n):
        end = chk.calls + n
        return ob.PlannerTerminationCondition(lambda: chk.calls >= end)

    known, statuses, grid = [], [], planner.cell_source()
    for _ in range(40):
        st = ss.solve(budget(400))
        statuses.append(st.getStatus())
        assert planner.cell_source() is grid
        known.append(grid.known_count)
        if st.getStatus() == S.EXACT_SOLUTION:
            break
    assert statuses[0] != S.EXACT_SOLUTION  # the budget is too short to finish at once
    assert statuses[-1] == S.EXACT_SOLUTION and path_is_valid(ss)
    assert len(statuses) >= 3 and known == sorted(known)
    n = chk.calls
    assert ss.solve(budget(400)).getStatus() == S.EXACT_SOLUTION  # finished: the next solve returns it
    assert chk.calls - n < 400
    ss.clear()
    assert planner.cell_source().known_count < known[-1]  # clear(): back to what setup() sampled


# -- row 6: RealVectorStateSpace(2), and a clear error for other spaces ----------------------------------

@pytest.mark.parametrize("checker", CHECKERS)
def test_real_vector_space_2(checker):
    ss, planner, chk, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19), checker, space="r2")
    assert isinstance(ss.getSpaceInformation().getStateSpace(), ob.RealVectorStateSpace)
    assert ss.solve(2.0).getStatus() == S.EXACT_SOLUTION
    assert path_is_valid(ss)
    assert path_xy(ss)[-1] == pytest.approx((19, 19))


def test_other_spaces_are_refused_naming_the_supported_ones():
    for space in (ob.SE3StateSpace(), ob.RealVectorStateSpace(3), ob.SO2StateSpace()):
        with pytest.raises(TypeError, match=r"ob.SE2StateSpace or ob.RealVectorStateSpace\(2\)"):
            HMNHS(ob.SpaceInformation(space))


# -- row 7: a Python GoalRegion that is not sampleable ------------------------------------------------------

def test_a_python_goal_region_that_cannot_be_sampled():
    ss, planner, chk, state = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    si = ss.getSpaceInformation()

    class Corner(ob.GoalRegion):  # the top-right 2 m square, known only through distanceGoal
        def __init__(self, si):
            super().__init__(si)
            self.setThreshold(0.0)

        def distanceGoal(self, s):
            return math.hypot(max(17.0 - s.getX(), 0.0), max(17.0 - s.getY(), 0.0))

        def isSatisfied(self, s, *dist):
            return s.getX() >= 17.0 and s.getY() >= 17.0

    goal = Corner(si)
    ss.setGoal(goal)
    st = ss.solve(2.0)
    assert st.getStatus() == S.EXACT_SOLUTION, st.asString()
    assert path_is_valid(ss)
    end = path_xy(ss)[-1]
    assert end[0] >= 17.0 and end[1] >= 17.0


# -- row 8: a goal threshold is honoured ---------------------------------------------------------------------

def test_goal_threshold_ends_the_path_at_the_threshold():
    ss0, _, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    assert ss0.solve(2.0).getStatus() == S.EXACT_SOLUTION
    full = ss0.getSolutionPath().length()
    ss, planner, chk, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19), threshold=2.0)
    assert ss.solve(2.0).getStatus() == S.EXACT_SOLUTION
    path = ss.getSolutionPath()
    goal = ss.getProblemDefinition().getGoal()
    d = goal.distanceGoal(path.getState(path.getStateCount() - 1))  # SE2 distance: yaw counts too
    # where the path first enters the threshold ball (sampled at OMPL's validity step), not at its centre
    assert 2.0 - 0.6 < d <= 2.0
    assert ss.getSolutionPath().length() < full - 1.5


def test_the_cut_at_a_goal_state_skips_only_segments_that_cannot_reach_its_threshold():
    """For OMPL's GoalState the cut samples only the segments whose distance bound reaches the
    threshold; it must find the same first goal state as sampling every segment (a Python subclass of
    GoalState is sampled everywhere), also where a segment crosses the ball with both ends outside."""
    from mnhs_ompl.ompl_bridge.verify import PathVerifier

    class Everywhere(ob.GoalState):
        pass

    ss, state = user_setup(ROOM, PyBoxChecker([], 0.25, ROOM), (1, 1), (10, 10), threshold=1.0)
    si = ss.getSpaceInformation()
    goal = ss.getProblemDefinition().getGoal()
    dense = Everywhere(si)
    dense.setState(state((10, 10, 0)))
    dense.setThreshold(1.0)
    V = PathVerifier(si)
    for poses in ([(1, 1, 0), (1, 10.5, 0), (19, 10.5, 0), (10, 10, 0)],  # crosses the ball, ends outside
                  [(1, 1, 0), (5, 5, 1.0), (10, 10, 0)],
                  [(1, 1, 0), (19, 1, 0), (19, 19, 0)]):  # never reaches it
        cut = V.cut_at_goal(poses, goal)
        assert cut == V.cut_at_goal(poses, dense)
        if cut is not None:
            assert goal.isSatisfied(state(cut[-1])) and len(cut) <= len(poses)
    assert V.cut_at_goal([(1, 1, 0), (19, 1, 0), (19, 19, 0)], goal) is None
    assert len(V.cut_at_goal([(1, 1, 0), (1, 10.5, 0), (19, 10.5, 0), (10, 10, 0)], goal)) == 3


# -- row 9: specs say what the planner does -------------------------------------------------------------------

def test_specs_are_truthful():
    ss, planner, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    assert planner.specs["approximateSolutions"] is True
    assert planner.specs["optimizingPaths"] is False
    # the bindings do not expose OMPL's PlannerSpecs (documented in docs/ompl-bridge.md)
    with pytest.raises(TypeError):
        planner.getSpecs()


# -- the optimization objective ----------------------------------------------------------------------------------

def test_path_length_objective_is_accepted_and_others_are_refused_at_setup():
    ss, planner, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    assert ss.solve(2.0).getStatus() == S.EXACT_SOLUTION
    ss2, planner2, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19))
    ss2.setOptimizationObjective(ob.StateCostIntegralObjective(ss2.getSpaceInformation(), True))
    with pytest.raises(ValueError, match="path length only.*StateCostIntegralObjective"):
        ss2.setup()


# -- row 11: a script that plans with HMNHS and exits is as quiet as one with RRT* ----------------------------

def test_a_user_script_exits_quietly_like_rrtstar():
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})
        import ompl.geometric as og, ompl.util as ou
        from ompl_helpers import PyBoxChecker, user_setup, ROOM, ROOM_BOXES
        from mnhs_ompl.ompl_bridge import HMNHS
        ou.setLogLevel(ou.LOG_NONE)
        ss, state = user_setup(ROOM, PyBoxChecker(ROOM_BOXES, 0.25, ROOM), (1, 1), (19, 19))
        si = ss.getSpaceInformation()
        ss.setPlanner(HMNHS(si) if sys.argv[1] == "hmnhs" else og.RRTstar(si))
        for _ in range(3):
            print(ss.solve(0.5).asString())
            ss.clear()
    """)
    out = {}
    for which in ("rrtstar", "hmnhs"):
        proc = subprocess.run([sys.executable, "-c", script, which], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr[-2000:]
        out[which] = proc
    assert out["hmnhs"].stdout.splitlines() == ["Exact solution"] * 3
    assert out["hmnhs"].stderr == out["rrtstar"].stderr == ""


def test_a_benchmark_script_exits_quietly_like_rrtstar():
    """``ompl.tools.Benchmark`` of HMNHS, no ``del bm``: the exit prints what it prints for RRT* (nothing).
    (A Python callback stored in the Benchmark, e.g. ``setPostRunEvent(lambda ...)``, makes the bindings
    report leaks at exit for RRT* too: that is the callback's, not the planner's.)"""
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})
        import ompl.geometric as og, ompl.tools as ot, ompl.util as ou
        from ompl_helpers import PyBoxChecker, user_setup, SERPENT, SERPENT_BOXES
        from mnhs_ompl.ompl_bridge import HMNHS
        ou.setLogLevel(ou.LOG_NONE)
        ss, _ = user_setup(SERPENT, PyBoxChecker(SERPENT_BOXES, 0.25, SERPENT), (2, 2), (28, 28))
        si = ss.getSpaceInformation()
        bm = ot.Benchmark(ss, "serpent")
        bm.addPlanner(HMNHS(si) if sys.argv[1] == "hmnhs" else og.RRTstar(si))
        bm.benchmark(ot.Request(0.2, 1024.0, 2, 0.05, False, False, False))
        print("done")
    """)
    out = {}
    for which in ("rrtstar", "hmnhs"):
        proc = subprocess.run([sys.executable, "-c", script, which], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0 and proc.stdout.strip() == "done", proc.stderr[-2000:]
        out[which] = proc.stderr
    assert out["hmnhs"] == out["rrtstar"] == ""


# -- row 12: planner data --------------------------------------------------------------------------------------------

def test_planner_data_holds_the_final_leaf_graph():
    ss, planner, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19), params=HMNHSParams.leaves())
    assert ss.solve(2.0).getStatus() == S.EXACT_SOLUTION
    pd = planner.planner_data()
    cmap = planner.last_result.cellmap
    assert pd.numVertices() == cmap.n_leaves + 2  # every leaf, plus the start and goal vertices
    assert pd.numEdges() > cmap.n_leaves  # adjacency of the leaves (a connected map has >= n - 1)
    assert pd.numStartVertices() == 1 and pd.numGoalVertices() == 1


def test_planner_data_holds_the_component_graph_of_the_last_search():
    # the default (components) engine; chunks of 8 cells, so that the 32 x 32 first grid has 16 of them
    ss, planner, _, _ = _hmnhs(ROOM, ROOM_BOXES, (1, 1), (19, 19), params=HMNHSParams(chunk=8))
    assert ss.solve(2.0).getStatus() == S.EXACT_SOLUTION
    pd = planner.planner_data()
    cm = ComponentMap(planner.last_map, planner.params.chunk)  # the snapshot the last search labelled
    assert cm.n > 1
    assert pd.numVertices() == cm.n + 2  # a vertex per (chunk, free component), plus start and goal
    pairs = {tuple(sorted(r)) for r in cm.portals[:, :2].tolist()}
    assert pd.numEdges() == len(pairs) + 2  # one per adjacent pair of components, plus the two ends
    assert pd.numStartVertices() == 1 and pd.numGoalVertices() == 1


# -- the lazy map: a query checks a small fraction of the unit cells ---------------------------------------------

def test_a_query_checks_a_small_fraction_of_the_cells():
    # a fine grid (250 cells a side, 0.12 m): laziness, not coarseness, keeps the reads down
    ss, _, chk, _ = _hmnhs(SERPENT, SERPENT_BOXES, (2, 2), (28, 28))
    planner = HMNHS(ss.getSpaceInformation(), max_cells=250)
    ss.setPlanner(planner)
    ss.setup()
    grid = planner.cell_source()
    assert isinstance(grid, LazyValidityGrid)
    # the components engine runs on snapshots of the knowledge (unknown cells free), never cached
    assert planner.params_for(grid).engine == "components" and not planner.params_for(grid).keep_map
    sampled = grid.known_count
    assert sampled <= 0.1 * grid.nx * grid.ny  # setup: the grayness samples of the coarse cells
    n = chk.calls
    assert ss.solve(5.0).getStatus() == S.EXACT_SOLUTION
    assert planner.last_info["known_fraction"] < 0.5
    assert planner.last_info["solve_checks"] == grid.known_count - sampled
    assert chk.calls - n >= planner.last_info["solve_checks"]  # the rest: si.checkMotion of the paths


def test_a_refined_grid_keeps_the_checkers_answers_at_its_centres():
    """Refining by 3 puts every evaluated centre on a centre of the finer grid: those cells are known
    there without a call; a cell blocked by a rejected motion (its centre valid) is not carried over."""
    calls = []

    def valid(x, y, a):
        calls.append((x, y))
        return not (3.0 <= x <= 5.0 and 3.0 <= y <= 5.0)

    grid = LazyValidityGrid(valid, (0, 0, 10, 10), resolution=1.0)
    grid.ensure(2, 2, 4, 4)
    grid.mark_blocked(7.5, 7.5)
    fine = grid.refined(3)
    assert fine.resolution == pytest.approx(1 / 3) and (fine.nx, fine.ny) == (30, 30) and fine.checks == 0
    kx, ky = np.nonzero(fine.known.T)
    assert len(kx) == 16 and set(zip(kx % 3, ky % 3)) == {(1, 1)}  # the centre sub-cells of the 4 x 4 block
    for ix, iy in zip(kx, ky):
        x, y = fine.from_units(ix + 0.5, iy + 0.5)
        assert fine.blocked[iy, ix] == (not valid(float(x), float(y), 0.0))
    assert not fine.known[22, 22]  # the marked cell's centre sub-cell
    n = len(calls)
    fine.ensure(7, 7, 1, 1)  # the centre of coarse cell (2, 2): known already
    assert len(calls) == n and fine.checks == 0
    with pytest.raises(ValueError, match="odd"):
        grid.refined(2)


def test_the_outline_walk_evaluates_the_outline_and_its_free_layer_not_the_inside():
    # a 40 x 40 block in a 100 x 100 grid; the walk starts at one blocked cell of its left side
    grid = LazyValidityGrid(lambda x, y, a: not (30 <= x < 70 and 30 <= y < 70), (0, 0, 100, 100), resolution=1.0)
    grid.ensure_cells(np.array([29, 30]), np.array([50, 50]))  # a free cell next to a blocked one
    n = grid.trace_obstacles(np.array([30]), np.array([50]), radius=100)
    known = grid.known
    ring = np.zeros((100, 100), bool)
    ring[29:71, 29:71] = True
    ring[31:69, 31:69] = False  # the band: one free layer and the outline (no cell of the inside)
    assert known[ring].all()  # the whole outline, all the way round
    assert not known[~ring].any()  # nothing inside the outline, nothing away from the block
    assert n == int(ring.sum()) - 2
    # within a radius only the part of the outline near the hit
    grid2 = LazyValidityGrid(lambda x, y, a: not (30 <= x < 70 and 30 <= y < 70), (0, 0, 100, 100), resolution=1.0)
    grid2.ensure_cells(np.array([29, 30]), np.array([50, 50]))
    grid2.trace_obstacles(np.array([30]), np.array([50]), radius=5)
    assert grid2.known[45:56, 29:31].all() and grid2.known.sum() == 2 * 11  # rows 45-55 of the band


def test_the_outline_walk_follows_the_side_of_a_thin_wall_the_path_came_from():
    # a wall one cell thick; the walk starts from the west side: the east side is the other free region's
    grid = LazyValidityGrid(lambda x, y, a: not (50 <= x < 51 and 20 <= y < 80), (0, 0, 100, 100), resolution=1.0)
    grid.ensure_cells(np.array([49, 50]), np.array([50, 50]))
    grid.trace_obstacles(np.array([50]), np.array([50]), radius=5)
    assert grid.known[45:56, 49:51].all()  # the wall and its west side near the hit
    assert not grid.known[:, 51].any()  # nothing of the east side


def test_a_bundled_world_through_a_counting_python_checker_evaluates_under_5_percent_of_the_cells():
    from mnhs_ompl.collision import FclChecker
    from mnhs_ompl.ompl_bridge import make_problem
    from mnhs_ompl.worlds import load_world

    world = load_world("scatter")  # 600 scattered blocks: every obstacle the path meets is read lazily
    fcl = FclChecker(world)
    calls = [0]

    def checker(state):  # the user's own Python function (not the project's wrapper)
        calls[0] += 1
        return fcl.is_valid(state.getX(), state.getY(), state.getYaw())

    ss = make_problem(world)
    ss.setStateValidityChecker(checker)
    planner = HMNHS(ss.getSpaceInformation())
    ss.setPlanner(planner)
    ss.setup()
    grid = planner.cell_source()
    # the default first grid: 32 cells a side (50 m / 32 = 1.56 m), refined by 3 only where it fails
    assert isinstance(grid, LazyValidityGrid) and grid.nx * grid.ny == 32 * 32
    assert ss.solve(60.0).getStatus() == S.EXACT_SOLUTION
    # the map's checks (setup's grayness samples included) against a 250 x 250 grid (0.2 m cells, the
    # former default): a coarse read of the corridor, not a read of the map
    assert planner.last_info["grid_checks"] <= 0.05 * 250 * 250
    assert calls[0] >= grid.checks  # the map's checks are calls of the user's function (the rest: checkMotion)
