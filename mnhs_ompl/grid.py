"""CSpaceGrid: the unit grid of the configuration space, with its summed-area table (paper eq. 3).

Built once per world. ``blocked`` is the occupancy grid inflated by the robot (see ``worlds.raster``);
the summed-area table makes the grayness of any axis-aligned block of unit cells an O(1) lookup:
``Grey(c) = 1 - blocked unit cells / unit cells covered by c`` (eq. 3).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import World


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

    @classmethod
    def from_world(cls, world: World) -> CSpaceGrid:
        from mnhs_ompl.worlds.raster import border_band, dilate_cells, rasterize_obstacles

        r = world.robot.inflation
        r_cells = r / world.resolution
        if world.grid_blocked is not None:
            blocked = dilate_cells(world.grid_blocked, r_cells)
        else:
            blocked = rasterize_obstacles(world, r) if r > 0 else world.occupancy.copy()
        if world.walled:
            blocked |= border_band(world.shape, r_cells)
        return cls(blocked, world.resolution, world.origin, r)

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
        return (self.origin[0] + np.asarray(u) * self.resolution, self.origin[1] + np.asarray(v) * self.resolution)

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """Cell (ix, iy) containing world point (x, y), or None outside the grid."""
        u, v = self.to_units(x, y)
        if not (0.0 <= u <= self.nx and 0.0 <= v <= self.ny):
            return None
        return (min(int(math.floor(u)), self.nx - 1), min(int(math.floor(v)), self.ny - 1))

    def is_free_point(self, x: float, y: float) -> bool:
        c = self.cell_of(x, y)
        return c is not None and not bool(self.blocked[c[1], c[0]])
