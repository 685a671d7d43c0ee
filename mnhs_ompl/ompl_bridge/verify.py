"""What the grid planners promise about a path, checked with the user's own OMPL objects (issue 12).

A grid path is only a proposal: every status the planners return is decided here, with the problem's
``SpaceInformation`` and goal, never with the grid.

- EXACT: every segment passes ``si.checkMotion`` and the last state satisfies the goal (``isSatisfied``,
  so a goal threshold is honoured: the path is cut at the first state along it that satisfies the goal).
- APPROXIMATE: a *valid* path (every segment passes ``si.checkMotion``) that stops at the state of the
  valid prefix nearest to the goal; its solution difference is ``goal.distanceGoal`` of that state.

Poses are ``(x, y, yaw)``; in R^2 the yaw is ignored. Segments are sampled at OMPL's own validity step
(``spaces.validity_step``) when a point along them is needed.

Each state is checked once. With OMPL's default motion validator (``DiscreteMotionValidator``: the end
state, then the states at i / n of the way, n = the space's ``validSegmentCount``, every one with
``si.isValid``) the verifier checks a motion the same way, state by state, and remembers every answer:
the probes of a path's bends are states of its motions, so the motion check that follows does not ask
the checker about them again, and a rejected motion's first invalid state is known without sampling it
once more. A motion accepted here passes ``si.checkMotion``: the same states, interpolated by the
space's own ``interpolate``, checked by the same checker. With any other motion validator (a Python
subclass, Dubins, ...) every motion goes to ``si.checkMotion``.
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
#: states checked between two polls of stop() inside one motion (reproduced checkMotion)
POLL_STATES = 32


def default_motion_validator(si: ob.SpaceInformation) -> bool:
    """True when ``si`` checks motions with OMPL's ``DiscreteMotionValidator``: the bindings do not bind
    that class, so it comes back as the base ``ob.MotionValidator``; every other validator Python can
    set is a bound class of its own (Dubins, ...) or a Python subclass."""
    try:
        return type(si.getMotionValidator()) is ob.MotionValidator
    except Exception:  # no validator before setup(): check with si.checkMotion
        return False


@dataclass
class Prefix:
    """The valid part of a proposed path: ``poses`` (every motion valid), and where it broke."""

    poses: list[Pose3]
    broken_segment: int | None = None  # index of the first segment si.checkMotion rejects
    invalid_pose: Pose3 | None = None  # the first invalid state found along that segment
    #: the state of the broken segment just before its first invalid state, not checked as the end of a
    #: motion yet (``valid_prefix(extend=False)``): ``PathVerifier.extended`` adds it if that motion passes
    tail: Pose3 | None = None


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
        #: motions are checked state by state here, as OMPL's DiscreteMotionValidator does (module docstring)
        self.discrete = default_motion_validator(si)
        #: si.isValid of the states checked so far: a vertex by its pose, a motion's i-th state by (p, q, i)
        self._seen: dict[Any, bool] = {}
        #: checker calls made here (the motions' states, probes and vertices)
        self.checks = 0

    def state(self, p: Pose3) -> Any:
        return new_state(self.space, *p)

    def valid(self, p: Pose3) -> bool:
        s = self.state(p)
        return bool(self.si.satisfiesBounds(s)) and self._vertex(p, s)

    def _vertex(self, p: Pose3, s: Any = None) -> bool:
        """``si.isValid`` of the state at pose p (remembered)."""
        ok = self._seen.get(p)
        if ok is None:
            self.checks += 1
            ok = self._seen[p] = bool(self.si.isValid(self.state(p) if s is None else s))
        return ok

    def motion(self, p: Pose3, q: Pose3, stop: Callable[[], bool] | None = None) -> bool:
        """``si.checkMotion(p, q)`` (reproduced state by state with the default validator; ``stop``
        polled every ``POLL_STATES`` states then, SearchStopped when it fires)."""
        if (p, q) in self.accepted:
            return True
        if self.discrete:
            ok = self.scan(p, q, stop)[1] == 0
        else:
            self.checks += 1  # one motion (its states are the validator's business)
            ok = bool(self.si.checkMotion(self.state(p), self.state(q)))
        if ok:
            self.accepted.add((p, q))
        return ok

    def scan(self, p: Pose3, q: Pose3, stop: Callable[[], bool] | None = None) -> tuple[int, int]:
        """(n, i) of the motion p -> q as ``DiscreteMotionValidator`` checks it: n = the space's
        ``validSegmentCount``, i = the first invalid state along it (1 .. n-1: at i / n of the way, n: q
        itself), 0 when every state is valid. Every answer is remembered."""
        a, b = self.state(p), self.state(q)
        n = int(self.space.validSegmentCount(a, b))
        seen = self._seen
        fresh = 0
        for i in range(1, n):
            key = (p, q, i)
            ok = seen.get(key)
            if ok is None:
                if stop is not None and fresh % POLL_STATES == 0 and stop():
                    raise SearchStopped("stopped while checking a motion")
                fresh += 1
                self.space.interpolate(a, b, i / n, self._tmp)
                self.checks += 1
                ok = seen[key] = bool(self.si.isValid(self._tmp))
            if not ok:
                return n, i
        return n, (0 if self._vertex(q, b) else n)

    def state_of(self, p: Pose3, q: Pose3, i: int, n: int) -> Pose3:
        """The pose of the motion p -> q's i-th of n states (``scan``)."""
        if i <= 0:
            return p
        if i >= n:
            return q
        self.space.interpolate(self.state(p), self.state(q), i / n, self._tmp)
        return self.get(self._tmp)

    def probe(self, p: Pose3, q: Pose3, dists: list[float], from_p: bool) -> Pose3 | None:
        """The first invalid state of the motion p -> q at the planar distances ``dists`` from p (or from
        q), in that order; None when they are valid. With the default validator the states probed are
        the motion's own (the nearest of its ``scan`` states), so its later check does not repeat them."""
        if not self.discrete:
            end, other = (p, q) if from_p else (q, p)
            return next((x for x in self.near(end, other, dists) if not self.valid(x)), None)
        a, b = self.state(p), self.state(q)
        n = int(self.space.validSegmentCount(a, b))
        length = math.hypot(q[0] - p[0], q[1] - p[1])
        seen = self._seen
        for d in dists:
            if d > length:
                break
            k = 0 if length <= 0.0 else int(round(d / length * n))
            i = k if from_p else n - k
            if i <= 0:
                ok = self.valid(p)
            elif i >= n:
                ok = self._vertex(q, b)
            else:
                key = (p, q, i)
                ok = seen.get(key)
                if ok is None:
                    self.space.interpolate(a, b, i / n, self._tmp)
                    self.checks += 1
                    ok = seen[key] = bool(self.si.isValid(self._tmp))
            if not ok:
                return self.state_of(p, q, i, n)
        return None

    def subdivide(self, poses: list[Pose3], most: int = MOTION_STATES, always: bool = False) -> list[Pose3]:
        """``poses`` with every motion that ``si.checkMotion`` would check in more than ``most`` states
        split evenly (OMPL's interpolation, so the path is the same motion): each segment of the result
        is checked in a bounded time, and stop() can be asked between them. Unchanged when the motions
        are checked here state by state (``discrete``: stop() is polled inside them), unless ``always``
        (a check past a stop that finishes the motion it is in, ``valid_prefix(inside=False)``)."""
        if len(poses) < 2 or (self.discrete and not always):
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

    def first_broken(self, poses: list[Pose3], stop: Callable[[], bool] | None = None,
                     inside: bool = True) -> int | None:
        """Index of the first segment ``si.checkMotion`` rejects (None: the path is valid).

        ``stop`` is polled between segments (and inside them unless ``inside=False``); SearchStopped when
        it fires."""
        for i, (p, q) in enumerate(zip(poses, poses[1:])):
            if stop is not None and stop():
                raise SearchStopped("stopped while checking the motions of a path")
            if not self.motion(p, q, stop if inside else None):
                return i
        return None

    def valid_prefix(self, poses: list[Pose3], stop: Callable[[], bool] | None = None,
                     extend: bool = True, inside: bool = True) -> Prefix:
        """The longest valid beginning of ``poses`` (it may end inside the first broken segment).

        ``extend=False``: the part inside the broken segment is left as ``Prefix.tail``, unchecked (the
        motion to it is checked in states of its own: a caller that may not need it saves the calls)."""
        if not poses or not self.valid(poses[0]):
            return Prefix([])
        i = self.first_broken(poses, stop, inside)
        if i is None:
            return Prefix(list(poses))
        keep = list(poses[: i + 1])
        p, q = poses[i], poses[i + 1]
        if self.discrete:  # the motion's own states, answered already by its scan
            n, j = self.scan(p, q)
            count, bad = n, j - 1

            def pt(k: int) -> Pose3:
                return self.state_of(p, q, k + 1, n)
        else:
            pts = self.along(p, q)
            count = len(pts)
            bad = next((k for k, x in enumerate(pts) if not self.valid(x)), None)
            pt = pts.__getitem__
        invalid = pt(bad) if bad is not None else None
        last = (bad if bad is not None else count) - 1
        if not extend:
            return Prefix(keep, i, invalid, pt(last) if last >= 0 else None)
        # a point before the first invalid state; a motion to it is checked in states of its own
        while last >= 0 and not self.motion(p, pt(last), stop if inside else None):
            last -= 1
        if last >= 0:
            keep.append(pt(last))
        return Prefix(keep, i, invalid)

    def extended(self, pre: Prefix) -> list[Pose3]:
        """``pre.poses`` with its tail, when the motion to the tail passes."""
        if pre.tail is None or not pre.poses or not self.motion(pre.poses[-1], pre.tail):
            return list(pre.poses)
        return list(pre.poses) + [pre.tail]

    def cut_at_goal(self, poses: list[Pose3], goal: Any, stop: Callable[[], bool] | None = None) -> list[Pose3] | None:
        """``poses`` up to the first state that satisfies ``goal`` (None when none does).

        ``poses`` is a valid path; the motion to the cut is new (checked in states of its own): when
        ``stop`` fires during it, the whole of ``poses`` is returned if its last state satisfies the goal.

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
                    try:
                        if x == q or self.motion(p, x, stop):
                            return list(poses[: i + 1]) + [x]
                    except SearchStopped:
                        if goal.isSatisfied(self.state(poses[-1])):
                            return list(poses)
                        raise
                    return list(poses[: i + 2])
        return None

    def nearest_to_goal(self, poses: list[Pose3], goal: Any,
                        stop: Callable[[], bool] | None = None) -> tuple[list[Pose3], float]:
        """A valid path's beginning that ends at its state nearest to the goal, and that distance (when
        ``stop`` fires during the motion to a state inside a segment, the path ends at the vertex before).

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
        try:
            ok = self.motion(poses[i], x, stop)
        except SearchStopped:
            ok = False
        if not ok:
            return list(poses[: i + 1]), float(dv[i])
        return list(poses[: i + 1]) + [x], float(d)
