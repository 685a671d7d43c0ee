"""Executing paths: collision-free paths reach the goal untouched, paths through obstacles are caught."""
from __future__ import annotations

import heapq
import json
import math

import numpy as np
import pytest
import shapely

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.worlds import load_world
from sim import Limits, execute_path
from sim._pb import p
from sim.world import build_world

# small world: box [1,2]x[1.2,1.8], rotated box at (3.5,1.5), circle (1.6,3.5) r 0.45, L polygon at
# x 2.6-3.8 / y 2.4-3.8; start (0.5,0.5), goal (4.5,4.5). Along the bottom, then up the right side:
AROUND = [(0.5, 0.5, 0.0), (4.5, 0.5, math.pi / 2), (4.5, 4.5, math.pi / 2)]


def _shortest_tight_path(world, margin: float, start=None, goal=None):
    """Exact shortest path among obstacles grown by radius + margin (visibility graph, Dijkstra).

    It hugs the grown obstacles, as line-of-sight-shortened planner paths do, so the robot passes
    every corner with only ``margin`` to spare.
    """
    d = world.robot.radius + margin
    x0, y0, x1, y1 = world.bounds
    walls = shapely.box(x0 - 1, y0 - 1, x1 + 1, y1 + 1).difference(shapely.box(x0, y0, x1, y1))
    grown = shapely.union_all([world.obstacle_union.buffer(d, quad_segs=8), walls.buffer(d, quad_segs=8)])
    inner = grown.buffer(-1e-7)
    nodes = [start or world.start.xy, goal or world.goal.xy]
    for g in getattr(grown, "geoms", [grown]):
        for ring in [g.exterior, *g.interiors]:
            for q in list(ring.coords)[:-1]:
                if x0 < q[0] < x1 and y0 < q[1] < y1:
                    nodes.append(q)
    pts = np.array(nodes)
    n = len(pts)
    dist = {0: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, 0)]
    done = set()
    while heap:
        du, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == 1:
            break
        others = [v for v in range(n) if v not in done]
        lines = shapely.linestrings([[pts[u], pts[v]] for v in others])
        free = ~shapely.intersects(lines, inner)
        for v, ok in zip(others, free):
            if ok:
                dv = du + float(np.hypot(*(pts[v] - pts[u])))
                if dv < dist.get(v, math.inf):
                    dist[v] = dv
                    prev[v] = u
                    heapq.heappush(heap, (dv, v))
    chain = [1]
    while chain[-1] != 0:
        chain.append(prev[chain[-1]])
    xy = [tuple(pts[i]) for i in reversed(chain)]
    yaw = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(xy, xy[1:])]
    return [(x, y, t) for (x, y), t in zip(xy, yaw + yaw[-1:])]


def test_hand_built_path_around_obstacles_reaches_the_goal_untouched():
    world = load_world("small")
    planned_clearance = world.obstacle_union.distance(shapely.LineString([w[:2] for w in AROUND]))
    r = execute_path(world, AROUND)
    assert r.status == "reached" and r.reached
    assert r.contacts == 0 and r.contact_events == 0 and r.first_contact is None
    assert r.goal_error <= r.goal_tolerance
    # clearance measured by pybullet = the path's clearance minus the robot radius, less any deviation
    assert r.min_clearance == pytest.approx(planned_clearance - world.robot.radius,
                                            abs=r.max_deviation + 0.005)
    assert r.max_deviation < 0.05
    tr = r.trajectory
    assert tr.shape[1] == 4 and np.all(np.diff(tr[:, 3]) > 0)
    assert np.hypot(tr[-1, 0] - 4.5, tr[-1, 1] - 4.5) <= 0.1
    assert r.sim_time_s == pytest.approx(tr[-1, 3])
    json.dumps(r.to_json())  # serialisable as it is


@pytest.mark.parametrize("start, goal", [(None, None), ((0.5, 2.2), (4.4, 3.2))])
def test_tight_shortest_path_with_planner_clearance_is_driven_without_contact(start, goal):
    """A path with only 5 cm to spare at every corner (the bundled robot's planning clearance)."""
    world = load_world("small")
    path = _shortest_tight_path(world, margin=world.robot.clearance, start=start, goal=goal)
    assert len(path) >= 4
    assert world.obstacle_union.distance(shapely.LineString([w[:2] for w in path])) == pytest.approx(
        world.robot.inflation, abs=0.01)
    r = execute_path(world, path)
    assert r.status == "reached", r.message
    assert r.contacts == 0 and r.min_clearance > 0.0
    assert r.max_deviation < world.robot.clearance


def test_path_through_an_obstacle_is_a_collision_located_at_that_obstacle():
    world = load_world("small")
    box = world.obstacles[0]  # [1, 2] x [1.2, 1.8]
    r = execute_path(world, [(0.5, 1.5, 0.0), (2.5, 1.5, 0.0)])
    assert r.status == "collision" and not r.reached and r.contacts > 0 and r.contact_events >= 1
    c = r.first_contact
    assert c is not None and c.obstacle == 0
    assert box.geometry.distance(shapely.Point(c.x, c.y)) < 0.01  # the contact point is on the box
    assert c.robot_x == pytest.approx(1.0 - world.robot.radius, abs=0.02)  # robot front at the face
    assert 0.5 < c.t < 2.0  # 0.25 m from rest at 0.5 m/s^2 takes 1 s
    assert r.min_clearance is not None and r.min_clearance <= 0.0


def test_touching_counts_even_when_the_goal_is_reached():
    """Graze the circle (1.6, 3.5; r 0.45) by 1 cm: the robot slides past it, but that is a failure."""
    world = load_world("small")
    y = 3.5 + 0.45 + world.robot.radius - 0.01
    r = execute_path(world, [(0.6, y, 0.0), (2.3, y, 0.0)], stop_on_contact=False)
    assert r.reached and r.status == "collision"
    assert r.first_contact is not None and r.first_contact.obstacle == 2
    assert r.contacts > 0 and r.contact_events >= 1


def test_free_world_straight_path_reaches_and_ground_contact_is_not_counted():
    world = load_world("free")
    r = execute_path(world, [(1.0, 1.0, math.pi / 4), (3.0, 3.0, math.pi / 4)])
    assert r.status == "reached" and r.contacts == 0
    assert r.max_deviation < 0.01
    assert r.path_length == pytest.approx(2 * math.sqrt(2))
    assert r.driven_length == pytest.approx(r.path_length, abs=0.05)
    # the robot does stand on the ground: pybullet reports those contacts, the report ignores them
    with build_world(world) as sim:
        ground_contacts = _ground_contacts_of_a_resting_robot(sim)
    assert ground_contacts >= 3


def _ground_contacts_of_a_resting_robot(sim) -> int:
    import tempfile
    from pathlib import Path

    from sim.robot import DiffDriveRobot, RobotSpec

    with tempfile.TemporaryDirectory() as tmp:
        robot = DiffDriveRobot(sim.client, RobotSpec(), 2.0, 2.0, 0.0, Path(tmp))
        robot.settle()
        p.performCollisionDetection(physicsClientId=sim.client)
        return len(p.getContactPoints(bodyA=robot.body, bodyB=sim.ground, physicsClientId=sim.client))


@pytest.mark.parametrize("limits", [Limits(), Limits(v_max=0.3, w_max=0.8, a_max=0.3, alpha_max=1.0)])
def test_speed_and_turn_rate_limits_are_respected(limits):
    world = load_world("small")
    # a right-angle corner: drive, stop, turn in place 90 degrees, drive
    r = execute_path(world, [(0.5, 0.5, 0.0), (4.5, 0.5, 0.0), (4.5, 2.5, math.pi / 2)], limits=limits)
    assert r.status == "reached"
    assert r.max_speed <= limits.v_max * 1.02  # measured chassis speed (0.25 s averages)
    assert r.max_speed >= limits.v_max * 0.9  # and it does drive at about the limit on the long side
    assert r.max_yaw_rate <= limits.w_max * 1.05
    tr = r.trajectory
    # the corner was taken on the spot: the driven path passes within 2 cm of the vertex
    assert np.min(np.hypot(tr[:, 0] - 4.5, tr[:, 1] - 0.5)) < 0.03


def test_time_limit_gives_timeout():
    world = load_world("free")
    r = execute_path(world, [(1.0, 1.0, 0.0), (20.0, 1.0, 0.0)], max_time=2.0)
    assert r.status == "timeout" and not r.reached and r.contacts == 0
    assert r.sim_time_s == pytest.approx(2.0, abs=0.01)
    assert "time limit" in r.message


def test_bad_waypoints_are_a_clear_error():
    world = load_world("free")
    with pytest.raises(MnhsError, match="at least 1 waypoint"):
        execute_path(world, [])
    with pytest.raises(MnhsError,
                       match=r"waypoint 1 \(1e\+09, 1\) is outside the workspace \[0, 50\] x \[0, 50\]"):
        execute_path(world, [(1.0, 1.0, 0.0), (1e9, 1.0, 0.0)])
    with pytest.raises(MnhsError, match="outside the workspace"):
        execute_path(world, [(1.0, 1.0), (1.0, -0.01)])
    with pytest.raises(MnhsError, match="max_time must be positive and at most 14400 s"):
        execute_path(world, [(1.0, 1.0), (2.0, 1.0)], max_time=float("inf"))
    with pytest.raises(MnhsError, match="waypoint 1"):
        execute_path(world, [(1.0, 1.0, 0.0), (2.0, float("nan"), 0.0)])
