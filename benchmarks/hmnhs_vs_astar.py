"""HMNHS against our numba grid A* and pyastar2d (C++) on the same C-space grid (issue 7, script 1).

For every case -- the five bundled 1000 x 1000 worlds (their start and goal) and every Moving AI map in
``../shared/movingai`` (all 200 queries of each scenario, or an evenly spaced sample) -- the three
planners run on the same grid, ``world.cspace.blocked``:

- HMNHS (``mnhs_ompl.hierarchy.hmnhs``, default ``HMNHSParams``): *time to first path* is
  ``PlanResult.time_to_first_s`` (from the call to the end of generation 1:
  a coarse path of cells, not yet collision-free); *final* is the whole call: every generation plus the
  funnel, shortening and the exact grid check of the collision-free polyline.
- our A* (``mnhs_ompl.search.grid_astar``: 8-connected, sqrt 2 diagonals, no corner cutting, octile
  heuristic): the search and the traceback of the cell path.
- pyastar2d (``astar_path`` with ``allow_diagonal=True`` on float32 weights, inf = blocked): a diagonal
  step costs as much as a straight one and corners may be cut, so its problem is a little easier than
  ours (``benchmarks/astar_vs_pyastar2d.py`` compares the two A*s on equal terms).

Per-map work is excluded from the per-query times and reported on its own: the C-space grid
(rasterisation with the robot's inflation, or a copy for the point robot of Moving AI) and its
summed-area table (``worlds.raster.cspace_grid``), pyastar2d's weight array, and HMNHS's preparation of
the map (``hierarchy.prepare``: its component map and per-grid search arrays, knowledge about the map,
not a query, as HPA*'s preprocessing), shown in ms and as a multiple of one median A* query.

Method: numba kernels are warmed up first, each map is prepared for HMNHS, and each planner runs once
untimed on the first query of every map (A* then holds its per-grid-size workspace, as it does in use);
every time is ``time.perf_counter`` wall time; each repeat
runs the three planners on each query one after the other in an order rotated from repeat to repeat,
so that load noise hits all of them alike; the table gives medians over the repeats (per query), and
for Moving AI maps the median and the sum over queries of those medians, and the median over queries
of the per-query time ratio. Lengths are in grid units: HMNHS's is its shortened any-angle polyline,
A*'s its 8-connected cell path.

Run: ``python benchmarks/hmnhs_vs_astar.py [--quick]`` (``--quick``: 20 queries per map, 3 repeats;
default: all queries, 9 repeats on the worlds and 3 on the maps; about 15 minutes, most of it HMNHS on
maze512). Writes ``out/hmnhs_vs_astar.png``.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C

PLANNERS = ("hmnhs", "astar", "pyastar2d")


@dataclass
class Query:
    start_uv: tuple[float, float]
    goal_uv: tuple[float, float]
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    optimal: float | None = None  # the scenario's 8-connected optimum (Moving AI)


@dataclass
class Case:
    name: str
    kind: str  # "world" | "movingai"
    grid: object  # CSpaceGrid
    queries: list[Query]
    cspace_s: float  # C-space grid + summed-area table, once per map
    sat_s: float  # the summed-area table alone
    prepare_s: float  # HMNHS's preparation of the map (hierarchy.prepare), once, before its queries


@dataclass
class Timing:
    first: list[list[float]] = field(default_factory=list)  # [query][repeat]
    final: list[list[float]] = field(default_factory=list)
    astar: list[list[float]] = field(default_factory=list)
    pyastar: list[list[float]] = field(default_factory=list)
    cpu: dict[str, list[list[float]]] = field(default_factory=dict)  # planner -> [query][repeat] CPU s
    h_len: list[float] = field(default_factory=list)
    h_raw: list[float] = field(default_factory=list)
    a_len: list[float] = field(default_factory=list)
    gens: list[int] = field(default_factory=list)
    certain: list[bool] = field(default_factory=list)
    failures: int = 0


def _per_map_costs(world, params) -> tuple[object, float, float, float]:
    from mnhs_ompl.cspace import summed_area_table
    from mnhs_ompl.hierarchy import prepare

    t_cs, grid = C.timed(C.build_cspace, world)
    t_sat = min(C.timed(summed_area_table, grid.blocked)[0] for _ in range(3))
    t_prep = C.timed(prepare, grid, params)[0]  # once: it is kept for the grid's queries
    return grid, t_cs, t_sat, t_prep


def world_cases(names: list[str], params) -> list[Case]:
    from mnhs_ompl.worlds import load_world

    out = []
    for name in names:
        w = load_world(name)
        grid, t_cs, t_sat, t_prep = _per_map_costs(w, params)
        q = Query(grid.to_units(*w.start.xy), grid.to_units(*w.goal.xy), grid.cell_of(*w.start.xy),
                  grid.cell_of(*w.goal.xy))
        out.append(Case(name, "world", grid, [q], t_cs, t_sat, t_prep))
    return out


def movingai_case_list(per_map: int | None, params) -> list[Case]:
    from mnhs_ompl.worlds.movingai import load_movingai_world

    out = []
    for mc in C.movingai_cases(C.MOVINGAI, per_map):
        w = load_movingai_world(mc.map_path, query=0)
        grid, t_cs, t_sat, t_prep = _per_map_costs(w, params)
        qs = [Query((q.start[0] + 0.5, q.start[1] + 0.5), (q.goal[0] + 0.5, q.goal[1] + 0.5), q.start, q.goal,
                    q.optimal) for q in mc.queries]
        out.append(Case(mc.name, "movingai", grid, qs, t_cs, t_sat, t_prep))
    return out


def run_case(case: Case, repeats: int, params, progress=None, task=None) -> Timing:
    import pyastar2d

    from mnhs_ompl.errors import NoPathError
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar

    grid = case.grid
    weights = np.where(grid.blocked, np.inf, 1.0).astype(np.float32)  # per-map work, not timed
    tm = Timing()
    nq = len(case.queries)
    tm.first = [[] for _ in range(nq)]
    tm.final = [[] for _ in range(nq)]
    tm.astar = [[] for _ in range(nq)]
    tm.pyastar = [[] for _ in range(nq)]
    tm.cpu = {p: [[] for _ in range(nq)] for p in PLANNERS}
    results: list[dict] = [{} for _ in range(nq)]

    def run(planner: str, i: int, q: Query) -> None:
        if planner == "hmnhs":
            t, c, r = C.timed_cpu(hmnhs, grid, q.start_uv, q.goal_uv, params)
            tm.final[i].append(t)
            tm.first[i].append(r.time_to_first_s)
            results[i]["hmnhs"] = r
        elif planner == "astar":
            try:
                t, c, r = C.timed_cpu(grid_astar, grid.blocked, q.start_cell, q.goal_cell)
            except NoPathError:
                t, c, r = float("nan"), float("nan"), None
            tm.astar[i].append(t)
            results[i]["astar"] = r
        else:
            t, c, _ = C.timed_cpu(pyastar2d.astar_path, weights, (q.start_cell[1], q.start_cell[0]),
                                  (q.goal_cell[1], q.goal_cell[0]), allow_diagonal=True)
            tm.pyastar[i].append(t)
        tm.cpu[planner][i].append(c)

    # Untimed warm-up on this map: A* allocates its per-grid-size workspace on the first call (page
    # faults of ~41 bytes a cell), pyastar2d and HMNHS touch their arrays for the first time.
    q0 = case.queries[0]
    for planner in PLANNERS:
        run(planner, 0, q0)
    for lst in (tm.first, tm.final, tm.astar, tm.pyastar, *tm.cpu.values()):
        lst[0].clear()
    for k in range(repeats):
        for i, q in enumerate(case.queries):
            for planner in C.rotations(PLANNERS, k + i):
                run(planner, i, q)
            if progress is not None:
                progress.advance(task)
    for i in range(nq):
        h = results[i]["hmnhs"]
        a = results[i]["astar"]
        tm.h_len.append(h.length)
        tm.h_raw.append(h.raw_length)
        tm.a_len.append(a.length if a is not None else float("nan"))
        tm.gens.append(len(h.generations))
        tm.certain.append(bool(h.certain))
        tm.failures += int(not h.certain)
    return tm


def _med(xs: list[list[float]]) -> np.ndarray:
    return np.array([C.median(x) for x in xs])


@dataclass
class Row:
    case: Case
    tm: Timing

    @property
    def first(self) -> np.ndarray:
        return _med(self.tm.first)

    @property
    def final(self) -> np.ndarray:
        return _med(self.tm.final)

    @property
    def astar(self) -> np.ndarray:
        return _med(self.tm.astar)

    @property
    def pyastar(self) -> np.ndarray:
        return _med(self.tm.pyastar)

    def cpu(self, planner: str) -> np.ndarray:
        return _med(self.tm.cpu[planner])


def print_tables(rows: list[Row], repeats: dict[str, int]) -> None:
    cols = ["case", "queries", "C-space+SAT ms (per map)", "SAT ms", "HMNHS prepare ms (per map)",
            "prepare / A*", "HMNHS first ms",
            "HMNHS final ms", "A* ms", "pyastar2d ms", "final / A*", "final / pyastar2d", "first / A*",
            "final / A* (CPU)",
            "len HMNHS / A*", "generations", "certain"]
    body = []
    for r in rows:
        first, final, astar, pya = r.first, r.final, r.astar, r.pyastar
        lr = np.array(r.tm.h_len) / np.array(r.tm.a_len)
        body.append([
            r.case.name, len(r.case.queries), C.fmt_ms(r.case.cspace_s), C.fmt_ms(r.case.sat_s),
            C.fmt_ms(r.case.prepare_s), C.fmt(r.case.prepare_s / np.nanmedian(astar), ".1f"),
            C.fmt_ms(np.median(first)), C.fmt_ms(np.median(final)),
            C.fmt_ms(np.nanmedian(astar)), C.fmt_ms(np.median(pya)), C.fmt(np.nanmedian(final / astar)),
            C.fmt(np.median(final / pya)), C.fmt(np.nanmedian(first / astar)),
            C.fmt(np.nanmedian(r.cpu("hmnhs") / r.cpu("astar"))), C.fmt(np.nanmedian(lr), ".4f"),
            f"{int(np.median(r.tm.gens))}" + (f" (max {max(r.tm.gens)})" if len(r.tm.gens) > 1 else ""),
            f"{sum(r.tm.certain)}/{len(r.tm.certain)}"])
    C.print_table(
        "HMNHS vs grid A* (numba) vs pyastar2d (C++), same C-space grid: medians", cols, body,
        caption=(f"repeats: worlds {repeats['world']}, Moving AI {repeats['movingai']}; Moving AI rows: median "
                 "over queries of per-query medians; ratios are medians of per-query ratios. C-space, SAT "
                 "and HMNHS's preparation are one-off per-map costs, not in the query times (prepare / A*: in "
                 "median A* queries of that map). Times are wall "
                 "time (perf_counter); the CPU column is the same ratio in process CPU time, less disturbed by "
                 "other jobs on a shared machine."))
    mai = [r for r in rows if r.case.kind == "movingai"]
    if mai:
        cols = ["map", "queries", "HMNHS first s (sum)", "HMNHS final s (sum)", "A* s (sum)",
                "pyastar2d s (sum)", "final / A* (sums)", "final / pyastar2d (sums)",
                "queries final < A*", "HMNHS len / published optimum (median)", "max final ms"]
        body = []
        for r in mai:
            opt = np.array([q.optimal for q in r.case.queries])
            ok = opt > 0
            body.append([r.case.name, len(r.case.queries), C.fmt(r.first.sum()), C.fmt(r.final.sum()),
                         C.fmt(np.nansum(r.astar)), C.fmt(r.pyastar.sum()),
                         C.fmt(r.final.sum() / np.nansum(r.astar)), C.fmt(r.final.sum() / r.pyastar.sum()),
                         f"{int(np.sum(r.final < r.astar))}/{len(r.final)}",
                         C.fmt(np.median(np.array(r.tm.h_len)[ok] / opt[ok]), ".4f"),
                         C.fmt_ms(r.final.max(), 0)])
        C.print_table("Moving AI maps: totals over the queries (sums of per-query medians)", cols, body)
    worlds = [r for r in rows if r.case.kind == "world"]
    if worlds:
        checks = []
        for r in worlds:
            f, a, p, fi = float(r.final[0]), float(r.astar[0]), float(r.pyastar[0]), float(r.first[0])
            checks.append([r.case.name, "yes" if f <= 0.2 * a else f"no ({f / a:.2f} x)",
                           "yes" if f < p else f"no ({f / p:.2f} x)",
                           "yes" if fi < 5e-3 else f"no ({fi * 1e3:.1f} ms)"])
        C.print_table("issue 7 targets on the bundled worlds",
                      ["world", "final <= 0.2 x A*", "final < pyastar2d", "first < 5 ms"], checks)


def plot(rows: list[Row], path: Path) -> None:
    plt = C.pyplot()
    mai = [r for r in rows if r.case.kind == "movingai"]
    ncol = 2 if mai else 1
    fig, axes = plt.subplots(1, ncol, figsize=(7.5 * ncol, 5.2), squeeze=False)
    ax = axes[0, 0]
    series = [("HMNHS first", "first", "tab:cyan"), ("HMNHS final", "final", "tab:blue"),
              ("our A*", "astar", "tab:orange"), ("pyastar2d", "pyastar", "tab:red")]
    y = np.arange(len(rows))
    hgt = 0.8 / len(series)
    for k, (label, attr, color) in enumerate(series):
        vals = [np.nanmedian(getattr(r, attr)) * 1e3 for r in rows]
        ax.barh(y + (k - 1.5) * hgt, vals, hgt, label=label, color=color)
    for yi, r in zip(y, rows):
        ratio = np.nanmedian(r.final / r.astar)
        top = max(np.nanmedian(getattr(r, a)) for _, a, _ in series) * 1e3
        ax.text(top * 1.1, yi, f"final/A* {ratio:.2f}", va="center", fontsize=8)
    ax.set_yticks(y, [f"{r.case.name} ({len(r.case.queries)})" for r in rows])
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlim(right=ax.get_xlim()[1] * 8)
    ax.set_xlabel("time per query [ms], median (Moving AI: median over queries)")
    ax.set_title("HMNHS vs grid A* on the same C-space grid", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    if mai:
        ax = axes[0, 1]
        markers = ["o", "s", "^", "D", "v"]
        lo, hi = np.inf, 0.0
        for m, r in zip(markers, mai):
            a, f = r.astar * 1e3, r.final * 1e3
            ax.scatter(a, f, s=10, marker=m, alpha=0.6, label=r.case.name)
            lo, hi = min(lo, np.nanmin(a), np.nanmin(f)), max(hi, np.nanmax(a), np.nanmax(f))
        xs = np.array([lo, hi])
        ax.plot(xs, xs, "k-", lw=0.8, label="equal time")
        ax.plot(xs, 0.2 * xs, "k--", lw=0.8, label="0.2 x A* (target)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("our A* [ms]")
        ax.set_ylabel("HMNHS final [ms]")
        ax.set_title("Moving AI: one point per query (medians over repeats)", fontsize=10)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="20 queries per Moving AI map, 3 repeats")
    ap.add_argument("--repeats", type=int, default=None, help="repeats on the bundled worlds (default 9; quick 3)")
    ap.add_argument("--map-repeats", type=int, default=None, help="repeats on Moving AI maps (default 3)")
    ap.add_argument("--per-map", type=int, default=None, help="evenly spaced sample of N queries per map")
    ap.add_argument("--worlds", nargs="*", default=C.WORLDS)
    ap.add_argument("--no-movingai", action="store_true")
    ap.add_argument("-o", "--output", type=Path, default=None, help="PNG (default out/hmnhs_vs_astar.png)")
    args = ap.parse_args(argv)
    try:
        import pyastar2d  # noqa: F401
    except ImportError:
        print("pyastar2d is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return 2
    from rich.progress import Progress

    from mnhs_ompl.hierarchy import HMNHSParams

    params = HMNHSParams()
    repeats = {"world": args.repeats or (3 if args.quick else 9),
               "movingai": args.map_repeats or 3}
    per_map = args.per_map if args.per_map is not None else (20 if args.quick else None)
    print(C.load_note())
    C.warm_up()
    cases = world_cases(args.worlds, params)
    if not args.no_movingai:
        mai = movingai_case_list(per_map, params)
        if not mai:
            print(C.movingai_missing_message())
        cases += mai
    rows = []
    t0 = time.perf_counter()
    with Progress() as progress:
        task = progress.add_task("benchmark", total=sum(len(c.queries) * repeats[c.kind] for c in cases))
        for case in cases:
            progress.update(task, description=f"{case.name} ({len(case.queries)} queries)")
            rows.append(Row(case, run_case(case, repeats[case.kind], params, progress, task)))
    print_tables(rows, repeats)
    print(f"HMNHS parameters: {params.tag()}; total benchmark time {time.perf_counter() - t0:.0f} s")
    out = C.figure_path("hmnhs_vs_astar.png", args.output)
    plot(rows, out)
    C.done([out])
    return 0


if __name__ == "__main__":
    sys.exit(main())
