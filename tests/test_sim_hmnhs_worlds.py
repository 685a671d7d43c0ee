"""Issue 5, tests: "On every bundled world, the HMNHS path executes with zero contacts and reaches the goal".

Each bundled world is planned with ``plan_world(world, "hmnhs")`` and the path is driven in pybullet by
``execute_path``, which reads the robot's contact points every physics step (240 Hz). The 1000 x 1000
worlds take 140-260 s of simulated time (34 000-62 000 steps); the six runs together take about 40 s of
wall time on one core (measured: small 1 s, free 4 s, single 6 s, scalability 8 s, scatter 10 s,
maze 11 s). That a touch is caught at all is tested in ``test_sim_run.py`` (a path through a box).
"""
from __future__ import annotations

import pytest
import shapely

from mnhs_ompl.planning import plan_world
from mnhs_ompl.worlds import load_world
from sim import execute_path

BUNDLED = ["small", "free", "single", "scalability", "scatter", "maze"]


@pytest.mark.parametrize("name", BUNDLED)
def test_hmnhs_path_is_driven_to_the_goal_without_contact(name):
    world = load_world(name)
    # generous limit: a cold numba cache compiles the kernels inside the first call (about 5 s)
    plan = plan_world(world, "hmnhs", time_limit=120.0)
    assert plan.status == "exact", (plan.status, plan.message)
    assert len(plan.waypoints) >= 2
    r = execute_path(world, plan.waypoints)
    assert r.status == "reached", (r.message, r.first_contact)
    assert r.reached and r.contacts == 0 and r.contact_events == 0 and r.first_contact is None
    assert r.goal_error <= r.goal_tolerance
    # the robot kept off everything: positive clearance (where anything came near) and it followed the
    # plan to within the planner's clearance
    assert r.min_clearance is None or r.min_clearance > 0.0
    assert r.max_deviation < world.robot.clearance
    assert r.path_length == pytest.approx(plan.length, rel=1e-6)
    assert r.driven_length == pytest.approx(plan.length, rel=0.02, abs=0.05)
    end = shapely.Point(r.trajectory[-1, :2])
    assert end.distance(shapely.Point(world.goal.xy)) <= r.goal_tolerance


def test_straight_line_through_the_scatter_world_is_caught_as_a_collision():
    """The same check on a 1000 x 1000 world can fail: start to goal in a straight line hits a scatterer."""
    world = load_world("scatter")
    line = shapely.LineString([world.start.xy, world.goal.xy])
    hit = [i for i, o in enumerate(world.obstacles) if o.geometry.distance(line) < world.robot.radius]
    assert hit
    r = execute_path(world, [world.start.xy, world.goal.xy], stop_on_contact=True)
    assert r.status == "collision" and r.contacts > 0 and not r.reached
    assert r.first_contact is not None and r.first_contact.obstacle in hit
    assert r.min_clearance is not None and r.min_clearance <= 0.0
