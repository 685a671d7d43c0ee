"""What each generation records (issue 3, part 5): the data behind the paper's figures 9-28; the result of
``hmnhs`` (``PlanResult``), which both engines build."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mnhs_ompl.cells import CellMap


@dataclass
class GenerationTrace:
    index: int  # 1-based generation number
    cells: np.ndarray  # leaf ids of the path, start to goal
    cell_rects: np.ndarray  # (k, 4) int: x0, y0, w, h of the path cells ("the path at generation i")
    path_uv: np.ndarray  # raw geometric path through portal midpoints, grid units
    length: float  # length of path_uv, grid units
    cost: float  # f of the path: distance through the vertex points (the search's g at the goal)
    grayness: float  # Grey(P), eq. 4
    fitness: float  # C, eq. 5
    leaves: int  # number of leaf cells in the map searched in this generation
    leaf_rects: np.ndarray | None = field(default=None, repr=False)  # (n, 5): x0, y0, w, h, gray
    passed: int = 0  # vertices handed to the next generation (open + closed seeds)
    passed_points: np.ndarray | None = field(default=None, repr=False)  # (m, 2) their points
    beta_points: np.ndarray | None = field(default=None, repr=False)  # (<=beta, 2) the selected beta points
    expanded: int = 0  # vertices expanded by this generation's MNHS
    local_expanded: int = 0  # vertices expanded by the local A* that seeded this generation
    time_s: float = 0.0  # time spent in this generation
    elapsed_s: float = 0.0  # time since the planner started, at the end of this generation

    def to_json(self, resolution: float = 1.0) -> dict:
        """The scalars of this generation as plain JSON; ``length`` and ``cost`` times ``resolution`` (world
        units per grid unit: 1 keeps grid units)."""
        return {"index": self.index, "length": self.length * resolution, "cost": self.cost * resolution,
                "fitness": self.fitness, "grayness": self.grayness, "leaves": self.leaves,
                "passed": self.passed, "expanded": self.expanded, "local_expanded": self.local_expanded,
                "time_s": self.time_s}


@dataclass
class PlanResult:
    """The answer of ``hmnhs``: geometry in grid units plus the per-generation trace."""

    path_uv: np.ndarray  # final path (shortened when certain), grid units
    raw_uv: np.ndarray  # path through portal midpoints of the last generation's cells
    length: float
    raw_length: float
    certain: bool  # path_uv passed the exact segment test on the C-space grid
    stopped: bool  # the stop callback (or max_generations) ended the run before the path was final
    cells: np.ndarray  # leaf ids of the last path (components engine: the (k, 2) unit cells ix, iy)
    generations: list[GenerationTrace] = field(default_factory=list)
    expanded: int = 0
    time_s: float = 0.0
    time_to_first_s: float = 0.0
    cellmap: CellMap | None = field(default=None, repr=False)  # the leaf engine's refined map
    #: when the first verified collision-free path was ready (s since the call; None: never before the end)
    time_to_first_free_s: float | None = None
    from_generation: int = 0  # the generation whose path was returned (leaf engine: an earlier one when
    # that one passes the exact segment test and the last does not)
    reached_certainty: bool = False  # the run ended by the ``certainty`` rule
    #: stopped, not certain: path_uv stops short of the goal and is valid by construction (a chain of free
    #: unit cells joined by edges or by corners whose edge neighbours are free), checked or not
    valid_short: bool = False
    #: length of the first collision-free path when it was an earlier answer than the final one (the
    #: components engine's refined route, ``HMNHSParams.first_answer``), else None
    first_free_length: float | None = None
