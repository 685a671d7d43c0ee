"""``mnhs bench``: OMPL benchmark campaigns, serial, in local processes or on Ray (issues 4 and 8).

    mnhs bench WORLD... [--planners a,b] [--runs N] [--time-limit S] [-o DIR]
    mnhs bench --campaign FILE.yaml|NAME [--runs N] [--time-limit S] [-o DIR]
    ... [--workers N] [--ray [ADDRESS]]

Either form is a campaign (``mnhs_ompl.bench.campaign``): every (world, planner configuration) is one
task, one ``ompl.tools.Benchmark`` experiment in its own process, so a crash in a binding costs that
task only (reported by name, retried once). Tasks run one at a time (default), in ``--workers N`` local
processes, or on a Ray cluster (``--ray``: a new local one, or the one at ADDRESS; Ray is the optional
extra ``pip install 'mnhs-ompl[ray]'``). Every task's OMPL log is appended as it ends to one SQLite
database with OMPL's statistics script. Printed: progress for the whole campaign, one table per world
(success rate; first-solution time, solve time and path length as median [q1-q3] over successful runs),
the files written and a summary of the failures. Exit status 1 when a task failed every attempt.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mnhs_ompl.cli.options import SEED_HELP, check_output_dir, seconds_type, seed_type
from mnhs_ompl.registry import DEFAULT_BENCH_PLANNERS, planner_names

DEFAULT = ",".join(DEFAULT_BENCH_PLANNERS)


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmark campaigns with ompl.tools.Benchmark (serial, processes, Ray)")
    p.add_argument("worlds", nargs="*", metavar="WORLD", help="bundled world names or world files")
    p.add_argument("--campaign", metavar="FILE", help="a campaign file (YAML) or a bundled campaign name "
                   "(chunk_sweep, five_worlds) instead of WORLD... and --planners")
    p.add_argument("--planners", help=f"comma-separated planner names (default {DEFAULT}; known: "
                   f"{', '.join(planner_names())})")
    p.add_argument("--runs", type=int, help="runs per planner and world (default 10; overrides the campaign)")
    p.add_argument("--time-limit", type=seconds_type, help="seconds per run (default 5; overrides the campaign)")
    p.add_argument("-o", "--output", default="bench", help="output directory (default ./bench)")
    p.add_argument("--workers", type=int, help="run N tasks at once in local processes (default 1: serial); "
                   "with --ray and no ADDRESS: the CPUs of the local Ray cluster")
    p.add_argument("--ray", nargs="?", const="", metavar="ADDRESS", help="run the tasks on Ray: the cluster "
                   "at ADDRESS (auto, HOST:PORT, ray://HOST:10001) or, without ADDRESS (or 'local'), a new "
                   "local one")
    p.add_argument("--memory", type=float, help="memory limit per run in MB (default 4096)")
    p.add_argument("--simplify", action="store_true", help="let OMPL simplify each solution (recorded "
                   "separately as simplified_* columns)")
    p.add_argument("--seed", type=seed_type, help=f"{SEED_HELP}; task i uses seed + i")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG box plots")
    p.set_defaults(func=run)


def _fmt(spread, digits: int) -> str:
    if spread is None:
        return "-"
    med, q1, q3 = spread
    return f"{med:.{digits}f} [{q1:.{digits}f}-{q3:.{digits}f}]"


def _campaign(args: argparse.Namespace):
    from mnhs_ompl.bench.campaign import load_campaign, parse_campaign
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.ompl_bridge.baselines import check_planner_name

    if args.runs is not None and args.runs < 1:
        raise MnhsError(f"--runs must be >= 1, got {args.runs}")
    if args.time_limit is not None and not args.time_limit > 0:
        raise MnhsError(f"--time-limit must be positive, got {args.time_limit}")
    overrides = {"runs": args.runs, "time_limit": args.time_limit, "memory_mb": args.memory,
                 "seed": args.seed, "simplify": True if args.simplify else None}
    if args.campaign:
        if args.worlds or args.planners:
            raise MnhsError("give the worlds and planners either in --campaign or on the command line, "
                            "not both")
        return load_campaign(args.campaign, **overrides)
    if not args.worlds:
        raise MnhsError("give WORLD... or --campaign FILE")
    planners = [p.strip() for p in (args.planners if args.planners is not None else DEFAULT).split(",")
                if p.strip()]
    if not planners:
        raise MnhsError("--planners is empty")
    keys = [check_planner_name(p) for p in planners]
    if len(set(keys)) != len(keys):
        raise MnhsError(f"--planners lists a planner twice: {args.planners}")
    data = {"name": "command-line", "worlds": list(args.worlds), "planners": keys,
            **{k: v for k, v in overrides.items() if v is not None}}
    return parse_campaign(data, "<command line>", base_dir=Path.cwd())


def _pool(args: argparse.Namespace):
    from mnhs_ompl.errors import MnhsError

    if args.ray is None:
        from mnhs_ompl.bench.execute import LocalPool

        return LocalPool(args.workers or 1)
    from mnhs_ompl.bench.ray_pool import RayPool

    if args.ray and args.workers is not None:
        raise MnhsError("--workers sizes a local Ray cluster only; with --ray ADDRESS the cluster's CPUs "
                        "decide")
    return RayPool(args.ray or None, args.workers)


def _check_pool_args(args: argparse.Namespace) -> None:
    from mnhs_ompl.errors import MnhsError

    if args.workers is not None and args.workers < 1:
        raise MnhsError(f"--workers must be >= 1, got {args.workers}")
    if args.ray is not None:
        from mnhs_ompl.bench.ray_pool import import_ray

        import_ray()  # first: without Ray, one line saying how to install it
        if args.ray not in ("", "auto", "local") and ":" not in args.ray:
            raise MnhsError(f"--ray ADDRESS is auto, HOST:PORT or ray://HOST:PORT, got {args.ray!r} (an "
                            "optional value: put --ray after the worlds, or write --ray=ADDRESS)")
        if args.ray == "local":
            args.ray = ""


def _run_with_progress(campaign, tasks, pool, args: argparse.Namespace, console):
    """Run the campaign under one progress bar; failed and retried tasks are reported as they end."""
    from rich.markup import escape
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from mnhs_ompl.bench.campaign_run import run_campaign

    state = {"failed": 0, "retried": 0}
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[status]}"), TimeElapsedColumn(), console=console,
                  transient=False) as progress:
        bar = progress.add_task("tasks", total=len(tasks), status="")

        def on_attempt(rep, res, final: bool) -> None:
            if not res.ok:
                if final:
                    state["failed"] += 1
                    what = f"failed {len(rep.attempts)} times, giving up"
                else:
                    state["retried"] += 1
                    what = "failed, retrying once"
                progress.console.print(escape(f"task {rep.task.name} {what}: {res.reason}"))
            if final:
                progress.advance(bar)
            progress.update(bar, status=f"{state['failed']} failed, {state['retried']} retried")

        return run_campaign(campaign, args.output, pool, on_attempt=on_attempt, plots=not args.no_plots)


def _print_tables(console, result, tasks) -> None:
    """One table per world: success rate and median [q1-q3] of the times and lengths of successful runs."""
    from rich.markup import escape
    from rich.table import Table

    from mnhs_ompl.bench.stats import planner_label

    limits: dict[str, dict[str, tuple[int, float]]] = {}
    for t in tasks:
        limits.setdefault(t.world.name, {})[t.planner.log_name] = (t.runs, t.time_limit)
    for world, rows in result.summaries.items():
        st = result.setup.get(world, {})
        title = (f"{world}: median [q1-q3] over successful runs; C-space grid of {int(st.get('cells', 0))} "
                 f"cells built in {st.get('cspace_build_time', 0.0):.2f} s per task (not in the times)")
        table = Table(title=escape(title))
        for col, just in (("planner", "left"), ("limit s", "right"), ("success", "right"),
                          ("first solution s", "right"), ("solve time s", "right"), ("length m", "right"),
                          ("other statuses", "left")):
            table.add_column(col, justify=just)
        for s in rows:
            other = {k: v for k, v in s.statuses.items() if k != "Exact solution"}
            limit = limits.get(world, {}).get(planner_label(s.planner), (0, 0.0))[1]
            cells = [s.planner, f"{limit:g}", f"{100 * s.success_rate:.0f}% ({s.successes}/{s.runs})",
                     _fmt(s.spread(s.first_times), 3), _fmt(s.spread(s.times), 3),
                     _fmt(s.spread(s.lengths), 2),
                     ", ".join(f"{k}: {v}" for k, v in other.items())]
            table.add_row(*(escape(c) for c in cells))
        console.print(table)


def _print_files_and_failures(console, err, result, tasks) -> int:
    """The files written and the tasks recovered or failed; exit status 1 when a task failed."""
    from rich.markup import escape

    out = result.out_dir
    console.print(escape(f"logs: {out / 'logs'} ({len(result.logs)} files); campaign as run: "
                         f"{out / 'campaign.yaml'}"))
    if result.database:
        console.print(escape(f"database (Planner Arena): {result.database}"))
    if result.plots:
        console.print(escape(f"plots: {', '.join(map(str, result.plots))}"))
    ok = len(tasks) - len(result.failed)
    console.print(escape(f"{ok}/{len(tasks)} tasks done in {result.wall_s:.1f} s on {result.pool}; "
                         f"{len(result.recovered)} recovered on retry, {len(result.failed)} failed"))
    for rep in result.recovered:
        console.print(escape(f"  recovered: {rep.task.name} (first attempt: {rep.attempts[0].reason})"))
    if not result.failed:
        return 0
    err.print(escape(f"failed tasks ({len(result.failed)}; their other results are in the database, "
                     f"details in {out / 'failures'}):"))
    for rep in result.failed:
        reasons = "; ".join(f"attempt {i + 1}: {a.reason}" for i, a in enumerate(rep.attempts))
        err.print(escape(f"  {rep.task.name}: {reasons}"))
    return 1


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.markup import escape

    _check_pool_args(args)
    check_output_dir(args.output)
    campaign = _campaign(args)
    # a pipe or file gets a width that fits the tables instead of rich's default 80 columns
    console = Console(width=None if sys.stdout.isatty() else 150)
    err = Console(stderr=True, width=None if sys.stderr.isatty() else 150)
    pool = _pool(args)
    tasks = campaign.tasks()
    console.print(escape(f"campaign {campaign.name}: {len(tasks)} tasks ({len(campaign.worlds)} worlds x "
                         f"{len(campaign.planners)} planner configurations) on {pool.describe()}"))
    result = _run_with_progress(campaign, tasks, pool, args, console)
    _print_tables(console, result, tasks)
    return _print_files_and_failures(console, err, result, tasks)
