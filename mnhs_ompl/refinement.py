"""Before a grid planner says "infeasible" in world mode: re-raster finer and check with exact geometry.

The C-space grid is conservative (``worlds.raster``): a cell is free only when every point of it has
clearance >= the robot's inflation radius, so a passage whose free centre strip is narrower than about a
cell (a gap up to ~1 cell wider than the robot's diameter) is closed on the grid although the robot fits
(issue 15: thin rotated walls, clearance 0.1729 m for a 0.17 m robot; RRTConnect and PRM found the
path). ``refine_infeasible`` halves the resolution and plans again, as long as the finer grid stays
within ``MAX_REFINED_CELLS`` and the time limit leaves room for building it (its build time is predicted
from the previous level's: the cell count quadruples). A path found on a finer grid is checked with the
exact geometry (shapely distance for a disc robot, the fcl checker for a rectangle) before it is
returned; otherwise the outcome says "infeasible at resolution r" with the finest r tried. Before any of
that, ``passage_possible`` rules out the worlds where no resolution can help (start and goal separated by
cells certainly inside the C-space obstacles): they are reported at once.

Moving AI worlds are not refined: a point agent on the map's own cells has an exact C-space.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import shapely

from mnhs_ompl.outcome import PlanOutcome
from mnhs_ompl.worlds.model import World

#: the largest grid a refinement builds (2000 x 2000): a few seconds of rasterisation at most
MAX_REFINED_CELLS = 4_000_000
#: the cell count quadruples per level; the build time is predicted as this factor times the last one
_GROWTH = 4.5


def finer_world(world: World) -> World:
    """The same world on a grid of half the resolution (vector worlds are rasterised exactly again; a
    grid world's occupancy is upsampled, each cell becoming 2 x 2: its obstacles are those squares)."""
    blocked = world.grid_blocked
    if blocked is not None:
        blocked = np.kron(blocked, np.ones((2, 2), dtype=bool))
    return replace(world, resolution=world.resolution / 2.0, grid_blocked=blocked)


def exactly_free(world: World, waypoints) -> bool:
    """Whether the polyline of ``waypoints`` (x, y[, yaw]) is collision-free for the world's robot under
    the exact geometry: for a disc, shapely's distance to every obstacle >= the inflation radius and, in a
    walled workspace, the border at least as far; for a rectangle, the fcl checker's motion test."""
    pts = [(float(w[0]), float(w[1])) for w in waypoints]
    robot = world.robot
    if robot.is_rectangle:
        from mnhs_ompl.collision import FclChecker

        return FclChecker(world).path_valid(list(waypoints))
    r = robot.inflation
    line = shapely.LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])
    x0, y0, x1, y1 = world.bounds
    if world.walled:
        inner = shapely.box(x0 + r, y0 + r, x1 - r, y1 - r) if (x1 - x0 > 2 * r and y1 - y0 > 2 * r) else None
        if inner is None or not inner.buffer(1e-12).covers(line):
            return False
    if world.obstacles:
        return bool(shapely.distance(line, world.obstacle_union) >= r - 1e-12)
    return True


def optimistic_blocked(world: World) -> np.ndarray | None:
    """Cells certainly inside the C-space obstacles: every point of the cell closer than the inflation
    radius r to an obstacle. An obstacle overlapping a unit cell lies somewhere in its square, so from any
    point of a cell whose square is d away from an occupied square it is at most d + 2 sqrt 2 cells away:
    the occupancy dilated by r - 2 sqrt 2 cells (``dilate_cells``) is inside the true C-space obstacle.
    None when r is below 2 sqrt 2 cells (no cell is certain)."""
    from mnhs_ompl.worlds.raster import dilate_cells

    r_cells = world.robot.inflation / world.resolution - 2.0 * math.sqrt(2.0) - 1e-9
    if r_cells <= 0.0:
        return None
    return dilate_cells(world.occupancy, r_cells)


def passage_possible(world: World) -> bool:
    """False when no path can exist at any resolution: start and goal are not connected through cells
    that are not certainly blocked (``optimistic_blocked``), moving to any of the 8 neighbours (corners
    cut: a path may pass between two diagonal cells). A necessary condition only: True proves nothing."""
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.search.astar import grid_astar_unit_diagonals

    blocked = optimistic_blocked(world)
    if blocked is None:
        return True
    g = world.cspace
    cells = []
    for p in (world.start, world.goal):
        u, v = g.to_units(p.x, p.y)
        cells.append((min(max(int(math.floor(u)), 0), g.nx - 1), min(max(int(math.floor(v)), 0), g.ny - 1)))
    try:
        grid_astar_unit_diagonals(blocked, cells[0], cells[1])
    except MnhsError:  # NoPathError, or an endpoint certainly blocked (then the planner said so first)
        return False
    return True


def refine_infeasible(world: World, outcome: PlanOutcome, plan: Callable[[World, float], PlanOutcome],
                      time_left: Callable[[], float]) -> PlanOutcome:
    """``outcome`` (an "infeasible" grid plan on ``world``) re-checked on finer grids: ``plan(world,
    seconds)`` plans on a world; ``time_left()`` is what remains of the time limit."""
    if world.kind == "movingai" or outcome.status != "infeasible":
        return outcome
    coarse = world.resolution
    if not passage_possible(world):
        outcome.message = (f"infeasible at every resolution: start and goal are separated by cells closer "
                           f"than the robot's radius to an obstacle" + (f"; {outcome.message}" if outcome.message
                                                                         else ""))
        outcome.extra["refined_resolution"] = None
        return outcome
    finest = coarse
    build = None
    w = world
    while w.nx * w.ny * 4 <= MAX_REFINED_CELLS:
        if build is not None and _GROWTH * build > time_left():
            break
        w = finer_world(w)
        t0 = time.perf_counter()
        w.cspace  # noqa: B018 - the finer C-space grid, timed for the next level's prediction
        build = time.perf_counter() - t0
        left = time_left()
        if left <= 0:
            break
        finest = w.resolution
        out = plan(w, left)
        if out.status == "infeasible":
            continue
        if out.solved and exactly_free(world, out.waypoints):
            out.status = "exact"  # verified with the exact geometry, whatever the finer grid said
            out.message = (f"found on a grid of {finest:g} m (the {coarse:g} m grid closes a gap narrower than "
                           f"about a cell); checked with the exact geometry" + (f"; {out.message}" if out.message
                                                                                else ""))
            out.extra["refined_resolution"] = finest
            return out
        if out.status in ("timeout",):
            break
    outcome.message = f"infeasible at resolution {finest:g} m" + (
        f" (refined from {coarse:g} m)" if finest != coarse else "") + (f": {outcome.message}" if outcome.message else "")
    outcome.extra["refined_resolution"] = finest
    return outcome
