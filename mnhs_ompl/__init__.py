"""mnhs-ompl: Hierarchical Multi Neuron Heuristic Search with probability-based fitness.

The public surface is listed in ``__all__``; ``tests/test_public_api.py`` keeps it honest.
The OMPL planner lives in ``mnhs_ompl.ompl_bridge`` and is imported lazily (``mnhs_ompl.HMNHS``) so that
the map and the search core import without OMPL.
"""
from __future__ import annotations

from mnhs_ompl import kernel_cache

kernel_cache.check()  # before any kernel loads: a cache shipped beside another NumPy is dropped

from mnhs_ompl.cells import CellMap  # noqa: E402
from mnhs_ompl.cspace import CSpaceGrid  # noqa: E402
from mnhs_ompl.errors import InvalidEndpointError, MnhsError, NoPathError, WorldError  # noqa: E402
from mnhs_ompl.hierarchy import HMNHSParams, PlanResult, Preparation, hmnhs  # noqa: E402
from mnhs_ompl.outcome import PlanOutcome  # noqa: E402
from mnhs_ompl.planning import plan_world, prepare  # noqa: E402
from mnhs_ompl.search import grid_astar, mnhs  # noqa: E402
from mnhs_ompl.worlds import Obstacle, Pose, Robot, World, bundled_worlds, load_world  # noqa: E402

__version__ = "0.1.0"


def __getattr__(name: str):
    # the OMPL planners import ompl; keep ``import mnhs_ompl`` free of it until they are asked for
    if name in ("HMNHS", "MNHS", "GridAStar"):
        from mnhs_ompl.ompl_bridge import grid_planners

        return getattr(grid_planners, name)
    raise AttributeError(f"module 'mnhs_ompl' has no attribute {name!r}")


__all__ = [
    "CellMap",
    "CSpaceGrid",
    "InvalidEndpointError",
    "MnhsError",
    "NoPathError",
    "Obstacle",
    "Pose",
    "Robot",
    "World",
    "WorldError",
    "bundled_worlds",
    "load_world",
    "__version__",
    "HMNHS",
    "MNHS",
    "GridAStar",
    "hmnhs",
    "HMNHSParams",
    "plan_world",
    "prepare",
    "Preparation",
    "PlanOutcome",
    "PlanResult",
    "grid_astar",
    "mnhs",
]
