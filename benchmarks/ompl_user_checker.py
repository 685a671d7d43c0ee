"""HMNHS vs RRT*, PRM and BIT* through a user's Python validity checker (issue 12): checker calls and time.

Every planner gets the same ``og.SimpleSetup`` and the same Python checker, as an OMPL user would write
them (no ``world=``, OMPL's default planner settings): the bundled worlds with a python-fcl checker wrapped
in a plain counting function (``make_problem(world)``'s space, motion resolution and start/goal), and the
user problems of ``tests/ompl_helpers.py`` (20-40 m rooms, plain-Python box checker).

- HMNHS: ``ss.setup()`` (its map samples, outside the clock, as ``SimpleSetup.solve`` does), then one
  ``ss.solve(B)``: it returns at its first exact path. Reported: solve time (wall and process CPU),
  checker calls of the solve (map cells and ``checkMotion`` together), the map's share of them (also as
  a fraction of the cells of the grid it used to be read on: OMPL's validity step, at most 250 a side),
  unit cells evaluated / cells of the grid the solve ended on.
- RRT* and BIT*: time to the first exact solution, measured: one solve of at most B whose termination
  condition polls the planner's ``bestCost()`` and stops as soon as it is finite (the first solution),
  and the checker calls until then; its CPU time (the process's, as HMNHS's) too: on the shared machine
  wall times are inflated by other jobs, CPU times much less. PRM has no such accessor in the bindings (nor a first-solution
  callback: ``setIntermediateSolutionCallback`` takes a vector of states Python cannot pass), so its time is
  bracketed on a ladder of time limits 0.05, 0.1, 0.2, 0.5, 1, 2, ... <= B (each rung a fresh solve; the
  first rung that gives an exact path is the time reported, "<= t"; "> B" if none does): an upper bound,
  within a factor 2.5 of its true first-solution time.
- ``gen-*`` problems (not tuned on; a user's plain-Python box checker, disc of 0.3 m, OMPL's validity step
  set to 5 cm): 40 and 80 random boxes in 50 x 50 m, a 60 x 12 m slalom of six walls, random mazes of 8 x 8
  and 12 x 12 cells in 48 x 48 m. Their checker loops over every box in Python (50-200 us a call).

Ratios HMNHS / planner are printed per problem (time and calls), measured side by side in one run; with
``--runs N`` every entry is the median of N runs.

Run: ``python benchmarks/ompl_user_checker.py [--quick] [--budget B] [--runs N] [--problems a,b]
[--gen-seed S]`` (``--gen-seed``: other random boxes and mazes for the ``gen-*`` problems).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
import _common as C  # noqa: E402

LADDER = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
PLANNERS = ("RRTstar", "PRM", "BITstar")
#: planners whose first solution is detected through bestCost() (the others: the ladder)
FIRST_BY_COST = ("RRTstar", "BITstar")


class Counting:
    """A plain Python validity checker that counts its calls (wraps the user's function)."""

    def __init__(self, fn):
        self.fn = fn
        self.calls = 0

    def __call__(self, state):
        self.calls += 1
        return self.fn(state)


def problems(names: list[str] | None, gen_seed: int = 0):
    """name -> () -> (SimpleSetup, Counting): a fresh problem each call (``gen_seed``: see ``generated``)."""
    import ompl_helpers as H

    from mnhs_ompl.collision import FclChecker
    from mnhs_ompl.ompl_bridge import make_problem
    from mnhs_ompl.worlds import bundled_worlds, load_world

    out = {}
    for w in bundled_worlds():
        def make(w=w):
            world = load_world(w)
            fcl = FclChecker(world)
            chk = Counting(lambda s, f=fcl: f.is_valid(s.getX(), s.getY(), s.getYaw()))
            ss = make_problem(world)
            ss.setStateValidityChecker(chk)  # the user's Python function, not the project's wrapper
            return ss, chk
        out[w] = make
    users = {"room": (H.ROOM, H.ROOM_BOXES, (1, 1), (19, 19)),
             "slalom": (H.SLALOM, H.SLALOM_BOXES, (1, 2.5), (39, 2.5)),
             "door": (H.DOOR, H.DOOR_BOXES, (2, 2), (18, 18)),
             "serpent": (H.SERPENT, H.SERPENT_BOXES, (2, 2), (28, 28))}
    for name, (b, boxes, s, g) in users.items():
        def make(b=b, boxes=boxes, s=s, g=g):
            chk = Counting(H.PyBoxChecker(boxes, 0.25, b))
            ss, _ = H.user_setup(b, chk, s, g)
            return ss, chk
        out[name] = make
    for name, (b, boxes, s, g) in generated(gen_seed).items():
        def make(b=b, boxes=boxes, s=s, g=g):
            chk = Counting(H.PyBoxChecker(boxes, 0.3, b))
            ss, _ = H.user_setup(b, chk, s, g)
            si = ss.getSpaceInformation()
            si.setStateValidityCheckingResolution(0.05 / si.getStateSpace().getMaximumExtent())
            return ss, chk
        out[name] = make
    if names:
        unknown = [n for n in names if n not in out]
        if unknown:
            raise SystemExit(f"--problems: unknown {', '.join(unknown)} (known: {', '.join(out)})")
        out = {n: out[n] for n in names}
    return out


def _random_boxes(seed: int, n: int, size: float = 50.0) -> tuple:
    import numpy as np

    rng = np.random.default_rng(seed)
    boxes: list[tuple[float, float, float, float]] = []
    while len(boxes) < n:
        w, h = rng.uniform(1.0, 6.0, 2)
        x, y = rng.uniform(0.0, size - w), rng.uniform(0.0, size - h)
        if (x < 4 and y < 4) or (x + w > size - 4 and y + h > size - 4):  # keep start and goal free
            continue
        boxes.append((x, y, x + w, y + h))
    return (0.0, 0.0, size, size), boxes, (1.5, 1.5), (size - 1.5, size - 1.5)


def _slalom(n: int = 6, length: float = 60.0, width: float = 12.0, gap: float = 2.0) -> tuple:
    boxes = []
    for k in range(n):
        x = length * (k + 1) / (n + 1)
        boxes.append((x - 0.3, 0.0, x + 0.3, width - gap) if k % 2 == 0 else (x - 0.3, gap, x + 0.3, width))
    return (0.0, 0.0, length, width), boxes, (1.5, 1.0), (length - 1.5, width - 1.0)


def _maze(seed: int, cells: int, size: float = 48.0, wall: float = 0.3) -> tuple:
    """A perfect maze of cells x cells rooms (the project's ``carve_maze``), walls as boxes."""
    import numpy as np

    from mnhs_ompl.worlds.generate import carve_maze

    c = size / cells
    doors = {frozenset(p) for p in carve_maze(cells, cells, np.random.default_rng(seed))}
    boxes = []
    for x in range(cells):
        for y in range(cells):
            if x + 1 < cells and frozenset([(x, y), (x + 1, y)]) not in doors:
                boxes.append(((x + 1) * c - wall, y * c - wall, (x + 1) * c + wall, (y + 1) * c + wall))
            if y + 1 < cells and frozenset([(x, y), (x, y + 1)]) not in doors:
                boxes.append((x * c - wall, (y + 1) * c - wall, (x + 1) * c + wall, (y + 1) * c + wall))
    return (0.0, 0.0, size, size), boxes, (c / 2, c / 2), (size - c / 2, size - c / 2)


def generated(seed: int = 0) -> dict:
    """The ``gen-*`` problems (see the module docstring): bounds, boxes, start, goal. ``seed`` != 0 draws
    other boxes and mazes (seeds 10 * seed + 1..4), for a check on problems nobody tuned on."""
    k = 10 * seed
    return {"gen-boxes40": _random_boxes(k + 1, 40), "gen-boxes80": _random_boxes(k + 2, 80),
            "gen-slalom": _slalom(), "gen-maze8": _maze(k + 3, 8), "gen-maze12": _maze(k + 4, 12)}


def run_hmnhs(make, budget: float) -> dict:
    import ompl.base as ob

    from mnhs_ompl.ompl_bridge import HMNHS

    ss, chk = make()
    p = HMNHS(ss.getSpaceInformation())
    ss.setPlanner(p)
    t = time.perf_counter()
    ss.setup()
    setup_s = time.perf_counter() - t
    setup_calls = chk.calls
    t, c = time.perf_counter(), time.process_time()
    st = ss.solve(budget)
    dt, dc = time.perf_counter() - t, time.process_time() - c
    exact = st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    info = p.last_info
    return {"ok": exact, "time": dt if exact else float("inf"), "cpu": dc if exact else float("inf"),
            "calls": chk.calls - setup_calls, "map_calls": info.get("solve_checks", 0),
            "ref_cells": _old_default_cells(ss.getSpaceInformation()),
            "setup_s": setup_s, "setup_calls": setup_calls, "known": info.get("known_fraction", float("nan")),
            "cells": info.get("cells", 0), "length": info.get("length", float("nan"))}


def _old_default_cells(si) -> int:
    """Cells of the grid the lazy map used to start on (and stay on): OMPL's validity step, at most 250
    a side; the reference for "cells read" (a coarse grid's cell stands for several of these)."""
    import math

    from mnhs_ompl.ompl_bridge.spaces import planar_bounds, validity_step

    x0, y0, x1, y1 = planar_bounds(si.getStateSpace())
    r = max(validity_step(si), max(x1 - x0, y1 - y0) / 250)
    return math.ceil((x1 - x0) / r - 1e-9) * math.ceil((y1 - y0) / r - 1e-9)


def run_sampler(make, name: str, budget: float) -> dict:
    import ompl.base as ob
    import ompl.geometric as og

    if name in FIRST_BY_COST:
        return _first_by_cost(make, name, budget)
    for limit in [x for x in LADDER if x <= budget + 1e-9]:
        ss, chk = make()
        ss.setPlanner(getattr(og, name)(ss.getSpaceInformation()))
        ss.setup()
        c0 = chk.calls
        st = ss.solve(limit)
        if st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION:
            return {"ok": True, "time": limit, "cpu": float("nan"), "calls": chk.calls - c0,
                    "length": ss.getSolutionPath().length()}
    return {"ok": False, "time": float("inf"), "cpu": float("nan"), "calls": float("nan"),
            "length": float("nan")}


def _first_by_cost(make, name: str, budget: float) -> dict:
    """One solve that stops at the planner's first solution (``bestCost()`` finite) or after ``budget``."""
    import ompl.base as ob
    import ompl.geometric as og

    ss, chk = make()
    planner = getattr(og, name)(ss.getSpaceInformation())
    ss.setPlanner(planner)
    ss.setup()
    inf = float("inf")
    t0 = [0.0]

    def stop() -> bool:
        return planner.bestCost().value() < inf or time.perf_counter() - t0[0] > budget

    c0 = chk.calls
    cpu0 = time.process_time()
    t0[0] = time.perf_counter()
    st = ss.solve(ob.PlannerTerminationCondition(stop))
    dt = time.perf_counter() - t0[0]
    dc = time.process_time() - cpu0
    if st.getStatus() == ob.PlannerStatus.EXACT_SOLUTION:
        return {"ok": True, "time": dt, "cpu": dc, "calls": chk.calls - c0,
                "length": ss.getSolutionPath().length()}
    return {"ok": False, "time": inf, "cpu": inf, "calls": float("nan"), "length": float("nan")}


def fmt_t(x: float, budget: float, ladder: bool = False) -> str:
    return f"> {budget:g} s" if x == float("inf") else (f"<= {x:g} s" if ladder else f"{x:.3f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=2.0, help="time limit per solve (s), default 2")
    ap.add_argument("--runs", type=int, default=1, help="runs per (problem, planner); medians printed")
    ap.add_argument("--problems", default="", help="comma-separated subset (default: all)")
    ap.add_argument("--quick", action="store_true", help="budget 1 s, RRT* only")
    ap.add_argument("--gen-seed", type=int, default=0, help="other gen-* problems (0: the documented ones)")
    a = ap.parse_args()
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    planners = ("RRTstar",) if a.quick else PLANNERS
    budget = 1.0 if a.quick else a.budget
    probs = problems([x for x in a.problems.split(",") if x] or None, a.gen_seed)
    print(f"# HMNHS vs {', '.join(planners)} through a Python checker; budget {budget:g} s, {a.runs} run(s); "
          f"{C.load_note()}")
    print("| problem | HMNHS time | HMNHS CPU | HMNHS calls | map calls (% of old grid) | cells evaluated | "
          + " | ".join(f"{p} first | {p} CPU | {p} calls | time ratio | CPU ratio | calls ratio" for p in planners)
          + " |")
    print("|---|---|---|---|---|---|" + "---|---|---|---|---|---|" * len(planners))
    for name, make in probs.items():
        hm = [run_hmnhs(make, budget) for _ in range(a.runs)]
        h_t = C.median(r["time"] for r in hm)
        h_c = C.median(r["calls"] for r in hm)
        known = C.median(r["known"] for r in hm)
        h_cpu = C.median(r["cpu"] for r in hm)
        m_c = C.median(r["map_calls"] for r in hm)
        row = [name, fmt_t(h_t, budget), fmt_t(h_cpu, budget), f"{h_c:.0f}",
               f"{m_c:.0f} ({100 * m_c / hm[0]['ref_cells']:.2f} % of {hm[0]['ref_cells']})",
               f"{100 * known:.2f} % of {hm[0]['cells']}"]
        for p in planners:
            rs = [run_sampler(make, p, budget) for _ in range(a.runs)]
            t = C.median(r["time"] for r in rs)
            c = C.median(r["calls"] for r in rs)
            cpu = C.median(r["cpu"] for r in rs)
            ratio_t = h_t / t if t not in (0, float("inf")) and h_t != float("inf") else float("nan")
            ratio_cpu = (h_cpu / cpu if cpu == cpu and cpu not in (0, float("inf")) and h_cpu != float("inf")
                         else float("nan"))
            ratio_c = h_c / c if c == c and c > 0 else float("nan")
            row += [fmt_t(t, budget, p not in FIRST_BY_COST), "-" if cpu != cpu else fmt_t(cpu, budget),
                    "-" if c != c else f"{c:.0f}", f"{ratio_t:.2f}", f"{ratio_cpu:.2f}", f"{ratio_c:.2f}"]
        print("| " + " | ".join(row) + " |", flush=True)
    print("time ratio = HMNHS solve time / the planner's first-solution time (PRM: a ladder upper bound, see "
          "the docstring); < 1: HMNHS is faster (wall clock, as OMPL's limits are). HMNHS setup (map samples, "
          "outside the clock) not included. map calls: the lazy map's checker calls in the solve (the rest of "
          "HMNHS calls: si.checkMotion and probes of its paths); old grid: OMPL's validity step, at most 250 "
          "cells a side, the grid the map used to be read on; cells evaluated: of the grid the solve ended on.")


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # skip the bindings' "nanobind: leaked" report at interpreter exit (Python goal/checker objects)
