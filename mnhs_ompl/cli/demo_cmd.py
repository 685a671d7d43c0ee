"""``mnhs demo``: the main job — HMNHS vs RRT* through OMPL on a bundled world, driven in pybullet."""
from __future__ import annotations

import argparse

from mnhs_ompl.cli.options import SEED_HELP, check_output_dir, seconds_type, seed_type


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="plan a bundled world with HMNHS and RRT*, drive both in pybullet, "
                                    "write a report folder of PNGs")
    p.add_argument("--world", default="scalability", help="bundled world or world file (default scalability)")
    p.add_argument("-o", "--output", default="report", help="report folder (default ./report)")
    p.add_argument("--rrt-time", type=seconds_type, default=2.0, help="RRT* time budget in seconds (default 2)")
    p.add_argument("--seed", type=seed_type, default=1, help=f"{SEED_HELP} (default 1)")
    p.add_argument("--no-sim", action="store_true", help="skip the pybullet runs")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from mnhs_ompl.errors import MnhsError

    if not args.rrt_time > 0:
        raise MnhsError(f"--rrt-time must be positive, got {args.rrt_time}")
    check_output_dir(args.output)
    from sim.demo import run_demo

    console = Console()
    with console.status("starting") as status:
        def step(text: str) -> None:
            status.update(text + " ...")
            console.log(text)

        rep = run_demo(args.world, args.output, rrt_time=args.rrt_time, seed=args.seed,
                       simulate=not args.no_sim, step=step)
    t = Table(title=f"{rep.world.name}: {rep.world.nx}x{rep.world.ny} cells, {len(rep.world.obstacles)} obstacles")
    for col in ("planner", "status", "time", "length", "sim", "contacts", "clearance", "deviation"):
        t.add_column(col, justify="left" if col in ("planner", "status", "sim") else "right")

    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    ok = True
    for row in rep.rows:
        c = row.cells()
        t.add_row(c["planner"], c["status"], f(c["plan_time_s"], ".3f") + " s", f(c["length_m"], ".2f") + " m",
                  c["sim"] or "-", f(c["contacts"], "d"), f(c["min_clearance_m"], ".3f") + " m",
                  f(c["max_deviation_m"], ".3f") + " m")
        if row.planner == "hmnhs":
            ok = row.plan.status == "exact" and (row.run is None or row.run.ok)
    console.print(t)
    for p in rep.files:
        console.print(f"wrote {p}")
    return 0 if ok else 1
