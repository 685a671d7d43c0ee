"""The paper's figure-8 experiment: vertices explored before the goal by MNHS and by A* on a maze.

``PAPER_MAZE`` is the 10 x 9 maze of figure 8, read off the figure (a cell is free when either
algorithm explored it; row 0 is the top row, start top-left, goal bottom-right). ``explore`` runs flat
MNHS on the unit grid (8-connected, no corner cutting, Euclidean heuristic as in eq. 1) and returns the
step at which each cell was expanded, as the figure prints it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.search.mnhs import mnhs

PAPER_MAZE = (
    "..........",
    ".########.",
    "........#.",
    ".######.#.",
    "......#.#.",
    ".####.#.#.",
    "....#...#.",
    ".#########",
    "..........",
)
PAPER_START = (0, 0)
PAPER_GOAL = (9, 8)
#: what figure 8 prints: the goal is labelled 41 by MNHS (a) and 54 by A* (b), i.e. it is the 41st/54th
#: vertex explored (``Exploration.goal_step``)
PAPER_GOAL_LABEL = {"mnhs": 41, "astar": 54}
#: the same quantity as ``Exploration.explored``: vertices explored before the goal
PAPER_EXPLORED = {k: v - 1 for k, v in PAPER_GOAL_LABEL.items()}


def maze_array(rows=PAPER_MAZE) -> np.ndarray:
    """Blocked cells as a bool array [row, column] from rows of '.' (free) and '#' (blocked)."""
    return np.array([[ch != "." for ch in r] for r in rows], dtype=bool)


@dataclass(frozen=True)
class Exploration:
    alpha: int
    explored: int  # vertices expanded before the goal was reached
    order: np.ndarray  # [row, column] step of expansion, 0 = never
    length: float

    @property
    def goal_step(self) -> int:
        """The goal's number in the exploration order, as figure 8 labels it (explored before it + 1)."""
        return self.explored + 1


def explore(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int], alpha: int) -> Exploration:
    """Flat MNHS (alpha = 1: A*) from cell ``start`` to ``goal`` (x = column, y = row)."""
    grid = CSpaceGrid(blocked)
    cmap = CellMap(grid, 1)
    r = mnhs(cmap, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5), alpha=alpha,
             record_order=True)
    order = np.zeros(blocked.shape, np.int32)
    ids = np.arange(cmap.n)
    order[cmap.y0[ids], cmap.x0[ids]] = r.order[ids]
    return Exploration(alpha, r.expanded, order, r.length)
