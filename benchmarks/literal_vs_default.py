"""Paper-literal HMNHS against the default variant, per deviation, on the five bundled worlds.

Run: ``python benchmarks/literal_vs_default.py [--time-limit 20] [--worlds free,single,...]``

Variants (each changes one setting of ``HMNHSParams`` from the default towards the paper):
- default: log fitness, free cells kept whole, gray cells split to pure pieces per generation
- depth1: one split per generation (paper)
- refine_free: also split free path cells, down to unit cells (paper)
- literal_fitness: f normalised by f_max (paper)
- paper: all three (``HMNHSParams.paper_literal()``)
The stop callback enforces the time limit; a run that hits it reports its best path so far (not final).
"""
from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.table import Table

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.search import SearchStopped
from mnhs_ompl.worlds import load_world

VARIANTS = {
    "default": HMNHSParams(),
    "depth1": HMNHSParams(refine_depth=1),
    "refine_free": HMNHSParams(refine_free=True),
    "literal_fitness": HMNHSParams(fitness="literal"),
    "paper": HMNHSParams.paper_literal(),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--worlds", default="free,single,scalability,scatter,maze")
    args = ap.parse_args()
    console = Console(width=150)
    t = Table(title=f"paper-literal vs default HMNHS (time limit {args.time_limit:g} s per run)")
    for c in ("world", "variant", "status", "generations", "time (ms)", "length (m)"):
        t.add_column(c)
    for name in args.worlds.split(","):
        world = load_world(name)
        grid = world.cspace
        s = grid.to_units(*world.start.xy)
        g = grid.to_units(*world.goal.xy)
        hmnhs(grid, s, g)  # warm the kernels
        for vname, params in VARIANTS.items():
            end = time.perf_counter() + args.time_limit
            t0 = time.perf_counter()
            try:
                r = hmnhs(grid, s, g, params, stop=lambda: time.perf_counter() > end)
                status = "final" if r.certain else "stopped (best so far)"
                t.add_row(name, vname, status, str(len(r.generations)), f"{(time.perf_counter() - t0) * 1e3:.1f}",
                          f"{r.length * world.resolution:.2f}")
            except (SearchStopped, MnhsError) as e:
                t.add_row(name, vname, type(e).__name__, "-", f"{(time.perf_counter() - t0) * 1e3:.1f}", "-")
            console.print(f"{name} {vname} done")
    console.print(t)


if __name__ == "__main__":
    main()
