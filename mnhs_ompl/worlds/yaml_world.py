"""Loader for the project's YAML world format (documented in ``worlds/README.md``).

Every problem is reported as a ``WorldError`` naming the file, the field (a dotted path such as
``obstacles[3].size``) and the offending value.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import shapely
import yaml
from shapely import affinity

from mnhs_ompl._yamlio import read_yaml
from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World

TOP_FIELDS = {"name", "description", "workspace", "robot", "start", "goal", "obstacles", "format"}
WORKSPACE_FIELDS = {"width", "height", "resolution", "origin"}
ROBOT_FIELDS = {"radius", "clearance", "length", "width", "height"}
OBSTACLE_FIELDS = {
    "box": {"type", "center", "size", "angle", "height"},
    "circle": {"type", "center", "radius", "height"},
    "polygon": {"type", "points", "height"},
}
DEFAULT_OBSTACLE_HEIGHT = 1.0


class _Reader:
    """Typed field access that turns every mistake into a WorldError with file and field."""

    def __init__(self, file: str):
        self.file = file

    def err(self, field: str | None, value: Any, problem: str) -> WorldError:
        return WorldError(self.file, field, value, problem)

    def mapping(self, obj: Any, field: str | None, allowed: set[str]) -> dict:
        if not isinstance(obj, dict):
            raise self.err(field, obj, "expected a mapping")
        for k in obj:
            if k not in allowed:
                fname = f"{field}.{k}" if field else str(k)
                raise self.err(fname, obj[k], f"unknown field (allowed: {', '.join(sorted(allowed))})")
        return obj

    def number(self, obj: dict, key: str, field: str, *, default: Any = ..., positive: bool = False,
               nonneg: bool = False) -> float:
        if key not in obj:
            if default is ...:
                raise self.err(field, None, "missing required field")
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.err(field, v, "expected a number")
        v = float(v)
        if not math.isfinite(v):
            raise self.err(field, v, "expected a finite number")
        if positive and v <= 0:
            raise self.err(field, v, "must be positive")
        if nonneg and v < 0:
            raise self.err(field, v, "must not be negative")
        return v

    def vector(self, obj: dict, key: str, field: str, n: int | tuple[int, ...], *, default: Any = ...) -> list[float]:
        if key not in obj:
            if default is ...:
                raise self.err(field, None, "missing required field")
            return default
        v = obj[key]
        sizes = (n,) if isinstance(n, int) else n
        if not isinstance(v, (list, tuple)) or len(v) not in sizes:
            raise self.err(field, v, f"expected a list of {' or '.join(map(str, sizes))} numbers")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(float(x)):
                raise self.err(f"{field}[{i}]", x, "expected a finite number")
            out.append(float(x))
        return out


def _pose(rd: _Reader, obj: dict, key: str) -> Pose:
    if key not in obj:
        raise rd.err(key, None, "missing required field")
    v = obj[key]
    if isinstance(v, dict):
        rd.mapping(v, key, {"x", "y", "yaw"})
        return Pose(rd.number(v, "x", f"{key}.x"), rd.number(v, "y", f"{key}.y"),
                    rd.number(v, "yaw", f"{key}.yaw", default=0.0))
    xs = rd.vector(obj, key, key, (2, 3))
    return Pose(xs[0], xs[1], xs[2] if len(xs) == 3 else 0.0)


def _robot(rd: _Reader, data: dict) -> Robot:
    rob = rd.mapping(data.get("robot", {}), "robot", ROBOT_FIELDS)
    robot = Robot(
        radius=rd.number(rob, "radius", "robot.radius", default=0.25, nonneg=True),
        clearance=rd.number(rob, "clearance", "robot.clearance", default=0.0, nonneg=True),
        length=rd.number(rob, "length", "robot.length", default=None, positive=True),
        width=rd.number(rob, "width", "robot.width", default=None, positive=True),
        height=rd.number(rob, "height", "robot.height", default=0.15, positive=True),
    )
    if (robot.length is None) != (robot.width is None):
        raise rd.err("robot", rob, "a rectangular robot needs both length and width")
    return robot


def parse_robot(data: dict, file: str | Path = "<world>") -> Robot:
    """The ``robot`` entry of a world mapping (defaults when absent), as in the YAML world format."""
    return _robot(_Reader(str(file)), data)


def parse_pose(data: dict, key: str, file: str | Path = "<world>") -> Pose:
    """A required pose entry (``[x, y]``, ``[x, y, yaw]`` or ``{x, y, yaw}``) of a world mapping."""
    return _pose(_Reader(str(file)), data, key)


def _obstacle(rd: _Reader, obj: Any, i: int) -> Obstacle:
    field = f"obstacles[{i}]"
    if not isinstance(obj, dict):
        raise rd.err(field, obj, "expected a mapping")
    kind = obj.get("type")
    if kind not in OBSTACLE_FIELDS:
        raise rd.err(f"{field}.type", kind, "expected one of box, circle, polygon")
    rd.mapping(obj, field, OBSTACLE_FIELDS[kind])
    height = rd.number(obj, "height", f"{field}.height", default=DEFAULT_OBSTACLE_HEIGHT, positive=True)
    if kind == "box":
        c = rd.vector(obj, "center", f"{field}.center", 2)
        s = rd.vector(obj, "size", f"{field}.size", 2)
        for j, v in enumerate(s):
            if v <= 0:
                raise rd.err(f"{field}.size[{j}]", v, "must be positive")
        ang = rd.number(obj, "angle", f"{field}.angle", default=0.0)
        g = shapely.box(c[0] - s[0] / 2, c[1] - s[1] / 2, c[0] + s[0] / 2, c[1] + s[1] / 2)
        if ang:
            g = affinity.rotate(g, ang, origin=(c[0], c[1]), use_radians=True)
        return Obstacle("box", g, height, center=(c[0], c[1]), size=(s[0], s[1]), angle=ang)
    if kind == "circle":
        c = rd.vector(obj, "center", f"{field}.center", 2)
        r = rd.number(obj, "radius", f"{field}.radius", positive=True)
        g = shapely.Point(c).buffer(r, quad_segs=32)
        return Obstacle("circle", g, height, center=(c[0], c[1]), radius=r)
    pts_raw = obj.get("points")
    if not isinstance(pts_raw, (list, tuple)) or len(pts_raw) < 3:
        raise rd.err(f"{field}.points", pts_raw, "expected a list of at least 3 [x, y] points")
    pts = []
    for j, p in enumerate(pts_raw):
        if (not isinstance(p, (list, tuple)) or len(p) != 2
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in p)):
            raise rd.err(f"{field}.points[{j}]", p, "expected [x, y]")
        pts.append((float(p[0]), float(p[1])))
    g = shapely.Polygon(pts)
    if not g.is_valid or g.area <= 0:
        raise rd.err(f"{field}.points", pts_raw, "not a simple polygon with positive area")
    return Obstacle("polygon", shapely.orient_polygons(g), height, points=tuple(pts))


def parse_world(data: Any, file: str | Path = "<world>", name: str | None = None) -> World:
    """Build a World from the parsed YAML mapping ``data``."""
    rd = _Reader(str(file))
    rd.mapping(data, None, TOP_FIELDS)
    ws = rd.mapping(data.get("workspace"), "workspace", WORKSPACE_FIELDS) if "workspace" in data else None
    if ws is None:
        raise rd.err("workspace", None, "missing required field")
    width = rd.number(ws, "width", "workspace.width", positive=True)
    height = rd.number(ws, "height", "workspace.height", positive=True)
    res = rd.number(ws, "resolution", "workspace.resolution", positive=True)
    origin = rd.vector(ws, "origin", "workspace.origin", 2, default=[0.0, 0.0])
    for key, extent in (("width", width), ("height", height)):
        n = extent / res
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise rd.err(f"workspace.{key}", extent, f"is not a whole number of cells of {res} m")
        if round(n) > 20000:
            raise rd.err(f"workspace.{key}", extent, "more than 20000 cells per side is not supported")
    robot = _robot(rd, data)
    start = _pose(rd, data, "start")
    goal = _pose(rd, data, "goal")
    x0, y0 = origin
    for key, p in (("start", start), ("goal", goal)):
        if not (x0 <= p.x <= x0 + width and y0 <= p.y <= y0 + height):
            raise rd.err(key, [p.x, p.y], f"outside the workspace [{x0}, {x0 + width}] x [{y0}, {y0 + height}]")
    obs_raw = data.get("obstacles", [])
    if obs_raw is None:
        obs_raw = []
    if not isinstance(obs_raw, list):
        raise rd.err("obstacles", obs_raw, "expected a list")
    obstacles = tuple(_obstacle(rd, o, i) for i, o in enumerate(obs_raw))
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise rd.err("description", desc, "expected a string")
    wname = data.get("name", name if name is not None else Path(str(file)).stem)
    if not isinstance(wname, str):
        raise rd.err("name", wname, "expected a string")
    return World(name=wname, width=width, height=height, resolution=res, start=start, goal=goal,
                 robot=robot, obstacles=obstacles, origin=(x0, y0), source=str(file), description=desc)


def load_yaml_world(path: str | Path) -> World:
    """Load a YAML world file. A ROS map_server YAML (with an ``image`` key) is delegated to its loader."""
    path = Path(path)
    _, data = read_yaml(path, WorldError)
    if isinstance(data, dict) and "image" in data:
        from mnhs_ompl.worlds.ros_map import load_ros_map

        return load_ros_map(path, data)
    return parse_world(data, path)


def world_to_yaml(world: World) -> str:
    """Serialise a vector World back to the YAML format (round-trip of ``parse_world``)."""
    obs = []
    for o in world.obstacles:
        if o.kind == "box":
            assert o.center and o.size
            d: dict[str, Any] = {"type": "box", "center": list(o.center), "size": list(o.size)}
            if o.angle:
                d["angle"] = o.angle
        elif o.kind == "circle":
            assert o.center and o.radius
            d = {"type": "circle", "center": list(o.center), "radius": o.radius}
        elif o.kind == "polygon":
            assert o.points
            d = {"type": "polygon", "points": [list(p) for p in o.points]}
        else:
            raise WorldError(world.source, "obstacles", o.kind, "grid obstacles cannot be written as YAML")
        d["height"] = o.height
        obs.append(d)
    rob: dict[str, Any] = {"radius": world.robot.radius, "clearance": world.robot.clearance,
                           "height": world.robot.height}
    if world.robot.is_rectangle:
        rob["length"] = world.robot.length
        rob["width"] = world.robot.width
    data = {
        "name": world.name,
        "description": world.description,
        "workspace": {"width": world.width, "height": world.height, "resolution": world.resolution,
                      "origin": list(world.origin)},
        "robot": rob,
        "start": [world.start.x, world.start.y, world.start.yaw],
        "goal": [world.goal.x, world.goal.y, world.goal.yaw],
        "obstacles": obs,
    }
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
