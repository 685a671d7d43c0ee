"""python-fcl validity checker: agreement with exact geometry and with the C-space grid; motions per
obstacle kind; motion-checking resolution tied to the unit grid (issue 4, "The validity checker")."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mnhs_ompl.ompl_bridge.spaces import make_space_information, se2_state
from mnhs_ompl.collision import FclChecker, triangulate
from mnhs_ompl.worlds import Obstacle, Pose, Robot, World, load_world, parse_world

BAND = 1e-3  # states within 1 mm of the free/blocked boundary are not compared


def _exact_obstacle_distance(world: World, x: float, y: float) -> float:
    """Distance from a point to the obstacles; circles analytically (shapely's are inscribed polygons)."""
    d = math.inf
    p = shapely.Point(x, y)
    for o in world.obstacles:
        if o.kind == "circle":
            d = min(d, math.hypot(x - o.center[0], y - o.center[1]) - o.radius)
        else:
            d = min(d, o.geometry.distance(p))
    return d


def _border_distance(world: World, x: float, y: float) -> float:
    x0, y0, x1, y1 = world.bounds
    return min(x - x0, x1 - x, y - y0, y1 - y)


@pytest.fixture(scope="module")
def small():
    return load_world("small")


@pytest.fixture(scope="module")
def small_checker(small):
    return FclChecker(small)


def test_fcl_agrees_with_exact_distances_on_random_states(small, small_checker):
    rng = np.random.default_rng(1)
    r = small.robot.inflation
    compared = 0
    for x, y in rng.uniform(0.0, 5.0, (3000, 2)):
        d = min(_exact_obstacle_distance(small, x, y), _border_distance(small, x, y))
        if abs(d - r) < BAND:
            continue
        compared += 1
        assert small_checker.is_valid(x, y, rng.uniform(-math.pi, math.pi)) == (d >= r), (x, y, d)
        if d >= r:
            assert small_checker.clearance(x, y) == pytest.approx(d - r, abs=BAND)
    assert compared > 2900


def test_grid_and_fcl_agree_away_from_cell_boundaries(small, small_checker):
    """Grid free => fcl valid everywhere; and equality more than one cell diagonal away from the
    C-space obstacle boundary (the grid is conservative by at most one cell)."""
    grid = small.cspace
    rng = np.random.default_rng(2)
    r = small.robot.inflation
    margin = math.sqrt(2) * small.resolution
    free_cells = both = 0
    for x, y in rng.uniform(0.0, 5.0, (4000, 2)):
        valid = small_checker.is_valid(x, y)
        free = grid.is_free_point(x, y)
        if free:
            free_cells += 1
            assert valid, (x, y)
        d = min(_exact_obstacle_distance(small, x, y), _border_distance(small, x, y))
        if abs(d - r) > margin:
            both += 1
            assert free == valid, (x, y, d)
    assert free_cells > 1000 and both > 3000


def _kinds_world() -> World:
    """One obstacle of every vector kind, far apart, in a 10 m x 4 m arena."""
    data = {
        "name": "kinds",
        "workspace": {"width": 10.0, "height": 4.0, "resolution": 0.05},
        "robot": {"radius": 0.2, "clearance": 0.05},
        "start": [0.5, 0.5], "goal": [9.5, 3.5],
        "obstacles": [
            {"type": "box", "center": [1.0, 2.0], "size": [0.6, 1.0]},
            {"type": "box", "center": [3.0, 2.0], "size": [1.2, 0.3], "angle": 0.7},
            {"type": "circle", "center": [5.0, 2.0], "radius": 0.4},
            {"type": "polygon", "points": [[6.6, 1.6], [7.2, 1.7], [7.3, 2.3], [6.8, 2.5], [6.5, 2.1]]},
            {"type": "polygon", "points": [[8.0, 1.2], [9.6, 1.2], [9.6, 2.8], [9.4, 2.8], [9.4, 1.4],
                                           [8.2, 1.4], [8.2, 2.8], [8.0, 2.8]]},  # a U, open at the top
        ],
    }
    return parse_world(data, "<kinds>")


def _cells_world() -> World:
    """A grid-sourced world: blocked unit cells and their merged boxes as 'cells' obstacles."""
    res = 0.1
    blocked = np.zeros((30, 40), dtype=bool)
    blocked[10:20, 18:21] = True  # a 0.3 m x 1.0 m block
    blocked[25, 5] = True  # a single cell
    obstacles = (
        Obstacle("cells", shapely.box(1.8, 1.0, 2.1, 2.0)),
        Obstacle("cells", shapely.box(0.5, 2.5, 0.6, 2.6)),
    )
    return World(name="cells", width=4.0, height=3.0, resolution=res, start=Pose(0.5, 0.5),
                 goal=Pose(3.5, 2.5), robot=Robot(radius=0.15, clearance=0.05), obstacles=obstacles,
                 grid_blocked=blocked, kind="grid")


# (obstacle index or name, colliding segment, free segment) -- free segments pass >= 5 cm from the
# grown obstacle, colliding ones go straight through it
KIND_MOTIONS = {
    "box": ((1.0, 0.5), (1.0, 3.5), (0.35, 0.5), (0.35, 3.5)),
    "rotated box": ((2.0, 2.0), (4.0, 2.0), (3.0, 0.3), (3.0, 1.2)),
    "circle": ((5.0, 0.5), (5.0, 3.5), (5.7, 0.5), (5.7, 3.5)),
    "convex polygon": ((6.0, 2.0), (8.0, 2.0), (6.9, 0.3), (7.0, 1.25)),
    "non-convex polygon": ((7.7, 2.0), (9.7, 2.0), (8.8, 3.5), (8.8, 1.8)),  # free: down into the U
}


@pytest.mark.parametrize("kind", list(KIND_MOTIONS))
def test_known_colliding_and_free_motion_per_obstacle_kind(kind):
    world = _kinds_world()
    checker = FclChecker(world)
    si = make_space_information(world, checker)
    space = si.getStateSpace()
    a, b, c, d = KIND_MOTIONS[kind]
    assert not checker.segment_valid(a, b)
    assert checker.segment_valid(c, d)
    assert not si.checkMotion(se2_state(space, *a, 0.0), se2_state(space, *b, 0.0))
    assert si.checkMotion(se2_state(space, *c, 0.0), se2_state(space, *d, 0.0))


def test_known_colliding_and_free_motion_for_grid_cells():
    world = _cells_world()
    checker = FclChecker(world)
    assert sorted(checker.objects) == ["0:cells", "1:cells"]
    si = make_space_information(world, checker)
    space = si.getStateSpace()
    for a, b, hit in (((1.0, 1.5), (3.0, 1.5), True), ((1.0, 0.4), (3.0, 0.4), False),
                      ((0.2, 2.55), (1.0, 2.55), True), ((0.2, 2.25), (1.0, 2.25), False)):
        assert checker.segment_valid(a, b) == (not hit), (a, b)
        assert si.checkMotion(se2_state(space, *a), se2_state(space, *b)) == (not hit), (a, b)
    # grid and fcl agree on cell centres away from the grown cells
    grid = world.cspace
    for iy in range(0, 30, 3):
        for ix in range(0, 40, 3):
            x, y = grid.cell_center(ix, iy)
            if grid.is_free_point(x, y):
                assert checker.is_valid(x, y)


def test_non_convex_polygon_is_decomposed_into_triangles_covering_it():
    world = _kinds_world()
    u = world.obstacles[4]
    assert not u.is_convex
    tris = triangulate(u.geometry)
    assert sum(t.area for t in tris) == pytest.approx(u.geometry.area)
    assert shapely.union_all(tris).symmetric_difference(u.geometry).area < 1e-9
    names = [n for n in FclChecker(world).objects if n.startswith("4:")]
    assert len(names) == len(tris) and all("/" in n for n in names)
    # a robot deep inside the U's wall is in collision; in the U's mouth it is free
    ch = FclChecker(world)
    assert not ch.is_valid(8.1, 2.0) and ch.is_valid(8.8, 2.6)


def test_walled_border_and_states_outside_the_workspace(small_checker, small):
    r = small.robot.inflation
    assert small_checker.is_valid(r + 0.01, 2.5)
    assert not small_checker.is_valid(r - 0.01, 2.5)
    assert not small_checker.is_valid(-1.0, 2.5)
    assert small_checker.clearance(r - 0.01, 2.5) == 0.0


def test_rectangular_robot_is_a_box_posed_with_yaw():
    data = {"workspace": {"width": 4.0, "height": 4.0, "resolution": 0.05},
            "robot": {"radius": 0.1, "length": 0.8, "width": 0.2, "clearance": 0.05},
            "start": [0.6, 0.6], "goal": [3.4, 3.4],
            "obstacles": [{"type": "box", "center": [2.0, 2.0], "size": [0.4, 0.4]}]}
    world = parse_world(data, "<rect>")
    ch = FclChecker(world)
    # 0.5 m from the box centre to the robot centre along x: along-x the robot reaches 0.45 m
    assert not ch.is_valid(2.0 + 0.2 + 0.44, 2.0, 0.0)
    assert ch.is_valid(2.0 + 0.2 + 0.46, 2.0, 0.0)
    # turned 90 degrees it is only 0.15 m wide
    assert ch.is_valid(2.0 + 0.2 + 0.2, 2.0, math.pi / 2)
    rng = np.random.default_rng(3)
    obst = world.obstacle_union
    compared = 0
    for x, y, a in np.c_[rng.uniform(0.5, 3.5, (1500, 2)), rng.uniform(-math.pi, math.pi, 1500)]:
        rect = shapely.affinity.rotate(shapely.box(x - 0.45, y - 0.15, x + 0.45, y + 0.15), a, origin=(x, y),
                                       use_radians=True)
        outer, inner = rect.buffer(BAND, join_style="mitre"), rect.buffer(-BAND, join_style="mitre")
        hit_outer, hit_inner = outer.intersects(obst), inner.intersects(obst)
        if hit_outer != hit_inner:
            continue
        x0, y0, x1, y1 = rect.bounds
        inside = x0 >= 0 and y0 >= 0 and x1 <= 4 and y1 <= 4
        compared += 1
        assert ch.is_valid(x, y, a) == (inside and not hit_inner), (x, y, a)
    assert compared > 1400


def test_motion_resolution_is_tied_to_the_unit_grid(small):
    checker = FclChecker(small)
    si = make_space_information(small, checker)
    space = si.getStateSpace()
    step = small.resolution / 2
    assert checker.step_translation == pytest.approx(step)
    for length in (1.0, 2.3):
        checker.checks = 0
        assert si.checkMotion(se2_state(space, 0.5, 4.6), se2_state(space, 0.5 + length, 4.6))
        assert math.ceil(length / step) <= checker.checks <= math.ceil(length / step) + 1
    # our own segment test uses the same step
    checker.checks = 0
    assert checker.segment_valid((0.5, 4.6), (1.5, 4.6))
    assert checker.checks == math.ceil(1.0 / step) + 1


def test_no_segment_skips_over_a_one_cell_obstacle():
    """A 1-cell-thick wall and a tiny robot: every crossing segment is rejected, at any offset."""
    data = {"workspace": {"width": 2.0, "height": 2.0, "resolution": 0.05},
            "robot": {"radius": 0.005, "clearance": 0.0},
            "start": [0.2, 0.2], "goal": [1.8, 1.8],
            "obstacles": [{"type": "box", "center": [1.0, 1.0], "size": [0.05, 1.6]}]}
    world = parse_world(data, "<thin>")
    ch = FclChecker(world)
    si = make_space_information(world, ch)
    space = si.getStateSpace()
    rng = np.random.default_rng(4)
    for y0, y1, off in np.c_[rng.uniform(0.3, 1.7, (200, 2)), rng.uniform(0.0, 0.05, 200)]:
        a, b = (0.6 + off, y0), (1.4 - off, y1)
        assert not ch.segment_valid(a, b)
        assert not si.checkMotion(se2_state(space, *a), se2_state(space, *b))
