"""Test-only planners that crash their task's process (issue 8: "a task that crashes is reported").

A campaign admits them only when the environment variable ``MNHS_BENCH_TEST_PLANNERS=1`` is set in the
process that reads the campaign; the task spec then carries them to the worker like any planner. They
plan as grid A* (``GridAStar``) except where they crash, the way a binding that segfaults would:

- ``_abort``: ``os.abort()`` (SIGABRT) in the second run of every attempt (the first when runs = 1),
  so the first run's results exist only in the dead process and must not reach the database;
- ``_abort_once``: the same, on the first attempt of its task only; the retry succeeds;
- ``_segv``: raises SIGSEGV in its process in the second run of every attempt.

Core dumps are switched off before crashing so no core file is left behind.
"""
from __future__ import annotations

import os
import signal
from typing import Any

NAMES = {"_abort": "TestAbort", "_abort_once": "TestAbortOnce", "_segv": "TestSegv"}

#: the running task's attempt number (1 = first) and runs per planner; set by ``mnhs_ompl.bench.task``
CONTEXT = {"attempt": 1, "runs": 2}


def is_test_planner(name: str) -> bool:
    return name.strip().lower() in NAMES


def log_name(key: str) -> str:
    return NAMES[key]


def _crash(kind: str) -> None:
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    except (ImportError, ValueError, OSError):
        pass
    if kind == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
    os.abort()


def make_test_planner(key: str, si: Any, world: Any, settings: dict[str, Any],
                      name: str | None = None) -> Any:
    import ompl.base as ob

    from mnhs_ompl.ompl_bridge.planner import GridAStar

    class _Crashing(GridAStar):
        def __init__(self, *a: Any, **kw: Any) -> None:
            super().__init__(*a, **kw)
            self.solves = 0

        def solve(self, ptc: Any) -> ob.PlannerStatus:
            self.solves += 1
            at_run = min(2, CONTEXT["runs"])
            crash_now = self.solves >= at_run and (key != "_abort_once" or CONTEXT["attempt"] == 1)
            if crash_now:
                _crash("segv" if key == "_segv" else "abort")
            return super().solve(ptc)

    return _Crashing(si, world=world, name=name or NAMES[key], **settings)
