"""CSpaceGrid: the unit grid of the configuration space, with its summed-area table (paper eq. 3).

A leaf module (numpy only): ``worlds.raster.cspace_grid`` builds the grid of a world (the occupancy
inflated by the robot), ``World.cspace`` caches it. The summed-area table makes the grayness of any
axis-aligned block of unit cells an O(1) lookup: ``Grey(c) = 1 - blocked unit cells / unit cells
covered by c`` (eq. 3).

Coordinates: world metres <-> continuous grid units with ``to_units`` / ``from_units``; cell ``(i, j)``
spans ``[i, i+1) x [j, j+1)`` in grid units (arrays are indexed ``[iy, ix]``). ``check_endpoint`` is the
one start/goal check of every grid search.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mnhs_ompl.errors import InvalidEndpointError


def summed_area_table(blocked: np.ndarray) -> np.ndarray:
    """``sat[y, x]`` = number of blocked cells in ``blocked[:y, :x]`` (shape (ny+1, nx+1), int64)."""
    ny, nx = blocked.shape
    sat = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    np.cumsum(np.cumsum(blocked, axis=0, dtype=np.int64), axis=1, out=sat[1:, 1:])
    return sat


@dataclass(eq=False)
class CSpaceGrid:
    """Unit C-space grid: ``blocked[iy, ix]``, its resolution and origin, and a summed-area table."""

    blocked: np.ndarray
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    inflation: float = 0.0
    sat: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.blocked = np.ascontiguousarray(self.blocked, dtype=bool)
        if self.blocked.ndim != 2 or self.blocked.size == 0:
            raise ValueError(f"blocked grid must be a non-empty 2-D array, got shape {self.blocked.shape}")
        self.sat = summed_area_table(self.blocked)

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape  # type: ignore[return-value]

    @property
    def nx(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def ny(self) -> int:
        return int(self.blocked.shape[0])

    def blocked_count(self, x0, y0, w, h):
        """Blocked unit cells in the block(s) ``[x0, x0+w) x [y0, y0+h)``; scalars or arrays."""
        s = self.sat
        return s[y0 + h, x0 + w] - s[y0, x0 + w] - s[y0 + h, x0] + s[y0, x0]

    def grayness(self, x0, y0, w, h):
        """Eq. 3: 1 - blocked / covered, for one block or arrays of blocks."""
        return 1.0 - self.blocked_count(x0, y0, w, h) / (np.asarray(w) * np.asarray(h))

    def to_units(self, x: float, y: float) -> tuple[float, float]:
        """World metres -> continuous grid units (cell (i, j) spans [i, i+1) x [j, j+1))."""
        return ((x - self.origin[0]) / self.resolution, (y - self.origin[1]) / self.resolution)

    def from_units(self, u, v):
        """Grid units -> world metres (scalars or arrays)."""
        return (self.origin[0] + np.asarray(u) * self.resolution, self.origin[1] + np.asarray(v) * self.resolution)

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """Cell (ix, iy) containing world point (x, y), or None outside the grid."""
        u, v = self.to_units(x, y)
        if not (0.0 <= u <= self.nx and 0.0 <= v <= self.ny):
            return None
        return (min(int(math.floor(u)), self.nx - 1), min(int(math.floor(v)), self.ny - 1))

    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """World coordinates of the centre of cell ``(ix, iy)``."""
        return (self.origin[0] + (ix + 0.5) * self.resolution, self.origin[1] + (iy + 0.5) * self.resolution)

    def is_free_point(self, x: float, y: float) -> bool:
        c = self.cell_of(x, y)
        return c is not None and not bool(self.blocked[c[1], c[0]])


def check_endpoints(grid: CSpaceGrid | np.ndarray, start: Any, goal: Any, *,
                    cells: bool = False) -> tuple[tuple[int, int], tuple[int, int]]:
    """The free unit cells ``(ix, iy)`` of a search's start and goal, or ``InvalidEndpointError(which, why)``.

    ``grid`` is the C-space grid the search runs on (a ``CSpaceGrid`` or its ``blocked[iy, ix]`` array).
    ``start`` and ``goal`` are in grid units ``(u, v)`` (the far border belongs to the last cell), or with
    ``cells=True`` cells ``(ix, iy)`` of two integers. The one endpoint check of every grid search.
    """
    blocked = grid.blocked if isinstance(grid, CSpaceGrid) else np.asarray(grid)
    return _endpoint_cell(blocked, "start", start, cells), _endpoint_cell(blocked, "goal", goal, cells)


def _endpoint_cell(blocked: np.ndarray, which: str, point: Any, cell: bool) -> tuple[int, int]:
    ny, nx = blocked.shape
    if cell:
        try:
            ix, iy = (int(v) for v in point)
            if (ix, iy) != tuple(point):
                raise ValueError
        except (TypeError, ValueError):
            problem = f"must be a cell (ix, iy) of two integers, got {point!r}"
            raise InvalidEndpointError(which, problem) from None
        if not (0 <= ix < nx and 0 <= iy < ny):
            raise InvalidEndpointError(which, f"cell {(ix, iy)} is outside the {nx} x {ny} grid")
        if blocked[iy, ix]:
            raise InvalidEndpointError(which, f"cell {(ix, iy)} is blocked")
        return ix, iy
    u, v = (float(c) for c in point)
    if not (math.isfinite(u) and math.isfinite(v) and 0.0 <= u <= nx and 0.0 <= v <= ny):
        raise InvalidEndpointError(which, f"({u:g}, {v:g}) is outside the grid [0, {nx}] x [0, {ny}]")
    ix, iy = min(int(u), nx - 1), min(int(v), ny - 1)
    if blocked[iy, ix]:
        raise InvalidEndpointError(which, f"({u:g}, {v:g}) is in collision (C-space cell {ix}, {iy})")
    return ix, iy
