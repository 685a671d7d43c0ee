"""The pybullet scene agrees with the World's geometry (issue 5: "the world built in pybullet agrees")."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World
from sim._pb import p
from sim.world import WALL, build_world, convex_pieces

def _cells_world() -> World:
    """A grid-sourced world: blocked cells merged into boxes (kind "cells"), as image loaders produce."""
    res, n = 0.05, 100
    grid = np.zeros((n, n), dtype=bool)
    rects = [(10, 20, 40, 30), (60, 10, 70, 80), (20, 60, 45, 90)]  # ix0, iy0, ix1, iy1 (exclusive)
    obstacles = []
    for ix0, iy0, ix1, iy1 in rects:
        grid[iy0:iy1, ix0:ix1] = True
        box = shapely.box(ix0 * res, iy0 * res, ix1 * res, iy1 * res)
        obstacles.append(Obstacle("cells", box, height=1.0))
    return World("cells", n * res, n * res, res, Pose(0.3, 0.3), Pose(4.7, 4.7), Robot(0.25, 0.05),
                 tuple(obstacles), grid_blocked=grid, kind="grid")


def _mixed_world() -> World:
    """One obstacle of every kind: box, rotated box, circle, convex polygon, non-convex polygon, cells."""
    small = load_world("small")
    by_kind = {(o.kind, bool(o.angle)): o for o in small.obstacles}
    tri = shapely.Polygon([(0.3, 4.0), (1.0, 4.0), (0.6, 4.6)])
    obs = (by_kind[("box", False)], by_kind[("box", True)], by_kind[("circle", False)],
           by_kind[("polygon", False)], Obstacle("polygon", tri, 0.7, points=tuple(tri.exterior.coords)[:-1]),
           Obstacle("cells", shapely.box(4.2, 3.0, 4.6, 4.4), height=1.0))
    return World("mixed", 5.0, 5.0, 0.05, Pose(0.3, 0.3), Pose(4.7, 4.7), Robot(0.25, 0.05), obs)


def _yaw_of(quat) -> float:
    return p.getEulerFromQuaternion(quat)[2]


def test_every_obstacle_kind_is_a_body_of_its_shape():
    world = _mixed_world()
    with build_world(world) as sim:
        assert sorted(i for i in sim.obstacle_of.values() if i != WALL) == list(range(len(world.obstacles)))
        assert sum(1 for i in sim.obstacle_of.values() if i == WALL) == 4  # walled arena
        kinds = {}
        for i, o in enumerate(world.obstacles):
            (body,) = sim.bodies_of[i]
            kinds[i] = sim.shapes_of[body]
            assert len(kinds[i]) == 1 + p.getNumJoints(body, physicsClientId=sim.client)
            # every body stands on the ground and is as tall as its obstacle
            lo, hi = p.getAABB(body, -1, physicsClientId=sim.client)
            assert lo[2] == pytest.approx(0.0, abs=0.01) and hi[2] == pytest.approx(o.height, abs=0.01)
            if o.kind == "box":
                _, orn = p.getBasePositionAndOrientation(body, physicsClientId=sim.client)
                assert math.remainder(_yaw_of(orn) - o.angle, math.pi) == pytest.approx(0.0, abs=1e-6)
        assert kinds[0] == ("box",) and kinds[1] == ("box",)
        assert kinds[2] == ("cylinder",)
        assert kinds[3] == ("hull", "hull")  # the L: two convex pieces held by one body
        assert kinds[4] == ("hull",)  # a convex polygon is one hull
        assert kinds[5] == ("box",)  # merged occupancy cells
        # the rotated box and the circle have their true shapes: probe their sides from many directions
        r = 0.1
        box, circ = world.obstacles[1], world.obstacles[2]
        for k in range(16):
            a = 2 * math.pi * k / 16
            cx, cy = circ.center
            d, idx = sim.footprint_distance(cx + 0.6 * math.cos(a), cy + 0.6 * math.sin(a), r, walls=False)
            assert idx == 2 and d == pytest.approx(0.6 - circ.radius - r, abs=2e-5)  # not a polygon
        for (u, v), gap in (((1, 0), box.size[0] / 2), ((0, 1), box.size[1] / 2)):
            c, s_ = math.cos(box.angle), math.sin(box.angle)
            dx, dy = c * u - s_ * v, s_ * u + c * v  # a face normal of the rotated box
            x, y = box.center[0] + dx * (gap + 0.15), box.center[1] + dy * (gap + 0.15)
            d, idx = sim.footprint_distance(x, y, r, walls=False)
            assert idx == 1 and d == pytest.approx(0.05, abs=1e-4)


def test_nonconvex_polygon_is_split_into_few_convex_pieces():
    L = load_world("small").obstacles[3].geometry
    pieces = convex_pieces(L)
    tris = shapely.constrained_delaunay_triangles(L).geoms
    assert 2 <= len(pieces) < len(tris)
    for q in pieces:
        assert q.convex_hull.area == pytest.approx(q.area, rel=1e-9)
    assert shapely.union_all(pieces).symmetric_difference(L).area == pytest.approx(0.0, abs=1e-9)
    assert sum(q.area for q in pieces) == pytest.approx(L.area, rel=1e-9)


@pytest.mark.parametrize("name", ["small", "scalability", "cells", "mixed"])
def test_pybullet_footprint_overlap_agrees_with_shapely(name):
    world = {"cells": _cells_world, "mixed": _mixed_world}.get(name, lambda: load_world(name))()
    r = world.robot.radius
    rng = np.random.default_rng(5)
    union = world.obstacle_union
    # half the samples uniform, half near obstacle boundaries (where disagreement would show)
    n = 600
    pts = rng.uniform([0, 0], [world.width, world.height], size=(n, 2))
    edge = np.array(shapely.get_coordinates(union.boundary.segmentize(0.05)))
    near = edge[rng.integers(0, len(edge), n)] + rng.normal(0, 0.3, (n, 2))
    pts = np.clip(np.concatenate([pts, near]), 0, world.width)
    d_true = shapely.distance(union, shapely.points(pts))
    checked = overlaps = 0
    with build_world(world) as sim:
        for (x, y), d in zip(pts, d_true):
            if abs(d - r) < 0.01:  # too close to call: 128-gon circles, 1 mm hull margins
                continue
            dist, idx = sim.footprint_distance(x, y, r, query=0.2, walls=False)
            hit = dist < 0.0
            assert hit == (d < r), (x, y, d, dist, idx)
            if r < d < r + 0.2:  # and the clearance itself, within 2 mm
                assert dist == pytest.approx(d - r, abs=2e-3), (x, y, d, dist)
            checked += 1
            overlaps += hit
    assert checked > 1000 and 100 < overlaps < checked - 100


def test_walls_enclose_a_walled_world_only():
    w = load_world("small")
    with build_world(w) as sim:
        dist, idx = sim.footprint_distance(0.1, 2.5, w.robot.radius, query=0.5)
        assert idx == WALL and dist == pytest.approx(0.1 - w.robot.radius, abs=1e-3)
    import dataclasses

    with build_world(dataclasses.replace(w, walled=False)) as sim:
        assert WALL not in sim.bodies_of
        dist, idx = sim.footprint_distance(0.1, 2.5, w.robot.radius, query=0.5)
        assert idx is None
