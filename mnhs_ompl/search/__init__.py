"""Graph search of paper section 2: the unit-grid A* baseline (``grid_astar``); MNHS lives beside it."""
from __future__ import annotations

from mnhs_ompl.search.astar import GridPath, grid_astar

__all__ = ["GridPath", "grid_astar"]
