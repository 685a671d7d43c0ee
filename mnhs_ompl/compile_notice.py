"""One line on stderr when numba starts compiling kernels (issue 15, "the first minutes of a new user").

A fresh install has an empty numba cache: the first command compiles the kernels it uses (15-25 s of CPU
on a small machine; ``benchmarks/cold_start.py`` measures it per kernel) and would otherwise look hung.
``compile_notice()`` listens to numba's ``numba:compile`` event, which fires only on a cache miss, and on
the first one writes one complete line (so that later output, a warning or the result, is not glued to
it). On a terminal the line then counts the kernels compiled and the seconds spent, rewritten in place
at most twice a second and ended when the block ends. With a warm cache nothing is printed.
"""
from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import IO, Iterator

MESSAGE = "mnhs: compiling the planner kernels (first run only, up to a minute)..."


@contextmanager
def compile_notice(stream: IO[str] | None = None) -> Iterator[None]:
    """Say so (one line on ``stream``, default stderr) if numba compiles anything inside the block."""
    from numba.core import event

    out = stream if stream is not None else sys.stderr
    try:
        tty = out.isatty()
    except (AttributeError, ValueError):
        tty = False
    said = {"n": 0, "t0": 0.0, "shown": 0.0}

    def line(end: str) -> None:
        dt = time.perf_counter() - said["t0"]
        out.write(f"\r{MESSAGE} {said['n']} kernels, {dt:.0f} s{end}")
        out.flush()

    class _First(event.Listener):
        def on_start(self, ev) -> None:
            said["n"] += 1
            now = time.perf_counter()
            if said["n"] == 1:
                said["t0"] = said["shown"] = now
                out.write(MESSAGE if tty else MESSAGE + "\n")
                out.flush()
            elif tty and now - said["shown"] >= 0.5:
                said["shown"] = now
                line("")

        def on_end(self, ev) -> None:
            pass

    listener = _First()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
        if tty and said["n"]:
            line("\n")
