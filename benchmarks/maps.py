"""Grid maps and Moving AI style scenarios for judging HMNHS against A* (issue 11).

Kinds (``blocked[row, col]``, one unit per cell, deterministic for a given seed):

- ``rooms``: Moving AI "room" style: square rooms of side k separated by 1-cell walls; a random spanning
  tree of rooms gets a door in every tree wall (so all rooms connect), every other wall gets one with
  probability 1/2; doors are max(1, k // 8) cells wide.
- ``clutter``: Moving AI "random" style: each cell blocked with probability ``density`` (10-35 %).
- ``maze``: Moving AI "maze" style: a perfect maze (``worlds.generate.grid_maze``) with corridors of width w
  and walls of width 1, padded with blocked cells to the side.
- ``caves``: game-like: large open areas with irregular walls: a cellular automaton (45 % noise, the
  4-5 rule) on a coarse grid (side / 16), upsampled, its boundary roughened with noise and smoothed again
  by the automaton at full resolution, plus sparse small blobs.
- ``city``: open city-like (Moving AI "street" style): city blocks of 20-80 cells between streets of
  width 4-13, each split into 1-3 buildings by alleys and set back 0-3 cells from its lot; a fifth of the
  blocks left open (squares, parks).

Queries are chosen like Moving AI scenarios: random pairs of free cells in the same connected component
(of 8-connected moves without corner cutting, i.e. 4-connected free cells), spread over buckets of the
optimal length (geometric from side / 32, doubling); the optimum is our grid A* (``grid_astar``:
8-connected, sqrt 2 diagonals, no corner cutting, octile heuristic). The bucket field of a written
``.map.scen`` is this bucket's index.

Two disjoint sets: ``tune`` (seeds from 1000) is for developing and tuning; ``holdout`` (seeds from
900000, other sizes and parameters of the same kinds) is for judging only: do not tune on it, the issue's
judging suite is "of these kinds but not these files". ``--quick`` takes the sets' maps of side <= 1024.
A third, ``fresh`` (``--seed N``), is drawn anew from its seed: one map of every kind and size range the
issue names (rooms, clutter 10-35 %, mazes with corridors 1-8, caves, city; sides 512-2048), with random
parameters: a suite nobody tuned on, for a last check with a seed chosen at the end.

Run: ``python benchmarks/maps.py --set tune [--quick] [--out DIR]`` writes ``DIR/NAME.map`` and
``DIR/NAME.map.scen`` (default ``out/maps/SET``) and prints a table; ``mnhs movingai DIR/NAME.map.scen``
runs one. Files already written are reused (the generators are deterministic).
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C

KINDS = ("rooms", "clutter", "maze", "caves", "city")


# ---------------------------------------------------------------------------------------------------
# generators


def rooms_map(side: int, k: int, seed: int) -> np.ndarray:
    from mnhs_ompl.worlds.generate import carve_maze

    rng = np.random.default_rng(seed)
    b = np.zeros((side, side), bool)
    period = k + 1
    b[period - 1::period, :] = True
    b[:, period - 1::period] = True
    n = int(math.ceil(side / period))  # rooms per axis; the last one may be cut by the border
    door = max(1, k // 8)

    def room_span(i: int) -> tuple[int, int]:
        return i * period, min(i * period + k, side)

    # a random spanning tree (randomised DFS) over the room grid, then extra doors with probability 1/2
    doors = {(min(i, a), min(j, c), max(i, a), max(j, c)) for (i, j), (a, c) in carve_maze(n, n, rng)}
    for i in range(n):
        for j in range(n):
            for a, c in ((i + 1, j), (i, j + 1)):
                if a < n and c < n and rng.random() < 0.5:
                    doors.add((i, j, a, c))
    for i, j, a, c in sorted(doors):  # rooms (row i, col j) and (row a, col c)
        if a == i + 1:  # a horizontal wall at row a * period - 1, door along the columns of room j
            lo, hi = room_span(j)
            w = min(door, hi - lo)
            x = int(rng.integers(lo, hi - w + 1))
            b[a * period - 1, x:x + w] = False
        else:
            lo, hi = room_span(i)
            w = min(door, hi - lo)
            y = int(rng.integers(lo, hi - w + 1))
            b[y:y + w, c * period - 1] = False
    return b


def clutter_map(side: int, density: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random((side, side)) < density


def maze_map(side: int, w: int, seed: int) -> np.ndarray:
    from mnhs_ompl.worlds.generate import grid_maze

    n = (side - 1) // (w + 1)
    m = grid_maze(n, n, seed=seed)  # rooms at odd indices, walls at even ones
    reps = np.where(np.arange(2 * n + 1) % 2 == 1, w, 1)
    big = np.repeat(np.repeat(m, reps, axis=0), reps, axis=1)
    b = np.ones((side, side), bool)
    b[:big.shape[0], :big.shape[1]] = big
    return b


def _automaton(b: np.ndarray, steps: int) -> np.ndarray:
    """The 4-5 cave rule: a cell is blocked when >= 5 of its 3 x 3 neighbourhood are (outside: blocked)."""
    from scipy.ndimage import convolve

    k = np.ones((3, 3), np.int32)
    for _ in range(steps):
        b = convolve(b.astype(np.int32), k, mode="constant", cval=1) >= 5
    return b


def caves_map(side: int, seed: int) -> np.ndarray:
    from scipy.ndimage import binary_dilation

    rng = np.random.default_rng(seed)
    f = 16
    coarse = _automaton(rng.random((side // f + 1, side // f + 1)) < 0.45, 5)
    b = np.kron(coarse, np.ones((f, f), bool))[:side, :side]
    edge = binary_dilation(b) & binary_dilation(~b)
    edge = binary_dilation(edge, iterations=3)
    noise = rng.random((side, side)) < 0.5
    b = np.where(edge, noise, b)
    b = _automaton(b, 4)
    blobs = rng.random((side, side)) < 0.0008  # sparse small obstacles in the open areas
    b |= binary_dilation(blobs, iterations=int(rng.integers(1, 3)))
    return b


def city_map(side: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    b = np.zeros((side, side), bool)

    def cuts() -> list[tuple[int, int]]:
        out, x = [], int(rng.integers(2, 10))
        while x < side:
            blk = int(rng.integers(20, 80))
            street = int(rng.integers(4, 14))
            out.append((x, min(x + blk, side)))
            x += blk + street
        return out

    for y0, y1 in cuts():
        for x0, x1 in cuts():
            if rng.random() < 0.2:
                continue  # an open square
            # 1-4 buildings: split the block once or twice with an alley of width 1-3
            parts = [(x0, y0, x1, y1)]
            for _ in range(int(rng.integers(0, 3))):
                px0, py0, px1, py1 = parts.pop(int(rng.integers(len(parts))))
                alley = int(rng.integers(1, 4))
                if px1 - px0 > py1 - py0 and px1 - px0 > 2 * alley + 8:
                    c = int(rng.integers(px0 + 4, px1 - alley - 4))
                    parts += [(px0, py0, c, py1), (c + alley, py0, px1, py1)]
                elif py1 - py0 > 2 * alley + 8:
                    c = int(rng.integers(py0 + 4, py1 - alley - 4))
                    parts += [(px0, py0, px1, c), (px0, c + alley, px1, py1)]
                else:
                    parts.append((px0, py0, px1, py1))
            for px0, py0, px1, py1 in parts:  # each building set back 0-3 cells from its lot
                m = rng.integers(0, 4, 4)
                b[py0 + m[0]:py1 - m[1], px0 + m[2]:px1 - m[3]] = True
    return b


def generate(kind: str, side: int, seed: int, **params) -> np.ndarray:
    fn = {"rooms": rooms_map, "clutter": clutter_map, "maze": maze_map, "caves": caves_map,
          "city": city_map}[kind]
    return fn(side, seed=seed, **params)


# ---------------------------------------------------------------------------------------------------
# the two sets


@dataclass(frozen=True)
class MapSpec:
    kind: str
    side: int
    seed: int
    params: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        p = "-".join(f"{v:g}" if isinstance(v, float) else str(v) for v in self.params.values())
        return f"{self.kind}{self.side}" + (f"-{p}" if p else "") + f"-s{self.seed}"


def _specs(base: int, rows: list[tuple[str, int, dict]]) -> list[MapSpec]:
    return [MapSpec(kind, side, base + i, params) for i, (kind, side, params) in enumerate(rows)]


SETS = {
    "tune": _specs(1000, [
        ("rooms", 512, {"k": 8}), ("rooms", 1024, {"k": 32}),
        ("clutter", 512, {"density": 0.10}), ("clutter", 512, {"density": 0.35}),
        ("clutter", 1024, {"density": 0.25}),
        ("maze", 512, {"w": 1}), ("maze", 1024, {"w": 4}), ("maze", 2048, {"w": 8}),
        ("caves", 1024, {}), ("caves", 2048, {}),
        ("city", 1024, {}),
    ]),
    "holdout": _specs(900000, [
        ("rooms", 512, {"k": 16}), ("rooms", 2048, {"k": 64}),
        ("clutter", 1024, {"density": 0.15}), ("clutter", 512, {"density": 0.30}),
        ("clutter", 2048, {"density": 0.20}),
        ("maze", 512, {"w": 2}), ("maze", 1024, {"w": 6}), ("maze", 2048, {"w": 3}),
        ("caves", 512, {}), ("caves", 2048, {}),
        ("city", 512, {}), ("city", 2048, {}),
    ]),
}


# ---------------------------------------------------------------------------------------------------
# queries


@dataclass(frozen=True)
class Scen:
    bucket: int
    start: tuple[int, int]  # (x, y) = (column, row)
    goal: tuple[int, int]
    optimal: float


def bucket_edges(side: int, free_cells: int) -> np.ndarray:
    """side / 32, side / 16, ... doubling up to the longest path the free cells allow."""
    e = [side / 32.0]
    while e[-1] < 1.5 * free_cells:
        e.append(2 * e[-1])
    return np.array(e)


def components(blocked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Labels of the 4-connected free components (0 = blocked) and each label's size."""
    from scipy.ndimage import label

    lab, n = label(~blocked, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    return lab, np.bincount(lab.ravel(), minlength=n + 1)


def choose_queries(blocked: np.ndarray, n_queries: int, seed: int, max_tries: int = 40) -> list[Scen]:
    """Moving AI style: random pairs in one component, spread over buckets of the optimal length.

    Each round targets the next bucket that still has room: a start anywhere, a goal at a distance
    drawn for that bucket (or, one time in three, anywhere in the start's component); the pair goes to
    the bucket its optimum falls in if that has room (at most about n / buckets each). A bucket that
    has received nothing after ``max_tries`` targeted rounds is given up (the map has no such paths)."""
    from mnhs_ompl.search import grid_astar

    rng = np.random.default_rng(seed)
    ny, nx = blocked.shape
    lab, size = components(blocked)
    free = np.argwhere(lab > 0)
    if len(free) < 2:
        return []
    edges = bucket_edges(max(ny, nx), int(size[1:].max()))
    nb = len(edges) - 1
    count = np.zeros(nb, int)
    tries = np.zeros(nb, int)
    alive = np.ones(nb, bool)
    out: list[Scen] = []
    rounds = 0
    while len(out) < n_queries and alive.any() and rounds < 40 * n_queries:
        rounds += 1
        cap = int(math.ceil(n_queries / alive.sum()))
        room = np.flatnonzero(alive & (count < cap))
        if not len(room):
            continue
        k = int(room[rounds % len(room)])
        tries[k] += 1
        if tries[k] > max_tries and count[k] == 0:
            alive[k] = False
            continue
        sy, sx = free[int(rng.integers(len(free)))]
        comp = lab[sy, sx]
        if size[comp] < 2:
            continue
        if rng.random() < 1 / 3:
            cells = np.argwhere(lab == comp) if size[comp] < 50_000 else None
            if cells is None:
                gy, gx = free[int(rng.integers(len(free)))]
            else:
                gy, gx = cells[int(rng.integers(len(cells)))]
        else:
            r = rng.uniform(edges[k] / 2, edges[k + 1])
            a = rng.uniform(0, 2 * math.pi)
            gx, gy = int(sx + r * math.cos(a)), int(sy + r * math.sin(a))
        if not (0 <= gx < nx and 0 <= gy < ny) or lab[gy, gx] != comp or (gx, gy) == (sx, sy):
            continue
        opt = grid_astar(blocked, (int(sx), int(sy)), (int(gx), int(gy))).length
        kk = int(np.searchsorted(edges, opt, side="right")) - 1
        if 0 <= kk < nb and count[kk] < cap:
            count[kk] += 1
            out.append(Scen(kk, (int(sx), int(sy)), (int(gx), int(gy)), float(opt)))
    return sorted(out, key=lambda q: (q.bucket, q.optimal))


# ---------------------------------------------------------------------------------------------------
# files


def write_map(path: Path, blocked: np.ndarray) -> None:
    h, w = blocked.shape
    rows = np.where(blocked, ord("@"), ord(".")).astype(np.uint8)
    body = "\n".join(r.tobytes().decode("ascii") for r in rows)
    path.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n{body}\n", encoding="ascii")


def write_scen(path: Path, map_name: str, shape: tuple[int, int], queries: list[Scen]) -> None:
    h, w = shape
    lines = ["version 1"] + [f"{q.bucket}\t{map_name}\t{w}\t{h}\t{q.start[0]}\t{q.start[1]}\t{q.goal[0]}\t"
                             f"{q.goal[1]}\t{q.optimal:.8f}" for q in queries]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


FRESH = "fresh"


def fresh_specs(seed: int) -> list[MapSpec]:
    """Seven maps drawn from ``seed``: rooms, clutter twice (light and heavy), maze twice (narrow and
    wide corridors), caves and city, each at a side drawn from 512-2048 (multiples of 64); the map seeds
    are drawn too, so two runs with one seed judge the same maps."""
    rng = np.random.default_rng(seed)

    def side() -> int:
        return int(rng.integers(8, 33)) * 64

    rows = [("rooms", side(), {"k": int(rng.choice([8, 12, 16, 24, 32, 48]))}),
            ("clutter", side(), {"density": round(float(rng.uniform(0.10, 0.22)), 2)}),
            ("clutter", side(), {"density": round(float(rng.uniform(0.22, 0.35)), 2)}),
            ("maze", side(), {"w": int(rng.integers(1, 4))}),
            ("maze", side(), {"w": int(rng.integers(4, 9))}),
            ("caves", side(), {}),
            ("city", side(), {})]
    return [MapSpec(kind, sd, int(rng.integers(10**6, 10**9)), params) for kind, sd, params in rows]


def select(set_name: str, quick: bool = False, seed: int = 0) -> list[MapSpec]:
    specs = fresh_specs(seed) if set_name == FRESH else SETS[set_name]
    return [s for s in specs if s.side <= 1024] if quick else list(specs)


def set_folder(set_name: str, seed: int) -> str:
    return f"{FRESH}-{seed}" if set_name == FRESH else set_name


def build(spec: MapSpec, out: Path, n_queries: int) -> Path:
    """Write (or reuse) ``out/NAME.map`` and its scenario; returns the scenario's path."""
    out.mkdir(parents=True, exist_ok=True)
    mp, sp = out / f"{spec.name}.map", out / f"{spec.name}.map.scen"
    if mp.exists() and sp.exists():
        from mnhs_ompl.worlds.movingai import read_scenario

        if len(read_scenario(sp)) >= n_queries:
            return sp
    b = generate(spec.kind, spec.side, spec.seed, **spec.params)
    write_map(mp, b)
    write_scen(sp, mp.name, b.shape, choose_queries(b, n_queries, spec.seed + 1))
    return sp


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", choices=sorted(SETS) + [FRESH], default="tune")
    ap.add_argument("--seed", type=int, default=0, help="with --set fresh: the seed the maps are drawn from")
    ap.add_argument("--quick", action="store_true", help="only the set's maps of side <= 1024")
    ap.add_argument("--queries", type=int, default=24, help="queries per map (default 24)")
    ap.add_argument("--out", type=Path, default=None, help="folder (default out/maps/SET)")
    args = ap.parse_args(argv)
    from mnhs_ompl.worlds.movingai import read_map, read_scenario

    out = args.out or C.OUT / "maps" / set_folder(args.set, args.seed)
    rows = []
    for spec in select(args.set, args.quick, args.seed):
        sp = build(spec, out, args.queries)
        b = read_map(sp.with_name(f"{spec.name}.map"))
        qs = read_scenario(sp)
        _, size = components(b)
        opt = [q.optimal for q in qs]
        rows.append([spec.name, spec.kind, spec.side, f"{b.mean() * 100:.1f}", len(size) - 1, len(qs),
                     f"{min(opt):.0f}" if opt else "-", f"{np.median(opt):.0f}" if opt else "-",
                     f"{max(opt):.0f}" if opt else "-"])
    C.print_table(f"{args.set} maps in {out}", ["map", "kind", "side", "blocked %", "components", "queries",
                                                "optimum min", "median", "max"], rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
