"""numba's cache of the kernels, compiled when the wheel is built (issue 15, "the first minutes of a new
user": a cold first command spent ~27 s of CPU compiling).

``setup.py`` runs ``precompile()`` on the package it is about to put in the wheel: every grid planner's
warm-up and the few kernels a first command runs outside it (``_outside_queries``), so the cache holds
exactly the specialisations a command loads, in ``__pycache__`` beside each kernel module, where numba
looks first. numba keys each entry on a hash of the source file, its own
version and the CPU, so the cache survives ``pip install`` and is ignored elsewhere. It does not key on
NumPy, whose version changes numba's typing of mixed scalar arithmetic (NumPy 2's promotion rules), so
``precompile()`` writes the NumPy version beside the cache and ``check()`` (at ``import mnhs_ompl``) drops
the shipped index files when another NumPy runs: the kernels then compile on first use, as without a
shipped cache.
"""
from __future__ import annotations

import importlib
import json
import sys
import types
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
        _outside_queries()
        return
    warm_up()
    _outside_queries()
    STAMP.parent.mkdir(exist_ok=True)
    STAMP.write_text(json.dumps({"numpy": _numpy()}))


def _outside_queries() -> None:
    """The kernels a first command runs outside ``warm_up``: the box merge of a grid-sourced world (a
    Moving AI or image map: ``mnhs movingai``, ``mnhs plan x.map``) and the outline walk of a user
    checker's lazy grid (an OMPL user's first HMNHS solve), on tiny inputs of the same types."""
    _kernel_package("mnhs_ompl.worlds")
    from mnhs_ompl.worlds._merge import greedy_rectangles

    b = np.zeros((4, 4), np.bool_)
    b[1:3, 1] = True
    greedy_rectangles(b)
    _kernel_package("mnhs_ompl.ompl_bridge")
    from mnhs_ompl.ompl_bridge.lazygrid import LazyValidityGrid

    g = LazyValidityGrid(lambda x, y, a: not (6.0 <= x <= 8.0 and y <= 12.0), (0.0, 0.0, 16.0, 16.0), resolution=1.0,
                         samples=4)
    g.ensure_corridor(np.array([[1.5, 1.5], [14.5, 1.5]]), margin=0, trace_radius=8)


def _kernel_package(name: str) -> None:
    """Import the subpackage ``name``, or, where its ``__init__`` needs what the wheel's build environment
    lacks (shapely, ompl; it holds numba and NumPy), put a bare package over its folder (as setup.py does
    for mnhs_ompl), so that its kernel modules, which need numba and NumPy only, import."""
    try:
        importlib.import_module(name)
    except ImportError:
        bare = types.ModuleType(name)
        bare.__path__ = [str(PACKAGE.joinpath(*name.split(".")[1:]))]
        sys.modules[name] = bare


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
