"""The margin of a path: how far the driven body stays from every obstacle along it (issue 15).

The planner guarantees that the inflated footprint (robot radius + clearance) is free along the path; how
much room the *body* that is driven has is another number: ``margin(s) = distance(path(s), obstacles and
walls) - body radius``, sampled every ``step`` metres of arc length (shapely, on the world's exact
geometry). The controller tightens where it is small (``sim.controller``) and ``mnhs sim`` warns
before driving when it is below the controller's tracking error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
import shapely

from sim.controller import Polyline

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import World


#: at most this many samples along a path (a longer path is sampled more coarsely)
MAX_SAMPLES = 200_000


@dataclass(frozen=True)
class MarginProfile:
    s: np.ndarray  #: arc lengths of the samples (m), increasing
    margin: np.ndarray  #: least body-to-obstacle distance at each sample (m; negative = overlap)
    xy: np.ndarray  #: the sample points

    @property
    def least(self) -> float:
        return float(self.margin.min()) if len(self.margin) else math.inf

    @property
    def where(self) -> tuple[float, float] | None:
        """The sample point where the margin is least."""
        if not len(self.margin):
            return None
        x, y = self.xy[int(np.argmin(self.margin))]
        return float(x), float(y)

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(arc lengths, margins): what ``PathFollower(margin=...)`` takes."""
        return self.s, self.margin


def margin_profile(world: World, waypoints: Sequence[Sequence[float]], body_radius: float,
                   step: float = 0.01) -> MarginProfile:
    """Margin of a disc body of ``body_radius`` along the polyline ``waypoints`` (metres)."""
    path = Polyline(waypoints)
    n = max(2, min(int(math.ceil(path.length / step)) + 1, MAX_SAMPLES))
    s = np.linspace(0.0, path.length, n)
    xy = np.array([path.point_at(float(a)) for a in s])
    d = np.full(n, np.inf)
    if world.obstacles:
        d = shapely.distance(world.obstacle_union, shapely.points(xy))
    if world.walled:
        x0, y0, x1, y1 = world.bounds
        wall = np.minimum.reduce([xy[:, 0] - x0, x1 - xy[:, 0], xy[:, 1] - y0, y1 - xy[:, 1]])
        d = np.minimum(d, wall)
    return MarginProfile(s=s, margin=np.asarray(d, float) - float(body_radius), xy=xy)


def margin_warning(world: World, waypoints: Sequence[Sequence[float]]) -> str:
    """A one-line warning when the body has less room along the path than the controller's tracking
    error (``controller.TRACKING_ERROR``), else ""."""
    from sim.body import body_radius
    from sim.controller import TRACKING_ERROR

    prof = margin_profile(world, waypoints, body_radius(world))
    m = prof.least
    if m >= TRACKING_ERROR:
        return ""
    x, y = prof.where or (math.nan, math.nan)
    if m < 0:
        what = f"the body (radius {body_radius(world):g} m) overlaps an obstacle by {-m * 1e3:.1f} mm"
    else:
        what = f"the body (radius {body_radius(world):g} m) passes {m * 1e3:.1f} mm from an obstacle"
    return (f"{what} at ({x:.3f}, {y:.3f}) along the path, less than the controller's tracking error of "
            f"{TRACKING_ERROR * 1e3:.1f} mm: the robot may touch it (plan with a robot clearance of at "
            f"least {TRACKING_ERROR:g} m)")
