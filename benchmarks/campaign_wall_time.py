"""Wall time of one benchmark campaign: serial vs ``--workers N`` vs a local Ray cluster (issue 8).

Runs the same campaign (default: the bundled ``five_worlds`` with 2 runs of at most 1 s per planner) on
each pool in turn and prints, per pool: wall time including starting the pool (a local Ray cluster takes
seconds to start), the campaign's own wall time, the sum of the tasks' process times (start-up, world
and C-space grid, warm-up, runs), the sum of OMPL's recorded run times, the speed-up over serial, and
the load average before and after (this machine is shared; other jobs disturb the numbers).

    python benchmarks/campaign_wall_time.py [--campaign five_worlds] [--runs 2] [--time-limit 1]
                                            [--workers 2] [--modes serial,workers,ray]
"""
from __future__ import annotations

import argparse
import os
import sqlite3
import tempfile
import time

from mnhs_ompl.bench.campaign import load_campaign
from mnhs_ompl.bench.campaign_run import run_campaign
from mnhs_ompl.bench.execute import LocalPool


def _run_time_sum(db) -> float:
    con = sqlite3.connect(str(db))
    try:
        return float(con.execute("SELECT SUM(time) FROM runs").fetchone()[0] or 0.0)
    finally:
        con.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaign", default="five_worlds")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--time-limit", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--modes", default="serial,workers,ray")
    args = ap.parse_args()
    campaign = load_campaign(args.campaign, runs=args.runs, time_limit=args.time_limit)
    n = len(campaign.tasks())
    print(f"campaign {campaign.name}: {n} tasks, {campaign.runs} runs of at most {campaign.time_limit:g} s; "
          f"{os.cpu_count()} cores")
    rows = []
    for mode in args.modes.split(","):
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        if mode == "serial":
            pool = LocalPool(1)
        elif mode == "workers":
            pool = LocalPool(args.workers)
        elif mode == "ray":
            from mnhs_ompl.bench.ray_pool import RayPool

            pool = RayPool(num_cpus=args.workers)
        else:
            raise SystemExit(f"unknown mode {mode!r}")
        started = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as out:
            res = run_campaign(campaign, out, pool, plots=False)
            total = time.perf_counter() - t0
            proc = sum(a.seconds for r in res.reports for a in r.attempts)
            runs = _run_time_sum(res.database) if res.database else 0.0
        rows.append((res.pool, total, started, res.wall_s, proc, runs, len(res.failed), load0,
                     os.getloadavg()[0]))
        print(f"{res.pool}: {total:.1f} s ({started:.1f} s to start the pool)", flush=True)
    base = rows[0][1]
    print("\n| pool | wall s (pool start) | campaign s | sum of task processes s | sum of OMPL run times s | "
          "speed-up | failed | load before/after |\n|---|---|---|---|---|---|---|---|")
    for pool, total, started, wall, proc, runs, failed, l0, l1 in rows:
        print(f"| {pool} | {total:.1f} ({started:.1f}) | {wall:.1f} | {proc:.1f} | {runs:.1f} | "
              f"{base / total:.2f} | {failed} | {l0:.1f} / {l1:.1f} |")
    os._exit(0)  # the OMPL bindings' leak report at exit is noise


if __name__ == "__main__":
    main()
