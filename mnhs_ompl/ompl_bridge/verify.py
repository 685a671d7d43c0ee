"""What the grid planners promise about a path, checked with the user's own OMPL objects (issue 12).

A grid path is only a proposal: every status the planners return is decided here, with the problem's
``SpaceInformation`` and goal, never with the grid.

- EXACT: every segment passes ``si.checkMotion`` and the last state satisfies the goal (``isSatisfied``,
  so a goal threshold is honoured: the path is cut at the first state along it that satisfies the goal).
- APPROXIMATE: a *valid* path (every segment passes ``si.checkMotion``) that stops at the state of the
  valid prefix nearest to the goal; its solution difference is ``goal.distanceGoal`` of that state.

Poses are ``(x, y, yaw)``; in R^2 the yaw is ignored. Segments are sampled at OMPL's own validity step
(``spaces.validity_step``) when a point along them is needed.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import ompl.base as ob

from mnhs_ompl.errors import SearchStopped
from mnhs_ompl.ompl_bridge.spaces import new_state, pose_getter, validity_step

Pose3 = tuple[float, float, float]

#: most states ``si.checkMotion`` checks in one segment of a path the planners verify: longer motions
#: (long any-angle segments, turns in place) are split, so that stop() is asked every few milliseconds
#: even with a slow Python checker (issue 12: one 800-state motion held the stop for 70 ms)
MOTION_STATES = 64


@dataclass
class Prefix:
    """The valid part of a proposed path: ``poses`` (every motion valid), and where it broke."""

    poses: list[Pose3]
    broken_segment: int | None = None  # index of the first segment si.checkMotion rejects
    invalid_pose: Pose3 | None = None  # the first invalid state found along that segment


class PathVerifier:
    """``si.checkMotion`` / goal tests on pose lists (see the module docstring)."""

    def __init__(self, si: ob.SpaceInformation):
        self.si = si
        self.space = si.getStateSpace()
        self.get = pose_getter(self.space)
        self.step = max(validity_step(si), 1e-9)
        self._tmp = self.space.allocState()
        #: motions already accepted (so that a re-check after an interrupted solve costs nothing)
        self.accepted: set[tuple[Pose3, Pose3]] = set()

    def state(self, p: Pose3) -> Any:
        return new_state(self.space, *p)

    def valid(self, p: Pose3) -> bool:
        s = self.state(p)
        return bool(self.si.satisfiesBounds(s) and self.si.isValid(s))

    def motion(self, p: Pose3, q: Pose3) -> bool:
        if (p, q) in self.accepted:
            return True
        ok = bool(self.si.checkMotion(self.state(p), self.state(q)))
        if ok:
            self.accepted.add((p, q))
        return ok

    def subdivide(self, poses: list[Pose3], most: int = MOTION_STATES) -> list[Pose3]:
        """``poses`` with every motion that ``si.checkMotion`` would check in more than ``most`` states
        split evenly (OMPL's interpolation, so the path is the same motion): each segment of the result
        is checked in a bounded time, and stop() can be asked between them."""
        if len(poses) < 2:
            return list(poses)
        out = [poses[0]]
        for p, q in zip(poses, poses[1:]):
            a, b = self.state(p), self.state(q)
            k = -(-int(self.space.validSegmentCount(a, b)) // most)
            for i in range(1, k):
                self.space.interpolate(a, b, i / k, self._tmp)
                out.append(self.get(self._tmp))
            out.append(q)
        return out

    def along(self, p: Pose3, q: Pose3) -> list[Pose3]:
        """Poses along the motion p -> q (OMPL's interpolation) every validity step, q included."""
        a, b = self.state(p), self.state(q)
        d = math.hypot(q[0] - p[0], q[1] - p[1])
        n = max(1, math.ceil(d / self.step))
        out = []
        for i in range(1, n + 1):
            self.space.interpolate(a, b, i / n, self._tmp)
            out.append(self.get(self._tmp))
        return out

    def near(self, p: Pose3, q: Pose3, dists: list[float]) -> list[Pose3]:
        """Poses on the motion p -> q (OMPL's interpolation) at the planar distances ``dists`` from p
        (those not beyond q; p itself for 0)."""
        length = math.hypot(q[0] - p[0], q[1] - p[1])
        a, b = self.state(p), self.state(q)
        out = []
        for d in dists:
            if d <= 0.0 or length <= 0.0:
                out.append(p)
            elif d <= length:
                self.space.interpolate(a, b, d / length, self._tmp)
                out.append(self.get(self._tmp))
        return out

    def first_broken(self, poses: list[Pose3], stop: Callable[[], bool] | None = None) -> int | None:
        """Index of the first segment ``si.checkMotion`` rejects (None: the path is valid).

        ``stop`` is polled between segments; SearchStopped when it fires."""
        for i, (p, q) in enumerate(zip(poses, poses[1:])):
            if stop is not None and stop():
                raise SearchStopped("stopped while checking the motions of a path")
            if not self.motion(p, q):
                return i
        return None

    def valid_prefix(self, poses: list[Pose3], stop: Callable[[], bool] | None = None) -> Prefix:
        """The longest valid beginning of ``poses`` (it may end inside the first broken segment)."""
        if not poses or not self.valid(poses[0]):
            return Prefix([])
        i = self.first_broken(poses, stop)
        if i is None:
            return Prefix(list(poses))
        keep = list(poses[: i + 1])
        p, q = poses[i], poses[i + 1]
        pts = self.along(p, q)
        bad = next((k for k, x in enumerate(pts) if not self.valid(x)), None)
        invalid = pts[bad] if bad is not None else None
        last = (bad if bad is not None else len(pts)) - 1
        # a point before the first invalid sample; checkMotion samples differently, so re-check
        while last >= 0 and not self.motion(p, pts[last]):
            last -= 1
        if last >= 0:
            keep.append(pts[last])
        return Prefix(keep, i, invalid)

    def cut_at_goal(self, poses: list[Pose3], goal: Any) -> list[Pose3] | None:
        """``poses`` up to the first state that satisfies ``goal`` (None when none does).

        For OMPL's own ``GoalState`` / ``GoalStates`` a segment is sampled only if it can reach the
        goal's threshold: their ``distanceGoal`` is the space's distance to the goal state(s), so along
        a segment p -> q of length L (``interpolate`` moves every component linearly) it is at least
        (d(p) + d(q) - L) / 2; a segment whose bound exceeds the threshold holds no goal state. Other
        goals are sampled along every segment (their distance may be anything)."""
        if not poses:
            return None
        if goal.isSatisfied(self.state(poses[0])):
            return [poses[0]]
        metric = type(goal) in (ob.GoalState, ob.GoalStates)
        if metric:
            t = goal.getThreshold()
            d = [goal.distanceGoal(self.state(p)) for p in poses]
        for i, (p, q) in enumerate(zip(poses, poses[1:])):
            if metric:
                span = self.si.distance(self.state(p), self.state(q))
                if 0.5 * (d[i] + d[i + 1] - span) > t + 1e-9 * max(1.0, span):
                    continue
            for x in self.along(p, q):
                if goal.isSatisfied(self.state(x)):
                    if x == q or self.motion(p, x):
                        return list(poses[: i + 1]) + [x]
                    return list(poses[: i + 2])
        return None

    def nearest_to_goal(self, poses: list[Pose3], goal: Any) -> tuple[list[Pose3], float]:
        """A valid path's beginning that ends at its state nearest to the goal, and that distance.

        ``distanceGoal`` at every vertex, then densely (every validity step) on the segments next to the
        nearest vertex, so that the cost does not grow with the path's length."""
        dv = [goal.distanceGoal(self.state(p)) for p in poses]
        k = min(range(len(poses)), key=dv.__getitem__)
        best = (dv[k], k, poses[k])  # (distance, index of the segment's start, pose)
        for i in (k - 1, k):
            if 0 <= i < len(poses) - 1:
                for x in self.along(poses[i], poses[i + 1]):
                    d = goal.distanceGoal(self.state(x))
                    if d < best[0]:
                        best = (d, i, x)
        d, i, x = best
        if x == poses[i]:
            return list(poses[: i + 1]), float(d)
        if not self.motion(poses[i], x):
            return list(poses[: i + 1]), float(dv[i])
        return list(poses[: i + 1]) + [x], float(d)
