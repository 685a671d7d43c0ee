"""Obstacle: one obstacle primitive of a world (box, circle, polygon, or a box of merged grid cells).

Its own module so that the rasteriser (``worlds.raster``) and the collision checker can take obstacles
without depending on ``World``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import shapely
from shapely.geometry.base import BaseGeometry

ObstacleKind = Literal["box", "circle", "polygon", "cells"]
#: height (m) of an obstacle when a world file does not give one
DEFAULT_OBSTACLE_HEIGHT = 1.0


@dataclass(frozen=True)
class Obstacle:
    """One obstacle. ``kind`` says which parameters are meaningful; ``geometry`` is the shapely shape.

    - box: ``center`` (x, y), ``size`` (w, h), ``angle`` (rad, counter-clockwise)
    - circle: ``center``, ``radius``
    - polygon: ``points`` (a simple polygon, convex or not)
    - cells: an axis-aligned box that came from merging blocked cells of an occupancy grid
    """

    kind: ObstacleKind
    geometry: BaseGeometry
    height: float = DEFAULT_OBSTACLE_HEIGHT
    center: tuple[float, float] | None = None
    size: tuple[float, float] | None = None
    angle: float = 0.0
    radius: float | None = None
    points: tuple[tuple[float, float], ...] | None = None

    @property
    def is_convex(self) -> bool:
        g = self.geometry
        return bool(shapely.equals_exact(g.convex_hull.normalize(), g.normalize(), tolerance=1e-9)) or (
            abs(g.convex_hull.area - g.area) <= 1e-9 * max(g.area, 1.0)
        )
