"""OMPL baselines through ``solve_world`` (the path behind ``mnhs plan --planner rrtstar``) (issue 4)."""
from __future__ import annotations

import dataclasses
import math

import pytest

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.collision import FclChecker
from mnhs_ompl.ompl_bridge import make_planner, make_space_information, solve_world
from mnhs_ompl.ompl_bridge.baselines import RANGE_FRACTION, workspace_diagonal
from mnhs_ompl.ompl_bridge.spaces import se2_state
from mnhs_ompl.worlds import Pose, load_world


@pytest.fixture(scope="module")
def small():
    return load_world("small")


@pytest.mark.parametrize("planner", ["rrtstar", "prm"])
def test_baselines_solve_the_small_world_with_checked_motions(small, planner):
    out = solve_world(small, planner, time_limit=0.3, seed=5)
    assert out.status == "exact", out.message
    assert out.waypoints[0][:2] == pytest.approx((small.start.x, small.start.y))
    assert out.waypoints[-1][:2] == pytest.approx((small.goal.x, small.goal.y))
    checker = FclChecker(small)
    si = make_space_information(small, checker)
    space = si.getStateSpace()
    states = [se2_state(space, *w) for w in out.waypoints]
    assert all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))
    assert checker.path_valid(out.waypoints)
    # yaw along travel
    for a, b in zip(out.waypoints, out.waypoints[1:]):
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        assert math.remainder(a[2] - heading, 2 * math.pi) == pytest.approx(0, abs=1e-9)
    straight = math.hypot(small.goal.x - small.start.x, small.goal.y - small.start.y)
    assert straight <= out.length <= out.raw_length + 1e-9
    assert out.planner in ("RRTstar", "PRM") and out.extra["ompl_status"] == "Exact solution"
    assert out.to_json()["status"] == "exact"


@pytest.mark.parametrize("which", ["start", "goal"])
def test_endpoint_in_collision_is_reported_without_planning(small, which):
    bad = dataclasses.replace(small, **{which: Pose(1.5, 1.5, 0.0)})
    out = solve_world(bad, "rrtconnect", time_limit=0.2)
    assert out.status == f"invalid_{which}"
    assert "in collision" in out.message and which in out.message


def test_endpoint_near_the_wall_is_invalid(small):
    bad = dataclasses.replace(small, start=Pose(0.1, 2.5, 0.0))
    out = solve_world(bad, "prm", time_limit=0.2)
    assert out.status == "invalid_start" and "border" in out.message


def test_unknown_planner_and_bad_setting_are_clear_errors(small):
    with pytest.raises(MnhsError, match="unknown planner 'rrtstr'.*rrtstar"):
        solve_world(small, "rrtstr", time_limit=0.1)
    si = make_space_information(small)
    with pytest.raises(MnhsError, match="has no setting 'nonsense'"):
        make_planner("rrtstar", si, nonsense=3)


def test_range_is_relative_to_the_workspace(small):
    si = make_space_information(small)
    p = make_planner("rrtconnect", si)
    assert p.getRange() == pytest.approx(RANGE_FRACTION * workspace_diagonal(si))
    assert make_planner("rrtstar", si, range=0.7, goal_bias=0.2).getGoalBias() == pytest.approx(0.2)
