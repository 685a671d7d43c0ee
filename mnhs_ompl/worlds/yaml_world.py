"""Loader for the project's YAML world format (documented in ``worlds/README.md``).

Every problem is reported as a ``WorldError`` naming the file, the field (a dotted path such as
``obstacles[3].size``) and the offending value.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import shapely
import yaml
from shapely import affinity

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.fields import (MAX_CELLS_PER_SIDE, MAX_OBSTACLES, MAX_POLYGON_POINTS, check_grid_size,
                                     check_inside, parse_pose, parse_resolution, parse_robot, world_reader)
from mnhs_ompl.worlds.model import Obstacle, World
from mnhs_ompl.worlds.obstacle import DEFAULT_OBSTACLE_HEIGHT
from mnhs_ompl.yamlio import FieldReader

TOP_FIELDS = {"name", "description", "workspace", "robot", "start", "goal", "obstacles", "format"}
WORKSPACE_FIELDS = {"width", "height", "resolution", "origin"}
OBSTACLE_FIELDS = {
    "box": {"type", "center", "size", "angle", "height"},
    "circle": {"type", "center", "radius", "height"},
    "polygon": {"type", "points", "height"},
}


def _obstacle(rd: FieldReader, obj: Any, i: int) -> Obstacle:
    field = f"obstacles[{i}]"
    if not isinstance(obj, dict):
        raise rd.err(field, obj, "expected a mapping")
    kind = obj.get("type")
    if not isinstance(kind, str) or kind not in OBSTACLE_FIELDS:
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
        x, y = rd.numbers(p, f"{field}.points[{j}]", 2)
        pts.append((x, y))
    g = shapely.Polygon(pts)
    if not g.is_valid or g.area <= 0:
        raise rd.err(f"{field}.points", pts_raw, "not a simple polygon with positive area")
    return Obstacle("polygon", shapely.orient_polygons(g), height, points=tuple(pts))


def parse_world(data: Any, file: str | Path = "<world>", name: str | None = None) -> World:
    """Build a World from the parsed YAML mapping ``data`` (the format of ``worlds/README.md``)."""
    rd = world_reader(file)
    rd.mapping(data, None, TOP_FIELDS)
    ws = rd.mapping(data.get("workspace"), "workspace", WORKSPACE_FIELDS) if "workspace" in data else None
    if ws is None:
        raise rd.err("workspace", None, "missing required field")
    width = rd.number(ws, "width", "workspace.width", positive=True)
    height = rd.number(ws, "height", "workspace.height", positive=True)
    res = parse_resolution(rd, ws, "resolution", "workspace.resolution")
    origin = rd.vector(ws, "origin", "workspace.origin", 2, default=[0.0, 0.0])
    cells = []
    for key, extent in (("width", width), ("height", height)):
        n = extent / res  # both bounded (fields.MAX_COORD, MIN_RESOLUTION): finite
        if n > MAX_CELLS_PER_SIDE:
            raise rd.err(f"workspace.{key}", extent,
                         f"more than {MAX_CELLS_PER_SIDE} cells of {res:g} m per side is not supported")
        if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
            raise rd.err(f"workspace.{key}", extent, f"is not a whole number of cells of {res:g} m")
        cells.append(round(n))
    check_grid_size(rd.file, "workspace", cells[0], cells[1])
    robot = parse_robot(rd, data)
    start = parse_pose(rd, data, "start")
    goal = parse_pose(rd, data, "goal")
    x0, y0 = origin
    for key, p in (("start", start), ("goal", goal)):
        check_inside(rd, key, p, (x0, y0, x0 + width, y0 + height))
    obs_raw = data.get("obstacles") or []
    if not isinstance(obs_raw, list):
        raise rd.err("obstacles", obs_raw, "expected a list")
    if len(obs_raw) > MAX_OBSTACLES:
        raise rd.err("obstacles", f"{len(obs_raw)} obstacles", f"more than {MAX_OBSTACLES:,} obstacles is not "
                     "supported (a dense map is an occupancy image or a ROS map)")
    npts = sum(len(o["points"]) for o in obs_raw
               if isinstance(o, dict) and isinstance(o.get("points"), (list, tuple)))
    if npts > MAX_POLYGON_POINTS:
        raise rd.err("obstacles", f"{npts} polygon points", f"more than {MAX_POLYGON_POINTS:,} polygon points in "
                     "all is not supported (a dense map is an occupancy image or a ROS map)")
    obstacles = tuple(_obstacle(rd, o, i) for i, o in enumerate(obs_raw))
    desc = rd.text(data, "description", "description", default="")
    wname = rd.text(data, "name", "name", default=name if name is not None else Path(str(file)).stem)
    return World(name=wname, width=width, height=height, resolution=res, start=start, goal=goal,
                 robot=robot, obstacles=obstacles, origin=(x0, y0), source=str(file), description=desc)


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
