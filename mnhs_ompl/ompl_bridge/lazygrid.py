"""LazyValidityGrid: a C-space grid read on demand from any OMPL state validity checker (issue 12).

This is what lets a user who has only a ``SpaceInformation`` (their own checker, no ``World``) drop the
grid planners in. The grid covers the planar bounds of the space with square unit cells of side
``resolution``. A unit cell is *known* once the user's checker has been asked about the state at its
centre (yaw 0, or every yaw in ``yaws``); it is then free or blocked. Nothing is evaluated up front.

The paper's hierarchy (sections 3.1-3.3) needs two things from the map: the grayness (eq. 3, free
fraction) of coarse cells, and exact unit cells where the path runs. The grid serves both lazily:

- ``grayness(block)`` (what ``CellMap`` asks for its initial chunks) is exact for a fully known block or
  one of at most ``samples`` cells; otherwise an *estimate*: ``samples`` unit cells drawn stratified over
  the block (one per cell of a sqrt(samples)^2 lattice, seeded by the block, so estimates are
  reproducible; every check is cached per unit cell) give the free fraction p = (free + 0.5) / (n + 1)
  of the block's unknown part, its known part counts exactly. The +0.5 / +1 keeps an estimate strictly
  between 0 and 1: only exact evaluation says 0 or 1.
- ``blocked`` and ``sat`` (what the numba kernels read, e.g. to give the children of a decomposed cell
  their grayness) are the current knowledge, *optimistic*: an unknown cell reads as free. A search on this
  grid may therefore route through unknown cells; the planner then evaluates the unit cells along the
  proposed path (``ensure_path``), traces the outline of every obstacle found there near the path
  (``trace_obstacles``), and searches again, until the path lies on known free cells. A query evaluates
  the corridor and the obstacles it meets, not the map.
- ``mark_blocked(x, y)``: the planner found an invalid state inside a cell whose centre is valid (a thin
  obstacle caught by ``si.checkMotion``); the cell is blocked from then on (conservative).

The grid never proves anything about the continuous space (a centre sample misses thin obstacles and a
free centre does not make the cell free): the planners verify every final path with ``si.checkMotion``.

``stop`` (set by the planner during a solve) is polled every ``poll`` (16) checks; when it fires, evaluation
raises ``SearchStopped`` with everything evaluated so far kept, so no solve exceeds its time limit
because of the map.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.errors import MnhsError, SearchStopped
from mnhs_ompl.ompl_bridge import _trace

DEFAULT_SAMPLES = 16
#: unit cells of the largest grid the planner builds (memory: ~13 bytes per cell)
MAX_GRID_CELLS = 2048 * 2048


class LazyValidityGrid(CSpaceGrid):
    """A ``CSpaceGrid`` whose unit cells are evaluated on demand with a user's validity function.

    ``valid(x, y, yaw) -> bool`` is the only thing it needs; ``from_space_information(si)`` wraps an OMPL
    ``SpaceInformation`` (its checker and its bounds; SE2 or a 2-D real vector space).
    """

    def __init__(self, valid: Callable[[float, float, float], bool], bounds: Sequence[float], *,
                 resolution: float | None = None, max_cells: int = 1000, samples: int = DEFAULT_SAMPLES,
                 yaws: Sequence[float] = (0.0,), tile: int = 64, poll: int = 16):
        x0, y0, x1, y1 = (float(b) for b in bounds)
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"bounds must satisfy x0 < x1 and y0 < y1, got {tuple(bounds)}")
        if resolution is None:
            if max_cells < 1:
                raise ValueError(f"max_cells must be >= 1, got {max_cells}")
            resolution = max(x1 - x0, y1 - y0) / max_cells
        if not resolution > 0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        if samples < 1:
            raise ValueError(f"samples must be >= 1, got {samples}")
        self._valid = valid
        self._bounds = (x0, y0, x1, y1)
        self.resolution = float(resolution)
        self.origin = (x0, y0)
        self.inflation = 0.0  # the user's checker already contains the robot's footprint
        self._nx = max(1, math.ceil((x1 - x0) / resolution - 1e-9))
        self._ny = max(1, math.ceil((y1 - y0) / resolution - 1e-9))
        if self._nx * self._ny > MAX_GRID_CELLS:
            raise MnhsError(f"a {self._nx} x {self._ny} grid (resolution {resolution:g}) is larger than "
                            f"{MAX_GRID_CELLS} cells")
        self.samples = int(samples)
        self.yaws = tuple(float(a) for a in yaws)
        self.tile = int(tile)
        self.poll = int(poll)
        self._blocked = np.zeros((self._ny, self._nx), dtype=bool)
        self._known = np.zeros((self._ny, self._nx), dtype=bool)
        #: cells blocked by ``mark_blocked`` without the checker saying their centre is invalid
        self._marks = np.zeros((self._ny, self._nx), dtype=bool)
        self._sat = np.zeros((self._ny + 1, self._nx + 1), dtype=np.int64)
        self._dirty = self._ny  # first row of ``blocked`` whose summed-area rows are stale
        # the same for ``known``; int32 (at most 2048^2 cells): only this module reads it, half the traffic
        self._ksat = np.zeros((self._ny + 1, self._nx + 1), dtype=np.int32)
        self._kdirty = self._ny
        #: free fraction p of each sampled block's unknown part (see the module docstring)
        self._p: dict[tuple[int, int, int, int], float] = {}
        #: number of calls of the user's checker so far
        self.checks = 0
        #: cells blocked by ``mark_blocked`` (their centre was valid)
        self.marked = 0
        #: polled during evaluation; raise SearchStopped when it returns True (set by the planner)
        self.stop: Callable[[], bool] | None = None

    @classmethod
    def from_space_information(cls, si: Any, **kw: Any) -> LazyValidityGrid:
        """Grid over the planar bounds of ``si``'s space (SE2 or R^2), checked with ``si.isValid``."""
        from mnhs_ompl.ompl_bridge.spaces import is_se2, planar_bounds

        space = si.getStateSpace()
        state = space.allocState()
        bx0, by0, bx1, by1 = planar_bounds(space)
        is_valid = si.isValid
        # the hot loop of the map: one call per unit cell, so the state is set directly and the bounds
        # test (what si.satisfiesBounds checks of a planar state with a normalised yaw) is done here
        if is_se2(space):
            set_xy, set_yaw = state.setXY, state.setYaw
            two_pi = 2.0 * math.pi

            def valid(x: float, y: float, yaw: float) -> bool:
                if not (bx0 <= x <= bx1 and by0 <= y <= by1):
                    return False
                set_xy(x, y)
                set_yaw(math.remainder(yaw, two_pi))
                return bool(is_valid(state))
        else:
            def valid(x: float, y: float, yaw: float) -> bool:
                if not (bx0 <= x <= bx1 and by0 <= y <= by1):
                    return False
                state[0] = x
                state[1] = y
                return bool(is_valid(state))

        return cls(valid, planar_bounds(space), **kw)

    def __repr__(self) -> str:
        return (f"LazyValidityGrid({self._nx}x{self._ny} cells of {self.resolution:g}, "
                f"{100 * self.known_fraction:.2f}% evaluated, {self.checks} checks)")

    # -- shape ----------------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return (self._ny, self._nx)

    @property
    def nx(self) -> int:
        return self._nx

    @property
    def ny(self) -> int:
        return self._ny

    @property
    def known(self) -> np.ndarray:
        """``known[iy, ix]``: the checker has been asked about this cell (read-only view)."""
        v = self._known.view()
        v.flags.writeable = False
        return v

    @property
    def known_count(self) -> int:
        return int(self.known_count_in(0, 0, self._nx, self._ny))

    @property
    def known_fraction(self) -> float:
        return float(self._known.mean())

    # -- evaluation -----------------------------------------------------------------------------------
    def _evaluate(self, ix: np.ndarray, iy: np.ndarray, fresh: bool = False) -> None:
        """Evaluate the unit cells (ix[k], iy[k]) that are not known yet, polling ``stop``.

        ``fresh``: the caller knows the cells are unknown and distinct (the outline walk's waves), so the
        filtering is skipped (a few numpy calls, more than the checker's calls on a short wave)."""
        if not fresh:
            ix = np.asarray(ix, dtype=np.int64).ravel()
            iy = np.asarray(iy, dtype=np.int64).ravel()
            todo = ~self._known[iy, ix]
            ix, iy = ix[todo], iy[todo]
            if ix.size > 1:  # each cell once (clipped or overlapping requests repeat cells)
                flat = np.unique(iy * self._nx + ix)
                iy, ix = np.divmod(flat, self._nx)
        if ix.size == 0:
            return
        ox, oy = self.origin
        res = self.resolution
        xs = [ox + (i + 0.5) * res for i in ix.tolist()]
        ys = [oy + (j + 0.5) * res for j in iy.tolist()]
        valid = self._valid
        yaws = self.yaws
        stop = self.stop
        poll = self.poll
        out: list[bool] = []  # blocked?, one per cell evaluated so far
        calls = 0
        try:
            for s in range(0, len(xs), poll):
                if stop is not None and stop():
                    raise SearchStopped("stopped while evaluating the cell map")
                for x, y in zip(xs[s:s + poll], ys[s:s + poll]):
                    free = True
                    for a in yaws:
                        calls += 1
                        if not valid(x, y, a):
                            free = False
                            break
                    out.append(not free)
        finally:  # what was evaluated before a stop is kept
            n = len(out)
            self.checks += calls
            if n:
                row, brow = _trace.record(self._blocked, self._known, ix[:n], iy[:n], np.array(out, dtype=np.bool_))
                self._kdirty = min(self._kdirty, int(row))
                self._dirty = min(self._dirty, int(brow))

    def ensure(self, x0: int, y0: int, w: int, h: int) -> int:
        """Evaluate every unit cell of the block [x0, x0+w) x [y0, y0+h); returns the cells evaluated."""
        x0, y0 = max(int(x0), 0), max(int(y0), 0)
        x1, y1 = min(x0 + int(w), self._nx), min(y0 + int(h), self._ny)
        n = 0
        t = self.tile
        for ty in range(y0, y1, t):
            for tx in range(x0, x1, t):
                sub = self._known[ty:min(ty + t, y1), tx:min(tx + t, x1)]
                if sub.all():
                    continue
                jy, jx = np.nonzero(~sub)
                n += jx.size
                self._evaluate(jx + tx, jy + ty)
        return n

    def ensure_cells(self, ix: np.ndarray, iy: np.ndarray) -> int:
        """Evaluate the given unit cells (clipped to the grid); returns how many were unknown."""
        ix = np.clip(np.asarray(ix, dtype=np.int64).ravel(), 0, self._nx - 1)
        iy = np.clip(np.asarray(iy, dtype=np.int64).ravel(), 0, self._ny - 1)
        todo = ~self._known[iy, ix]
        if not todo.any():
            return 0
        flat = np.unique(iy[todo] * self._nx + ix[todo])
        iy, ix = np.divmod(flat, self._nx)
        self._evaluate(ix, iy)
        return int(flat.size)

    def ensure_path(self, pts_uv: np.ndarray, margin: int = 1) -> int:
        """Evaluate the unit cells a polyline (grid units) passes through, grown by ``margin`` cells.

        Returns how many of them were unknown. When it returns 0, every cell within ``margin`` of the
        polyline is known (and the search's verdict along it is exact on the grid).
        """
        ix, iy = cells_along(np.asarray(pts_uv, dtype=float).reshape(-1, 2), margin)
        return self.ensure_cells(ix, iy)

    def ensure_corridor(self, pts_uv: np.ndarray, margin: int = 1, trace_radius: int = 0) -> tuple[int, int]:
        """``ensure_path``, then ``trace_obstacles`` from every blocked cell it found (see both).

        Returns (unit cells evaluated, how many of them are blocked); (0, 0): the corridor was known."""
        ix, iy = cells_along(np.asarray(pts_uv, dtype=float).reshape(-1, 2), margin)
        ix = np.clip(ix, 0, self._nx - 1)
        iy = np.clip(iy, 0, self._ny - 1)
        todo = ~self._known[iy, ix]
        if not todo.any():
            return 0, 0
        flat = np.unique(iy[todo] * self._nx + ix[todo])
        iy, ix = np.divmod(flat, self._nx)
        blocked0 = int(self.blocked_count(0, 0, self._nx, self._ny))
        self._evaluate(ix, iy)
        n = int(flat.size)
        hit = self._blocked[iy, ix]
        if trace_radius > 0 and hit.any():
            n += self.trace_obstacles(ix[hit], iy[hit], trace_radius)
        return n, int(self.blocked_count(0, 0, self._nx, self._ny)) - blocked0

    def mark_blocked(self, x: float, y: float) -> bool:
        """Block the cell holding world point (x, y): an invalid state was found there (thin obstacle).

        Returns False when the cell was already blocked (nothing learned)."""
        c = self.cell_of(x, y)
        if c is None:
            return False
        ix, iy = c
        if self._known[iy, ix] and self._blocked[iy, ix]:
            return False
        self._marks[iy, ix] = True
        self._known[iy, ix] = True
        self._blocked[iy, ix] = True
        self._dirty = min(self._dirty, iy)
        self._kdirty = min(self._kdirty, iy)
        self.marked += 1
        return True

    def copy(self) -> LazyValidityGrid:
        """An independent grid with the same knowledge (and the same checker)."""
        new = object.__new__(LazyValidityGrid)
        new.__dict__.update(self.__dict__)
        for name in ("_blocked", "_known", "_marks", "_sat", "_ksat"):
            setattr(new, name, getattr(self, name).copy())
        new._p = dict(self._p)
        new.stop = None
        return new

    def refined(self, factor: int = 3) -> LazyValidityGrid:
        """A grid over the same bounds with cells ``factor`` (odd) times smaller that keeps what the
        checker said: with an odd factor the centre of cell (i, j) is the centre of the fine cell
        (f*i + f//2, f*j + f//2), so every centre evaluated here is known there without a call (cells
        blocked by ``mark_blocked`` are not: their centre is valid, the invalid state somewhere else in
        the cell, and the fine cell holding it is learned again if a path goes there)."""
        if factor < 3 or factor % 2 == 0:
            raise ValueError(f"factor must be odd and >= 3, got {factor}")
        fine = LazyValidityGrid(self._valid, self._bounds, resolution=self.resolution / factor,
                                samples=self.samples, yaws=self.yaws, tile=self.tile, poll=self.poll)
        iy, ix = np.nonzero(self._known & ~self._marks)
        fx, fy = factor * ix + factor // 2, factor * iy + factor // 2
        keep = (fx < fine.nx) & (fy < fine.ny)
        fx, fy, b = fx[keep], fy[keep], self._blocked[iy[keep], ix[keep]]
        fine._known[fy, fx] = True
        fine._blocked[fy, fx] = b
        fine._kdirty = fine._dirty = 0
        return fine

    def snapshot(self) -> CSpaceGrid:
        """A plain ``CSpaceGrid`` of the current knowledge (unknown cells free), for engines that label
        the whole grid (the components engine); it does not change when this grid learns more."""
        return CSpaceGrid(self._blocked.copy(), self.resolution, self.origin, 0.0)

    # -- the CSpaceGrid interface (current knowledge; unknown reads as free) --------------------------
    @property
    def blocked(self) -> np.ndarray:  # type: ignore[override]
        """Blocked unit cells as known so far; an unknown cell reads as free (see the module docstring)."""
        return self._blocked

    @blocked.setter
    def blocked(self, value: np.ndarray) -> None:
        raise AttributeError("LazyValidityGrid.blocked is computed from the validity checker")

    @property
    def sat(self) -> np.ndarray:  # type: ignore[override]
        """Summed-area table of the known blocked cells, brought up to date from the first changed row."""
        if self._dirty < self._ny:
            self._table(self._blocked, self._sat, self._dirty)
            self._dirty = self._ny
        return self._sat

    @sat.setter
    def sat(self, value: np.ndarray) -> None:
        raise AttributeError("LazyValidityGrid.sat is computed from the validity checker")

    def blocked_count(self, x0, y0, w, h):
        """Known blocked unit cells of block(s) (unknown cells count as free)."""
        s = self.sat
        return s[y0 + h, x0 + w] - s[y0, x0 + w] - s[y0 + h, x0] + s[y0, x0]

    @staticmethod
    def _table(arr: np.ndarray, sat: np.ndarray, y0: int) -> None:
        """Rows y0+1.. of the summed-area table ``sat`` of ``arr`` (the rows above are unchanged)."""
        out = sat[y0 + 1:, 1:]
        np.cumsum(arr[y0:], axis=1, dtype=sat.dtype, out=out)
        np.cumsum(out, axis=0, out=out)
        out += sat[y0, 1:]

    def known_count_in(self, x0, y0, w, h):
        """Known unit cells of block(s)."""
        if self._kdirty < self._ny:
            self._table(self._known, self._ksat, self._kdirty)
            self._kdirty = self._ny
        s = self._ksat
        return s[y0 + h, x0 + w] - s[y0, x0 + w] - s[y0 + h, x0] + s[y0, x0]

    def grayness(self, x0, y0, w, h):
        """Eq. 3 for one block or arrays of blocks: exact where known, else estimated from samples."""
        X0, Y0, W, H = (a.ravel() for a in np.broadcast_arrays(
            *(np.asarray(v, dtype=np.int64) for v in (x0, y0, w, h))))
        shape = np.broadcast(np.asarray(x0), np.asarray(y0), np.asarray(w), np.asarray(h)).shape
        keys = list(zip(X0.tolist(), Y0.tolist(), W.tolist(), H.tolist()))
        for key in keys:
            if key not in self._p:
                self._sample(*key)
        p = np.array([self._p[k] for k in keys], dtype=float)
        area = W * H
        n_known = self.known_count_in(X0, Y0, W, H)
        n_kb = self.blocked_count(X0, Y0, W, H)
        out = np.where(n_known == area, 1.0 - n_kb / area, (n_known - n_kb + p * (area - n_known)) / area)
        out = out.reshape(shape)
        return out if out.ndim else float(out)

    def _sample(self, x0: int, y0: int, w: int, h: int) -> None:
        """Check the stratified samples of a block (or all of a small block) and keep its p."""
        key = (x0, y0, w, h)
        if w * h <= self.samples:
            self.ensure(x0, y0, w, h)
            self._p[key] = 1.0
            return
        m = max(1, int(round(math.sqrt(self.samples))))
        rng = np.random.default_rng(key)
        ex = np.linspace(0, w, min(m, w) + 1).astype(np.int64)
        ey = np.linspace(0, h, min(m, h) + 1).astype(np.int64)
        gx, gy = np.meshgrid(np.arange(len(ex) - 1), np.arange(len(ey) - 1))
        lo_x, hi_x = ex[gx.ravel()], ex[gx.ravel() + 1]
        lo_y, hi_y = ey[gy.ravel()], ey[gy.ravel() + 1]
        ix = x0 + lo_x + (rng.random(lo_x.size) * (hi_x - lo_x)).astype(np.int64)
        iy = y0 + lo_y + (rng.random(lo_y.size) * (hi_y - lo_y)).astype(np.int64)
        self._evaluate(ix, iy)
        self._p[key] = (int((~self._blocked[iy, ix]).sum()) + 0.5) / (ix.size + 1.0)

    def trace_obstacles(self, ix: np.ndarray, iy: np.ndarray, radius: int) -> int:
        """Evaluate the outline of the blocked regions holding the blocked cells (ix, iy), within
        ``radius`` cells (Chebyshev) of one of them; returns the cells evaluated.

        A blocked cell with a known free 8-neighbour is on an outline; of its unknown 8-neighbours those
        next to a known free cell are evaluated (again as they become so: ``_trace.eligible``), and the
        outline cells among them expand in turn. So the cost is a band two cells wide along the outline
        of the free region the walk started from (its free layer and the outline), not the obstacle's
        area, nor the far side of a thin wall (neither ever touches a known free cell; the inner layer
        the walk used to evaluate only told it where the inside was). A blocked cell is taken as inside
        only once all its neighbours are known, so the walk goes round convex corners (``_trace``: one
        kernel call per wave, the checker called in between). After it, a search no longer tries to slip
        through the part of the obstacle it just ran into."""
        ix = np.asarray(ix, dtype=np.int64).ravel()
        iy = np.asarray(iy, dtype=np.int64).ravel()
        keep = self._blocked[iy, ix]
        ix, iy = ix[keep], iy[keep]
        if ix.size == 0:
            return 0
        nx, ny = self._nx, self._ny
        hits = _trace.hit_table(ix, iy, ny, nx)
        done = np.zeros((ny, nx), dtype=np.bool_)
        mark = np.zeros((ny, nx), dtype=np.int32)
        cx = np.empty(8 * ix.size, np.int64)
        cy = np.empty(8 * ix.size, np.int64)
        n, u = _trace.expand(ix, iy, self._known, done, hits, int(radius), mark, 1, cx, cy)
        evaluated = 0
        wave = 1
        while n:
            while u:  # what the wave's evaluations make eligible is evaluated in the same wave
                k, u = _trace.eligible(cx, cy, u, self._known, self._blocked)
                if k == 0:
                    break
                self._evaluate(cx[:k], cy[:k], fresh=True)
                evaluated += int(k)
            wave += 1
            cx, cy, n, u = _trace.wave(cx, cy, n, self._blocked, self._known, done, hits, int(radius), mark, wave)
        return evaluated

    def is_free_point(self, x: float, y: float) -> bool:
        c = self.cell_of(x, y)
        if c is None:
            return False
        self.ensure(c[0], c[1], 1, 1)
        return not bool(self._blocked[c[1], c[0]])


def cells_along(pts: np.ndarray, margin: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Unit cells (ix, iy) within ``margin`` cells (Chebyshev) of a polyline in grid units.

    Each segment is sampled every 0.25 cell, so every cell the segment passes through is included."""
    if pts.shape[0] == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    a, b = pts[:-1], pts[1:]
    # one array operation for all segments (a per-segment loop cost ~0.25 ms a path on short paths)
    n = np.maximum(1, np.ceil(4.0 * np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])).astype(np.int64))
    seg = np.repeat(np.arange(n.size), n)
    k = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n) + 1  # 1 .. n of each segment
    t = (k * (1.0 / n[seg]))[:, None]
    t[k == n[seg]] = 1.0  # as np.linspace: the segment's end exactly
    p = np.floor(np.vstack([pts[:1], a[seg] + t * (b[seg] - a[seg])])).astype(np.int64)
    if margin > 0:
        d = np.arange(-margin, margin + 1)
        dx, dy = np.meshgrid(d, d)
        p = (p[:, None, :] + np.stack([dx.ravel(), dy.ravel()], 1)[None, :, :]).reshape(-1, 2)
    return p[:, 0], p[:, 1]
