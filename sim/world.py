"""The pybullet scene of a ``World`` (issue 5, "World and robot").

Every obstacle becomes one static multi-body of its true shape, extruded to its height:

- ``box`` -> ``GEOM_BOX`` rotated by ``angle`` about z;
- ``circle`` -> ``GEOM_CYLINDER`` (the exact circle, not shapely's 128-gon);
- convex ``polygon`` -> ``GEOM_MESH`` given only vertices, which pybullet turns into a convex hull;
- non-convex ``polygon`` -> constrained Delaunay triangles (shapely 2.2) merged greedily into larger
  convex pieces (Hertel-Mehlhorn), each a convex hull, held by one multi-body as links on fixed joints;
- ``cells`` (merged occupancy boxes of grid worlds) -> ``GEOM_BOX`` from the geometry's bounds.

pybullet grows a convex hull by a collision margin of 1 mm (measured: a probe 0.25 m from a hull face
reports 0.249 m); hull pieces are shrunk by that margin (mitred offset) so faces sit where the world says.
Boxes and cylinders keep their margin inside their dimensions and need no correction.

A ``walled`` world (the planner treats the workspace border as a wall) gets four wall boxes just outside
its bounds; they map to obstacle index ``WALL`` (-1). The ground is a ``GEOM_PLANE`` at z = 0.

Single-shape obstacles are created with ``useMaximalCoordinates`` (plain static rigid bodies): stepping
the 600-obstacle scatter world took half the CPU time that way (0.10-0.16 against 0.27-0.31 ms per
step, measured). pybullet's ``getCollisionShapeData`` does not answer for such bodies; ``shapes_of``
records what each body is made of.

Only ``sim`` imports pybullet (binding rule of the project).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from sim._pb import p
import shapely
from shapely.geometry import Polygon

from mnhs_ompl.errors import MnhsError

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import Obstacle, World

#: Obstacle index reported for the workspace walls of a walled world.
WALL = -1
#: pybullet's collision margin around a convex hull mesh (measured, see module docstring).
HULL_MARGIN = 0.001
#: Height of the walls around a walled workspace and their thickness (metres).
WALL_HEIGHT = 0.5
WALL_THICKNESS = 0.2
#: Physics step of every simulation in this package: 240 Hz, pybullet's default.
TIME_STEP = 1.0 / 240.0

_OBSTACLE_RGBA = (0.35, 0.35, 0.4, 1.0)
_WALL_RGBA = (0.6, 0.55, 0.5, 1.0)


@dataclass(eq=False)
class SimWorld:
    """A connected pybullet client holding the scene of one ``World``.

    ``obstacle_of[body]`` is the index into ``world.obstacles`` of a body (``WALL`` for walls);
    ``bodies_of[i]`` lists the bodies of obstacle ``i`` (always one here). Use as a context manager or
    call ``close()`` to disconnect.
    """

    world: World
    client: int
    ground: int
    obstacle_of: dict[int, int] = field(default_factory=dict)
    bodies_of: dict[int, list[int]] = field(default_factory=dict)
    #: what each body is made of: "box", "cylinder", or "hull" repeated per convex piece
    shapes_of: dict[int, tuple[str, ...]] = field(default_factory=dict)
    gui: bool = False
    _probes: dict[tuple[float, float], int] = field(default_factory=dict, repr=False)

    def close(self) -> None:
        if self.client >= 0 and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = -1

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- queries ------------------------------------------------------------------------------------
    def bodies_near(self, aabb_min, aabb_max) -> list[int]:
        """Obstacle bodies whose bounding boxes overlap the given box (pybullet broadphase)."""
        hits = p.getOverlappingObjects(aabb_min, aabb_max, physicsClientId=self.client) or ()
        seen: list[int] = []
        for body, _link in hits:
            if body in self.obstacle_of and body not in seen:
                seen.append(body)
        return seen

    def _probe_shape(self, radius: float, height: float) -> int:
        key = (round(radius, 9), round(height, 9))
        if key not in self._probes:
            self._probes[key] = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height,
                                                       physicsClientId=self.client)
        return self._probes[key]

    def footprint_distance(self, x: float, y: float, radius: float, *, query: float = 0.5,
                           height: float = 0.1, z: float = 0.1,
                           walls: bool = True) -> tuple[float, int | None]:
        """Signed distance from a vertical cylinder probe at (x, y) to the nearest obstacle body.

        Negative values are penetration depths. Returns ``(query, None)`` when nothing is within ``query``.
        ``walls=False`` leaves out the walls of a walled world.
        """
        shape = self._probe_shape(radius, height)
        r = radius + query
        best, best_i = query, None
        for body in self.bodies_near([x - r, y - r, z - height], [x + r, y + r, z + height]):
            if not walls and self.obstacle_of[body] == WALL:
                continue
            pts = p.getClosestPoints(bodyA=-1, bodyB=body, distance=query, collisionShapeA=shape,
                                     collisionShapePositionA=[x, y, z], physicsClientId=self.client)
            for q in pts or ():
                if q[8] < best:
                    best, best_i = float(q[8]), self.obstacle_of[body]
        return best, best_i


# --- geometry helpers ---------------------------------------------------------------------------------
def _quat_z(angle: float) -> list[float]:
    return [0.0, 0.0, math.sin(angle / 2.0), math.cos(angle / 2.0)]


def convex_pieces(poly: Polygon) -> list[Polygon]:
    """Split a simple polygon into convex pieces: constrained Delaunay triangles merged greedily.

    Two pieces sharing an edge are merged while their union stays convex (Hertel-Mehlhorn); the result
    has at most a few times the minimum number of convex pieces, far fewer than the triangles.
    """
    if _is_convex(poly):
        return [poly]
    tris = [t for t in shapely.constrained_delaunay_triangles(poly).geoms if t.area > 0]
    pieces: list[Polygon] = list(tris)
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                a, b = pieces[i], pieces[j]
                if a.intersection(b).length <= 1e-12:
                    continue  # share at most a point
                u = shapely.union(a, b)
                if isinstance(u, Polygon) and _is_convex(u):
                    pieces[i] = shapely.normalize(shapely.simplify(u, 0.0))
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces


def _is_convex(g: Polygon) -> bool:
    return abs(g.convex_hull.area - g.area) <= 1e-9 * max(g.area, 1e-12)


def _prism(poly: Polygon, height: float) -> tuple[np.ndarray, list[int], np.ndarray]:
    """Vertices (relative to the piece centre at half height), triangle indices and the centre."""
    ring = np.asarray(shapely.orient_polygons(poly).exterior.coords)[:-1]
    c = ring.mean(axis=0)
    n = len(ring)
    rel = ring - c
    h2 = height / 2.0
    verts = np.concatenate([np.c_[rel, np.full(n, -h2)], np.c_[rel, np.full(n, h2)]])
    idx: list[int] = []
    for k in range(1, n - 1):  # fans: the ring is convex and counter-clockwise
        idx += [0, k + 1, k]  # bottom, facing down
        idx += [n, n + k, n + k + 1]  # top, facing up
    for k in range(n):
        a, b = k, (k + 1) % n
        idx += [a, b, n + b, a, n + b, n + a]
    return verts, idx, np.array([c[0], c[1], h2])


# --- building -----------------------------------------------------------------------------------------
def connect(gui: bool = False) -> tuple[int, bool]:
    """A new pybullet client: GUI when asked for and a display exists, DIRECT (headless) otherwise."""
    use_gui = bool(gui and os.environ.get("DISPLAY"))
    cid = p.connect(p.GUI if use_gui else p.DIRECT)
    if cid < 0:
        raise MnhsError("could not start a pybullet physics client")
    if use_gui:
        p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=cid)
    return cid, use_gui


def build_world(world: World, *, gui: bool = False, visual: bool = False) -> SimWorld:
    """Build the scene of ``world`` in a new pybullet client (DIRECT unless ``gui`` and a display).

    ``visual`` also creates visual shapes (needed for pictures from pybullet's TinyRenderer); the
    collision scene is the same either way.
    """
    cid, use_gui = connect(gui)
    visual = visual or use_gui
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setTimeStep(TIME_STEP, physicsClientId=cid)
    if use_gui:
        p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, physicsClientId=cid)
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    pvis = -1
    if visual:
        pvis = p.createVisualShape(p.GEOM_BOX, halfExtents=[world.width / 2 + 1, world.height / 2 + 1, 0.001],
                                   rgbaColor=[0.92, 0.92, 0.88, 1], physicsClientId=cid)
    x0, y0, x1, y1 = world.bounds
    ground = p.createMultiBody(0, plane, pvis, basePosition=[(x0 + x1) / 2, (y0 + y1) / 2, 0.0],
                               physicsClientId=cid)
    p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=cid)
    sw = SimWorld(world, cid, ground, gui=use_gui)
    for i, o in enumerate(world.obstacles):
        body, shapes = _add_obstacle(cid, o, i, visual)
        sw.obstacle_of[body] = i
        sw.bodies_of[i] = [body]
        sw.shapes_of[body] = shapes
    if world.walled:
        t = WALL_THICKNESS
        w, h = world.width, world.height
        for cx, cy, sx, sy in ((x0 - t / 2, (y0 + y1) / 2, t, h + 2 * t),
                               (x1 + t / 2, (y0 + y1) / 2, t, h + 2 * t),
                               ((x0 + x1) / 2, y0 - t / 2, w, t), ((x0 + x1) / 2, y1 + t / 2, w, t)):
            body = _box(cid, cx, cy, sx, sy, 0.0, WALL_HEIGHT, visual, _WALL_RGBA)
            sw.obstacle_of[body] = WALL
            sw.shapes_of[body] = ("box",)
            sw.bodies_of.setdefault(WALL, []).append(body)
    if use_gui:
        p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, physicsClientId=cid)
    return sw


def _box(cid: int, cx: float, cy: float, sx: float, sy: float, angle: float, height: float, visual: bool,
         rgba=_OBSTACLE_RGBA) -> int:
    half = [sx / 2.0, sy / 2.0, height / 2.0]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    vis = (p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=cid)
           if visual else -1)
    return p.createMultiBody(0, col, vis, basePosition=[cx, cy, height / 2.0], baseOrientation=_quat_z(angle),
                             useMaximalCoordinates=True,
                             physicsClientId=cid)


def _add_obstacle(cid: int, o: Obstacle, index: int, visual: bool) -> tuple[int, tuple[str, ...]]:
    h = float(o.height)
    if o.kind == "box":
        assert o.center is not None and o.size is not None
        return _box(cid, o.center[0], o.center[1], o.size[0], o.size[1], o.angle, h, visual), ("box",)
    if o.kind == "cells":
        bx0, by0, bx1, by1 = o.geometry.bounds
        return _box(cid, (bx0 + bx1) / 2, (by0 + by1) / 2, bx1 - bx0, by1 - by0, 0.0, h, visual), ("box",)
    if o.kind == "circle":
        assert o.center is not None and o.radius is not None
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=o.radius, height=h, physicsClientId=cid)
        vis = (p.createVisualShape(p.GEOM_CYLINDER, radius=o.radius, length=h, rgbaColor=_OBSTACLE_RGBA,
                                   physicsClientId=cid) if visual else -1)
        body = p.createMultiBody(0, col, vis, basePosition=[o.center[0], o.center[1], h / 2],
                                 useMaximalCoordinates=True, physicsClientId=cid)
        return body, ("cylinder",)
    if o.kind == "polygon":
        return _polygon(cid, o, index, visual)
    raise MnhsError(f"obstacle {index}: unknown kind {o.kind!r} (expected box, circle, polygon, cells)")


def _polygon(cid: int, o: Obstacle, index: int, visual: bool) -> tuple[int, tuple[str, ...]]:
    geoms = getattr(o.geometry, "geoms", [o.geometry])
    pieces = [piece for g in geoms for piece in convex_pieces(g)]
    shapes: list[tuple[int, int, np.ndarray]] = []
    for piece in pieces:
        shrunk = shapely.buffer(piece, -HULL_MARGIN, join_style="mitre")
        if not isinstance(shrunk, Polygon) or shrunk.is_empty:
            shrunk = piece  # a sliver thinner than the margin: keep it as it is
        verts, idx, centre = _prism(shrunk, float(o.height))
        col = p.createCollisionShape(p.GEOM_MESH, vertices=verts.tolist(), physicsClientId=cid)
        if col < 0:
            raise MnhsError(f"obstacle {index}: pybullet rejected a convex piece of the polygon")
        vis = -1
        if visual:
            vverts, vidx, _ = _prism(piece, float(o.height))
            vis = p.createVisualShape(p.GEOM_MESH, vertices=vverts.tolist(), indices=vidx,
                                      rgbaColor=_OBSTACLE_RGBA, physicsClientId=cid)
        shapes.append((col, vis, centre))
    base_col, base_vis, base_c = shapes[0]
    rest = shapes[1:]
    n = len(rest)
    body = p.createMultiBody(
        0, base_col, base_vis, basePosition=base_c.tolist(),
        linkMasses=[0.0] * n, linkCollisionShapeIndices=[s[0] for s in rest],
        linkVisualShapeIndices=[s[1] for s in rest],
        linkPositions=[(s[2] - base_c).tolist() for s in rest], linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[0] * n, linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n,
        physicsClientId=cid)
    return body, ("hull",) * len(shapes)
