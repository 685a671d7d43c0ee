"""Goal targets for a grid search from any OMPL goal (issue 12, "The OMPL API as users call it").

A grid search needs goal *points*; OMPL goals are regions. ``goal_targets`` turns each kind into a few
valid target poses, without ever creating binding wrappers that own OMPL's states:

- ``GoalState`` / ``GoalStates``: their states;
- ``GoalSampleableRegion`` (e.g. a Python subclass with ``sampleGoal``): up to ``max_samples`` samples;
- any other ``GoalRegion`` (only ``distanceGoal`` / ``isSatisfied``, not sampleable): ``distanceGoal`` on
  the centres of a ``lattice`` x ``lattice`` grid of cells over the bounds, then a pattern search from
  the best centres down to a fraction of a cell; a target is a valid state that ``isSatisfied`` accepts.

The threshold of a region is honoured by the planner after the search (``verify.PathVerifier.cut_at_goal``
ends the path at the first state that satisfies the goal), so a target is where the search aims, not
necessarily where the path ends.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob

from mnhs_ompl.ompl_bridge.spaces import new_state, planar_bounds, pose_getter, state_setter

Pose3 = tuple[float, float, float]


def goal_targets(si: ob.SpaceInformation, goal: Any, start: Pose3, *, max_samples: int = 8,
                 lattice: int = 32, stop: Callable[[], bool] | None = None) -> list[Pose3] | None:
    """Valid target poses for ``goal`` (nearest to ``start`` first); None for a goal that is not a region."""
    space = si.getStateSpace()
    get = pose_getter(space)

    def valid(p: Pose3) -> bool:
        s = new_state(space, *p)
        return bool(si.satisfiesBounds(s) and si.isValid(s))

    if isinstance(goal, ob.GoalStates):
        poses = [get(goal.getState(i)) for i in range(goal.getStateCount())]
    elif isinstance(goal, ob.GoalState):
        poses = [get(goal.getState())]
    elif isinstance(goal, ob.GoalSampleableRegion):
        n = min(int(goal.maxSampleCount()), max_samples)
        st = space.allocState()
        poses = []
        for _ in range(max(n, 0)):
            goal.sampleGoal(st)
            poses.append(get(st))
    elif isinstance(goal, ob.GoalRegion):
        poses = _search_region(si, goal, start, lattice, max_samples, stop)
    else:
        return None
    poses = [p for p in poses if valid(p)]
    poses.sort(key=lambda p: (p[0] - start[0]) ** 2 + (p[1] - start[1]) ** 2)
    return poses


def _search_region(si: Any, goal: Any, start: Pose3, lattice: int, keep: int,
                   stop: Callable[[], bool] | None) -> list[Pose3]:
    space = si.getStateSpace()
    x0, y0, x1, y1 = planar_bounds(space)
    hx, hy = (x1 - x0) / lattice, (y1 - y0) / lattice
    st = space.allocState()
    put = state_setter(space)
    yaw = start[2]

    def dist(x: float, y: float) -> float:
        put(st, x, y, yaw)
        return float(goal.distanceGoal(st))

    def ok(x: float, y: float) -> bool:
        put(st, x, y, yaw)
        return bool(goal.isSatisfied(st) and si.satisfiesBounds(st) and si.isValid(st))

    xs = x0 + (np.arange(lattice) + 0.5) * hx
    ys = y0 + (np.arange(lattice) + 0.5) * hy
    d = np.array([[dist(float(x), float(y)) for x in xs] for y in ys])
    order = np.argsort(d, axis=None)
    found: list[Pose3] = []
    for k in order[: 4 * keep]:
        if stop is not None and stop():
            break
        j, i = divmod(int(k), lattice)
        x, y = float(xs[i]), float(ys[j])
        if not ok(x, y):
            x, y = _pattern_search(dist, ok, x, y, hx, hy, (x0, y0, x1, y1))
        if ok(x, y):
            found.append((x, y, yaw))
            if len(found) >= keep:
                break
    return found


def _pattern_search(dist, ok, x: float, y: float, hx: float, hy: float, b) -> tuple[float, float]:
    """Compass search on ``distanceGoal`` from (x, y), steps halving from one lattice cell to 1/64."""
    best = dist(x, y)
    sx, sy = hx, hy
    for _ in range(7):
        moved = True
        while moved:
            moved = False
            for dx, dy in ((sx, 0.0), (-sx, 0.0), (0.0, sy), (0.0, -sy)):
                nx, ny = min(max(x + dx, b[0]), b[2]), min(max(y + dy, b[1]), b[3])
                v = dist(nx, ny)
                if v < best:
                    best, x, y, moved = v, nx, ny, True
                    if ok(x, y):
                        return x, y
        sx, sy = sx / 2, sy / 2
    return x, y
