"""``run_benchmark``: ``ompl.tools.Benchmark`` over worlds x planners (issue 4, "Baselines and benchmarks").

For every world one ``SimpleSetup`` (``ompl_bridge.make_problem``: SE2, the world's python-fcl checker,
motion resolution tied to the grid) is shared by all planners, so they see the same validity checker,
start and goal. OMPL writes one log per world (``<out>/<world>.log``); OMPL's statistics script turns all
logs into one SQLite database (``<out>/benchmark.db``, Planner Arena compatible); one PNG of box plots per
world (``<out>/<world>.png``).

Each experiment records, as experiment parameters, the grid it plans on: ``cells`` (unit cells), the
``resolution`` in metres and ``cspace_build_time`` -- the time to rasterise the C-space grid once per
world. The grid planners build it in ``setup()`` (outside OMPL's timed ``solve``, like the collision
manager the sampling planners use), so it is reported here rather than hidden.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import ompl.tools as ot

from mnhs_ompl.bench.plots import box_plots
from mnhs_ompl.bench.stats import PlannerSummary, logs_to_database, read_summaries
from mnhs_ompl.ompl_bridge.baselines import GRID, check_planner_name, make_planner, require_available
from mnhs_ompl.ompl_bridge.spaces import make_problem
from mnhs_ompl.ompl_bridge.validity import FclChecker


@dataclass
class BenchResult:
    out_dir: Path
    logs: list[Path]
    database: Path
    plots: list[Path]
    summaries: dict[str, list[PlannerSummary]]
    setup: dict[str, dict[str, Any]] = field(default_factory=dict)


#: on_run(world name, planner name, run index (0-based), finished: bool)
RunCallback = Callable[[str, str, int, bool], None]


def run_benchmark(worlds: Sequence[Any], planners: Sequence[str], *, runs: int = 10, time_limit: float = 5.0,
                  out_dir: str | Path = "bench", memory_mb: float = 4096.0, simplify: bool = False,
                  settings: dict[str, dict[str, Any]] | None = None, on_run: RunCallback | None = None,
                  plots: bool = True) -> BenchResult:
    """Benchmark every planner on every world; see the module docstring for the files written."""
    keys = [check_planner_name(p) for p in planners]
    for k in keys:
        require_available(k)
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    if not time_limit > 0:
        raise ValueError(f"time limit must be positive, got {time_limit}")
    names = [w.name for w in worlds]
    if len(set(names)) != len(names):
        raise ValueError(f"world names must be distinct (the log files are named after them): {names}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = settings or {}
    logs: list[Path] = []
    setup: dict[str, dict[str, Any]] = {}
    for world in worlds:
        t0 = time.perf_counter()
        grid = world.cspace
        build = time.perf_counter() - t0
        setup[world.name] = {"cells": grid.nx * grid.ny, "resolution": world.resolution,
                             "cspace_build_time": build}
        checker = FclChecker(world)
        ss = make_problem(world, checker)
        si = ss.getSpaceInformation()
        bm = ot.Benchmark(ss, world.name)
        bm.addExperimentParameter("cells", "INTEGER", str(grid.nx * grid.ny))
        bm.addExperimentParameter("resolution", "REAL", repr(float(world.resolution)))
        bm.addExperimentParameter("cspace_build_time", "REAL", f"{build:.6f}")
        # the Python planner objects must outlive the benchmark that holds their C++ side
        keep = [make_planner(k, si, world=world if k in GRID else None, **settings.get(k, {})) for k in keys]
        for p in keep:
            bm.addPlanner(p)
        counter = {"planner": "", "run": 0}

        def pre(planner, _w=world.name, _c=counter) -> None:
            name = planner.getName()
            if name != _c["planner"]:
                _c["planner"], _c["run"] = name, 0
            if on_run is not None:
                on_run(_w, name, _c["run"], False)

        def post(planner, _run, _w=world.name, _c=counter) -> None:
            if on_run is not None:
                on_run(_w, planner.getName(), _c["run"], True)
            _c["run"] += 1

        bm.setPreRunEvent(pre)
        bm.setPostRunEvent(post)
        req = ot.Request(float(time_limit), float(memory_mb), int(runs), 0.05, False, False, bool(simplify))
        bm.benchmark(req)
        log = out / f"{world.name}.log"
        if not bm.saveResultsToFile(str(log)):
            raise OSError(f"OMPL could not write {log}")
        logs.append(log)
        del bm, keep
    database = logs_to_database(logs, out / "benchmark.db")
    summaries = read_summaries(database)
    pngs = [box_plots(w, s, out / f"{w}.png", time_limit) for w, s in summaries.items()] if plots else []
    return BenchResult(out, logs, database, pngs, summaries, setup)
