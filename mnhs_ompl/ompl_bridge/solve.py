"""``solve_world``: plan one world with any OMPL-side planner and return a ``PlanOutcome`` (issue 4).

This is the OMPL path behind ``mnhs plan WORLD --planner rrtstar|prm|...`` and ``mnhs sim``: the same
SE2 problem, python-fcl checker and motion resolution as the benchmark. The OMPL status maps to the
outcome strings: EXACT -> "exact" only if the fcl checker's own segment test (``FclChecker.path_valid``,
independent of OMPL's motion validator) also accepts every segment, else "approximate"; APPROXIMATE ->
"approximate" (for RRT*-like planners a path that ends short of the goal; the message gives the gap);
INVALID_START / INVALID_GOAL / TIMEOUT / INFEASIBLE -> the same names. Start and goal are checked with
the fcl checker before any planner runs, so every planner reports bad endpoints the same way.

Time limit: the whole call returns within it (plus OMPL's own latency): the fcl scene is per-map work,
built once per world (``world_checker``); a sampling planner's path simplification takes its share of the
limit (a fifth, at most 1 s) and the planner the rest.

Waypoints are ``(x, y, yaw)`` in metres with yaw along travel (the heading of the segment that leaves
the point; the last point keeps the heading of the last segment). ``length`` is the planar length of
the final path, ``raw_length`` before ``PathSimplifier`` (sampling planners only, ``simplify=True``).

Seeding: ``seed`` sets OMPL's global seed, which only makes sampling deterministic when it is set before
the process creates its first OMPL random number generator (an OMPL rule), e.g. once per CLI call; it is
set once per process and ``extra["seed_applied"]`` says whether this call's seed is the one in force.
"""
from __future__ import annotations

import math
import time
import weakref
from typing import Any

import ompl.base as ob
import ompl.util as ou

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.ompl_bridge.baselines import (
    GRID,
    SAMPLING,
    check_planner_name,
    make_planner,
)
from mnhs_ompl.ompl_bridge.baselines import simplify as simplify_path
from mnhs_ompl.ompl_bridge.spaces import make_problem
from mnhs_ompl.collision import FclChecker
from mnhs_ompl.outcome import PlanOutcome
from mnhs_ompl.pathgeom import polyline_length, yaw_along

_STATUS = {
    ob.PlannerStatus.EXACT_SOLUTION: "exact",
    ob.PlannerStatus.APPROXIMATE_SOLUTION: "approximate",
    ob.PlannerStatus.INVALID_START: "invalid_start",
    ob.PlannerStatus.INVALID_GOAL: "invalid_goal",
    ob.PlannerStatus.TIMEOUT: "timeout",
    ob.PlannerStatus.INFEASIBLE: "infeasible",
}

_LEVELS = {"debug": ou.LOG_DEBUG, "info": ou.LOG_INFO, "warn": ou.LOG_WARN, "error": ou.LOG_ERROR,
           "none": ou.LOG_NONE}


def set_ompl_log_level(level: str = "warn") -> None:
    """OMPL prints Info lines on stdout; command-line front ends that print JSON should call this."""
    ou.setLogLevel(_LEVELS[level])


_seed_state: dict[str, int] = {}


def _seed_once(seed: int) -> bool:
    """Set OMPL's global seed the first time only (later calls would only log an OMPL error)."""
    if "seed" in _seed_state:
        return _seed_state["seed"] == seed
    ou.RNG.setSeed(seed)
    _seed_state["seed"] = seed
    return True


def endpoint_problem(world: Any, checker: FclChecker, which: str) -> str | None:
    """Why the world's start/goal is not a valid state (None when it is)."""
    p = world.start if which == "start" else world.goal
    x0, y0, x1, y1 = world.bounds
    if not (x0 <= p.x <= x1 and y0 <= p.y <= y1):
        return f"{which} ({p.x:g}, {p.y:g}) is outside the workspace [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]"
    if not checker.is_valid(p.x, p.y, p.yaw):
        if checker.border_distance(p.x, p.y, p.yaw) < 0:
            return f"{which} ({p.x:g}, {p.y:g}) is too close to the workspace border for the robot"
        return (f"{which} ({p.x:g}, {p.y:g}) is in collision "
                f"(robot footprint radius {checker.footprint_radius:g} m)")
    return None


def waypoints_along_travel(poses: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """Drop turn-in-place duplicates and give every point the heading of the segment leaving it."""
    pts: list[tuple[float, float]] = []
    for x, y, _ in poses:
        if not pts or math.hypot(x - pts[-1][0], y - pts[-1][1]) > 1e-9:
            pts.append((x, y))
    if len(pts) == 1:
        return [(pts[0][0], pts[0][1], poses[0][2])]
    return [(x, y, float(h)) for (x, y), h in zip(pts, yaw_along(pts))]


def _poses(path: Any) -> list[tuple[float, float, float]]:
    states = (path.getState(i) for i in range(path.getStateCount()))
    return [(s.getX(), s.getY(), s.getYaw()) for s in states]


_CHECKERS: "weakref.WeakKeyDictionary[Any, FclChecker]" = weakref.WeakKeyDictionary()


def world_checker(world: Any) -> FclChecker:
    """The fcl checker of ``world``, built once per world (per-map work like ``World.cspace``: thousands of
    obstacle boxes on a large grid world take a noticeable part of a short time limit to build)."""
    c = _CHECKERS.get(world)
    if c is None:
        c = FclChecker(world)
        _CHECKERS[world] = c
    return c


def solve_world(world: Any, planner: str, time_limit: float, seed: int | None = None, simplify: bool = True,
                **settings: Any) -> PlanOutcome:
    """Plan ``world`` with the named planner for at most ``time_limit`` seconds (see the module docstring)."""
    key = check_planner_name(planner)
    if not time_limit > 0:
        raise MnhsError(f"time limit must be positive, got {time_limit}")
    if seed is not None:
        extra_seed = _seed_once(int(seed))
    else:
        extra_seed = None
    checker = world_checker(world)
    for which in ("start", "goal"):
        problem = endpoint_problem(world, checker, which)
        if problem is not None:
            return PlanOutcome(status=f"invalid_{which}", planner=key, message=problem)
    ss = make_problem(world, checker)
    si = ss.getSpaceInformation()
    p = make_planner(key, si, world=world if key in GRID else None, **settings)
    ss.setPlanner(p)
    # the simplifier runs inside the time limit (issue 15: a limit is a promise): a sampling planner gets
    # the limit minus the simplifier's share (a fifth, at most 1 s), and the simplifier what is left
    share = min(1.0, 0.2 * float(time_limit)) if simplify and key in SAMPLING else 0.0
    t0 = time.perf_counter()
    st = ss.solve(float(time_limit) - share)
    wall = time.perf_counter() - t0
    kind = st.getStatus()
    name = p.getName()
    extra: dict[str, Any] = {"ompl_status": st.asString(), "planner_key": key, "wall_s": wall}
    if extra_seed is not None:
        extra["seed_applied"] = extra_seed
    status = _STATUS.get(kind)
    info = getattr(p, "last_info", {})
    if status is None:
        raise MnhsError(f"{name}: OMPL status {st.asString()!r} {info.get('message', '')}".strip())
    outcome = PlanOutcome(status=status, planner=name, time_s=float(ss.getLastPlanComputationTime()),
                          message=str(info.get("message", "")), extra=extra)
    res = getattr(p, "last_result", None)
    gens = getattr(res, "generations", None)
    if gens:
        outcome.generations = [t.to_json(world.resolution) for t in gens]
        extra["result"] = res
    if not ss.haveSolutionPath() or status not in ("exact", "approximate"):
        if status == "timeout" and not outcome.message:
            outcome.message = f"no path within {time_limit:g} s"
        return outcome
    # the simplifier's budget comes out of what the time limit leaves (issue 15: a limit is a promise)
    left = float(time_limit) - wall
    _add_path(outcome, ss, world, checker, key, left if simplify and left > 0.005 else None)
    return outcome


def _add_path(outcome: PlanOutcome, ss: Any, world: Any, checker: FclChecker, key: str,
              simplify_limit: float | None) -> None:
    """The solution path into ``outcome``: simplified (exact sampling-planner paths, when
    ``simplify_limit`` is given), its lengths and goal gap, and the fcl segment check of an exact path."""
    status, extra = outcome.status, outcome.extra
    path = ss.getSolutionPath()
    poses = _poses(path)
    outcome.raw_length = polyline_length(poses)
    if simplify_limit is not None and key in SAMPLING and status == "exact":
        t1 = time.perf_counter()
        simplify_path(ss.getSpaceInformation(), path, min(1.0, simplify_limit))
        extra["simplify_s"] = time.perf_counter() - t1
        poses = _poses(path)
    outcome.waypoints = waypoints_along_travel(poses)
    outcome.length = polyline_length(outcome.waypoints)
    g = world.goal
    gap = math.hypot(poses[-1][0] - g.x, poses[-1][1] - g.y)
    extra["goal_gap_m"] = gap
    if status == "approximate" and key in SAMPLING and not outcome.message:
        outcome.message = f"best path so far ends {gap:.3g} m short of the goal"
    if status == "exact" and not checker.path_valid(poses):
        outcome.status = "approximate"
        outcome.message = "OMPL accepted the path but the fcl segment check rejects part of it"
