"""Unit-grid A*: the baseline the paper compares MNHS and HMNHS against (issue 3, part 1).

``grid_astar`` validates its inputs and runs the numba kernel of ``mnhs_ompl.search._astar``, whose
docstring fixes the conventions (neighbour order, FIFO tie-break on (f, counter), lazy deletion, the
discard / re-open rule of steps 10-12 of the paper's listing) that MNHS with alpha = 1 reproduces.

Cost model: 8-connected, straight steps 1, diagonal steps sqrt 2, no corner cutting (a diagonal step
needs both orthogonal neighbours free; the Moving AI benchmark rule); or 4-connected with unit steps.

Memory: flat arrays sized to the grid (41 bytes a cell), kept between calls of one grid size. Per
query only the one-byte ``state`` array is rewritten (from ``blocked``); the kernel reads every other
array only where it has written it first, so a query costs O(cells it reaches) plus one pass of
n bytes. The open list holds each open cell once (decrease-key, see ``_astar``), so its array never
has to grow: it is sized to the grid once.

>>> import numpy as np
>>> blocked = np.zeros((3, 5), dtype=bool); blocked[0:2, 2] = True   # a wall at ix = 2, iy = 0..1
>>> p = grid_astar(blocked, (0, 0), (4, 0))
>>> p.cells.tolist()   # no diagonal past the wall's corner: (1, 1) -> (2, 2) would cut it
[[0, 0], [1, 1], [1, 2], [2, 2], [3, 2], [3, 1], [4, 0]]
>>> round(p.length, 6), p.expanded
(6.828427, 11)
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mnhs_ompl.cspace import check_endpoints
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.search import _astar

__all__ = ["HEURISTICS", "GridPath", "grid_astar", "grid_astar_unit_diagonals"]

HEURISTICS = {
    "octile": _astar.H_OCTILE,
    "euclidean": _astar.H_EUCLIDEAN,
    "manhattan": _astar.H_MANHATTAN,
    "zero": _astar.H_ZERO,
}


@dataclass(frozen=True, eq=False)
class GridPath:
    """A path on the unit grid.

    ``cells``: (k, 2) int array of (ix, iy) from start to goal. ``length``: sum of the step costs.
    ``expanded``: nodes expanded (popped and not stale), the goal included. ``order``: int32 [ny, nx],
    the 1-based step at which each cell was (last) expanded, 0 = never; None unless requested.
    """

    cells: np.ndarray
    length: float
    expanded: int
    order: np.ndarray | None = None


class _Workspace:
    """Per-cell arrays of one search, kept between calls.

    Only ``state`` is rewritten per query; the others are read only where the kernel has written them
    first (``pos`` holds the traced path once the search is over). Reusing them spares each query the
    page faults of ~40 bytes per touched cell, which on 512 x 512 Moving AI maps was 20-40 % of the run
    time.
    """

    __slots__ = ("f", "g", "heap", "n", "parent", "pos", "state")

    def __init__(self, n: int):
        self.n = n
        self.state = np.empty(n, dtype=np.uint8)
        self.g = np.empty(n, dtype=np.float64)
        self.f = np.empty(n, dtype=np.float64)
        self.parent = np.empty(n, dtype=np.int32)
        self.pos = np.empty(n, dtype=np.int32)
        self.heap = np.empty(2 * (n + 1), dtype=np.int64)  # each open cell once (decrease-key)


# Idle workspaces by grid size. A caller takes one out (dict.pop is atomic under the GIL), so two
# threads never share one; at most _POOL_SIZE sizes are kept.
_POOL: dict[int, _Workspace] = {}
_POOL_SIZE = 2
_NO_ORDER = np.zeros(1, dtype=np.int32)
# A heap key packs (push counter << 32 | cell id) in an int64; each expansion pushes at most 8, so
# 2**28 cells keep the counter below 2**31 (and cell ids fit the int32 parent/pos arrays).
_MAX_CELLS = 2**28
#: expansions between two calls of the stop callback: well under 1 ms of search on this project's machine,
#: against ~1 us for the call and the kernel's re-entry
STOP_EVERY = 1 << 12
#: expansions of ``grid_astar`` between two calls of the stop callback: fewer than ``STOP_EVERY``, because
#: a search into untouched memory faults in huge pages of its per-cell arrays (~4 ms each here): 4096
#: expansions of a 4000^2 maze's first query took up to 34 ms of CPU (issue 15); 1024 cost ~1 % more
#: CPU than 4096 on that map's whole search
SEARCH_BUDGET = 1 << 10
_NO_BUDGET = np.int64(1) << 62
#: cells of the per-query state written between two calls of the stop callback (about 1 ms each)
SETUP_SLICE = 1 << 18
#: cells of the found path traced between two calls of the stop callback (a few ms: each a cache miss)
TRACE_SLICE = 1 << 15


def _take_workspace(n: int) -> _Workspace:
    ws = _POOL.pop(n, None)
    return ws if ws is not None else _Workspace(n)


def _give_workspace(ws: _Workspace) -> None:
    while len(_POOL) >= _POOL_SIZE:
        try:
            _POOL.pop(next(iter(_POOL)))
        except (KeyError, StopIteration, RuntimeError):  # emptied by another thread meanwhile
            break
    _POOL[ws.n] = ws


def grid_astar(
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    connectivity: Literal[4, 8] = 8,
    heuristic: Literal["octile", "euclidean", "manhattan", "zero"] = "octile",
    tie_break: Literal["fifo", "lifo"] = "fifo",
    record_order: bool = False,
    stop: Callable[[], bool] | None = None,
) -> GridPath:
    """Shortest path on the unit grid ``blocked[iy, ix]`` from cell ``start`` to ``goal`` (both (ix, iy)).

    Raises ``InvalidEndpointError`` for an endpoint outside the grid or blocked and ``NoPathError``
    when the goal is unreachable. ``stop`` (a time limit, OMPL's termination condition) is asked before
    the search and every ``SEARCH_BUDGET`` expansions; ``SearchStopped`` when it says so. ``start == goal`` gives a one-cell path of length 0 (1 expansion).
    "octile" and "euclidean" are consistent for both connectivities (optimal paths); "manhattan" is
    consistent only for 4-connectivity.

    ``tie_break`` orders nodes of equal f: "fifo" (pushed first, popped first) is the convention that
    MNHS with alpha = 1 reproduces. "lifo" (pushed last, popped first) dives along one of several
    equally good paths; it matters where f has plateaus: 4-connected open areas, where every cell of
    the start-goal rectangle has f = f*, so FIFO expands the whole rectangle (923 521 cells for the
    961 x 961 rectangle of the free 1000 x 1000 world, against the 1 921 path cells with LIFO). With 8
    connections and the octile heuristic the two expanded within 1.5 % of each other on every bundled
    world.
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
    if heuristic not in HEURISTICS:
        raise ValueError(f"heuristic must be one of {', '.join(HEURISTICS)}, got {heuristic!r}")
    arr, s, t = _checked(blocked, start, goal, tie_break)
    return _search(arr, s, t, connectivity, HEURISTICS[heuristic], tie_break == "lifo", record_order, stop=stop)


def grid_astar_unit_diagonals(
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    heuristic: Literal["chebyshev", "zero"] = "chebyshev",
    tie_break: Literal["fifo", "lifo"] = "lifo",
) -> GridPath:
    """A* under pyastar2d's cost model, for side-by-side comparison with it
    (``benchmarks/astar_vs_pyastar2d.py``): 8-connected, diagonal steps cost 1, corners may be cut
    (a diagonal step between two blocked orthogonal neighbours is allowed). Not the Moving AI rule:
    ``grid_astar`` is the planner's A*. Same errors as ``grid_astar``."""
    codes = {"chebyshev": _astar.H_CHEBYSHEV, "zero": _astar.H_ZERO}
    if heuristic not in codes:
        raise ValueError(f"heuristic must be chebyshev or zero, got {heuristic!r}")
    arr, s, t = _checked(blocked, start, goal, tie_break)
    return _search(arr, s, t, 8, codes[heuristic], tie_break == "lifo", False, 1.0, True)


def _checked(blocked, start, goal, tie_break: str) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    """The grid as a bool array and both endpoints as cells, or the ValueError naming what is wrong."""
    arr = np.asarray(blocked)
    if arr.ndim != 2 or arr.size == 0:
        raise ValueError(f"blocked must be a non-empty 2-D array [iy, ix], got shape {arr.shape}")
    if arr.dtype != np.bool_:
        arr = arr != 0
    if tie_break not in ("fifo", "lifo"):
        raise ValueError(f"tie_break must be 'fifo' or 'lifo', got {tie_break!r}")
    if arr.size > _MAX_CELLS:
        raise ValueError(f"grid of {arr.size} cells is too large (at most {_MAX_CELLS})")
    s, t = check_endpoints(arr, start, goal, cells=True)
    return arr, s, t


def _search(arr: np.ndarray, start: tuple[int, int], goal: tuple[int, int], connectivity: int, hcode: int,
            lifo: bool, record_order: bool, diag_cost: float = _astar.SQRT2,
            cut_corners: bool = False, stop: Callable[[], bool] | None = None,
            budget: int = SEARCH_BUDGET) -> GridPath:
    """The search itself, on validated input. ``diag_cost``/``cut_corners`` other than the defaults
    (with ``_astar.H_CHEBYSHEV``) give the cost model of pyastar2d (``grid_astar_unit_diagonals``).
    ``stop`` is asked before the search, between slices of ``SETUP_SLICE`` cells of its O(cells) setup and
    after every ``budget`` expansions (the kernel resumes)."""
    sx, sy = start
    gx, gy = goal
    ny, nx = arr.shape
    n = nx * ny
    if stop is not None and stop():
        raise SearchStopped("stopped after 0 expansions")
    ws = _take_workspace(n)
    try:
        # One byte per cell: BLOCKED or UNSEEN, then OPEN / CLOSED as the kernel goes. Written in slices
        # with stop() between them: on a 16 M-cell map the one pass (with the first touch of a new
        # workspace's state) cost ~30 ms of CPU, over 100 ms at load, before the first stop() (issue 15)
        cells = np.ascontiguousarray(arr).reshape(-1).view(np.uint8)
        for a in range(0, n, SETUP_SLICE):
            if a > 0 and stop is not None and stop():
                raise SearchStopped("stopped after 0 expansions")
            b = min(n, a + SETUP_SLICE)
            np.multiply(cells[a:b], _astar.BLOCKED, out=ws.state[a:b])
        order = np.zeros(n, dtype=np.int32) if record_order else _NO_ORDER
        s = sy * nx + sx
        t = gy * nx + gx
        ctr = np.zeros(4, np.int64)
        while True:
            code = _astar.astar_kernel(
                ws.state, nx, ny, s, t, connectivity == 8, hcode, lifo, record_order, diag_cost, cut_corners,
                ws.g, ws.f, ws.parent, ws.pos, ws.heap, order, ctr, np.int64(budget) if stop is not None else _NO_BUDGET,
            )
            if code != _astar.BUDGET:
                break
            if stop is not None and stop():
                raise SearchStopped(f"stopped after {int(ctr[2])} expansions")
        expanded = int(ctr[2])
        if code == _astar.EXHAUSTED:
            raise NoPathError(f"no {connectivity}-connected path from cell {(sx, sy)} to cell {(gx, gy)} "
                              f"({expanded} cells reachable)")
        # the walk back along parent (into pos, free once the search is over), TRACE_SLICE cells at a time
        st = np.array([0, t], np.int64)
        while not _astar.trace_part(ws.parent, s, ws.pos, st, TRACE_SLICE if stop is not None else n + 1):
            if stop():
                raise SearchStopped(f"stopped after {expanded} expansions, tracing the path")
        cells, length = _astar.path_cells(ws.pos, st[0], nx, diag_cost)
    finally:
        _give_workspace(ws)
    return GridPath(cells=cells, length=float(length), expanded=int(expanded),
                    order=order.reshape(ny, nx) if record_order else None)
