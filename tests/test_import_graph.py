"""The import graph of the installed packages (``mnhs_ompl``, ``sim``, ``worlds``) has no cycle and no
upward arrow (issue 14; the layout in the README).

The graph is read from the source with ``ast``: every ``import`` and ``from ... import`` anywhere in a
module (also inside functions and ``if TYPE_CHECKING:`` blocks, since a deferred import is still a
dependency), resolved to the most specific module of the three packages it names. Importing a
submodule is an edge to that submodule only, not to its parent package's ``__init__``.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mnhs_ompl", "sim", "worlds")
#: the map and search core (paper sections 2-5): tested without OMPL, pybullet, fcl or the world loaders
CORE = ("mnhs_ompl.cspace", "mnhs_ompl.cells", "mnhs_ompl.search", "mnhs_ompl.hierarchy",
        "mnhs_ompl.pathgeom", "mnhs_ompl._pathgeom")
#: what the core may never reach, directly or through another module of the package
FORBIDDEN = ("mnhs_ompl.worlds", "worlds", "sim", "ompl", "pybullet", "fcl")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if "__pycache__" in parts:
                continue
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = f
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> tuple[set[str], set[str]]:
    """(modules of the three packages, other top-level packages) that ``name`` imports."""
    is_pkg = path.name == "__init__.py"
    inside, outside = set(), set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - (node.level - 1)]
                base = ".".join(pkg + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        for t in targets:
            if t.split(".")[0] not in PACKAGES:
                outside.add(t.split(".")[0])
                continue
            while t not in modules and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in modules and t != name:
                inside.add(t)
    return inside, outside


def _graph():
    modules = _modules()
    edges, external = {}, {}
    for name, path in modules.items():
        edges[name], external[name] = _imports(name, path, modules)
    return edges, external


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def _in(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_the_graph_is_read():
    edges, external = _graph()
    assert "mnhs_ompl.cspace" in edges["mnhs_ompl.worlds.raster"]  # the rasteriser builds the grid
    assert "mnhs_ompl.worlds.raster" in edges["mnhs_ompl.worlds.model"]  # World.cspace asks it
    assert "fcl" in external["mnhs_ompl.collision"] and "ompl" in external["mnhs_ompl.ompl_bridge.spaces"]
    assert "pybullet" in external["sim._pb"]


def test_no_import_cycle():
    edges, _ = _graph()
    assert _cycles(edges) == []


def test_the_core_never_reaches_worlds_ompl_pybullet_or_fcl():
    edges, external = _graph()
    bad = []
    for start in (m for m in edges if _in(m, CORE)):
        seen, todo = {start}, [start]
        while todo:
            m = todo.pop()
            for dep in sorted(edges[m] | external[m]):
                if _in(dep, FORBIDDEN):
                    bad.append(f"{start} reaches {dep} (through {m})")
            for dep in edges[m] - seen:
                seen.add(dep)
                todo.append(dep)
    assert not bad, "\n".join(bad)


def test_the_cspace_grid_needs_numpy_only():
    edges, external = _graph()
    assert edges["mnhs_ompl.cspace"] <= {"mnhs_ompl.errors"}
    assert external["mnhs_ompl.cspace"] <= {"__future__", "dataclasses", "math", "typing", "numpy"}


def test_only_the_adapter_imports_ompl_and_only_sim_imports_pybullet():
    _, external = _graph()
    assert {m for m, ext in external.items() if "ompl" in ext} <= {
        m for m in external if _in(m, ("mnhs_ompl.ompl_bridge", "mnhs_ompl.bench"))}
    assert {m for m, ext in external.items() if "pybullet" in ext} <= {m for m in external if _in(m, ("sim",))}
