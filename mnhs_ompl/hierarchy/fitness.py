"""Probability-based fitness of a path (paper section 5, eq. 4-5).

Grey(P) = prod_i Grey(p_i) over the cells of the path (eq. 4) and C = f Grey(P) + (1 - Grey(P)) (eq. 5)
with f normalised to [0, 1]. Two normalisations:
- ``log`` (default): f_n = 1 - exp(-f / K). With it eq. 5 equals 1 - exp(-(f/K - ln Grey(P))), so ranking
  by C is ranking by the additive cost f/K + sum(-ln Grey(p_i)), which A*/MNHS can search soundly.
  K (``fitness_scale``, grid units) sets how much distance one unit of -ln(grayness) is worth.
- ``literal``: f_n = min(1, f / f_max) with f_max an upper bound on path cost (``search.mnhs.fitness_bound``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathFitness:
    cost: float  # f = path length through the vertex points (grid units)
    grayness: float  # Grey(P), eq. 4
    fitness: float  # C, eq. 5


def path_fitness(cost: float, grays, *, mode: str, scale: float, fmax: float) -> PathFitness:
    g = np.asarray(grays, dtype=float)
    grey = float(np.prod(g)) if g.size else 1.0
    if mode == "literal":
        fn = min(1.0, cost / fmax)
    elif mode == "log":
        fn = 1.0 - math.exp(-cost / scale)
    else:
        fn = min(1.0, cost / fmax)
    return PathFitness(cost, grey, fn * grey + 1.0 - grey)
