"""Moving AI grid benchmark maps (``.map``) and scenarios (``.map.scen``) (issue 2, "Worlds").

Format (N. Sturtevant, "Benchmarks for Grid-Based Pathfinding", 2012; see ``worlds/README.md``): a header
``type octile`` / ``height H`` / ``width W`` / ``map``, then H rows of W characters, row 0 first.
Passable: ``.``, ``G``, ``S``; anything else is blocked. A scenario file starts with ``version 1`` and
has one query per line, 9 tab-separated fields: bucket, map, width, height, start x, start y, goal x,
goal y, optimal length (x = column, y = row).

Moving AI worlds keep the benchmark's own frame: one unit per cell (``resolution = 1``, origin 0),
``y = row`` with row 0 the first map line (no flip), a point agent (robot radius 0, clearance 0: the
C-space is the map itself) and no wall around the map (``walled=False``). Start and goal are cell centres
``(x + 0.5, y + 0.5)``. Obstacles are the merged blocked cells (``worlds.merge``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mnhs_ompl.errors import WorldError
from mnhs_ompl.filenames import special_file
from mnhs_ompl.worlds.fields import MAX_CELLS_PER_SIDE, check_grid_size
from mnhs_ompl.worlds.gridworld import make_grid_world
from mnhs_ompl.worlds.model import Pose, Robot, World

__all__ = [
    "Query",
    "read_map",
    "read_scenario",
    "load_movingai_world",
    "load_movingai_scenario_world",
    "PASSABLE",
]

PASSABLE = frozenset(".GS")
#: every terrain character of the format: passable ``.`` ``G`` ``S``; out of bounds ``@`` ``O``, trees
#: ``T``, water ``W``. Any other character is an input error, not silently an obstacle
TERRAIN = frozenset(".G@OTSW")


@dataclass(frozen=True)
class Query:
    """One scenario line: cells ``start``/``goal`` as ``(x, y)`` = (column, row)."""

    bucket: int
    map: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float
    line: int = 0


def _read_text(path: Path, what: str) -> list[str]:
    special = special_file(path)
    if special:
        raise WorldError(path, None, str(path), f"{what} file {special}")
    try:
        return path.read_text(encoding="ascii", errors="strict").splitlines()
    except FileNotFoundError:
        raise WorldError(path, None, str(path), f"{what} file not found") from None
    except UnicodeDecodeError as e:
        raise WorldError(
            path,
            None,
            str(path),
            f"not an ASCII text {what} file (byte {e.object[e.start]:#04x} at offset {e.start})",
        ) from None
    except OSError as e:
        raise WorldError(path, None, str(path), f"cannot read {what} file: {e.strerror or e}") from None


def read_map(path: str | Path) -> np.ndarray:
    """A ``.map`` file as ``blocked[row, col]`` (bool; row 0 = first map line)."""
    path = Path(path)
    lines = _read_text(path, "map")
    header: dict[str, str] = {}
    i = 0
    while True:
        if i >= len(lines):
            raise WorldError(path, "map", None, "header has no 'map' line before the end of the file")
        raw = lines[i].strip()
        i += 1
        if not raw:
            continue
        if raw == "map":
            break
        parts = raw.split()
        if len(parts) != 2 or parts[0] not in ("type", "height", "width"):
            raise WorldError(
                path, f"line {i}", raw, "expected a header line 'type T', 'height H', 'width W' or 'map'"
            )
        if parts[0] in header:
            raise WorldError(path, parts[0], raw, f"given twice (line {i})")
        header[parts[0]] = parts[1]
    if header.get("type", "octile") != "octile":
        # the benchmark's other types (hex, ...) are other neighbourhoods: read as octile they would
        # be planned on the wrong graph
        raise WorldError(path, "type", header["type"], "unsupported map type (expected 'octile')")
    dims = {}
    for key in ("height", "width"):
        if key not in header:
            raise WorldError(path, key, None, "missing from the header")
        try:
            v = int(header[key])
        except ValueError:
            raise WorldError(path, key, header[key], "expected a positive whole number") from None
        if v <= 0 or v > MAX_CELLS_PER_SIDE:
            raise WorldError(path, key, v, f"expected a whole number in 1..{MAX_CELLS_PER_SIDE}")
        dims[key] = v
    h, w = dims["height"], dims["width"]
    check_grid_size(path, "height x width", w, h)
    rows = lines[i : i + h]
    if len(rows) < h:
        raise WorldError(path, "height", h, f"the file has only {len(rows)} map rows")
    for k, row in enumerate(rows):
        if len(row) != w:
            raise WorldError(
                path,
                f"line {i + k + 1}",
                row if len(row) <= 60 else row[:57] + "...",
                f"map row {k} has {len(row)} characters, the header says width {w}",
            )
    for k, extra in enumerate(lines[i + h :]):
        if extra.strip():
            raise WorldError(
                path, f"line {i + h + k + 1}", extra[:60], f"more rows than the header's height {h}"
            )
    grid = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(h, w)
    known = np.zeros(256, dtype=bool)
    known[[ord(c) for c in TERRAIN]] = True
    bad = np.argwhere(~known[grid])
    if len(bad):
        r, c = (int(v) for v in bad[0])
        raise WorldError(path, f"line {i + r + 1}", chr(grid[r, c]),
                         f"unknown terrain character at column {c + 1} (expected one of {''.join(sorted(TERRAIN))}; "
                         f"{len(bad)} such characters in the map)")
    passable = np.zeros(256, dtype=bool)
    passable[[ord(c) for c in PASSABLE]] = True
    return ~passable[grid]


def read_scenario(path: str | Path) -> list[Query]:
    """All queries of a ``.map.scen`` file, in file order."""
    path = Path(path)
    lines = _read_text(path, "scenario")
    out: list[Query] = []
    for n, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text:
            continue
        if n == 1 and text.split()[0] == "version":
            parts = text.split()
            if len(parts) != 2 or parts[1] not in ("1", "1.0"):
                raise WorldError(path, "line 1", text, "unsupported scenario version (expected 'version 1')")
            continue
        fields = raw.rstrip("\r\n").split("\t")
        if len(fields) != 9:
            fields = text.split()
        if len(fields) != 9:
            raise WorldError(
                path,
                f"line {n}",
                text,
                "expected 9 tab-separated fields: bucket map width height "
                "start_x start_y goal_x goal_y optimal_length",
            )
        try:
            bucket, width, height, sx, sy, gx, gy = (int(fields[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            optimal = float(fields[8])
        except ValueError:
            raise WorldError(
                path,
                f"line {n}",
                text,
                "bucket, width, height and the coordinates must be "
                "whole numbers and the optimal length a number",
            ) from None
        if width <= 0 or height <= 0:
            raise WorldError(
                path, f"line {n}", text, f"width and height must be positive, got {width}x{height}"
            )
        for what, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < width and 0 <= y < height):
                raise WorldError(
                    path, f"line {n}", text, f"{what} ({x}, {y}) is outside the {width}x{height} map"
                )
        if not math.isfinite(optimal) or optimal < 0:
            raise WorldError(
                path, f"line {n}", text, f"optimal length must be a finite number >= 0, got {optimal}"
            )
        dx, dy = abs(gx - sx), abs(gy - sy)
        octile = max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy)
        if optimal < octile * (1.0 - 1e-6) - 1e-6:
            # no 8-connected path is shorter than the octile distance: the line is wrong (columns swapped?)
            raise WorldError(
                path, f"line {n}", text, f"optimal length {optimal:g} is shorter than the octile distance "
                f"{octile:.6f} from start to goal"
            )
        out.append(Query(bucket, fields[1], width, height, (sx, sy), (gx, gy), optimal, n))
    return out


def _pick(queries: list[Query], query: int, scen: Path) -> Query:
    if isinstance(query, bool) or not isinstance(query, (int, np.integer)):
        raise WorldError(scen, "query", query, "expected a whole number")
    if not queries:
        raise WorldError(scen, "query", query, "the scenario has no queries")
    if not 0 <= query < len(queries):
        raise WorldError(
            scen, "query", query, f"out of range: the scenario has queries 0..{len(queries) - 1}"
        )
    return queries[int(query)]


def _world(
    map_path: Path, blocked: np.ndarray, q: Query | None, qi: int, nq: int, scen: Path | None, source: Path
) -> World:
    h, w = blocked.shape
    start = goal = None
    desc = f"Moving AI map {map_path.name} ({w}x{h})"
    if q is not None:
        assert scen is not None
        if (q.width, q.height) != (w, h):
            raise WorldError(
                scen,
                f"line {q.line}",
                f"{q.width} {q.height}",
                f"the scenario's map size differs from {map_path.name} ({w}x{h})",
            )
        yaw = math.atan2(q.goal[1] - q.start[1], q.goal[0] - q.start[0]) if q.start != q.goal else 0.0
        start = Pose(q.start[0] + 0.5, q.start[1] + 0.5, yaw)
        goal = Pose(q.goal[0] + 0.5, q.goal[1] + 0.5, yaw)
        desc += f"; query {qi} of {nq} from {scen.name} (bucket {q.bucket}, optimal length {q.optimal:.6f})"
    else:
        desc += "; no scenario: start/goal are the free cells nearest the two grid corners"
    name = map_path.name[:-4] if map_path.name.endswith(".map") else map_path.stem
    return make_grid_world(
        blocked,
        name=name,
        source=str(source),
        resolution=1.0,
        origin=(0.0, 0.0),
        robot=Robot(radius=0.0, clearance=0.0),
        start=start,
        goal=goal,
        kind="movingai",
        walled=False,
        description=desc,
    )


def load_movingai_world(path: str | Path, query: int = 0) -> World:
    """A Moving AI ``.map`` as a World; start/goal from query ``query`` of the ``.map.scen`` beside it.

    Without a scenario file the start and goal follow the default rule of ``worlds.gridworld`` (free
    cells nearest grid corner (0, 0), the map's top-left, and the opposite corner); ``query`` must be 0.
    """
    path = Path(path)
    blocked = read_map(path)
    scen = path.with_name(path.name + ".scen")
    if scen.is_file():
        queries = read_scenario(scen)
        return _world(path, blocked, _pick(queries, query, scen), query, len(queries), scen, path)
    if query != 0:
        raise WorldError(
            path, "query", query, f"no scenario file {scen.name} beside the map to take a query from"
        )
    return _world(path, blocked, None, 0, 0, None, path)


def _map_beside(scen: Path, name: str) -> Path:
    candidates = [scen.parent / name, scen.parent / Path(name).name]
    if scen.name.endswith(".scen"):
        candidates.append(scen.with_name(scen.name[: -len(".scen")]))
    for c in candidates:
        if c.is_file():
            return c
    raise WorldError(
        scen,
        "map",
        name,
        f"map file not found beside the scenario (looked for "
        f"{', '.join(sorted({str(c) for c in candidates}))})",
    )


def load_movingai_scenario_world(scen_path: str | Path, query: int = 0) -> World:
    """Query ``query`` of a ``.map.scen`` file as a World; the map is found beside it by its name."""
    scen = Path(scen_path)
    queries = read_scenario(scen)
    q = _pick(queries, query, scen)
    map_path = _map_beside(scen, q.map)
    return _world(map_path, read_map(map_path), q, query, len(queries), scen, scen)
