"""Issue 11's judge: HMNHS against our grid A* on every kind of map, each target flagged met / not met.

Maps, in one run: every Moving AI scenario of ``../shared/movingai`` (``--movingai DIR``; skipped with a
note when absent), a generated set (``benchmarks/maps.py``: rooms, clutter 10-35 %, mazes with corridors
1-8, caves, city; ``--set tune`` or ``--set holdout``, the latter for judging only) and the five bundled
1000 x 1000 worlds (their start and goal).

Per query, side by side in one warm process (every kernel is loaded or compiled first on a small map,
``planning.warm_up``; on every map A* runs once untimed, so it holds its per-grid workspace as in use,
and HMNHS prepares the map, ``hierarchy.prepare``: its component map and search arrays, timed apart
from the queries and printed in ms and as a multiple of one median A* query; ``--no-prepare``: one
untimed HMNHS query instead, as before preparation existed): our grid A* (``grid_astar``: 8-connected,
no corner cutting, octile; search and traceback) and HMNHS (``hmnhs`` with default ``HMNHSParams`` or
``--params k=v,...``; the whole call, under a per-query time limit ``--time-limit``). Wall time by
``time.perf_counter`` (``--clock cpu``: this process's CPU time, for a loaded machine); ``--repeats``
takes the per-query median over repeats (planners alternating).

Honesty: a query counts as *exact* only if HMNHS says so (``certain``) **and** its polyline passes the
exact reference check (``tests/reference.polyline_free_exact``: plain Python with exact fractions,
independent of the package's segment test) **and** it starts and ends at the query's start and goal. A
planner's own claim is never taken; failures are counted and listed.

Per map: exact rate; median, 95th percentile and max of the per-query time ratio HMNHS / A*; median
absolute times; the first verified collision-free path time if ``PlanResult`` exposes it
(``time_to_first_free_s``; else "n/a"); the largest HMNHS query time; HMNHS length / the 8-connected
optimum (A*'s length in the same run), median and worst. Targets (issue 11, "What to reach"):

- Moving AI maps: 100 % exact, median ratio <= 0.5, p95 <= 2, no query over 1 s;
- bundled worlds: ratio <= 0.2 (single, scalability, scatter, maze), <= 1 (free);
- generated maps ("the same holds on maps you generate of each kind"): read here as the bundled-world
  bound on the median, ratio <= 0.2, and the Moving AI ones on the rest: 100 % exact, p95 <= 2, no query
  over 1 s;
- every map: length median <= 1.00 x and worst <= 1.05 x the 8-connected optimum;
- first collision-free path <= 5 ms on 1000^2 maps (when exposed).
The growth exponent target is ``benchmarks/scaling.py``'s.

Run: ``python benchmarks/issue11.py [--quick] [--set tune|holdout] [--params chunk=32,beta=5]`` (quick:
generated maps of side <= 1024 with 8 queries, 10 Moving AI queries a scenario, a few minutes). Writes
``out/issue11.json`` and ``out/issue11.png``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))  # the exact reference check lives with the tests' references
import _common as C  # noqa: E402
import maps as M  # noqa: E402
from reference import polyline_free_exact  # noqa: E402

TARGETS = {
    "movingai": {"median": 0.5, "p95": 2.0, "max_s": 1.0},
    "generated": {"median": 0.2, "p95": 2.0, "max_s": 1.0},
    "world": {"median": 0.2, "p95": None, "max_s": None},
}
LEN_MEDIAN, LEN_WORST, FIRST_FREE_S = 1.00, 1.05, 0.005
#: the clock of every time (``--clock``): wall time, or this process's CPU time, which other jobs on a
#: shared machine disturb less (one query's wall time at load 7 on 2 cores may hold 10+ ms of waiting)
CLOCK = time.perf_counter


@dataclass
class Case:
    name: str
    group: str  # "movingai" | "generated" | "world"
    kind: str
    blocked: np.ndarray
    queries: list  # [(start_uv, goal_uv, start_cell, goal_cell)]


@dataclass
class QueryResult:
    astar_s: float
    hmnhs_s: float
    optimum: float | None
    length: float | None
    claimed_exact: bool
    verified: bool
    first_free_s: float | None
    status: str  # "exact" | "not certain" | "fails reference" | "wrong ends" | "timeout" | "error: ..."


@dataclass
class MapResult:
    case: Case
    results: list[QueryResult] = field(default_factory=list)
    prepare_s: float | None = None  # HMNHS's preparation of the map (``hierarchy.prepare``), before the queries

    def summary(self) -> dict:
        rs = self.results
        ratios = [r.hmnhs_s / r.astar_s for r in rs if r.astar_s > 0]
        lens = [r.length / r.optimum for r in rs if r.verified and r.optimum and r.length is not None]
        first = [r.first_free_s for r in rs if r.first_free_s is not None]
        d = {"map": self.case.name, "group": self.case.group, "kind": self.case.kind,
             "side": int(max(self.case.blocked.shape)), "queries": len(rs),
             "exact": sum(r.verified for r in rs),
             "claimed_but_failed_reference": sum(r.claimed_exact and not r.verified for r in rs),
             "ratio_median": _q(ratios, 50), "ratio_p95": _q(ratios, 95), "ratio_max": max(ratios, default=None),
             "astar_median_s": _q([r.astar_s for r in rs], 50), "hmnhs_median_s": _q([r.hmnhs_s for r in rs], 50),
             "hmnhs_max_s": max((r.hmnhs_s for r in rs), default=None), "prepare_s": self.prepare_s,
             "first_free_median_s": _q(first, 50), "first_free_max_s": max(first, default=None),
             "length_median": _q(lens, 50), "length_worst": max(lens, default=None),
             "statuses": dict(sorted({s: sum(r.status == s for r in rs) for s in {r.status for r in rs}}.items()))}
        d["prepare_per_astar"] = (None if self.prepare_s is None or not d["astar_median_s"] else
                                  self.prepare_s / d["astar_median_s"])
        d["targets"] = targets(d, self.case)
        return d


def _q(xs, pct):
    xs = [x for x in xs if x is not None]
    return float(np.percentile(xs, pct)) if xs else None


def targets(d: dict, case: Case) -> dict[str, bool | None]:
    """Each target of the issue that applies to this map: True met, False not met, None not measurable."""
    t = TARGETS[case.group]
    out: dict[str, bool | None] = {"exact 100%": d["exact"] == d["queries"]}
    bound = t["median"]
    if case.group == "world" and case.name == "free":
        bound = 1.0
    d["median_bound"] = bound
    out["median ratio <= bound"] = None if d["ratio_median"] is None else d["ratio_median"] <= bound
    if t["p95"] is not None:
        out[f"p95 <= {t['p95']:g}x"] = None if d["ratio_p95"] is None else d["ratio_p95"] <= t["p95"]
    if t["max_s"] is not None:
        out[f"max <= {t['max_s']:g} s"] = None if d["hmnhs_max_s"] is None else d["hmnhs_max_s"] <= t["max_s"]
    out[f"length median <= {LEN_MEDIAN:.2f}"] = None if d["length_median"] is None else d["length_median"] <= LEN_MEDIAN + 1e-9
    out[f"length worst <= {LEN_WORST:.2f}"] = None if d["length_worst"] is None else d["length_worst"] <= LEN_WORST + 1e-9
    if d["side"] == 1000:
        out["first free <= 5 ms"] = None if d["first_free_max_s"] is None else d["first_free_max_s"] <= FIRST_FREE_S
    return out


# ---------------------------------------------------------------------------------------------------
# inputs


def movingai_cases(folder: Path, per_map: int | None) -> list[Case]:
    from mnhs_ompl.worlds.movingai import read_map

    out = []
    for mc in C.movingai_cases(folder, per_map):
        b = read_map(mc.map_path)
        qs = [((q.start[0] + 0.5, q.start[1] + 0.5), (q.goal[0] + 0.5, q.goal[1] + 0.5), q.start, q.goal)
              for q in mc.queries]
        out.append(Case(mc.name, "movingai", "movingai", b, qs))
    return out


def generated_cases(set_name: str, quick: bool, n_queries: int, seed: int = 0) -> list[Case]:
    from mnhs_ompl.worlds.movingai import read_map, read_scenario

    out = []
    folder = C.OUT / "maps" / M.set_folder(set_name, seed)
    for spec in M.select(set_name, quick, seed):
        sp = M.build(spec, folder, n_queries)
        b = read_map(sp.with_name(f"{spec.name}.map"))
        qs = read_scenario(sp)
        if len(qs) > n_queries:  # an evenly spaced sample keeps every bucket represented
            qs = [qs[i] for i in np.unique(np.round(np.linspace(0, len(qs) - 1, n_queries)).astype(int))]
        out.append(Case(spec.name, "generated", spec.kind, b,
                        [((q.start[0] + 0.5, q.start[1] + 0.5), (q.goal[0] + 0.5, q.goal[1] + 0.5), q.start, q.goal)
                         for q in qs]))
    return out


def world_cases(names: list[str]) -> list[Case]:
    return [Case(q.name, "world", q.name, q.grid.blocked, [(q.start_uv, q.goal_uv, q.start_cell, q.goal_cell)])
            for q in C.world_queries(names)]


# ---------------------------------------------------------------------------------------------------
# running


def parse_params(text: str | None):
    """``k=v,k=v`` into HMNHSParams (values typed like the field's default); ``literal`` alone or first:
    ``HMNHSParams.paper_literal``."""
    from mnhs_ompl.hierarchy import HMNHSParams

    if not text:
        return HMNHSParams()
    items = [s.strip() for s in text.split(",") if s.strip()]
    literal = bool(items) and items[0] == "literal"
    items = items[1:] if literal else items
    fields = {f.name: f for f in dataclasses.fields(HMNHSParams)}
    kw = {}
    for it in items:
        k, _, v = it.partition("=")
        if k not in fields or not _:
            raise SystemExit(f"--params: unknown setting {it!r} (settings: {', '.join(fields)})")
        default = getattr(HMNHSParams(), k)
        if v.lower() in ("none", "null"):
            kw[k] = None
        elif isinstance(default, bool):
            kw[k] = v.lower() in ("1", "true", "yes")
        elif isinstance(default, int):
            kw[k] = int(v)
        elif isinstance(default, float) or default is None:
            try:
                kw[k] = int(v) if v.lstrip("-").isdigit() else float(v)
            except ValueError:
                kw[k] = v
        else:
            kw[k] = v
    return HMNHSParams.paper_literal(**kw) if literal else HMNHSParams(**kw)


def _first_free(res) -> float | None:
    for name in ("time_to_first_free_s", "time_to_first_verified_s", "first_free_s"):
        v = getattr(res, name, None)
        if v is not None:
            return float(v)
    return None


def run_query(blocked, grid, q, params, time_limit: float, repeats: int) -> QueryResult:
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar

    s_uv, g_uv, s_cell, g_cell = q
    ta, th, res, opt, err = [], [], None, None, None
    for rep in range(repeats):
        for who in C.rotations(["astar", "hmnhs"], rep):
            if who == "astar":
                c0 = CLOCK()
                a = grid_astar(blocked, tuple(int(v) for v in s_cell), tuple(int(v) for v in g_cell))
                ta.append(CLOCK() - c0)
                opt = a.length
            else:
                end = time.perf_counter() + time_limit  # the limit is wall time, whatever the clock
                c0 = CLOCK()
                try:
                    res = hmnhs(grid, s_uv, g_uv, params, stop=lambda: time.perf_counter() >= end)
                except MnhsError as e:  # SearchStopped before a first path, NoPathError, ...
                    res, err = None, type(e).__name__
                th.append(CLOCK() - c0)
    astar_s, hmnhs_s = statistics.median(ta), statistics.median(th)
    if res is None:
        return QueryResult(astar_s, hmnhs_s, opt, None, False, False, None, f"error: {err}")
    path = np.asarray(res.path_uv, float)
    claimed = bool(res.certain)
    ends_ok = (len(path) >= 1 and np.allclose(path[0], s_uv, rtol=0, atol=1e-9)
               and np.allclose(path[-1], g_uv, rtol=0, atol=1e-9))
    free = polyline_free_exact(blocked, path) if len(path) else False
    verified = claimed and free and ends_ok
    if verified:
        status = "exact"
    elif getattr(res, "stopped", False) and not claimed:
        status = "timeout"
    elif not claimed:
        status = "not certain"
    elif not free:
        status = "fails reference"
    else:
        status = "wrong ends"
    return QueryResult(astar_s, hmnhs_s, opt, float(res.length), claimed, verified, _first_free(res), status)


def run_case(case: Case, params, time_limit: float, repeats: int, progress, task, prepare: bool = True) -> MapResult:
    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar

    grid = CSpaceGrid(case.blocked)
    s_uv, g_uv, s_cell, g_cell = case.queries[0]
    mr = MapResult(case)
    try:  # untimed: A*'s per-grid workspace
        grid_astar(case.blocked, tuple(int(v) for v in s_cell), tuple(int(v) for v in g_cell))
    except Exception:  # noqa: BLE001 - the timed run reports it
        pass
    if prepare:  # HMNHS's per-map work (component map, search arrays), timed apart from the queries
        from mnhs_ompl.hierarchy import prepare as prepare_grid

        end = time.perf_counter() + time_limit
        c0 = CLOCK()
        prepare_grid(grid, params, stop=lambda: time.perf_counter() >= end)
        mr.prepare_s = CLOCK() - c0
    else:  # as before preparation existed: one untimed query (it builds the map only if it is long)
        try:
            end = time.perf_counter() + time_limit
            hmnhs(grid, s_uv, g_uv, params, stop=lambda: time.perf_counter() >= end)
        except Exception:  # noqa: BLE001 - the timed run reports it
            pass
    for q in case.queries:
        mr.results.append(run_query(case.blocked, grid, q, params, time_limit, repeats))
        progress.advance(task)
    return mr


# ---------------------------------------------------------------------------------------------------
# output


def _flag(v: bool | None) -> str:
    return "-" if v is None else ("met" if v else "NOT met")


def print_tables(summaries: list[dict]) -> None:
    rows = []
    for d in summaries:
        rows.append([d["map"], d["kind"], d["side"], f"{d['exact']}/{d['queries']}",
                     C.fmt(d["ratio_median"], ".2f"), C.fmt(d["ratio_p95"], ".2f"), C.fmt(d["ratio_max"], ".1f"),
                     C.fmt_ms(d["astar_median_s"]), C.fmt_ms(d["hmnhs_median_s"]), C.fmt_ms(d["hmnhs_max_s"], 0),
                     C.fmt_ms(d["prepare_s"]), C.fmt(d["prepare_per_astar"], ".1f"),
                     C.fmt_ms(d["first_free_median_s"]) if d["first_free_median_s"] is not None else "n/a",
                     C.fmt(d["length_median"], ".4f"), C.fmt(d["length_worst"], ".4f"),
                     ", ".join(f"{k} {v}" for k, v in d["statuses"].items() if k != "exact") or "-"])
    C.print_table(f"HMNHS vs our grid A* (ratio = HMNHS / A* {'CPU' if CLOCK is time.process_time else 'wall'} "
                  "time per query)",
                  ["map", "kind", "side", "exact (verified)", "ratio med", "p95", "max", "A* med ms",
                   "HMNHS med ms", "HMNHS max ms", "prepare ms", "prepare / A* med", "first free ms", "len/opt med",
                   "worst", "not exact"], rows,
                  caption="exact = certain AND passes the exact fraction reference AND right ends; "
                          "len/opt over verified queries, vs the 8-connected optimum (A* in the same run); "
                          "prepare = HMNHS's per-map preparation (component map, search arrays), once before the "
                          "queries and not in their times ('-': --no-prepare), also as a multiple of one median "
                          "A* query")
    names = []
    for d in summaries:
        for k in d["targets"]:
            if k not in names:
                names.append(k)
    rows = [[d["map"], f"{d['median_bound']:g}"] + [_flag(d["targets"].get(k)) for k in names] for d in summaries]
    met = sum(v is True for d in summaries for v in d["targets"].values())
    total = sum(v is not None for d in summaries for v in d["targets"].values())
    C.print_table(f"issue 11 targets: {met} of {total} met", ["map", "median bound"] + names, rows,
                  caption="'-': not applicable or not measurable (first free: PlanResult does not expose it)")


def plot(summaries: list[dict], results: list[MapResult], path: Path) -> None:
    plt = C.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(14, 0.32 * len(results) + 2.5))
    names = [m.case.name for m in results]
    ratios = [[r.hmnhs_s / r.astar_s for r in m.results if r.astar_s > 0] or [np.nan] for m in results]
    ax = axes[0]
    ax.boxplot(ratios, orientation="horizontal", tick_labels=names, whis=(5, 95), showfliers=True)
    for x, c in ((0.2, "tab:green"), (0.5, "tab:orange"), (1.0, "gray"), (2.0, "tab:red")):
        ax.axvline(x, color=c, lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_xlabel("HMNHS / A* time per query (box 25-75 %, whiskers 5-95 %)")
    ax.invert_yaxis()
    ax = axes[1]
    lens = [[r.length / r.optimum for r in m.results if r.verified and r.optimum] or [np.nan] for m in results]
    ax.boxplot(lens, orientation="horizontal", tick_labels=[f"{d['exact']}/{d['queries']} exact" for d in summaries],
               whis=(0, 100))
    ax.axvline(1.0, color="gray", lw=0.8, ls="--")
    ax.axvline(LEN_WORST, color="tab:red", lw=0.8, ls="--")
    ax.set_xlabel("HMNHS length / 8-connected optimum (verified queries)")
    ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few-minute run (see the module docstring)")
    ap.add_argument("--set", choices=sorted(M.SETS) + [M.FRESH], default="tune",
                    help="generated set (default tune; fresh: drawn from --seed, for a final check)")
    ap.add_argument("--seed", type=int, default=0, help="with --set fresh: the seed its maps are drawn from")
    ap.add_argument("--queries", type=int, default=None, help="queries per generated map (default 24; quick 8)")
    ap.add_argument("--per-map", type=int, default=None,
                    help="evenly spaced sample of N queries per Moving AI scenario (default all; quick 10)")
    ap.add_argument("--movingai", type=Path, default=C.MOVINGAI, help=f"Moving AI folder (default {C.MOVINGAI})")
    ap.add_argument("--groups", default="movingai,generated,world", help="comma list of groups to run")
    ap.add_argument("--params", default=None, help="HMNHS settings k=v,k=v ('literal,...' for paper_literal)")
    ap.add_argument("--time-limit", type=float, default=10.0, help="HMNHS seconds per query (default 10)")
    ap.add_argument("--repeats", type=int, default=1, help="repeats per query, median taken (default 1)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time by wall clock (default) or by this process's CPU time (a loaded machine)")
    ap.add_argument("--no-prepare", action="store_true",
                    help="no per-map preparation: the map's first long query builds its component map in its time")
    ap.add_argument("-o", "--output", type=Path, default=None, help="PNG (default out/issue11.png)")
    args = ap.parse_args(argv)
    from rich.progress import Progress

    from mnhs_ompl.planning import warm_up

    params = parse_params(args.params)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    groups = {g.strip() for g in args.groups.split(",")}
    n_gen = args.queries or (8 if args.quick else 24)
    per_map = args.per_map if args.per_map is not None else (10 if args.quick else None)
    print(C.load_note())
    t_warm = time.perf_counter()
    warm_up()
    C.warm_up()
    print(f"kernels loaded/compiled in {time.perf_counter() - t_warm:.1f} s, before any timing")
    cases: list[Case] = []
    if "movingai" in groups:
        mai = movingai_cases(args.movingai, per_map)
        if not mai:
            print(C.movingai_missing_message(args.movingai))
        cases += mai
    if "generated" in groups:
        if args.set == M.FRESH and args.seed == 0:
            ap.error("--set fresh needs --seed N (a seed nobody tuned on)")
        cases += generated_cases(args.set, args.quick, n_gen, args.seed)
    if "world" in groups:
        cases += world_cases(C.WORLDS)
    results = []
    t0 = time.perf_counter()
    with Progress() as progress:
        task = progress.add_task("issue 11", total=sum(len(c.queries) for c in cases))
        for case in cases:
            progress.update(task, description=f"{case.name} ({len(case.queries)} queries)")
            results.append(run_case(case, params, args.time_limit, args.repeats, progress, task,
                                    prepare=not args.no_prepare))
    summaries = [m.summary() for m in results]
    print_tables(summaries)
    print(f"HMNHS parameters: {params.tag()}; set {M.set_folder(args.set, args.seed)}; clock {args.clock}; "
          f"benchmark time {time.perf_counter() - t0:.0f} s")
    prep = [d["prepare_s"] for d in summaries if d["prepare_s"] is not None]
    if prep:
        print(f"maps prepared before their queries (not in the query times): {len(prep)} in {sum(prep) * 1e3:.0f} ms, "
              f"the longest {max(prep) * 1e3:.1f} ms")
    out_png = C.figure_path("issue11.png", args.output)
    out_json = out_png.with_suffix(".json")
    out_json.write_text(json.dumps({"note": C.load_note(), "params": params.tag(), "clock": args.clock,
                                    "set": M.set_folder(args.set, args.seed),
                                    "quick": args.quick, "maps": summaries,
                                    "queries": {m.case.name: [dataclasses.asdict(r) for r in m.results]
                                                for m in results}}, indent=1))
    plot(summaries, results, out_png)
    C.done([out_png, out_json])
    return 0


if __name__ == "__main__":
    sys.exit(main())
