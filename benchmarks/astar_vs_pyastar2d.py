"""Our unit-grid A* (``mnhs_ompl.search.grid_astar``, numba) against pyastar2d (C++), side by side.

Issue 3, part 1: the A* baseline must be a fair, well-optimised A*. Both run in one process on the same
grids: the Moving AI maps of ``../shared/movingai`` (every query of each .scen file) and the C-space
grids of the bundled 1000 x 1000 worlds (their start and goal). Times (CPU) are medians of repeats,
each implementation warmed up first; the two alternate within a repeat so that they share the
machine's load.

The two do not solve quite the same problem in 8-connected mode. pyastar2d (``astar.cpp``) charges
every move the weight of the cell it enters, so a diagonal step costs the same as a straight one, its
heuristic is the Chebyshev distance, and it checks no corners: a diagonal step may squeeze between two
blocked cells. We charge sqrt 2 per diagonal and forbid corner cutting (the Moving AI rule). Its
length below is recomputed from its returned cells with sqrt 2 diagonals (so it is >= ours unless it
cut a corner); "cuts" counts its corner-cutting steps. In 4-connected mode both find shortest
4-connected paths with the Manhattan heuristic: the same problem, the same optimal lengths.

To compare the implementations rather than the problems, mode "8-same" makes ours solve pyastar2d's
problem (diagonal steps of cost 1, corners may be cut, Chebyshev heuristic; lengths in steps).

Ties of f: ours are broken FIFO by convention (what MNHS with alpha = 1 reproduces) or LIFO on request;
pyastar2d's std::priority_queue breaks them in no specified order. Where f has plateaus (4-connected
open areas) FIFO floods the plateau; the "lifo" modes show what a dive-first tie-break costs instead.

Run: ``python benchmarks/astar_vs_pyastar2d.py [--repeats 3] [--limit N] [--modes 8-fifo ...]
[-o out/astar_vs_pyastar2d.png]`` (about 2 minutes for everything on 2 cores).
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mnhs_ompl.errors import NoPathError
from mnhs_ompl.search.astar import grid_astar, grid_astar_unit_diagonals

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402
from _common import MOVINGAI, ROOT, WORLDS  # noqa: E402
MODES = {
    "8-fifo": "8-conn, ours FIFO ties (the convention)",
    "8-lifo": "8-conn, ours LIFO ties",
    "4-fifo": "4-conn, ours FIFO ties",
    "4-lifo": "4-conn, ours LIFO ties",
    "8-same": "8-conn, pyastar2d's cost model (ours LIFO)",
}
SQRT2 = math.sqrt(2.0)


@dataclass
class Case:
    name: str
    blocked: np.ndarray  # bool [iy, ix]
    queries: list[tuple[tuple[int, int], tuple[int, int]]]  # ((sx, sy), (gx, gy)) cells
    optimal: float | None = None  # sum of the published optimal 8-connected lengths, if known


@dataclass
class Row:
    case: str
    mode: str
    queries: int
    ours_s: float
    theirs_s: float
    ours_len: float
    theirs_len: float
    cuts: int
    expanded: int
    optimal: float | None


# ---------------------------------------------------------------------------------------------------
# inputs


def movingai_cases(folder: Path, limit: int | None) -> list[Case]:
    cases = []
    for scen in sorted(folder.glob("*.scen")):
        from mnhs_ompl.worlds.movingai import read_map, read_scenario

        rows = read_scenario(scen)
        rows = rows[:limit] if limit else rows
        blocked = read_map(scen.parent / rows[0].map)
        queries = [(q.start, q.goal) for q in rows]
        cases.append(Case(scen.name.removesuffix(".map.scen"), blocked, queries, sum(q.optimal for q in rows)))
    return cases


def world_cases(names: list[str]) -> list[Case]:
    return [Case(q.name, q.grid.blocked, [(q.start_cell, q.goal_cell)]) for q in C.world_queries(names)]


# ---------------------------------------------------------------------------------------------------
# measurement


def _theirs_length_and_cuts(path: np.ndarray, blocked: np.ndarray) -> tuple[float, int]:
    """pyastar2d returns (row, col) = (iy, ix) cells; length with sqrt 2 diagonals, corner cuts."""
    d = np.abs(np.diff(path, axis=0))
    diag = (d[:, 0] == 1) & (d[:, 1] == 1)
    length = float(np.count_nonzero(diag) * SQRT2 + np.count_nonzero(~diag))
    a, b = path[:-1][diag], path[1:][diag]
    cuts = int(np.count_nonzero(blocked[a[:, 0], b[:, 1]] | blocked[b[:, 0], a[:, 1]]))
    return length, cuts


def run_case(case: Case, mode: str, repeats: int) -> Row:
    import pyastar2d

    conn = int(mode[0])
    same = mode == "8-same"
    tie_break = "lifo" if same else mode.split("-")[1]
    heuristic, diag = ("octile", True) if conn == 8 else ("manhattan", False)
    weights = np.where(case.blocked, np.inf, 1.0).astype(np.float32)

    def one(s, t):
        if same:  # unit-cost diagonals, corners may be cut, Chebyshev heuristic: pyastar2d's problem
            return grid_astar_unit_diagonals(case.blocked, s, t)
        return grid_astar(case.blocked, s, t, connectivity=conn, heuristic=heuristic, tie_break=tie_break)

    def ours():
        out = []
        for s, t in case.queries:
            try:
                out.append(one(s, t))
            except NoPathError:
                out.append(None)
        return out

    def theirs():
        return [pyastar2d.astar_path(weights, (s[1], s[0]), (t[1], t[0]), allow_diagonal=diag)
                for s, t in case.queries]

    ours()  # warm-up: numba compile or cache load, workspace allocation
    theirs()
    t_ours, t_theirs = [], []
    for _ in range(repeats):
        # CPU time of this process: on a shared machine, less disturbed by other jobs than wall time
        # (both run single-threaded in this process).
        t0 = time.process_time()
        mine = ours()
        t1 = time.process_time()
        other = theirs()
        t2 = time.process_time()
        t_ours.append(t1 - t0)
        t_theirs.append(t2 - t1)
    ours_len = sum(p.length for p in mine if p is not None)
    theirs_len, cuts = 0.0, 0
    for p in other:
        if p is not None:
            length, c = _theirs_length_and_cuts(p, case.blocked)
            theirs_len += len(p) - 1 if same else length  # its own metric (steps) in the "same" mode
            cuts += c
    return Row(case.name, mode, len(case.queries), statistics.median(t_ours), statistics.median(t_theirs),
               ours_len, theirs_len, cuts, sum(p.expanded for p in mine if p is not None),
               case.optimal if conn == 8 and not same else None)


# ---------------------------------------------------------------------------------------------------
# output


def print_table(rows: list[Row]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="grid A*: ours (numba) vs pyastar2d (C++), median times, one run")
    for col in ("case", "mode", "queries", "ours ms", "pyastar2d ms", "ours / pyastar2d", "ours length",
                "pyastar2d length", "pyastar2d corner cuts", "published optimum", "ours expanded"):
        table.add_column(col, justify="left" if col in ("case", "mode") else "right")
    for r in rows:
        table.add_row(r.case, r.mode, str(r.queries), f"{r.ours_s * 1e3:.1f}", f"{r.theirs_s * 1e3:.1f}",
                      f"{r.ours_s / r.theirs_s:.2f}", f"{r.ours_len:.2f}", f"{r.theirs_len:.2f}",
                      str(r.cuts), "" if r.optimal is None else f"{r.optimal:.2f}", str(r.expanded))
    Console(width=200).print(table)
    print("lengths and times of Moving AI rows are sums over all queries of the map; "
          "8-same lengths are step counts (diagonal = 1) for both")


def bar_chart(rows: list[Row], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    modes = [m for m in MODES if any(r.mode == m for r in rows)]
    ncol = min(2, len(modes))
    nrow = (len(modes) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(7 * ncol, 4.6 * nrow), squeeze=False)
    for ax in axes.flat[len(modes):]:
        ax.set_visible(False)
    for ax, mode in zip(axes.flat, modes):
        sub = [r for r in rows if r.mode == mode]
        y = np.arange(len(sub))
        ax.barh(y - 0.2, [r.ours_s * 1e3 for r in sub], 0.4, label="ours (numba)", color="tab:blue")
        ax.barh(y + 0.2, [r.theirs_s * 1e3 for r in sub], 0.4, label="pyastar2d (C++)", color="tab:orange")
        for yi, r in zip(y, sub):
            ax.text(max(r.ours_s, r.theirs_s) * 1e3 * 1.08, yi, f"x{r.ours_s / r.theirs_s:.2f}", va="center",
                    fontsize=8)
        ax.set_yticks(y, [f"{r.case} ({r.queries})" for r in sub])
        ax.invert_yaxis()
        ax.set_xscale("log")
        ax.set_xlabel("time [ms] (median; Moving AI: all queries of the map)")
        ax.set_title(f"{MODES[mode]}: ours / pyastar2d time ratio at the bar ends", fontsize=10)
        ax.set_xlim(right=ax.get_xlim()[1] * 3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=2, fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats per case (median reported)")
    ap.add_argument("--limit", type=int, default=None, help="first N queries of each Moving AI scenario")
    ap.add_argument("--movingai", type=Path, default=MOVINGAI, help="folder of .map/.map.scen files")
    ap.add_argument("--worlds", nargs="*", default=WORLDS, help="bundled worlds to include")
    ap.add_argument("--modes", nargs="*", default=list(MODES), choices=list(MODES),
                    help="connectivity and our tie-break (pyastar2d has one tie-break of its own)")
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "out" / "astar_vs_pyastar2d.png")
    args = ap.parse_args(argv)
    try:
        import pyastar2d  # noqa: F401
    except ImportError:
        print("pyastar2d is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return 2
    from rich.progress import Progress

    cases = movingai_cases(args.movingai, args.limit) if args.movingai.is_dir() else []
    if not cases:
        print(f"note: no Moving AI scenarios in {args.movingai}; worlds only", file=sys.stderr)
    cases += world_cases(args.worlds)
    rows = []
    with Progress() as progress:
        task = progress.add_task("benchmark", total=len(cases) * len(args.modes))
        for mode in args.modes:
            for case in cases:
                progress.update(task, description=f"{mode} {case.name}")
                rows.append(run_case(case, mode, args.repeats))
                progress.advance(task)
    print_table(rows)
    bar_chart(rows, args.output)
    print(f"chart: {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
