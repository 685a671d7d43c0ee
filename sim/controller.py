"""Path-following controller: pure pursuit with turn-in-place corners (issue 5, "controller").

The planned path is a polyline of waypoints. Its vertices where the direction turns by more than
``corner_angle`` are *stop points*: the robot decelerates to them (within the acceleration limit), stops
within ``stop_tolerance``, turns in place to the next segment and drives on. Between stop points it runs
pure pursuit: the goal point lies ``lookahead`` ahead along the path from the robot's projection, never
beyond the next stop point, and the commanded curvature is ``2 sin(alpha) / distance``. Turning in place
at corners keeps the robot on the planned polyline there (planned paths hug obstacle corners with only the
planner's clearance to spare, and pure pursuit would cut exactly those corners). A heading error above
``turn_in_place`` anywhere (e.g. at the start) also triggers a turn in place.

Limits: linear speed ``v_max``, yaw rate ``w_max``, their rates ``a_max`` and ``alpha_max``; commands
are rate-limited every control step, speeds are planned so that the robot can stop at every stop point.
The controller knows nothing about pybullet: it maps a pose to a unicycle command (v, omega).

Margin along the path (issue 15): a plan may be valid with only millimetres to spare between the body and
an obstacle. Given the path's *margin profile* (least distance from the body to any obstacle at arc
length s, ``sim.margin``), the controller tightens where the margin is below ``tight_margin``: a
stop point there must be reached within half the margin (not ``stop_tolerance``; stopping 2 cm short of a
corner and turning puts the robot up to 2 cm sin(turn) beside the next segment) and its turn in place
ends within a heading error that keeps the lateral drift over ``drift_length`` below half the margin;
both bounded below by ``min_stop_tolerance`` and ``min_heading_tolerance``. ``TRACKING_ERROR`` is the
lateral error this tight mode keeps to (measured in pybullet, tests/test_sim_margin.py): a margin below
it is reported before driving (``mnhs sim``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mnhs_ompl.pathgeom import segment_lengths, yaw_along


@dataclass(frozen=True)
class Limits:
    v_max: float = 0.5  #: m/s
    w_max: float = 1.5  #: rad/s
    a_max: float = 0.5  #: m/s^2
    alpha_max: float = 2.0  #: rad/s^2


@dataclass(frozen=True)
class FollowerParams:
    lookahead: float = 0.2  #: m, pure pursuit look-ahead distance along the path
    corner_angle: float = math.radians(12.0)  #: vertices turning more than this are stop points
    turn_in_place: float = math.radians(30.0)  #: heading error above which the robot turns on the spot
    heading_tolerance: float = math.radians(1.0)  #: a turn in place ends below this error
    stop_tolerance: float = 0.02  #: m, a stop point is reached within this distance
    goal_tolerance: float = 0.1  #: m, the run has reached the goal when it stops within this distance
    creep_speed: float = 0.03  #: m/s, the least speed while approaching a stop point
    tight_margin: float = 0.03  #: m, stops and turns are tightened where the path's margin is below this
    min_stop_tolerance: float = 0.002  #: m, the tightest stop tolerance
    min_heading_tolerance: float = math.radians(0.25)  #: the tightest end of a turn in place
    drift_length: float = 0.5  #: m, how far a heading error drifts before pure pursuit corrects it
    margin_window: float = 0.5  #: m, a stop point's margin is the least margin this far either side


#: m, the lateral tracking error of the tight mode (the least margin a path should have to be driven)
TRACKING_ERROR = 0.0015


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Polyline:
    """A planned path: vertices, cumulative arc length, point at arc length, projection."""

    def __init__(self, points: Sequence[Sequence[float]]):
        pts = np.asarray([(float(q[0]), float(q[1])) for q in points], dtype=float)
        if len(pts) == 0:
            raise ValueError("a path needs at least one waypoint")
        keep = [0]
        for i in range(1, len(pts)):
            if np.hypot(*(pts[i] - pts[keep[-1]])) > 1e-9:
                keep.append(i)
        self.pts = pts[keep]
        self.seg_len = segment_lengths(self.pts)
        self.s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.heading = yaw_along(self.pts)[:-1]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def n_segments(self) -> int:
        return len(self.seg_len)

    def turn_at(self, i: int) -> float:
        """Absolute direction change at interior vertex ``i`` (radians)."""
        return abs(_wrap(float(self.heading[i] - self.heading[i - 1])))

    def point_at(self, s: float) -> np.ndarray:
        if self.n_segments == 0:
            return self.pts[0].copy()
        s = min(max(s, 0.0), self.length)
        i = int(np.searchsorted(self.s, s, side="right")) - 1
        i = min(max(i, 0), self.n_segments - 1)
        t = (s - self.s[i]) / self.seg_len[i]
        return self.pts[i] + t * (self.pts[i + 1] - self.pts[i])

    def project(self, x: float, y: float, s_lo: float, s_hi: float) -> float:
        """Arc length of the point nearest to (x, y) on the part of the path between s_lo and s_hi."""
        if self.n_segments == 0:
            return 0.0
        i0 = min(max(int(np.searchsorted(self.s, s_lo, side="right")) - 1, 0), self.n_segments - 1)
        i1 = min(max(int(np.searchsorted(self.s, s_hi, side="left")), i0 + 1), self.n_segments)
        a = self.pts[i0:i1]
        d = self.pts[i0 + 1:i1 + 1] - a
        L2 = np.maximum((d * d).sum(1), 1e-18)
        t = np.clip(((np.array([x, y]) - a) * d).sum(1) / L2, 0.0, 1.0)
        q = a + t[:, None] * d
        k = int(np.argmin(((q - np.array([x, y])) ** 2).sum(1)))
        s = float(self.s[i0 + k] + t[k] * self.seg_len[i0 + k])
        return min(max(s, s_lo), s_hi)

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance of each point (N, 2) to the polyline."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if self.n_segments == 0:
            return np.hypot(*(xy - self.pts[0]).T)
        best = np.full(len(xy), np.inf)
        for i in range(self.n_segments):  # paths have few segments; points are many
            a = self.pts[i]
            d = self.pts[i + 1] - a
            t = np.clip(((xy - a) @ d) / max(d @ d, 1e-18), 0.0, 1.0)
            q = a + t[:, None] * d
            np.minimum(best, np.hypot(*(xy - q).T), out=best)
        return best


class PathFollower:
    """Turns a pose into a unicycle command (v, omega); call ``step`` once per control period."""

    def __init__(self, waypoints: Sequence[Sequence[float]], limits: Limits = Limits(),
                 params: FollowerParams = FollowerParams(),
                 margin: tuple[Sequence[float], Sequence[float]] | None = None):
        """``margin``: the path's margin profile as (arc lengths, margins) in metres, increasing arc
        lengths (``sim.margin.margin_profile``); None = plenty of room everywhere."""
        self.path = Polyline(waypoints)
        self.limits = limits
        self.params = params
        # stop points: sharp interior vertices and the end of the path (as vertex indices)
        self.stops = [i for i in range(1, self.path.n_segments) if self.path.turn_at(i) > params.corner_angle]
        self.stops.append(len(self.path.pts) - 1)
        self.margin = None if margin is None else (np.asarray(margin[0], float), np.asarray(margin[1], float))
        # per stop point: (stop tolerance, heading tolerance of the turn that follows); index -1: the start
        self.tolerances = {k: self._tolerances(float(self.path.s[v])) for k, v in enumerate(self.stops)}
        self.tolerances[-1] = self._tolerances(0.0)
        self.turn_tolerance = self.tolerances[-1][1]
        self.k = 0  # index into self.stops of the next stop point
        self.s = 0.0  # progress along the path (monotone)
        self.v = 0.0
        self.w = 0.0
        self.mode = "track"
        self.turn_target = 0.0
        self.done = self.path.n_segments == 0
        self.window = max(1.0, 3.0 * params.lookahead)

    def least_margin(self, s0: float, s1: float) -> float:
        """Least margin along the path between arc lengths s0 and s1 (inf without a profile)."""
        if self.margin is None or len(self.margin[0]) == 0:
            return math.inf
        ss, mm = self.margin
        inside = (ss >= s0) & (ss <= s1)
        ends = np.interp([s0, s1], ss, mm)
        return float(min(ends.min(), mm[inside].min() if inside.any() else math.inf))

    def _tolerances(self, s: float) -> tuple[float, float]:
        P = self.params
        m = self.least_margin(s - P.margin_window, s + P.margin_window)
        if m >= P.tight_margin:
            return P.stop_tolerance, P.heading_tolerance
        half = max(m, 0.0) / 2.0
        return (min(max(half, P.min_stop_tolerance), P.stop_tolerance),
                min(max(half / P.drift_length, P.min_heading_tolerance), P.heading_tolerance))

    @property
    def tight(self) -> bool:
        """Is the next stop point in a tight place (tolerances below the nominal ones)?"""
        return self.tolerances[self.k][0] < self.params.stop_tolerance

    @property
    def s_stop(self) -> float:
        return float(self.path.s[self.stops[self.k]])

    @property
    def progress(self) -> tuple[float, int]:
        """What a stall detector watches: arc length travelled and stop points passed."""
        return self.s, self.k

    def _ramp(self, v_des: float, w_des: float, dt: float) -> tuple[float, float]:
        lim = self.limits
        dv = lim.a_max * dt
        dw = lim.alpha_max * dt
        self.v = min(max(v_des, self.v - dv), self.v + dv)
        self.w = min(max(w_des, self.w - dw), self.w + dw)
        return self.v, self.w

    def _turn_profile(self, err: float) -> float:
        lim = self.limits
        # fastest yaw rate from which the turn can still stop at the target, with a linear end zone
        mag = min(lim.w_max, math.sqrt(2.0 * lim.alpha_max * abs(err)) * 0.9, 4.0 * abs(err))
        return math.copysign(mag, err)

    def step(self, x: float, y: float, yaw: float, dt: float) -> tuple[float, float]:
        if self.done:
            return self._ramp(0.0, 0.0, dt)
        P = self.params
        path = self.path
        stop_xy = path.pts[self.stops[self.k]]
        d_stop = math.hypot(stop_xy[0] - x, stop_xy[1] - y)
        # a short window ahead: the path may come back near itself further on
        self.s = max(self.s, path.project(x, y, self.s, min(self.s_stop, self.s + self.window)))
        along = self.s_stop - self.s

        if self.mode == "turn":
            err = _wrap(self.turn_target - yaw)
            if abs(err) < self.turn_tolerance and abs(self.w) < 0.1:
                self.mode = "track"
            else:
                return self._ramp(0.0, self._turn_profile(err), dt)

        # arrival at the next stop point
        stop_tol, _ = self.tolerances[self.k]
        if d_stop < stop_tol or along <= 1e-6:
            if self.k == len(self.stops) - 1:
                self.done = True
                return self._ramp(0.0, 0.0, dt)
            if abs(self.v) > 0.02:  # brake first (possible only after a too-short approach)
                return self._ramp(0.0, 0.0, dt)
            vi = self.stops[self.k]
            self.turn_tolerance = self.tolerances[self.k][1]
            self.k += 1
            self.s = float(path.s[vi])
            self.mode = "turn"
            self.turn_target = float(path.heading[vi])
            return self._ramp(0.0, self._turn_profile(_wrap(self.turn_target - yaw)), dt)

        target = path.point_at(min(self.s + P.lookahead, self.s_stop))
        dx, dy = target[0] - x, target[1] - y
        dist = math.hypot(dx, dy)
        alpha = _wrap(math.atan2(dy, dx) - yaw)
        if abs(alpha) > P.turn_in_place and d_stop > 2 * stop_tol:
            if abs(self.v) > 0.02:
                return self._ramp(0.0, 0.0, dt)
            self.turn_tolerance = self._tolerances(self.s)[1]
            self.mode = "turn"
            self.turn_target = math.atan2(dy, dx)
            return self._ramp(0.0, self._turn_profile(alpha), dt)
        lim = self.limits
        curv = 2.0 * math.sin(alpha) / max(dist, 1e-6)
        # speed that can still stop at the stop point, never below a creep speed; and the yaw-rate limit
        v_des = min(lim.v_max, max(math.sqrt(2.0 * lim.a_max * max(along - stop_tol / 2, 0.0)),
                                   P.creep_speed))
        if abs(curv) > 1e-9:
            v_des = min(v_des, lim.w_max / abs(curv))
        dv = lim.a_max * dt
        self.v = min(max(v_des, self.v - dv), self.v + dv)
        # the yaw rate follows the curvature at the ramped speed, itself rate-limited
        return self._ramp(self.v, max(min(self.v * curv, lim.w_max), -lim.w_max), dt)
