"""What each generation records (issue 3, part 5): the data behind the paper's figures 9-28."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
