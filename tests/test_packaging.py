"""pyproject's explicit package list matches the source tree (issue 2, "Package and commands").

``packages`` is listed by hand because ``sim/`` and ``worlds/`` install under other import names
(``mnhs_sim``, ``mnhs_worlds``): a forgotten subpackage would be missing from a wheel, and a listed one
that does not exist makes ``pip install .`` fail on a fresh clone.
"""

from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: pytest depends on tomli there
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def _config():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _tree_packages():
    """Import name of every directory with an ``__init__.py`` under the mapped source folders."""
    found = {}
    for name, folder in _config()["package-dir"].items():
        base = ROOT / folder
        for init in sorted(base.rglob("__init__.py")):
            rel = init.parent.relative_to(base)
            if any(part.startswith(".") or part == "__pycache__" for part in rel.parts):
                continue
            found[".".join((name, *rel.parts))] = init.parent
    return found


def test_package_dir_maps_the_three_folders():
    assert _config()["package-dir"] == {"mnhs_ompl": "mnhs_ompl", "mnhs_sim": "sim", "mnhs_worlds": "worlds"}


def test_every_source_package_is_listed():
    listed = set(_config()["packages"])
    missing = sorted(set(_tree_packages()) - listed)
    assert not missing, f"add to [tool.setuptools] packages in pyproject.toml: {missing}"


def test_every_listed_package_exists():
    tree = _tree_packages()
    absent = sorted(p for p in _config()["packages"] if p not in tree)
    assert not absent, f"listed in pyproject.toml but no <dir>/__init__.py in the tree: {absent}"


def test_bundled_world_files_are_package_data():
    patterns = _config()["package-data"]["mnhs_worlds"]
    for f in (ROOT / "worlds").iterdir():
        if f.is_file() and f.name != "__init__.py" and not f.name.endswith(".pyc"):
            assert any(f.match(p) for p in patterns), f"{f.name} would not be installed"


def test_bundled_campaign_files_are_package_data():
    patterns = _config()["package-data"]["mnhs_ompl.bench"]
    files = sorted((ROOT / "mnhs_ompl" / "bench" / "campaigns").iterdir())
    assert [f.name for f in files] == ["chunk_sweep.yaml", "five_worlds.yaml"]
    for f in files:
        rel = f.relative_to(ROOT / "mnhs_ompl" / "bench")
        assert any(rel.match(p) for p in patterns), f"{rel} would not be installed"
