"""Planners by name (the names are ``mnhs_ompl.registry``'s): OMPL's sampling-based baselines, configured
for our worlds, and the grid planners.

``make_planner(name, si, world=None, **settings)`` is the one factory the CLI, ``solve_world`` and the
benchmark use, so every front end compares the same configurations:

- ``rrtstar``, ``rrtconnect``, ``rrt``, ``informedrrtstar``, ``sorrtstar``, ``aorrtc``, ``kpiece1``,
  ``bkpiece1``, ``lbkpiece1``: ``range`` (the longest edge added in one step) = ``RANGE_FRACTION`` of the
  workspace diagonal (OMPL's own default is 0.2 of the space's extent; a tenth keeps edges short enough
  for the cluttered and maze worlds without slowing the open ones much);
- ``prm``, ``prmstar``, ``bitstar``, ``fmt``, ``bfmt``: OMPL defaults (they have no range);
- ``hmnhs``, ``mnhs``, ``astar``: the grid planners of ``ompl_bridge.planner``, world-backed when a world
  is given.

Extra settings are passed by name: for OMPL planners ``goal_bias=0.1`` calls ``setGoalBias(0.1)``; for
the grid planners they are constructor arguments (``alpha``, ``beta``, ``chunk``, ``resolution``).
``simplify(si, path, seconds)`` is OMPL's ``PathSimplifier`` (shortcutting and smoothing that keeps
every motion valid).
"""
from __future__ import annotations

import math
from typing import Any

import ompl.base as ob
import ompl.geometric as og

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.ompl_bridge.grid_planners import HMNHS, MNHS, GridAStar, GridPlanner
from mnhs_ompl.registry import DEFAULT_BENCH_PLANNERS, OMPL_PLANNERS, planner_key
from mnhs_ompl.registry import planner_names as all_planner_names

RANGE_FRACTION = 0.1

SAMPLING = OMPL_PLANNERS
GRID: dict[str, type[GridPlanner]] = {"hmnhs": HMNHS, "mnhs": MNHS, "astar": GridAStar}
DEFAULT_PLANNERS = DEFAULT_BENCH_PLANNERS


def planner_names() -> list[str]:
    """The registry's names that this OMPL build provides."""
    return [n for n in all_planner_names() if n in GRID or hasattr(og, SAMPLING[n])]


def _camel(key: str) -> str:
    return "set" + "".join(p[:1].upper() + p[1:] for p in key.split("_"))


def workspace_diagonal(si: ob.SpaceInformation) -> float:
    space = si.getStateSpace()
    if isinstance(space, ob.SE2StateSpace):
        b = space.getBounds()
        return math.hypot(b.high[0] - b.low[0], b.high[1] - b.low[1])
    return float(space.getMaximumExtent())


def check_planner_name(name: str) -> str:
    """Normalised planner name, or a clear ``MnhsError`` listing the known ones."""
    key = planner_key(name)
    if key in SAMPLING and not hasattr(og, SAMPLING[key]):
        raise MnhsError(f"planner {name!r} is not in this OMPL build")
    return key


def make_planner(name: str, si: ob.SpaceInformation, world: Any = None, **settings: Any) -> ob.Planner:
    """A planner by command-line name over ``si`` (see the module docstring)."""
    key = check_planner_name(name)
    if key in GRID:
        try:
            return GRID[key](si, world=world, **settings)
        except TypeError as e:
            raise MnhsError(f"planner {key!r}: bad setting ({e})") from None
    planner = getattr(og, SAMPLING[key])(si)
    opts = dict(settings)
    if hasattr(planner, "setRange") and "range" not in opts:
        opts["range"] = RANGE_FRACTION * workspace_diagonal(si)
    for k, v in opts.items():
        setter = getattr(planner, _camel(k), None)
        if setter is None:
            known = sorted(m[3:] for m in dir(planner) if m.startswith("set") and m not in
                           ("setName", "setProblemDefinition", "setup"))
            raise MnhsError(f"planner {key!r} has no setting {k!r} (settable: {', '.join(known)})")
        setter(v)
    return planner


def simplify(si: ob.SpaceInformation, path: og.PathGeometric, seconds: float = 1.0) -> og.PathGeometric:
    """OMPL's path simplification (reduce vertices, shortcut, smooth), in place; returns the path."""
    og.PathSimplifier(si).simplify(path, float(seconds))
    return path
