"""``mnhs sim WORLD``: plan (as ``mnhs plan``), drive the plan in pybullet, report and draw (issue 5).

The plan comes from ``mnhs_ompl.planning.plan_world`` or, with ``--path FILE.json``, from a file: a list
of ``[x, y]`` / ``[x, y, yaw]`` waypoints or an object with a ``waypoints`` list (the JSON of
``mnhs plan --json``). Prints ``reached, contacts, min_clearance, max_deviation, sim_time_s, status`` as a
table, or with ``--json`` one JSON object; writes ``WORLD-PLANNER-sim.png`` (top-down picture) and
``WORLD-PLANNER-sim.json`` (the full report with the driven trajectory) into ``-o DIR``, and with
``--video`` a GIF rendered headless. Exit status 0 when the robot reached the goal without touching
anything, 1 when the run failed or no plan was found, 2 for bad input.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mnhs_ompl.cli.options import add_planner_argument, check_output_dir, seconds_type


def add_parser(sub) -> None:
    p = sub.add_parser("sim", help="plan, then drive the path with a differential-drive robot in pybullet")
    p.add_argument("world", help="bundled world name or world file")
    add_planner_argument(p)
    p.add_argument("--time-limit", type=seconds_type, default=5.0, metavar="S",
                   help="planning time limit in seconds (default: 5)")
    p.add_argument("--path", metavar="FILE.json", help="drive the waypoints in this file instead of planning")
    p.add_argument("--max-time", type=float, metavar="S",
                   help="simulated time limit (default: twice an ideal run plus 10 s)")
    p.add_argument("--query", type=int, default=None, help="Moving AI scenario query to take start/goal from")
    p.add_argument("-o", "--output", default="out", metavar="DIR", help="directory for the pictures and "
                   "the full report (default: out)")
    p.add_argument("--video", action="store_true", help="also write a GIF of the run (pybullet TinyRenderer)")
    p.add_argument("--gui", action="store_true", help="show the pybullet GUI when a display exists")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=run)


def read_waypoints(path: str | Path) -> list[list[float]]:
    """Waypoints from a JSON file: a list of [x, y(, yaw)] or an object with a ``waypoints`` list."""
    from mnhs_ompl.errors import MnhsError

    from mnhs_ompl.filenames import special_file

    path = Path(path)
    special = special_file(path)
    if special:
        raise MnhsError(f"{path}: {special}")
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise MnhsError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise MnhsError(f"{path}: not a readable JSON file ({e})") from None
    if isinstance(data, dict):
        if "waypoints" not in data:
            raise MnhsError(f"{path}: field 'waypoints' is missing (expected a list of [x, y, yaw])")
        data = data["waypoints"]
    if not isinstance(data, list) or not data:
        raise MnhsError(f"{path}: field 'waypoints': expected a non-empty list of [x, y, yaw] points")
    out = []
    for i, w in enumerate(data):
        if (not isinstance(w, (list, tuple)) or len(w) not in (2, 3)
                or any(isinstance(a, bool) or not isinstance(a, (int, float)) for a in w)):
            raise MnhsError(f"{path}: field 'waypoints[{i}]': expected [x, y] or [x, y, yaw], got {w!r}")
        out.append([float(a) for a in w])
    return out


def _table(rows: list[tuple[str, str]]) -> str:
    wk = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{wk}}  {v}" for k, v in rows)


def _waypoints(args: argparse.Namespace, world) -> tuple[list[list[float]], str, dict] | None:
    """The waypoints to drive (from ``--path`` or planned), their label and what the report says of the
    plan; None (after saying so) when the planner found no path."""
    if args.path:
        return read_waypoints(args.path), "path", {"source": str(args.path)}
    from mnhs_ompl.planning import plan_world

    outcome = plan_world(world, planner=args.planner, time_limit=args.time_limit)
    plan = {"planner": outcome.planner, "status": outcome.status, "length": outcome.length,
            "time_s": outcome.time_s, "message": outcome.message}
    if not outcome.solved or not outcome.waypoints:
        if args.json:
            print(json.dumps({"world": world.name, "plan": plan, "status": "no_plan"}))
        else:
            print(f"{world.name}: {args.planner} found no path ({outcome.status}"
                  f"{': ' + outcome.message if outcome.message else ''}); nothing to drive")
        return None
    waypoints = [list(w) for w in outcome.waypoints]
    if len(waypoints) == 1:  # start == goal: a zero-length plan, driven as "stay where you are"
        waypoints.append(list(waypoints[0]))
    return waypoints, args.planner, plan


def _drive(args: argparse.Namespace, world, waypoints, label: str, plan: dict, outdir: Path):
    """Drive the waypoints; write the picture, the full report and (``--video``) the GIF."""
    from mnhs_ompl.filenames import safe_stem
    from sim.execution import execute_path, ideal_time
    from sim.render import GifRecorder, frame_interval, plot_execution

    recorder = GifRecorder() if args.video else None
    frame_s = frame_interval(ideal_time(waypoints), recorder.max_frames) if recorder else None
    report = execute_path(world, waypoints, max_time=args.max_time, gui=args.gui,
                          frame_every=frame_s, on_frame=recorder.frame if recorder else None)
    stem = f"{safe_stem(world.name)}-{safe_stem(label, 'path')}-sim"  # a name never leaves outdir
    png = plot_execution(world, report, outdir / f"{stem}.png", title=f"{world.name}, {label}")
    full = outdir / f"{stem}.json"
    full.write_text(json.dumps({"plan": plan, **report.to_json()}) + "\n")
    files = {"png": str(png), "report": str(full)}
    if recorder is not None and frame_s is not None:
        files["video"] = str(recorder.save(outdir / f"{stem}.gif", frame_s / 4.0))
    return report, files


def _report_rows(world, plan: dict, report, files: dict) -> list[tuple[str, str]]:
    fc = report.first_contact
    mc = report.min_clearance
    rows = [("world", world.name), ("plan", ", ".join(f"{k} {v}" for k, v in plan.items() if v not in
                                                      (None, ""))),
            ("reached", str(report.reached)), ("contacts", f"{report.contacts} steps, "
                                                           f"{report.contact_events} events"),
            ("first_contact", "none" if fc is None else
             f"({fc.x:.3f}, {fc.y:.3f}) at t={fc.t:.2f} s, obstacle {fc.obstacle}"),
            ("min_clearance", "n/a" if mc is None else f"{mc:.3f} m"),
            ("max_deviation", f"{report.max_deviation:.3f} m"),
            ("sim_time_s", f"{report.sim_time_s:.2f}"), ("status", report.status + (
                f" ({report.message})" if report.message else ""))]
    return rows + [(k, v) for k, v in files.items()]


def run(args: argparse.Namespace) -> int:
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.registry import planner_key
    from mnhs_ompl.worlds import load_world

    if not args.path:
        planner_key(args.planner)
    if args.time_limit is not None and not args.time_limit > 0:
        raise MnhsError(f"--time-limit must be positive, got {args.time_limit}")
    from sim.body import driven_world
    from sim.execution import MAX_SIM_TIME_S, check_waypoints
    from sim.margin import margin_warning

    if args.max_time is not None and not 0 < args.max_time <= MAX_SIM_TIME_S:
        raise MnhsError(f"--max-time must be a positive number of seconds up to {MAX_SIM_TIME_S:g}, "
                        f"got {args.max_time}")

    # a point robot (Moving AI, radius 0) is driven, and planned for, as the default body
    world, body_note = driven_world(load_world(args.world, query=args.query))
    outdir = Path(args.output)
    check_output_dir(args.output)
    got = _waypoints(args, world)
    if got is None:
        return 1
    waypoints, label, plan = got
    try:  # before anything sized by the path (margins, buffers)
        check_waypoints(world, waypoints)
    except MnhsError as e:
        raise MnhsError(f"{args.path}: {e}" if args.path else str(e)) from None
    warning = margin_warning(world, waypoints)  # said before driving: the robot may touch
    if warning:
        print(f"mnhs sim: warning: {warning}", file=sys.stderr, flush=True)
    if body_note:
        plan["body"] = body_note
    report, files = _drive(args, world, waypoints, label, plan, outdir)
    if args.json:
        print(json.dumps({"world": world.name, "plan": plan, **report.to_json(trajectory=False),
                          "files": files}))
    else:
        print(_table(_report_rows(world, plan, report, files)))
    return 0 if report.ok else 1
