"""Issue 15: the conservative C-space raster closes a gap slightly wider than the robot; before a grid
planner says "infeasible" in world mode it re-rasters finer and checks the path with the exact geometry
(``mnhs_ompl.refinement``)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mnhs_ompl.planning import plan_grid, plan_world
from mnhs_ompl.refinement import exactly_free, finer_world
from mnhs_ompl.worlds import parse_world

R = 0.17  # robot radius (m)


def _wall_world(gap: float, angle: float = 0.5, thickness: float = 0.04):
    """A thin wall across a 5 m x 5 m world at ``angle``, through the centre, with one gap of ``gap`` m
    in the middle; start above it, goal below."""
    c = np.array([2.5, 2.5])
    d = np.array([math.cos(angle), math.sin(angle)])
    length = 3.0
    obs = []
    for s in (-1, 1):
        cc = c + s * (gap / 2 + length / 2) * d
        obs.append({"type": "box", "center": [float(cc[0]), float(cc[1])], "size": [length, thickness],
                    "angle": angle})
    return parse_world({"name": "gap", "workspace": {"width": 5.0, "height": 5.0, "resolution": 0.05},
                        "robot": {"radius": R}, "start": [1.0, 4.0], "goal": [4.0, 1.0], "obstacles": obs},
                       "gap.yaml")


def _clearance(world, waypoints) -> float:
    line = shapely.LineString([(w[0], w[1]) for w in waypoints])
    return float(shapely.distance(line, world.obstacle_union))


@pytest.mark.parametrize("planner", ["astar", "hmnhs"])
def test_a_gap_slightly_wider_than_the_robot_is_found(planner):
    world = _wall_world(2 * R + 0.02)  # 1 cm to spare on each side: the 5 cm grid closes it
    g = world.cspace
    coarse = plan_grid(g, g.to_units(*world.start.xy), g.to_units(*world.goal.xy), planner, time_limit=30)
    assert coarse.status == "infeasible"
    out = plan_world(world, planner, time_limit=60)
    assert out.status == "exact", out.message
    assert "checked with the exact geometry" in out.message and out.extra["refined_resolution"] < 0.05
    # shapely: the whole path keeps the robot's radius from the walls and passes through the gap
    assert _clearance(world, out.waypoints) >= R - 1e-9
    assert exactly_free(world, out.waypoints)
    assert out.waypoints[0][:2] == pytest.approx(world.start.xy) and out.waypoints[-1][:2] == pytest.approx(
        world.goal.xy)


def test_a_gap_narrower_than_the_robot_stays_infeasible_and_says_at_which_resolution():
    world = _wall_world(2 * R - 0.01)
    out = plan_world(world, "astar", time_limit=3)
    assert out.status in ("infeasible", "timeout")
    if out.status == "infeasible":
        assert out.message.startswith("infeasible at resolution ")
        assert out.extra["refined_resolution"] <= 0.05


def test_exactly_free_is_exact():
    world = _wall_world(2 * R + 0.02)
    mid = (2.5, 2.5)
    n = np.array([-math.sin(0.5), math.cos(0.5)])
    through = [(mid[0] + 1 * n[0], mid[1] + 1 * n[1]), (mid[0] - 1 * n[0], mid[1] - 1 * n[1])]
    assert exactly_free(world, through)  # straight through the middle of the gap: 1 cm to spare
    shifted = [(x + 0.011 * math.cos(0.5), y + 0.011 * math.sin(0.5)) for x, y in through]
    assert not exactly_free(world, shifted)  # 1.1 cm towards one wall end: touches it
    assert not exactly_free(world, [(0.1, 0.1), (1.0, 1.0)])  # starts inside the border band


def test_finer_world_of_a_grid_world_keeps_its_obstacles():
    from mnhs_ompl.worlds.gridworld import make_grid_world
    from mnhs_ompl.worlds.model import Robot

    b = np.zeros((10, 12), bool)
    b[3:5, 4:9] = True
    w = make_grid_world(b, name="g", source="<test>", resolution=0.1, robot=Robot(radius=0.05))
    f = finer_world(w)
    assert f.resolution == 0.05 and f.shape == (20, 24)
    assert np.array_equal(f.occupancy[::2, ::2], b) and f.occupancy.sum() == 4 * b.sum()
    assert (f.width, f.height, f.origin) == (w.width, w.height, w.origin)


def test_a_sealed_wall_is_proved_infeasible_without_refining():
    world = _wall_world(0.0)  # the two halves touch: no gap at all
    assert not __import__("mnhs_ompl.refinement", fromlist=["x"]).passage_possible(world)
    out = plan_world(world, "astar", time_limit=30)
    assert out.status == "infeasible" and out.message.startswith("infeasible at every resolution")
    assert out.time_s < 5.0  # no finer grid was built (generous: building one takes seconds)


def test_the_optimistic_grid_is_inside_the_true_c_space_obstacles():
    from mnhs_ompl.refinement import optimistic_blocked

    world = _wall_world(2 * R + 0.02)
    ob = optimistic_blocked(world)
    iy, ix = np.nonzero(ob)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(ix), size=min(300, len(ix)), replace=False)
    res = world.resolution
    for k in pick:  # every corner and the centre of a certainly-blocked cell is closer than R
        for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1), (0.5, 0.5)):
            p = shapely.Point((ix[k] + dx) * res, (iy[k] + dy) * res)
            assert shapely.distance(p, world.obstacle_union) < R
