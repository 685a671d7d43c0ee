"""Generators of the bundled worlds and of the world families used by the benchmarks.

The paper's four tests (section 6.1-6.4) on a 1000 x 1000 unit grid, a maze, and a small world for fast
tests. Scales: 0.05 m per cell (a 50 m x 50 m arena at 1000 cells), a disc robot of radius 0.25 m with a
0.05 m safety clearance, obstacles 1 m high. Every generator is deterministic for a given seed.

``python -m mnhs_ompl.worlds.generate DIR`` rewrites the bundled YAML files in DIR.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import shapely

from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World
from mnhs_ompl.worlds.yaml_world import parse_world, world_to_yaml

RES = 0.05
ROBOT = {"radius": 0.25, "clearance": 0.05, "height": 0.15}


def _base(name: str, cells: int, desc: str, res: float = RES, margin: float = 1.0) -> dict:
    size = cells * res
    return {
        "name": name,
        "description": desc,
        "workspace": {"width": size, "height": size, "resolution": res},
        "robot": dict(ROBOT),
        "start": [margin, margin, math.pi / 4],
        "goal": [size - margin, size - margin, math.pi / 4],
        "obstacles": [],
    }


def _r(x: float) -> float:
    return float(round(x, 4))


def free_world(cells: int = 1000) -> dict:
    return _base("free", cells, "Paper 6.1 (free path): no obstacles between start and goal.")


def single_world(cells: int = 1000) -> dict:
    d = _base("single", cells, "Paper 6.2 (single obstacle): one wall across the straight line.")
    s = cells * RES
    d["obstacles"] = [{"type": "box", "center": [s / 2, s / 2], "size": [_r(0.48 * s), _r(0.04 * s)],
                       "angle": _r(3 * math.pi / 4), "height": 1.0}]
    return d


def _clear_of_ends(d: dict, geom, keep: float) -> bool:
    for key in ("start", "goal"):
        x, y = d[key][0], d[key][1]
        if geom.distance(shapely.Point(x, y)) < keep:
            return False
    return True


def scalability_world(cells: int = 1000, n: int = 40, seed: int = 3) -> dict:
    """Paper 6.3: many obstacles of mixed shapes (boxes, rotated boxes, circles, convex and L polygons)."""
    d = _base("scalability", cells, "Paper 6.3 (scalability): 40 obstacles of mixed shapes and sizes.")
    rng = np.random.default_rng(seed)
    s = cells * RES
    placed: list = []
    obs: list = []
    tries = 0
    while len(obs) < n and tries < 5000:
        tries += 1
        kind = ["box", "box", "circle", "polygon", "lshape"][len(obs) % 5]
        cx, cy = rng.uniform(0.08 * s, 0.92 * s, 2)
        size = rng.uniform(0.04 * s, 0.10 * s)
        if kind == "box":
            w, h = size, size * rng.uniform(0.3, 1.0)
            ang = float(rng.choice([0.0, rng.uniform(0, math.pi)]))
            o = {"type": "box", "center": [_r(cx), _r(cy)], "size": [_r(w), _r(h)], "angle": _r(ang)}
            g = shapely.affinity.rotate(shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2), ang,
                                        origin=(cx, cy), use_radians=True)
        elif kind == "circle":
            r = size / 2
            o = {"type": "circle", "center": [_r(cx), _r(cy)], "radius": _r(r)}
            g = shapely.Point(cx, cy).buffer(r)
        elif kind == "polygon":
            k = int(rng.integers(5, 8))
            angs = np.sort(rng.uniform(0, 2 * math.pi, k))
            rad = size / 2 * rng.uniform(0.7, 1.0, k)
            pts = [[_r(cx + ri * math.cos(a)), _r(cy + ri * math.sin(a))] for a, ri in zip(angs, rad)]
            g = shapely.Polygon(pts).convex_hull
            pts = [[_r(x), _r(y)] for x, y in list(g.exterior.coords)[:-1]]
            o = {"type": "polygon", "points": pts}
        else:
            a, t = size, size * 0.35
            pts = [[cx, cy], [cx + a, cy], [cx + a, cy + t], [cx + t, cy + t], [cx + t, cy + a], [cx, cy + a]]
            pts = [[_r(x), _r(y)] for x, y in pts]
            o = {"type": "polygon", "points": pts}
            g = shapely.Polygon(pts)
        if not _clear_of_ends(d, g, 2.0):
            continue
        if any(g.distance(p) < 1.0 for p in placed):
            continue
        o["height"] = 1.0
        placed.append(g)
        obs.append(o)
    d["obstacles"] = obs
    return d


def scatter_world(cells: int = 1000, n: int | None = None, seed: int = 7) -> dict:
    """Paper 6.4: many small scattered obstacles (circles and small boxes), density fixed per area."""
    d = _base("scatter", cells, "Paper 6.4 (scatter): 600 small scattered obstacles.")
    s = cells * RES
    if n is None:
        n = int(round(600 * (cells / 1000) ** 2))
    d["description"] = f"Paper 6.4 (scatter): {n} small scattered obstacles."
    rng = np.random.default_rng(seed)
    pts: list[tuple[float, float, float]] = []
    obs = []
    tries = 0
    while len(obs) < n and tries < 50 * n + 100:
        tries += 1
        cx, cy = rng.uniform(0.5, s - 0.5, 2)
        r = rng.uniform(0.15, 0.35)
        if min(math.hypot(cx - d["start"][0], cy - d["start"][1]),
               math.hypot(cx - d["goal"][0], cy - d["goal"][1])) < 1.5:
            continue
        # keep a gap of at least 0.9 m between obstacle outlines so the robot (0.6 m wide) has room
        if any(math.hypot(cx - px, cy - py) < r + pr + 0.9 for px, py, pr in pts[-400:]):
            continue
        pts.append((cx, cy, r))
        if len(obs) % 2:
            obs.append({"type": "circle", "center": [_r(cx), _r(cy)], "radius": _r(r), "height": 1.0})
        else:
            side = 2 * r / math.sqrt(2) * 1.2
            obs.append({"type": "box", "center": [_r(cx), _r(cy)], "size": [_r(side), _r(side)],
                        "angle": _r(rng.uniform(0, math.pi / 2)), "height": 1.0})
    d["obstacles"] = obs
    return d


def carve_maze(rows: int, cols: int,
               rng: np.random.Generator) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """The passages of a perfect maze over ``rows`` x ``cols`` rooms, in carving order.

    Randomised depth-first search from room (0, 0): a spanning tree of the room grid, each passage a pair
    of adjacent rooms ``((i, j), (a, c))``. The one maze carver of the project (``grid_maze``,
    ``maze_world`` and the benchmark map generators build on it).
    """
    seen = np.zeros((rows, cols), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    out = []
    while stack:
        i, j = stack[-1]
        nb = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
              if 0 <= i + di < rows and 0 <= j + dj < cols and not seen[i + di, j + dj]]
        if not nb:
            stack.pop()
            continue
        a, c = nb[int(rng.integers(len(nb)))]
        seen[a, c] = True
        out.append(((i, j), (a, c)))
        stack.append((a, c))
    return out


def grid_maze(rows: int, cols: int, seed: int = 0) -> np.ndarray:
    """A perfect maze of ``rows`` x ``cols`` rooms as a (2 rows + 1) x (2 cols + 1) blocked array.

    Room (i, j) is cell (2i + 1, 2j + 1); the cell between two adjacent rooms is free when a passage of
    ``carve_maze`` joins them (``maze_world`` draws the same maze as wall boxes).
    """
    b = np.ones((2 * rows + 1, 2 * cols + 1), bool)
    b[1::2, 1::2] = False
    for (i, j), (a, c) in carve_maze(rows, cols, np.random.default_rng(seed)):
        b[i + a + 1, j + c + 1] = False
    return b


def maze_world(cells: int = 1000, rooms: int = 10, seed: int = 11, wall: float = 0.4) -> dict:
    """A perfect maze of rooms x rooms corridors (randomised depth-first carving), walls as boxes."""
    d = _base("maze", cells, f"A {rooms} x {rooms} perfect maze with {wall} m walls.")
    s = cells * RES
    c = s / rooms
    d["start"] = [_r(c / 2), _r(c / 2), 0.0]
    d["goal"] = [_r(s - c / 2), _r(s - c / 2), 0.0]
    # room (i, j) spans [i c, (i+1) c] x [j c, (j+1) c]; the wall on its right stands where the carved
    # array has no passage to room (i + 1, j), the wall above it where none leads to room (i, j + 1)
    b = grid_maze(rooms, rooms, seed)
    v = b[2::2, 1::2]  # v[i, j]: no passage from room (i, j) to (i + 1, j); i = rooms - 1: the outer wall
    h = b[1::2, 2::2]
    obs = []
    half = wall / 2
    for i in range(rooms):
        for j in range(rooms):
            if v[i, j] and i < rooms - 1:
                x = (i + 1) * c
                obs.append({"type": "box", "center": [_r(x), _r((j + 0.5) * c)], "size": [wall, _r(c + wall)]})
            if h[i, j] and j < rooms - 1:
                y = (j + 1) * c
                obs.append({"type": "box", "center": [_r((i + 0.5) * c), _r(y)], "size": [_r(c + wall), wall]})
    # outer walls, inside the workspace so the simulator has them too
    for x, y, w, hh in ((half, s / 2, wall, s), (s - half, s / 2, wall, s), (s / 2, half, s, wall),
                        (s / 2, s - half, s, wall)):
        obs.append({"type": "box", "center": [_r(x), _r(y)], "size": [_r(w), _r(hh)]})
    for o in obs:
        o["height"] = 1.0
    d["obstacles"] = obs
    return d


def small_world() -> dict:
    """A 5 m x 5 m (100 x 100 cell) world with one obstacle of each kind, for fast tests."""
    d = _base("small", 100, "Small test world: a box, a rotated box, a circle and an L-shaped polygon.",
              margin=0.5)
    d["obstacles"] = [
        {"type": "box", "center": [1.5, 1.5], "size": [1.0, 0.6], "height": 0.5},
        {"type": "box", "center": [3.5, 1.5], "size": [1.2, 0.4], "angle": 0.6, "height": 0.8},
        {"type": "circle", "center": [1.6, 3.5], "radius": 0.45, "height": 1.0},
        {"type": "polygon", "points": [[2.6, 2.4], [3.8, 2.4], [3.8, 2.8], [3.0, 2.8], [3.0, 3.8], [2.6, 3.8]],
         "height": 0.6},
    ]
    return d


BUNDLED = {
    "free": free_world,
    "single": single_world,
    "scalability": scalability_world,
    "scatter": scatter_world,
    "maze": maze_world,
    "small": small_world,
}


def make_world(name: str, cells: int | None = None, **kw) -> World:
    """Build a generated world in memory (``cells`` per side for the scalable families)."""
    fn = BUNDLED[name]
    data = fn(**kw) if cells is None or name == "small" else fn(cells, **kw)
    return parse_world(data, f"<generated {name}>")


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path("worlds")
    for name, fn in BUNDLED.items():
        w = parse_world(fn(), f"{name}.yaml")
        (out / f"{name}.yaml").write_text(f"# generated by: python -m mnhs_ompl.worlds.generate\n"
                                         f"{world_to_yaml(w)}")
        print(f"wrote {out / f'{name}.yaml'}: {len(w.obstacles)} obstacles")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

__all__ = ["make_world", "BUNDLED", "Obstacle", "Pose", "Robot"]
