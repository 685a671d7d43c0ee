"""A map's preparation (issue 11): the component map and ``hierarchy.prepare``, this checkout against
another, side by side in one run.

A user's first query on a map pays the preparation (``mnhs plan``, the OMPL planner's first solve,
``mnhs movingai`` per map): the labelled component map (free 4-connected components per chunk, their
portals and crossings, the CSR graphs) and the route arrays over it. This script times both on generated
maps of every kind (rooms, clutter 10-35 %, mazes with corridors 1-8, caves, city; ``benchmarks/maps.py``)
and on the bundled 1000² worlds, as process CPU time (the machine is shared), on a fresh ``CSpaceGrid``
each time (nothing cached from an earlier repeat).

With ``--base DIR`` (a checkout of other code, e.g. ``git worktree add --detach /tmp/base main``) one
worker process per checkout (``PYTHONPATH``) runs the same maps; the two alternate round by round, each
round all maps in a rotated order, so both see the same load. Each worker also checks that its component
map has the arrays it reports (component count, crossings, a hash of the label array): the parent prints
whether the two checkouts agree on every map.

Run: ``python benchmarks/prepare_speed.py [--base DIR] [--side 1024] [--repeats 7] [--quick]``.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402

#: (name, kind, parameters) of the generated maps (``maps.generate``), plus the bundled worlds
GENERATED = [("rooms k24", "rooms", {"k": 24}), ("rooms k8", "rooms", {"k": 8}),
             ("clutter 10 %", "clutter", {"density": 0.10}), ("clutter 20 %", "clutter", {"density": 0.20}),
             ("clutter 35 %", "clutter", {"density": 0.35}), ("maze w1", "maze", {"w": 1}),
             ("maze w2", "maze", {"w": 2}), ("maze w4", "maze", {"w": 4}), ("maze w8", "maze", {"w": 8}),
             ("caves", "caves", {}), ("city", "city", {})]
QUICK = ["rooms k24", "clutter 20 %", "maze w2", "caves", "city"]


def _maps(side: int, seed: int, quick: bool, worlds: bool) -> dict[str, np.ndarray]:
    import maps as M

    out = {}
    for name, kind, kw in GENERATED:
        if not quick or name in QUICK:
            out[name] = M.generate(kind, side, seed, **kw)
    if worlds:
        from mnhs_ompl.worlds.generate import make_world

        for w in C.WORLDS:
            out[f"world {w}"] = make_world(w).cspace.blocked
    return out


def _worker(path: str) -> None:
    """Answer "round K" lines on stdin with one JSON line of CPU ms per map (component map, prepare)."""
    from mnhs_ompl.cells.components import ComponentMap, clear_cache
    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy import HMNHSParams, prepare
    from mnhs_ompl.hierarchy.generations import warm_up

    data = np.load(path)
    names = list(data.files)
    grids = {n: data[n] for n in names}
    p = HMNHSParams()
    warm_up(p)
    for n in names:  # untimed: the per-cell arrays of each grid size are made (kept per size) and touched
        prepare(CSpaceGrid(grids[n]), p)
    clear_cache()
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        k = int(line.split()[1])
        res = {}
        for n in names[k % len(names):] + names[:k % len(names)]:
            g = CSpaceGrid(grids[n])
            t0 = time.process_time()
            cm = ComponentMap(g, p.chunk)
            t1 = time.process_time()
            g = CSpaceGrid(grids[n])
            t2 = time.process_time()
            prepare(g, p)
            t3 = time.process_time()
            clear_cache()
            res[n] = {"map": (t1 - t0) * 1e3, "prepare": (t3 - t2) * 1e3, "n": int(cm.n), "cross": int(cm.ncross),
                      "label": hashlib.sha1(cm.label.tobytes()).hexdigest()[:12]}
        print(json.dumps(res), flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, help="another checkout to run side by side (its PYTHONPATH)")
    ap.add_argument("--side", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="five generated maps, 3 repeats, no bundled worlds")
    ap.add_argument("--no-worlds", action="store_true", help="leave out the bundled 1000² worlds")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        _worker(a.worker)
        return 0
    if a.base is not None and not (a.base / "mnhs_ompl" / "__init__.py").is_file():
        print(f"error: --base {a.base}: no mnhs_ompl package there", file=sys.stderr)
        return 2
    repeats = 3 if a.quick else a.repeats
    grids = _maps(a.side, a.seed, a.quick, not (a.quick or a.no_worlds))
    names = list(grids)
    here = C.ROOT
    sides = {"this": here} | ({"base": a.base.resolve()} if a.base is not None else {})
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "maps.npz")
        np.savez(path, **grids)
        procs = {}
        for who, root in sides.items():
            env = dict(os.environ, PYTHONPATH=str(root))
            procs[who] = subprocess.Popen([sys.executable, __file__, "--worker", path], env=env, text=True,
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        for pr in procs.values():
            json.loads(pr.stdout.readline())
        got: dict[str, list[dict]] = {w: [] for w in sides}
        for k in range(repeats):
            for who in (list(sides) if k % 2 == 0 else list(sides)[::-1]):
                pr = procs[who]
                pr.stdin.write(f"round {k}\n")
                pr.stdin.flush()
                got[who].append(json.loads(pr.stdout.readline()))
        for pr in procs.values():
            pr.stdin.close()
            pr.wait()
    rows = []
    agree = True
    for n in names:
        row = [n, f"{grids[n].shape[1]}x{grids[n].shape[0]}", got["this"][0][n]["n"], got["this"][0][n]["cross"]]
        med = {w: {f: C.median(r[n][f] for r in got[w]) for f in ("map", "prepare")} for w in sides}
        if "base" in sides:
            same = all(got["base"][0][n][f] == got["this"][0][n][f] for f in ("n", "cross", "label"))
            agree &= same
            row += [f"{med['base']['map']:.2f}", f"{med['this']['map']:.2f}",
                    f"{med['base']['map'] / med['this']['map']:.2f}", f"{med['base']['prepare']:.2f}",
                    f"{med['this']['prepare']:.2f}", "yes" if same else "NO"]
        else:
            row += [f"{med['this']['map']:.2f}", f"{med['this']['prepare']:.2f}"]
        rows.append(row)
    cols = ["map", "size", "components", "crossings"]
    cols += (["component map base", "this", "base / this", "prepare base", "this", "same labels"] if "base" in sides
             else ["component map", "prepare"])
    C.print_table(f"Preparation, CPU ms, median of {repeats} (fresh grid each time)", cols, rows,
                  caption=C.load_note())
    if "base" in sides and not agree:
        print("the two checkouts' component maps differ", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
