"""One line on stderr when numba starts compiling kernels (issue 15, "the first minutes of a new user").

A fresh install has an empty numba cache: the first command compiles the kernels it uses (15-25 s of CPU
on a small machine; ``benchmarks/cold_start.py`` measures it per kernel) and would otherwise look hung.
``compile_notice()`` listens to numba's ``numba:compile`` event, which fires only on a cache miss, and on
the first one writes one complete line (so that later output, a warning or the result, is not glued to
it). With a warm cache nothing is printed.
"""
from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import IO, Iterator

MESSAGE = "mnhs: compiling the planner kernels (first run only, up to a minute)..."


@contextmanager
def compile_notice(stream: IO[str] | None = None) -> Iterator[None]:
    """Say so (one line on ``stream``, default stderr) if numba compiles anything inside the block."""
    from numba.core import event

    said = {"done": False}

    class _First(event.Listener):
        def on_start(self, ev) -> None:
            if not said["done"]:
                said["done"] = True
                out = stream if stream is not None else sys.stderr
                print(MESSAGE, file=out, flush=True)

        def on_end(self, ev) -> None:
            pass

    listener = _First()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
