"""Cold and warm start of the ``mnhs`` command line (issue 15, "the first minutes of a new user").

A fresh install has no numba cache: the first command compiles every kernel it reaches. This script
points ``NUMBA_CACHE_DIR`` at a new temporary folder (so nothing of this checkout's own cache is used),
then, side by side in one run:

1. times ``mnhs plan WORLD`` end to end as a user runs it (a subprocess), cold (empty cache) and warm
   (the same cache, second run);
2. re-runs the cold and warm command in a probe process that wraps numba's ``Dispatcher.compile`` and
   records, per kernel, how many specialisations (type signatures) it got, how long compiling them took
   (exclusive of the kernels they call) and how long loading them from the cache took.

    python benchmarks/cold_start.py [--world small] [--command plan] [--top 25]
    python benchmarks/cold_start.py --wheel [--repeats 3]

``--wheel`` measures what a user's ``pip install .`` gives instead: it builds the wheel of this checkout
(setup.py compiles the kernels into it: timed, that cost moved into the install), installs it into a new
folder and times the first and second ``mnhs plan WORLD`` of that installed copy with numba's own cache
location (``__pycache__`` beside the installed modules), beside the same commands on an empty
``NUMBA_CACHE_DIR`` (what a wheel built elsewhere, on another CPU or numba, gives), alternating.

Nothing of the measurement is a test: cold-start time depends on the machine and its load.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import load_note  # noqa: E402

PROBE = r"""
import json, sys, time
t_start = time.perf_counter()
import numba.core.dispatcher as D

records = []   # (qualname, signature, inclusive seconds, cache hit?, depth)
stack = []
_orig = D.Dispatcher.compile

def compile(self, sig):
    key = tuple(self.overloads.keys())
    hits0 = sum(self._cache_hits.values())
    stack.append(0.0)
    t0 = time.perf_counter()
    try:
        return _orig(self, sig)
    finally:
        dt = time.perf_counter() - t0
        children = stack.pop()
        if stack:
            stack[-1] += dt
        new = tuple(self.overloads.keys()) != key
        if new:
            hit = sum(self._cache_hits.values()) > hits0
            mod = getattr(self.py_func, "__module__", "?")
            records.append({"kernel": f"{mod}.{self.py_func.__qualname__}", "sig": str(sig),
                            "seconds": dt - children, "inclusive": dt, "hit": hit})

D.Dispatcher.compile = compile
from mnhs_ompl.cli import main
t_import = time.perf_counter() - t_start
t0 = time.perf_counter()
c0 = time.process_time()
code = main(sys.argv[2:])
t_cmd = time.perf_counter() - t0
c_cmd = time.process_time() - c0
with open(sys.argv[1], "w") as f:
    json.dump({"code": code, "import_s": t_import, "command_s": t_cmd, "command_cpu_s": c_cmd,
               "records": records}, f)
"""


def _env(cache: Path | None, site: Path | None = None) -> dict[str, str]:
    """The environment of a run: numba's cache under ``cache`` (None: numba's default, the in-tree
    ``__pycache__``), this checkout's code or, with ``site``, an installed copy."""
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    if site is not None:
        env["PYTHONPATH"] = str(site)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _cli(args: list[str], cache: Path | None, site: Path | None = None
         ) -> tuple[float, float, subprocess.CompletedProcess]:
    """(wall s, CPU s of the child, result) of one ``mnhs`` run."""
    mnhs = Path(sys.executable).with_name("mnhs")
    cmd = [str(mnhs)] if mnhs.exists() else [sys.executable, "-m", "mnhs_ompl"]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd + args, env=_env(cache, site), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), r


def _probe(args: list[str], cache: Path, tmp: Path) -> dict:
    out = tmp / "probe.json"
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", PROBE, str(out), *args], env=_env(cache), capture_output=True,
                       text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1) or not out.exists():
        sys.exit(f"probe failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    d = json.loads(out.read_text())
    d["wall_s"] = wall
    d["stderr"] = r.stderr
    return d


def _per_kernel(records: list[dict]) -> list[dict]:
    by: dict[str, dict] = {}
    for r in records:
        k = by.setdefault(r["kernel"], {"kernel": r["kernel"], "compiled": 0, "loaded": 0, "compile_s": 0.0,
                                        "load_s": 0.0, "sigs": []})
        if r["hit"]:
            k["loaded"] += 1
            k["load_s"] += r["seconds"]
        else:
            k["compiled"] += 1
            k["compile_s"] += r["seconds"]
        k["sigs"].append(r["sig"])
    return sorted(by.values(), key=lambda k: -(k["compile_s"] + k["load_s"]))


def _timed(cmd: list[str], **kw) -> tuple[float, float, subprocess.CompletedProcess]:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd[:4])} ... failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), r


def _wheel(args: list[str], repeats: int) -> int:
    """Build and install the wheel, then time its first/second command beside an empty cache's."""
    tree = Path(__file__).resolve().parents[1]
    rows: dict[str, list[tuple[float, float]]] = {}
    build: list[tuple[float, float]] = []
    notes = set()
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="mnhs-wheel-") as d:
            tmp = Path(d)
            src = tmp / "src"  # a copy without caches: a build in the checkout would leave build/ there
            skip = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
            for name in ("pyproject.toml", "setup.py", "README.md", "mnhs_ompl", "sim", "worlds"):
                if (tree / name).is_dir():
                    shutil.copytree(tree / name, src / name, ignore=skip)
                else:
                    src.mkdir(exist_ok=True)
                    shutil.copy(tree / name, src / name)
            w, c, _ = _timed([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp / "whl"),
                              str(src)])
            build.append((w, c))
            (whl,) = (tmp / "whl").glob("*.whl")
            site = tmp / "site"
            _timed([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(whl)])
            notes.add(_stamp_note(site))
            empty = tmp / "empty-cache"
            for name, cache in (("shipped cache", None), ("empty NUMBA_CACHE_DIR", empty)):
                for k, label in enumerate(("first", "second")):
                    w, c, r = _cli(args, cache, site)
                    if r.returncode not in (0, 1):
                        sys.exit(f"mnhs {' '.join(args)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
                    rows.setdefault(f"{name}: {label} run", []).append((w, c))
                    if k == 0:
                        notes.add(f"{name}: stderr {r.stderr.strip().splitlines()[:1] or '(empty)'}")
    med = lambda xs: sorted(xs)[len(xs) // 2]  # noqa: E731
    print(f"mnhs {' '.join(args)} from an installed wheel, {repeats} repeat(s), medians   ({load_note()})")
    print(f"{'':40}{'wall s':>9}{'CPU s':>9}")
    print(f"{'build the wheel (pip wheel, compiles)':40}{med([b[0] for b in build]):9.2f}"
          f"{med([b[1] for b in build]):9.2f}")
    for name, xs in rows.items():
        print(f"{name:40}{med([x[0] for x in xs]):9.2f}{med([x[1] for x in xs]):9.2f}")
    for n in sorted(notes):
        print(n)
    print("(CPU s: the command's process and every process it started; the build's CPU includes "
          "pip installing its build environment)")
    return 0


def _stamp_note(site: Path) -> str:
    """Say whether the shipped cache can be used here: pip builds the wheel in an isolated environment
    with the newest NumPy, and ``kernel_cache.check()`` drops the cache under another NumPy, so in an
    environment pinned to an older NumPy the "shipped cache" rows are really cold starts."""
    import numpy as np

    stamp = site / "mnhs_ompl" / "__pycache__" / "kernels-built-with.json"
    here = ".".join(np.__version__.split(".")[:2])
    try:
        built = json.loads(stamp.read_text()).get("numpy")
    except (OSError, ValueError, AttributeError):
        return "the wheel ships no kernel cache (MNHS_PRECOMPILE=0, or its compile failed)"
    if built == here:
        return f"the wheel's cache was compiled with NumPy {built}, the NumPy running here: it is used"
    return (f"WARNING: the wheel's cache was compiled with NumPy {built} but NumPy {here} runs here, so the "
            f"shipped cache is dropped and its rows are cold starts (what a user pinned to NumPy {here} "
            f"gets); time the README's fresh-venv command for the usual case")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--world", default="small")
    ap.add_argument("--command", default="plan", help="mnhs subcommand (plan, sim, movingai ...)")
    ap.add_argument("--extra", default="", help="further arguments, one string (e.g. '--planner astar')")
    ap.add_argument("--top", type=int, default=25, help="kernels shown in the table")
    ap.add_argument("--sigs", action="store_true", help="print every specialisation's signature")
    ap.add_argument("--wheel", action="store_true", help="build and install the wheel, time its first "
                    "command (the kernel cache setup.py ships) beside an empty NUMBA_CACHE_DIR")
    ap.add_argument("--repeats", type=int, default=1, help="with --wheel: builds and runs, medians shown")
    a = ap.parse_args()
    args = [a.command, a.world, *a.extra.split()]
    if a.wheel:
        return _wheel(args, a.repeats)
    with tempfile.TemporaryDirectory(prefix="mnhs-cold-") as d:
        tmp = Path(d)
        c1, c2 = tmp / "cache-cli", tmp / "cache-probe"
        cold_s, cold_cpu, r_cold = _cli(args, c1)
        warm_s, warm_cpu, r_warm = _cli(args, c1)
        pc = _probe(args, c2, tmp)
        pw = _probe(args, c2, tmp)
        n_files = sum(1 for _ in c1.rglob("*.nbi"))
    print(f"mnhs {' '.join(args)}   ({load_note()})")
    print(f"{'':28}{'cold':>10}{'warm':>10}{'cold/warm':>11}")
    print(f"{'CLI wall time (s)':28}{cold_s:10.2f}{warm_s:10.2f}{cold_s / warm_s:11.1f}")
    print(f"{'CLI CPU time (s)':28}{cold_cpu:10.2f}{warm_cpu:10.2f}{cold_cpu / warm_cpu:11.1f}")
    print(f"{'probe: import (s)':28}{pc['import_s']:10.2f}{pw['import_s']:10.2f}")
    print(f"{'probe: command (s)':28}{pc['command_s']:10.2f}{pw['command_s']:10.2f}")
    print(f"{'probe: command CPU (s)':28}{pc['command_cpu_s']:10.2f}{pw['command_cpu_s']:10.2f}")
    comp = sum(r["seconds"] for r in pc["records"] if not r["hit"])
    load = sum(r["seconds"] for r in pw["records"] if r["hit"])
    print(f"{'probe: numba compile (s)':28}{comp:10.2f}{'':10}")
    print(f"{'probe: numba cache load (s)':28}{'':10}{load:10.2f}")
    print(f"exit codes cold/warm: {r_cold.returncode}/{r_warm.returncode}; "
          f"cache index files written: {n_files}")
    first = r_cold.stderr.strip().splitlines()
    print(f"cold run's stderr: {first[:3] if first else '(empty)'}")
    print("(compile times are wall seconds, exclusive of the kernels each one calls; "
          "CPU/wall shows the load)")
    kc = _per_kernel(pc["records"])
    kw = {k["kernel"]: k for k in _per_kernel(pw["records"])}
    print("\nper kernel (cold run: compiled specialisations and exclusive compile time; "
          "warm run: cache load)")
    print(f"{'kernel':58}{'specs':>6}{'compile s':>10}{'load s':>8}")
    for k in kc[: a.top]:
        w = kw.get(k["kernel"], {"load_s": 0.0})
        print(f"{k['kernel'][-58:]:58}{k['compiled']:6d}{k['compile_s']:10.2f}{w['load_s']:8.3f}")
        if a.sigs or k["compiled"] > 1:
            for s in k["sigs"]:
                print(f"{'':6}{s[:150]}")
    rest = kc[a.top:]
    if rest:
        print(f"... {len(rest)} more kernels, {sum(k['compile_s'] for k in rest):.2f} s")
    print(f"{len(kc)} kernels, {sum(k['compiled'] for k in kc)} specialisations compiled cold")
    return 0


if __name__ == "__main__":
    sys.exit(main())
