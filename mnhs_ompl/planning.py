"""plan_world: one call from a World to a PlanOutcome, for every planner the project offers.

The grid planners (``hmnhs``, ``mnhs``, ``astar``) run the search core directly on the world's C-space
grid; the OMPL planners (``rrtstar``, ``prm``, ``rrtconnect``, ``bitstar``, ...) go through
``mnhs_ompl.ompl_bridge`` with the python-fcl validity checker. The time limit becomes a stop callback
for the core (checked between expansion budgets), and OMPL's termination condition for OMPL planners.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from mnhs_ompl.cspace import check_endpoints
from mnhs_ompl.errors import InvalidEndpointError, MnhsError, NoPathError
from mnhs_ompl.outcome import PlanOutcome
from mnhs_ompl.paths import polyline_free, polyline_length, shorten, yaw_along
from mnhs_ompl.worlds.model import World

GRID_PLANNERS = ("hmnhs", "mnhs", "astar")
OMPL_PLANNERS = ("rrtstar", "prm", "prmstar", "rrtconnect", "bitstar", "informedrrtstar", "fmt", "kpiece")


def _deadline(time_limit: float | None):
    if time_limit is None:
        return None
    end = time.perf_counter() + float(time_limit)
    return lambda: time.perf_counter() >= end


def _waypoints(grid, path_uv: np.ndarray) -> list[tuple[float, float, float]]:
    xs, ys = grid.from_units(path_uv[:, 0], path_uv[:, 1])
    yaw = yaw_along(path_uv)
    return [(float(x), float(y), float(a)) for x, y, a in zip(xs, ys, yaw)]


def generations_json(r: float, traces) -> list[dict[str, Any]]:
    """Per-generation summaries for JSON (``mnhs plan --json``): lengths in world units."""
    return [{"index": t.index, "length": t.length * r, "fitness": t.fitness, "grayness": t.grayness,
             "leaves": t.leaves, "passed": t.passed, "time_s": t.time_s} for t in traces]


def plan_world(world: World, planner: str = "hmnhs", *, time_limit: float | None = 10.0, alpha: int = 5,
               beta: int = 10, chunk: int = 50, seed: int | None = None, record_leaves: bool = False,
               params=None, quiet_ompl: bool = True, **settings: Any) -> PlanOutcome:
    """Plan on ``world`` with ``planner``; never raises for planning failures, only for bad arguments."""
    planner = planner.lower()
    if time_limit is not None and not time_limit > 0:
        raise MnhsError(f"time limit must be positive, got {time_limit}")
    if planner in OMPL_PLANNERS:
        from mnhs_ompl.ompl_bridge.run import set_ompl_log_level, solve_world

        if quiet_ompl:
            set_ompl_log_level("warn")  # OMPL's Info lines go to stdout and would mix into JSON output
        return solve_world(world, planner, time_limit=time_limit or 10.0, seed=seed, **settings)
    grid = world.cspace
    out = plan_grid(grid, grid.to_units(*world.start.xy), grid.to_units(*world.goal.xy), planner,
                    time_limit=time_limit, alpha=alpha, beta=beta, chunk=chunk, record_leaves=record_leaves,
                    params=params, **settings)
    return out


def plan_grid(grid, start_uv, goal_uv, planner: str = "hmnhs", *, time_limit: float | None = 10.0,
              alpha: int = 5, beta: int = 10, chunk: int = 50, record_leaves: bool = False, params=None,
              **settings: Any) -> PlanOutcome:
    """Grid planners on a C-space grid; start/goal in grid units; waypoints in world units."""
    planner = planner.lower()
    if planner not in GRID_PLANNERS:
        raise MnhsError(f"unknown planner {planner!r}; expected one of {', '.join(GRID_PLANNERS + OMPL_PLANNERS)}")
    start = (float(start_uv[0]), float(start_uv[1]))
    goal = (float(goal_uv[0]), float(goal_uv[1]))
    from mnhs_ompl.hierarchy import warm_up

    warm_up()  # kernel loading/compiling happens before the time limit starts
    stop = _deadline(time_limit)
    t0 = time.perf_counter()
    name = planner
    res_m = grid.resolution
    try:
        if planner == "hmnhs":
            from mnhs_ompl.hierarchy import HMNHSParams, hmnhs

            p = params or HMNHSParams(alpha=alpha, beta=beta, chunk=chunk, record_leaves=record_leaves, **settings)
            name = f"hmnhs[{p.tag()}]"
            res = hmnhs(grid, start, goal, p, stop=stop)
            status = "exact" if res.certain else "approximate"
            return PlanOutcome(status=status, planner=name, waypoints=_waypoints(grid, res.path_uv),
                               length=res.length * res_m, raw_length=res.raw_length * res_m,
                               time_s=time.perf_counter() - t0, generations=generations_json(res_m, res.generations),
                               message="" if res.certain else "stopped before the path was final; not verified",
                               extra={"result": res, "time_to_first_s": res.time_to_first_s,
                                      "expanded": res.expanded})
        name = f"mnhs[a{alpha}]" if planner == "mnhs" else "astar"
        cells_path, expanded = _unit_search(grid, start, goal, planner, alpha, stop)
        raw = np.vstack([[start], cells_path[1:-1] + 0.5, [goal]]) if len(cells_path) > 1 else np.array([start, goal])
        final = shorten(grid.blocked, raw)
        ok = polyline_free(grid.blocked, final)
        if not ok:
            final = raw
            ok = polyline_free(grid.blocked, raw)
        return PlanOutcome(status="exact" if ok else "approximate", planner=name,
                           waypoints=_waypoints(grid, final), length=polyline_length(final) * res_m,
                           raw_length=polyline_length(raw) * res_m, time_s=time.perf_counter() - t0,
                           extra={"expanded": expanded})
    except InvalidEndpointError as e:
        return PlanOutcome(status=f"invalid_{e.which}", planner=name, time_s=time.perf_counter() - t0, message=str(e))
    except NoPathError as e:
        return PlanOutcome(status="infeasible", planner=name, time_s=time.perf_counter() - t0, message=str(e))
    except _stopped_types() as e:
        return PlanOutcome(status="timeout", planner=name, time_s=time.perf_counter() - t0, message=str(e))


def _stopped_types():
    from mnhs_ompl.search.mnhs import SearchStopped

    return (SearchStopped,)


def _unit_search(grid, start, goal, planner, alpha, stop):
    sc, gc = check_endpoints(grid, start, goal)
    if planner == "astar":
        from mnhs_ompl.search.astar import grid_astar

        r = grid_astar(grid.blocked, sc, gc)
    else:
        from mnhs_ompl.search.mnhs import mnhs_grid

        r = mnhs_grid(grid.blocked, sc, gc, alpha=alpha, stop=stop)
    return np.asarray(r.cells, dtype=float), int(r.expanded)
