"""Scaling: time and peak memory of HMNHS and grid A* against the side length (issue 7, script 3).

The scatter and maze families are generated at 250, 500, 1000, 2000 and 4000 cells per side
(``make_world("scatter", cells=N)``, ``make_world("maze", cells=N)``; 0.05 m per cell, the same robot).
What the generators keep constant (``mnhs_ompl/worlds/generate.py``; the first table checks it):

- scatter: the obstacle count is 600 (N / 1000)^2, i.e. the density per area is fixed, with the same
  size distribution; start and goal stay 1 m from opposite corners, so the path grows like N. Its
  spacing rule (centres at least r1 + r2 + 0.9 m apart; a box's corners reach 1.2 r, so outlines keep
  >= 0.76 m) is only checked against the last 400 obstacles placed, so from about 1000 cells on later
  obstacles crowd or overlap earlier ones: the table counts pairs closer than 0.6 m (the robot's
  planning diameter: a gap it cannot pass) and overlapping pairs.
- maze: always 10 x 10 rooms; the room (so the corridor) grows with N: corridors are N / 10 cells
  minus the 0.4 m wall. It keeps the topology, not the corridor width; the path grows like N.
  ``--families maze-fixed`` adds a maze with N / 100 rooms a side (5 m rooms at every size, so a
  fixed corridor width and a path growing like N^2 / 100).

Times: this process's CPU time (``--clock cpu``, the default: the machine is often shared) or wall
time (``--clock wall``), median over repeats, in one warm process, HMNHS and A* alternating. Each HMNHS
repeat plans on a fresh copy of the grid (``CSpaceGrid(blocked)``: nothing of an earlier repeat, such
as the in-component distances of ``corridor_heuristic="fields"``, is reused), first
``hierarchy.prepare`` (the per-map work the issue lets us time apart: component map, route arrays),
then the query. HMNHS "query" is the whole call on the prepared map (every generation, shortening,
exact check), "first" its ``time_to_first_s``, "prepare" the preparation (the local A*'s per-cell
arrays are kept per grid size, so their first touch falls on the untimed warm-up), "prepare + query"
their sum: the first query on a new map. The C-space grid (rasterisation) and its summed-area table
are per-map work of every planner, reported separately.

Memory, for a fair peak, is measured in a fresh subprocess per size and planner, which loads the
saved C-space grid, warms the kernels up on a small world, and then plans once:
- peak RSS increase: the kernel's resident-set high-water mark is reset just before the query
  (``/proc/self/clear_refs`` = 5, Linux) and ``VmHWM - VmRSS`` read after it; also the plain
  ``resource.getrusage`` maxrss delta, which is 0 whenever the query's peak is below the peak of the
  set-up (the reason for the reset);
- tracemalloc peak: Python and numpy allocations during the query (numba's own allocations inside
  kernels are invisible to it).
Growth exponents are least-squares slopes of log(value) on log(N); "path length" is the growth of
A*'s 8-connected optimum, the issue's allowance where a family's paths grow faster than the side
(issue 11: HMNHS time exponent <= max(1.2, path length's), checked for query and prepare + query).

Run: ``python benchmarks/scaling.py [--quick] [--clock cpu|wall]`` (quick: 250-2000 cells, 2 repeats;
full: 250-4000, 3 repeats, a few minutes). Writes ``out/scaling.png``.
"""
from __future__ import annotations

import argparse
import gc
import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C

SIZES = (250, 500, 1000, 2000, 4000)
FAMILIES = ("scatter", "maze")
#: the clock of the planners' times (``--clock``): this process's CPU time or wall time
CLOCK = time.process_time
#: issue 11: HMNHS's time exponent at most this, or the path length's where that is larger
TARGET_K = 1.2


def timed(fn, *args, **kw):
    """(seconds by ``CLOCK``, result) of one call."""
    t0 = CLOCK()
    out = fn(*args, **kw)
    return CLOCK() - t0, out


def make_family(family: str, n: int):
    from mnhs_ompl.worlds.generate import make_world

    if family == "maze-fixed":
        w = make_world("maze", cells=n, rooms=max(2, n // 100))
        w.name = "maze-fixed"
        return w
    return make_world(family, cells=n)


@dataclass
class Point:
    family: str
    n: int
    gen_s: float
    cspace_s: float
    sat_s: float
    obstacles: int
    blocked_frac: float
    close_pairs: int | None  # scatter only: maze walls overlap at their joints by design
    overlaps: int | None
    corridor_cells: float | None
    first: list[float] = field(default_factory=list)
    final: list[float] = field(default_factory=list)
    prepare: list[float] = field(default_factory=list)
    astar: list[float] = field(default_factory=list)
    gens: int = 0
    h_len: float = 0.0
    a_len: float = 0.0
    expanded_astar: int = 0
    mem: dict[str, dict] = field(default_factory=dict)
    problem: str = ""  # why this size could not be planned (then it is left out of the fits)


def _close_pairs(world, gap: float) -> int:
    """Obstacle pairs whose outlines are closer than ``gap`` (0: overlapping or touching)."""
    import shapely

    geoms = [o.geometry for o in world.obstacles]
    if len(geoms) < 2:
        return 0
    tree = shapely.STRtree(geoms)
    if gap <= 0:
        a, b = tree.query(geoms, predicate="intersects")
    else:
        a, b = tree.query(geoms, predicate="dwithin", distance=gap - 1e-9)
    return int(np.sum(a < b))


def _corridor_cells(world, family: str) -> float | None:
    if not family.startswith("maze"):
        return None
    # rooms from the description "A R x R perfect maze ..."
    rooms = int(world.description.split()[1])
    room = world.width / rooms
    return (room - 0.4 - 2 * world.robot.inflation) / world.resolution


# ---------------------------------------------------------------------------------------------------
# memory: one fresh subprocess per (size, planner)


def _proc_status() -> dict[str, int]:
    out = {}
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                k, v = line.split(":")
                out[k] = int(v.split()[0]) * 1024
    return out


def child(npz: str, planner: str, mode: str) -> int:
    """Subprocess body: plan once on the saved grid and print the memory figures as JSON.

    ``mode`` "rss": resident-set peak (with the high-water-mark reset) and the getrusage delta;
    "trace": tracemalloc peak. Separate processes, so that neither measurement disturbs the other and
    A*'s per-grid-size workspace is allocated inside the measured query in both."""
    import resource
    import tracemalloc

    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy import hmnhs
    from mnhs_ompl.search import grid_astar

    C.warm_up()
    d = np.load(npz)
    grid = CSpaceGrid(d["blocked"])
    su, gu = tuple(d["start_uv"]), tuple(d["goal_uv"])
    sc, gc_ = tuple(int(v) for v in d["start_cell"]), tuple(int(v) for v in d["goal_cell"])

    def run():
        if planner == "hmnhs":
            return hmnhs(grid, su, gu)
        return grid_astar(grid.blocked, sc, gc_)

    gc.collect()
    if mode == "trace":
        tracemalloc.start()
        run()
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        print(json.dumps({"tracemalloc_peak": peak}))
        return 0
    ru0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    reset = True
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        reset = False
    before = _proc_status()
    run()
    after = _proc_status()
    ru1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"rss_peak_delta": (after["VmHWM"] - before["VmRSS"]) if reset else None,
                      "ru_maxrss_delta": ru1 - ru0, "rss_before": before["VmRSS"], "hwm_reset": reset}))
    return 0


def memory(point: Point, grid, q: dict, tmp: Path) -> None:
    npz = tmp / f"{point.family}-{point.n}.npz"
    np.savez(npz, blocked=grid.blocked, **{k: np.asarray(v) for k, v in q.items()})
    for planner in ("hmnhs", "astar"):
        point.mem[planner] = {}
        for mode in ("rss", "trace"):
            r = subprocess.run([sys.executable, __file__, "--child", str(npz), planner, mode], capture_output=True,
                               text=True, timeout=3600, check=False)
            if r.returncode != 0:
                point.mem[planner]["error"] = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "failed"
                continue
            point.mem[planner].update(json.loads(r.stdout.strip().splitlines()[-1]))
    npz.unlink()


# ---------------------------------------------------------------------------------------------------
# timing


def measure(family: str, n: int, repeats: int, tmp: Path, with_memory: bool) -> Point:
    from mnhs_ompl.cspace import CSpaceGrid, summed_area_table
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.hierarchy import hmnhs, prepare
    from mnhs_ompl.search import grid_astar

    t_gen, world = C.timed(make_family, family, n)
    t_cs, grid = C.timed(C.build_cspace, world)
    t_sat = min(C.timed(summed_area_table, grid.blocked)[0] for _ in range(2))
    p = Point(family, n, t_gen, t_cs, t_sat, len(world.obstacles), float(grid.blocked.mean()),
              *((_close_pairs(world, 0.6), _close_pairs(world, 0.0)) if family == "scatter" else (None, None)),
              _corridor_cells(world, family))
    q = {"start_uv": grid.to_units(*world.start.xy), "goal_uv": grid.to_units(*world.goal.xy),
         "start_cell": grid.cell_of(*world.start.xy), "goal_cell": grid.cell_of(*world.goal.xy)}
    # untimed warm-up on this grid size (A* workspace allocation, first touch of HMNHS's arrays)
    try:
        hmnhs(grid, q["start_uv"], q["goal_uv"])
        grid_astar(grid.blocked, q["start_cell"], q["goal_cell"])
    except MnhsError as e:
        p.problem = f"{type(e).__name__}: {e}"
        return p
    for k in range(repeats):
        for planner in C.rotations(["hmnhs", "astar"], k):
            if planner == "hmnhs":
                fresh = CSpaceGrid(grid.blocked)  # a new map: its preparation and fields are this repeat's
                tp, _ = timed(prepare, fresh)
                t, r = timed(hmnhs, fresh, q["start_uv"], q["goal_uv"])
                p.prepare.append(tp)
                p.final.append(t)
                p.first.append(r.time_to_first_s)
                p.gens, p.h_len = len(r.generations), r.length
                del fresh
            else:
                t, r = timed(grid_astar, grid.blocked, q["start_cell"], q["goal_cell"])
                p.astar.append(t)
                p.a_len, p.expanded_astar = r.length, r.expanded
    if with_memory:
        memory(p, grid, q, tmp)
    return p


def slope(ns, ys) -> float:
    ns, ys = np.asarray(ns, float), np.asarray(ys, float)
    ok = np.isfinite(ys) & (ys > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(ns[ok]), np.log(ys[ok]), 1)[0])


def _mb(v) -> str:
    return "-" if v is None else f"{v / 2**20:.1f}"


def print_tables(points: list[Point]) -> None:
    C.print_table(
        "generated families: what stays constant",
        ["family", "N", "world m", "obstacles", "per 100 m^2", "C-space blocked %", "pairs < 0.6 m apart", "overlapping pairs",
         "corridor cells (C-space)", "A* length / N", "generate s"],
        [[p.family, p.n, f"{p.n * 0.05:g}", p.obstacles, f"{100 * p.obstacles / (p.n * 0.05) ** 2:.2f}",
          f"{100 * p.blocked_frac:.1f}", C.fmt(p.close_pairs, "d"), C.fmt(p.overlaps, "d"), C.fmt(p.corridor_cells, ".0f"), f"{p.a_len / p.n:.3f}" if not p.problem else "start/goal blocked",
          f"{p.gen_s:.2f}"] for p in points])
    for p in points:
        if p.problem:
            print(f"{p.family} {p.n}: not plannable, left out below: {p.problem}")
    points = [p for p in points if not p.problem]
    rows = []
    for p in points:
        mh, ma = p.mem.get("hmnhs", {}), p.mem.get("astar", {})
        rows.append([p.family, p.n, C.fmt_ms(p.cspace_s, 0), C.fmt_ms(p.sat_s), C.fmt_ms(C.median(p.first)),
                     C.fmt_ms(C.median(p.final)), C.fmt_ms(C.median(p.prepare)), C.fmt_ms(_cold(p)),
                     C.fmt_ms(C.median(p.astar)), C.fmt(C.median(p.final) / C.median(p.astar)),
                     C.fmt(_cold(p) / C.median(p.astar)), p.gens, p.expanded_astar,
                     _mb(mh.get("rss_peak_delta")), _mb(ma.get("rss_peak_delta")), _mb(mh.get("ru_maxrss_delta")),
                     _mb(ma.get("ru_maxrss_delta")), _mb(mh.get("tracemalloc_peak")), _mb(ma.get("tracemalloc_peak"))])
    C.print_table(
        f"time (median ms, {_clock_name()}) and peak memory (MB) against side length N",
        ["family", "N", "C-space ms", "SAT ms", "HMNHS first (wall)", "HMNHS query", "HMNHS prepare",
         "prepare + query", "A*", "query / A*", "(prepare + query) / A*", "gens", "A* expanded", "HMNHS peak RSS",
         "A* peak RSS", "HMNHS maxrss delta", "A* maxrss delta", "HMNHS tracemalloc", "A* tracemalloc"], rows, left=1,
        caption="query: on the prepared map (hierarchy.prepare: component map, route arrays); first: its "
                "time_to_first_s; peak RSS: VmHWM after a reset, minus VmRSS before the query, fresh subprocess "
                "(no preparation: the query builds the map); maxrss delta: getrusage without the reset; "
                "tracemalloc: Python/numpy allocations only")
    rows = []
    for fam in dict.fromkeys(p.family for p in points):
        ps = [p for p in points if p.family == fam]
        ns = [p.n for p in ps]

        def mem(planner, key, ps=ps):
            return [p.mem.get(planner, {}).get(key) or np.nan for p in ps]

        k_final = slope(ns, [C.median(p.final) for p in ps])
        k_cold = slope(ns, [_cold(p) for p in ps])
        k_path = slope(ns, [p.a_len for p in ps])
        bound = max(TARGET_K, k_path)  # issue 11: <= 1.2, or no more than the growth of the path's own length
        rows.append([fam, f"{min(ns)}-{max(ns)}", C.fmt(k_final, ".2f"), C.fmt(k_cold, ".2f"), C.fmt(k_path, ".2f"),
                     f"{_met(k_final, bound)} / {_met(k_cold, bound)} (<= {bound:.2f})",
                     C.fmt(slope(ns, [C.median(p.prepare) for p in ps]), ".2f"),
                     C.fmt(slope(ns, [C.median(p.first) for p in ps]), ".2f"),
                     C.fmt(slope(ns, [C.median(p.astar) for p in ps]), ".2f"),
                     C.fmt(slope(ns, [p.cspace_s for p in ps]), ".2f"), C.fmt(slope(ns, [p.sat_s for p in ps]), ".2f"),
                     C.fmt(slope(ns, mem("hmnhs", "rss_peak_delta")), ".2f"),
                     C.fmt(slope(ns, mem("astar", "rss_peak_delta")), ".2f"),
                     C.fmt(slope(ns, mem("hmnhs", "tracemalloc_peak")), ".2f"),
                     C.fmt(slope(ns, mem("astar", "tracemalloc_peak")), ".2f")])
    C.print_table("fitted growth exponents: value ~ N^k (log-log least squares over the sizes)",
                  ["family", "N", "HMNHS query", "HMNHS prepare + query", "path length",
                   "issue 11 target (query / prepare + query)", "HMNHS prepare", "HMNHS first", "A*", "C-space",
                   "SAT", "HMNHS peak RSS", "A* peak RSS", "HMNHS tracemalloc", "A* tracemalloc"], rows,
                  caption="k = 1: linear in the side (the path), k = 2: linear in the area (the map); path length: "
                          f"A*'s 8-connected optimum; issue 11 target: HMNHS time <= max({TARGET_K}, path length's k)")


def _cold(p: Point) -> float:
    """The first query on a new map: its preparation plus the query (medians)."""
    return C.median(p.prepare) + C.median(p.final)


def _met(k: float, bound: float) -> str:
    return "-" if not np.isfinite(k) else ("met" if k <= bound else "NOT met")


def _clock_name() -> str:
    return "CPU" if CLOCK is time.process_time else "wall"


def plot(points: list[Point], path: Path) -> None:
    plt = C.pyplot()
    points = [p for p in points if not p.problem]
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.2))
    styles = {"scatter": "-", "maze": "--", "maze-fixed": ":"}
    for fam in dict.fromkeys(p.family for p in points):
        ps = [p for p in points if p.family == fam]
        ns = np.array([p.n for p in ps])
        ls = styles.get(fam, "-")
        for label, ys, color in (("HMNHS query", [C.median(p.final) for p in ps], "tab:blue"),
                                 ("HMNHS prepare + query", [_cold(p) for p in ps], "tab:purple"),
                                 ("HMNHS first (wall)", [C.median(p.first) for p in ps], "tab:cyan"),
                                 ("A*", [C.median(p.astar) for p in ps], "tab:orange"),
                                 ("C-space build", [p.cspace_s for p in ps], "tab:gray")):
            axes[0].plot(ns, np.array(ys) * 1e3, ls, marker="o", color=color,
                         label=f"{fam}: {label} (k={slope(ns, ys):.2f})")
        for label, planner, key, color in (("HMNHS peak RSS", "hmnhs", "rss_peak_delta", "tab:blue"),
                                           ("A* peak RSS", "astar", "rss_peak_delta", "tab:orange"),
                                           ("HMNHS tracemalloc", "hmnhs", "tracemalloc_peak", "tab:purple"),
                                           ("A* tracemalloc", "astar", "tracemalloc_peak", "tab:red")):
            ys = np.array([p.mem.get(planner, {}).get(key) or np.nan for p in ps], float)
            if np.isfinite(ys).any():
                axes[1].plot(ns, ys / 2**20, ls, marker="o", color=color, label=f"{fam}: {label} (k={slope(ns, ys):.2f})")
    for ax, ylabel in ((axes[0], f"time [ms], median ({_clock_name()})"), (axes[1], "peak memory of one query [MB]")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("cells per side N")
        ax.set_ylabel(ylabel)
        if ax.get_legend_handles_labels()[0]:  # the memory panel is empty with --no-memory
            ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title("time against size (solid: scatter, dashed: maze)", fontsize=10)
    axes[1].set_title("memory against size (fresh subprocess per point)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sizes 250-2000, 2 repeats")
    ap.add_argument("--sizes", type=int, nargs="*", default=None)
    ap.add_argument("--families", nargs="*", default=list(FAMILIES), choices=["scatter", "maze", "maze-fixed"])
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--no-memory", action="store_true", help="skip the memory subprocesses")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="time the planners by this process's CPU time (default: a shared machine) or wall time")
    ap.add_argument("-o", "--output", type=Path, default=None)
    ap.add_argument("--child", nargs=3, metavar=("NPZ", "PLANNER", "MODE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(*args.child)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    from rich.progress import Progress

    sizes = args.sizes or (SIZES[:4] if args.quick else SIZES)
    repeats = args.repeats or (2 if args.quick else 3)
    print(C.load_note())
    C.warm_up()
    points = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mnhs-scaling-") as tmp, Progress() as progress:
        task = progress.add_task("scaling", total=len(sizes) * len(args.families))
        for fam in args.families:
            for n in sizes:
                progress.update(task, description=f"{fam} {n} x {n}")
                points.append(measure(fam, n, repeats, Path(tmp), not args.no_memory))
                progress.advance(task)
    print_tables(points)
    print(f"clock {args.clock}; repeats {repeats}; total time {time.perf_counter() - t0:.0f} s; /proc/self/clear_refs reset "
          f"{'used' if any(p.mem.get('astar', {}).get('hwm_reset') for p in points) else 'unavailable'}")
    out = C.figure_path("scaling.png", args.output)
    plot(points, out)
    C.done([out])
    return 0


if __name__ == "__main__":
    sys.exit(main())
