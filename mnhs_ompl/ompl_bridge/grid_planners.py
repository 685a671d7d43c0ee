"""Grid planners (HMNHS, flat MNHS, grid A*) as OMPL planners (issues 4 and 12, docs/ompl-bridge.md).

``GridPlanner(ob.Planner)`` adapts a pure grid search function to OMPL, for ``ob.SE2StateSpace`` and
``ob.RealVectorStateSpace(2)``. The search contract::

    search(grid: CSpaceGrid, start_uv: (u, v), goal_uv: (u, v), stop: () -> bool) -> result
        result.path_uv  k x 2 float array in grid units, start to goal
                        (or result.cells, k x 2 int (ix, iy), read as cell centres)
        optional: result.generations, result.length, result.cellmap (for ``planner_data``)
    raises mnhs_ompl.errors.NoPathError                  no path on this grid
           mnhs_ompl.errors.InvalidEndpointError(which)  which in {"start", "goal"}
           SearchStopped                                 ``stop()`` fired before any path was found

What a solve does (the OMPL contract of issue 12):

- *Time.* Every phase polls the termination condition: the search (between rounds), the lazy map
  (every 256 checker calls), the verification of a proposed path (one ``checkMotion`` per segment).
  ``solve(1.0)`` (a float, as in OMPL's demos) and ``solve(ptc)`` both work.
- *Map.* ``world=``: the world's rasterised C-space grid (built in ``setup()``); ``grid=``: that grid;
  otherwise a ``LazyValidityGrid`` read from ``si``'s own checker, starting coarse at resolution
  ``resolution`` (default: the larger of OMPL's validity step and the longest side / ``max_cells``, 32:
  a first grid of a few thousand cells, the number of checks a sampling planner's first solution
  takes). Coarse-cell grayness is sampled in ``setup()``; the unit cells along each proposed path are
  evaluated under the time limit and the search repeated until the path lies on known cells
  (``lazygrid``). Only the corridor is read.
- *Statuses* (``verify``): EXACT only when every segment passes ``si.checkMotion`` and the last state
  satisfies the goal (the path is cut at the first state inside a goal threshold); APPROXIMATE: a valid
  prefix ending at its state nearest to the goal, difference = its ``distanceGoal``; TIMEOUT when no valid
  path was found; INVALID_START / INVALID_GOAL; INFEASIBLE only with a proof (``proof``: a ``World``'s
  certainly-blocked cells separate start and goal) -- never from a grid read from a sampled checker.
- *Adaptive resolution.* A motion that ``checkMotion`` rejects on a path of known-free cells blocks the
  cell of the invalid state (a thin obstacle, or a corner clipped between cell centres; the path's bends
  are probed first, and the first rejected motion of a path is learned) and the search runs
  again; when the search exhausts a lazy grid, or ``LEVEL_ROUNDS`` searches on it found no valid path
  (its cells are too coarse for the obstacles met), it is refined by 3 (``LazyValidityGrid.refined``:
  every centre the checker answered is a centre of the finer grid, so no answer is asked twice) and
  the search goes on; a world grid whose path cannot be repaired is replaced by a lazy grid at half
  its resolution.
- *Headings* (SE2): on a ``world=`` or ``grid=`` grid the path turns in place to each segment's heading
  and drives along it (``turn_and_drive``); on a grid read from the user's checker (one yaw, nothing
  known about headings) the yaw turns evenly along the path from the start yaw to the goal yaw
  (``glide``), so that ``checkMotion`` checks the rotation with the drive, not finely in place.
- *Anytime.* Knowledge of the map and the best paths survive between ``solve`` calls; ``clear()`` drops
  both (so every Benchmark run does the same work).

Several start/goal pairs are searched in order of straight-line distance and the first verified path is
kept; a start or goal that is valid for OMPL but lies in a blocked cell of the grid is moved to the
nearest free cell centre within ``snap_cells`` cells that ``si.checkMotion`` connects to it, and that
connecting segment is part of the path. OMPL's ``getPlannerData`` cannot be overridden from Python with
these bindings (docs/ompl-bridge.md); ``planner_data()`` returns the final leaf graph as an
``ob.PlannerData``.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.util as ou

from mnhs_ompl.errors import InvalidEndpointError, MnhsError, NoPathError, SearchStopped
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs, prepare
from mnhs_ompl.ompl_bridge.goals import goal_targets
from mnhs_ompl.ompl_bridge.lazygrid import DEFAULT_SAMPLES, MAX_GRID_CELLS, LazyValidityGrid
from mnhs_ompl.ompl_bridge.spaces import (
    check_planar,
    new_state,
    planar_bounds,
    planner_start_states,
    validity_step,
)
from mnhs_ompl.ompl_bridge.verify import PathVerifier, Prefix
from mnhs_ompl.pathgeom import polyline_length
from mnhs_ompl.search.astar import grid_astar
from mnhs_ompl.search.mnhs import mnhs_grid

SearchFn = Callable[..., Any]
Pose3 = tuple[float, float, float]

_S = ob.PlannerStatus

#: what the grid planners do, in the words of OMPL's ``PlannerSpecs`` (which the 2.0.1 bindings do not
#: expose to Python: ``getSpecs()`` raises TypeError, so OMPL's own printout keeps its defaults)
SPECS = {
    "recognizedGoal": "GOAL_REGION (states, sampleable regions, and any region through distanceGoal)",
    "multithreaded": False,
    "approximateSolutions": True,
    "optimizingPaths": False,
    "directed": False,
    "provingSolutionNonExistence": True,  # only with world= (proof.py)
    "canReportIntermediateSolutions": False,
}


def _status(kind: Any) -> ob.PlannerStatus:
    # a bare enum raises std::bad_cast in SimpleSetup.solve (STACK-NOTES)
    return ob.PlannerStatus(kind)


_warm = {"lazy": False}


def _warm_up_lazy() -> None:
    """Load the kernels a lazy grid's solve runs (its outline walk, the leaf engine's float64 tables, the
    components engine's route on a snapshot), once per process: ``hierarchy.warm_up`` covers only a short
    query, which the components engine answers with a flat A*."""
    if _warm["lazy"]:
        return
    g = LazyValidityGrid(lambda x, y, a: not (30.0 <= x <= 34.0 and y <= 58.0), (0.0, 0.0, 80.0, 80.0),
                         resolution=1.0, samples=4)
    for p in (HMNHSParams(chunk=10, alpha=2, beta=3, keep_map=False),
              HMNHSParams(chunk=10, alpha=2, beta=3, engine="leaves")):
        for _ in range(4):
            try:
                res = hmnhs(g.snapshot() if p.engine == "components" else g, (1.5, 1.5), (78.5, 1.5), p)
            except NoPathError:
                break
            if g.ensure_corridor(path_uv_of(res), margin=0, trace_radius=20) == (0, 0):
                break
    # a short query round the wall's end: on a snapshot (keep_map off) the components engine answers it
    # with the grid A* (astar_kernel), which the long query and hierarchy.warm_up (keep_map on) never
    # run; on the coarse first grids most queries are short
    hmnhs(g.snapshot(), (28.5, 56.5), (35.5, 56.5), HMNHSParams(chunk=10, alpha=2, beta=3, keep_map=False))
    _warm["lazy"] = True


#: segments of a stopped search's path checked with si.checkMotion for an approximate answer, past the
#: stop (each of at most ``verify.MOTION_STATES`` states) ...
STOPPED_CHECK = 256
#: ... for at most this long (s): the checker's speed is the user's, the time limit + 50 ms is ours
STOPPED_GRACE_S = 0.02


class _Stop:
    """The termination condition as ``stop()``; remembers when it first said stop (for ``last_info``)."""

    def __init__(self, ptc: Any):
        self.ptc = ptc
        self.at: float | None = None

    def __call__(self) -> bool:
        if self.at is not None:
            return True
        if self.ptc():
            self.at = time.perf_counter()
            return True
        return False


class _Exhausted(MnhsError):
    """No start/goal pair has a path on the current grid (or a broken path could not be repaired)."""


class _StoppedExact(SearchStopped):
    """Out of time with a complete, verified path (the search's anytime first answer): ``poses``."""

    def __init__(self, poses: list):
        super().__init__("stopped with a complete path")
        self.poses = poses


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


def glide(points: list[tuple[float, float]], start_yaw: float, goal_yaw: float) -> list[Pose3]:
    """SE2 poses of a polyline whose yaw turns evenly with the distance travelled, from the start yaw
    to the goal yaw (the shorter way round), with no turn in place (but for a path that does not move).

    ``si.checkMotion`` checks a motion in as many states as its most demanding component needs (OMPL's
    compound ``validSegmentCount`` is the maximum over the components), so a rotation spread over the
    path costs nothing while it is slower than the drive (with OMPL's default SE2 settings, 0.044 rad
    per metre), where a turn in place at every bend costs |turn| / (pi * the validity fraction) states:
    400-600 states for a right angle with a 5 cm validity step."""
    x, y = points[0]
    total = sum(math.hypot(bx - ax, by - ay) for (ax, ay), (bx, by) in zip(points, points[1:]))
    turn = math.remainder(goal_yaw - start_yaw, 2 * math.pi)
    out: list[Pose3] = [(x, y, start_yaw)]
    if total <= 1e-12:
        if abs(turn) > 1e-12:
            out.append((x, y, goal_yaw))
        return out
    run = 0.0
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        d = math.hypot(bx - ax, by - ay)
        if d <= 1e-12:
            continue
        run += d
        out.append((bx, by, start_yaw + turn * min(run / total, 1.0)))
    out[-1] = (out[-1][0], out[-1][1], goal_yaw)
    return out


class GridPlanner(ob.Planner):
    """An OMPL planner that runs a grid search function (see the module docstring for the contract)."""

    def __init__(self, si: ob.SpaceInformation, search: SearchFn | None = None, *, name: str = "GridPlanner",
                 world: Any = None, grid: Any = None, resolution: float | None = None, max_cells: int = 32,
                 samples: int = DEFAULT_SAMPLES, max_goal_samples: int = 8, snap_cells: int = 3,
                 chunk: int = 50):
        check_planar(si.getStateSpace(), name)
        super().__init__(si, name)
        if world is not None and resolution is not None and abs(resolution - world.resolution) > 1e-12:
            raise ValueError(f"resolution {resolution} differs from the world's {world.resolution}; "
                             "the world-backed grid has the world's resolution")
        self._si = si
        self._search = search
        self.world = world
        self._given_grid = grid
        self.resolution = resolution
        self.max_cells = max_cells
        self.samples = samples
        self.max_goal_samples = max_goal_samples
        self.snap_cells = snap_cells
        self.chunk = int(chunk)
        #: obstacles met along a proposed path are outlined this far (cells) around the hits: far enough
        #: that the next search goes round the obstacle, not so far that a wall network (a maze) is read
        #: whole (at 200 cells, the old 4 chunks, the outline walk read most of every maze grid)
        self.trace_radius = 24
        #: what the planner does (OMPL's PlannerSpecs are not reachable from Python, see SPECS)
        self.specs = dict(SPECS)
        self._grid: Any = None
        self._primed: Any = None  # the lazy grid as setup() left it (clear() goes back to it)
        self._is_setup = False
        self._reset()

    def _reset(self) -> None:
        #: the last search result (``None`` before the first solve or after ``clear``)
        self.last_result: Any = None
        #: what the last solve did: status, message, time, searches, checker calls, resolution
        self.last_info: dict[str, Any] = {}
        self._best: list[Pose3] | None = None  # the exact path found so far (kept until clear())
        self._approx: list[Pose3] | None = None  # the valid prefix nearest to the goal so far
        self._approx_d = math.inf
        #: a prefix whose unchecked tail (``Prefix.tail``) would end nearer still, and that distance
        self._tail: tuple[Prefix, float] | None = None
        self._grid_checks = 0  # checker calls of grids replaced by finer ones
        self._verifier: PathVerifier | None = None  # made at the first solve (the checker is set by then)
        #: the grid the last search ran on (for a lazy grid: the snapshot the components engine labelled)
        self.last_map: Any = None
        if self._given_grid is None and self.world is None:
            # what a query learned from the checker is dropped; setup()'s map work is kept, so that every
            # Benchmark run (clear() before each) does the same work
            self._grid = self._primed.copy() if self._primed is not None else None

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
        self._check_objective()
        grid = self.cell_source()
        from mnhs_ompl.hierarchy import warm_up

        warm_up()  # SimpleSetup runs setup() before it starts the time limit: compiling is not planning
        if isinstance(grid, LazyValidityGrid):
            _warm_up_lazy()
            self._prime(grid)
            self._primed = grid.copy()
        else:
            self.prepare_map(grid)
        self._is_setup = True

    def prepare_map(self, grid: Any) -> None:
        """Work on a fixed grid (``world=``, ``grid=``) that every solve shares, done in ``setup()``, before
        the time limit (issue 12: work that belongs to the map is not done inside solve). None here."""

    def clear(self) -> None:
        super().clear()
        self._reset()

    def _safe_setup(self) -> None:
        try:
            self.setup()
        except Exception as e:  # reported again by solve: the objective check raises there too
            ou.OMPL_ERROR(f"{self.getName()}: setup failed: {e}")

    def _check_objective(self) -> None:
        pdef = self.getProblemDefinition()
        if pdef is None or not pdef.hasOptimizationObjective():
            return
        obj = pdef.getOptimizationObjective()
        if not isinstance(obj, ob.PathLengthOptimizationObjective):
            msg = (f"{self.getName()} minimises path length only; the problem's optimization objective is "
                   f"{type(obj).__name__} (use ob.PathLengthOptimizationObjective or another planner)")
            ou.OMPL_ERROR(msg)
            raise ValueError(msg)

    def default_resolution(self) -> float:
        """Unit cell side of a grid read from the checker: OMPL's validity step, at most max_cells a side."""
        x0, y0, x1, y1 = planar_bounds(self._si.getStateSpace())
        return max(validity_step(self._si), max(x1 - x0, y1 - y0) / self.max_cells)

    def cell_source(self) -> Any:
        """The grid the search runs on (see the module docstring)."""
        if self._grid is None:
            if self._given_grid is not None:
                self._grid = self._given_grid
            elif self.world is not None:
                self._grid = self.world.cspace
            else:
                self._grid = LazyValidityGrid.from_space_information(
                    self._si, resolution=self.resolution or self.default_resolution(), samples=self.samples)
        return self._grid

    def _prime(self, grid: LazyValidityGrid) -> None:
        """Sample the grayness of the initial chunks (map work, not query work: done in setup())."""
        c = self.chunk
        xs = np.arange(0, grid.nx, c)
        ys = np.arange(0, grid.ny, c)
        X, Y = np.meshgrid(xs, ys)
        grid.grayness(X.ravel(), Y.ravel(), np.minimum(c, grid.nx - X.ravel()), np.minimum(c, grid.ny - Y.ravel()))

    def solve(self, ptc: Any = None, *rest: Any) -> ob.PlannerStatus:
        """``solve(seconds)`` or ``solve(ptc)`` (an ``ob.PlannerTerminationCondition`` or a callable)."""
        if isinstance(ptc, (int, float)) and not isinstance(ptc, bool):
            if not self._is_setup:
                self._safe_setup()  # before the time limit starts, as SimpleSetup.solve does
            ptc = ob.timedPlannerTerminationCondition(float(ptc))
        elif ptc is None or not callable(ptc):
            ou.OMPL_ERROR(f"{self.getName()}: solve() takes a time in seconds or a termination condition, "
                          f"got {type(ptc).__name__}")
            return _status(_S.ABORT)
        t0 = time.perf_counter()
        try:
            kind, msg = self._solve(ptc)
        except Exception as e:  # never let a Python exception cross into OMPL's C++ (it would abort)
            kind, msg = _S.CRASH, f"{type(e).__name__}: {e}"
            ou.OMPL_ERROR(f"{self.getName()}: {msg}")
        finally:
            g = self._grid
            if isinstance(g, LazyValidityGrid):
                g.stop = None
        t1 = time.perf_counter()
        self.last_info.update(status=getattr(kind, "name", str(kind)), message=msg, time_s=t1 - t0)
        st = getattr(self, "_stop_obj", None)
        if st is not None and st.at is not None:
            #: seconds from the first time the termination condition said stop to the return
            self.last_info["stop_latency_s"] = t1 - st.at
        self._stop_obj = None
        return _status(kind)

    # -- implementation -------------------------------------------------------------------------------
    def _solve(self, ptc: Any) -> tuple[Any, str]:
        pdef = self.getProblemDefinition()
        name = self.getName()
        self.last_info = {"searches": 0, "rounds": 0}
        if pdef is None:
            return _S.ABORT, "no problem definition"
        self._check_objective()
        if self._verifier is None:
            self._verifier = PathVerifier(self._si)
        self._checks0 = self._grid_total()

        stop = _Stop(ptc)
        self._stop_obj = stop

        starts = planner_start_states(self)  # OMPL has validated them (and logged the invalid ones)
        if not starts:
            ou.OMPL_ERROR(f"{name}: no valid start state")
            return _S.INVALID_START, "no valid start state"
        goal = pdef.getGoal()
        goals = goal_targets(self._si, goal, starts[0], max_samples=self.max_goal_samples, stop=stop)
        if goals is None:
            ou.OMPL_ERROR(f"{name}: the goal is not a goal region")
            return _S.UNRECOGNIZED_GOAL_TYPE, "unrecognized goal type"
        if not goals:
            ou.OMPL_ERROR(f"{name}: no valid goal state")
            return _S.INVALID_GOAL, "no valid goal state"
        if self._best is not None:  # a previous solve finished the search: nothing left to improve
            return self._add(self._best, False, 0.0)
        pairs = sorted(((s, g) for s in starts for g in goals),
                       key=lambda sg: math.hypot(sg[0][0] - sg[1][0], sg[0][1] - sg[1][1]))
        why = "stopped before any valid path was found"
        try:
            while True:
                if stop():
                    break
                grid = self.cell_source()
                if isinstance(grid, LazyValidityGrid):
                    grid.stop = stop
                try:
                    poses = self._attempt(grid, pairs, goal, stop)
                except _Exhausted as e:
                    if self.world is not None and grid is self.world.cspace:
                        from mnhs_ompl.ompl_bridge.proof import proved_disconnected

                        if all(proved_disconnected(self.world, s, g) for s, g in pairs):
                            return _S.INFEASIBLE, f"proved: no path exists ({e})"
                    if not self._refine(grid):
                        why = f"{e}; no finer grid fits in {MAX_GRID_CELLS} cells"
                        break
                    continue
                self._best = poses
                return self._add(poses, False, 0.0)
        except _StoppedExact as e:  # exact, but not final: not kept as ``_best``
            return self._add(e.poses, False, 0.0)
        except SearchStopped:
            pass
        finally:
            self._record_grid()
        # the approximate answer's last motions are new: checked within STOPPED_GRACE_S past here
        end = time.perf_counter() + STOPPED_GRACE_S

        def grace() -> bool:
            return time.perf_counter() > end

        self._check_tail(grace)
        if self._approx is not None:
            poses, d = self._verifier.nearest_to_goal(self._approx, goal, grace)
            if len(poses) >= 2 and polyline_length(poses) > 0.0:
                ou.OMPL_WARN(f"{name}: approximate solution: a valid path that ends {d:.3g} from the goal")
                return self._add(poses, True, d, kind=_S.APPROXIMATE_SOLUTION,
                                 msg=f"valid path ending {d:.3g} from the goal")
        return _S.TIMEOUT, why

    def _add(self, poses: list[Pose3], approximate: bool, difference: float, kind: Any = _S.EXACT_SOLUTION,
             msg: str = "") -> tuple[Any, str]:
        self.getProblemDefinition().addSolutionPath(self._path_geometric(poses), approximate, float(difference),
                                                    self.getName())
        self.last_info["length"] = polyline_length(poses)
        return kind, msg

    def _grid_total(self) -> int:
        g = self._grid
        return self._grid_checks + (g.checks if isinstance(g, LazyValidityGrid) else 0)

    def _record_grid(self) -> None:
        g = self._grid
        if isinstance(g, LazyValidityGrid):
            #: grid_checks: checker calls of the map so far (setup's samples included); solve_checks: this
            #: solve's share; known_fraction: unit cells evaluated / cells of the current grid
            self.last_info.update(grid_checks=self._grid_total(), solve_checks=self._grid_total() - self._checks0,
                                  known_fraction=g.known_fraction, cells=g.nx * g.ny, resolution=g.resolution)
        elif g is not None:
            self.last_info.update(resolution=getattr(g, "resolution", None))

    #: a lazy grid is refined by this (odd) factor: its evaluated centres are centres of the finer grid
    REFINE = 3
    #: searches on one lazy grid before it is refined: a grid much coarser than the obstacles' features
    #: keeps proposing paths that checkMotion rejects, each round learning a cell or two
    LEVEL_ROUNDS = 16

    def _finer(self, grid: Any) -> float | None:
        """The resolution the grid is refined to, None when that grid would be too large."""
        r = float(grid.resolution) / (self.REFINE if isinstance(grid, LazyValidityGrid) else 2.0)
        x0, y0, x1, y1 = planar_bounds(self._si.getStateSpace())
        if math.ceil((x1 - x0) / r - 1e-9) * math.ceil((y1 - y0) / r - 1e-9) > MAX_GRID_CELLS:
            return None
        return r

    def _refine(self, grid: Any) -> bool:
        """Replace the grid by a finer lazy one (a lazy grid's answers carried over, ``refined``; a
        world's grid by a lazy grid from the checker at half its resolution); False when too large."""
        r = self._finer(grid)
        if r is None:
            return False
        if isinstance(grid, LazyValidityGrid):
            self._grid_checks += grid.checks
            grid.stop = None
            self._grid = grid.refined(self.REFINE)
        else:
            self._grid = LazyValidityGrid.from_space_information(self._si, resolution=r, samples=self.samples)
        self.last_info["refinements"] = self.last_info.get("refinements", 0) + 1
        return True

    def _attempt(self, grid: Any, pairs: list[tuple[Pose3, Pose3]], goal: Any,
                 stop: Callable[[], bool]) -> list[Pose3]:
        """An exact path for the first pair that has one on this grid; _Exhausted when none has."""
        fails = []
        for s, g in pairs:
            if stop():
                raise SearchStopped("stopped")
            try:
                return self._plan_pair(grid, s, g, goal, stop)
            except (NoPathError, InvalidEndpointError, _Exhausted) as e:
                fails.append(str(e))
        raise _Exhausted("; ".join(sorted(set(fails)))[:300] or "no start/goal pair")

    def _plan_pair(self, grid: Any, s: Pose3, g: Pose3, goal: Any, stop: Callable[[], bool]) -> list[Pose3]:
        lazy = isinstance(grid, LazyValidityGrid)
        V = self._verifier
        rounds = 0
        while True:
            if stop():
                raise SearchStopped("stopped")
            rounds += 1
            if lazy and rounds > self.LEVEL_ROUNDS and self._finer(grid) is not None:
                raise _Exhausted(f"{self.LEVEL_ROUNDS} searches on a grid of {grid.resolution:g} found no valid path")
            s_uv, s_snap = self._snap(grid, s)
            g_uv, g_snap = self._snap(grid, g)
            self.last_info["searches"] += 1
            res = self.run_search(grid, s_uv, g_uv, stop)
            self.last_result = res
            self.last_info["rounds"] += 1
            if getattr(res, "stopped", False):
                # out of time inside the search: its path is unverified or stops short of the goal, or it
                # is the anytime first answer (complete and exact on the grid). Its valid beginning (the
                # first STOPPED_CHECK segments, checked past the stop so that there is something to offer)
                # is the approximate answer, never an exact one (issue 15); a first answer that passes
                # whole within those segments is exact (a later solve may still improve on it)
                complete = bool(getattr(res, "certain", False))
                poses = V.subdivide(self._poses(grid, res, s, g, s_snap, g_snap, to_goal=complete), always=True)
                pre, whole = self._checked_past_stop(poses)
                if complete and pre.broken_segment is None and whole:
                    end = time.perf_counter() + STOPPED_GRACE_S
                    cut = V.cut_at_goal(poses, goal, lambda: time.perf_counter() > end)
                    raise _StoppedExact(cut if cut is not None else poses)
                self._offer(pre, goal)
                raise SearchStopped("stopped inside the search")
            if lazy:
                _, new_blocked = grid.ensure_corridor(path_uv_of(res), margin=0, trace_radius=self.trace_radius)
                if new_blocked:
                    continue  # the path crossed unknown cells, some blocked: search again on what is known
                # all free: the optimistic grid is unchanged along the path, the search would repeat it
            poses = self._poses(grid, res, s, g, s_snap, g_snap)
            if lazy and self._learn_invalid_corners(grid, poses, stop):
                continue
            poses = V.subdivide(poses)  # stop() between motions of bounded length
            pre = V.valid_prefix(poses, stop, extend=False)
            self._offer(pre, goal)
            if pre.broken_segment is None:
                cut = V.cut_at_goal(poses, goal, stop)
                return cut if cut is not None else poses
            if not lazy:
                raise _Exhausted(f"si.checkMotion rejects segment {pre.broken_segment} of the grid path")
            a, b = poses[pre.broken_segment], poses[pre.broken_segment + 1]
            bad = pre.invalid_pose or (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), a[2])
            # only the first rejected motion is learned: checking the rest of a path that the next search
            # replaces cost more calls than the searches it saved (held-out gen-boxes40: 5567 -> 3848
            # calls, one round more; bundled maze 8112 -> 7601, three rounds more)
            learned = self._learn_rejection(grid, a, bad)
            if not learned:
                raise _Exhausted("a motion the grid allows is rejected by si.checkMotion at a blocked cell")

    def _checked_past_stop(self, poses: list[Pose3]) -> tuple[Prefix, bool]:
        """The valid beginning of a stopped search's path, checked past the stop within
        ``STOPPED_CHECK`` segments and ``STOPPED_GRACE_S``; True when that covered the whole path."""
        V = self._verifier
        head = poses[:STOPPED_CHECK + 1]
        end = time.perf_counter() + STOPPED_GRACE_S
        try:
            # a motion begun is finished (at most MOTION_STATES states: ``subdivide(always=True)``), so that
            # a loaded machine still gets the path's first motions checked
            return (V.valid_prefix(head, lambda: time.perf_counter() > end, inside=False),
                    len(head) == len(poses))
        except SearchStopped:  # out of grace: the motions accepted so far
            k = 0
            while k + 1 < len(head) and (head[k], head[k + 1]) in V.accepted:
                k += 1
            return Prefix(list(head[:k + 1])), False

    #: probes of a path's bends before its motions are checked: distances from each end of a segment,
    #: in cells (a segment that clips a corner does so within about two cells of the bend)
    CORNER_PROBES = (0.0, 0.5, 1.0, 1.5, 2.0)

    def _learn_invalid_corners(self, grid: LazyValidityGrid, poses: list[Pose3], stop: Callable[[], bool]) -> bool:
        """Probe the path near its bends first (a few checker calls per segment end): an any-angle path
        bends at the corners of blocked cells, where a cell-centre grid says least about the obstacle, so
        that is where its motions break, and ``si.checkMotion`` of a long segment that clips a corner at
        its far end checks the whole segment first. Invalid probes are learned as rejections; True when
        something was learned (search again before the motions are checked)."""
        V = self._verifier
        dists = [d * grid.resolution for d in self.CORNER_PROBES]
        found: set[Pose3] = set()  # invalid probes learned in this call (a bend is probed from both sides)
        learned = False
        for i in range(len(poses) - 1):
            if stop():
                raise SearchStopped("stopped while checking the corners of a path")
            p, q = poses[i], poses[i + 1]
            for from_p in (True, False):
                x = V.probe(p, q, dists, from_p)
                if x is not None and x not in found:
                    found.add(x)
                    learned = self._learn_rejection(grid, q if from_p else p, x) or learned
        return learned

    def _learn_rejection(self, grid: LazyValidityGrid, a: Pose3, bad: Pose3) -> bool:
        """Block a cell for the invalid state ``bad`` of a rejected motion from ``a``; False: none left."""
        if grid.mark_blocked(bad[0], bad[1]) or self._block_before(grid, a, bad):
            self.last_info["marked"] = self.last_info.get("marked", 0) + 1
            return True
        return False

    @staticmethod
    def _block_before(grid: LazyValidityGrid, a: Pose3, bad: Pose3) -> bool:
        """The invalid state lies in a cell already blocked. On the border of that cell (an any-angle
        path runs along the edge of blocked cells or through their corner, which the grid allows):
        block the free cells whose closed square holds it, so that the next path keeps off that edge;
        inside it (the segment clips the obstacle between centres): block the last free cell the
        segment crosses before it. False when there is none."""
        from mnhs_ompl.ompl_bridge.lazygrid import cells_along

        uv = np.array([grid.to_units(a[0], a[1]), grid.to_units(bad[0], bad[1])], dtype=float)
        u, v = uv[1]
        eps = 1e-6
        touching = {(i, j) for i in (math.floor(u - eps), math.floor(u + eps))
                    for j in (math.floor(v - eps), math.floor(v + eps))}
        marked = False
        for i, j in sorted(touching):
            if 0 <= i < grid.nx and 0 <= j < grid.ny:
                x, y = grid.from_units(i + 0.5, j + 0.5)
                marked = grid.mark_blocked(float(x), float(y)) or marked
        if marked:
            return True
        ix, iy = cells_along(uv, 0)
        order = np.argsort((ix + 0.5 - uv[1, 0]) ** 2 + (iy + 0.5 - uv[1, 1]) ** 2)
        for k in order:
            x, y = grid.from_units(ix[k] + 0.5, iy[k] + 0.5)
            if 0 <= ix[k] < grid.nx and 0 <= iy[k] < grid.ny and grid.mark_blocked(float(x), float(y)):
                return True
        return False

    def _offer(self, pre: Prefix, goal: Any) -> None:
        """Keep the valid prefix whose end is nearest to the goal (refined densely only at the end). Its
        tail inside the broken segment needs a motion check of its own: it is kept aside unchecked and
        checked only if the solve ends without an exact path (``_check_tail``)."""
        V = self._verifier
        if not pre.poses:
            return
        d = min(goal.distanceGoal(V.state(p)) for p in pre.poses)
        if len(pre.poses) >= 2 and d < self._approx_d:
            self._approx, self._approx_d = list(pre.poses), float(d)
        if pre.tail is not None:
            dt = goal.distanceGoal(V.state(pre.tail))
            if dt < min(self._approx_d, self._tail[1] if self._tail is not None else math.inf):
                self._tail = (pre, float(dt))

    def _check_tail(self, grace: Callable[[], bool]) -> None:
        """The kept-aside tail (``_offer``) becomes the approximate answer if its motion passes, checked
        past the stop until ``grace()`` (``STOPPED_GRACE_S``: the time limit + 50 ms is ours)."""
        if self._tail is None:
            return
        pre, dt = self._tail
        self._tail = None
        if dt >= self._approx_d:
            return
        try:
            ok = self._verifier.motion(pre.poses[-1], pre.tail, grace)
        except SearchStopped:
            return
        if ok:
            self._approx, self._approx_d = list(pre.poses) + [pre.tail], dt

    def _snap(self, grid: Any, pose: Pose3) -> tuple[tuple[float, float], Pose3 | None]:
        """Grid point to search from, and the free cell centre it was moved to (None if not moved)."""
        x, y = pose[0], pose[1]
        uv = grid.to_units(x, y)
        if grid.is_free_point(x, y) or self.snap_cells <= 0:
            return uv, None
        ci, cj = int(math.floor(uv[0])), int(math.floor(uv[1]))
        for r in range(1, self.snap_cells + 1):
            ring = [(ci + dx, cj + dy) for dx in range(-r, r + 1) for dy in range(-r, r + 1)
                    if max(abs(dx), abs(dy)) == r and 0 <= ci + dx < grid.nx and 0 <= cj + dy < grid.ny]
            ring.sort(key=lambda c: (c[0] + 0.5 - uv[0]) ** 2 + (c[1] + 0.5 - uv[1]) ** 2)
            for i, j in ring:
                cx, cy = (float(a) for a in grid.from_units(i + 0.5, j + 0.5))
                if not grid.is_free_point(cx, cy):
                    continue
                if self._verifier.motion(pose, (cx, cy, pose[2])):
                    return (i + 0.5, j + 0.5), (cx, cy, pose[2])
        return uv, None

    def _poses(self, grid: Any, res: Any, s: Pose3, g: Pose3, s_snap: Pose3 | None,
               g_snap: Pose3 | None, to_goal: bool = True) -> list[Pose3]:
        """The poses of a search's path; ``to_goal=False``: a path that stops short (the goal not pinned)."""
        uv = path_uv_of(res)
        if uv.shape[0] == 0:
            raise MnhsError("the search returned an empty path")
        xs, ys = grid.from_units(uv[:, 0], uv[:, 1])
        pts = [(float(a), float(b)) for a, b in zip(np.atleast_1d(xs), np.atleast_1d(ys))]
        # the search works in grid units from the (possibly snapped) endpoints: pin the exact ones
        pts[0] = (s_snap or s)[:2]
        if s_snap is not None:
            pts.insert(0, s[:2])
        if to_goal:
            pts[-1] = (g_snap or g)[:2]
            if g_snap is not None:
                pts.append(g[:2])
        if isinstance(grid, LazyValidityGrid):
            # a grid read from the user's checker at one yaw says nothing about headings: the yaw is
            # spread along the path, where checkMotion checks it at no extra cost (``glide``)
            return glide(drop_collinear(pts), s[2], g[2])
        return turn_and_drive(drop_collinear(pts), s[2], g[2])

    def planner_data(self) -> ob.PlannerData:
        """The last solve's final leaf graph as an ``ob.PlannerData`` that owns its states.

        OMPL's ``getPlannerData`` cannot be overridden from Python with these bindings (docs), so this is a
        separate method. Vertices are the leaf cells of the last search's cell map (states at their
        centres) and edges join adjacent leaves; without a cell map (flat searches) the vertices and edges
        are the solution path's. The path's first and last states are the start and goal vertices.
        """
        pd = ob.PlannerData(self._si)
        res = self.last_result
        if res is None:
            return pd
        grid = self.cell_source()
        space = self._si.getStateSpace()
        cmap = getattr(res, "cellmap", None)
        uv = path_uv_of(res)
        comps = self._component_graph() if cmap is None else None
        if comps is not None:
            # the components engine's graph: a vertex per (chunk, free component), an edge per portal
            nodes = np.c_[comps.cx, comps.cy]
            pairs = np.unique(np.sort(comps.portals[:, :2].astype(np.int64), axis=1), axis=0)
            edges = [(int(a), int(b)) for a, b in pairs]
        elif cmap is not None:
            ids = cmap.leaf_ids()
            cx = cmap.x0[ids] + 0.5 * cmap.w[ids]
            cy = cmap.y0[ids] + 0.5 * cmap.h[ids]
            index = {int(c): k for k, c in enumerate(ids)}
            edges = [(index[int(a)], index[int(b)]) for a in ids for b in cmap.neighbors(int(a))
                     if int(b) in index and int(a) < int(b)]
            nodes = np.c_[cx, cy]
        else:
            nodes = uv
            edges = [(k, k + 1) for k in range(len(nodes) - 1)]
        xs, ys = grid.from_units(nodes[:, 0], nodes[:, 1])
        # a PlannerDataVertex points at its state until decoupleFromPlanner() copies it: keep them alive
        states = [new_state(space, float(x), float(y)) for x, y in zip(np.atleast_1d(xs), np.atleast_1d(ys))]
        vid = [pd.addVertex(ob.PlannerDataVertex(st)) for st in states]
        for a, b in edges:
            pd.addEdge(vid[a], vid[b])
        (sx, sy), (gx, gy) = grid.from_units(uv[0, 0], uv[0, 1]), grid.from_units(uv[-1, 0], uv[-1, 1])
        ends = [new_state(space, float(sx), float(sy)), new_state(space, float(gx), float(gy))]
        s_id = pd.addStartVertex(ob.PlannerDataVertex(ends[0]))
        g_id = pd.addGoalVertex(ob.PlannerDataVertex(ends[1]))
        if comps is not None:
            for vertex, (u, v) in ((s_id, uv[0]), (g_id, uv[-1])):
                k = comps.component_at(*_cell(grid, (float(u), float(v))))
                if k >= 0:
                    a, b = (vertex, vid[k]) if vertex == s_id else (vid[k], vertex)
                    pd.addEdge(a, b)
        elif cmap is not None:
            pd.addEdge(s_id, vid[index[int(cmap.leaf_at(float(uv[0, 0]), float(uv[0, 1])))]])
            pd.addEdge(vid[index[int(cmap.leaf_at(float(uv[-1, 0]), float(uv[-1, 1])))]], g_id)
        else:
            pd.addEdge(s_id, vid[0])
            pd.addEdge(vid[-1], g_id)
        pd.decoupleFromPlanner()  # PlannerData copies the states: ours may be freed now
        return pd

    def _component_graph(self) -> Any:
        """The component map of the grid the last search ran on, if the components engine ran it."""
        params = getattr(self, "params", None)
        grid = getattr(self, "last_map", None)
        if params is None or grid is None or self.params_for(self.cell_source()).engine != "components":
            return None
        from mnhs_ompl.cells.components import component_map

        # a snapshot of a lazy grid is labelled once here; a fixed grid's map is in the engine's cache
        return component_map(grid, params.chunk,
                             cache=params.keep_map and not isinstance(self.cell_source(), LazyValidityGrid))

    def _path_geometric(self, poses: list[Pose3]) -> Any:
        import ompl.geometric as og

        path = og.PathGeometric(self._si)
        space = self._si.getStateSpace()
        for p in poses:
            path.append(new_state(space, *p))
        return path


def path_uv_of(res: Any) -> np.ndarray:
    """The k x 2 grid-unit path of a search result: ``path_uv``, or ``cells`` (ix, iy) -> cell centres."""
    if getattr(res, "path_uv", None) is not None:
        return np.asarray(res.path_uv, dtype=float).reshape(-1, 2)
    if getattr(res, "cells", None) is not None:
        return np.asarray(res.cells, dtype=float).reshape(-1, 2) + 0.5
    raise MnhsError(f"search result {type(res).__name__} has neither path_uv nor cells")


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
        #: what setup() prepared (``hierarchy.Preparation``); None before setup() or on a lazy grid
        self.preparation = None
        kw.setdefault("name", f"HMNHS[{self.params.tag()}{_res_tag(resolution)}]")
        kw.setdefault("chunk", self.params.chunk)
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        p = self.params_for(grid)
        if isinstance(grid, LazyValidityGrid) and p.engine == "components":
            # the components engine labels the whole grid it is given: give it the current knowledge
            # (unknown cells free), a fixed grid; the planner evaluates the corridor it returns
            grid = grid.snapshot()
        self.last_map = grid
        return hmnhs(grid, start_uv, goal_uv, p, stop=stop)

    def prepare_map(self, grid: Any) -> None:
        """The component map and per-grid search arrays of a fixed grid (``hierarchy.prepare``), so that
        no solve builds them inside its time; ``self.preparation`` says what was built, in how long."""
        self.preparation = prepare(grid, self.params_for(grid))

    def params_for(self, grid: Any) -> HMNHSParams:
        """The settings a search on ``grid`` runs with: on a lazy grid the leaf engine (grayness only),
        because the components engine labels (and caches) the free components of the whole unit grid,
        which a lazy grid does not know and which changes as the corridor is evaluated."""
        p = self.params
        if isinstance(grid, LazyValidityGrid) and p.engine == "components" and p.keep_map:
            # every snapshot is searched once; made once per settings (dataclasses.replace validates
            # the settings again, ~0.5 ms: a lazy solve searches several times)
            lazy = getattr(self, "_lazy_params", None)
            if lazy is None or lazy[0] is not p:
                lazy = self._lazy_params = (p, dataclasses.replace(p, keep_map=False))
            p = lazy[1]
        return p


class MNHS(GridPlanner):
    """Flat multi-neuron heuristic search (paper 2) on the unit grid."""

    def __init__(self, si, alpha: int = 5, resolution: float | None = None, world: Any = None, **kw: Any):
        self.alpha = int(alpha)
        kw.setdefault("name", f"MNHS[a{alpha}{_res_tag(resolution)}]")
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        res = mnhs_grid(grid, _cell(grid, start_uv), _cell(grid, goal_uv), alpha=self.alpha, stop=stop)
        return _CellPath(path_uv_of(res), True)


class GridAStar(GridPlanner):
    """8-connected A* on the unit C-space grid (the baseline of the paper's comparisons).

    ``grid_astar(blocked, start_cell, goal_cell)`` works on cells and returns ``cells``
    (k x 2 int, (ix, iy)); A* on a unit grid is not anytime: ``stop`` is checked before it starts and every
    ``STOP_EVERY`` expansions, and a stop before the goal is a timeout. Its path of 8-connected cell
    centres without corner cutting stays in free cells: certain on the grid.
    """

    def __init__(self, si, resolution: float | None = None, world: Any = None, **kw: Any):
        kw.setdefault("name", f"GridAStar{'[' + _res_tag(resolution)[1:] + ']' if resolution else ''}")
        super().__init__(si, resolution=resolution, world=world, **kw)

    def run_search(self, grid, start_uv, goal_uv, stop):
        res = grid_astar(grid.blocked, _cell(grid, start_uv), _cell(grid, goal_uv), stop=stop)
        return _CellPath(path_uv_of(res), True)


def _cell(grid, uv: tuple[float, float]) -> tuple[int, int]:
    return (min(max(int(math.floor(uv[0])), 0), grid.nx - 1), min(max(int(math.floor(uv[1])), 0), grid.ny - 1))


class _CellPath:
    def __init__(self, path_uv: np.ndarray, certain: bool):
        self.path_uv = path_uv
        self.certain = certain
