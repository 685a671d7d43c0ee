"""Every planner the project offers, by command-line name: one table, and it imports no OMPL.

Grid planners search the world's C-space grid: ``mnhs_ompl.planning`` calls them directly and
``mnhs_ompl.ompl_bridge`` wraps them as ``ob.Planner`` (hierarchical MNHS of sections 3-5, flat MNHS of
section 2 on the unit grid, unit-grid A*). OMPL planners are OMPL's geometric planners, named here by their
``ompl.geometric`` class and configured in ``ompl_bridge.baselines``. ``mnhs plan``, ``bench``, ``sim``,
``movingai``, campaign files and the README all read this table, so a name works everywhere or nowhere.
"""
from __future__ import annotations

from mnhs_ompl.errors import MnhsError

#: OMPL seeds: ``ompl::RNG::setSeed`` takes a ``std::uint_fast32_t`` (32 bits on some platforms) and
#: replaces 0 by 1 with a warning, so the portable range is 1 .. 2**32 - 1 (command line and campaigns)
SEED_MIN, SEED_MAX = 1, 2**32 - 1
#: the longest time limit accepted, in seconds (about 11.6 days): OMPL turns it into a std::chrono deadline
MAX_SECONDS = 1e6

#: command-line name -> what it is
GRID_PLANNERS: dict[str, str] = {
    "hmnhs": "hierarchical MNHS (paper sections 3-5)",
    "mnhs": "flat MNHS on the unit grid (section 2)",
    "astar": "8-connected A* on the unit grid",
}
#: command-line name -> ``ompl.geometric`` class
OMPL_PLANNERS: dict[str, str] = {
    "rrtstar": "RRTstar",
    "rrtconnect": "RRTConnect",
    "prm": "PRM",
    "prmstar": "PRMstar",
    "bitstar": "BITstar",
    "rrt": "RRT",
    "informedrrtstar": "InformedRRTstar",
    "sorrtstar": "SORRTstar",
    "aorrtc": "AORRTC",
    "fmt": "FMT",
    "bfmt": "BFMT",
    "kpiece1": "KPIECE1",
    "bkpiece1": "BKPIECE1",
    "lbkpiece1": "LBKPIECE1",
}
#: the default line-up of ``mnhs bench``
DEFAULT_BENCH_PLANNERS = ("hmnhs", "mnhs", "astar", "rrtstar", "prm", "rrtconnect", "bitstar")


def planner_names() -> list[str]:
    """Every planner name, grid planners first."""
    return [*GRID_PLANNERS, *OMPL_PLANNERS]


def planner_key(name: str) -> str:
    """The table's name for ``name`` (case and surrounding blanks ignored), or a one-line ``MnhsError``
    listing the known names."""
    key = str(name).strip().lower()
    if key not in GRID_PLANNERS and key not in OMPL_PLANNERS:
        raise MnhsError(f"unknown planner {name!r} (known: {', '.join(planner_names())})")
    return key


def is_grid_planner(key: str) -> bool:
    return planner_key(key) in GRID_PLANNERS


def planner_help(default: str | None = "hmnhs") -> str:
    """The list of names for a command-line help text."""
    grid = [f"{n} (default)" if n == default else n for n in GRID_PLANNERS]
    return f"{', '.join(grid)}, or an OMPL planner: {', '.join(OMPL_PLANNERS)}"


__all__ = ["DEFAULT_BENCH_PLANNERS", "GRID_PLANNERS", "OMPL_PLANNERS", "is_grid_planner", "planner_help",
           "planner_key", "planner_names"]
