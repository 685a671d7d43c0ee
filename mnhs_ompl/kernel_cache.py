"""numba's cache of the kernels, compiled when the wheel is built (issue 15, "the first minutes of a new
user": a cold first command spent ~27 s of CPU compiling).

``setup.py`` runs ``precompile()`` on the package it is about to put in the wheel: every grid planner's
warm-up, so the cache holds exactly the specialisations a query loads, in ``__pycache__`` beside each
kernel module, where numba looks first. numba keys each entry on a hash of the source file, its own
version and the CPU, so the cache survives ``pip install`` and is ignored elsewhere. It does not key on
NumPy, whose version changes numba's typing of mixed scalar arithmetic (NumPy 2's promotion rules), so
``precompile()`` writes the NumPy version beside the cache and ``check()`` (at ``import mnhs_ompl``) drops
the shipped index files when another NumPy runs: the kernels then compile on first use, as without a
shipped cache.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

PACKAGE = Path(__file__).resolve().parent
STAMP = PACKAGE / "__pycache__" / "kernels-built-with.json"


def _numpy() -> str:
    return ".".join(np.__version__.split(".")[:2])


#: what ``precompile(group)`` compiles: two groups that share few kernels, for two processes at once
#: (numba compiles one kernel at a time per process), then "all", which loads them and compiles what
#: a lost race between the two left out (each rewrites a kernel's whole index file)
GROUPS = ("search", "paths", "all")


def precompile(group: str = "all") -> None:
    """Compile (or load) the grid planners' kernels into numba's cache; "all" notes the NumPy used."""
    from mnhs_ompl.planning import warm_up

    if group == "search":  # HMNHS's component map, route and local A*
        warm_up(("hmnhs",))
        return
    if group == "paths":  # HMNHS's path geometry (parallel_compile's set), unit-grid A* and flat MNHS
        from mnhs_ompl.parallel_compile import _compile

        _compile()
        warm_up(("astar", "mnhs"))
        return
    warm_up()
    STAMP.parent.mkdir(exist_ok=True)
    STAMP.write_text(json.dumps({"numpy": _numpy()}))


def check() -> None:
    """Drop a shipped cache compiled beside another NumPy (one ``stat`` when there is none)."""
    if not STAMP.exists():
        return
    try:
        same = json.loads(STAMP.read_text()).get("numpy") == _numpy()
    except (OSError, ValueError, AttributeError):
        same = False
    if same:
        return
    try:
        for index in PACKAGE.rglob("*.nbi"):
            index.unlink()
        STAMP.unlink()
    except OSError:  # a read-only install: numba cannot use the in-tree cache there either
        pass
