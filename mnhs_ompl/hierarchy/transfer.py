"""Transfer of points between generations (paper section 3.4, figure 6).

After a generation's MNHS finds its path, beta vertices of its open list are chosen spread from the best
to the worst cost; their paths in the old map are traced, and the cells visited (and the found path's
cells) form the *reduced graph set*; cells that the decomposition replaced are replaced by their children.
The next generation first runs a local A* over that set (vertices outside it are costed but not expanded,
and carried as open vertices); the vertices it reached seed the next MNHS's open and closed lists.

A goal vertex is never chosen as a beta point and never carried as closed, so every generation must pop
the goal itself (reading of "if any of these points corresponded to the goal position, it is not passed").
"""
from __future__ import annotations

import numpy as np

from mnhs_ompl.cells import CellMap
from mnhs_ompl.search.mnhs import SearchState


def select_beta(state: SearchState, beta: int, spacing: str = "rank") -> np.ndarray:
    """beta open vertices from the best to the worst key, spread evenly by rank (``spacing="rank"``, our
    default) or by cost (``"cost"``: the first vertex at or above each of beta equally spaced keys between
    the best and the worst, the paper's "beta populations of varying costs from the best to the worst";
    fewer than beta when keys cluster)."""
    order = state.open_in_order()
    order = order[order != state.goal_leaf]
    if beta <= 0 or order.size == 0:
        return np.empty(0, np.int32)
    if order.size <= beta:
        return order
    if spacing == "cost":
        keys = state.key[order]
        idx = np.searchsorted(keys, np.linspace(keys[0], keys[-1], beta), side="left")
        return order[np.unique(np.minimum(idx, order.size - 1))]
    idx = np.unique(np.round(np.linspace(0, order.size - 1, beta)).astype(np.int64))
    return order[idx]


def traced_cells(state: SearchState, picks: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Cells (old map ids) on the paths to the picked vertices, plus the found path."""
    parts = [path]
    for b in picks:
        parts.append(state.path_to(int(b)))
    return np.unique(np.concatenate(parts))


def reduced_graph_set(cmap: CellMap, old_cells: np.ndarray) -> np.ndarray:
    """Replace decomposed cells by the leaves that now cover them."""
    return cmap.descendant_leaves_of(old_cells)
