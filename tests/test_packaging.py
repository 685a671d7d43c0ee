"""The wheel holds exactly the three source folders, every file in them, under the folders' own names
(issue 14, "Packaging without indirection").

pyproject finds the packages with one rule (``mnhs_ompl*``, ``sim*``, ``worlds*``) and ships data files
by type; nothing lists packages or files by hand. This test builds the wheel from a copy of the source
and compares it with the source folders, so a file the rules would leave out (a new data type, a
folder without ``__init__.py``) fails here, not on a user's machine.

The wheel also carries numba's cache of the kernels, compiled by setup.py while it is built (issue 15, the
cold first command): the installed copy plans without compiling anything, in ``mnhs plan``, ``mnhs
movingai`` and an OMPL user's first HMNHS solve.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("mnhs_ompl", "sim", "worlds")
#: what setup.py adds: numba's cache index and data files and the NumPy they were compiled beside
CACHE_SUFFIXES = (".nbi", ".nbc", "kernels-built-with.json")


def _source_files() -> set[str]:
    out = set()
    for folder in FOLDERS:
        for f in (ROOT / folder).rglob("*"):
            rel = f.relative_to(ROOT)
            if f.is_file() and "__pycache__" not in rel.parts and f.suffix != ".pyc" \
                    and not any(p.startswith(".") for p in rel.parts):
                out.add(rel.as_posix())
    return out


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for folder in FOLDERS:
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = out.glob("*.whl")
    return whl


@pytest.fixture(scope="module")
def wheel_names(wheel) -> set[str]:
    with zipfile.ZipFile(wheel) as z:
        return {n for n in z.namelist() if not n.endswith(CACHE_SUFFIXES)}


def test_every_source_file_is_in_the_wheel(wheel_names):
    missing = sorted(_source_files() - wheel_names)
    assert not missing, f"not installed by pyproject's package rules: {missing}"


def test_the_wheel_holds_only_the_three_folders(wheel_names):
    tops = {n.split("/", 1)[0] for n in wheel_names}
    assert {t for t in tops if not t.endswith(".dist-info")} == set(FOLDERS)
    extra = sorted(n for n in wheel_names if n.split("/", 1)[0] in FOLDERS and n not in _source_files())
    assert not extra, f"in the wheel but not in the source folders: {extra}"


def test_bundled_data_is_in_the_wheel(wheel_names):
    # the files the package reads at run time, found through importlib.resources
    assert "sim/robot.urdf" in wheel_names
    assert {"worlds/small.yaml", "worlds/maze.yaml", "worlds/README.md"} <= wheel_names
    assert "mnhs_ompl/bench/campaigns/five_worlds.yaml" in wheel_names


def test_bundled_worlds_are_found_through_the_package():
    from mnhs_ompl.worlds import bundled_world_path, bundled_worlds

    names = bundled_worlds()
    assert {"small", "maze", "free", "single", "scatter", "scalability"} <= set(names)
    assert bundled_world_path("small").parent.name == "worlds"


#: what a new user runs first besides ``mnhs plan`` (whose warm_up the probe runs), each reaching kernels
#: outside warm_up (kernel_cache._outside_queries): ``mnhs movingai`` (a grid-sourced world's box merge)
#: and an OMPL user's HMNHS solve with a Python checker (the lazy grid's outline walk)
FIRST_COMMANDS = f"""
import contextlib, io
from mnhs_ompl.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    main(["movingai", {str(ROOT / "tests" / "data" / "AR0500SR.map.scen")!r}, "--limit", "2"])
import ompl.base as ob, ompl.geometric as og
from mnhs_ompl.ompl_bridge import HMNHS, set_ompl_log_level
set_ompl_log_level("warn")
space = ob.SE2StateSpace()
b = ob.RealVectorBounds(2)
b.setLow(0.0)
b.setHigh(50.0)
space.setBounds(b)
ss = og.SimpleSetup(space)
ss.setStateValidityChecker(lambda s: not (20.0 <= s.getX() <= 24.0 and s.getY() <= 40.0))
start, goal = space.allocState(), space.allocState()
start.setXY(5.0, 5.0)
goal.setXY(45.0, 5.0)
ss.setStartAndGoalStates(start, goal, 0.5)
ss.setPlanner(HMNHS(ss.getSpaceInformation()))
ss.solve(2.0)
"""


def test_the_wheel_carries_the_kernel_cache_and_its_install_compiles_nothing(wheel, tmp_path):
    with zipfile.ZipFile(wheel) as z:
        cached = [n for n in z.namelist() if n.endswith(CACHE_SUFFIXES)]
    assert all("/__pycache__/" in n for n in cached), cached
    assert any(n.startswith("mnhs_ompl/hierarchy/__pycache__/_corridor.") for n in cached), cached
    site = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site),
                        str(wheel)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    stamp = site / "mnhs_ompl" / "__pycache__" / "kernels-built-with.json"
    built = json.loads(stamp.read_text())["numpy"]
    probe = ("import mnhs_ompl, numba.core.event as ev\n"
             "n = []\n"
             "class L(ev.Listener):\n"
             "    def on_start(self, e): n.append(e.data['dispatcher'].py_func.__qualname__)\n"
             "    def on_end(self, e): pass\n"
             "ev.register('numba:compile', L())\n"
             "from mnhs_ompl.planning import warm_up\n"
             "warm_up()\n"
             f"{FIRST_COMMANDS}\n"
             "print('RESULT', mnhs_ompl.__file__, len(n), sorted(set(n)))\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(site)
    indexes = len(list(site.rglob("*.nbi")))
    r = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    where, count, names = r.stdout.split("RESULT ")[-1].split(" ", 2)
    assert Path(where).is_relative_to(site), where  # the installed copy, not this checkout
    if built == ".".join(np.__version__.split(".")[:2]):  # CI: the build's NumPy is the one installed
        assert count == "0", f"compiled after install: {names}"
    else:  # the build environment's NumPy is not this one's: the shipped cache is dropped, then compiled anew
        assert not stamp.exists() and int(count) > 0, (built, np.__version__, count)
    assert indexes > 0
