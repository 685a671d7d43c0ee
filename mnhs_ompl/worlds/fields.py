"""The fields every world format shares: start/goal poses and the robot (issue 2, ``worlds/README.md``).

YAML worlds, ROS map YAML files and the image loader's arguments read them here, with the same
defaults and the same errors (``WorldError`` naming the file and the field).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.model import Pose, Robot
from mnhs_ompl.yamlio import FieldReader

ROBOT_FIELDS = {"radius", "clearance", "length", "width", "height"}
#: the most cells per side of a grid, in every format (YAML workspace, image, ROS map, Moving AI map)
MAX_CELLS_PER_SIDE = 20000
#: the most cells of a grid in all (8000 x 8000): the C-space grid, its summed-area table and the planners'
#: per-cell arrays stay within a few GB, and Pillow's decompression-bomb warning (89 M pixels) never fires
MAX_CELLS = 64_000_000
#: every coordinate, length, angle and height of a world file lies in [-MAX_COORD, MAX_COORD] (metres, or
#: radians): the largest UTM coordinate is below 1e7 m, and nothing overflows a float or an int
MAX_COORD = 1e7
#: the range of a grid resolution (metres per cell)
MIN_RESOLUTION, MAX_RESOLUTION = 1e-6, 1e3
#: the most obstacles of a YAML world, and the most polygon vertices in all: each is a shapely geometry
#: rasterised one by one (~1 ms each; 200 000 circles took minutes before any message). The densest
#: bundled world has 600; a denser map is an occupancy image or a ROS map
MAX_OBSTACLES = 10_000
MAX_POLYGON_POINTS = 100_000


def world_reader(file: str | Path | None) -> FieldReader:
    """A ``FieldReader`` raising ``WorldError`` for ``file``; every number it reads is within ``MAX_COORD``."""
    return FieldReader(file if file is not None else "<world>", WorldError, max_abs=MAX_COORD)


def parse_resolution(rd: FieldReader, data: dict, key: str, field: str) -> float:
    """A required resolution in [MIN_RESOLUTION, MAX_RESOLUTION] metres per cell."""
    return rd.number(data, key, field, positive=True, lo=MIN_RESOLUTION, hi=MAX_RESOLUTION)


def check_grid_size(file: str | Path | None, field: str | None, nx: int, ny: int, what: str = "cells") -> None:
    """``WorldError`` when a grid of ``nx`` x ``ny`` cells exceeds ``MAX_CELLS_PER_SIDE`` or ``MAX_CELLS``
    (the same caps for YAML workspaces, images, ROS maps and Moving AI maps)."""
    f = str(file) if file is not None else "<world>"
    if max(nx, ny) > MAX_CELLS_PER_SIDE:
        raise WorldError(f, field, f"{nx}x{ny}", f"more than {MAX_CELLS_PER_SIDE} {what} per side is not supported")
    if nx * ny > MAX_CELLS:
        raise WorldError(f, field, f"{nx}x{ny}", f"more than {MAX_CELLS:,} {what} in all is not supported")


def parse_pose(rd: FieldReader, data: dict, key: str) -> Pose:
    """A required pose entry of a world mapping: ``[x, y]``, ``[x, y, yaw]`` or ``{x, y, yaw}``."""
    if data.get(key) is None:
        raise rd.err(key, None, "missing required field")
    v = data[key]
    if isinstance(v, dict):
        rd.mapping(v, key, {"x", "y", "yaw"})
        return Pose(rd.number(v, "x", f"{key}.x"), rd.number(v, "y", f"{key}.y"),
                    rd.number(v, "yaw", f"{key}.yaw", default=0.0))
    xs = rd.vector(data, key, key, (2, 3))
    return Pose(xs[0], xs[1], xs[2] if len(xs) == 3 else 0.0)


def parse_robot(rd: FieldReader, data: dict) -> Robot:
    """The ``robot`` entry of a world mapping; the default robot (a 0.25 m disc) when absent."""
    rob = rd.mapping(data.get("robot") or {}, "robot", ROBOT_FIELDS)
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


def robot_arg(robot: Robot | dict | None, file: str) -> Robot:
    """A loader's ``robot`` argument: a Robot, a mapping as in the YAML format, or None (the default)."""
    if robot is None or isinstance(robot, dict):
        return parse_robot(world_reader(file), {"robot": robot})
    if isinstance(robot, Robot):
        return robot
    raise WorldError(file, "robot", robot, "expected a Robot or a mapping as in the YAML world format")


def pose_arg(value: Any, file: str, field: str) -> Pose | None:
    """A loader's ``start``/``goal`` argument: a Pose, ``(x, y)`` or ``(x, y, yaw)``; None stays None."""
    if value is None or isinstance(value, Pose):
        return value
    if (
        isinstance(value, (list, tuple))
        and len(value) in (2, 3)
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    ):
        return Pose(float(value[0]), float(value[1]), float(value[2]) if len(value) == 3 else 0.0)
    raise WorldError(file, field, value, "expected a Pose or [x, y] / [x, y, yaw] of finite numbers")


def check_inside(rd: FieldReader, field: str, pose: Pose, bounds: tuple[float, float, float, float]) -> None:
    """``WorldError`` naming ``field`` when the pose lies outside the workspace ``(x0, y0, x1, y1)``."""
    x0, y0, x1, y1 = bounds
    if not (x0 <= pose.x <= x1 and y0 <= pose.y <= y1):
        raise rd.err(field, [pose.x, pose.y],
                     f"outside the workspace [{x0:.12g}, {x1:.12g}] x [{y0:.12g}, {y1:.12g}]")
