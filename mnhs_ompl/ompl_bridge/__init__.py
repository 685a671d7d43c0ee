"""The OMPL side of mnhs-ompl (issue 4): the only package, with ``mnhs_ompl.bench``, that imports ``ompl``.

- ``state_validity_checker``: an ``mnhs_ompl.collision.FclChecker`` as an OMPL validity checker (``validity``)
- ``make_space_information``, ``make_problem``: SE2 space, motion resolution tied to the grid (``spaces``)
- ``GridPlanner``, ``HMNHS``, ``MNHS``, ``GridAStar``: grid searches as ``ob.Planner`` (``grid_planners``)
- ``LazyValidityGrid``: a C-space grid read from any OMPL validity checker (``lazygrid``)
- ``make_planner``: every planner by name, OMPL baselines configured (``baselines``)
- ``solve_world``: one plan -> ``PlanOutcome`` (``solve``)
"""
from mnhs_ompl.ompl_bridge.baselines import DEFAULT_PLANNERS, make_planner, planner_names
from mnhs_ompl.ompl_bridge.lazygrid import LazyValidityGrid
from mnhs_ompl.ompl_bridge.grid_planners import HMNHS, MNHS, GridAStar, GridPlanner, SearchStopped
from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level, solve_world
from mnhs_ompl.ompl_bridge.spaces import make_problem, make_space_information
from mnhs_ompl.ompl_bridge.validity import state_validity_checker

__all__ = [
    "DEFAULT_PLANNERS",
    "GridAStar",
    "GridPlanner",
    "HMNHS",
    "LazyValidityGrid",
    "MNHS",
    "SearchStopped",
    "make_planner",
    "make_problem",
    "make_space_information",
    "planner_names",
    "set_ompl_log_level",
    "solve_world",
    "state_validity_checker",
]
