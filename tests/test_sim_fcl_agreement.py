"""Issue 5, tests: "The world built in pybullet agrees with the fcl checker: sample states, compare".

The planner's python-fcl checker (``mnhs_ompl.collision.FclChecker``) and the pybullet scene
(``sim.world.build_world``) are built independently from one ``World``. At sampled states the
planning footprint (a disc of radius + clearance = ``robot.inflation``) is probed in both:

- validity: fcl ``is_valid`` equals "pybullet's closest distance from the footprint cylinder to any
  obstacle or wall is positive";
- clearance: for valid states, fcl ``clearance`` equals pybullet's distance to within 2 mm wherever
  something is within the probe's query distance.

Half the states are uniform, half scattered around obstacle boundaries (where disagreement would show).
States whose footprint edge lies within 1 cm of an obstacle or of a wall (measured with shapely, a third
opinion) are too close to call -- shapely's circles are 128-gons, pybullet's hulls have 1 mm margins --
and are left out. Worlds: ``small`` (boxes, a rotated box, a circle, a non-convex polygon),
``scalability`` (a 1000 x 1000 vector world), an occupancy picture written by the test (merged cell
boxes of a grid world) and a Moving AI map (tests/data/AR0500SR.map: unwalled, 1 m cells).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from PIL import Image, ImageDraw

from mnhs_ompl.collision import FclChecker
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.image_world import load_image_world
from mnhs_ompl.worlds.model import Robot, World
from sim.world import build_world
from movingai_data import BUNDLED_MAP

#: too close to call: the footprint edge within this of a boundary (metres)
UNDECIDED = 0.01
#: pybullet's probe query distance, in footprint radii
QUERY = 1.5


def _picture_world(tmp_path: Path) -> World:
    """A 200 x 200 px occupancy picture (0.05 m/px): blocks, a disc, a diagonal wall, specks, a ring."""
    img = Image.new("L", (200, 200), 255)
    d = ImageDraw.Draw(img)
    d.rectangle([20, 30, 70, 60], fill=0)
    d.rectangle([120, 10, 135, 110], fill=0)
    d.ellipse([40, 120, 90, 170], fill=0)
    d.line([(100, 190), (190, 120)], fill=0, width=3)  # a staircase of cells
    d.ellipse([140, 140, 180, 180], outline=0, width=2)  # a ring with free space inside
    rng = np.random.default_rng(11)
    for x, y in rng.integers(0, 200, (40, 2)):
        d.point((int(x), int(y)), fill=0)  # single-cell specks
    f = tmp_path / "picture.png"
    img.save(f)
    return load_image_world(f, resolution=0.05, robot=Robot(radius=0.25, clearance=0.05))


def _movingai_world() -> World:
    w = load_world(str(BUNDLED_MAP))
    # Moving AI agents are points; give it a disc robot 1.5 cells across so that footprints overlap
    # several merged boxes at once
    return dataclasses.replace(w, robot=Robot(radius=0.6, clearance=0.15))


def _world(name: str, tmp_path: Path) -> World:
    if name == "picture":
        return _picture_world(tmp_path)
    if name == "movingai":
        return _movingai_world()
    return load_world(name)


def _samples(world: World, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = world.bounds
    uniform = rng.uniform([x0, y0], [x1, y1], size=(n, 2))
    edge = shapely.get_coordinates(world.obstacle_union.boundary.segmentize(world.robot.inflation / 4))
    near = edge[rng.integers(0, len(edge), n)] + rng.normal(0.0, world.robot.inflation, (n, 2))
    pts = np.concatenate([uniform, near])
    inside = (pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)
    return pts[inside]


@pytest.mark.parametrize("name", ["small", "scalability", "picture", "movingai"])
def test_pybullet_scene_agrees_with_the_fcl_checker(name, tmp_path):
    world = _world(name, tmp_path)
    infl = world.robot.inflation
    query = QUERY * infl
    checker = FclChecker(world)
    assert checker.footprint_radius == pytest.approx(infl)
    pts = _samples(world, 1500, seed=3)
    rng = np.random.default_rng(4)
    yaws = rng.uniform(-math.pi, math.pi, len(pts))
    d_obst = shapely.distance(world.obstacle_union, shapely.points(pts))
    x0, y0, x1, y1 = world.bounds
    d_wall = (np.minimum.reduce([pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1]])
              if world.walled else np.full(len(pts), np.inf))
    undecided = (np.abs(d_obst - infl) < UNDECIDED) | (np.abs(d_wall - infl) < UNDECIDED)

    checked = valid = near = 0
    with build_world(world) as sim:
        for (x, y), yaw, skip in zip(pts, yaws, undecided):
            if skip:
                continue
            checked += 1
            ok = checker.is_valid(float(x), float(y), float(yaw))
            dist, idx = sim.footprint_distance(float(x), float(y), infl, query=query, walls=True)
            assert ok == (dist > 0.0), (name, x, y, ok, dist, idx)
            if not ok:
                continue
            valid += 1
            c = checker.clearance(float(x), float(y), float(yaw))
            if idx is None:  # nothing within pybullet's query distance
                assert c >= query - 2e-3, (name, x, y, c)
            else:
                near += 1
                assert dist == pytest.approx(c, abs=2e-3), (name, x, y, c, dist, idx)
    assert checked > 2500
    assert 200 < valid < checked - 200  # both answers occur often
    assert near > 200  # and clearances were compared near obstacles
