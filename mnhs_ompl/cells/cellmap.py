"""CellMap: the probabilistic map of variable-size cells (paper 3.1 and 3.3, eq. 2-3, figures 2 and 5).

The map starts as M x N chunks of ``chunk`` unit cells (border chunks may be smaller); any leaf can be
decomposed into 4 (floor/ceil halves, 2 for a 1 x k cell); unit cells do not decompose. Leaves are the
vertices of the search graph; two leaves are adjacent when they share an edge or a corner, across sizes
(figure 2), and each adjacency has a *portal*, the shared boundary segment (a point for corners).

All records live in flat numpy arrays indexed by cell id so that the numba search kernels can read them;
ids are stable (a decomposed cell keeps its id, marked not alive, and points at its children). Point
location walks from the chunk down the quadtree, so a map costs memory and time in proportion to the
cells it has, not to the unit grid's area (``owner`` materialises the unit raster for inspection).
"""
from __future__ import annotations

import weakref
from collections.abc import Callable

import numpy as np

from mnhs_ompl.cells import _kernels as K
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import SearchStopped

#: cells per slice when the unit map is filled under a stop callback (2 MB of fresh memory: a few ms)
UNIT_SLICE = 1 << 16


#: The per-cell arrays the kernels read: name, dtype, value of an unused slot.
_FIELDS = (("x0", np.int32, 0), ("y0", np.int32, 0), ("w", np.int32, 0), ("h", np.int32, 0),
           ("gray", np.float64, 0), ("alive", np.uint8, 0), ("first_child", np.int32, -1),
           ("n_child", np.int8, 0), ("parent", np.int32, -1), ("mark", np.int64, 0))


class CellMap:
    """Leaf cells over a ``CSpaceGrid``. Cheap to copy with ``copy()``; grids are shared, not copied."""

    def __init__(self, grid: CSpaceGrid, chunk: int | tuple[int, int] = 50, *,
                 stop: Callable[[], bool] | None = None):
        """``stop`` (the unit map only, chunk 1: O(cells) of memory to fill) is asked between slices of
        ``UNIT_SLICE`` rows of cells; ``SearchStopped`` when it says so, before the map is complete."""
        if isinstance(chunk, (tuple, list)):
            cx, cy = int(chunk[0]), int(chunk[1])
        else:
            cx = cy = int(chunk)
        if cx < 1 or cy < 1:
            raise ValueError(f"chunk size must be >= 1, got {chunk!r}")
        if (cx, cy) == (1, 1):
            self._init_unit(grid)
            self._fill_unit(stop)
            return
        self.grid = grid
        self.chunk = (cx, cy)
        ny, nx = grid.shape
        mx = -(-nx // cx)
        my = -(-ny // cy)
        n0 = mx * my
        self._alloc(max(64, 4 * n0))
        jj, ii = np.meshgrid(np.arange(my), np.arange(mx), indexing="ij")
        ii = ii.ravel()
        jj = jj.ravel()
        self.x0[:n0] = ii * cx
        self.y0[:n0] = jj * cy
        self.w[:n0] = np.minimum(cx, nx - ii * cx)
        self.h[:n0] = np.minimum(cy, ny - jj * cy)
        self.gray[:n0] = grid.grayness(self.x0[:n0], self.y0[:n0], self.w[:n0], self.h[:n0])
        self.alive[:n0] = 1
        self.n = n0
        self.mx = mx
        self._stamp = 0

    def _init_unit(self, grid: CSpaceGrid) -> None:
        """A unit map (chunk 1) with no row filled yet (``_fill_unit`` fills them)."""
        self.grid = grid
        self.chunk = (1, 1)
        ny, nx = grid.shape
        self._alloc(nx * ny, lazy=True)
        self._rows_done = 0
        self.n = nx * ny
        self.mx = nx
        self._stamp = 0

    def _fill_unit(self, stop: Callable[[], bool] | None) -> None:
        """The unit grid itself (flat MNHS): one leaf per cell, its grayness its own free bit (no
        summed-area lookups), filled in slices of rows so that a time limit is honoured on 16 M cells
        (filling them at once took ~0.6 s of CPU before the first expansion). Resumes where a stop left
        it (``unit_map`` keeps an unfinished map for the next query)."""
        grid = self.grid
        ny, nx = grid.shape
        n = nx * ny
        flat = grid.blocked.reshape(-1)
        cols = np.arange(nx, dtype=np.int32)
        rows = max(1, UNIT_SLICE // max(nx, 1))
        for r0 in range(self._rows_done, ny, rows):
            if stop is not None and stop():
                raise SearchStopped(f"stopped while building the map of {n} unit cells (0 expansions)")
            r1 = min(ny, r0 + rows)
            a, b = r0 * nx, r1 * nx
            self.x0[a:b].reshape(r1 - r0, nx)[:] = cols
            self.y0[a:b].reshape(r1 - r0, nx)[:] = np.arange(r0, r1, dtype=np.int32)[:, None]
            for arr, v in ((self.w, 1), (self.h, 1), (self.alive, 1), (self.first_child, -1), (self.parent, -1)):
                arr[a:b] = v
            np.subtract(1.0, flat[a:b], out=self.gray[a:b])
            self._rows_done = r1

    # -- storage -------------------------------------------------------------------------------------
    def _alloc(self, cap: int, lazy: bool = False) -> None:
        """Per-cell arrays of ``cap`` slots; ``lazy``: all zeros (pages cost nothing until written, so a
        caller filling them in slices under a time limit pays as it goes)."""
        for name, dtype, unused in _FIELDS:
            setattr(self, name, np.zeros(cap, dtype) if lazy or unused == 0 else np.full(cap, unused, dtype))

    def _reserve(self, extra: int) -> None:
        need = self.n + extra
        cap = self.x0.shape[0]
        if need <= cap:
            return
        new = max(need, 2 * cap)
        for name, dtype, unused in _FIELDS:
            old = getattr(self, name)
            arr = np.full(new, unused, dtype)
            arr[: old.shape[0]] = old
            setattr(self, name, arr)

    @property
    def capacity(self) -> int:
        return int(self.x0.shape[0])

    def copy(self) -> CellMap:
        new = object.__new__(CellMap)
        new.grid = self.grid
        new.chunk = self.chunk
        new.mx = self.mx
        for name, _, _ in _FIELDS:
            setattr(new, name, getattr(self, name).copy())
        new.n = self.n
        new._stamp = self._stamp
        if hasattr(self, "_rows_done"):
            new._rows_done = self._rows_done
        return new

    # -- queries -------------------------------------------------------------------------------------
    @property
    def n_leaves(self) -> int:
        return int(self.alive[: self.n].sum())

    def leaf_ids(self) -> np.ndarray:
        return np.flatnonzero(self.alive[: self.n]).astype(np.int32)

    def leaves(self) -> dict[str, np.ndarray]:
        """Leaf records as plain arrays: ``id, x0, y0, w, h, gray``."""
        ids = self.leaf_ids()
        return {"id": ids, "x0": self.x0[ids].copy(), "y0": self.y0[ids].copy(), "w": self.w[ids].copy(),
                "h": self.h[ids].copy(), "gray": self.gray[ids].copy()}

    def rect(self, c: int) -> tuple[int, int, int, int]:
        return (int(self.x0[c]), int(self.y0[c]), int(self.w[c]), int(self.h[c]))

    def is_leaf(self, c: int) -> bool:
        return 0 <= c < self.n and bool(self.alive[c])

    def grayness(self, c: int) -> float:
        return float(self.gray[c])

    @property
    def owner(self) -> np.ndarray:
        """Raster ``[iy, ix]`` of the leaf id covering each unit cell (materialised on demand: O(area))."""
        out = np.empty(self.grid.shape, np.int32)
        K.fill_owner(self.n, self.x0, self.y0, self.w, self.h, self.alive, out)
        return out

    def leaf_at(self, u: float, v: float) -> int:
        """Leaf containing the point (u, v) in grid units (points on the far border map inside)."""
        ny, nx = self.grid.shape
        if not (0.0 <= u <= nx and 0.0 <= v <= ny):
            raise ValueError(f"point ({u}, {v}) is outside the grid [0, {nx}] x [0, {ny}]")
        return self.leaf_at_cell(min(int(u), nx - 1), min(int(v), ny - 1))

    def leaf_at_cell(self, ix: int, iy: int) -> int:
        ny, nx = self.grid.shape
        if not (0 <= ix < nx and 0 <= iy < ny):
            raise ValueError(f"cell ({ix}, {iy}) is outside the {nx} x {ny} grid")
        return int(K.locate(ix, iy, self.x0, self.y0, self.w, self.h, self.alive, self.first_child,
                            self.chunk[0], self.chunk[1], self.mx))

    def neighbors(self, c: int) -> np.ndarray:
        """Leaves sharing an edge or a corner with leaf ``c`` (corner moves obey no-corner-cutting)."""
        if not self.is_leaf(c):
            raise ValueError(f"cell {c} is not a leaf")
        self._stamp += 1
        out = np.empty(2 * (self.w[c] + self.h[c]) + 4, np.int32)
        k = K.neighbors(c, self.x0, self.y0, self.w, self.h, self.alive, self.first_child, self.chunk[0],
                        self.chunk[1], self.mx, self.grid.blocked, self.mark, self._stamp, out)
        return out[:k]

    def portal(self, a: int, b: int) -> tuple[float, float, float, float]:
        """Shared boundary of adjacent leaves a and b: (x0, y0, x1, y1) in grid units."""
        out = np.empty(4, np.float64)
        K.portal(a, b, self.x0, self.y0, self.w, self.h, out)
        return (out[0], out[1], out[2], out[3])

    def children(self, c: int) -> np.ndarray:
        """Cells that replaced a decomposed cell (empty for a leaf)."""
        f = int(self.first_child[c])
        if f < 0:
            return np.empty(0, np.int32)
        return np.arange(f, f + int(self.n_child[c]), dtype=np.int32)

    def descendant_leaves(self, c: int) -> list[int]:
        """The leaves that now cover cell ``c`` (``[c]`` if it is still a leaf)."""
        out: list[int] = []
        stack = [int(c)]
        while stack:
            x = stack.pop()
            if self.alive[x]:
                out.append(x)
            else:
                stack.extend(int(k) for k in self.children(x))
        return out

    def descendant_leaves_of(self, cells) -> np.ndarray:
        """Unique leaves covering any of the given cells (vectorised ``descendant_leaves``)."""
        ids = np.ascontiguousarray(cells, dtype=np.int32)
        out = np.empty(max(self.n, 1), np.int32)
        k = K.descendants(ids, self.alive, self.first_child, self.n_child, out)
        return np.unique(out[:k])

    def portal_chain(self, cells) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) endpoint arrays of the portals along a chain of adjacent leaves."""
        ids = np.ascontiguousarray(cells, dtype=np.int32)
        m = max(ids.shape[0] - 1, 0)
        left = np.empty((m, 2))
        right = np.empty((m, 2))
        K.portal_chain(ids, self.x0, self.y0, self.w, self.h, left, right)
        return left, right

    # -- changes -------------------------------------------------------------------------------------
    def decompose(self, cells) -> np.ndarray:
        """Decompose each given leaf into 4 (unit cells and non-leaves are skipped). Returns new ids."""
        ids = np.unique(np.asarray(cells, dtype=np.int32).ravel())
        if ids.size and (ids.min() < 0 or ids.max() >= self.n):
            raise ValueError(f"cell ids out of range [0, {self.n}): {ids.min()}..{ids.max()}")
        self._reserve(4 * ids.size)
        start = self.n
        self.n = int(K.split_cells(ids, self.x0, self.y0, self.w, self.h, self.gray, self.alive,
                                   self.first_child, self.n_child, self.parent, self.grid.sat, self.n))
        return np.arange(start, self.n, dtype=np.int32)


# Unit maps kept per grid (flat MNHS): taken out while a search reads them (their ``mark`` scratch array
# is written by neighbour queries, so two threads never share one) and given back after it.
_unit_maps: "weakref.WeakKeyDictionary[CSpaceGrid, CellMap]" = weakref.WeakKeyDictionary()


def take_unit_map(grid: CSpaceGrid, stop: Callable[[], bool] | None = None) -> CellMap:
    """The unit-cell map of ``grid`` (chunk 1), built in slices under ``stop`` or resumed from where an
    earlier query's stop left it (``SearchStopped`` keeps the unfinished map for the next query). Give it
    back with ``give_unit_map`` after the search: its O(cells) memory is then neither filled again by
    the next query nor freed inside a time limit (freeing a 16 M-cell map cost 45-70 ms of CPU, 130-200
    ms at load, after the stop had fired; issue 15)."""
    cm = _unit_maps.pop(grid, None)
    if cm is None:
        cm = CellMap.__new__(CellMap)
        cm._init_unit(grid)
    try:
        cm._fill_unit(stop)
    except SearchStopped:
        give_unit_map(cm)
        raise
    return cm


def give_unit_map(cm: CellMap) -> None:
    """Keep ``cm`` (from ``take_unit_map``) for the next query on its grid."""
    _unit_maps[cm.grid] = cm
