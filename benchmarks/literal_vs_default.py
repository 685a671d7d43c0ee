"""Paper-literal HMNHS against the default, one deviation at a time, on the bundled worlds.

Run: ``python benchmarks/literal_vs_default.py [--time-limit 5] [--worlds free,single,...] [--variants a,b]``

``default`` is our default (the components engine); ``leaves`` the leaf-graph engine
(``HMNHSParams.leaves()``), on which the paper-literal settings live; each other variant changes one
setting of the leaf engine to the paper's reading (README, "Where we deviate from the paper"); ``paper``
is ``HMNHSParams.paper_literal()`` (all of them, on the leaf engine) and
``paper+octile`` the same with the tighter normalisation of f (f_max = 2 x the octile start-goal distance
instead of sqrt 2 x the free cells; the paper only says f is "normalized to lie between 0 and 1").
The stop callback enforces the time limit; a stopped run returns its best verified path. Columns:
*end* final / stopped (time limit) / certainty; *verified* whether the returned path passes the exact
segment test; *length* of the returned path and its ratio to the leaf engine's on the same world.
"""
from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.table import Table

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs, warm_up
from mnhs_ompl.worlds import load_world

L = HMNHSParams.leaves  # the leaf engine: the settings below live on it (the paper's own structure)
VARIANTS = {
    "default": HMNHSParams(),
    "leaves": L(),
    "refine_depth=1": L(refine_depth=1),
    "refine_free": L(refine_free=True),
    "fitness=literal": L(fitness="literal"),
    "fitness=literal+octile": L(fitness="literal", literal_fmax="octile"),
    "shorten=False": L(shorten=False),
    "waypoints=centres": L(waypoints="centres", shorten=False),
    "enter_blocked": L(enter_blocked=True),
    "corner_rule=False": L(corner_rule=False),
    "endpoints=centres": L(endpoints="centres"),
    "beta_spacing=cost": L(beta_spacing="cost"),
    "local_search=entire": L(local_search="entire"),
    "paper": HMNHSParams.paper_literal(),
    "paper+octile": HMNHSParams.paper_literal(literal_fmax="octile"),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=5.0)
    ap.add_argument("--worlds", default="free,single,scalability,scatter,maze")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args()
    console = Console(width=160)
    warm_up()
    t = Table(title=f"paper-literal settings vs the default (time limit {args.time_limit:g} s per run)")
    for c in ("world", "variant", "end", "verified", "generations", "time (ms)", "length (m)", "/ leaves",
              "last gen. raw (m)"):
        t.add_column(c)
    for name in args.worlds.split(","):
        world = load_world(name)
        grid = world.cspace
        s = grid.to_units(*world.start.xy)
        g = grid.to_units(*world.goal.xy)
        base = None
        for vname in args.variants.split(","):
            params = VARIANTS[vname]
            end = time.perf_counter() + args.time_limit
            t0 = time.perf_counter()
            try:
                r = hmnhs(grid, s, g, params, stop=lambda: time.perf_counter() > end)
            except MnhsError as e:
                t.add_row(name, vname, type(e).__name__, "-", "-", f"{(time.perf_counter() - t0) * 1e3:.0f}", "-",
                          "-", "-")
                continue
            ms = (time.perf_counter() - t0) * 1e3
            length = r.length * world.resolution
            if vname == "leaves":
                base = length
            ratio = f"{length / base:.3f}" if base else "-"
            how = "stopped" if r.stopped else ("certainty" if r.reached_certainty else "final")
            t.add_row(name, vname, how, "yes" if r.certain else "NO", str(len(r.generations)), f"{ms:.0f}",
                      f"{length:.2f}", ratio, f"{r.generations[-1].length * world.resolution:.2f}")
        console.print(f"{name} done")
    console.print(t)


if __name__ == "__main__":
    main()
