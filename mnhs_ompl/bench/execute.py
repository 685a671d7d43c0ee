"""One attempt of a campaign task in a child process, and the local pool of such attempts (issue 8).

``run_attempt(spec, world_blob, timeout)`` writes the task's spec and pickled world to a fresh temporary
folder, runs ``python -m mnhs_ompl.bench.task`` there and returns an ``AttemptResult``: the text of
OMPL's log when the process exited 0 with a log, else why not (the signal that killed it, its exit
status and last line, or the timeout). The log travels as text so the same function serves the local
pool and Ray workers on other machines; the parent alone writes files into the campaign's folder and
the database. This module does not import ``ompl``: a Ray worker that calls it stays light.

``LocalPool(workers)`` runs attempts in at most ``workers`` child processes at once (threads only wait
for them). Children run in their own session, so a Ctrl-C reaches the parent only; the parent then
kills them (``close(kill=True)``) instead of seeing them fail one by one.
"""
from __future__ import annotations

import json
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

TAIL_CHARS = 4000
_NOISE = ("nanobind", " - leaked")


@dataclass
class AttemptResult:
    ok: bool
    reason: str = ""  # why it failed; empty when ok
    log_text: str | None = None
    seconds: float = 0.0
    host: str = ""
    returncode: int | None = None
    output_tail: str = ""  # the end of the child's stdout + stderr


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith(_NOISE)]
    return lines[-1] if lines else ""


def describe_exit(returncode: int, output: str) -> str:
    """A one-line reason for a child's exit status: the signal's name for a crash, else the status and
    the last line it printed."""
    if returncode < 0:
        try:
            sig = signal.Signals(-returncode).name
        except ValueError:
            sig = f"signal {-returncode}"
        return f"crashed ({sig})"
    last = _last_line(output)
    return f"exit status {returncode}" + (f": {last}" if last else "")


class _Registry:
    """Live child processes, so that the parent can kill them all at once."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.procs: set[subprocess.Popen] = set()
        self.closed = False

    def add(self, proc: subprocess.Popen) -> None:
        with self.lock:
            self.procs.add(proc)
            if self.closed:
                proc.kill()

    def discard(self, proc: subprocess.Popen) -> None:
        with self.lock:
            self.procs.discard(proc)

    def kill_all(self) -> None:
        with self.lock:
            self.closed = True
            for p in self.procs:
                try:
                    p.kill()
                except OSError:
                    pass


def run_attempt(spec: dict[str, Any], world_blob: bytes, timeout: float, workdir: str | None = None,
                registry: _Registry | None = None) -> AttemptResult:
    """Run one attempt of a task (``spec`` as made by ``campaign_run.task_spec``) in a child process."""
    t0 = time.perf_counter()
    host = socket.gethostname()
    tmp = Path(tempfile.mkdtemp(prefix="mnhs-task-", dir=workdir))
    try:
        world_file = tmp / "world.pkl"
        world_file.write_bytes(world_blob)
        log = tmp / "experiment.log"
        spec_file = tmp / "spec.json"
        spec_file.write_text(json.dumps({**spec, "world_file": str(world_file), "log": str(log)}))
        out_file = tmp / "output.txt"
        with open(out_file, "w") as out:
            proc = subprocess.Popen([sys.executable, "-m", "mnhs_ompl.bench.task", str(spec_file)], cwd=tmp,
                                    stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            if registry is not None:
                registry.add(proc)
            try:
                rc = proc.wait(timeout=timeout)
                timed_out = False
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = proc.wait()
                timed_out = True
            finally:
                if registry is not None:
                    registry.discard(proc)
        output = out_file.read_text(errors="replace")[-TAIL_CHARS:]
        seconds = time.perf_counter() - t0
        if timed_out:
            why = f"timed out after {timeout:g} s (killed)"
            return AttemptResult(False, why, None, seconds, host, rc, output)
        if rc != 0:
            return AttemptResult(False, describe_exit(rc, output), None, seconds, host, rc, output)
        if not log.is_file():
            return AttemptResult(False, "exit status 0 but no log written", None, seconds, host, rc, output)
        return AttemptResult(True, "", log.read_text(), seconds, host, rc, output)
    except OSError as e:
        return AttemptResult(False, f"could not run the task: {e}", None, time.perf_counter() - t0, host)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def collect_finished(pending: dict[Any, Any], wait_some: Callable[[list[Any]], Any],
                     result_of: Callable[[Any], AttemptResult],
                     on_tick: Callable[[], None] | None) -> list[tuple[Any, AttemptResult]]:
    """Block until ``wait_some(handles)`` (waiting at most about 0.5 s a call; ``on_tick`` runs after each)
    returns finished handles; take them out of ``pending`` (handle -> key): their (key, result)."""
    done: list[Any] = []
    while not done:
        done = list(wait_some(list(pending)))
        if on_tick is not None:
            on_tick()
    return [(pending.pop(h), result_of(h)) for h in done]


def _first_done(futures: list[Future]) -> set[Future]:
    return wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)[0]


def _future_result(fut: Future) -> AttemptResult:
    try:
        return fut.result()
    except Exception as e:  # a bug in run_attempt itself must not end the campaign
        return AttemptResult(False, f"internal error: {type(e).__name__}: {e}")


class LocalPool:
    """At most ``workers`` attempts at once, each in its own child process on this machine."""

    kind = "local"

    def __init__(self, workers: int = 1, workdir: str | None = None):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.slots = workers
        self._workdir = workdir
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="mnhs-task")
        self._futures: dict[Future, Any] = {}
        self._registry = _Registry()

    def describe(self) -> str:
        return "serial (1 process)" if self.slots == 1 else f"{self.slots} local processes"

    def submit(self, key: Any, name: str, spec: dict[str, Any], world_blob: bytes, timeout: float) -> None:
        fut = self._executor.submit(run_attempt, spec, world_blob, timeout, self._workdir, self._registry)
        self._futures[fut] = key

    def pending(self) -> int:
        return len(self._futures)

    def wait(self, on_tick: Callable[[], None] | None = None) -> list[tuple[Any, AttemptResult]]:
        """Block until at least one attempt has finished; returns (key, result) of every finished one."""
        return collect_finished(self._futures, _first_done, _future_result, on_tick)

    def close(self, kill: bool = False) -> None:
        if kill:
            self._registry.kill_all()
        self._executor.shutdown(wait=True, cancel_futures=kill)
