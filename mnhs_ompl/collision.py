"""Collision checking of a ``World`` with python-fcl and shapely (issue 4, "The validity checker").

No OMPL here: ``ompl_bridge.validity`` adapts ``FclChecker`` to an OMPL state validity checker, and
``sim`` and the benchmarks use it directly.

One ``fcl.DynamicAABBTreeCollisionManager`` holds every obstacle of the world, kept by name (as trimesh's
collision manager does): boxes (rotated), circles as cylinders, convex polygons as convex prisms
(``fcl.Convex``), non-convex polygons decomposed into triangles (shapely's constrained Delaunay
triangulation) each of which is a convex prism, and the axis-aligned boxes of grid worlds ("cells").
Every obstacle is a prism standing on z = 0 and the robot is a prism standing on z = 0 too, so the z
ranges always overlap and the 3-D test is exactly the planar one.

The robot footprint is the planning footprint: a disc robot is ``fcl.Cylinder(radius + clearance)``, a
rectangular one ``fcl.Box(length + 2 c, width + 2 c)`` posed with the state's yaw. The C-space grid
(``World.cspace``) inflates obstacles by ``robot.inflation`` = bounding radius + clearance, so for a disc
robot the fcl check and the grid describe the same free space: a grid cell is free only when every point
of it has clearance >= inflation (the grid is conservative by at most one cell). For a rectangle the
grid is conservative by the difference between the bounding disc and the box, and the box with its
corners grown by ``c`` contains the rounded rectangle (rectangle (+) disc of radius c).

The workspace border: when ``world.walled`` a state is invalid as soon as the footprint leaves the
workspace rectangle (the grid blocks the same band with ``border_band``); a state whose centre lies
outside the workspace is always invalid (no grid cell describes it).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import fcl
import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import Obstacle, World

#: Distances below this are treated as touching (fcl's GJK works to about 1e-6 m).
_EPS = 1e-9


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ccw_ring(poly: shapely.Polygon) -> np.ndarray:
    pts = np.asarray(poly.exterior.coords, dtype=float)[:-1, :2]
    x, y = pts[:, 0], pts[:, 1]
    if 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) < 0.0:
        pts = pts[::-1]
    return pts


def convex_prism(points: np.ndarray, height: float) -> fcl.Convex:
    """A solid convex prism over a convex polygon (counter-clockwise ``points``, k x 2), z in [0, height].

    A solid is needed: a surface mesh (``BVHModel``) would report no contact for a robot entirely inside
    a large obstacle.
    """
    k = len(points)
    verts = np.vstack([np.c_[points, np.zeros(k)], np.c_[points, np.full(k, float(height))]])
    faces: list[int] = [k, *range(k - 1, -1, -1), k, *range(k, 2 * k)]  # bottom (normal -z), top (+z)
    for i in range(k):
        j = (i + 1) % k
        faces += [4, i, j, k + j, k + i]
    return fcl.Convex(verts, k + 2, np.asarray(faces, dtype=np.int32))


def triangulate(geom: BaseGeometry) -> list[shapely.Polygon]:
    """Triangles whose union is ``geom`` (a polygon, possibly non-convex or with holes, or a multipolygon)."""
    out: list[shapely.Polygon] = []
    parts = getattr(geom, "geoms", [geom])
    for part in parts:
        if part.is_empty or part.area <= 0.0:
            continue
        tris = shapely.constrained_delaunay_triangles(part)  # shapely >= 2.1 (a dependency pin)
        out.extend(t for t in tris.geoms if t.area > 0.0)
    return out


def obstacle_parts(ob: Obstacle) -> list[tuple[fcl.CollisionGeometry, fcl.Transform]]:
    """fcl geometry and pose of one obstacle: one part, or one per triangle of a non-convex polygon."""
    h = float(ob.height)
    if ob.kind == "circle" and ob.center is not None and ob.radius is not None:
        return [(fcl.Cylinder(float(ob.radius), h), fcl.Transform(np.array([*ob.center, 0.5 * h])))]
    if ob.kind == "box" and ob.center is not None and ob.size is not None:
        return [(fcl.Box(float(ob.size[0]), float(ob.size[1]), h),
                 fcl.Transform(_rot_z(float(ob.angle)), np.array([*ob.center, 0.5 * h])))]
    g = ob.geometry
    if ob.kind == "cells":
        x0, y0, x1, y1 = g.bounds
        if abs((x1 - x0) * (y1 - y0) - g.area) <= 1e-9 * max(g.area, 1.0):  # an axis-aligned rectangle
            return [(fcl.Box(x1 - x0, y1 - y0, h),
                     fcl.Transform(np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * h])))]
    if g.geom_type == "Polygon" and not list(g.interiors) and ob.is_convex:
        return [(convex_prism(_ccw_ring(g), h), fcl.Transform())]
    return [(convex_prism(_ccw_ring(t), h), fcl.Transform()) for t in triangulate(g)]


class FclChecker:
    """State, motion and clearance queries of a ``World`` with python-fcl.

    ``is_valid(x, y, yaw)``, ``clearance(x, y, yaw)``, ``segment_valid(p, q)``, ``path_valid(points)``;
    ``ompl_bridge.validity.state_validity_checker(checker)`` makes it an OMPL state validity checker.
    """

    def __init__(self, world: World):
        self.world = world
        robot = world.robot
        c = float(robot.clearance)
        self._z = 0.5 * float(robot.height)
        if robot.is_rectangle:
            assert robot.length is not None and robot.width is not None
            self.half_extents: tuple[float, float] | None = (0.5 * robot.length + c, 0.5 * robot.width + c)
            footprint: fcl.CollisionGeometry = fcl.Box(2 * self.half_extents[0], 2 * self.half_extents[1],
                                                       float(robot.height))
            self.footprint_radius = math.hypot(*self.half_extents)
        else:
            self.half_extents = None
            footprint = fcl.Cylinder(float(robot.radius) + c, float(robot.height))
            self.footprint_radius = float(robot.radius) + c
        self.yaw_matters = robot.is_rectangle
        self._robot = fcl.CollisionObject(footprint, fcl.Transform(np.array([0.0, 0.0, self._z])))
        self._tr = np.array([0.0, 0.0, self._z])
        self._request = fcl.CollisionRequest()
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        #: fcl collision objects by name (``"3:polygon"``, ``"3:polygon/2"`` for the third triangle, ...)
        self.objects: dict[str, fcl.CollisionObject] = {}
        for i, ob in enumerate(world.obstacles):
            parts = obstacle_parts(ob)
            for j, (geom, tf) in enumerate(parts):
                name = f"{i}:{ob.kind}" if len(parts) == 1 else f"{i}:{ob.kind}/{j}"
                self.objects[name] = fcl.CollisionObject(geom, tf)
        if self.objects:
            self.manager.registerObjects(list(self.objects.values()))
        self.manager.setup()
        self.checks = 0
        step_t, step_r = motion_steps(world.resolution, self.footprint_radius, self.yaw_matters)
        #: longest translation (m) and rotation (rad) between two checked states of a motion
        self.step_translation = step_t
        self.step_rotation = step_r

    # -- single states ------------------------------------------------------------------------------
    def _pose(self, x: float, y: float, yaw: float) -> None:
        self._tr[0] = x
        self._tr[1] = y
        if self.yaw_matters:
            self._robot.setTransform(fcl.Transform(_rot_z(yaw), self._tr))
        else:
            self._robot.setTranslation(self._tr)

    def _half_extents_at(self, yaw: float) -> tuple[float, float]:
        if self.half_extents is None:
            return (self.footprint_radius, self.footprint_radius)
        a, b = self.half_extents
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        return (c * a + s * b, s * a + c * b)

    def border_distance(self, x: float, y: float, yaw: float = 0.0) -> float:
        """Distance from the footprint to the workspace border (negative when it sticks out; inf unwalled)."""
        x0, y0, x1, y1 = self.world.bounds
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            return -math.inf
        if not self.world.walled:
            return math.inf
        ex, ey = self._half_extents_at(yaw)
        return min(x - x0 - ex, x1 - x - ex, y - y0 - ey, y1 - y - ey)

    def is_valid(self, x: float, y: float, yaw: float = 0.0) -> bool:
        """True when the footprint at (x, y, yaw) touches no obstacle and stays inside a walled workspace."""
        self.checks += 1
        if self.border_distance(x, y, yaw) < 0.0:
            return False
        if not self.objects:
            return True
        self._pose(x, y, yaw)
        data = fcl.CollisionData(self._request)
        self.manager.collide(self._robot, data, fcl.defaultCollisionCallback)
        return not data.result.is_collision

    def clearance(self, x: float, y: float, yaw: float = 0.0) -> float:
        """Distance from the footprint to the nearest obstacle or wall (fcl distance); 0.0 when invalid."""
        b = self.border_distance(x, y, yaw)
        if b < 0.0:
            return 0.0
        if not self.objects:
            return b
        self._pose(x, y, yaw)
        data = fcl.DistanceData()
        self.manager.distance(self._robot, data, fcl.defaultDistanceCallback)
        d = float(data.result.min_distance)
        return max(min(d, b), 0.0)

    # -- motions ------------------------------------------------------------------------------------
    def segment_valid(self, p: Sequence[float], q: Sequence[float]) -> bool:
        """True when the straight motion from ``p`` to ``q`` is collision-free.

        ``p`` and ``q`` are (x, y) or (x, y, yaw). Without yaw the robot drives straight with its heading
        along the segment; with yaw, the yaw is interpolated the short way round, as OMPL's SE2 does.

        Resolution: consecutive checked states are at most ``step_translation`` = resolution / 2 apart
        (resolution / 4 plus a matching rotation step for a rectangular robot, so that no point of the
        footprint moves more than resolution / 2). Every point of the segment is then within
        resolution / 4 of a checked state, so if every checked state is valid the footprint anywhere on
        the segment penetrates an obstacle by less than resolution / 4 -- a quarter of a unit cell. The
        centre would have to reach at least half a cell deep into a cell's C-space obstacle to cross
        that cell, so no segment can skip over an obstacle cell, however thin the obstacle.
        """
        x0, y0 = float(p[0]), float(p[1])
        x1, y1 = float(q[0]), float(q[1])
        dx, dy = x1 - x0, y1 - y0
        trans = math.hypot(dx, dy)
        if len(p) > 2 and len(q) > 2:
            a0 = float(p[2])
            da = math.remainder(float(q[2]) - a0, 2.0 * math.pi)
        else:
            a0 = math.atan2(dy, dx) if trans > 0.0 else 0.0
            da = 0.0
        n = max(1, math.ceil(trans / self.step_translation - 1e-12),
                math.ceil(abs(da) / self.step_rotation - 1e-12) if self.yaw_matters else 1)
        for i in range(n + 1):
            t = i / n
            if not self.is_valid(x0 + t * dx, y0 + t * dy, a0 + t * da):
                return False
        return True

    def path_valid(self, points: Iterable[Sequence[float]]) -> bool:
        """Every segment of a polyline of (x, y) or (x, y, yaw) points passes ``segment_valid``."""
        pts = list(points)
        if len(pts) == 1:
            return self.is_valid(*pts[0][:3])
        return all(self.segment_valid(a, b) for a, b in zip(pts, pts[1:]))


def motion_steps(resolution: float, footprint_radius: float, yaw_matters: bool) -> tuple[float, float]:
    """Longest translation and rotation between checked states (see ``FclChecker.segment_valid``).

    A disc robot's validity does not depend on yaw: translation step resolution / 2 and a coarse
    rotation step (pi / 16). A rectangle splits the resolution / 2 budget between translation
    (resolution / 4) and the rotation of its farthest corner (footprint_radius * step = resolution / 4).
    """
    if not yaw_matters:
        return 0.5 * resolution, math.pi / 16.0
    return 0.25 * resolution, 0.25 * resolution / max(footprint_radius, 1e-9)
