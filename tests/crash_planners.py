"""Planner factories that crash their task's process (issue 8: "a task that crashes is reported").

Campaigns in the tests name them as ``factory: crash_planners:abort_once`` (this folder on the Python path
of the campaign's processes: ``PYTHONPATH``). They plan as grid A* (``GridAStar``) except where they crash,
the way a binding that segfaults would:

- ``abort``: ``os.abort()`` (SIGABRT) in the second run of every attempt (the first when runs = 1), so
  the first run's results exist only in the dead process and must not reach the database;
- ``abort_once``: the same, on the first attempt of its task only; the retry succeeds;
- ``segv``: raises SIGSEGV in its process in the second run of every attempt.

Core dumps are switched off before crashing so no core file is left behind.
"""
from __future__ import annotations

import os
import signal
from typing import Any


def _crash(kind: str) -> None:
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    except (ImportError, ValueError, OSError):
        pass
    if kind == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
    os.abort()


def _crashing(kind: str, once: bool, default_name: str):
    def factory(si: Any, world: Any, settings: dict[str, Any], name: str | None = None, *, attempt: int = 1,
                runs: int = 1) -> Any:
        from mnhs_ompl.ompl_bridge.grid_planners import GridAStar

        class Crashing(GridAStar):
            def __init__(self, *a: Any, **kw: Any) -> None:
                super().__init__(*a, **kw)
                self.solves = 0

            def solve(self, ptc: Any) -> Any:
                self.solves += 1
                if self.solves >= min(2, runs) and (not once or attempt == 1):
                    _crash(kind)
                return super().solve(ptc)

        return Crashing(si, world=world, name=name or default_name, **settings)

    return factory


abort = _crashing("abort", False, "TestAbort")
abort_once = _crashing("abort", True, "TestAbortOnce")
segv = _crashing("segv", False, "TestSegv")
