"""Path length against the exact shortest path of the disc robot (issue 7, script 2).

Reference lengths:
- bundled worlds: the exact shortest path in the robot's free region -- the workspace shrunk by the
  inflation radius r minus the union of the obstacles buffered by r; for the maze, whose walls touch
  the border, the connected component of the start -- computed as a visibility graph with
  extremitypathfinder (``benchmarks/_exact.py``). Arcs must become polygons; the script brackets
  the true length between an inscribed (``L_in <= L*``) and a circumscribed (``L_out >= L*``)
  polygonisation with Q segments per quarter circle on every obstacle the path touches (Q = 16: a
  segment spans 5.6 degrees; quick mode Q = 8) and reports the midpoint with the bracket's relative
  width. Results are cached in ``out/exact_cache.json`` (keyed by the world's content and Q).
- Moving AI maps: the scenario's published optimum, which is the *8-connected grid* optimum (no corner
  cutting). Our any-angle paths may be shorter than it (ratio < 1), so a ratio there measures against
  the grid optimum, not against the true shortest path.

Planners: HMNHS (``plan_world(world, "hmnhs")``): the shortened path (``PlanResult.length``) and the raw
path through portal midpoints (``raw_length``); A*: its 8-connected cell path and that path after the
same line-of-sight shortcutting; RRT* and PRM: ``plan_world(world, "rrtstar", time_limit=2, seed=...)``
after OMPL's PathSimplifier (``solve_world``'s default, up to 0.4 s more), over several runs. OMPL's
seed can only be set once per process (``ompl_bridge.solve``), so the runs are successive draws of one
seeded stream and, under a time limit, not bit-reproducible. Only verified ("exact") paths count as
successes; their lengths are reported as median [min-max] of the ratio.

The grid planners work on the conservative C-space grid (a cell is blocked if any point of it is closer
than r to an obstacle), which is narrower than the exact free region by up to one cell; part of every
grid planner's excess over 1 is that discretisation, not the search.

Run: ``python benchmarks/length_vs_exact.py [--quick]`` (full: Q = 16, 5 OMPL runs per world, 50
Moving AI queries per map for the grid planners and 5 for RRT*/PRM; the first full run spends about
10 minutes on the exact scatter length, cached afterwards). Writes ``out/length_vs_exact.png``.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C
import _exact as X

SERIES = ("HMNHS", "HMNHS raw", "A* cells", "A* shortcut", "RRT*", "PRM")


@dataclass
class Measured:
    case: str
    reference: float
    ref_note: str
    ratios: dict[str, list[float]] = field(default_factory=lambda: {s: [] for s in SERIES})
    tries: dict[str, int] = field(default_factory=lambda: {s: 0 for s in SERIES})


# ---------------------------------------------------------------------------------------------------
# exact reference, cached


def _world_key(world, q_near: int, q_far: int) -> str:
    from mnhs_ompl.worlds import world_to_yaml

    digest = hashlib.sha1(world_to_yaml(world).encode()).hexdigest()[:16]
    return f"{world.name}|{digest}|q{q_near}/{q_far}"


def exact_reference(world, seeds, q_near: int, q_far: int, cache_path: Path) -> dict:
    cache = json.loads(cache_path.read_text()) if cache_path.is_file() else {}
    key = _world_key(world, q_near, q_far)
    if key not in cache:
        r = X.exact_shortest(world, seeds, q_near=q_near, q_far=q_far)
        cache[key] = {"lower": r.lower, "upper": r.upper, "used": r.obstacles_used, "total": r.obstacles_total,
                      "vertices": r.vertices, "seconds": r.seconds, "notes": r.notes,
                      "path": np.round(r.path, 9).tolist()}
        cache_path.parent.mkdir(parents=True, exist_ok=True)
        cache_path.write_text(json.dumps(cache, indent=1))
    return cache[key]


# ---------------------------------------------------------------------------------------------------
# planners


def _xy(outcome) -> np.ndarray:
    return np.array([(x, y) for x, y, _ in outcome.waypoints])


def measure_world(name: str, runs: int, time_limit: float, q_near: int, q_far: int, cache: Path,
                  progress, task) -> tuple[Measured, dict]:
    from mnhs_ompl.planning import plan_world
    from mnhs_ompl.worlds import load_world

    world = load_world(name)
    h = plan_world(world, "hmnhs", time_limit=None)
    a = plan_world(world, "astar", time_limit=None)
    ref = exact_reference(world, [_xy(h), _xy(a)], q_near, q_far, cache)
    lstar = 0.5 * (ref["lower"] + ref["upper"])
    m = Measured(name, lstar, f"exact, bracket {(ref['upper'] - ref['lower']) / ref['lower']:.1e}")
    for label, out, attr in (("HMNHS", h, "length"), ("HMNHS raw", h, "raw_length"),
                             ("A* cells", a, "raw_length"), ("A* shortcut", a, "length")):
        m.tries[label] += 1
        if out.status == "exact":
            m.ratios[label].append(getattr(out, attr) / lstar)
    progress.advance(task)
    for k in range(runs):
        for label, key in C.rotations([("RRT*", "rrtstar"), ("PRM", "prm")], k):
            out = plan_world(world, key, time_limit=time_limit, seed=1000 + k)
            m.tries[label] += 1
            if out.status == "exact":
                m.ratios[label].append(out.length / lstar)
            progress.advance(task)
    return m, ref


def measure_movingai(mc, per_map_ompl: int, time_limit: float, progress, task) -> Measured:
    from mnhs_ompl.planning import plan_grid, plan_world
    from mnhs_ompl.worlds.model import Pose
    from mnhs_ompl.worlds.movingai import load_movingai_world

    world = load_movingai_world(mc.map_path, query=0)
    grid = world.cspace
    m = Measured(mc.name, float("nan"), "scenario optimum (8-connected grid)")
    ompl_every = max(1, len(mc.queries) // max(per_map_ompl, 1)) if per_map_ompl else 0
    for i, q in enumerate(mc.queries):
        if q.optimal <= 0:
            progress.advance(task)
            continue
        s = (q.start[0] + 0.5, q.start[1] + 0.5)
        g = (q.goal[0] + 0.5, q.goal[1] + 0.5)
        h = plan_grid(grid, s, g, "hmnhs", time_limit=None)
        a = plan_grid(grid, s, g, "astar", time_limit=None)
        for label, out, attr in (("HMNHS", h, "length"), ("HMNHS raw", h, "raw_length"),
                                 ("A* cells", a, "raw_length"), ("A* shortcut", a, "length")):
            m.tries[label] += 1
            if out.status == "exact":
                m.ratios[label].append(getattr(out, attr) / q.optimal)
        if ompl_every and i % ompl_every == 0 and m.tries["RRT*"] < per_map_ompl:
            yaw = math.atan2(g[1] - s[1], g[0] - s[0])
            wq = dataclasses.replace(world, start=Pose(*s, yaw), goal=Pose(*g, yaw))
            for label, key in (("RRT*", "rrtstar"), ("PRM", "prm")):
                out = plan_world(wq, key, time_limit=time_limit, seed=1000 + i)
                m.tries[label] += 1
                if out.status == "exact":
                    m.ratios[label].append(out.length / q.optimal)
        progress.advance(task)
    return m


def q_study(names: list[str], qs: list[int], q_far: int) -> list[list]:
    """The polygonisation error: the bracket [L_in, L_out] at several Q on the cheap worlds."""
    from mnhs_ompl.worlds import load_world

    rows = []
    for name in names:
        w = load_world(name)
        for q in qs:
            r = X.exact_shortest(w, None, q_near=q, q_far=min(q_far, q))
            rows.append([name, q, f"{90 / q:.2f}", f"{r.lower:.6f}", f"{r.upper:.6f}", f"{r.rel_gap:.1e}",
                         r.vertices, f"{r.seconds:.1f}"])
    return rows


# ---------------------------------------------------------------------------------------------------
# output


def _cell(m: Measured, s: str) -> str:
    xs = m.ratios[s]
    n = m.tries[s]
    if n == 0:
        return "-"
    if not xs:
        return f"none ({0}/{n})"
    if n == 1:
        return f"{xs[0]:.4f}"
    med = float(np.median(xs))
    return f"{med:.4f} [{min(xs):.3f}-{max(xs):.3f}] {len(xs)}/{n}"


def print_tables(worlds: list[tuple[Measured, dict]], mai: list[Measured], q_near: int, time_limit: float) -> None:
    if worlds:
        cols = ["world", "exact L* m", "bracket rel.", "obstacles used", "vertices", *SERIES]
        body = [[m.case, f"{m.reference:.4f}", f"{(ref['upper'] - ref['lower']) / ref['lower']:.1e}",
                 f"{ref['used']}/{ref['total']}", ref["vertices"], *(_cell(m, s) for s in SERIES)]
                for m, ref in worlds]
        C.print_table(
            f"length / exact shortest length, disc robot (Q = {q_near} per quarter circle on touched arcs)",
            cols, body,
            caption=(f"RRT*/PRM: {time_limit:g} s + PathSimplifier, median [min-max] over verified paths, "
                     "successes/runs; HMNHS and A* are deterministic (one run). Bracket: (L_out - L_in) / L_in "
                     "of the inscribed/circumscribed polygonisations; L* is their midpoint."))
    if mai:
        cols = ["map", "queries", *SERIES, "HMNHS < optimum"]
        body = []
        for m in mai:
            hs = np.array(m.ratios["HMNHS"])
            body.append([m.case, m.tries["HMNHS"], *(_cell(m, s) for s in SERIES),
                         f"{int(np.sum(hs < 1 - 1e-9))}/{len(hs)}"])
        C.print_table("Moving AI: length / the scenario's 8-connected optimum (any-angle paths can be < 1)",
                      cols, body, caption="median [min-max] successes/tries over the sampled queries")


def plot(worlds: list[tuple[Measured, dict]], mai: list[Measured], path: Path) -> None:
    plt = C.pyplot()
    ncol = 2 if mai else 1
    fig, axes = plt.subplots(1, ncol, figsize=(8 * ncol, 5.2), squeeze=False)
    colors = dict(zip(SERIES, ["tab:blue", "tab:cyan", "tab:orange", "tab:olive", "tab:green", "tab:red"]))
    for ax, group, title in ((axes[0, 0], [m for m, _ in worlds], "bundled worlds: length / exact"),
                             *(((axes[0, 1], mai, "Moving AI: length / 8-connected optimum"),) if mai else ())):
        x = np.arange(len(group))
        wdt = 0.8 / len(SERIES)
        for k, s in enumerate(SERIES):
            med = [np.median(m.ratios[s]) if m.ratios[s] else np.nan for m in group]
            lo = [med[i] - min(m.ratios[s]) if m.ratios[s] else 0 for i, m in enumerate(group)]
            hi = [max(m.ratios[s]) - med[i] if m.ratios[s] else 0 for i, m in enumerate(group)]
            ax.bar(x + (k - 2.5) * wdt, np.array(med) - 1.0, wdt, bottom=1.0, yerr=[lo, hi], capsize=2,
                   color=colors[s], label=s)
            for i, m in enumerate(group):
                if m.tries[s] and not m.ratios[s]:
                    ax.text(x[i] + (k - 2.5) * wdt, 1.0, "x", ha="center", va="bottom", color=colors[s])
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.03, color="k", ls="--", lw=0.8, label="1.03 (target for HMNHS)")
        ax.set_xticks(x, [m.case for m in group])
        ax.set_ylabel("length ratio (median; bars: min-max)")
        ax.set_title(title + " (x: no verified path)", fontsize=10)
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="Q = 8, 2 OMPL runs per world, 10 (grid) and 1 (OMPL) Moving AI queries per map")
    ap.add_argument("--runs", type=int, default=None, help="RRT*/PRM runs per world (default 5; quick 2)")
    ap.add_argument("--time-limit", type=float, default=2.0, help="RRT*/PRM time limit [s]")
    ap.add_argument("--q", type=int, default=None, help="segments per quarter circle on touched arcs (16; quick 8)")
    ap.add_argument("--q-far", type=int, default=2, help="... on obstacles the path does not touch")
    ap.add_argument("--per-map", type=int, default=None, help="Moving AI queries per map (50; quick 10)")
    ap.add_argument("--per-map-ompl", type=int, default=None, help="of which RRT*/PRM run on (5; quick 1)")
    ap.add_argument("--worlds", nargs="*", default=C.WORLDS)
    ap.add_argument("--no-movingai", action="store_true")
    ap.add_argument("--no-q-study", action="store_true", help="skip the table of the polygonisation error")
    ap.add_argument("-o", "--output", type=Path, default=None)
    args = ap.parse_args(argv)
    try:
        import extremitypathfinder  # noqa: F401
    except ImportError as e:
        print(f"extremitypathfinder is not usable ({e}): pip install -e '.[bench]'", file=sys.stderr)
        return 2
    from rich.progress import Progress

    from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level

    set_ompl_log_level("error")
    q_near = args.q or (8 if args.quick else 16)
    runs = args.runs if args.runs is not None else (2 if args.quick else 5)
    per_map = args.per_map if args.per_map is not None else (10 if args.quick else 50)
    per_map_ompl = args.per_map_ompl if args.per_map_ompl is not None else (1 if args.quick else 5)
    cache = C.OUT / "exact_cache.json"
    print(C.load_note())
    C.warm_up()
    t0 = time.perf_counter()
    mcs = [] if args.no_movingai else C.movingai_cases(C.MOVINGAI, per_map)
    if not args.no_movingai and not mcs:
        print(C.movingai_missing_message())
    worlds, mai = [], []
    with Progress() as progress:
        task = progress.add_task("lengths", total=len(args.worlds) * (1 + 2 * runs) + sum(len(m.queries) for m in mcs))
        for name in args.worlds:
            progress.update(task, description=f"{name} (exact length, then planners)")
            worlds.append(measure_world(name, runs, args.time_limit, q_near, args.q_far, cache, progress, task))
        for mc in mcs:
            progress.update(task, description=f"{mc.name}")
            mai.append(measure_movingai(mc, per_map_ompl, args.time_limit, progress, task))
    print_tables(worlds, mai, q_near, args.time_limit)
    for m, ref in worlds:
        if ref["notes"]:
            print(f"{m.case}: {'; '.join(ref['notes'])}")
    if not args.no_q_study:
        qs = [4, 8] if args.quick else [4, 8, 16, 32]
        C.print_table("polygonisation error of the exact length: bracket [L_in, L_out] against Q",
                      ["world", "Q", "deg/segment", "L_in m", "L_out m", "rel. width", "vertices", "s"],
                      q_study(["single", "scalability"], qs, args.q_far),
                      caption="inscribed (L_in <= L*) and circumscribed (L_out >= L*) arcs; the width "
                              "shrinks ~ 1/Q^2 (phi^2/24 + phi^2/12 of the wrapped arc length)")
    print(f"total time {time.perf_counter() - t0:.0f} s")
    out = C.figure_path("length_vs_exact.png", args.output)
    plot(worlds, mai, out)
    C.done([out])
    return 0


if __name__ == "__main__":
    sys.exit(main())
