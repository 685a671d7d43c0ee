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

Building one costs one pass over the grid (bit masks of the chunk rows, their runs joined by union-find,
then the chunk borders); it depends on the grid only, not on a query, so ``component_map`` keeps the last
few per grid (a bounded cache).
"""
from __future__ import annotations

import math
import threading
import weakref
from typing import Callable

import numpy as np

from mnhs_ompl.cells import _components as K
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import SearchStopped


#: unit cells labelled (or border cells scanned) between two calls of stop() (a few milliseconds)
BUILD_SLICE = 1 << 16
#: portals of one pair of components on one border at most this many cells apart form one crossing
CROSSING_GAP = 8


def _free_words(blocked: np.ndarray) -> np.ndarray:
    """Rows of ``blocked`` as bit masks of their free cells for ``label_bits``: bit i of ``words[y, j]``
    is cell (64 j + i, y); one zero word more a row (a chunk row may straddle two words)."""
    ny, nx = blocked.shape
    nw = (nx + 63) // 64 + 1
    out = np.zeros((ny, 8 * nw), np.uint8)
    # packbits fills a row's last byte with zeros (blocked): no free cell past the grid's side
    out[:, :(nx + 7) // 8] = np.packbits(~blocked, axis=1, bitorder="little")
    return out.view("<u8")


class _Build:
    """A ComponentMap under construction: labelling, then borders, in slices of about ``BUILD_SLICE``
    cells with ``stop()`` asked between them; an interrupted build goes on where it stopped."""

    def __init__(self, grid: CSpaceGrid, chunk: int):
        self.grid = grid
        self.chunk = chunk
        ny, nx = grid.blocked.shape
        self.nx, self.ny = nx, ny
        self.mx = -(-nx // chunk)
        self.label = np.empty(nx * ny, np.int32)
        self.nbands = -(-ny // chunk)
        nrun = K.band_runs(nx, chunk)
        self.bits = chunk <= K.WORD_CHUNK
        if self.bits:  # a chunk row is one 64-bit word (``label_bits``); the workspace is one chunk's runs
            per = chunk * ((chunk + 1) // 2) + 2
            self.mrow = np.empty(chunk, np.uint64)
            self.rs, self.re, self.rpar, self.lid = (np.empty(per, np.int32) for _ in range(4))
            self.acc = np.empty(per, np.int64)
            self.rstart = np.empty(chunk + 1, np.int32)
        else:
            self.rx0, self.rx1, self.rpar, self.rid = (np.empty(nrun, np.int32) for _ in range(4))
            self.rstart = np.empty(chunk * self.mx + 1, np.int32)
        cap = max(1024, 2 * nrun)
        self.size = np.empty(cap, np.int64)
        self.sx = np.empty(cap)
        self.sy = np.empty(cap)
        self.chunk_of = np.empty(cap, np.int32)
        self.area = np.empty(cap, np.int64)
        self.ncomp = 0
        self.next_band = 0
        self.nlines = (nx - 1) // chunk + (ny - 1) // chunk
        nb = ((nx - 1) // chunk) * ny + ((ny - 1) // chunk) * nx
        self.out = np.empty((max(nb, 1), 6), np.int32)
        self.npor = 0
        self.next_line = 0

    @property
    def done(self) -> bool:
        return self.next_line >= self.nlines and self.next_band >= self.nbands

    @property
    def progress(self) -> float:
        return (self.next_band + self.next_line) / max(1, self.nbands + self.nlines)

    def run(self, stop: Callable[[], bool] | None) -> None:
        """Build on until done; ``SearchStopped`` (the work so far kept) when ``stop()`` says so."""
        c = self.chunk
        per = max(1, BUILD_SLICE // (c * self.nx))
        while self.next_band < self.nbands:
            if stop is not None and stop():
                raise SearchStopped(f"stopped while labelling the component map ({self.progress:.0%} built)")
            b1 = self.nbands if stop is None else min(self.nbands, self.next_band + per)
            if self.bits:
                y0 = self.next_band * c
                words = _free_words(self.grid.blocked[y0:min(b1 * c, self.ny)])
                self.next_band, self.ncomp = K.label_bits(words, y0, self.nx, self.ny, c, self.label,
                                                          self.next_band, b1, self.ncomp, self.size, self.sx,
                                                          self.sy, self.chunk_of, self.area, self.mrow, self.rs,
                                                          self.re, self.rpar, self.lid, self.acc, self.rstart)
            else:
                self.next_band, self.ncomp = K.label_bands(self.grid.blocked, self.grid.sat, c, self.label,
                                                           self.rx0, self.rx1, self.rpar, self.rid, self.rstart,
                                                           self.next_band, b1, self.ncomp, self.size, self.sx,
                                                           self.sy, self.chunk_of, self.area)
            if self.next_band < b1:  # the per-component arrays are full: grow them and go on
                for name in ("size", "sx", "sy", "chunk_of", "area"):
                    old = getattr(self, name)
                    new = np.empty(2 * old.shape[0] + K.band_runs(self.nx, c), old.dtype)
                    new[:self.ncomp] = old[:self.ncomp]
                    setattr(self, name, new)
        per = max(1, BUILD_SLICE // max(self.nx, self.ny))
        while self.next_line < self.nlines:
            if stop is not None and stop():
                raise SearchStopped(f"stopped while joining the component map ({self.progress:.0%} built)")
            l1 = self.nlines if stop is None else min(self.nlines, self.next_line + per)
            self.npor = int(K.border_portals(self.label, self.nx, self.ny, c, self.out, self.npor, self.next_line, l1))
            self.next_line = l1


class ComponentMap:
    """The component graph of ``grid`` at chunk size ``chunk`` (flat arrays, CSR adjacency).

    ``stop`` is asked every ``BUILD_SLICE`` cells of the build (``SearchStopped`` when it says so).
    """

    def __init__(self, grid: CSpaceGrid, chunk: int = 16, *, stop: Callable[[], bool] | None = None,
                 _build: _Build | None = None):
        chunk = int(chunk)
        if chunk < 1:
            raise ValueError(f"chunk size must be >= 1, got {chunk}")
        chunk = fit_chunk(grid, chunk)
        b = _build if _build is not None else _Build(grid, chunk)
        b.run(stop)
        self.grid = grid
        self.chunk = chunk
        self.nx, self.ny = b.nx, b.ny
        self.label = b.label
        n = self.n = int(b.ncomp)
        self.size = b.size[:n].copy()
        self.comp_chunk = b.chunk_of[:n].copy()
        self.mx = b.mx
        self.cx = b.sx[:n] / self.size
        self.cy = b.sy[:n] / self.size
        # grayness per component (eq. 3 over the component): its unit cells over the chunk's
        self.gray = self.size / b.area[:n].astype(np.float64)
        npor = b.npor
        self.portals = b.out[:npor].copy()
        self.npor = npor
        p = self.portals
        self.pmx = 0.5 * (p[:, 2] + p[:, 4]).astype(np.float64)
        self.pmy = 0.5 * (p[:, 3] + p[:, 5]).astype(np.float64)
        self.indptr = np.empty(n + 1, np.int64)
        self.nbr = np.empty(2 * npor, np.int32)
        self.pid = np.empty(2 * npor, np.int32)
        K.build_csr(n, self.portals, npor, self.indptr, self.nbr, self.pid)
        # crossings: the portals of one pair of components close together on one border merged (clutter
        # breaks a border into many short portals: 7 per crossing on a 10 % map), the vertices of the route
        # search; their CSR arrays as the portals'
        xs = np.empty_like(self.portals)
        nxr = int(K.merge_portals(self.portals, npor, CROSSING_GAP, 4, xs))
        self.crossings = xs[:nxr].copy()
        self.ncross = nxr
        self.xmx = 0.5 * (self.crossings[:, 2] + self.crossings[:, 4]).astype(np.float64)
        self.xmy = 0.5 * (self.crossings[:, 3] + self.crossings[:, 5]).astype(np.float64)
        self.xindptr = np.empty(n + 1, np.int64)
        self.xnbr = np.empty(2 * nxr, np.int32)
        self.xid = np.empty(2 * nxr, np.int32)
        K.build_csr(n, self.crossings, nxr, self.xindptr, self.xnbr, self.xid)

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.label, self.size, self.cx, self.cy, self.comp_chunk, self.gray,
                                      self.portals, self.pmx, self.pmy, self.indptr, self.nbr, self.pid,
                                      self.crossings, self.xmx, self.xmy, self.xindptr, self.xnbr, self.xid))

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
#: interrupted builds, by (id(grid), chunk); each holds its grid, so an id is not reused while kept
PARTIAL_KEEP = 2
_partial: "dict[tuple[int, int], _Build]" = {}


def fit_chunk(grid: CSpaceGrid, chunk: int) -> int:
    """``chunk`` no larger than the grid's longer side: a larger chunk labels the same single chunk, and
    the per-chunk work arrays (chunk x chunk cells) would grow with the number, not the map (a
    chunk of 10^5 asked for 37 GiB)."""
    return max(1, min(int(chunk), max(grid.blocked.shape)))


def component_map(grid: CSpaceGrid, chunk: int, *, cache: bool = True,
                  stop: Callable[[], bool] | None = None) -> ComponentMap:
    """The ComponentMap of ``grid`` at ``chunk``, from the cache when it was built before.

    The cache holds maps up to ``CACHE_BYTES`` in total (oldest dropped first) and forgets a grid when
    the grid is garbage-collected. ``grid.blocked`` must not change after a map of it was built.
    ``stop`` is asked during the build (``SearchStopped``); with ``cache`` an interrupted build is kept
    apart from the finished maps (the last ``PARTIAL_KEEP`` of them) and the next call resumes it.
    """
    if not cache:
        return ComponentMap(grid, chunk, stop=stop)
    if int(chunk) >= 1:
        chunk = fit_chunk(grid, chunk)
    with _lock:
        per = _cache.get(grid)
        if per is not None and chunk in per:
            return per[chunk]
        build = _partial.pop((id(grid), chunk), None)
    if build is None or build.grid is not grid:
        build = _Build(grid, int(chunk)) if int(chunk) >= 1 else None
    try:
        cm = ComponentMap(grid, chunk, stop=stop, _build=build)
    except SearchStopped:
        with _lock:
            while len(_partial) >= PARTIAL_KEEP:
                _partial.pop(next(iter(_partial)))
            _partial[(id(grid), chunk)] = build
        raise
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


def cached_component_map(grid: CSpaceGrid, chunk: int) -> ComponentMap | None:
    """The finished ComponentMap of ``grid`` at ``chunk`` when the cache holds one; never builds one."""
    if int(chunk) >= 1:
        chunk = fit_chunk(grid, chunk)
    with _lock:
        per = _cache.get(grid)
        return None if per is None else per.get(chunk)


def clear_cache() -> None:
    with _lock:
        _cache.clear()
        _order.clear()
        _partial.clear()


