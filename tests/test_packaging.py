"""The wheel holds exactly the three source folders, every file in them, under the folders' own names
(issue 14, "Packaging without indirection").

pyproject finds the packages with one rule (``mnhs_ompl*``, ``sim*``, ``worlds*``) and ships data files
by type; nothing lists packages or files by hand. This test builds the wheel from a copy of the source
and compares it with the source folders, so a file the rules would leave out (a new data type, a
folder without ``__init__.py``) fails here, not on a user's machine.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("mnhs_ompl", "sim", "worlds")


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
def wheel_names(tmp_path_factory) -> set[str]:
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for folder in FOLDERS:
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = out.glob("*.whl")
    with zipfile.ZipFile(whl) as z:
        return set(z.namelist())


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
