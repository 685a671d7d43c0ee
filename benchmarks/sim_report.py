"""Execution reports of HMNHS, RRT* and PRM paths on the five bundled 1000 x 1000 worlds (issue 5, "Done").

Each world is planned with ``mnhs_ompl.planning.plan_world`` -- HMNHS with its defaults, the OMPL planners
with ``time_limit`` (default 2 s) and ``seed`` (default 1), both with OMPL's path simplifier -- and every
solved path is driven in pybullet by ``sim.execute_path`` (240 Hz, contacts read every step). The
OMPL planners use the python-fcl checker with the same footprint as the grid (robot radius + 0.05 m
clearance), so their paths may pass obstacles with as little as that 5 cm to spare.

Columns: the plan's status, length and time; ``plan clr`` is the planned polyline's own clearance
(shapely: distance to obstacles and walls minus the robot radius, what a perfect follower would keep);
then the execution report (``reached``, ``contacts`` = physics steps touching / distinct touches,
``min_clearance``, ``max_deviation``, ``sim_time_s``, ``status``) and the wall time of the run.

OMPL's seed is global and takes effect once per process (``mnhs_ompl.ompl_bridge.solve``): the first OMPL
call is seeded, later ones continue its random stream, and a time-limited planner's result also depends
on how many iterations fit in the time, so OMPL rows vary a little from run to run and machine to machine.

Run: ``python benchmarks/sim_report.py [--worlds free single ...] [--planners hmnhs rrtstar prm]
[--time-limit 2] [--seed 1] [-o out/sim_report.png]`` (about 4 minutes on 2 cores). Writes the PNG grid
of top-down trajectories (rows: planners, columns: worlds) and the same numbers as JSON beside it.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import shapely

from mnhs_ompl.planning import plan_world
from mnhs_ompl.worlds import load_world

WORLDS = ["free", "single", "scalability", "scatter", "maze"]
PLANNERS = ["hmnhs", "rrtstar", "prm"]


def plan_clearance(world, waypoints) -> float:
    """Least distance from the planned polyline to any obstacle or the workspace border, minus the radius."""
    line = shapely.LineString([w[:2] for w in waypoints])
    d = world.obstacle_union.distance(line) if world.obstacles else math.inf
    if world.walled:
        x0, y0, x1, y1 = world.bounds
        xs, ys = line.xy
        d = min(d, min(xs) - x0, x1 - max(xs), min(ys) - y0, y1 - max(ys))
    return float(d - world.robot.radius)


def run_one(world, planner: str, time_limit: float, seed: int) -> tuple[dict, object | None]:
    from sim import execute_path

    kw = {} if planner in ("hmnhs", "mnhs", "astar") else {"time_limit": time_limit, "seed": seed}
    if planner == "hmnhs":
        kw = {"time_limit": 120.0}  # not a race: HMNHS runs to its final, verified path
    plan = plan_world(world, planner, **kw)
    row: dict = {"world": world.name, "planner": planner, "plan_name": plan.planner, "plan_status": plan.status,
                 "plan_length": plan.length, "plan_time_s": plan.time_s, "plan_message": plan.message}
    if not plan.solved or len(plan.waypoints) < 2:
        row["status"] = "no_plan"
        return row, None
    row["plan_clearance"] = plan_clearance(world, plan.waypoints)
    rep = execute_path(world, plan.waypoints)
    row.update(rep.to_json(trajectory=False))
    row.pop("waypoints", None)
    row["world"] = world.name
    row["planner"] = planner
    return row, rep


def _f(v, nd=3) -> str:
    return "-" if v is None else f"{v:.{nd}f}"


def print_table(rows: list[dict]) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title="Execution of planned paths in pybullet (240 Hz, contacts every step)")
    for col in ("world", "planner", "plan", "length m", "plan s", "plan clr m", "reached", "contacts",
                "min_clearance", "max_deviation", "sim_time_s", "status", "wall s"):
        t.add_column(col, justify="left" if col in ("world", "planner", "plan", "status") else "right")
    for r in rows:
        if r.get("status") == "no_plan":
            t.add_row(r["world"], r["planner"], r["plan_status"], _f(r["plan_length"], 2), _f(r["plan_time_s"], 2),
                      "-", "-", "-", "-", "-", "-", "[yellow]no plan[/]", "-")
            continue
        st = r["status"]
        style = {"reached": "green", "collision": "bold red"}.get(st, "yellow")
        t.add_row(r["world"], r["planner"], r["plan_status"], _f(r["plan_length"], 2), _f(r["plan_time_s"], 2),
                  _f(r["plan_clearance"]), str(r["reached"]), f"{r['contacts']} / {r['contact_events']}",
                  _f(r["min_clearance"]), _f(r["max_deviation"]), _f(r["sim_time_s"], 1),
                  f"[{style}]{st}[/]", _f(r["wall_time_s"], 1))
    width = None if os.isatty(1) else 200
    Console(width=width).print(t)


def plot_grid(worlds: dict, runs: dict, planners: list[str], path: Path) -> Path:
    import matplotlib.pyplot as plt

    from mnhs_ompl.draw import draw_world, save
    from sim.render import draw_execution

    names = list(worlds)
    fig, axes = plt.subplots(len(planners), len(names), figsize=(4.2 * len(names), 4.4 * len(planners)),
                             squeeze=False)
    for i, pl in enumerate(planners):
        for j, name in enumerate(names):
            ax = axes[i][j]
            w = worlds[name]
            draw_world(ax, w, cspace=False)
            row, rep = runs[(name, pl)]
            if rep is None:
                head = f"no plan ({row['plan_status']})"
            else:
                draw_execution(ax, w, rep, lw=1.0, marker_size=10)
                head = (f"{rep.status}, contacts {rep.contacts}, "
                        f"clr {_f(rep.min_clearance)} m, dev {rep.max_deviation:.3f} m")
            ax.set_title(f"{name} / {pl}\n{head}", fontsize=9,
                         color="firebrick" if rep is None or rep.status != "reached" else "black")
            ax.set_xlabel("")
            ax.set_ylabel("")
            ax.tick_params(labelsize=7)
    fig.suptitle("Planned (dashed blue) and driven (orange) paths; X = first contact", fontsize=12)
    fig.tight_layout()
    return save(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--worlds", nargs="+", default=WORLDS)
    ap.add_argument("--planners", nargs="+", default=PLANNERS)
    ap.add_argument("--time-limit", type=float, default=2.0, help="OMPL planning time (s), default 2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--output", default="out/sim_report.png", help="PNG grid (JSON written beside it)")
    args = ap.parse_args(argv)

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level

    set_ompl_log_level("warn")
    worlds = {name: load_world(name) for name in args.worlds}
    runs: dict = {}
    rows: list[dict] = []
    t0 = time.perf_counter()
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  transient=True) as prog:
        task = prog.add_task("plan + drive", total=len(worlds) * len(args.planners))
        for name, w in worlds.items():
            for pl in args.planners:
                prog.update(task, description=f"{name} / {pl}")
                row, rep = run_one(w, pl, args.time_limit, args.seed)
                runs[(name, pl)] = (row, rep)
                rows.append(row)
                prog.advance(task)
    print_table(rows)
    out = Path(args.output)
    png = plot_grid(worlds, runs, args.planners, out)
    js = out.with_suffix(".json")
    js.write_text(json.dumps({"time_limit": args.time_limit, "seed": args.seed, "rows": rows}, indent=1) + "\n")
    print(f"wrote {png} and {js} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    code = main()
    os._exit(code)  # skip the OMPL bindings' "nanobind: leaked" report at interpreter exit
