"""Run a benchmark campaign on a pool of processes (issue 8): tasks, retries, one merged database.

``run_campaign(campaign, out_dir, pool)`` submits every ``Task`` of the campaign (one OMPL Benchmark
experiment of one planner configuration on one world) to ``pool`` (``execute.LocalPool`` for serial or
``--workers N`` runs, ``ray_pool.RayPool`` for Ray). As each attempt finishes, the driver -- and only
the driver -- writes its OMPL log to ``<out>/logs/<task>.log`` and appends it to ``<out>/benchmark.db``
with OMPL's own statistics script in append mode (``-a``; the logs of attempts that ended together in
one call, so that on a large cluster the driver is not limited to one script start per task). A finished
task's results are therefore in the database as soon as it ends, whatever happens to the rest.

A failed attempt (crash, error, timeout, a log the statistics script rejects) is written to
``<out>/failures/<task>.attempt<k>.txt`` (reason and the end of its output) and the task is submitted
once more (``campaign.retries``, default 1); a task that fails every attempt is reported by name in
``CampaignResult.failed``. Nothing of a failed attempt reaches the database: its log exists only when
its process exited cleanly.

Files of an earlier campaign in ``out_dir`` (``benchmark.db``, ``logs/``, ``failures/``) are replaced;
``<out>/campaign.yaml`` is the campaign as run (overrides applied), so it can be run again as is.

In the database every task is one experiment named after its world (OMPL's script makes one experiment
per log); a run is identified by (experiment name, planner name, its number within that pair), which
``stats.run_keys`` lists and which does not depend on the scheduling.
"""
from __future__ import annotations

import pickle
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from mnhs_ompl.bench.campaign import Campaign, Task
from mnhs_ompl.bench.execute import AttemptResult
from mnhs_ompl.bench.stats import (
    PlannerSummary,
    experiment_setup,
    logs_to_database,
    planner_label,
    read_summaries,
)
from mnhs_ompl.errors import MnhsError
from mnhs_ompl.filenames import safe_stem


class Pool(Protocol):
    kind: str
    slots: int

    def describe(self) -> str: ...

    def submit(self, key: Any, name: str, spec: dict[str, Any], world_blob: bytes,
               timeout: float) -> None: ...

    def pending(self) -> int: ...

    def wait(self, on_tick: Callable[[], None] | None = None) -> list[tuple[Any, AttemptResult]]: ...

    def close(self, kill: bool = False) -> None: ...


@dataclass
class TaskReport:
    task: Task
    attempts: list[AttemptResult] = field(default_factory=list)
    log: Path | None = None

    @property
    def ok(self) -> bool:
        return bool(self.attempts) and self.attempts[-1].ok

    @property
    def retried(self) -> bool:
        return len(self.attempts) > 1


@dataclass
class CampaignResult:
    campaign: Campaign
    out_dir: Path
    database: Path | None
    reports: list[TaskReport]
    summaries: dict[str, list[PlannerSummary]]
    setup: dict[str, dict[str, float]]
    plots: list[Path]
    wall_s: float
    pool: str

    @property
    def logs(self) -> list[Path]:
        return [r.log for r in self.reports if r.log is not None]

    @property
    def failed(self) -> list[TaskReport]:
        return [r for r in self.reports if not r.ok]

    @property
    def recovered(self) -> list[TaskReport]:
        """Tasks that failed at first and succeeded when retried."""
        return [r for r in self.reports if r.ok and r.retried]


#: on_attempt(report, result of the attempt that just ended, final: no further attempt follows)
AttemptCallback = Callable[[TaskReport, AttemptResult, bool], None]


def task_spec(task: Task, attempt: int) -> dict[str, Any]:
    """What ``mnhs_ompl.bench.task`` needs besides the world: plain JSON values."""
    p = task.planner
    return {"task": task.name, "attempt": attempt, "planner": p.planner, "factory": p.factory,
            "settings": dict(p.settings),
            "name": p.name, "runs": task.runs, "time_limit": task.time_limit, "memory_mb": task.memory_mb,
            "simplify": task.simplify, "seed": task.seed}


def world_blobs(campaign: Campaign) -> dict[tuple[str, int], bytes]:
    """Every world of the campaign, loaded once and pickled (the worker needs neither the file nor its
    neighbours, e.g. a ROS map's image or a Moving AI scenario's map)."""
    from mnhs_ompl.worlds import load_world

    # query 0 is the default entry; only a Moving AI world takes a query (load_world refuses it elsewhere)
    return {(w.spec, w.query): pickle.dumps(load_world(w.spec, query=w.query or None)) for w in campaign.worlds}


def _fresh(out: Path) -> tuple[Path, Path, Path]:
    out.mkdir(parents=True, exist_ok=True)
    db, logs, failures = out / "benchmark.db", out / "logs", out / "failures"
    db.unlink(missing_ok=True)
    for d in (logs, failures):
        if d.is_dir():
            shutil.rmtree(d)
        d.mkdir()
    return db, logs, failures


def _merge(fresh: list[tuple[TaskReport, Path]], db: Path) -> None:
    """Append the logs of attempts that just ended, in one call of the statistics script when they all
    parse (it commits once, at the end, so a log it rejects leaves the database as it was), else one by
    one to find the log it rejects: that attempt becomes a failure."""
    if not fresh:
        return
    try:
        logs_to_database([log for _, log in fresh], db, append=True)
    except MnhsError:
        pass
    else:
        for rep, log in fresh:
            rep.log = log
        return
    for rep, log in fresh:
        try:
            logs_to_database([log], db, append=True)
            rep.log = log
        except MnhsError as e:
            log.unlink(missing_ok=True)
            res = rep.attempts[-1]
            res.ok, res.reason = False, f"merging its log failed: {e}"


def run_campaign(campaign: Campaign, out_dir: str | Path, pool: Pool, *,
                 on_attempt: AttemptCallback | None = None, on_tick: Callable[[], None] | None = None,
                 plots: bool = True) -> CampaignResult:
    """Run every task of ``campaign`` on ``pool``; see the module docstring. The pool is closed at the end
    (its processes killed when this is interrupted)."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    described = pool.describe()
    blobs = world_blobs(campaign)
    db, logs_dir, failures_dir = _fresh(out)
    (out / "campaign.yaml").write_text(campaign.to_yaml())
    tasks = campaign.tasks()
    reports = {t.index: TaskReport(t) for t in tasks}

    def submit(task: Task, attempt: int) -> None:
        blob = blobs[(task.world.spec, task.world.query)]
        pool.submit(task.index, task.name, task_spec(task, attempt), blob, campaign.timeout_for(task))

    try:
        for t in tasks:
            submit(t, 1)
        while pool.pending():
            finished = pool.wait(on_tick)
            fresh: list[tuple[TaskReport, Path]] = []
            for idx, res in finished:
                rep = reports[idx]
                rep.attempts.append(res)
                if res.ok:
                    log = logs_dir / f"{rep.task.slug}.log"
                    log.write_text(res.log_text or "")
                    fresh.append((rep, log))
            _merge(fresh, db)
            for idx, res in finished:
                rep = reports[idx]
                k = len(rep.attempts)
                if not res.ok:
                    (failures_dir / f"{rep.task.slug}.attempt{k}.txt").write_text(
                        f"task: {rep.task.name}\nattempt: {k}\nhost: {res.host}\nreason: {res.reason}\n"
                        f"seconds: {res.seconds:.2f}\n\n--- end of its output ---\n{res.output_tail}")
                final = res.ok or k > campaign.retries
                if not final:
                    submit(rep.task, k + 1)
                if on_attempt is not None:
                    on_attempt(rep, res, final)
    except BaseException:
        pool.close(kill=True)
        raise
    pool.close()
    database = db if db.exists() else None
    summaries = order_summaries(campaign, read_summaries(database)) if database else {}
    setup = experiment_setup(database) if database else {}
    pngs: list[Path] = []
    if plots and summaries:
        from mnhs_ompl.bench.boxplots import box_plots

        limit = max(t.time_limit for t in tasks)
        pngs = [box_plots(w, s, out / f"{safe_stem(w)}.png", limit) for w, s in summaries.items()]
    return CampaignResult(campaign, out, database, [reports[t.index] for t in tasks], summaries, setup, pngs,
                          time.perf_counter() - t0, described)


def order_summaries(campaign: Campaign,
                    summaries: dict[str, list[PlannerSummary]]) -> dict[str, list[PlannerSummary]]:
    """Worlds and planners in the campaign's order (the database's order depends on which task ended
    first)."""
    rank = {p.log_name: i for i, p in enumerate(campaign.planners)}
    worlds = [w.name for w in campaign.worlds]
    out = {}
    for w in sorted(summaries, key=lambda n: worlds.index(n) if n in worlds else len(worlds)):
        out[w] = sorted(summaries[w], key=lambda s: rank.get(planner_label(s.planner), len(rank)))
    return out
