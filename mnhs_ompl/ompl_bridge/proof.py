"""When INFEASIBLE is a proof (issue 12, "Resolution that adapts instead of false INFEASIBLE").

A grid search that exhausts its grid proves nothing about the continuous space by itself: the C-space
grid of a ``World`` is conservative (a blocked cell may contain free states) and a grid read from a
sampled checker is neither conservative nor exact. The proof used here needs geometry, so it exists only
for ``world=``:

A cell is *certainly blocked* when every point of the closed cell is in collision for every yaw: some
point of the cell lies closer than ``r_c - sqrt(2) * resolution`` to an obstacle (then every point of it
lies closer than ``r_c``), where ``r_c`` is the radius of the largest disc the footprint contains at every
yaw plus the clearance (the radius of a disc robot, half the shorter side of a rectangle); in a walled
workspace, the same with the border. Any collision-free continuous path visits only cells that are not
certainly blocked, and consecutive cells along it share a point, i.e. are 8-adjacent. So if the start's
cell does not reach the goal's cell in the 8-connected graph of the other cells (diagonal moves always
allowed), no path exists. ``proved_disconnected`` says exactly that; with ``r_c <= sqrt(2) * resolution``
no cell is certainly blocked and nothing is ever proved.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from mnhs_ompl.ompl_bridge._flood import reaches

_cache: dict[int, np.ndarray | None] = {}


def certain_radius(world: Any) -> float:
    """Radius of the disc every pose of the footprint contains, plus the clearance (metres)."""
    robot = world.robot
    core = 0.5 * min(robot.length, robot.width) if robot.is_rectangle else float(robot.radius)
    return core + float(robot.clearance)


def certainly_blocked(world: Any) -> np.ndarray | None:
    """Cells of ``world``'s grid in which every state collides (None when none can be certified)."""
    key = id(world)
    if key in _cache:
        return _cache[key]
    from mnhs_ompl.worlds.raster import cspace_grid

    r_in = certain_radius(world) - math.sqrt(2.0) * world.resolution
    out: np.ndarray | None = None
    # a grid world's obstacle squares are solid, so they are certain even with r_in <= 0
    if world.grid_blocked is not None or r_in > 0:
        out = cspace_grid(world.shape, world.resolution, world.origin, max(r_in, 0.0),
                          obstacles=world.obstacles, occupancy=world.grid_blocked,
                          walled=world.walled).blocked
    _cache[key] = out
    return out


def proved_disconnected(world: Any, start: tuple[float, ...], goal: tuple[float, ...]) -> bool:
    """True only when no collision-free path joins the two poses (see the module docstring)."""
    blocked = certainly_blocked(world)
    if blocked is None:
        return False
    ny, nx = blocked.shape
    ox, oy = world.origin
    r = world.resolution
    (sx, sy), (gx, gy) = ((min(max(int(math.floor((p[0] - ox) / r)), 0), nx - 1),
                           min(max(int(math.floor((p[1] - oy) / r)), 0), ny - 1)) for p in (start, goal))
    return not reaches(np.ascontiguousarray(blocked), sx, sy, gx, gy)
