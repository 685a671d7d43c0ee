"""Test-only helpers for the OMPL adapter tests: tiny search functions that honour the search contract.

They exercise ``GridPlanner`` (statuses, lifetimes, Benchmark), not the search core; the real searches
live in ``mnhs_ompl.search`` / ``mnhs_ompl.hierarchy``.
"""
from __future__ import annotations

import collections
import time
from dataclasses import dataclass

import numpy as np

from mnhs_ompl.cspace import check_endpoints
from mnhs_ompl.errors import NoPathError
from mnhs_ompl.ompl_bridge.grid_planners import SearchStopped


@dataclass
class Result:
    path_uv: np.ndarray
    certain: bool = True


def bfs_search(grid, start_uv, goal_uv, stop):
    """8-connected breadth-first search over free unit cells (no corner cutting); exact endpoints."""
    blocked = grid.blocked
    ny, nx = blocked.shape
    s, g = check_endpoints(blocked, start_uv, goal_uv)
    prev = {s: None}
    queue = collections.deque([s])
    while queue:
        if stop():
            raise SearchStopped("stopped before a path was found")
        c = queue.popleft()
        if c == g:
            break
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                n = (c[0] + dx, c[1] + dy)
                if n in prev or not (0 <= n[0] < nx and 0 <= n[1] < ny) or blocked[n[1], n[0]]:
                    continue
                if dx and dy and (blocked[c[1], n[0]] or blocked[n[1], c[0]]):
                    continue
                prev[n] = c
                queue.append(n)
    else:
        raise NoPathError("no path on the grid")
    cells = []
    c = g
    while c is not None:
        cells.append((c[0] + 0.5, c[1] + 0.5))
        c = prev[c]
    cells.reverse()
    cells[0] = tuple(start_uv)
    cells.append(tuple(goal_uv))
    return Result(np.asarray(cells, dtype=float), True)


def spin_until_stopped(grid, start_uv, goal_uv, stop):
    """Never finds anything: waits for the termination condition (TIMEOUT)."""
    while not stop():
        time.sleep(0.001)
    raise SearchStopped("stopped")


def straight_line(certain: bool):
    """A 'search' that returns the straight segment start -> goal, claiming ``certain``."""

    def search(grid, start_uv, goal_uv, stop):
        return Result(np.array([start_uv, goal_uv], dtype=float), certain)

    return search


def broken_search(grid, start_uv, goal_uv, stop):
    raise ValueError("a bug in the search")


@dataclass
class CellsResult:
    cells: np.ndarray
    length: float


def bfs_cells(blocked, start, goal):
    """The signature of the core's ``grid_astar(blocked, start_cell, goal_cell)``: cells in, cells out."""

    class _Grid:
        pass

    g = _Grid()
    g.blocked = blocked
    res = bfs_search(g, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5), lambda: False)
    cells = np.floor(res.path_uv[:-1]).astype(int)
    return CellsResult(cells, float(len(cells)))
