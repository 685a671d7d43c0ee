"""One campaign task in its own process (issue 8): ``python -m mnhs_ompl.bench.task SPEC.json``.

The spec (written by ``mnhs_ompl.bench.execute``) names a pickled ``World``, one planner configuration,
runs, time limit, memory limit, simplify, seed, the attempt number and where to write OMPL's log. The
process runs one ``benchmark_experiment`` and exits 0 once the log is saved. A crash of a binding kills
only this process: the parent sees a signal or a non-zero status and no log, and nothing half-written
reaches the database. An exception exits with status 3, its traceback and, last, one line on stderr.
"""
from __future__ import annotations

import json
import os
import pickle
import sys
import traceback
from pathlib import Path
from typing import Any

EXIT_ERROR = 3


def run_spec(spec: dict[str, Any]) -> dict[str, Any]:
    """Run the experiment of ``spec`` in this process; returns its grid setup."""
    import ompl.util as ou

    from mnhs_ompl.bench.experiment import benchmark_experiment, build_planner, load_factory
    from mnhs_ompl.ompl_bridge import set_ompl_log_level

    set_ompl_log_level("warn")
    if spec.get("seed") is not None:
        ou.RNG.setSeed(int(spec["seed"]))
    world = pickle.loads(Path(spec["world_file"]).read_bytes())
    key = spec["planner"]
    factory = build_planner
    if spec.get("factory"):
        make = load_factory(key)
        attempt, runs = int(spec.get("attempt", 1)), int(spec["runs"])

        def from_factory(_key, si, world, settings, name):
            return make(si, world, settings, name, attempt=attempt, runs=runs)

        factory = from_factory
    return benchmark_experiment(world, [(key, dict(spec.get("settings") or {}), spec.get("name"))],
                                spec["log"], runs=int(spec["runs"]), time_limit=float(spec["time_limit"]),
                                memory_mb=float(spec["memory_mb"]), simplify=bool(spec["simplify"]),
                                factory=factory)


def _die_with_parent() -> None:
    """Linux: end this process when its parent dies (a killed campaign or a cancelled Ray task must not
    leave experiments running in the background); elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def main(argv: list[str]) -> int:
    _die_with_parent()
    if len(argv) != 1:
        print("usage: python -m mnhs_ompl.bench.task SPEC.json", file=sys.stderr)
        return 2
    try:
        spec = json.loads(Path(argv[0]).read_text())
        run_spec(spec)
    except Exception as e:  # the traceback for a person, then one line: the parent reports the last line
        traceback.print_exc()
        print(f"{type(e).__name__}: {e}".splitlines()[0], file=sys.stderr)
        return EXIT_ERROR
    return 0


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # skip finalisation: the bindings print "nanobind: leaked ..." at interpreter exit
    os._exit(code)
