"""Effect of alpha (neurons) and beta (points carried between generations) on HMNHS, side by side.

Run: ``python benchmarks/alpha_beta.py [--repeats 5]``. CPU time (process_time, min over repeats, so
other load on the machine matters less), generations, expansions and final length per world and setting.
"""
from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.table import Table

from mnhs_ompl.hierarchy import HMNHSParams, hmnhs, warm_up
from mnhs_ompl.worlds import load_world

WORLDS = ("free", "single", "scalability", "scatter", "maze")
SETTINGS = [(1, 10), (2, 10), (5, 10), (10, 10), (5, 0), (5, 30), (1, 0)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    warm_up()
    t = Table(title="HMNHS: alpha and beta (chunk 50), CPU ms / generations / expansions / length m")
    t.add_column("alpha, beta")
    for w in WORLDS:
        t.add_column(w)
    worlds = {w: load_world(w) for w in WORLDS}
    for w in worlds.values():
        w.cspace  # noqa: B018 - built once per map, outside the timings
    for a, b in SETTINGS:
        row = [f"{a}, {b}"]
        for name, world in worlds.items():
            g = world.cspace
            s, e = g.to_units(*world.start.xy), g.to_units(*world.goal.xy)
            best = None
            for _ in range(args.repeats):
                t0 = time.process_time()
                r = hmnhs(g, s, e, HMNHSParams(alpha=a, beta=b))
                dt = time.process_time() - t0
                best = dt if best is None else min(best, dt)
            row.append(f"{best * 1e3:.1f} / {len(r.generations)} / {r.expanded} / {r.length * world.resolution:.2f}")
        t.add_row(*row)
    Console(width=170).print(t)


if __name__ == "__main__":
    main()
