"""MNHS: Multi Neuron Heuristic Search over a cell map (paper section 2; fitness of section 5).

``alpha`` neurons: every round the open list's cost range [k_min, k_max] is split into alpha equal
bands; neuron 1 takes the overall best vertex, neuron i the best vertex of band i; each is expanded in
turn (steps 5-17 of the listing), and the search stops when a neuron holds the goal. alpha = 1 is A*.
Steps 10-12 are implemented as written: a move to a vertex already open or closed with an equal or
better key is discarded, otherwise the vertex is taken out of open/closed and re-opened with the new
parent.

The open list is a skip list keyed on (key, push counter) (``_openlist``): it answers "best vertex",
"worst key" and "best vertex with key >= a" in O(log n) each, so a round costs O(alpha log n) with no
scanning. A heap cannot answer the band query; a sorted array would make every push O(n).

``SearchState`` holds the per-vertex arrays so the hierarchy can seed a search (from the start, or from
the reduced graph set of the previous generation: ``seed_from``, section 3.4), run it in budgets
(checking a stop callback between budgets, ``SearchResult``) and read the open list back in cost order.
``fitness_bound`` is the bound every search on a grid shares; ``mnhs_ompl.cspace.check_endpoints`` the
endpoint check.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Callable

import numpy as np

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cells.cellmap import give_unit_map, take_unit_map
from mnhs_ompl.cspace import CSpaceGrid, check_endpoints
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.search import _mnhs as K
from mnhs_ompl.search._openlist import sl_to_array
from mnhs_ompl.search.vertex_arrays import VertexArrays

MODES = {"distance": 0, "log": 1, "literal": 2}
#: the most neurons a search takes: every round walks all alpha bands, and past a few thousand bands
#: MNHS is the breadth-first search of alpha -> infinity (paper section 7) at the cost of the walk
MAX_ALPHA = 4096
#: up to this many neurons a ``run_until`` call runs ``budget`` rounds between two polls of stop()
POLL_ALPHA = 8


__all__ = ["MODES", "LeafPath", "SearchResult", "SearchState", "SearchStopped", "Transfer", "fitness_bound",
           "mnhs", "mnhs_grid"]


class SearchResult(IntEnum):
    """How a run of the search ended."""

    FOUND = K.FOUND  # a neuron holds the goal
    EXHAUSTED = K.EXHAUSTED  # the open list ran empty: no path on this leaf graph
    STOPPED = K.BUDGET  # the round budget was spent or the stop callback fired


@dataclass(frozen=True)
class Transfer:
    """What ``SearchState.seed_from`` carried into a generation (section 3.4)."""

    expanded: int  # vertices the local A* over the reduced graph set expanded
    points: np.ndarray  # (m, 2) points of the vertices it reached (open, closed and parked seeds)

    @property
    def passed(self) -> int:
        return int(self.points.shape[0])


@dataclass(frozen=True)
class LeafPath:
    """A path on the leaf graph: the cells (leaf ids) from start to goal and its measures."""

    cells: np.ndarray
    length: float  # sum of Euclidean steps between vertex points, grid units
    expanded: int
    order: np.ndarray | None = None  # expansion step per cell id (0 = never), for figure 8


class SearchState(VertexArrays):
    """Per-vertex search arrays sized to a CellMap's capacity (ids are leaf ids)."""

    def __init__(self, cmap: CellMap, start_uv, goal_uv, *, alpha: int = 1, mode: str = "distance",
                 fitness_scale: float = 1.0, fmax: float = 1.0, endpoints: str = "exact",
                 enter_blocked: bool = False, corner_rule: bool = True):
        if not 1 <= alpha <= MAX_ALPHA:
            raise ValueError(f"alpha must be in 1..{MAX_ALPHA}, got {alpha}")
        if mode not in MODES:
            raise ValueError(f"unknown fitness mode {mode!r}; expected one of {sorted(MODES)}")
        if not fitness_scale > 0:
            raise ValueError(f"fitness_scale must be positive, got {fitness_scale}")
        self.cmap = cmap
        self.alpha = int(alpha)
        self.mode = MODES[mode]
        self.invk = 1.0 / float(fitness_scale)
        self.fmax = float(fmax)
        self.sx, self.sy = float(start_uv[0]), float(start_uv[1])
        self.gx, self.gy = float(goal_uv[0]), float(goal_uv[1])
        cap = cmap.capacity
        super().__init__(cap, 4)
        self.order = np.zeros(cap, np.int32)
        self.mark = np.zeros(cap, np.int64)
        # no leaf is wider or taller than a chunk (leaves only split): an O(1) bound where scanning w and
        # h cost ~20 ms unasked by stop() on a 16 M-cell unit map (issue 15)
        ny, nx = cmap.grid.shape
        self.nbuf = np.empty(2 * (min(cmap.chunk[0], nx) + min(cmap.chunk[1], ny)) + 8, np.int32)
        self.sel = np.empty(self.alpha, np.int32)
        self.start_leaf = cmap.leaf_at(self.sx, self.sy)
        self.goal_leaf = cmap.leaf_at(self.gx, self.gy)
        # settings of the paper-literal reading (HMNHSParams): each swaps one input of the kernel
        if endpoints not in ("exact", "centres"):
            raise ValueError(f"endpoints must be exact or centres, got {endpoints!r}")
        if endpoints == "centres":  # the start and goal vertices sit at their cells' centres (paper 5)
            for leaf, which in ((self.start_leaf, "s"), (self.goal_leaf, "g")):
                x0, y0, w, h = cmap.rect(leaf)
                setattr(self, which + "x", x0 + 0.5 * w)
                setattr(self, which + "y", y0 + 0.5 * h)
        # a fully blocked cell is a vertex with Grey = 0, so C = 1 (paper 5); the kernel skips gray <= 0, so
        # it reads a floor far below any real grayness (literal: C rounds to exactly 1; log: -ln = 690)
        self._enter_blocked = bool(enter_blocked)
        # the corner rule reads the blocked raster only; an all-free raster allows every corner move
        # ("irrespective of presence or absence of obstacles", paper 3.1). Both are read at each run: a
        # lazily evaluated grid replaces its arrays as it learns.
        self._free_raster = None if corner_rule else np.zeros(cmap.grid.shape, bool)

    @property
    def _gray(self) -> np.ndarray:
        g = self.cmap.gray
        return np.maximum(g, 1e-300) if self._enter_blocked else g

    @property
    def _corner_blocked(self) -> np.ndarray:
        return self.cmap.grid.blocked if self._free_raster is None else self._free_raster

    def seed_start(self) -> None:
        c = self.cmap
        K.init_start(self.start_leaf, c.x0, c.y0, c.w, c.h, self._gray, self.goal_leaf, self.sx, self.sy,
                     self.gx, self.gy, self.mode, self.invk, self.fmax, self.g, self.lg, self.key,
                     self.parent, self.state, self.tie, self.px, self.py, self.fwd, self.lvl, self.rng,
                     self.ctr)

    def seed_from(self, reduced: np.ndarray, *, entire: bool = False,
                  stop: Callable[[], bool] | None = None) -> Transfer:
        """Seed the search from the previous generation (section 3.4): a local A* from the start over the
        cells ``reduced`` (the reduced graph set); vertices it generates outside the set are costed but
        parked, then every reached vertex becomes a seed of this search's open and closed lists. The local
        A*'s expansions are returned, not counted in ``expanded``.

        ``entire``: the paper's "we also expand the nodes in the entire graph": vertices outside the set
        are expanded too, in best-first order, until no vertex of the set is left open (or ``stop`` fires:
        the seeds so far are kept)."""
        self.seed_start()
        if entire:
            everywhere = np.ones(self.cmap.capacity, np.uint8)  # restrict only to keep the goal out
            in_set = np.asarray(reduced, dtype=np.int64)
            while self.run(alpha=1, restrict=everywhere, max_rounds=64) == SearchResult.STOPPED:
                if not (self.state[in_set] == 1).any() or (stop is not None and stop()):
                    break
        else:
            mask = np.zeros(self.cmap.capacity, np.uint8)
            mask[reduced] = 1
            self.run(alpha=1, restrict=mask)
        local = self.expanded
        self.ctr[2] = 0
        seeded = np.flatnonzero(self.state[: self.cmap.n] != 0)
        points = np.stack([self.px[seeded], self.py[seeded]], 1)
        self.unpark()
        return Transfer(local, points)

    def run(self, *, alpha: int | None = None, restrict: np.ndarray | None = None,
            max_rounds: int = 1 << 62) -> SearchResult:
        c = self.cmap
        a = self.alpha if alpha is None else int(alpha)
        if a > self.sel.shape[0]:
            self.sel = np.empty(a, np.int32)
        mask = restrict if restrict is not None else self.state[:1]
        return SearchResult(K.run(c.x0, c.y0, c.w, c.h, self._gray, c.alive, c.first_child, c.chunk[0], c.chunk[1], c.mx,
                         self._corner_blocked, self.mark, self.start_leaf,
                         self.goal_leaf, self.sx, self.sy, self.gx, self.gy, a, self.mode, self.invk,
                         self.fmax, restrict is not None, mask, max_rounds, self.g, self.lg, self.key,
                         self.parent, self.state, self.tie, self.px, self.py, self.order, self.fwd,
                         self.lvl, self.rng, self.ctr, self.nbuf, self.sel))

    def unpark(self) -> int:
        return int(K.unpark(self.cmap.n, self.state, self.key, self.tie, self.fwd, self.lvl, self.rng))

    def run_until(self, stop: Callable[[], bool] | None, *, budget: int = 256) -> SearchResult:
        """Run to the goal or exhaustion, asking ``stop`` before every ``budget`` rounds (fewer with more
        than ``POLL_ALPHA`` neurons: a round expands up to alpha cells, and a time limit must hold)."""
        if stop is None:
            return self.run()
        rounds = max(1, budget * POLL_ALPHA // max(self.alpha, POLL_ALPHA))
        while True:
            if stop():
                return SearchResult.STOPPED
            code = self.run(max_rounds=rounds)
            if code != SearchResult.STOPPED:
                return code

    @property
    def expanded(self) -> int:
        return int(self.ctr[2])

    def open_in_order(self) -> np.ndarray:
        out = np.empty(self.cmap.n, np.int32)
        k = sl_to_array(self.fwd, out)
        return out[:k]

    def path_to(self, node: int) -> np.ndarray:
        out = np.empty(self.cmap.n, np.int32)
        k = K.trace(self.parent, node, out)
        return out[:k].copy()


def mnhs(cmap: CellMap, start_uv, goal_uv, *, alpha: int = 5, mode: str = "distance",
         fitness_scale: float = 1.0, record_order: bool = False,
         stop: Callable[[], bool] | None = None) -> LeafPath:
    """Flat MNHS on the current leaf graph of ``cmap`` from the leaf of ``start_uv`` to that of ``goal_uv``.

    Raises NoPathError when the open list runs empty, SearchStopped when ``stop`` fires first.
    """
    check_endpoints(cmap.grid, start_uv, goal_uv)
    st = SearchState(cmap, start_uv, goal_uv, alpha=alpha, mode=mode, fitness_scale=fitness_scale,
                     fmax=fitness_bound(cmap.grid))
    if stop is not None and stop():  # the state is O(cells) to set up
        raise SearchStopped("stopped before the first expansion (0 expansions)")
    st.seed_start()
    code = st.run_until(stop)
    if code == SearchResult.EXHAUSTED:
        raise NoPathError(f"no path from {tuple(start_uv)} to {tuple(goal_uv)} "
                          f"({st.expanded} cells expanded)")
    if code == SearchResult.STOPPED:
        raise SearchStopped(f"stopped after {st.expanded} expansions")
    cells = st.path_to(st.goal_leaf)
    length = float(st.g[st.goal_leaf])
    return LeafPath(cells, length, st.expanded, st.order[: cmap.n].copy() if record_order else None)


def mnhs_grid(blocked: np.ndarray | CSpaceGrid, start: tuple[int, int], goal: tuple[int, int], *,
              alpha: int = 5, record_order: bool = False, stop: Callable[[], bool] | None = None):
    """Flat MNHS on the 8-connected unit grid (no corner cutting), cells (ix, iy) in, GridPath out.

    ``blocked`` is the grid's bool array or its ``CSpaceGrid`` (reused, not rebuilt). With alpha = 1 it
    expands exactly the cells of ``grid_astar(..., heuristic="euclidean")`` in the same order: same
    neighbour order, same (f, push counter) tie-break, same discard rule. ``stop`` is asked before and
    between the setup steps (unit-cell map, search arrays: O(cells) each) and every 256 rounds of the
    search; ``SearchStopped`` when it says so.
    """
    from mnhs_ompl.search.astar import GridPath

    def check(what: str) -> None:
        if stop is not None and stop():
            raise SearchStopped(f"stopped {what} (0 expansions)")

    check("before the search")
    grid = blocked if isinstance(blocked, CSpaceGrid) else CSpaceGrid(np.asarray(blocked, dtype=bool))
    check_endpoints(grid, start, goal, cells=True)
    cmap = take_unit_map(grid, stop)  # in slices, asking stop between them; kept per grid
    try:
        res = mnhs(cmap, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5), alpha=alpha,
                   mode="distance", record_order=record_order, stop=stop)
    finally:
        give_unit_map(cmap)
    cells = np.stack([cmap.x0[res.cells], cmap.y0[res.cells]], axis=1).astype(np.int64)
    order = None
    if res.order is not None:
        order = np.zeros(grid.shape, np.int32)
        ids = np.arange(cmap.n)
        order[cmap.y0[ids], cmap.x0[ids]] = res.order[ids]
    return GridPath(cells=cells, length=res.length, expanded=res.expanded, order=order)


def fitness_bound(grid: CSpaceGrid) -> float:
    """Upper bound on a simple path's cost on this grid, used by the literal normalisation of f.

    A simple path visits each free unit cell at most once with steps of at most sqrt(2), and a leaf path
    is no longer than the unit path through its cells' centres, so sqrt(2) x free cells bounds g + h.
    """
    free = grid.blocked.size - int(grid.sat[-1, -1])
    return math.sqrt(2.0) * max(free, 1) + math.hypot(*grid.shape)
