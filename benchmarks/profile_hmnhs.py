"""Where HMNHS spends its time: an exclusive-time breakdown of one call by phase (issue 7, profiling).

The planner's own functions are wrapped from outside (no change to the core): the CellMap build and
refinement (``CellMap.__init__``, ``decompose``), the search-state allocation (``SearchState.__init__``),
the numba search kernel split into the generation's MNHS and the local A* of the transfer
(``SearchState.run`` with and without ``restrict``), the open-list walk and point transfer
(``select_beta``, ``traced_cells``, ``reduced_graph_set``, ``unpark``), the per-generation geometry
(``raw_path``: portals and midpoints in Python) and the final geometry (``geometric_path``: funnel,
shortcut, tighten, exact check). Each phase's time excludes the wrapped phases it calls; "rest" is the
planner's loop itself. The kernel's expansions per second are set against grid A*'s on the same grid.

Run: ``python benchmarks/profile_hmnhs.py [WORLD ...] [--repeats 5] [--kernels] [--cprofile]`` (worlds: bundled
names, world files, Moving AI ``.map.scen`` paths with ``--query``, or FAMILY@N such as scatter@4000). Prints one table per world; ``--cprofile``
adds cProfile's top functions by own time (its overhead inflates the Python-side phases).
"""
from __future__ import annotations

import argparse
import cProfile
import functools
import pstats
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C

_totals: dict[str, float] = defaultdict(float)
_calls: dict[str, int] = defaultdict(int)
_stack: list[list] = []
_pushes = [0]  # open-list insertions (SearchState.ctr[0] deltas) during the kernels


def _wrap(name_of, fn):
    @functools.wraps(fn)
    def inner(*a, **kw):
        name = name_of(a, kw) if callable(name_of) else name_of
        _stack.append([name, 0.0])
        t0 = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            el = time.perf_counter() - t0
            _, child = _stack.pop()
            _totals[name] += el - child
            _calls[name] += 1
            if _stack:
                _stack[-1][1] += el

    return inner


def instrument() -> None:
    from mnhs_ompl.cells import CellMap
    from mnhs_ompl.hierarchy import generations as P
    from mnhs_ompl.search.mnhs import SearchState

    CellMap.__init__ = _wrap("CellMap build", CellMap.__init__)
    CellMap.decompose = _wrap("CellMap.decompose (split)", CellMap.decompose)
    SearchState.__init__ = _wrap("SearchState alloc (per generation)", SearchState.__init__)
    timed_run = _wrap(lambda a, kw: "kernel: local A* (transfer)" if kw.get("restrict") is not None
                      else "kernel: MNHS generation", SearchState.run)

    def run(self, *a, **kw):
        before = int(self.ctr[0])
        try:
            return timed_run(self, *a, **kw)
        finally:
            _pushes[0] += int(self.ctr[0]) - before

    SearchState.run = run
    SearchState.unpark = _wrap("transfer: unpark", SearchState.unpark)
    for name in ("select_beta", "traced_cells", "reduced_graph_set"):
        setattr(P, name, _wrap(f"transfer: {name}", getattr(P, name)))
    P.raw_path = _wrap("raw_path (portals, Python)", P.raw_path)
    P.path_fitness = _wrap("path_fitness", P.path_fitness)
    P._decomposable = _wrap("_decomposable", P._decomposable)
    P.geometric_path = _wrap("geometric_path (funnel, shortcut, tighten, check)", P.geometric_path)


def kernel_micro(cm) -> list[list]:
    """Per-operation costs of the search kernel's two data structures (``search.kernel_costs``, ``cells.kernel_costs``)."""
    from mnhs_ompl.cells.kernel_costs import neighbour_walk_cost
    from mnhs_ompl.search.kernel_costs import open_list_costs

    rows = []
    for n in (1000, 10000):
        churn, bands = open_list_costs(n)
        rows.append([f"open list of {n}: remove first + insert", f"{churn:.0f}"])
        rows.append([f"open list of {n}: band selection (last + 4 ceilings)", f"{bands:.0f}"])
    ns, degree = neighbour_walk_cost(cm)
    rows.append([f"neighbors() of a leaf ({degree:.1f} neighbours on average)", f"{ns:.0f}"])
    return rows


def load(spec: str, query: int):
    """A bundled name, a world file, or FAMILY@N for a generated world (``make_world(FAMILY, cells=N)``)."""
    from mnhs_ompl.worlds import load_world
    from mnhs_ompl.worlds.generate import make_world

    if "@" in spec:
        family, n = spec.split("@")
        return make_world(family, cells=int(n))
    return load_world(spec, query=query)


def profile_world(spec: str, query: int, repeats: int, use_cprofile: bool, kernels: bool = False) -> None:
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar

    w = load(spec, query)
    g = w.cspace
    s, t = g.to_units(*w.start.xy), g.to_units(*w.goal.xy)
    sc, gc = g.cell_of(*w.start.xy), g.cell_of(*w.goal.xy)
    hmnhs(g, s, t)
    grid_astar(g.blocked, sc, gc)
    _totals.clear()
    _calls.clear()
    _pushes[0] = 0
    total = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = hmnhs(g, s, t)
        total += time.perf_counter() - t0
    ta = min(C.timed(grid_astar, g.blocked, sc, gc)[0] for _ in range(repeats))
    a = grid_astar(g.blocked, sc, gc)
    cm = r.cellmap
    ids = cm.leaf_ids()
    deg = np.array([len(cm.neighbors(int(c))) for c in ids])
    path_deg = np.array([len(cm.neighbors(int(c))) for c in r.cells])
    rows = []
    accounted = sum(_totals.values())
    for name, v in sorted(_totals.items(), key=lambda kv: -kv[1]):
        rows.append([name, f"{_calls[name] / repeats:.0f}", C.fmt_ms(v / repeats), f"{100 * v / total:.1f}"])
    rows.append(["rest (planner loop, traces, numpy glue)", "", C.fmt_ms((total - accounted) / repeats),
                 f"{100 * (total - accounted) / total:.1f}"])
    exp_main = sum(x.expanded for x in r.generations)
    exp_local = sum(x.local_expanded for x in r.generations)
    k_main = _totals.get("kernel: MNHS generation", 0.0) / repeats
    k_local = _totals.get("kernel: local A* (transfer)", 0.0) / repeats
    C.print_table(
        f"HMNHS on {w.name}: {total / repeats * 1e3:.1f} ms per call (mean of {repeats}), "
        f"{len(r.generations)} generations, {r.generations[-1].leaves} leaves at the end",
        ["phase", "calls per plan", "ms per plan", "% of the call"], rows,
        caption=(f"MNHS kernel: {exp_main} expansions, {1e6 * k_main / max(exp_main, 1):.1f} us each; local A*: "
                 f"{exp_local} expansions, {1e6 * k_local / max(exp_local, 1):.1f} us each; grid A* on the same "
                 f"grid: {ta * 1e3:.1f} ms, {a.expanded} expansions, {1e6 * ta / max(a.expanded, 1):.2f} us each "
                 f"(includes its O(cells) state reset). Open-list insertions per expansion "
                 f"{_pushes[0] / repeats / max(exp_main + exp_local, 1):.1f}; final map: mean leaf degree "
                 f"{deg.mean():.1f} (max {deg.max()}), path cells' mean degree {path_deg.mean():.1f}"))
    if kernels:
        C.print_table(f"kernel micro-costs on {w.name}'s final cell map (numba loops)", ["operation", "ns"],
                      kernel_micro(cm))
    if use_cprofile:
        pr = cProfile.Profile()
        pr.enable()
        hmnhs(g, s, t)
        pr.disable()
        pstats.Stats(pr).sort_stats("tottime").print_stats(12)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("worlds", nargs="*", default=C.WORLDS)
    ap.add_argument("--query", type=int, default=0, help="scenario query for Moving AI worlds")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cprofile", action="store_true")
    ap.add_argument("--kernels", action="store_true", help="also time the open list and neighbour walk alone")
    args = ap.parse_args(argv)
    print(C.load_note())
    C.warm_up()
    instrument()
    for spec in args.worlds:
        profile_world(spec, args.query, args.repeats, args.cprofile, args.kernels)
    print(C.load_note())
    return 0


if __name__ == "__main__":
    sys.exit(main())
