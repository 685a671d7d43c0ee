"""Exact rasterisation of world geometry onto the unit grid, and C-space inflation (``cspace_grid``).

Everything here takes primitive arguments (obstacles, grid shape, resolution, origin, inflation), not a
``World``: ``World.occupancy`` and ``World.cspace`` call in, never the other way round.

A unit cell is *blocked in the occupancy grid* when an obstacle overlaps its interior, and *blocked in
C-space* when some point of the closed cell square lies closer than the robot's inflation radius ``r`` to
an obstacle. This is conservative in the useful direction: every point of a free C-space cell has
clearance >= r, so any polyline that stays in the closure of free cells is collision-free for the disc
robot. Circles are tested analytically; polygons with shapely's exact distance, after two cheap
point-in-polygon filters (certainly blocked / certainly free) so that only a band of cells around each
obstacle's boundary needs the exact test.

Both tests carry a tolerance of ``1e-9`` cell (an overlap must be deeper, a distance shorter than
``r`` by more than that), so geometry placed exactly on cell edges, or exactly ``r`` from a cell, gives the
same grid whatever the floating-point rounding of ``origin + i * resolution``: a 0.4 m wall at 0.05 m
per cell is 8 cells wide, never 9. No real clearance is lost (1e-9 cell is far below any tolerance).
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import shapely

from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.worlds.obstacle import Obstacle

# cos of half the angle of one buffer segment at quad_segs=8 (8 segments per quarter circle)
_COS_QUAD8 = math.cos(math.pi / 32)
# floating-point tolerance of the exact tests, in cells (see the module docstring)
_TOL = 1e-9


def _candidate_window(shape: tuple[int, int], resolution: float, origin: tuple[float, float],
                      bounds: tuple[float, float, float, float], r: float):
    ox, oy = origin
    res = resolution
    x0, y0, x1, y1 = bounds
    ix0 = max(int(math.floor((x0 - r - ox) / res)) - 1, 0)
    iy0 = max(int(math.floor((y0 - r - oy) / res)) - 1, 0)
    ix1 = min(int(math.ceil((x1 + r - ox) / res)) + 1, shape[1])
    iy1 = min(int(math.ceil((y1 + r - oy) / res)) + 1, shape[0])
    return ix0, iy0, ix1, iy1


def rasterize_obstacles(obstacles: Iterable[Obstacle], shape: tuple[int, int], resolution: float,
                        origin: tuple[float, float], inflation: float) -> np.ndarray:
    """Boolean grid ``[iy, ix]`` of ``shape`` (ny, nx): cells blocked by ``obstacles`` grown by ``inflation``.

    Cell ``(ix, iy)`` covers ``[ox + ix*res, ox + (ix+1)*res) x [oy + iy*res, oy + (iy+1)*res)``.
    """
    ny, nx = shape
    res = float(resolution)
    ox, oy = origin
    out = np.zeros((ny, nx), dtype=bool)
    r = float(inflation)
    tol = _TOL * res
    for ob in obstacles:
        ix0, iy0, ix1, iy1 = _candidate_window((ny, nx), res, (ox, oy), ob.geometry.bounds, r)
        if ix0 >= ix1 or iy0 >= iy1:
            continue
        cx = ox + (np.arange(ix0, ix1) + 0.5) * res
        cy = oy + (np.arange(iy0, iy1) + 0.5) * res
        X, Y = np.meshgrid(cx, cy)
        if ob.kind == "circle":
            assert ob.center is not None and ob.radius is not None
            # distance from the circle centre to the closed square, minus the radius
            dx = np.maximum(np.abs(X - ob.center[0]) - 0.5 * res, 0.0)
            dy = np.maximum(np.abs(Y - ob.center[1]) - 0.5 * res, 0.0)
            hit = np.hypot(dx, dy) < ob.radius + r - tol
        else:
            geom = ob.geometry
            inner = geom if r == 0.0 else geom.buffer(r, quad_segs=8)
            # buffered polygons are inscribed in the true offset, so "inside" is certain
            hit = shapely.contains_xy(inner, X, Y)
            # A blocked cell's centre is within r + half a diagonal of the obstacle. The buffer polygon
            # is inscribed in the true offset (its chords sag by 1 - cos(pi / (4 * quad_segs))), so
            # its radius is scaled up to contain that whole band.
            reach = (r + 0.70711 * res) / _COS_QUAD8 * (1.0 + 1e-9) + 1e-9 * (1.0 + res)
            outer = geom.buffer(reach, quad_segs=8)
            maybe = shapely.contains_xy(outer, X, Y) & ~hit
            if maybe.any():
                bx = X[maybe]
                by = Y[maybe]
                shapely.prepare(geom)
                if r == 0.0:
                    # interior overlap deeper than tol: the square shrunk by tol still meets the obstacle
                    h = 0.5 * res - tol
                    exact = shapely.intersects(shapely.box(bx - h, by - h, bx + h, by + h), geom)
                else:
                    h = 0.5 * res
                    exact = shapely.distance(shapely.box(bx - h, by - h, bx + h, by + h), geom) < r - tol
                sub = hit[maybe]
                sub |= exact
                hit[maybe] = sub
        out[iy0:iy1, ix0:ix1] |= hit
    return out


def dilate_cells(blocked: np.ndarray, inflation_cells: float) -> np.ndarray:
    """Grow blocked unit squares by a disc: cell c is blocked if some blocked square is closer than r.

    The distance between the closed squares of cells offset by (dx, dy) is
    ``hypot(max(|dx|-1, 0), max(|dy|-1, 0))``; the structuring element is every offset closer than r.
    Each row offset is one horizontal max-filter done with a cumulative sum, so the cost is O(r * area).
    """
    r = float(inflation_cells)
    if r <= 0.0:
        return blocked.copy()
    ny, nx = blocked.shape
    # offsets beyond the grid cannot reach a cell: a robot larger than the map stays O(area * ny)
    R = min(int(math.ceil(r)) + 1, ny)
    out = blocked.copy()
    b = blocked.astype(np.int32)
    for dy in range(-R, R + 1):
        if abs(dy) >= ny:
            continue  # shifted entirely off the grid (and the slicing below would misalign)
        ey = max(abs(dy) - 1, 0)
        if ey >= r:
            continue
        # largest |dx| with hypot(max(|dx|-1,0), ey) < r
        k = int(math.floor(math.sqrt(max(r * r - ey * ey, 0.0)))) + 1
        while k > 0 and math.hypot(max(k - 1, 0), ey) >= r:
            k -= 1
        k = min(k, nx)  # a window of +-nx already covers the whole row
        # shift rows by dy
        src = np.zeros_like(b)
        if dy >= 0:
            src[dy:, :] = b[: ny - dy, :] if dy else b
        else:
            src[:dy, :] = b[-dy:, :]
        cs = np.zeros((ny, nx + 2 * k + 1), dtype=np.int32)
        np.cumsum(np.pad(src, ((0, 0), (k, k))), axis=1, out=cs[:, 1:])
        window = cs[:, 2 * k + 1 :] - cs[:, : nx]
        out |= window > 0
    return out


def border_band(shape: tuple[int, int], inflation_cells: float) -> np.ndarray:
    """Cells whose square comes closer than r (in cells) to the outside of the grid."""
    ny, nx = shape
    out = np.zeros(shape, dtype=bool)
    if inflation_cells <= 0.0:
        return out
    k = int(math.ceil(inflation_cells - 1e-12))
    # cell ix is closer than r to the left border when ix < r
    k = min(k, max(nx, ny))
    out[:, :k] = True
    out[:, max(nx - k, 0):] = True
    out[:k, :] = True
    out[max(ny - k, 0):, :] = True
    return out


def cspace_grid(shape: tuple[int, int], resolution: float, origin: tuple[float, float], inflation: float, *,
                obstacles: Iterable[Obstacle] = (), occupancy: np.ndarray | None = None,
                walled: bool = True) -> CSpaceGrid:
    """The C-space grid of a workspace: obstacles grown by ``inflation`` metres.

    With ``occupancy`` (a grid world: the unit occupancy is the truth) its blocked squares are dilated;
    otherwise ``obstacles`` are rasterised exactly. A ``walled`` workspace adds the ``border_band``.
    """
    r_cells = float(inflation) / float(resolution)
    if occupancy is not None:
        blocked = dilate_cells(np.asarray(occupancy, dtype=bool), r_cells)
    else:
        blocked = rasterize_obstacles(obstacles, shape, resolution, origin, inflation)
    if walled:
        blocked |= border_band(blocked.shape, r_cells)
    return CSpaceGrid(blocked, float(resolution), (float(origin[0]), float(origin[1])), float(inflation))
