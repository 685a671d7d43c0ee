"""``mnhs worlds``: list the bundled worlds (or describe given world files)."""
from __future__ import annotations

import argparse
import json


def add_parser(sub) -> None:
    p = sub.add_parser("worlds", help="list bundled worlds with size, resolution, obstacles, start, goal")
    p.add_argument("files", nargs="*", help="world files to describe instead of the bundled worlds")
    p.add_argument("--json", action="store_true", help="print one JSON object per world")
    p.set_defaults(func=run)


def describe(world) -> dict:
    return {
        "name": world.name,
        "cells": [world.nx, world.ny],
        "size_m": [world.width, world.height],
        "resolution": world.resolution,
        "obstacles": len(world.obstacles),
        "start": [world.start.x, world.start.y, world.start.yaw],
        "goal": [world.goal.x, world.goal.y, world.goal.yaw],
        "robot_radius": world.robot.radius,
        "source": world.source,
    }


def run(args: argparse.Namespace) -> int:
    from mnhs_ompl.worlds import bundled_worlds, load_world

    specs = args.files or bundled_worlds()
    rows = [describe(load_world(s)) for s in specs]
    if args.json:
        for r in rows:
            print(json.dumps(r))
        return 0
    head = f"{'world':<14} {'cells':>11} {'size (m)':>13} {'m/cell':>7} {'obst':>6}  {'start (x, y, yaw)':<22} goal"
    print(head)
    for r in rows:
        cells = f"{r['cells'][0]}x{r['cells'][1]}"
        size = f"{r['size_m'][0]:g}x{r['size_m'][1]:g}"
        st = "({:.2f}, {:.2f}, {:.2f})".format(*r["start"])
        go = "({:.2f}, {:.2f}, {:.2f})".format(*r["goal"])
        print(f"{r['name']:<14} {cells:>11} {size:>13} {r['resolution']:>7g} {r['obstacles']:>6}  {st:<22} {go}")
    return 0
