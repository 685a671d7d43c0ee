"""Compile the path kernels in a second process on a cold numba cache (issue 15, "the first minutes of a
new user").

A fresh install compiles every kernel the first command reaches, one after another in one process
(numba holds a global compiler lock, so threads do not help). HMNHS's kernels fall into two groups that
do not call each other: the search (component map, route, local A*) and the path geometry run after
it (funnel, line-of-sight shortcut, tightening, the exact segment test: about a third of the compile
time). On a cold cache ``start_path_kernels()`` starts a child process that compiles the second group
into the shared on-disk cache while this process compiles the first; by the time this process's
warm-up reaches the path geometry it loads it from the cache (on a busy machine it may still compile
some of it itself: the same code, only less time saved). ``finish()`` ends the child once the warm-up
is done, so that it never competes with a timed query. With a warm cache nothing is started.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

_child: dict = {"checked": False, "p": None}


def _path_kernels() -> list:
    from mnhs_ompl import _pathgeom as G
    from mnhs_ompl.hierarchy import _anyangle as A

    # what a query calls (shortcut_forward runs inside final_path and shortcut_forward_part)
    return [A.final_path, A.chain_portals, A.chain_portals_part, A.funnel, A.funnel_start, A.funnel_part,
            A.shortcut_forward_part, G.tighten, G.polyline_free]


def _cold(kernels: list) -> bool:
    """True when a kernel's cache index is missing (numba's own file layout; unknown layout: not cold)."""
    try:
        return any(not os.path.exists(k._cache._cache_file._index_path) for k in kernels)
    except AttributeError:
        return False


def start_path_kernels() -> None:
    """On a cold cache, start compiling the path kernels in a child process (once per process)."""
    if _child["checked"]:
        return
    _child["checked"] = True
    if os.environ.get("MNHS_COMPILE_CHILD") or not _cold(_path_kernels()):
        return
    env = dict(os.environ, MNHS_COMPILE_CHILD="1")
    try:
        _child["p"] = subprocess.Popen([sys.executable, "-c", "from mnhs_ompl.parallel_compile import _compile;"
                                        " _compile()"], env=env, stdin=subprocess.DEVNULL,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:  # no child process here: this process compiles everything, as before
        _child["p"] = None


def finish() -> None:
    """End the child (if it still runs, this process has compiled what it had left)."""
    p = _child["p"]
    if p is not None and p.poll() is None:
        p.terminate()
        p.wait()


def _compile() -> None:
    """The child: run the path geometry of the components engine on a short cell path, fused (a path up
    to ``FUSED_CELLS``) and step by step (longer paths), as a query runs it, so the argument types and so
    the compiled specialisations are the query's."""
    from mnhs_ompl.cspace import CSpaceGrid
    from mnhs_ompl.hierarchy.corridor import _any_angle, warm_up_steps
    from mnhs_ompl.pathgeom import polyline_free

    b = np.zeros((3, 4), bool)
    b[1, 1] = True
    flat = np.array([0, 1, 2, 6, 10], np.int32)  # round the blocked cell (1, 1)
    raw = np.stack([flat % 4, flat // 4], 1) + 0.5
    _any_angle(CSpaceGrid(b), flat, (0.5, 0.5), (2.5, 2.5), raw, True, 32, 2, lambda: False)
    warm_up_steps()
    polyline_free(b, raw)  # the whole-path check of a short path (the steps check long ones in slices)
