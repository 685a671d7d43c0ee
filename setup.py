"""Build hook: the wheel carries numba's cache of the grid planners' kernels (issue 15, "the first minutes
of a new user").

Everything else about the package is in pyproject.toml. A fresh install used to spend its first command
compiling ~50 kernel specialisations (27 s of CPU on the 2-core machine). numba (>= 0.59) keys its cache on
a hash of each source file's bytes, the numba version and the CPU, not on the file's path or mtime, so a
cache compiled here from the very files the wheel installs stays valid after ``pip install`` on the
machine that built the wheel (``pip install .`` builds it locally). After setuptools copies the sources,
this compiles them in a child process (``mnhs_ompl.kernel_cache.precompile``: every grid planner's
warm-up) into ``__pycache__`` beside them, which the wheel then ships. A wheel installed on another CPU
or beside another numba misses the cache and compiles on its first command, as before; a different
NumPy is caught by ``mnhs_ompl.kernel_cache``. Any failure here only leaves the cache out.
``MNHS_PRECOMPILE=0`` skips it (tests/test_packaging.py builds wheels that way).
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

# the build environment holds numba and NumPy, not the runtime dependencies (shapely, ...) that
# mnhs_ompl/__init__.py imports: a bare package module lets the core's kernels import without it
_COMPILE = r"""
import sys, types
pkg = types.ModuleType("mnhs_ompl")
pkg.__path__ = [sys.argv[1]]
sys.modules["mnhs_ompl"] = pkg
from mnhs_ompl.kernel_cache import precompile
precompile(sys.argv[2])
"""


class BuildPyWithKernels(build_py):
    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False) or os.environ.get("MNHS_PRECOMPILE", "1") == "0":
            return
        pkg = Path(self.build_lib).resolve() / "mnhs_ompl"
        for old in [*pkg.rglob("*.nbi"), *pkg.rglob("*.nbc")]:  # an earlier build's entries
            old.unlink()
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the in-tree cache
        # pip's isolated build environment reaches the child through PYTHONPATH: keep it, in front ours
        env["PYTHONPATH"] = os.pathsep.join([str(pkg.parent), *filter(None, [env.get("PYTHONPATH")])])
        env["MNHS_COMPILE_CHILD"] = "1"
        t0 = time.perf_counter()
        why: list[str] = []
        try:
            for groups in (("search", "paths"), ("all",)):  # two processes at once, then one to complete
                runs = []
                for g in groups:
                    err = tempfile.TemporaryFile("w+")
                    runs.append((subprocess.Popen([sys.executable, "-c", _COMPILE, str(pkg), g], env=env,
                                                  stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                                  stderr=err), err))
                for proc, err in runs:
                    if proc.wait():
                        err.seek(0)
                        why += err.read().strip().splitlines()[-1:] or [f"exit {proc.returncode}"]
                    err.close()
        except OSError as e:
            why = [str(e)]
        if why:  # what did compile is cached and valid; the first command compiles the rest
            print(f"mnhs-ompl: kernels not (all) precompiled ({why[0]}); the first command compiles them",
                  file=sys.stderr)
        else:
            print(f"mnhs-ompl: kernels precompiled in {time.perf_counter() - t0:.1f} s", file=sys.stderr)


setup(cmdclass={"build_py": BuildPyWithKernels})
