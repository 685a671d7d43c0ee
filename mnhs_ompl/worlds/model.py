"""The World: one object every loader produces (issue 2, "Worlds").

A world is a rectangular workspace in metres with a unit-grid resolution, obstacles as shapely geometry,
a start and goal pose and a robot footprint. The unit occupancy grid and the configuration-space grid are
derived from it lazily and cached (``World.occupancy``, ``World.cspace``).

Grid convention used everywhere in the package: arrays are indexed ``[iy, ix]``; cell ``(ix, iy)`` covers
``[ox + ix*res, ox + (ix+1)*res) x [oy + iy*res, oy + (iy+1)*res)`` where ``(ox, oy)`` is the world origin.
Image loaders flip rows so that ``iy = 0`` is at the origin (bottom of the picture), as ROS map_server does;
Moving AI maps keep ``y = row`` (their own convention) with origin 0 and resolution 1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.worlds.obstacle import Obstacle
from mnhs_ompl.worlds.raster import cspace_grid, rasterize_obstacles

__all__ = ["Obstacle", "Pose", "Robot", "World"]


@dataclass(frozen=True)
class Pose:
    """A planar pose in metres and radians."""

    x: float
    y: float
    yaw: float = 0.0

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class Robot:
    """Robot footprint: a disc of ``radius``, or a ``length`` x ``width`` rectangle centred on the pose.

    ``clearance`` is a safety margin added to the footprint for planning, so that a controller that
    deviates a little from the plan still does not touch anything.
    """

    radius: float
    clearance: float = 0.0
    length: float | None = None
    width: float | None = None
    height: float = 0.15

    @property
    def is_rectangle(self) -> bool:
        return self.length is not None and self.width is not None

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest disc around the pose that contains the footprint."""
        if self.is_rectangle:
            assert self.length is not None and self.width is not None
            return max(self.radius, 0.5 * math.hypot(self.length, self.width))
        return self.radius

    @property
    def inflation(self) -> float:
        """Distance by which obstacles are grown into C-space obstacles (yaw-independent, conservative)."""
        return self.bounding_radius + self.clearance


@dataclass(eq=False)
class World:
    """A planning problem: workspace, obstacles, start, goal and robot.

    ``grid_blocked`` is set by occupancy-grid loaders (images, Moving AI): it is then the unit occupancy
    itself and ``obstacles`` are merged boxes of it. For vector worlds it is None and the occupancy is
    rasterised from the geometry.
    """

    name: str
    width: float
    height: float
    resolution: float
    start: Pose
    goal: Pose
    robot: Robot
    obstacles: tuple[Obstacle, ...] = ()
    origin: tuple[float, float] = (0.0, 0.0)
    source: str | None = None
    description: str = ""
    grid_blocked: np.ndarray | None = field(default=None, repr=False)
    kind: Literal["vector", "grid", "movingai"] = "vector"
    #: Whether the workspace border acts as a wall for the robot (true for arenas, false for Moving AI).
    walled: bool = True

    @property
    def nx(self) -> int:
        return int(round(self.width / self.resolution))

    @property
    def ny(self) -> int:
        return int(round(self.height / self.resolution))

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape as an array shape ``(ny, nx)``."""
        return (self.ny, self.nx)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        ox, oy = self.origin
        return (ox, oy, ox + self.width, oy + self.height)

    @cached_property
    def obstacle_union(self) -> BaseGeometry:
        if not self.obstacles:
            return shapely.Polygon()
        return shapely.union_all([o.geometry for o in self.obstacles])

    @cached_property
    def occupancy(self) -> np.ndarray:
        """Unit occupancy grid (bool, ``[iy, ix]``): a cell is blocked if an obstacle overlaps it."""
        if self.grid_blocked is not None:
            return self.grid_blocked
        return rasterize_obstacles(self.obstacles, self.shape, self.resolution, self.origin, 0.0)

    @cached_property
    def cspace(self) -> CSpaceGrid:
        """The configuration-space grid for this world's robot (built once, cached).

        Grid worlds dilate their occupancy grid, vector worlds rasterise their geometry grown by the
        robot's inflation; a walled workspace adds the border band (``worlds.raster.cspace_grid``).
        """
        return cspace_grid(self.shape, self.resolution, self.origin, self.robot.inflation,
                           obstacles=self.obstacles, occupancy=self.grid_blocked, walled=self.walled)
