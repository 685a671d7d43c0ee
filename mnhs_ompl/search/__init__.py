"""Search core (paper section 2): the unit-grid A* baseline and MNHS over a cell map.

Pure functions: a grid or cell map in, a path out; typed errors (``NoPathError``, ``SearchStopped``,
``InvalidEndpointError``) instead of ``None``.
"""
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.search.astar import GridPath, grid_astar
from mnhs_ompl.search.mnhs import LeafPath, SearchResult, mnhs, mnhs_grid

__all__ = ["GridPath", "LeafPath", "NoPathError", "SearchResult", "SearchStopped", "grid_astar", "mnhs",
           "mnhs_grid"]
