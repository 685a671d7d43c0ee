"""Settings sweep of HMNHS against our grid A* on Moving AI maps, side by side (issue 11, engine design).

For each map and each settings dict, every sampled query runs A* and HMNHS alternately, ``--repeats``
times each, and keeps each planner's fastest run (process CPU time, less disturbed than wall time on a
shared machine). One line per (map, settings): ratios of HMNHS to A* (median and 95th percentile of the
times; median and 95th percentile of the per-query ratios), the largest HMNHS time, HMNHS length over
the scenario's 8-connected optimum (median, worst), how many paths are exact (``certain`` and passing
``pathgeom.polyline_free``), and the engine's work (components engine: generation-1 expansions,
generation-2 expansions, components in the reduced graph set). The component map of a grid is built once
(first query, untimed warm-up) and kept, as ``mnhs movingai`` does.

Run: ``python benchmarks/engine_sweep.py [--maps a,b] [--queries 40] SETTINGS...`` where each SETTINGS is
a Python dict literal of ``HMNHSParams`` fields, e.g. ``"{}" "{'corridor_ring': 0}" "{'engine': 'leaves'}"``
(``"literal"`` for ``HMNHSParams.paper_literal()``). ``--movingai DIR`` picks the folder.
"""
from __future__ import annotations

import argparse
import ast
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402


def _params(text: str):
    from mnhs_ompl.hierarchy import HMNHSParams

    if text == "literal":
        return HMNHSParams.paper_literal()
    return HMNHSParams(**ast.literal_eval(text))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("settings", nargs="*", default=["{}"], help="HMNHSParams fields as dict literals")
    ap.add_argument("--movingai", type=Path, default=C.MOVINGAI)
    ap.add_argument("--maps", default=None, help="comma list of map names (default: every scenario)")
    ap.add_argument("--queries", type=int, default=40, help="evenly spaced queries per map (default 40)")
    ap.add_argument("--repeats", type=int, default=2, help="runs per planner and query, fastest kept")
    args = ap.parse_args(argv)
    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.pathgeom import polyline_free
    from mnhs_ompl.search import grid_astar
    from mnhs_ompl.worlds.movingai import read_map

    try:
        params = [(s, _params(s)) for s in args.settings]
    except (ValueError, TypeError, SyntaxError) as e:
        print(f"bad settings: {e}", file=sys.stderr)
        return 2
    cases = C.movingai_cases(args.movingai, args.queries)
    if args.maps:
        keep = set(args.maps.split(","))
        cases = [c for c in cases if c.name in keep]
    if not cases:
        print(C.movingai_missing_message(args.movingai))
        return 0
    print(C.load_note())
    C.warm_up()
    for case in cases:
        b = read_map(case.map_path)
        grid = CSpaceGrid(b)
        qs = case.queries
        ta = np.full(len(qs), np.inf)
        for text, p in params:
            q0 = qs[0]
            hmnhs(grid, (q0.start[0] + 0.5, q0.start[1] + 0.5), (q0.goal[0] + 0.5, q0.goal[1] + 0.5), p)
            grid_astar(b, q0.start, q0.goal)
            th = np.full(len(qs), np.inf)
            lr, ok, e1, e2, red = [], 0, [], [], []
            for i, q in enumerate(qs):
                s = (q.start[0] + 0.5, q.start[1] + 0.5)
                g = (q.goal[0] + 0.5, q.goal[1] + 0.5)
                for _ in range(args.repeats):
                    c0 = time.process_time()
                    grid_astar(b, q.start, q.goal)
                    ta[i] = min(ta[i], time.process_time() - c0)
                    c0 = time.process_time()
                    r = hmnhs(grid, s, g, p)
                    th[i] = min(th[i], time.process_time() - c0)
                lr.append(r.length / q.optimal if q.optimal > 0 else 1.0)
                ok += bool(r.certain and polyline_free(b, r.path_uv))
                e1.append(r.generations[0].expanded)
                e2.append(r.generations[-1].expanded)
                red.append(r.generations[0].passed)
            ta_ = np.maximum(ta, 1e-7)
            rat = th / ta_
            lr = np.array(lr)
            print(f"{case.name:16s} {text:50s} | time/A* median {np.median(th) / np.median(ta_):.3f} "
                  f"p95 {np.percentile(th, 95) / np.percentile(ta_, 95):.3f} | per query median {np.median(rat):.2f} "
                  f"p95 {np.percentile(rat, 95):.2f} | max {th.max() * 1e3:.1f} ms | length median "
                  f"{np.median(lr):.4f} worst {lr.max():.4f} | exact {ok}/{len(qs)} | gen1 exp {int(np.median(e1))} "
                  f"gen2 exp {int(np.median(e2))} reduced set {int(np.median(red))}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
