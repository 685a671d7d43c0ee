"""Issue 11's length target on many generated maps: HMNHS length / the 8-connected optimum, two settings
side by side, with their CPU time against our grid A*.

For each seed, seven maps of ``maps.fresh_specs`` (rooms, clutter light and heavy, maze narrow and wide,
caves, city; 512-2048 a side) or, with ``--small``, the same kinds at 128-768 a side; queries as the
judge draws them (``maps.choose_queries``: spread over path-length buckets, optimum by our grid A*).
Each query is planned, alternating, by our grid A* and by HMNHS with ``--params`` ("new", default
settings) and ``--base`` ("old", default ``length_bound=None``: no bounded second look), without a time
limit, ``--repeats`` times (median taken); time is process CPU time (``time.process_time``: the machine
is shared). Per map: worst and median length / optimum of both, median and 95th percentile of the
time ratio HMNHS / A* of both. A query above ``--flag`` x the optimum (either setting) is printed with
the local A*'s cell path (its octile cost / optimum) and the generation-1 route's cost / optimum, which
say which phase lost: a cell path far above the route is the weighted local A*; a route far above the
optimum is generation 1's route choice.

Run: ``python benchmarks/length_sweep.py --seeds 31,32 [--small] [--queries 12] [--params k=v]
[--base k=v] [--jsonl FILE]``. The first map of a run carries the compile of any kernel not cached.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import maps as M  # noqa: E402
from issue11 import parse_params  # noqa: E402


def small_specs(seed: int) -> list:
    """``fresh_specs``' seven kinds at 128-768 a side (multiples of 32)."""
    rng = np.random.default_rng(seed + 7)
    return [M.MapSpec(s.kind, int(rng.integers(4, 25)) * 32, s.seed, s.params) for s in M.fresh_specs(seed)]


def _cpu(fn, *a):
    t = time.process_time()
    r = fn(*a)
    return time.process_time() - t, r


def _q(xs: list[float], pct: float) -> float:
    return float(np.percentile(xs, pct)) if xs else float("nan")


def main(argv: list[str] | None = None) -> int:
    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.planning import warm_up
    from mnhs_ompl.search import grid_astar

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", required=True, help="comma list of seeds")
    ap.add_argument("--small", action="store_true", help="sides 128-768 instead of 512-2048")
    ap.add_argument("--queries", type=int, default=12)
    ap.add_argument("--params", default=None, help="the new settings (default: HMNHSParams())")
    ap.add_argument("--base", default="length_bound=None", help="the old settings")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--flag", type=float, default=1.04, help="print queries above this ratio")
    ap.add_argument("--kinds", default=None, help="comma list of kinds to keep")
    ap.add_argument("--jsonl", type=Path, default=None, help="append one line per query here")
    args = ap.parse_args(argv)
    setups = {"old": parse_params(args.base), "new": parse_params(args.params)}
    kinds = set(args.kinds.split(",")) if args.kinds else None
    warm_up()
    rows = []
    for seed in [int(s) for s in args.seeds.split(",")]:
        for spec in small_specs(seed) if args.small else M.fresh_specs(seed):
            if kinds and spec.kind not in kinds:
                continue
            b = M.generate(spec.kind, spec.side, spec.seed, **spec.params)
            qs = M.choose_queries(b, args.queries, spec.seed + 1)
            grid = CSpaceGrid(b)
            per = {k: {"len": [], "ratio": []} for k in setups}
            for i, q in enumerate(qs):
                s, g = (q.start[0] + 0.5, q.start[1] + 0.5), (q.goal[0] + 0.5, q.goal[1] + 0.5)
                if i == 0:  # untimed: A*'s workspace, the component map, per-cell arrays (the longest query)
                    for w in (q, qs[-1]):
                        grid_astar(b, w.start, w.goal)
                        for p in setups.values():
                            hmnhs(grid, (w.start[0] + 0.5, w.start[1] + 0.5), (w.goal[0] + 0.5, w.goal[1] + 0.5), p)
                times = {k: [] for k in ["astar", *setups]}
                res = {}
                names = ["astar", *setups]
                for rep in range(args.repeats):
                    order = names[(i + rep) % 3:] + names[:(i + rep) % 3]  # who goes first rotates
                    for who in order:
                        if who == "astar":
                            t, _ = _cpu(grid_astar, b, q.start, q.goal)
                        else:
                            t, res[who] = _cpu(hmnhs, grid, s, g, setups[who])
                        times[who].append(t)
                ta = max(statistics.median(times["astar"]), 1e-6)
                rec = {"seed": seed, "map": spec.name, "q": i, "opt": q.optimal, "s": q.start, "g": q.goal,
                       "astar_cpu": ta}
                for k, r in res.items():
                    per[k]["len"].append(r.length / q.optimal)
                    per[k]["ratio"].append(statistics.median(times[k]) / ta)
                    rec[k] = {"len": r.length, "cpu": statistics.median(times[k]), "exp": r.expanded,
                              "route": r.generations[0].cost, "cell": r.generations[-1].cost,
                              "gens": len(r.generations)}
                if args.jsonl is not None:
                    with args.jsonl.open("a") as fh:
                        fh.write(json.dumps(rec) + "\n")
                if max(r.length / q.optimal for r in res.values()) > args.flag:
                    txt = ", ".join(f"{k} {r.length / q.optimal:.3f} (cell {r.generations[-1].cost / q.optimal:.3f}"
                                    f", {per[k]['ratio'][-1]:.2f} x A*)" for k, r in res.items())
                    print(f"  FLAG seed {seed} {spec.name} q{i} {q.start}->{q.goal} opt {q.optimal:.1f}: {txt}, "
                          f"route {res['old'].generations[0].cost / q.optimal:.3f}", flush=True)
            if not qs:
                continue
            row = {"seed": seed, "map": spec.name, "n": len(qs)}
            for k in setups:
                row[k] = (max(per[k]["len"]), statistics.median(per[k]["len"]), statistics.median(per[k]["ratio"]),
                          _q(per[k]["ratio"], 95))
            rows.append(row)
            print(f"seed {seed} {spec.name:30s} n={len(qs):2d}  " + "  ".join(
                f"{k}: worst {row[k][0]:.4f} med {row[k][1]:.4f} t/A* med {row[k][2]:.2f} p95 {row[k][3]:.2f}"
                for k in setups), flush=True)
    if rows:
        print("\n| seed | map | n | worst old | worst new | median old | median new | t/A* median old -> new "
              "| t/A* p95 old -> new |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            o, n = r["old"], r["new"]
            print(f"| {r['seed']} | {r['map']} | {r['n']} | {o[0]:.3f} | {n[0]:.3f} | {o[1]:.3f} | {n[1]:.3f} | "
                  f"{o[2]:.2f} -> {n[2]:.2f} | {o[3]:.2f} -> {n[3]:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
