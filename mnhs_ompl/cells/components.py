"""ComponentMap: connectivity-aware cells, a vertex per (chunk, free 4-connected component) (issue 11).

The paper's map (3.1) is a graph of variable-size cells whose grayness (eq. 2-3) is the free fraction of
the cell. A gray cell of that graph looks passable between any two of its sides, which on mazes and
clutter is false most of the time: each generation's path is then refuted by the next decomposition.
Here a chunk of ``chunk x chunk`` unit cells contributes one vertex per free 4-connected component of its
cells, and two components are adjacent only through a *portal*, a run of free cell pairs across their
chunk border. Every portal is a real crossing and every component is connected, so a path on this graph
always has a unit-grid path inside the cells of its components, and a unit path always maps to a path
on this graph (diagonal steps without corner cutting are two straight steps through free cells).

The grayness of a component (eq. 3 per component) is its unit cells over the chunk's unit cells: the
fraction of the chunk the component can use.

Building one costs one pass over the grid (flood fill per chunk, then the chunk borders); it depends on
the grid only, not on a query, so ``component_map`` keeps the last few per grid (a bounded cache).
"""
from __future__ import annotations

import math
import threading
import weakref

import numpy as np

from mnhs_ompl.cells import _components as K
from mnhs_ompl.cspace import CSpaceGrid


class ComponentMap:
    """The component graph of ``grid`` at chunk size ``chunk`` (flat arrays, CSR adjacency)."""

    def __init__(self, grid: CSpaceGrid, chunk: int = 16):
        chunk = int(chunk)
        if chunk < 1:
            raise ValueError(f"chunk size must be >= 1, got {chunk}")
        self.grid = grid
        self.chunk = chunk
        blocked = grid.blocked
        ny, nx = blocked.shape
        self.nx, self.ny = nx, ny
        self.label = np.empty(nx * ny, np.int32)
        stack = np.empty(chunk * chunk, np.int64)
        n, self.size, sx, sy, self.comp_chunk, area = K.label_chunks(blocked, grid.sat, chunk, self.label, stack)
        self.n = n = int(n)
        self.mx = -(-nx // chunk)
        self.cx = sx / self.size
        self.cy = sy / self.size
        # grayness per component (eq. 3 over the component): its unit cells over the chunk's
        self.gray = self.size / area.astype(np.float64)
        nb = ((nx - 1) // chunk) * ny + ((ny - 1) // chunk) * nx
        out = np.empty((max(nb, 1), 6), np.int32)
        npor = int(K.border_portals(self.label, nx, ny, chunk, out))
        self.portals = out[:npor].copy()
        self.npor = npor
        p = self.portals
        self.pmx = 0.5 * (p[:, 2] + p[:, 4]).astype(np.float64)
        self.pmy = 0.5 * (p[:, 3] + p[:, 5]).astype(np.float64)
        self.indptr = np.empty(n + 1, np.int64)
        self.nbr = np.empty(2 * npor, np.int32)
        self.pid = np.empty(2 * npor, np.int32)
        K.build_csr(n, self.portals, npor, self.indptr, self.nbr, self.pid)

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.label, self.size, self.cx, self.cy, self.comp_chunk, self.gray,
                                      self.portals, self.pmx, self.pmy, self.indptr, self.nbr, self.pid))

    def component_at(self, ix: int, iy: int) -> int:
        """Component of unit cell (ix, iy); -1 when it is blocked."""
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            raise ValueError(f"cell ({ix}, {iy}) is outside the {self.nx} x {self.ny} grid")
        return int(self.label[iy * self.nx + ix])

    def neighbors(self, k: int) -> np.ndarray:
        """Components adjacent to component ``k`` through a portal (one entry per portal)."""
        if not 0 <= k < self.n:
            raise ValueError(f"component {k} out of range [0, {self.n})")
        return self.nbr[self.indptr[k]:self.indptr[k + 1]].copy()

    def cells(self, k: int) -> np.ndarray:
        """(m, 2) unit cells (ix, iy) of component ``k`` (O(grid): for inspection and tests)."""
        idx = np.flatnonzero(self.label == k)
        return np.stack([idx % self.nx, idx // self.nx], 1)


# -- a bounded cache of component maps per grid -----------------------------------------------------------
#: the labelled map is knowledge about the map, not the query: successive queries on one grid reuse it.
CACHE_BYTES = 256 * 2**20
_cache: "weakref.WeakKeyDictionary[CSpaceGrid, dict[int, ComponentMap]]" = weakref.WeakKeyDictionary()
_order: list[tuple[weakref.ref, int, int]] = []
_lock = threading.Lock()


def component_map(grid: CSpaceGrid, chunk: int, *, cache: bool = True) -> ComponentMap:
    """The ComponentMap of ``grid`` at ``chunk``, from the cache when it was built before.

    The cache holds maps up to ``CACHE_BYTES`` in total (oldest dropped first) and forgets a grid when
    the grid is garbage-collected. ``grid.blocked`` must not change after a map of it was built.
    """
    if not cache:
        return ComponentMap(grid, chunk)
    with _lock:
        per = _cache.get(grid)
        if per is not None and chunk in per:
            return per[chunk]
    cm = ComponentMap(grid, chunk)
    with _lock:
        _cache.setdefault(grid, {})[chunk] = cm
        _order.append((weakref.ref(grid), chunk, cm.nbytes))
        total = sum(b for r, _, b in _order if r() is not None)
        while total > CACHE_BYTES and len(_order) > 1:
            r, ck, b = _order.pop(0)
            g = r()
            if g is not None and g in _cache:
                _cache[g].pop(ck, None)
                total -= b
    return cm


def clear_cache() -> None:
    with _lock:
        _cache.clear()
        _order.clear()


