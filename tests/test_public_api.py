"""The public surface (``mnhs_ompl.__all__``) is exactly what the package offers.

"Public" means: a name in the ``mnhs_ompl`` namespace that does not start with ``_`` and is a class or a
function defined inside the package (its ``__module__`` is ``mnhs_ompl`` or a submodule). Submodules and
names imported from elsewhere (numpy, typing, ...) are not public names of the package. Every name in
``__all__`` must exist (lazily provided names included), and so must every name in the ``__all__`` of each
submodule that declares one.
"""

import importlib
import inspect
import pkgutil

import mnhs_ompl


def _defined_here(obj) -> bool:
    mod = getattr(obj, "__module__", None) or ""
    return (inspect.isclass(obj) or inspect.isfunction(obj)) and (
        mod == "mnhs_ompl" or mod.startswith("mnhs_ompl.")
    )


def test_every_name_in_all_exists():
    assert len(set(mnhs_ompl.__all__)) == len(mnhs_ompl.__all__), "duplicates in __all__"
    missing = [n for n in mnhs_ompl.__all__ if not hasattr(mnhs_ompl, n)]
    assert not missing


def test_nothing_public_is_missing_from_all():
    public = {n for n, v in vars(mnhs_ompl).items() if not n.startswith("_") and _defined_here(v)}
    assert public - set(mnhs_ompl.__all__) == set()
    assert "__version__" in mnhs_ompl.__all__ and isinstance(mnhs_ompl.__version__, str)


def test_core_names_are_public():
    for name in (
        "World",
        "Pose",
        "Robot",
        "Obstacle",
        "load_world",
        "bundled_worlds",
        "CSpaceGrid",
        "CellMap",
        "WorldError",
        "MnhsError",
    ):
        assert name in mnhs_ompl.__all__


def test_submodule_all_lists_exist():
    bad = []
    for info in pkgutil.walk_packages(mnhs_ompl.__path__, "mnhs_ompl."):
        if info.name.rsplit(".", 1)[-1] == "__main__":
            continue
        mod = importlib.import_module(info.name)
        for n in getattr(mod, "__all__", ()):
            if not hasattr(mod, n):
                bad.append(f"{info.name}.{n}")
    assert not bad


def test_core_imports_without_ompl_or_pybullet():
    """Only the OMPL adapter imports ompl and only sim imports pybullet (design rule)."""
    import subprocess
    import sys

    code = ("import sys, mnhs_ompl, mnhs_ompl.hierarchy, mnhs_ompl.search, mnhs_ompl.cells, "
            "mnhs_ompl.planning, mnhs_ompl.pathgeom; "
            "bad = [m for m in ('ompl', 'pybullet', 'fcl') if m in sys.modules]; print(bad); "
            "sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_ompl_planners_are_reachable_lazily():
    import ompl.base  # noqa: F401

    assert mnhs_ompl.HMNHS.__name__ == "HMNHS"
