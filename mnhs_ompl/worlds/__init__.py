"""World loading: one entry point for every supported source (issue 2).

``load_world(spec)`` accepts a bundled world name (``mnhs worlds`` lists them) or a path to
- a YAML world (``.yaml``/``.yml``; a ROS map_server YAML when it has an ``image`` key),
- an occupancy image (``.png``/``.pgm``; black = obstacle),
- a Moving AI map (``.map``) or scenario (``.map.scen``; the map beside it, start/goal of the query).
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World
from mnhs_ompl.worlds.yaml_world import parse_world, world_to_yaml
from mnhs_ompl.yamlio import read_yaml

__all__ = ["World", "Pose", "Robot", "Obstacle", "WorldError", "load_world", "bundled_worlds",
           "bundled_world_path", "parse_world", "world_to_yaml"]

_WORLD_SUFFIXES = (".yaml", ".yml", ".png", ".pgm", ".map")


def _bundle_dir() -> Path:
    # the top-level folder worlds/ is the package ``worlds``, installed or in a source checkout alike
    return Path(str(resources.files("worlds")))


def bundled_worlds() -> list[str]:
    """Names of the worlds shipped with the package, sorted."""
    d = _bundle_dir()
    return sorted(p.stem for p in d.iterdir() if p.suffix in (".yaml", ".yml") and not p.name.startswith("_"))


def bundled_world_path(name: str) -> Path:
    d = _bundle_dir()
    for suf in (".yaml", ".yml"):
        p = d / f"{name}{suf}"
        if p.is_file():
            return p
    raise WorldError(name, None, name, f"no such world file and no bundled world of that name "
                                       f"(bundled: {', '.join(bundled_worlds())})")


def load_world(spec: str | Path, *, query: int | None = None) -> World:
    """Load a world from a bundled name or a file path. ``query`` selects a Moving AI scenario line
    (default 0); given for any other world it is an error, not silently ignored."""
    p = Path(spec)
    name = str(spec)
    if not p.exists():
        if p.suffix.lower() in _WORLD_SUFFIXES or name.endswith(".scen") or "/" in name:
            raise WorldError(p, None, name, "file not found")
        p = bundled_world_path(name)
    if p.is_dir():
        raise WorldError(p, None, name, "is a directory, not a world file")
    low = p.name.lower()
    if low.endswith(".scen"):
        from mnhs_ompl.worlds.movingai import load_movingai_scenario_world

        return load_movingai_scenario_world(p, query=query or 0)
    if low.endswith(".map"):
        from mnhs_ompl.worlds.movingai import load_movingai_world

        return load_movingai_world(p, query=query or 0)
    if query is not None:
        raise WorldError(p, "query", query, "a query selects a line of a Moving AI scenario; this is not a "
                                            "Moving AI world (.map / .map.scen)")
    if low.endswith((".png", ".pgm")):
        from mnhs_ompl.worlds.image_world import load_image_world

        return load_image_world(p)
    if low.endswith((".yaml", ".yml")):
        _, data = read_yaml(p, WorldError)
        if isinstance(data, dict) and "image" in data:  # a ROS map_server map
            from mnhs_ompl.worlds.ros_map import load_ros_map

            return load_ros_map(p, data)
        return parse_world(data, p)
    raise WorldError(p, None, p.suffix, "unknown world file type (expected .yaml, .png, .pgm, .map, .scen)")
