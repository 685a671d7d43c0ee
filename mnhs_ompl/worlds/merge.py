"""Blocked cells of an occupancy grid as a modest number of axis-aligned boxes (issue 2, "Worlds").

Grid-sourced worlds (images, ROS maps, Moving AI maps) keep their occupancy grid as the truth
(``World.grid_blocked``); their ``obstacles`` are these merged boxes, so that geometric consumers (the
python-fcl collision checker, the pybullet scene) get a few thousand bodies rather than one per cell.
The rectangles are disjoint and cover exactly the blocked cells. Greedy, not minimal: a minimum
rectangle partition is not worth its cost here.
"""

from __future__ import annotations

import numpy as np
import shapely

from mnhs_ompl.worlds._merge import greedy_rectangles
from mnhs_ompl.worlds.model import Obstacle

__all__ = ["merge_rectangles", "merge_cells"]


def merge_rectangles(blocked: np.ndarray) -> np.ndarray:
    """Disjoint rectangles ``(ix, iy, w, h)`` (int32 array, one per row) covering the True cells exactly."""
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    if b.ndim != 2:
        raise ValueError(f"blocked must be a 2-D array, got shape {b.shape}")
    if b.size == 0 or not b.any():
        return np.zeros((0, 4), np.int32)
    return greedy_rectangles(b)


def merge_cells(
    blocked: np.ndarray,
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    height: float = 1.0,
) -> tuple[Obstacle, ...]:
    """Blocked cells as ``Obstacle(kind="cells")`` boxes in world units (metres, or cells for Moving AI)."""
    rects = merge_rectangles(blocked).astype(np.float64)
    if rects.shape[0] == 0:
        return ()
    ox, oy = origin
    x0 = ox + rects[:, 0] * resolution
    y0 = oy + rects[:, 1] * resolution
    w = rects[:, 2] * resolution
    h = rects[:, 3] * resolution
    boxes = shapely.box(x0, y0, x0 + w, y0 + h)
    cx = (x0 + 0.5 * w).tolist()
    cy = (y0 + 0.5 * h).tolist()
    ws = w.tolist()
    hs = h.tolist()
    return tuple(
        Obstacle("cells", g, float(height), center=(cx[i], cy[i]), size=(ws[i], hs[i]))
        for i, g in enumerate(boxes)
    )
