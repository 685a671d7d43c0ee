"""``mnhs bench WORLD... [--planners ...] [--runs N] [--time-limit S] [-o DIR]``: OMPL benchmark runs.

Runs ``ompl.tools.Benchmark`` with every planner on every world (``mnhs_ompl.bench``), then prints one
table per world (success rate; first-solution time, solve time and path length as median [q1-q3]
over successful runs) and the files written: OMPL logs, the Planner Arena SQLite database and PNG box
plots.
"""
from __future__ import annotations

import argparse
import sys

DEFAULT = "hmnhs,mnhs,astar,rrtstar,prm,rrtconnect,bitstar"


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmark planners on worlds with ompl.tools.Benchmark")
    p.add_argument("worlds", nargs="+", metavar="WORLD", help="bundled world names or world files")
    p.add_argument("--planners", default=DEFAULT, help=f"comma-separated planner names (default {DEFAULT})")
    p.add_argument("--runs", type=int, default=10, help="runs per planner and world (default 10)")
    p.add_argument("--time-limit", type=float, default=5.0, help="seconds per run (default 5)")
    p.add_argument("-o", "--output", default="bench", help="output directory (default ./bench)")
    p.add_argument("--memory", type=float, default=4096.0, help="memory limit per run in MB (default 4096)")
    p.add_argument("--simplify", action="store_true", help="let OMPL simplify each solution (recorded "
                   "separately as simplified_* columns)")
    p.add_argument("--seed", type=int, help="OMPL random seed (set before anything samples)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG box plots")
    p.set_defaults(func=run)


def _fmt(spread, digits: int) -> str:
    if spread is None:
        return "-"
    med, q1, q3 = spread
    return f"{med:.{digits}f} [{q1:.{digits}f}-{q3:.{digits}f}]"


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.markup import escape
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.ompl_bridge import require_available, set_ompl_log_level
    from mnhs_ompl.ompl_bridge.baselines import check_planner_name
    from mnhs_ompl.worlds import load_world

    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    if not planners:
        raise MnhsError("--planners is empty")
    if args.runs < 1:
        raise MnhsError(f"--runs must be >= 1, got {args.runs}")
    if not args.time_limit > 0:
        raise MnhsError(f"--time-limit must be positive, got {args.time_limit}")
    keys = [check_planner_name(p) for p in planners]
    for k in keys:
        require_available(k)
    if len(set(keys)) != len(keys):
        raise MnhsError(f"--planners lists a planner twice: {args.planners}")
    worlds = [load_world(w) for w in args.worlds]
    if len({w.name for w in worlds}) != len(worlds):
        raise MnhsError("two worlds have the same name; their logs would overwrite each other")

    import ompl.util as ou

    from mnhs_ompl.bench import run_benchmark

    set_ompl_log_level("warn")
    if args.seed is not None:
        ou.RNG.setSeed(args.seed)
    # a pipe or file gets a width that fits the tables instead of rich's default 80 columns
    console = Console(width=None if sys.stdout.isatty() else 150)
    total = len(worlds) * len(keys) * args.runs
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, transient=False) as progress:
        task = progress.add_task("benchmark", total=total)

        def on_run(world: str, planner: str, i: int, done: bool) -> None:
            if done:
                progress.advance(task)
            else:
                progress.update(task, description=f"{world}: {planner} run {i + 1}/{args.runs}")

        result = run_benchmark(worlds, keys, runs=args.runs, time_limit=args.time_limit, out_dir=args.output,
                               memory_mb=args.memory, simplify=args.simplify, on_run=on_run,
                               plots=not args.no_plots)
        progress.update(task, description="benchmark done")
    for world, rows in result.summaries.items():
        st = result.setup.get(world, {})
        title = (f"{world}: {args.runs} runs of at most {args.time_limit:g} s; median [q1-q3] over successful"
                 f" runs; C-space grid of {st.get('cells', 0)} cells built in "
                 f"{st.get('cspace_build_time', 0.0):.2f} s (not in the times)")
        table = Table(title=escape(title))
        table.add_column("planner")
        table.add_column("success", justify="right")
        table.add_column("first solution s", justify="right")
        table.add_column("solve time s", justify="right")
        table.add_column("length m", justify="right")
        table.add_column("other statuses")
        for s in rows:
            other = {k: v for k, v in s.statuses.items() if k != "Exact solution"}
            cells = [s.planner, f"{100 * s.success_rate:.0f}% ({s.successes}/{s.runs})",
                     _fmt(s.spread(s.first_times), 3), _fmt(s.spread(s.times), 3),
                     _fmt(s.spread(s.lengths), 2),
                     ", ".join(f"{k}: {v}" for k, v in other.items())]
            table.add_row(*(escape(c) for c in cells))
        console.print(table)
    console.print(escape(f"logs: {', '.join(map(str, result.logs))}"))
    console.print(escape(f"database (Planner Arena): {result.database}"))
    if result.plots:
        console.print(escape(f"plots: {', '.join(map(str, result.plots))}"))
    return 0
