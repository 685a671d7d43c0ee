"""OMPL's planners and HMNHS at equal time budgets: success and length (issue 7, script 4).

On the five bundled worlds, RRT*, PRM, RRTConnect and BIT* (``plan_world(world, key, time_limit=B,
seed=...)``: SE2, the python-fcl checker, ``ompl_bridge.baselines`` settings) and HMNHS
(``plan_world(world, "hmnhs", time_limit=B)``: the budget becomes the search's stop callback, checked
between expansion budgets; a stopped run returns its best path unverified) get the same budgets
B = 0.1, 0.5 and 2 s, several runs each.

Success = a verified collision-free path ("exact": OMPL's exact solution that the fcl segment check
also accepts; for HMNHS a path it certified on the C-space grid); an unverified best-so-far path or an
RRT* path ending short of the goal is not a success. Lengths are medians over the successful runs:
"raw" is the path the planner returned within the budget, "simplified" is after OMPL's
PathSimplifier, which ``solve_world`` runs *after* the budget for up to 0.2 B (0.1-1 s) more; HMNHS's
own shortening is inside its budget. Ratios are to the exact shortest length when
``benchmarks/length_vs_exact.py`` has cached it in ``out/exact_cache.json`` (run that first), else
to the shortest verified path any planner found here.

Per-map set-up (C-space grid for HMNHS, fcl collision manager for OMPL) is outside every budget.
OMPL's seed is set once per process (``ompl_bridge.solve``); runs are successive draws of that stream,
and under a time limit they are not bit-reproducible. The order of the planners rotates from run to
run so that load noise hits all of them alike.

Run: ``python benchmarks/ompl_budgets.py [--quick]`` (quick: 2 runs per planner, world and budget;
default 5: about 3 minutes). Writes ``out/ompl_budgets.png``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C

PLANNERS = {"hmnhs": "HMNHS", "rrtstar": "RRT*", "prm": "PRM", "rrtconnect": "RRTConnect", "bitstar": "BIT*"}
BUDGETS = (0.1, 0.5, 2.0)


def exact_lengths() -> dict[str, float]:
    """World name -> exact length from the cache of length_vs_exact.py (the finest Q cached)."""
    path = C.OUT / "exact_cache.json"
    if not path.is_file():
        return {}
    best: dict[str, tuple[int, float]] = {}
    for key, v in json.loads(path.read_text()).items():
        name, _, q = key.split("|")
        qn = int(q[1:].split("/")[0])
        if name not in best or qn > best[name][0]:
            best[name] = (qn, 0.5 * (v["lower"] + v["upper"]))
    return {k: v[1] for k, v in best.items()}


def run_all(worlds: list[str], budgets: list[float], runs: int, progress, task) -> dict:
    from mnhs_ompl.planning import plan_world
    from mnhs_ompl.worlds import load_world

    res: dict = defaultdict(list)  # (world, planner, budget) -> [(status, length, raw, wall)]
    for name in worlds:
        world = load_world(name)
        world.cspace  # noqa: B018 -- per-map work, outside the budgets
        for b in budgets:
            for k in range(runs):
                for key in C.rotations(list(PLANNERS), k):
                    t, out = C.timed(plan_world, world, key, time_limit=b, seed=2000 + k)
                    res[(name, key, b)].append((out.status, out.length, out.raw_length, t))
                    progress.advance(task)
    return res


def summarise(res: dict, worlds: list[str], budgets: list[float]):
    exact = exact_lengths()
    refs = {}
    for name in worlds:
        if name in exact:
            refs[name] = (exact[name], "exact")
        else:
            lens = [r[1] for (w, _, _), rs in res.items() if w == name for r in rs if r[0] == "exact"]
            refs[name] = (min(lens) if lens else float("nan"), "best found")
    table = {}
    for (name, key, b), rs in res.items():
        ok = [r for r in rs if r[0] == "exact"]
        ref = refs[name][0]
        table[(name, key, b)] = {
            "success": len(ok), "runs": len(rs),
            "ratio": float(np.median([r[1] for r in ok])) / ref if ok else float("nan"),
            "raw_ratio": float(np.median([r[2] for r in ok if r[2] is not None] or [np.nan])) / ref if ok else float("nan"),
            "length": float(np.median([r[1] for r in ok])) if ok else float("nan"),
            "wall": float(np.median([r[3] for r in rs])),
            "approx": sum(r[0] == "approximate" for r in rs),
        }
    return table, refs


def print_tables(table: dict, refs: dict, worlds: list[str], budgets: list[float]) -> None:
    cols = ["world", "budget s", *PLANNERS.values()]
    body = []
    for name in worlds:
        for b in budgets:
            row = [name, f"{b:g}"]
            for key in PLANNERS:
                t = table[(name, key, b)]
                s = f"{t['success']}/{t['runs']}"
                if np.isfinite(t["ratio"]):
                    s += f" {t['ratio']:.4f}"
                    if key != "hmnhs" and np.isfinite(t["raw_ratio"]):
                        s += f" (raw {t['raw_ratio']:.3f})"
                if t["approx"]:
                    s += f" [{t['approx']} approx]"
                row.append(s)
            body.append(row)
    refnote = "; ".join(f"{n}: {v:.3f} m ({how})" for n, (v, how) in refs.items())
    C.print_table("equal time budgets: verified successes/runs, median length / reference", cols, body, caption=(
        "[k approx]: k runs ended with an unverified path (stopped HMNHS, RRT* short of the goal). Length: simplified length (OMPL's PathSimplifier after the budget, up to 0.2 x budget more); raw: "
        f"within the budget. HMNHS: its own shortening, inside the budget. References: {refnote}"))
    walls = [[name, f"{b:g}", *(C.fmt_ms(table[(name, k, b)]["wall"], 0) for k in PLANNERS)]
             for name in worlds for b in budgets]
    C.print_table("median wall time of the whole plan_world call [ms] (includes set-up and simplification)",
                  ["world", "budget s", *PLANNERS.values()], walls)
    if 0.5 in budgets:
        rows = []
        others = ("rrtstar", "prm", "rrtconnect")
        for name in worlds:
            h = table[(name, "hmnhs", 0.5)]
            rate = h["success"] / h["runs"]
            o_rates = {k: table[(name, k, 0.5)]["success"] / table[(name, k, 0.5)]["runs"] for k in others}
            theirs = [table[(name, k, 0.5)]["ratio"] for k in others]
            theirs = [x for x in theirs if np.isfinite(x)]
            if not np.isfinite(h["ratio"]):
                shorter = "no path"
            elif all(h["ratio"] < x * (1 - 1e-4) for x in theirs):
                shorter = "yes"
            elif all(h["ratio"] <= x * (1 + 1e-4) for x in theirs):
                shorter = "tie (within 1e-4)"
            else:
                shorter = "no"
            rows.append([name, f"{h['success']}/{h['runs']}",
                         ", ".join(f"{PLANNERS[k]} {table[(name, k, 0.5)]['success']}/{table[(name, k, 0.5)]['runs']}"
                                   for k in others),
                         "yes" if all(rate >= r for r in o_rates.values()) else "no",
                         "yes" if all(rate > r for r in o_rates.values()) else "no",
                         shorter])
        C.print_table("issue 7 target at 0.5 s against RRT*, PRM, RRTConnect",
                      ["world", "HMNHS success", "others' success", "success >= each", "success > each",
                       "HMNHS shorter than each"], rows,
                      caption="the target asks for a higher success rate on the maze and shorter paths everywhere")


def plot(table: dict, worlds: list[str], budgets: list[float], path: Path) -> None:
    plt = C.pyplot()
    fig, axes = plt.subplots(2, len(worlds), figsize=(3.3 * len(worlds), 6.4), squeeze=False, sharex=True)
    colors = dict(zip(PLANNERS, ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown"]))
    for j, name in enumerate(worlds):
        for i, (key, lab) in enumerate(PLANNERS.items()):
            # success rates are offset by planner (up to +-0.03) so that equal rates stay visible
            sr = [table[(name, key, b)]["success"] / table[(name, key, b)]["runs"] + 0.015 * (i - 2) for b in budgets]
            lr = [table[(name, key, b)]["ratio"] for b in budgets]
            axes[0, j].plot(budgets, sr, "-o", color=colors[key], label=lab, ms=4)
            axes[1, j].plot(budgets, lr, "-o", color=colors[key], label=lab, ms=4)
        axes[0, j].set_title(name, fontsize=10)
        axes[0, j].set_ylim(-0.07, 1.07)
        axes[1, j].set_xscale("log")
        axes[1, j].set_xlabel("time budget [s]")
        axes[1, j].axhline(1.0, color="k", lw=0.6)
    axes[0, 0].set_ylabel("success rate (verified path; offset by planner)")
    axes[1, 0].set_ylabel("median length / reference")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 runs per planner, world and budget")
    ap.add_argument("--runs", type=int, default=None, help="runs per planner, world and budget (default 5)")
    ap.add_argument("--budgets", type=float, nargs="*", default=list(BUDGETS))
    ap.add_argument("--worlds", nargs="*", default=C.WORLDS)
    ap.add_argument("-o", "--output", type=Path, default=None)
    args = ap.parse_args(argv)
    from rich.progress import Progress

    from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level

    set_ompl_log_level("error")
    runs = args.runs or (2 if args.quick else 5)
    print(C.load_note())
    C.warm_up()
    t0 = time.perf_counter()
    with Progress() as progress:
        task = progress.add_task("budgets", total=len(args.worlds) * len(args.budgets) * runs * len(PLANNERS))
        res = run_all(args.worlds, args.budgets, runs, progress, task)
    table, refs = summarise(res, args.worlds, args.budgets)
    print_tables(table, refs, args.worlds, args.budgets)
    print(f"runs per cell {runs}; total time {time.perf_counter() - t0:.0f} s")
    out = C.figure_path("ompl_budgets.png", args.output)
    plot(table, args.worlds, args.budgets, out)
    C.done([out])
    return 0


if __name__ == "__main__":
    sys.exit(main())
