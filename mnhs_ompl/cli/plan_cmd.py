"""``mnhs plan WORLD``: plan with one planner, print a summary or one JSON object, draw the generations."""
from __future__ import annotations

import argparse
import json
import math

from mnhs_ompl.cli.options import (SEED_HELP, add_hmnhs_arguments, add_planner_argument, check_output_file,
                                   hmnhs_params, seconds_type, seed_type)


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan a path on a world (hmnhs, mnhs, astar, or an OMPL planner)")
    p.add_argument("world", help="bundled world name or world file")
    add_planner_argument(p)
    add_hmnhs_arguments(p)
    p.add_argument("--time-limit", type=seconds_type, default=10.0, help="seconds (default 10)")
    p.add_argument("--literal", action="store_true",
                   help="the paper as written (HMNHSParams.paper_literal(); its paths may cross blocked cells or "
                        "cut corners: the status is exact only when the path passes the exact segment test)")
    p.add_argument("--certainty", type=float, default=None,
                   help="stop when the path's grayness Grey(P) reaches this value in (0, 1] (default: run until "
                        "no path cell can be decomposed)")
    p.add_argument("--query", type=int, default=None, help="Moving AI scenario query for start/goal")
    p.add_argument("--seed", type=seed_type, default=None, help=f"{SEED_HELP} (OMPL planners only)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", help="PNG: the map and the paths of all generations")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.planning import plan_world
    from mnhs_ompl.registry import is_grid_planner
    from mnhs_ompl.worlds import load_world

    params = hmnhs_params(args, literal=args.literal, record_leaves=bool(args.output), certainty=args.certainty)
    grid = is_grid_planner(args.planner)
    if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
        raise MnhsError(f"--time-limit must be a positive number of seconds, got {args.time_limit}")
    if args.output is not None:
        check_output_file(args.output, suffix=".png")
    world = load_world(args.world, query=args.query)
    out = plan_world(world, args.planner, time_limit=args.time_limit, seed=args.seed,
                     params=params if grid else None)
    if args.json:
        print(json.dumps(out.to_json()))
    else:
        unit = "cells" if world.kind == "movingai" else "m"
        ln = f"{out.length:.3f} {unit}" if out.length is not None else "-"
        raw = f"{out.raw_length:.3f} {unit}" if out.raw_length is not None else "-"
        print(f"{world.name}: {out.planner} -> {out.status} in {out.time_s * 1e3:.1f} ms; length {ln} "
              f"(raw {raw}); {len(out.waypoints)} waypoints; {len(out.generations)} generations")
        if out.message:
            print(f"  {out.message}")
        if args.literal and grid:
            print("  paper-literal: blocked cells are vertices and corner moves ignore obstacles, so the path may "
                  "collide; the status is exact only when it passes the exact segment test")
    if args.output:
        from mnhs_ompl.draw import plot_plan

        plot_plan(world, out, args.output)
        if not args.json:
            print(f"wrote {args.output}")
    # 0 only for a final answer: a verified path that the run did not have to cut short
    return 0 if out.status == "exact" and out.extra.get("final", True) else 1
