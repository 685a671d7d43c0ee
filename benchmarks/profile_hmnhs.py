"""Where HMNHS spends its time: an exclusive-time breakdown of one call by phase (issue 7, profiling).

The planner's own functions are wrapped from outside (no change to the core). The default components
engine (``hierarchy/corridor.py``): generation 1's route over crossings, the transfer, the first answer
(the route refined component by component), the local A* of generation 2 and its field tables, the
trace of its cell path, the final geometry (cell points, funnel, any-angle steps) and the bounded
second look; the map is prepared first (``hierarchy.prepare``, timed apart: per-map work), so the
phases are a query's own. The leaf engine (``--params leaves``): the CellMap build and
refinement (``CellMap.__init__``, ``decompose``), the search-state allocation (``SearchState.__init__``),
the numba search kernel split into the generation's MNHS and the local A* of the transfer
(``SearchState.run`` with and without ``restrict``), the open-list walk and point transfer
(``select_beta``, ``traced_cells``, ``reduced_graph_set``, ``unpark``), the per-generation geometry
(``raw_path``: portals and midpoints in Python) and the final geometry (``geometric_path``: funnel,
shortcut, tighten, exact check). Each phase's time excludes the wrapped phases it calls; "rest" is the
planner's loop itself. The kernel's expansions per second are set against grid A*'s on the same grid.

Times are this process's CPU time (``time.process_time``: the machine is often shared).

Run: ``python benchmarks/profile_hmnhs.py [WORLD ...] [--repeats 5] [--params leaves] [--kernels] [--cprofile]``
(worlds: bundled names, world files, Moving AI ``.map.scen`` paths with ``--query``, or FAMILY@N such as
scatter@4000 or maze@4000). Prints one table per world; ``--cprofile`` adds cProfile's top functions by
own time (its overhead inflates the Python-side phases).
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
        t0 = time.process_time()
        try:
            return fn(*a, **kw)
        finally:
            el = time.process_time() - t0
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
    from mnhs_ompl.hierarchy import corridor as E

    for name, label in (("component_map", "component map (cached after prepare)"),
                        ("_route", "generation 1: route over crossings (MNHS)"),
                        ("_transfer", "transfer: reduced set"),
                        ("_first_path", "first answer: route refined per component"),
                        ("_fields", "local A*: field tables"),
                        ("_local_astar", "generation 2: local A* (kernel)"),
                        ("_trace", "trace of the cell path"),
                        ("_final", "final: cell points"),
                        ("_any_angle", "final: any-angle (fused kernel)"),
                        ("_any_angle_steps", "final: any-angle steps (long paths)"),
                        ("_taut", "final: funnel (long paths)"),
                        ("_second_look", "second look (length bound)")):
        setattr(E, name, _wrap(label, getattr(E, name)))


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


def load(spec: str, query: int | None):
    """A bundled name, a world file, or FAMILY@N for a generated world (``make_world(FAMILY, cells=N)``)."""
    from mnhs_ompl.worlds import load_world
    from mnhs_ompl.worlds.generate import make_world

    if "@" in spec:
        family, n = spec.split("@")
        return make_world(family, cells=int(n))
    return load_world(spec, query=query)


def profile_world(spec: str, query: int | None, repeats: int, use_cprofile: bool, kernels: bool = False,
                  params=None) -> None:
    from mnhs_ompl.hierarchy import hmnhs, prepare
    from mnhs_ompl.search import grid_astar

    w = load(spec, query)
    g = w.cspace
    s, t = g.to_units(*w.start.xy), g.to_units(*w.goal.xy)
    sc, gc = g.cell_of(*w.start.xy), g.cell_of(*w.goal.xy)
    c0 = time.process_time()
    prep = prepare(g, params)
    t_prep = time.process_time() - c0
    hmnhs(g, s, t, params)
    grid_astar(g.blocked, sc, gc)
    _totals.clear()
    _calls.clear()
    _pushes[0] = 0
    total = 0.0
    for _ in range(repeats):
        t0 = time.process_time()
        r = hmnhs(g, s, t, params)
        total += time.process_time() - t0
    ta = min(C.timed_cpu(grid_astar, g.blocked, sc, gc)[1] for _ in range(repeats))
    a = grid_astar(g.blocked, sc, gc)
    rows = []
    accounted = sum(_totals.values())
    for name, v in sorted(_totals.items(), key=lambda kv: -kv[1]):
        rows.append([name, f"{_calls[name] / repeats:.0f}", C.fmt_ms(v / repeats), f"{100 * v / total:.1f}"])
    rows.append(["rest (planner loop, traces, numpy glue)", "", C.fmt_ms((total - accounted) / repeats),
                 f"{100 * (total - accounted) / total:.1f}"])
    exp_main = sum(x.expanded for x in r.generations)
    exp_local = sum(x.local_expanded for x in r.generations)
    k_main = _totals.get("kernel: MNHS generation", _totals.get("generation 1: route over crossings (MNHS)", 0.0))
    k_local = _totals.get("kernel: local A* (transfer)", _totals.get("generation 2: local A* (kernel)", 0.0))
    cm = r.cellmap
    # the components engine counts generation 2's local A* in its ``expanded`` too, the leaf engine apart
    exp_coarse = exp_main if cm is not None else exp_main - exp_local
    if cm is not None:  # the leaf engine's refined cell map
        ids = cm.leaf_ids()
        deg = np.array([len(cm.neighbors(int(c))) for c in ids])
        path_deg = np.array([len(cm.neighbors(int(c))) for c in r.cells])
        graph = (f". Open-list insertions per expansion {_pushes[0] / repeats / max(exp_main + exp_local, 1):.1f}; "
                 f"final map: mean leaf degree {deg.mean():.1f} (max {deg.max()}), path cells' mean degree "
                 f"{path_deg.mean():.1f}")
    else:
        graph = (f"; prepared before the timed calls in {t_prep * 1e3:.1f} ms: {prep.components} components, "
                 f"{prep.crossings} crossings")
    C.print_table(
        f"HMNHS on {w.name}: {total / repeats * 1e3:.1f} ms CPU per call (mean of {repeats}), "
        f"{len(r.generations)} generations, {r.generations[-1].leaves} leaves at the end, length {r.length:.0f} "
        f"(A* {a.length:.0f})",
        ["phase", "calls per plan", "CPU ms per plan", "% of the call"], rows,
        caption=(f"MNHS over the coarse graph: {exp_coarse} expansions, "
                 f"{1e6 * k_main / repeats / max(exp_coarse, 1):.1f} us each; local A*: {exp_local} "
                 f"expansions, {1e6 * k_local / repeats / max(exp_local, 1):.1f} us each; grid A* on the same grid: "
                 f"{ta * 1e3:.1f} ms CPU, {a.expanded} expansions, {1e6 * ta / max(a.expanded, 1):.2f} us each "
                 f"(includes its O(cells) state reset){graph}"))
    if kernels and cm is not None:
        C.print_table(f"kernel micro-costs on {w.name}'s final cell map (numba loops)", ["operation", "ns"],
                      kernel_micro(cm))
    if use_cprofile:
        pr = cProfile.Profile()
        pr.enable()
        hmnhs(g, s, t, params)
        pr.disable()
        pstats.Stats(pr).sort_stats("tottime").print_stats(12)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("worlds", nargs="*", default=C.WORLDS)
    ap.add_argument("--query", type=int, default=None, help="scenario query for Moving AI worlds (default 0)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cprofile", action="store_true")
    ap.add_argument("--kernels", action="store_true", help="also time the open list and neighbour walk alone "
                    "(leaf engine)")
    ap.add_argument("--params", choices=("default", "leaves", "literal"), default="default",
                    help="HMNHS settings: the default components engine, the leaf engine, the paper-literal one")
    args = ap.parse_args(argv)
    print(C.load_note())
    C.warm_up()
    instrument()
    from mnhs_ompl.hierarchy import HMNHSParams

    params = {"default": HMNHSParams(), "leaves": HMNHSParams.leaves(),
              "literal": HMNHSParams.paper_literal()}[args.params]
    for spec in args.worlds:
        profile_world(spec, args.query, args.repeats, args.cprofile, args.kernels, params)
    print(C.load_note())
    return 0


if __name__ == "__main__":
    sys.exit(main())
