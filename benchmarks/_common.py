"""Shared plumbing of the issue-7 benchmark scripts: paths, inputs, timing, tables, figures.

Not a package module: the scripts run as ``python benchmarks/NAME.py`` and import this file from their
own folder. Everything here is measurement plumbing; no algorithm lives here.
"""
from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "out"
#: the development workspace keeps shared data beside the repository (absent on a user's clone)
MOVINGAI = Path(__file__).resolve().parents[1].parent / "shared" / "movingai"
WORLDS = ["free", "single", "scalability", "scatter", "maze"]


def load_note() -> str:
    """One line about the machine's load, printed with every table (the machine is shared)."""
    try:
        la = os.getloadavg()
        load = f"load average {la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f} (1/5/15 min)"
    except OSError:
        load = "load average unavailable"
    return f"{load} on {os.cpu_count()} CPUs; {time.strftime('%Y-%m-%d %H:%M:%S')}"


def median(xs: Iterable[float]) -> float:
    xs = list(xs)
    return statistics.median(xs) if xs else float("nan")


def timed(fn: Callable[..., Any], *args: Any, **kw: Any) -> tuple[float, Any]:
    """(wall seconds by ``time.perf_counter``, result) of one call ``fn(*args, **kw)``."""
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def timed_cpu(fn: Callable[..., Any], *args: Any, **kw: Any) -> tuple[float, float, Any]:
    """(wall seconds, CPU seconds of this process, result) of one call: on a shared machine the CPU
    time is less disturbed by other jobs (everything here runs single-threaded in this process)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    out = fn(*args, **kw)
    c1 = time.process_time()
    return time.perf_counter() - t0, c1 - c0, out


def build_cspace(world: Any) -> Any:
    """A fresh (uncached) ``CSpaceGrid`` of ``world``, as ``World.cspace`` builds it: for timing the build."""
    from mnhs_ompl.worlds.raster import cspace_grid

    return cspace_grid(world.shape, world.resolution, world.origin, world.robot.inflation,
                       obstacles=world.obstacles, occupancy=world.grid_blocked, walled=world.walled)


def rotations(items: Sequence[Any], k: int) -> list[Any]:
    """``items`` rotated by k: repeat k runs the planners in a different order, so that load noise and
    cache effects of "who runs first" hit every planner equally over the repeats."""
    k %= max(len(items), 1)
    return list(items[k:]) + list(items[:k])


# ---------------------------------------------------------------------------------------------------
# inputs


@dataclass
class MovingAICase:
    name: str
    map_path: Path
    queries: list  # mnhs_ompl.worlds.movingai.Query, possibly a sample


def movingai_cases(folder: Path = MOVINGAI, per_map: int | None = None) -> list[MovingAICase]:
    """Every ``.map.scen`` of ``folder`` with its queries; ``per_map`` takes an evenly spaced sample
    (every k-th query, so all difficulty buckets stay represented). Empty when the folder is absent."""
    from mnhs_ompl.worlds.movingai import read_scenario

    if not folder.is_dir():
        return []
    cases = []
    for scen in sorted(folder.glob("*.map.scen")):
        qs = read_scenario(scen)
        if per_map is not None and per_map < len(qs):
            idx = np.unique(np.round(np.linspace(0, len(qs) - 1, per_map)).astype(int))
            qs = [qs[i] for i in idx]
        cases.append(MovingAICase(scen.name.removesuffix(".map.scen"), scen.with_name(qs[0].map), qs))
    return cases


@dataclass
class WorldQuery:
    """A bundled world's C-space grid and its one query, in grid units and as cells (ix, iy)."""
    name: str
    grid: Any  # mnhs_ompl.cspace.CSpaceGrid
    start_uv: tuple[float, float]
    goal_uv: tuple[float, float]
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]


def world_queries(names: Iterable[str]) -> list[WorldQuery]:
    from mnhs_ompl.worlds import load_world

    out = []
    for name in names:
        w = load_world(name)
        g = w.cspace
        out.append(WorldQuery(name, g, g.to_units(*w.start.xy), g.to_units(*w.goal.xy), g.cell_of(*w.start.xy),
                              g.cell_of(*w.goal.xy)))
    return out


def movingai_missing_message(folder: Path = MOVINGAI) -> str:
    return (f"note: {folder} is not present (only in the development workspace): "
            "Moving AI maps skipped, bundled worlds only")


def warm_up() -> None:
    """Load (or compile) every numba kernel the planners use, on the small world, before timing."""
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar
    from mnhs_ompl.worlds import load_world

    w = load_world("small")
    g = w.cspace
    for _ in range(2):
        hmnhs(g, g.to_units(*w.start.xy), g.to_units(*w.goal.xy))
        grid_astar(g.blocked, g.cell_of(*w.start.xy), g.cell_of(*w.goal.xy))


# ---------------------------------------------------------------------------------------------------
# output


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], *,
                caption: str | None = None, left: int = 1) -> None:
    """A rich table; the first ``left`` columns are left-aligned (names), the rest right-aligned."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(title), caption=escape(caption) if caption else None, caption_justify="left")
    for i, c in enumerate(columns):
        table.add_column(escape(c), justify="left" if i < left else "right")
    for r in rows:
        table.add_row(*(escape(str(v)) for v in r))
    Console(width=400).print(table)  # tables take their natural width; never wrapped by a narrow pipe


def fmt_ms(s: float | None, digits: int = 1) -> str:
    if s is None or not np.isfinite(s):
        return "-"
    ms = s * 1e3
    if ms < 10:
        digits = max(digits, 2)
    return f"{ms:.{digits}f}"


def fmt(x: float | None, spec: str = ".3f") -> str:
    if x is None or not np.isfinite(x):
        return "-"
    return format(x, spec)


def figure_path(name: str, output: Path | None) -> Path:
    p = output if output is not None else OUT / name
    p.parent.mkdir(parents=True, exist_ok=True)
    return p


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def done(paths: Iterable[Path]) -> None:
    for p in paths:
        print(f"wrote {p}")
    print(load_note())
    sys.stdout.flush()
