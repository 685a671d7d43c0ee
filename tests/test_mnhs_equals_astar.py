"""MNHS with one neuron is exactly A* (paper section 6.5): same path, same expansions, same order."""
import numpy as np
import pytest

from mnhs_ompl.search import grid_astar, mnhs_grid
from reference import random_map


@pytest.mark.parametrize("kind", ["random", "blocks", "maze"])
def test_alpha_one_reproduces_grid_astar_expansion_for_expansion(kind):
    rng = np.random.default_rng(21)
    compared = 0
    for _ in range(15):
        b = random_map(rng, int(rng.integers(6, 40)), int(rng.integers(6, 40)), kind)
        free = np.argwhere(~b)
        if len(free) < 2:
            continue
        i, j = rng.choice(len(free), 2, replace=False)
        s = (int(free[i][1]), int(free[i][0]))
        g = (int(free[j][1]), int(free[j][0]))
        try:
            ref = grid_astar(b, s, g, heuristic="euclidean", record_order=True)
        except Exception as e:  # no path: both must say so
            with pytest.raises(type(e)):
                mnhs_grid(b, s, g, alpha=1)
            continue
        got = mnhs_grid(b, s, g, alpha=1, record_order=True)
        assert got.length == pytest.approx(ref.length, abs=1e-9)
        assert np.array_equal(got.cells, ref.cells)
        # A* counts the popped goal as an expansion; MNHS stops when a neuron holds the goal
        assert got.expanded in (ref.expanded - 1, ref.expanded)
        mask = ref.order > 0
        mask[g[1], g[0]] = False
        assert np.array_equal(got.order[mask], ref.order[mask])
        compared += 1
    assert compared >= 5
