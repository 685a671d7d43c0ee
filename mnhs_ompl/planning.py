"""plan_world: one call from a World to a PlanOutcome, for every planner the project offers.

Planner names are ``mnhs_ompl.registry``'s. The grid planners (``hmnhs``, ``mnhs``, ``astar``) run the
search core directly on the world's C-space grid; the OMPL planners (``rrtstar``, ``prm``, ...) go through
``mnhs_ompl.ompl_bridge`` with the python-fcl validity checker. The time limit becomes a stop callback
for the core (checked between expansion budgets), and OMPL's termination condition for OMPL planners.
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from mnhs_ompl.cspace import CSpaceGrid, check_endpoints
from mnhs_ompl.errors import InvalidEndpointError, MnhsError, NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, Preparation, hmnhs
from mnhs_ompl.hierarchy import prepare as prepare_grid
from mnhs_ompl.hierarchy import warm_up as _warm_up_hmnhs
from mnhs_ompl.hierarchy.corridor import TEST_SLICE
from mnhs_ompl.outcome import PlanOutcome, Waypoints
from mnhs_ompl.parallel_compile import finish as finish_path_kernels
from mnhs_ompl.parallel_compile import start_path_kernels
from mnhs_ompl.pathgeom import (first_blocked, polyline_free_in_slices, polyline_length, shorten_in_slices,
                                yaw_along)
from mnhs_ompl.registry import GRID_PLANNERS, planner_key
from mnhs_ompl.search.astar import grid_astar
from mnhs_ompl.search.mnhs import mnhs_grid

if TYPE_CHECKING:  # annotations only: warm_up runs where shapely is not installed (setup.py's build)
    from mnhs_ompl.worlds.model import World


def _deadline(time_limit: float | None):
    if time_limit is None:
        return None
    end = time.perf_counter() + float(time_limit)
    return lambda: time.perf_counter() >= end


def _waypoints(grid, path_uv: np.ndarray) -> Waypoints:
    xs, ys = grid.from_units(path_uv[:, 0], path_uv[:, 1])
    # one (n, 3) array: a list of tuples of a maze's 1.7 x 10^5 waypoints cost 60-160 ms of CPU after
    # the planner had returned inside its time limit (issue 15)
    return Waypoints(np.column_stack(np.broadcast_arrays(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float),
                                                         yaw_along(path_uv))))


def grid_params(params: HMNHSParams | None = None, **settings: Any) -> HMNHSParams:
    """``params`` (default ``HMNHSParams()``) with ``settings`` (its field names) replaced; an unknown
    setting is a one-line ``MnhsError``, a bad value HMNHSParams' own ``ValueError``."""
    base = params if params is not None else HMNHSParams()
    try:
        return replace(base, **settings) if settings else base
    except TypeError:
        known = ", ".join(HMNHSParams.__dataclass_fields__)
        raise MnhsError(f"unknown grid planner setting in {sorted(settings)} (known: {known})") from None


def plan_world(world: World, planner: str = "hmnhs", *, time_limit: float | None = 10.0,
               params: HMNHSParams | None = None, seed: int | None = None, quiet_ompl: bool = True,
               **settings: Any) -> PlanOutcome:
    """Plan on ``world`` with ``planner`` (a ``mnhs_ompl.registry`` name); never raises for planning
    failures, only for bad arguments. Grid planners take ``params`` and HMNHSParams fields as
    ``settings`` (``alpha``, ``beta``, ``chunk``, ...; ``mnhs`` uses ``alpha``); OMPL planners take their
    own settings (``goal_bias=0.1``) and ``seed``."""
    key = planner_key(planner)
    if time_limit is not None and not time_limit > 0:
        raise MnhsError(f"time limit must be positive, got {time_limit}")
    if key not in GRID_PLANNERS:
        from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level, solve_world

        if quiet_ompl:
            set_ompl_log_level("warn")  # OMPL's Info lines go to stdout and would mix into JSON output
        return solve_world(world, key, time_limit=time_limit or 10.0, seed=seed, **settings)
    t0 = time.perf_counter()
    grid = world.cspace
    out = plan_grid(grid, grid.to_units(*world.start.xy), grid.to_units(*world.goal.xy), key,
                    time_limit=time_limit, params=params, **settings)
    if out.status != "infeasible":
        return out
    # the conservative grid may close a gap the robot fits through: refine before saying so
    from mnhs_ompl.refinement import refine_infeasible

    def left() -> float:
        return float("inf") if time_limit is None else time_limit - (time.perf_counter() - t0)

    def again(w: World, seconds: float) -> PlanOutcome:
        g = w.cspace
        return plan_grid(g, g.to_units(*w.start.xy), g.to_units(*w.goal.xy), key,
                         time_limit=None if seconds == float("inf") else seconds, params=params, **settings)

    out = refine_infeasible(world, out, again, left)
    out.time_s = time.perf_counter() - t0
    return out


_warm: set[str] = set()


def _warm_hmnhs(p: HMNHSParams | None) -> None:
    """``hierarchy.warm_up``; on a cold cache a second process compiles the path kernels meanwhile."""
    start_path_kernels()
    try:
        _warm_up_hmnhs(p)
    finally:
        finish_path_kernels()


def warm_up(planners: tuple[str, ...] = GRID_PLANNERS) -> None:
    """Load (or, on a cold cache, compile) the kernels of the given grid planners, once per process.

    HMNHS's (``hierarchy.warm_up``); unit-grid A* and flat MNHS with the line-of-sight shortening and
    the exact segment test, on a small grid: front ends and benchmarks call it before they time a
    query, so no timed query carries compilation (issue 11: the first A* query of ``mnhs movingai``
    used to carry ~5 s of it). Only the planners asked for: a cold cache compiles only what a command
    uses (issue 15: ``mnhs plan --planner astar`` need not compile HMNHS).
    """
    for key in planners:
        if key in _warm:
            continue
        if key == "hmnhs":
            _warm_hmnhs(None)
        else:
            b = np.zeros((16, 16), bool)
            b[2:14, 7] = True
            # a never-firing stop: the sliced shortening and check a timed query runs
            _unit_outcome(CSpaceGrid(b), (1.5, 1.5), (14.5, 14.5), key, 2, lambda: False, key, time.perf_counter())
        _warm.add(key)
    # a stopped plan's unverified answer is cut to its valid prefix inside the time limit
    valid_prefix(np.zeros((4, 4), bool), np.array([[0.5, 0.5], [3.5, 3.5]]))


def prepare(map_: CSpaceGrid | World, planner: str = "hmnhs", *, time_limit: float | None = None,
            params: HMNHSParams | None = None, **settings: Any) -> Preparation:
    """Prepare a map for the queries of a grid planner, once, before them: load its kernels (not
    timed), then build what every query on the map shares (``hierarchy.prepare``: HMNHS's component
    map and per-grid search arrays; A* and flat MNHS have nothing to prepare). ``map_`` is a C-space
    grid or a World (its ``cspace``, which ``plan_world`` plans on). Returns what was built;
    ``stopped`` when ``time_limit`` ran out first (the part built is kept and the next ``prepare`` or
    query goes on from it). Settings as ``plan_grid``'s: prepare with the ones the queries use."""
    key = planner_key(planner)
    if key not in GRID_PLANNERS:
        raise MnhsError(f"{planner!r} is not a grid planner: nothing to prepare (the OMPL planners HMNHS, MNHS "
                        f"and GridAStar prepare their world in setup())")
    if time_limit is not None and not time_limit > 0:
        raise MnhsError(f"time limit must be positive, got {time_limit}")
    from mnhs_ompl.worlds.model import World  # not at the top: setup.py imports warm_up without shapely

    grid = map_.cspace if isinstance(map_, World) else map_
    p = grid_params(params, **settings)
    if key != "hmnhs":
        warm_up((key,))
        return Preparation(0.0, False)
    _warm_hmnhs(p)
    stop = _deadline(time_limit)
    t0 = time.perf_counter()
    try:
        prep = prepare_grid(grid, p, stop=stop)
    except SearchStopped:
        return Preparation(time.perf_counter() - t0, False, stopped=True)
    return prep


def plan_grid(grid, start_uv, goal_uv, planner: str = "hmnhs", *, time_limit: float | None = 10.0,
              params: HMNHSParams | None = None, **settings: Any) -> PlanOutcome:
    """Grid planners on a C-space grid; start/goal in grid units; waypoints in world units."""
    key = planner_key(planner)
    if key not in GRID_PLANNERS:
        raise MnhsError(f"{planner!r} is not a grid planner (grid planners: {', '.join(GRID_PLANNERS)})")
    p = grid_params(params, **settings)
    start = (float(start_uv[0]), float(start_uv[1]))
    goal = (float(goal_uv[0]), float(goal_uv[1]))
    if key == "hmnhs":  # kernel loading/compiling happens before the time limit starts
        _warm_hmnhs(p)  # only the engine and settings this query runs (a cold cache compiles less)
    else:
        warm_up((key,))
    stop = _deadline(time_limit)
    t0 = time.perf_counter()
    name = {"hmnhs": f"hmnhs[{p.tag()}]", "mnhs": f"mnhs[a{p.alpha}]"}.get(key, key)
    try:
        if key == "hmnhs":
            return _hmnhs_outcome(grid, start, goal, p, stop, name, t0)
        return _unit_outcome(grid, start, goal, key, p.alpha, stop, name, t0)
    except InvalidEndpointError as e:
        return PlanOutcome(status=f"invalid_{e.which}", planner=name, time_s=time.perf_counter() - t0, message=str(e))
    except NoPathError as e:
        return PlanOutcome(status="infeasible", planner=name, time_s=time.perf_counter() - t0, message=str(e))
    except SearchStopped as e:
        return PlanOutcome(status="timeout", planner=name, time_s=time.perf_counter() - t0, message=str(e))


def valid_prefix(blocked: np.ndarray, pts) -> np.ndarray:
    """The longest prefix of a polyline (grid units) whose every segment passes the exact segment test:
    what an unverified answer may still honestly offer as an approximate (valid, short) path."""
    pts = np.asarray(pts, dtype=float)
    if len(pts) < 2:
        return pts
    i = first_blocked(blocked, pts)  # one kernel call: a prefix of 10^5 points costs milliseconds
    return pts if i < 0 else pts[:i + 1]


def _status_and_path(grid, path_uv: np.ndarray, certain: bool, stopped: bool,
                     valid_short: bool = False) -> tuple[str, np.ndarray, str]:
    """A status is a promise: "exact" = the whole path passes the exact test; "approximate" = a valid path
    that stops short of the goal (the valid prefix of an unverified path, or ``valid_short``: a path
    valid by construction that stops short); "timeout" = nothing valid."""
    if certain:
        return "exact", path_uv, ""
    prefix = path_uv if valid_short else valid_prefix(grid.blocked, path_uv)
    if len(prefix) >= 2 or not stopped:
        gap = float(np.hypot(*(path_uv[-1] - prefix[-1]))) * grid.resolution
        return "approximate", prefix, (f"; returned: its valid prefix of {len(prefix)} waypoints, ending "
                                       f"{gap:.3f} from the goal")
    return "timeout", prefix, "; no valid prefix to return"


def _hmnhs_outcome(grid, start, goal, p: HMNHSParams, stop, name: str, t0: float) -> PlanOutcome:
    res = hmnhs(grid, start, goal, p, stop=stop)
    r = grid.resolution
    status, path, note = _status_and_path(grid, np.asarray(res.path_uv, dtype=float), res.certain, res.stopped,
                                          res.valid_short)
    return PlanOutcome(status=status, planner=name,
                       waypoints=_waypoints(grid, path), length=polyline_length(path) * r,
                       raw_length=res.raw_length * r, time_s=time.perf_counter() - t0,
                       generations=[t.to_json(r) for t in res.generations], message=_hmnhs_message(res) + note,
                       extra={"result": res, "time_to_first_s": res.time_to_first_s, "expanded": res.expanded,
                              "final": res.certain and not res.stopped})


def _hmnhs_message(res) -> str:
    """What the answer is, when it is not simply the final, verified path."""
    last = len(res.generations)
    if res.stopped:
        head = f"stopped after generation {last} before the path was final"
        if res.certain:
            return (f"{head}; the best verified path so far (generation {res.from_generation}), "
                    "collision-free, not final")
        if res.valid_short:
            return f"{head}; the collision-free cell path of generation {last} to the cell nearest the goal it reached"
        return f"{head}; no generation's path is verified: the raw path of generation {last}, not collision-free"
    if not res.certain:
        return (f"the final path (generation {last}) fails the exact segment test (it crosses a blocked cell "
                "or cuts a corner) and no earlier generation's path passes it: not collision-free")
    if res.from_generation and res.from_generation != last:
        return f"the final path fails the exact segment test; the verified path of generation {res.from_generation}"
    return ""


def _unit_outcome(grid, start, goal, key: str, alpha: int, stop, name: str, t0: float) -> PlanOutcome:
    """A* or flat MNHS on the unit grid, then the line-of-sight shortening when it stays free."""
    sc, gc = check_endpoints(grid, start, goal)
    if key == "astar":
        r = grid_astar(grid.blocked, sc, gc, stop=stop)
    else:
        r = mnhs_grid(grid, sc, gc, alpha=alpha, stop=stop)
    cells_path = np.asarray(r.cells, dtype=float)
    raw = np.vstack([[start], cells_path[1:-1] + 0.5, [goal]]) if len(cells_path) > 1 else np.array([start, goal])
    # the shortening and its exact check walk O(path) cells (~0.8 s on a 4000^2 maze's A* path): in
    # slices under stop(). Out of time after the search or inside them: the cell path as found. Every step
    # joins two free cells that share an edge, or a corner with both edge neighbours free (no corner
    # cutting), so it stays inside free cells: valid without the check (issue 15)
    go = stop if stop is not None else (lambda: False)
    final = None if go() else shorten_in_slices(grid.blocked, raw, go, TEST_SLICE)
    ok = None if final is None else polyline_free_in_slices(grid.blocked, final, go, TEST_SLICE)
    if ok is False:
        final = raw
        ok = polyline_free_in_slices(grid.blocked, raw, go, TEST_SLICE)
    if ok is None:
        final, ok = raw, True
    res_m = grid.resolution
    status, final, _ = _status_and_path(grid, final, ok, stop is not None and stop())
    return PlanOutcome(status=status, planner=name,
                       waypoints=_waypoints(grid, final), length=polyline_length(final) * res_m,
                       raw_length=polyline_length(raw) * res_m, time_s=time.perf_counter() - t0,
                       extra={"expanded": int(r.expanded)})
