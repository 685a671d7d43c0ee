"""Does every planner return within its time limit + 50 ms? (issue 15: "a time limit = returned within
50 ms of it, in every planner and phase"). Prints each planner's overshoot on a large map.

The map: a ``side`` x ``side`` Moving AI style grid (default 4000, 16 M cells; "city" of
``benchmarks/maps.py``; a point agent, so the C-space is the map), start and goal at the cells of the
largest free component nearest two opposite corners: a query no planner finishes inside short limits.
Per planner and limit: the wall time of ``plan_world`` minus the limit, and the status returned. Per-map
work is built once beforehand and shown separately (as the benchmarks do everywhere): the C-space grid,
the fcl scene of the OMPL planners and HMNHS's component map, each cached per world / grid. The tests check a deterministic proxy (the stop callback is consulted every K
expansions; a stop that fires at once returns "timeout"); this is the wall-clock check.

    python benchmarks/time_limits.py [--side 4000] [--limits 0.001,0.1,1] [--planners astar,mnhs,...]
        [--kind city|caves|maze|rooms|clutter] [--fresh-map]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import load_note  # noqa: E402
from maps import generate  # noqa: E402

DEFAULT_PLANNERS = "astar,mnhs,hmnhs,rrtconnect,rrtstar,prm"
#: the parameters of each kind (those of the tune set's largest maps of the kind)
KIND_PARAMS = {"city": {}, "caves": {}, "maze": {"w": 8}, "rooms": {"k": 32}, "clutter": {"density": 0.25}}
SLACK_S = 0.05


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--side", type=int, default=4000)
    ap.add_argument("--kind", default="city", help=f"a map kind of benchmarks/maps.py: {', '.join(KIND_PARAMS)}")
    ap.add_argument("--fresh-map", action="store_true",
                    help="no HMNHS component map built beforehand: each hmnhs run starts with an empty map "
                         "cache, so the build is inside its time limit (the phase issue 15 asks to honour it too)")
    ap.add_argument("--limits", default="0.001,0.1,1")
    ap.add_argument("--planners", default=DEFAULT_PLANNERS)
    ap.add_argument("--where", action="store_true",
                    help="name the two places (function:line) that call the stop callback around the longest gap")
    args = ap.parse_args(argv)

    import numpy as np

    from maps import components
    from mnhs_ompl.planning import plan_world, warm_up
    from mnhs_ompl.worlds.gridworld import make_grid_world
    from mnhs_ompl.worlds.model import Pose, Robot

    if args.kind not in KIND_PARAMS:
        ap.error(f"--kind {args.kind!r}: one of {', '.join(KIND_PARAMS)}")
    blocked = generate(args.kind, args.side, seed=15, **KIND_PARAMS[args.kind])
    t0 = time.perf_counter()
    # start and goal: the cells of the largest free component nearest two opposite corners
    lab, size = components(blocked)
    iy, ix = np.nonzero(lab == int(np.argmax(size[1:])) + 1)
    d0 = ix.astype(float) ** 2 + iy.astype(float) ** 2
    d1 = (args.side - ix.astype(float)) ** 2 + (args.side - iy.astype(float)) ** 2
    s, g = int(np.argmin(d0)), int(np.argmin(d1))
    world = make_grid_world(blocked, name=f"{args.kind}{args.side}", source="<time_limits>", resolution=1.0,
                            robot=Robot(radius=0.0), start=Pose(ix[s] + 0.5, iy[s] + 0.5),
                            goal=Pose(ix[g] + 0.5, iy[g] + 0.5), kind="movingai", walled=False)
    world.cspace  # noqa: B018 - per-map work, shared by every planner
    t_cs = time.perf_counter() - t0
    t0 = time.perf_counter()
    if any(p not in ("astar", "mnhs", "hmnhs") for p in args.planners.split(",")):
        from mnhs_ompl.ompl_bridge.solve import world_checker

        world_checker(world)  # the fcl scene of the OMPL planners: per-map work as well
    t_fcl = time.perf_counter() - t0
    t0 = time.perf_counter()
    if "hmnhs" in args.planners.split(",") and not args.fresh_map:
        from mnhs_ompl.cells.components import component_map
        from mnhs_ompl.hierarchy import HMNHSParams

        component_map(world.cspace, HMNHSParams().chunk)  # HMNHS's component map: per map, cached
    t_cm = time.perf_counter() - t0
    warm_up()
    print(f"{world.name}: {args.side}x{args.side} cells, C-space grid and default endpoints in {t_cs:.2f} s "
          f"(per map, before any planner), fcl scene in {t_fcl:.2f} s, HMNHS component map "
          f"{'built inside each hmnhs run (--fresh-map)' if args.fresh_map else f'in {t_cm:.2f} s'}; {load_note()}")
    print("overshoot = wall time - limit; cpu = this process's CPU time (the machine is shared: a wall "
          "overshoot with a small CPU time is load); gap = the longest wall time between two calls of the "
          "grid planners' stop callback, or from the last call to the return; gap cpu = this process's CPU time "
          "in that gap")
    print(f"{'planner':<12} {'limit s':>8} {'wall s':>8} {'cpu s':>7} {'overshoot ms':>13} {'gap ms':>8} "
          f"{'gap cpu ms':>10}  status")
    worst = 0.0
    for planner in args.planners.split(","):
        for limit in (float(x) for x in args.limits.split(",")):
            calls: list[tuple[float, float, str]] = []
            if planner == "hmnhs" and args.fresh_map:
                from mnhs_ompl.cells.components import clear_cache

                clear_cache()
            t0 = time.perf_counter()
            c0 = time.process_time()
            with _recording(calls):
                out = plan_world(world, planner, time_limit=limit)
            wall = time.perf_counter() - t0
            cpu = time.process_time() - c0
            ts = [(t0, c0, "start"), *calls, (time.perf_counter(), time.process_time(), "return")]
            gap, gap_cpu, where = max(((b[0] - a[0]), b[1] - a[1], f"{a[2]} -> {b[2]}")
                                      for a, b in zip(ts, ts[1:])) if calls else (float("nan"), float("nan"), "")
            over = wall - limit
            worst = max(worst, over)
            flag = "" if over <= SLACK_S else "  <-- over the 50 ms promise"
            print(f"{planner:<12} {limit:>8g} {wall:>8.3f} {cpu:>7.3f} {over * 1e3:>13.1f} {gap * 1e3:>8.1f} "
                  f"{gap_cpu * 1e3:>10.1f}  {out.status}{flag}", flush=True)
            if args.where:
                print(f"{'':12} longest gap between {where}")
    print(f"worst overshoot {worst * 1e3:.1f} ms (promise: {SLACK_S * 1e3:.0f} ms)")
    return 0


class _recording:
    """Wrap the grid planners' deadline (``planning._deadline``) so that each call of the stop callback
    records its wall and CPU time and its caller."""

    def __init__(self, calls: list[tuple[float, float, str]]):
        self.calls = calls

    def __enter__(self):
        import mnhs_ompl.planning as planning

        self.orig = planning._deadline
        calls = self.calls

        def deadline(limit):
            inner = self.orig(limit)
            if inner is None:
                return None

            def stop() -> bool:
                f = sys._getframe(1)
                calls.append((time.perf_counter(), time.process_time(), f"{Path(f.f_code.co_filename).stem}.{f.f_code.co_name}:{f.f_lineno}"))
                return inner()

            return stop

        planning._deadline = deadline
        return self

    def __exit__(self, *exc):
        import mnhs_ompl.planning as planning

        planning._deadline = self.orig
        return False


if __name__ == "__main__":
    raise SystemExit(main())
