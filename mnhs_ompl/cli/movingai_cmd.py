"""``mnhs movingai SCEN``: run the queries of a Moving AI scenario file and compare with the optimum.

On Moving AI maps the agent is a point and waypoints are cell coordinates: x = column, y = row, cell
(x, y) covering [x, x+1) x [y, y+1). The file's ``optimal`` is the 8-connected optimum; HMNHS paths are
any-angle, so they may be shorter than it.

Each map is prepared once before its first query (``planning.prepare``: HMNHS's component map and
per-grid search arrays, knowledge about the map, not a query), timed apart from the queries: the
``prepare_s`` of a query row is its map's preparation before it (0 after the map's first query), the
summary's the total.
"""
from __future__ import annotations

import argparse
import json
import statistics

from mnhs_ompl.cli.options import add_hmnhs_arguments, add_planner_argument, hmnhs_params, seconds_type

#: 512-cell Moving AI maps: a smaller first chunk than HMNHSParams' default suits their corridors
MOVINGAI_CHUNK = 32


def add_parser(sub) -> None:
    p = sub.add_parser("movingai", help="run the queries of a Moving AI .map.scen file")
    p.add_argument("scen", help="a Moving AI scenario file (.map.scen); its map must lie beside it")
    add_planner_argument(p)
    p.add_argument("--limit", type=int, default=None, help="run only the first N queries")
    add_hmnhs_arguments(p, chunk=MOVINGAI_CHUNK)
    p.add_argument("--time-limit", type=seconds_type, default=10.0, help="seconds per query (default 10)")
    p.add_argument("--json", action="store_true", help="one JSON object per query, then a summary object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.planning import plan_grid, plan_world, prepare
    from mnhs_ompl.registry import is_grid_planner
    from mnhs_ompl.worlds.model import Pose
    from mnhs_ompl.worlds.movingai import load_movingai_scenario_world, read_scenario

    params = hmnhs_params(args)
    grid_planner = is_grid_planner(args.planner)
    if args.limit is not None and args.limit < 1:
        raise MnhsError(f"--limit must be >= 1, got {args.limit}")
    if not args.time_limit > 0:
        raise MnhsError(f"--time-limit must be positive, got {args.time_limit}")
    queries = read_scenario(args.scen)
    if not queries:
        raise MnhsError(f"{args.scen}: no queries")
    if args.limit is not None:
        queries = queries[: args.limit]
    # each line names its map and size: load every distinct one (and check its size) before planning
    worlds = {}
    for i, q in enumerate(queries):
        if (q.map, q.width, q.height) not in worlds:
            worlds[q.map, q.width, q.height] = load_movingai_scenario_world(args.scen, query=i)
    rows = []
    prepared = set()
    for i, q in enumerate(queries):
        world = worlds[q.map, q.width, q.height]
        grid = world.cspace
        s = (q.start[0] + 0.5, q.start[1] + 0.5)
        g = (q.goal[0] + 0.5, q.goal[1] + 0.5)
        prep_s = 0.0
        if grid_planner and (q.map, q.width, q.height) not in prepared:
            prepared.add((q.map, q.width, q.height))
            prep = prepare(grid, args.planner, time_limit=args.time_limit, params=params)
            prep_s = prep.time_s
            if not args.json:
                what = (f"{prep.components} components, {prep.crossings} crossings" if prep.kept else
                        "stopped by the time limit (the queries go on from it)" if prep.stopped else "nothing to keep")
                print(f"map {q.map} prepared in {prep_s * 1e3:.1f} ms ({what}; not in the query times)")
        if grid_planner:
            out = plan_grid(grid, s, g, args.planner, time_limit=args.time_limit, params=params)
        else:
            w = replace(world, start=Pose(*s), goal=Pose(*g))
            out = plan_world(w, args.planner, time_limit=args.time_limit)
        row = {"query": i, "map": q.map, "start": list(q.start), "goal": list(q.goal), "optimal": q.optimal,
               "status": out.status, "length": out.length, "time_s": out.time_s, "prepare_s": prep_s,
               "waypoints": [[float(a) for a in wp[:2]] for wp in out.waypoints]}
        rows.append(row)
        if args.json:
            print(json.dumps(row))
        else:
            ln = f"{out.length:10.3f}" if out.length is not None else f"{'-':>10}"
            ratio = f"{out.length / q.optimal:6.3f}" if out.length and q.optimal > 0 else "     -"
            print(f"{i:4d} {str(q.start):>12} -> {str(q.goal):<12} optimal {q.optimal:10.3f} {out.status:<12} "
                  f"length {ln} x{ratio} {out.time_s * 1e3:8.1f} ms")
    solved = [r for r in rows if r["status"] in ("exact", "approximate")]
    ratios = [r["length"] / r["optimal"] for r in solved if r["optimal"] > 0]
    summary = {"summary": True, "queries": len(rows), "solved": len(solved),
               "exact": sum(r["status"] == "exact" for r in rows),
               "median_time_s": statistics.median(r["time_s"] for r in rows),
               "max_time_s": max(r["time_s"] for r in rows), "maps": len(prepared),
               "prepare_s": sum(r["prepare_s"] for r in rows),
               "median_length_ratio": statistics.median(ratios) if ratios else None,
               "max_length_ratio": max(ratios) if ratios else None}
    if args.json:
        print(json.dumps(summary))
    else:
        mr = f"{summary['median_length_ratio']:.4f}" if ratios else "-"
        xr = f"{summary['max_length_ratio']:.4f}" if ratios else "-"
        print(f"summary: {summary['solved']}/{len(rows)} solved ({summary['exact']} exact), median time "
              f"{summary['median_time_s'] * 1e3:.1f} ms, max {summary['max_time_s'] * 1e3:.1f} ms, "
              f"length / optimal median {mr}, max {xr}")
        if prepared:
            print(f"maps prepared: {len(prepared)} in {summary['prepare_s'] * 1e3:.1f} ms in all, before their "
                  "queries (not in the query times)")
    return 0 if len(solved) == len(rows) else 1
