"""Pictures of worlds, cell maps and paths (matplotlib; written to files).

The module does not pick a backend: the ``mnhs`` command line selects Agg, notebooks keep theirs.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import matplotlib.pyplot as plt
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

if TYPE_CHECKING:
    from mnhs_ompl.cells import CellMap
    from mnhs_ompl.worlds.model import World


def _extent(world: World) -> list[float]:
    x0, y0, x1, y1 = world.bounds
    return [x0, x1, y0, y1]


def draw_world(ax, world: World, *, cspace: bool = True, cells: CellMap | None = None,
               endpoints: bool = True) -> None:
    """Obstacles (dark), inflated C-space obstacles (light red), start/goal, optionally a cell map."""
    ext = _extent(world)
    if cells is not None:
        lv = cells.leaves()
        res = world.resolution
        ox, oy = world.origin
        x0 = ox + lv["x0"] * res
        y0 = oy + lv["y0"] * res
        x1 = x0 + lv["w"] * res
        y1 = y0 + lv["h"] * res
        verts = np.stack([np.stack([x0, y0], 1), np.stack([x1, y0], 1), np.stack([x1, y1], 1),
                          np.stack([x0, y1], 1)], 1)
        g = lv["gray"]
        faces = np.stack([g, g, g, np.full_like(g, 1.0)], 1)
        ax.add_collection(PolyCollection(verts, facecolors=faces, edgecolors=(0.2, 0.4, 0.8, 0.5),
                                         linewidths=0.3, zorder=0))
    if cspace:
        cs = world.cspace.blocked.astype(float)
        rgba = np.zeros(cs.shape + (4,))
        rgba[..., 0] = 0.9
        rgba[..., 1] = 0.35
        rgba[..., 2] = 0.3
        rgba[..., 3] = 0.35 * cs
        ax.imshow(rgba, origin="lower", extent=ext, interpolation="nearest", zorder=1)
    occ = world.occupancy
    rgba = np.zeros(occ.shape + (4,))
    rgba[..., 3] = occ.astype(float) * 0.9
    ax.imshow(rgba, origin="lower", extent=ext, interpolation="nearest", zorder=2)
    if world.kind == "vector":
        for o in world.obstacles:
            geoms = getattr(o.geometry, "geoms", [o.geometry])
            for g in geoms:
                xs, ys = g.exterior.xy
                ax.plot(xs, ys, color="k", lw=0.6, zorder=3)
    if endpoints:
        cs = world.cspace
        for pose, color, label in ((world.start, "tab:green", "start"), (world.goal, "tab:red", "goal")):
            free = cs.is_free_point(pose.x, pose.y)
            ax.plot(pose.x, pose.y, "o", color=color, ms=7, zorder=6, label=label if free else f"{label} (in collision)",
                    mec="k" if free else "m", mew=0.8 if free else 2.5)
            if not free:
                ax.plot(pose.x, pose.y, "x", color="m", ms=12, mew=2.5, zorder=7)
            L = 0.04 * max(world.width, world.height)
            ax.annotate("", xy=(pose.x + L * np.cos(pose.yaw), pose.y + L * np.sin(pose.yaw)),
                        xytext=(pose.x, pose.y), arrowprops={"arrowstyle": "->", "color": color}, zorder=6)
    ax.set_xlim(ext[0], ext[1])
    ax.set_ylim(ext[2], ext[3])
    ax.set_aspect("equal")
    unit = "cells" if world.kind == "movingai" else "m"
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")


def draw_path(ax, points: Sequence[Sequence[float]], **kw) -> None:
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return
    kw.setdefault("lw", 1.5)
    kw.setdefault("zorder", 5)
    ax.plot(pts[:, 0], pts[:, 1], **kw)


def save(fig, path: str | Path) -> Path:
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def world_figure(world: World, *, cells: CellMap | None = None, title: str | None = None,
                 size: float = 7.0):
    fig, ax = plt.subplots(figsize=(size, size))
    draw_world(ax, world, cells=cells)
    ax.set_title(title or world.name)
    return fig, ax


def plot_plan(world: World, outcome, path: str | Path) -> Path:
    """The map, the raw path of every generation (light to dark) and the final path."""
    res = outcome.extra.get("result") if outcome.extra else None
    cells = getattr(res, "cellmap", None)
    fig, ax = world_figure(world, cells=cells, title=f"{world.name}: {outcome.planner} ({outcome.status})")
    gens = getattr(res, "generations", []) or []
    cmap = plt.get_cmap("viridis")
    for i, g in enumerate(gens):
        xs, ys = world.cspace.from_units(g.path_uv[:, 0], g.path_uv[:, 1])
        ax.plot(xs, ys, color=cmap(i / max(len(gens) - 1, 1)), lw=0.8, alpha=0.7, zorder=4,
                label="generations 1..n" if i == 0 else None)
    if outcome.waypoints:
        draw_path(ax, [w[:2] for w in outcome.waypoints], color="tab:orange", lw=2.0, label="final path")
    ax.legend(loc="upper left", fontsize=8)
    return save(fig, path)
