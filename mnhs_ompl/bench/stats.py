"""Benchmark statistics: OMPL's own log -> SQLite conversion, and per-planner summaries read back from it.

The conversion is done by ``ompl_benchmark_statistics.py`` as shipped inside the ``ompl`` package
(``python -m ompl.ompl_benchmark_statistics -d DB LOG...``), so the database is exactly what Planner
Arena (plannerarena.org) reads. A run counts as a *success* when OMPL's status is "Exact solution",
the solution is not approximate and OMPL's own ``PathGeometric.check()`` (column ``correct_solution``)
accepted it. Times and lengths are summarised over successful runs as median and interquartile range.

``time`` is OMPL's solve time, which for anytime planners (RRT*, BIT*, PRM under Benchmark) is the time
limit; ``first_times`` is the time of the first solution: the first progress sample (every 0.05 s) with a
finite best cost for planners that report progress, else the solve time.
"""
from __future__ import annotations

import importlib.util
import sqlite3
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mnhs_ompl.errors import MnhsError

EXACT = 6  # OMPL's enum value of "Exact solution" (table ``enums`` of the database)


def stats_script() -> Path:
    """Where ``ompl_benchmark_statistics.py`` lives in the installed ``ompl`` package."""
    spec = importlib.util.find_spec("ompl.ompl_benchmark_statistics")
    if spec is None or spec.origin is None:
        raise MnhsError("ompl_benchmark_statistics.py is not part of the installed ompl package")
    return Path(spec.origin)


def logs_to_database(logs: Sequence[str | Path], database: str | Path, *, append: bool = False) -> Path:
    """Convert OMPL benchmark logs into a SQLite database with OMPL's statistics script: a new database,
    or with ``append`` added to an existing one (the script's ``-a``; every log becomes one experiment)."""
    database = Path(database)
    stats_script()
    cmd = [sys.executable, "-m", "ompl.ompl_benchmark_statistics", *(["-a"] if append else []),
           "-d", str(database), *map(str, logs)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or not database.exists():
        lines = [ln for ln in (proc.stderr or proc.stdout).splitlines()
                 if ln.strip() and not ln.startswith(("nanobind", " - leaked"))]
        raise MnhsError(f"ompl_benchmark_statistics failed on {', '.join(map(str, logs))}: "
                        f"{lines[-1] if lines else 'exit status ' + str(proc.returncode)}")
    return database


def experiment_setup(database: str | Path) -> dict[str, dict[str, float]]:
    """Per experiment name: the grid recorded by ``benchmark_experiment`` (``cells``, and the median
    ``cspace_build_time`` over the experiments of that name: a campaign has one per task)."""
    con = sqlite3.connect(str(database))
    try:
        cols = {d[1] for d in con.execute("PRAGMA table_info(experiments)")}
        if not {"cells", "cspace_build_time"} <= cols:
            return {}
        rows = con.execute("SELECT name, cells, cspace_build_time FROM experiments ORDER BY id").fetchall()
    finally:
        con.close()
    grouped: dict[str, list[tuple[float, float]]] = {}
    for name, cells, build in rows:
        grouped.setdefault(name, []).append((float(cells or 0), float(build or 0.0)))
    return {name: {"cells": v[0][0], "cspace_build_time": float(np.median([b for _, b in v]))}
            for name, v in grouped.items()}


def run_keys(database: str | Path) -> list[tuple[str, str, int]]:
    """Every stored run as (experiment name, planner name, run number within that pair, from 0), sorted:
    the identity of a run however the campaign was scheduled (ids and experiment rows differ)."""
    con = sqlite3.connect(str(database))
    try:
        rows = con.execute("SELECT e.name, p.name FROM runs r JOIN experiments e ON r.experimentid = e.id "
                           "JOIN plannerConfigs p ON r.plannerid = p.id ORDER BY r.id").fetchall()
    finally:
        con.close()
    seen: dict[tuple[str, str], int] = {}
    keys = []
    for exp, planner in rows:
        n = seen.get((exp, planner), 0)
        seen[(exp, planner)] = n + 1
        keys.append((exp, planner, n))
    return sorted(keys)


@dataclass
class PlannerSummary:
    experiment: str
    planner: str
    runs: int
    successes: int
    times: list[float] = field(default_factory=list)
    lengths: list[float] = field(default_factory=list)
    first_times: list[float] = field(default_factory=list)
    statuses: dict[str, int] = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else 0.0

    @staticmethod
    def spread(values: Sequence[float]) -> tuple[float, float, float] | None:
        """(median, q1, q3), or None without values."""
        if not values:
            return None
        q1, med, q3 = np.percentile(np.asarray(values, dtype=float), [25, 50, 75])
        return float(med), float(q1), float(q3)


def planner_label(name: str) -> str:
    """OMPL logs geometric planners as ``geometric_<name>``; show the planner's own name."""
    return name[len("geometric_"):] if name.startswith("geometric_") else name


def read_summaries(database: str | Path) -> dict[str, list[PlannerSummary]]:
    """Per experiment (world), one summary per planner configuration, in database order."""
    con = sqlite3.connect(str(database))
    try:
        enums = dict(con.execute("SELECT value, description FROM enums WHERE name = 'status'").fetchall())
        # OMPL's script makes a column per property some run reported: when no run found a solution
        # there is no approximate_solution, correct_solution or solution_length column at all
        have = {d[1] for d in con.execute("PRAGMA table_info(runs)")}
        sel = ", ".join(f"r.{c}" if c in have else "NULL" for c in
                        ("status", "approximate_solution", "correct_solution", "time", "solution_length"))
        rows = con.execute(
            f"SELECT e.name, p.name, {sel}, r.id FROM runs r JOIN experiments e ON r.experimentid = e.id "
            "JOIN plannerConfigs p ON r.plannerid = p.id ORDER BY e.id, p.id, r.id").fetchall()
        cols = {d[1] for d in con.execute("PRAGMA table_info(progress)")}
        first: dict[int, float] = {}
        if "best_cost" in cols:
            first = dict(con.execute("SELECT runid, MIN(time) FROM progress WHERE best_cost IS NOT NULL "
                                     "AND best_cost < 1e300 GROUP BY runid").fetchall())
    finally:
        con.close()
    out: dict[str, dict[str, PlannerSummary]] = {}
    for exp, planner, status, approx, correct, t, length, run_id in rows:
        label = planner_label(planner)
        s = out.setdefault(exp, {}).setdefault(label, PlannerSummary(exp, label, 0, 0))
        s.runs += 1
        key = enums.get(status, str(status))
        s.statuses[key] = s.statuses.get(key, 0) + 1
        if status == EXACT and not approx and correct and t is not None:
            s.successes += 1
            s.times.append(float(t))
            s.first_times.append(min(float(first.get(run_id, t)), float(t)))
            if length is not None:
                s.lengths.append(float(length))
    return {exp: list(d.values()) for exp, d in out.items()}


def runs_per_planner(database: str | Path) -> dict[tuple[str, str], int]:
    """(experiment, planner label) -> number of runs stored."""
    con = sqlite3.connect(str(database))
    try:
        rows = con.execute("SELECT e.name, p.name, COUNT(*) FROM runs r JOIN experiments e ON "
                           "r.experimentid = e.id JOIN plannerConfigs p ON r.plannerid = p.id "
                           "GROUP BY e.name, p.name").fetchall()
    finally:
        con.close()
    return {(e, planner_label(p)): int(n) for e, p, n in rows}
