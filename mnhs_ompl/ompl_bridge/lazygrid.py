"""LazyValidityGrid: a C-space grid read from any OMPL state validity checker (issue 4, cell map source b).

This is what lets a user who has only a ``SpaceInformation`` (their own checker, no ``World``) drop the
grid planners in. The grid covers the R2 bounds of the SE2 space with square unit cells of side
``resolution`` (given, or the longest side divided by ``max_cells``).

What "exact at unit resolution" means here: a unit cell is free iff the user's checker accepts the
state at the cell centre (yaw 0, or every yaw in ``yaws``) and the centre satisfies the bounds. For a
point or disc robot (yaw-independent) this *is* the checker sampled on the unit lattice; it is an
approximation of the continuous free space in two ways: an obstacle thinner than a cell can fall
between centres, and a free centre does not make the whole cell free. The planners therefore never
trust the grid for the final answer: a path is EXACT only after ``si.checkMotion`` accepted every
segment of it.

Grayness of a coarse block (paper eq. 3, the free fraction of its unit cells) is *estimated* until the
block is known: ``samples`` unit cells drawn stratified (one per cell of a sqrt(samples)^2 lattice over
the block, seeded by the block so results are reproducible) are checked and the estimate is
``(free + 0.5) / (samples + 1)``. N = 36 (6 x 6 strata): the standard error of the estimate is at most
0.5 / 6 = 0.083, which is enough to rank cells in the fitness C(n), at 36 checks instead of 2500 for a
50 x 50 chunk; the +0.5 / +1 keeps estimates strictly between 0 and 1 so that no block is ever declared
certainly free or certainly blocked from samples alone -- only exact evaluation gives 0 or 1. Blocks of
at most ``samples`` cells, unit cells in particular, are evaluated exactly. Every check is cached per
unit cell, so nothing is checked twice.

What is lazy and what is not (measured in the module's test and the report): the current core reads
``blocked`` and the summed-area table ``sat`` directly (numba kernels of ``CellMap``); they are
properties here that evaluate every still-unknown cell on first access, in tiles of ``tile`` x ``tile``
cells. A core that calls ``ensure(x0, y0, w, h)`` for a region before reading ``blocked``/``sat`` there
(``CSpaceGrid.ensure`` would be a no-op) gets true laziness: the arrays are exact wherever ``ensure`` was
called, because a summed-area-table difference over a block only depends on the cells of that block.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mnhs_ompl.cspace import CSpaceGrid, summed_area_table

DEFAULT_SAMPLES = 36


class LazyValidityGrid(CSpaceGrid):
    """A ``CSpaceGrid`` whose cells are evaluated on demand with a user's validity function.

    ``valid(x, y, yaw) -> bool`` is the only thing it needs; ``from_space_information(si)`` wraps an OMPL
    ``SpaceInformation`` (its checker and its bounds).
    """

    def __init__(self, valid: Callable[[float, float, float], bool], bounds: Sequence[float], *,
                 resolution: float | None = None, max_cells: int = 1000, samples: int = DEFAULT_SAMPLES,
                 yaws: Sequence[float] = (0.0,), tile: int = 64):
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
        self.samples = int(samples)
        self.yaws = tuple(float(a) for a in yaws)
        self.tile = int(tile)
        self._blocked = np.zeros((self._ny, self._nx), dtype=bool)
        self._known = np.zeros((self._ny, self._nx), dtype=bool)
        self._sat: np.ndarray | None = None
        #: number of calls of the user's checker so far
        self.checks = 0

    @classmethod
    def from_space_information(cls, si: Any, **kw: Any) -> LazyValidityGrid:
        """Grid over the R2 bounds of an SE2 ``SpaceInformation``, checked with ``si.isValid``."""
        space = si.getStateSpace()
        b = space.getBounds()
        state = space.allocState()

        def valid(x: float, y: float, yaw: float) -> bool:
            state.setXY(x, y)
            state.setYaw(yaw)
            return bool(si.satisfiesBounds(state) and si.isValid(state))

        return cls(valid, (b.low[0], b.low[1], b.high[0], b.high[1]), **kw)

    def __repr__(self) -> str:
        return (f"LazyValidityGrid({self._nx}x{self._ny} cells of {self.resolution:g}, "
                f"{100 * self.known_fraction:.1f}% evaluated, {self.checks} checks)")

    # -- shape (without touching the lazy arrays) ---------------------------------------------------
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
    def known_fraction(self) -> float:
        return float(self._known.mean())

    # -- evaluation ---------------------------------------------------------------------------------
    def _evaluate(self, ix: np.ndarray, iy: np.ndarray) -> None:
        """Evaluate the unit cells (ix[k], iy[k]) that are not known yet."""
        todo = ~self._known[iy, ix]
        ix, iy = ix[todo], iy[todo]
        if ix.size == 0:
            return
        ox, oy = self.origin
        res = self.resolution
        xs = ox + (ix + 0.5) * res
        ys = oy + (iy + 0.5) * res
        valid = self._valid
        yaws = self.yaws
        out = np.empty(ix.size, dtype=bool)
        calls = 0
        for k in range(ix.size):
            x = float(xs[k])
            y = float(ys[k])
            free = True
            for a in yaws:
                calls += 1
                if not valid(x, y, a):
                    free = False
                    break
            out[k] = not free
        self.checks += calls
        self._blocked[iy, ix] = out
        self._known[iy, ix] = True
        self._sat = None

    def ensure(self, x0: int, y0: int, w: int, h: int) -> None:
        """Evaluate every unit cell of the block [x0, x0+w) x [y0, y0+h), tile by tile."""
        x0, y0 = max(int(x0), 0), max(int(y0), 0)
        x1, y1 = min(x0 + int(w), self._nx), min(y0 + int(h), self._ny)
        t = self.tile
        for ty in range(y0, y1, t):
            for tx in range(x0, x1, t):
                sub = self._known[ty:min(ty + t, y1), tx:min(tx + t, x1)]
                if sub.all():
                    continue
                jy, jx = np.nonzero(~sub)
                self._evaluate(jx + tx, jy + ty)

    def materialize(self) -> CSpaceGrid:
        """Evaluate every cell and return a plain ``CSpaceGrid`` with the same cells."""
        self.ensure(0, 0, self._nx, self._ny)
        return CSpaceGrid(self._blocked.copy(), self.resolution, self.origin, 0.0)

    # -- the CSpaceGrid interface -------------------------------------------------------------------
    @property
    def blocked(self) -> np.ndarray:  # type: ignore[override]
        """Full boolean grid; evaluates every unknown cell on first access (see the module docstring)."""
        self.ensure(0, 0, self._nx, self._ny)
        return self._blocked

    @blocked.setter
    def blocked(self, value: np.ndarray) -> None:
        raise AttributeError("LazyValidityGrid.blocked is computed from the validity checker")

    @property
    def sat(self) -> np.ndarray:  # type: ignore[override]
        self.ensure(0, 0, self._nx, self._ny)
        return self._table()

    @sat.setter
    def sat(self, value: np.ndarray) -> None:
        raise AttributeError("LazyValidityGrid.sat is computed from the validity checker")

    def _table(self) -> np.ndarray:
        if self._sat is None:
            self._sat = summed_area_table(self._blocked)
        return self._sat

    def blocked_count(self, x0, y0, w, h):
        """Exact blocked unit cells of block(s); evaluates those blocks first."""
        for a, b, c, d in np.broadcast(np.asarray(x0), np.asarray(y0), np.asarray(w), np.asarray(h)):
            self.ensure(int(a), int(b), int(c), int(d))
        s = self._table()
        return s[y0 + h, x0 + w] - s[y0, x0 + w] - s[y0 + h, x0] + s[y0, x0]

    def grayness(self, x0, y0, w, h):
        """Eq. 3 for one block or arrays of blocks: exact where known, else estimated from samples."""
        X0, Y0, W, H = np.broadcast_arrays(*(np.asarray(v, dtype=np.int64) for v in (x0, y0, w, h)))
        out = np.empty(X0.shape, dtype=float)
        for k in np.ndindex(X0.shape):
            out[k] = self._block_gray(int(X0[k]), int(Y0[k]), int(W[k]), int(H[k]))
        return out if out.ndim else float(out)

    def _block_gray(self, x0: int, y0: int, w: int, h: int) -> float:
        known = self._known[y0:y0 + h, x0:x0 + w]
        if w * h <= self.samples or known.all():
            self.ensure(x0, y0, w, h)
            return 1.0 - float(self._blocked[y0:y0 + h, x0:x0 + w].sum()) / (w * h)
        m = max(1, int(round(math.sqrt(self.samples))))
        rng = np.random.default_rng((x0, y0, w, h))
        ex = np.linspace(0, w, min(m, w) + 1).astype(np.int64)
        ey = np.linspace(0, h, min(m, h) + 1).astype(np.int64)
        gx, gy = np.meshgrid(np.arange(len(ex) - 1), np.arange(len(ey) - 1))
        lo_x, hi_x = ex[gx.ravel()], ex[gx.ravel() + 1]
        lo_y, hi_y = ey[gy.ravel()], ey[gy.ravel() + 1]
        ix = x0 + lo_x + (rng.random(lo_x.size) * (hi_x - lo_x)).astype(np.int64)
        iy = y0 + lo_y + (rng.random(lo_y.size) * (hi_y - lo_y)).astype(np.int64)
        self._evaluate(ix, iy)
        free = int((~self._blocked[iy, ix]).sum())
        return (free + 0.5) / (ix.size + 1.0)

    def is_free_point(self, x: float, y: float) -> bool:
        c = self.cell_of(x, y)
        if c is None:
            return False
        self.ensure(c[0], c[1], 1, 1)
        return not bool(self._blocked[c[1], c[0]])
