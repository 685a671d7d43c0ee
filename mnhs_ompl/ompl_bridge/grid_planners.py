"""Grid planners (HMNHS, flat MNHS, grid A*) as OMPL planners over SE2 (issue 4, "The planner").

``GridPlanner(ob.Planner)`` adapts a pure grid search function to OMPL: it reads every start and the goal
(a state, a set of states, or any region it can sample) from the problem definition, converts them to
grid units, runs the search on the cell map source, and adds an ``og.PathGeometric`` of SE2 states whose
yaw follows the direction of travel (turn in place, then drive). The search contract::

    search(grid: CSpaceGrid, start_uv: (u, v), goal_uv: (u, v), stop: () -> bool) -> result
        result.path_uv  k x 2 float array in grid units, start to goal
                        (or result.cells, k x 2 int (ix, iy), read as cell centres)
        result.certain  True when the core verified it collision-free on the C-space grid
        optional: result.generations (list of dicts, per generation), result.length
    raises mnhs_ompl.errors.NoPathError                  proved: no path at the unit resolution
           mnhs_ompl.errors.InvalidEndpointError(which)  which in {"start", "goal"}
           SearchStopped                                 ``stop()`` fired before any path was found

``stop`` is the OMPL termination condition as a zero-argument callable; the search checks it between
expansions and, when it fires with a path in hand, returns that best-so-far path (``certain=False``).

Statuses: EXACT_SOLUTION only when ``si.checkMotion`` accepts every segment of the path;
APPROXIMATE_SOLUTION (with an OMPL warning in the log) for a path that did not pass that check;
INVALID_START / INVALID_GOAL when no start / goal is valid (OMPL checker, bounds, or the core's
verdict on the grid); TIMEOUT when the condition fired before any path; INFEASIBLE only when the search
proved that no path exists for every start/goal pair; CRASH (with an OMPL error) when the search raised
anything else (a bug).

Cell map source: (a) ``world=`` -> ``world.cspace``; (b) ``grid=`` -> that grid; (c) otherwise a
``LazyValidityGrid`` read from the space information's own validity checker. The grid is made in
``setup()`` and kept across ``clear()``: ``world.cspace`` is rasterised there, outside the timed solve;
a lazy grid evaluates cells when the search first reads them, i.e. inside the first solve (under
Benchmark: in the first run only; 1000 x 1000 cells cost about 1 s through a plain Python checker,
``benchmarks/lazy_grid_cost.py``).

Deliberate choices where the issue is silent: several start/goal pairs are searched in order of
straight-line distance and the first verified path is kept; a start or goal that is valid for OMPL but
lies in a blocked cell of the (conservative) C-space grid is moved to the nearest free cell centre within
``snap_cells`` cells that ``si.checkMotion`` connects to it, and that connecting segment is part of the
path. OMPL's ``getPlannerData`` cannot be overridden from Python with these bindings (see ``spaces``);
``planner_data()`` returns the same information as an ``ob.PlannerData`` built in Python.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.util as ou

from mnhs_ompl.errors import InvalidEndpointError, MnhsError, NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.ompl_bridge.lazygrid import DEFAULT_SAMPLES, LazyValidityGrid
from mnhs_ompl.ompl_bridge.spaces import pin, se2_state, start_states
from mnhs_ompl.search.astar import grid_astar
from mnhs_ompl.search.mnhs import mnhs_grid

SearchFn = Callable[..., Any]
Pose3 = tuple[float, float, float]

_S = ob.PlannerStatus


def _status(kind: Any) -> ob.PlannerStatus:
    # a bare enum raises std::bad_cast in SimpleSetup.solve (STACK-NOTES)
    return ob.PlannerStatus(kind)


def drop_collinear(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The same polyline without repeated points and without interior points of straight runs."""
    out: list[tuple[float, float]] = []
    for p in points:
        if out and math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) <= 1e-12:
            continue
        if len(out) >= 2:
            (ax, ay), (bx, by) = out[-2], out[-1]
            cross = (bx - ax) * (p[1] - by) - (by - ay) * (p[0] - bx)
            dot = (bx - ax) * (p[0] - bx) + (by - ay) * (p[1] - by)
            scale = math.hypot(bx - ax, by - ay) * math.hypot(p[0] - bx, p[1] - by)
            if abs(cross) <= 1e-12 * max(1.0, scale) and dot > 0:
                out[-1] = p
                continue
        out.append(p)
    return out


def turn_and_drive(points: list[tuple[float, float]], start_yaw: float, goal_yaw: float) -> list[Pose3]:
    """SE2 poses of a polyline: start yaw, turn to the first heading, drive, turn, ..., goal yaw."""
    x, y = points[0]
    out: list[Pose3] = [(x, y, start_yaw)]
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        if math.hypot(bx - ax, by - ay) <= 1e-12:
            continue
        h = math.atan2(by - ay, bx - ax)
        if abs(math.remainder(h - out[-1][2], 2 * math.pi)) > 1e-12:
            out.append((ax, ay, h))
        out.append((bx, by, h))
    gx, gy = points[-1]
    if abs(math.remainder(goal_yaw - out[-1][2], 2 * math.pi)) > 1e-12 or len(out) == 1:
        out.append((gx, gy, goal_yaw))
    return out


class GridPlanner(ob.Planner):
    """An OMPL planner that runs a grid search function (see the module docstring for the contract)."""

    def __init__(self, si: ob.SpaceInformation, search: SearchFn | None = None, *, name: str = "GridPlanner",
                 world: Any = None, grid: Any = None, resolution: float | None = None, max_cells: int = 1000,
                 samples: int = DEFAULT_SAMPLES, max_goal_samples: int = 8, snap_cells: int = 3):
        super().__init__(si, name)
        space = si.getStateSpace()
        if not isinstance(space, ob.SE2StateSpace):
            raise TypeError(f"{name} plans over ob.SE2StateSpace, got {type(space).__name__}")
        if world is not None and resolution is not None and abs(resolution - world.resolution) > 1e-12:
            raise ValueError(f"resolution {resolution} differs from the world's {world.resolution}; "
                             "the world-backed grid has the world's resolution")
        self._si = si
        self._search = search
        self.world = world
        self._grid = grid
        self.resolution = resolution
        self.max_cells = max_cells
        self.samples = samples
        self.max_goal_samples = max_goal_samples
        self.snap_cells = snap_cells
        #: the last search result (``None`` before the first solve or after ``clear``)
        self.last_result: Any = None
        #: what the last solve did: status, message, times, search calls
        self.last_info: dict[str, Any] = {}

    # -- overridable ---------------------------------------------------------------------------------
    def run_search(self, grid: Any, start_uv: tuple[float, float], goal_uv: tuple[float, float],
                   stop: Callable[[], bool]) -> Any:
        """Call the search function; subclasses call the core here."""
        if self._search is None:
            raise MnhsError(f"{self.getName()}: no search function")
        return self._search(grid, start_uv, goal_uv, stop)

    # -- OMPL interface ------------------------------------------------------------------------------
    def setup(self) -> None:
        super().setup()
        self.cell_source()
        from mnhs_ompl.hierarchy import warm_up

        warm_up()  # SimpleSetup runs setup() before it starts the time limit: compiling is not planning

    def clear(self) -> None:
        super().clear()
        self.last_result = None
        self.last_info = {}

    def cell_source(self) -> Any:
        """The grid the search runs on (built once; kept across ``clear``)."""
        if self._grid is None:
            if self.world is not None:
                self._grid = self.world.cspace
            else:
                self._grid = LazyValidityGrid.from_space_information(
                    self._si, resolution=self.resolution, max_cells=self.max_cells, samples=self.samples)
        return self._grid

    def solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        t0 = time.perf_counter()
        try:
            kind, msg = self._solve(ptc)
        except Exception as e:  # never let a Python exception cross into OMPL's C++ (it would abort)
            kind, msg = _S.CRASH, f"{type(e).__name__}: {e}"
            ou.OMPL_ERROR(f"{self.getName()}: {msg}")
        self.last_info.update(status=getattr(kind, "name", str(kind)), message=msg,
                              time_s=time.perf_counter() - t0)
        return _status(kind)

    # -- implementation -------------------------------------------------------------------------------
    def _valid(self, pose: Pose3) -> bool:
        s = se2_state(self._si.getStateSpace(), *pose)
        return bool(self._si.satisfiesBounds(s) and self._si.isValid(s))

    def _goal_poses(self, goal: Any) -> list[Pose3] | None:
        if isinstance(goal, ob.GoalStates):
            return [_pose(pin(goal.getState(i))) for i in range(goal.getStateCount())]
        if isinstance(goal, ob.GoalState):
            return [_pose(pin(goal.getState()))]
        if isinstance(goal, ob.GoalSampleableRegion):
            n = min(int(goal.maxSampleCount()), self.max_goal_samples)
            st = self._si.getStateSpace().allocState()
            out = []
            for _ in range(max(n, 0)):
                goal.sampleGoal(st)
                out.append(_pose(st))
            return out
        return None

    def _snap(self, grid: Any, pose: Pose3) -> tuple[tuple[float, float], Pose3 | None]:
        """Grid point to search from, and the free cell centre it was moved to (None if not moved)."""
        x, y = pose[0], pose[1]
        uv = grid.to_units(x, y)
        if grid.is_free_point(x, y) or self.snap_cells <= 0:
            return uv, None
        ci, cj = int(math.floor(uv[0])), int(math.floor(uv[1]))
        space = self._si.getStateSpace()
        here = se2_state(space, *pose)
        for r in range(1, self.snap_cells + 1):
            ring = [(ci + dx, cj + dy) for dx in range(-r, r + 1) for dy in range(-r, r + 1)
                    if max(abs(dx), abs(dy)) == r and 0 <= ci + dx < grid.nx and 0 <= cj + dy < grid.ny]
            ring.sort(key=lambda c: (c[0] + 0.5 - uv[0]) ** 2 + (c[1] + 0.5 - uv[1]) ** 2)
            for i, j in ring:
                cx, cy = (float(a) for a in grid.from_units(i + 0.5, j + 0.5))
                if not grid.is_free_point(cx, cy):
                    continue
                if self._si.checkMotion(here, se2_state(space, cx, cy, pose[2])):
                    return (i + 0.5, j + 0.5), (cx, cy, pose[2])
        return uv, None

    def _solve(self, ptc: ob.PlannerTerminationCondition) -> tuple[Any, str]:
        pdef = self.getProblemDefinition()
        name = self.getName()
        self.last_result = None
        self.last_info = {"searches": 0}
        starts = [p for p in start_states(pdef) if self._valid(p)]
        if not starts:
            ou.OMPL_ERROR(f"{name}: no valid start state")
            return _S.INVALID_START, "no valid start state"
        goals_all = self._goal_poses(pdef.getGoal())
        if goals_all is None:
            ou.OMPL_ERROR(f"{name}: the goal is neither a state, a set of states nor a sampleable region")
            return _S.UNRECOGNIZED_GOAL_TYPE, "unrecognized goal type"
        goals = [g for g in goals_all if self._valid(g)]
        if not goals:
            ou.OMPL_ERROR(f"{name}: no valid goal state")
            return _S.INVALID_GOAL, "no valid goal state"
        grid = self.cell_source()

        def stop() -> bool:
            return bool(ptc())

        pairs = sorted(((s, g) for s in starts for g in goals),
                       key=lambda sg: math.hypot(sg[0][0] - sg[1][0], sg[0][1] - sg[1][1]))
        fails = {"nopath": 0, "start": 0, "goal": 0}
        stopped = False
        best: tuple[bool, float, list[Pose3], Any, str] | None = None
        for s, g in pairs:
            if stop():
                stopped = True
                break
            s_uv, s_snap = self._snap(grid, s)
            g_uv, g_snap = self._snap(grid, g)
            self.last_info["searches"] += 1
            try:
                res = self.run_search(grid, s_uv, g_uv, stop)
            except NoPathError:
                fails["nopath"] += 1
                continue
            except InvalidEndpointError as e:
                fails["goal" if getattr(e, "which", "start") == "goal" else "start"] += 1
                continue
            except SearchStopped:
                stopped = True
                break
            poses, verified, why = self._path(grid, res, s, g, s_snap, g_snap)
            length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))
            if best is None or (verified, -length) > (best[0], -best[1]):
                best = (verified, length, poses, res, why)
            if verified:
                break
        if best is None:
            if stopped:
                return _S.TIMEOUT, "stopped before any path was found"
            if fails["nopath"] == len(pairs):
                return _S.INFEASIBLE, "the search proved that no path exists"
            if fails["start"] and not fails["goal"]:
                ou.OMPL_ERROR(f"{name}: the start lies in a blocked cell of the C-space grid")
                return _S.INVALID_START, "start is blocked on the C-space grid"
            if fails["goal"] and not fails["start"]:
                ou.OMPL_ERROR(f"{name}: the goal lies in a blocked cell of the C-space grid")
                return _S.INVALID_GOAL, "goal is blocked on the C-space grid"
            return _S.INFEASIBLE, "no start/goal pair has a path"
        verified, length, poses, res, why = best
        self.last_result = res
        path = self._path_geometric(poses)
        if verified:
            pdef.addSolutionPath(path, False, 0.0, name)
            return _S.EXACT_SOLUTION, ""
        ou.OMPL_WARN(f"{name}: approximate solution: the best path so far is not verified collision-free "
                     f"({why})")
        pdef.addSolutionPath(path, True, 0.0, name)
        return _S.APPROXIMATE_SOLUTION, why

    def _path(self, grid: Any, res: Any, s: Pose3, g: Pose3, s_snap: Pose3 | None,
              g_snap: Pose3 | None) -> tuple[list[Pose3], bool, str]:
        uv = path_uv_of(res)
        if uv.shape[0] == 0:
            raise MnhsError("the search returned an empty path")
        xs, ys = grid.from_units(uv[:, 0], uv[:, 1])
        pts = [(float(a), float(b)) for a, b in zip(np.atleast_1d(xs), np.atleast_1d(ys))]
        # the search works in grid units from the (possibly snapped) endpoints: pin the exact ones
        pts[0] = (s_snap or s)[:2]
        pts[-1] = (g_snap or g)[:2]
        if s_snap is not None:
            pts.insert(0, s[:2])
        if g_snap is not None:
            pts.append(g[:2])
        poses = turn_and_drive(drop_collinear(pts), s[2], g[2])
        space = self._si.getStateSpace()
        states = [se2_state(space, *p) for p in poses]
        for i, (a, b) in enumerate(zip(states, states[1:])):
            if not self._si.checkMotion(a, b):
                return poses, False, f"si.checkMotion rejects segment {i} of {len(states) - 1}"
        if not getattr(res, "certain", True):
            return poses, True, "not certain on the grid, but every segment passes si.checkMotion"
        return poses, True, ""

    def planner_data(self) -> ob.PlannerData:
        """The last solve's graph as an ``ob.PlannerData`` that owns its states.

        OMPL's ``getPlannerData`` cannot be overridden from Python with these bindings (see ``spaces``), so
        this is a separate method. Vertices and edges are the final leaf graph when the search result has
        ``leaf_graph = (centres_uv (n x 2), edges (m x 2 int))``, else the solution path; states are at
        the cells' centres (yaw 0); for a path the first vertex is marked as start and the last as goal.
        """
        pd = ob.PlannerData(self._si)
        res = self.last_result
        if res is None:
            return pd
        grid = self.cell_source()
        graph = getattr(res, "leaf_graph", None)
        if graph is not None:
            nodes = np.asarray(graph[0], dtype=float).reshape(-1, 2)
            edges = np.asarray(graph[1], dtype=np.int64).reshape(-1, 2)
        else:
            nodes = np.asarray(res.path_uv, dtype=float).reshape(-1, 2)
            edges = np.c_[np.arange(len(nodes) - 1), np.arange(1, len(nodes))]
        space = self._si.getStateSpace()
        xs, ys = grid.from_units(nodes[:, 0], nodes[:, 1])
        states = [se2_state(space, float(x), float(y)) for x, y in zip(np.atleast_1d(xs), np.atleast_1d(ys))]
        ids = []
        for i, st in enumerate(states):
            v = ob.PlannerDataVertex(st)
            if graph is None and i == 0:
                ids.append(pd.addStartVertex(v))
            elif graph is None and i == len(states) - 1:
                ids.append(pd.addGoalVertex(v))
            else:
                ids.append(pd.addVertex(v))
        for a, b in edges:
            pd.addEdge(ids[int(a)], ids[int(b)])
        pd.decoupleFromPlanner()  # PlannerData copies the states: ours may be freed now
        return pd

    def _path_geometric(self, poses: list[Pose3]) -> Any:
        import ompl.geometric as og

        path = og.PathGeometric(self._si)
        space = self._si.getStateSpace()
        for p in poses:
            path.append(se2_state(space, *p))
        return path


def path_uv_of(res: Any) -> np.ndarray:
    """The k x 2 grid-unit path of a search result: ``path_uv``, or ``cells`` (ix, iy) -> cell centres."""
    if getattr(res, "path_uv", None) is not None:
        return np.asarray(res.path_uv, dtype=float).reshape(-1, 2)
    if getattr(res, "cells", None) is not None:
        return np.asarray(res.cells, dtype=float).reshape(-1, 2) + 0.5
    raise MnhsError(f"search result {type(res).__name__} has neither path_uv nor cells")


def _pose(state: Any) -> Pose3:
    return (float(state.getX()), float(state.getY()), float(state.getYaw()))


def _res_tag(resolution: float | None) -> str:
    return "" if resolution is None else f",r{resolution:g}"


class HMNHS(GridPlanner):
    """Hierarchical MNHS (paper 3.4-5): generations refine the path cells, beta points carry over."""

    def __init__(self, si, alpha: int = 5, beta: int = 10, chunk: int = 50, resolution: float | None = None,
                 world: Any = None, params: Any = None, **kw: Any):
        # every setting of the core is reachable: pass an HMNHSParams, or alpha/beta/chunk
        self.params = params if params is not None else HMNHSParams(alpha=int(alpha), beta=int(beta),
                                                                    chunk=int(chunk))
        self.alpha, self.beta, self.chunk = self.params.alpha, self.params.beta, self.params.chunk
        kw.setdefault("name", f"HMNHS[{self.params.tag()}{_res_tag(resolution)}]")
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        return hmnhs(grid, start_uv, goal_uv, self.params, stop=stop)


class MNHS(GridPlanner):
    """Flat multi-neuron heuristic search (paper 2) on the unit grid."""

    def __init__(self, si, alpha: int = 5, resolution: float | None = None, world: Any = None, **kw: Any):
        self.alpha = int(alpha)
        kw.setdefault("name", f"MNHS[a{alpha}{_res_tag(resolution)}]")
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        res = mnhs_grid(grid.blocked, _cell(grid, start_uv), _cell(grid, goal_uv), alpha=self.alpha, stop=stop)
        return _CellPath(path_uv_of(res), True)


class GridAStar(GridPlanner):
    """8-connected A* on the unit C-space grid (the baseline of the paper's comparisons).

    ``grid_astar(blocked, start_cell, goal_cell)`` works on cells and returns ``cells``
    (k x 2 int, (ix, iy)); it runs to completion (A* on a unit grid is not anytime), so ``stop`` is only
    checked before it starts. Its path of 8-connected cell centres without corner cutting stays in free
    cells: certain on the grid.
    """

    def __init__(self, si, resolution: float | None = None, world: Any = None, **kw: Any):
        kw.setdefault("name", f"GridAStar{'[' + _res_tag(resolution)[1:] + ']' if resolution else ''}")
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        if stop():
            raise SearchStopped("stopped before A* started")
        res = grid_astar(grid.blocked, _cell(grid, start_uv), _cell(grid, goal_uv))
        return _CellPath(path_uv_of(res), True)


def _cell(grid, uv: tuple[float, float]) -> tuple[int, int]:
    return (min(max(int(math.floor(uv[0])), 0), grid.nx - 1), min(max(int(math.floor(uv[1])), 0), grid.ny - 1))


class _CellPath:
    def __init__(self, path_uv: np.ndarray, certain: bool):
        self.path_uv = path_uv
        self.certain = certain
