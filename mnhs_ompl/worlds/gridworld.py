"""Shared construction of worlds that come from an occupancy grid (images, ROS maps, Moving AI maps).

The grid is the truth (``World.grid_blocked``); obstacles are its merged boxes (``worlds.merge``).

Default start and goal (a PNG/PGM/ROS map, or a Moving AI map without a scenario, carries none): the
start is the centre of the C-space-free cell nearest to the grid corner ``(0, 0)`` (the bottom-left of
an image, the top-left of a printed Moving AI map), the goal the centre of the free cell nearest to the
opposite corner ``(nx, ny)``. "Nearest" is the Euclidean distance from the cell centre to the corner;
ties go to the lower row, then the lower column. When no C-space cell is free the unit occupancy is used,
and when the grid is fully blocked the corner cells themselves (a planner then reports the endpoint as
invalid; loading never fails for it). Both poses face from start to goal.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.fields import MAX_COORD, check_inside, world_reader
from mnhs_ompl.worlds.merge import merge_cells
from mnhs_ompl.worlds.model import Pose, Robot, World
from mnhs_ompl.worlds.obstacle import DEFAULT_OBSTACLE_HEIGHT


def _nearest_free(free: np.ndarray, cu: float, cv: float) -> tuple[int, int] | None:
    iy, ix = np.nonzero(free)
    if ix.size == 0:
        return None
    d2 = (ix + 0.5 - cu) ** 2 + (iy + 0.5 - cv) ** 2
    # np.nonzero is row-major, so argmin's first minimum is the lowest row, then the lowest column
    k = int(np.argmin(d2))
    return int(ix[k]), int(iy[k])


def default_endpoint_cells(
    cspace_blocked: np.ndarray, occupancy: np.ndarray
) -> tuple[tuple[int, int], tuple[int, int]]:
    """Start and goal cells ``(ix, iy)`` by the rule in the module docstring."""
    ny, nx = cspace_blocked.shape
    cells = []
    for cu, cv, fallback in ((0.0, 0.0, (0, 0)), (float(nx), float(ny), (nx - 1, ny - 1))):
        c = _nearest_free(~cspace_blocked, cu, cv)
        if c is None:
            c = _nearest_free(~occupancy, cu, cv)
        cells.append(c if c is not None else fallback)
    return cells[0], cells[1]


def make_grid_world(
    blocked: np.ndarray,
    *,
    name: str,
    source: str,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    robot: Robot,
    start: Pose | None = None,
    goal: Pose | None = None,
    kind: Literal["grid", "movingai"] = "grid",
    walled: bool = True,
    description: str = "",
    obstacle_height: float = DEFAULT_OBSTACLE_HEIGHT,
) -> World:
    """A World over the occupancy grid ``blocked[iy, ix]``; missing endpoints are chosen by the default rule.

    Given endpoints must lie inside the workspace (``WorldError`` naming ``start``/``goal`` otherwise);
    an endpoint inside an obstacle is accepted (planners report it).
    """
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    ny, nx = blocked.shape
    if nx == 0 or ny == 0:
        raise WorldError(source, None, list(blocked.shape), "the occupancy grid is empty")
    ox, oy = float(origin[0]), float(origin[1])
    for i, v in enumerate((ox, oy)):
        if not (math.isfinite(v) and abs(v) <= MAX_COORD):
            raise WorldError(source, f"origin[{i}]", v, f"must be a finite number in [{-MAX_COORD:g}, {MAX_COORD:g}]")
    bounds = (ox, oy, ox + nx * resolution, oy + ny * resolution)
    for field, p in (("start", start), ("goal", goal)):
        if p is not None:
            check_inside(world_reader(source), field, p, bounds)
    world = World(
        name=name,
        width=nx * resolution,
        height=ny * resolution,
        resolution=resolution,
        start=start or Pose(ox, oy),
        goal=goal or Pose(ox, oy),
        robot=robot,
        obstacles=merge_cells(blocked, resolution, (ox, oy), obstacle_height),
        origin=(ox, oy),
        source=source,
        description=description,
        grid_blocked=blocked,
        kind=kind,
        walled=walled,
    )
    if start is not None and goal is not None:
        return world
    cs = world.cspace  # does not depend on the endpoints: cached for the planners
    (sx, sy), (gx, gy) = default_endpoint_cells(cs.blocked, blocked)
    sxy = cs.cell_center(sx, sy)
    gxy = cs.cell_center(gx, gy)
    yaw = math.atan2(gxy[1] - sxy[1], gxy[0] - sxy[0]) if (sx, sy) != (gx, gy) else 0.0
    world.start = start or Pose(sxy[0], sxy[1], yaw)
    world.goal = goal or Pose(gxy[0], gxy[1], yaw)
    return world
