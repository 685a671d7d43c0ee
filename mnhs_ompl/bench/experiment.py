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

``benchmark_experiment`` is the unit both front ends share: one experiment (one world, any planner
configurations) written as one OMPL log. ``run_benchmark`` runs it for every world in this process;
campaigns (``mnhs_ompl.bench.campaign_run``, issue 8) run it for one (world, planner, settings) per
process.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import ompl.tools as ot

from mnhs_ompl.bench.stats import PlannerSummary, logs_to_database, read_summaries
from mnhs_ompl.collision import FclChecker
from mnhs_ompl.errors import MnhsError
from mnhs_ompl.ompl_bridge.baselines import GRID, check_planner_name, make_planner
from mnhs_ompl.ompl_bridge.spaces import make_problem
from mnhs_ompl.filenames import safe_stem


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


#: one planner configuration of an experiment: (planner name, settings, name in the log or None)
PlannerConfig = tuple[str, dict[str, Any], str | None]


#: seconds the untimed warm-up solve of a grid planner may take (a cold numba cache compiles in it)
WARM_UP_LIMIT_S = 60.0


def load_factory(spec: str) -> Callable[..., Any]:
    """The planner factory ``"module:callable"`` of a campaign entry (the module on the Python path of
    the process that reads the campaign and of every task's process). It is called as
    ``factory(si, world, settings, name, attempt=1, runs=1)``: the space information, the world (None
    when the campaign is checked), the entry's settings and name, the task's attempt (1 = first) and runs;
    it returns an ``ob.Planner``."""
    import importlib

    mod, sep, attr = spec.partition(":")
    if not sep or not mod or not attr:
        raise MnhsError(f"planner factory {spec!r} is not 'module:callable'")
    try:
        fn = getattr(importlib.import_module(mod), attr)
    except ImportError as e:
        raise MnhsError(f"cannot import the planner factory's module {mod!r} ({e})") from None
    except AttributeError:
        raise MnhsError(f"module {mod!r} has no planner factory {attr!r}") from None
    if not callable(fn):
        raise MnhsError(f"planner factory {spec!r} is not callable")
    return fn


def build_planner(key: str, si: Any, world: Any, settings: dict[str, Any], name: str | None = None) -> Any:
    """``make_planner`` for one configuration; ``name`` replaces the planner's own name in the log."""
    planner = make_planner(key, si, world=world if key in GRID else None, **settings)
    if name:
        planner.setName(name)
    return planner


def benchmark_experiment(world: Any, planners: Sequence[PlannerConfig], log: str | Path, *, runs: int = 10,
                         time_limit: float = 5.0, memory_mb: float = 4096.0, simplify: bool = False,
                         on_run: RunCallback | None = None,
                         factory: Callable[..., Any] | None = None, warm_up: bool = True) -> dict[str, Any]:
    """One OMPL Benchmark experiment (named after the world) of ``planners`` on ``world``, saved as OMPL's
    log file ``log``; returns the grid setup recorded as experiment parameters. ``factory`` (default
    ``build_planner``, same signature) makes each planner.

    ``warm_up``: each grid planner first solves the problem once, untimed and unrecorded, in a separate
    ``SimpleSetup``, so that loading its numba kernels (0.2-0.5 s per process, more when they compile)
    is not charged to its first recorded run; a campaign runs every experiment in a fresh process.
    Sampling planners have nothing to load and are not warmed up."""
    factory = factory or build_planner
    t0 = time.perf_counter()
    grid = world.cspace
    build = time.perf_counter() - t0
    setup = {"cells": grid.nx * grid.ny, "resolution": world.resolution, "cspace_build_time": build}
    checker = FclChecker(world)
    ss = make_problem(world, checker)
    si = ss.getSpaceInformation()
    bm = ot.Benchmark(ss, world.name)
    bm.addExperimentParameter("cells", "INTEGER", str(grid.nx * grid.ny))
    bm.addExperimentParameter("resolution", "REAL", repr(float(world.resolution)))
    bm.addExperimentParameter("cspace_build_time", "REAL", f"{build:.6f}")
    # the Python planner objects must outlive the benchmark that holds their C++ side
    keep: list[Any] = []
    if warm_up and factory is build_planner:
        for k, st, nm in planners:
            if k in GRID:
                ss_w = make_problem(world, checker)
                p_w = factory(k, ss_w.getSpaceInformation(), world, dict(st), nm)
                ss_w.setPlanner(p_w)
                # not timed, so it runs to the end: kernels it did not reach (compiled lazily on a
                # cold cache) would otherwise be charged to the first recorded run
                ss_w.solve(max(float(time_limit), WARM_UP_LIMIT_S))
                keep += [ss_w, p_w]
    timed = [factory(k, si, world, dict(st), nm) for k, st, nm in planners]
    keep += timed
    for p in timed:
        bm.addPlanner(p)
    counter = {"planner": "", "run": 0}

    def pre(planner) -> None:
        name = planner.getName()
        if name != counter["planner"]:
            counter["planner"], counter["run"] = name, 0
        if on_run is not None:
            on_run(world.name, name, counter["run"], False)

    def post(planner, _run) -> None:
        if on_run is not None:
            on_run(world.name, planner.getName(), counter["run"], True)
        counter["run"] += 1

    bm.setPreRunEvent(pre)
    bm.setPostRunEvent(post)
    req = ot.Request(float(time_limit), float(memory_mb), int(runs), 0.05, False, False, bool(simplify))
    bm.benchmark(req)
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    if not bm.saveResultsToFile(str(log)):
        raise OSError(f"OMPL could not write {log}")
    del bm, keep
    return setup


def run_benchmark(worlds: Sequence[Any], planners: Sequence[str], *, runs: int = 10, time_limit: float = 5.0,
                  out_dir: str | Path = "bench", memory_mb: float = 4096.0, simplify: bool = False,
                  settings: dict[str, dict[str, Any]] | None = None, on_run: RunCallback | None = None,
                  plots: bool = True) -> BenchResult:
    """Benchmark every planner on every world in this process; see the module docstring for the files."""
    keys = [check_planner_name(p) for p in planners]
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
        log = out / f"{safe_stem(world.name)}.log"
        setup[world.name] = benchmark_experiment(
            world, [(k, settings.get(k, {}), None) for k in keys], log, runs=runs, time_limit=time_limit,
            memory_mb=memory_mb, simplify=simplify, on_run=on_run)
        logs.append(log)
    database = logs_to_database(logs, out / "benchmark.db")
    summaries = read_summaries(database)
    from mnhs_ompl.bench.boxplots import box_plots  # matplotlib: not needed by a campaign's task processes

    pngs = [box_plots(w, s, out / f"{w}.png", time_limit) for w, s in summaries.items()] if plots else []
    return BenchResult(out, logs, database, pngs, summaries, setup)
