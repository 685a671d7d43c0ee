"""Exact shortest path of the disc robot in a vector world, bracketed by two polygonisations.

The robot's free region is the workspace shrunk by the inflation radius r (walled worlds) minus the
union of the obstacles buffered by r; the shortest path is the taut string in that region, made of
straight segments and arcs of radius r (or R + r around circles). A visibility graph
(extremitypathfinder) needs polygons, so every arc is replaced by a polygon two ways:

- *inscribed*: shapely's ``buffer(r, quad_segs=Q)`` puts its vertices on the offset curve, so every
  buffered obstacle lies inside the true one and the region is a superset: ``L_in <= L*``;
- *circumscribed*: buffering by ``r / cos(phi / 2)``, phi the largest angle of one arc segment, puts every
  chord outside the true offset curve: the region is a subset and ``L_out >= L*``.

So ``L_in <= L* <= L_out``; the gap is the polygonisation error, which for a path wrapping an arc of
length a is about a * phi^2 / 24 (chords) and a * phi^2 / 12 (tangents): with Q segments per quarter
circle, phi = pi / (2 Q). Circles are buffered as exact discs of radius R + r (the world's own circle
geometry is already a 64-gon).

extremitypathfinder builds the whole visibility graph, O(n^2) in the n polygon vertices (about 10 us a
pair here), which is far too slow for the 600-obstacle scatter world at any useful Q. Two exact
reductions keep n small:

1. *Constraint generation*: solve with a subset S of the obstacles (those near a seed path); the
   region is larger, so the path is no longer than the true one; if it meets no obstacle outside S it
   is feasible for the full problem and therefore optimal; otherwise add the obstacles it meets, repeat.
2. *Adaptive polygonisation*: obstacles the path does not touch only need *some* valid inner/outer
   polygon (coarse, ``q_far`` segments per quarter); those it touches (within ``touch`` metres) are
   re-buffered with ``q_near``, repeat until every touched obstacle is fine. Both bounds stay valid with
   a different Q per obstacle, so the bracket is rigorous whatever the choices.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

# GEOS rounds the number of segments of a fillet (addDirectedFillet: nSegs = round(angle / quantum)),
# so one segment can span up to 1.5 quanta; the outer polygon is scaled for that worst case.
_FILLET_SLACK = 1.5


@dataclass
class ExactResult:
    lower: float  # L_in (metres)
    upper: float  # L_out
    path: np.ndarray  # the upper (feasible) path, (k, 2) metres
    obstacles_used: int  # |S| at the end
    obstacles_total: int
    vertices: int  # polygon vertices of the last (largest) visibility problem
    iterations: int
    seconds: float
    notes: list[str] = field(default_factory=list)

    @property
    def length(self) -> float:
        return 0.5 * (self.lower + self.upper)

    @property
    def rel_gap(self) -> float:
        return (self.upper - self.lower) / self.lower if self.lower > 0 else 0.0


def _buffered(ob, r: float, q: int, outer: bool) -> Polygon:
    phi = math.pi / (2 * q)
    if ob.kind == "circle" and ob.center is not None and ob.radius is not None:
        rad = float(ob.radius) + r
        if outer:
            rad /= math.cos(phi / 2)
        return Point(*ob.center).buffer(rad, quad_segs=q)
    rr = r / math.cos(_FILLET_SLACK * phi / 2) if outer else r
    return ob.geometry.buffer(rr, quad_segs=q)


def _rings(region: Polygon) -> tuple[np.ndarray, list[np.ndarray]]:
    region = shapely.orient_polygons(region)  # exterior counter-clockwise, holes clockwise
    ext = np.asarray(region.exterior.coords)[:-1]
    holes = [np.asarray(h.coords)[:-1] for h in region.interiors]
    return ext, holes


def _solve_region(region: Polygon, start, goal) -> tuple[np.ndarray | None, float | None, int]:
    """Shortest path in one polygon with holes. Collinear vertices are dropped first (``simplify(0)``
    removes only those): extremitypathfinder 2.7 missed visibility along aligned wall ends of the maze
    with them (no path at all). If it still finds none, the vertices are jittered by 1e-9 m (which
    moves the length by about that much) and it tries again."""
    from extremitypathfinder import PolygonEnvironment

    ext, holes = _rings(region.simplify(0))
    n = len(ext) + sum(len(h) for h in holes)
    rng = np.random.default_rng(12345)
    for jitter in (0.0, 1e-9, 1e-8):
        env = PolygonEnvironment()
        e = ext + rng.uniform(-jitter, jitter, ext.shape) if jitter else ext
        hs = [h + rng.uniform(-jitter, jitter, h.shape) for h in holes] if jitter else holes
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env.store(e, hs, validate=False)
            path, length = env.find_shortest_path(tuple(start), tuple(goal))
        if length is not None:
            return np.asarray(path, float), float(length), n
    return None, None, n


def clearance(world, path: np.ndarray) -> float:
    """Smallest distance from the polyline to any obstacle (true geometry; circles analytically) and,
    for walled worlds, to the workspace border: an independent check of the upper path (>= r)."""
    line = LineString(path)
    d = math.inf
    for ob in world.obstacles:
        if ob.kind == "circle" and ob.center is not None and ob.radius is not None:
            d = min(d, line.distance(Point(*ob.center)) - float(ob.radius))
        else:
            d = min(d, line.distance(ob.geometry))
    if world.walled:
        x0, y0, x1, y1 = world.bounds
        p = np.asarray(path)
        d = min(d, float(np.min(p[:, 0] - x0)), float(np.min(x1 - p[:, 0])), float(np.min(p[:, 1] - y0)),
                float(np.min(y1 - p[:, 1])))
    return d


def _component(free, start) -> Polygon:
    p = Point(*start)
    geoms = getattr(free, "geoms", [free])
    best = None
    for g in geoms:
        if g.covers(p):
            return g
        d = g.distance(p)
        if best is None or d < best[0]:
            best = (d, g)
    if best is None:
        raise ValueError("the free region is empty")
    return best[1]  # start on the boundary within rounding: the nearest component


def exact_shortest(world, seed_paths: list[np.ndarray] | None = None, *, q_near: int = 16, q_far: int = 2,
                   margin: float = 0.3, touch: float = 1e-6, max_iter: int = 60) -> ExactResult:
    """Bracket the shortest collision-free length of ``world``'s disc robot (see the module docstring).

    ``seed_paths`` (metres) only choose the first obstacle subset (those within ``margin`` of a seed or
    of the straight line); the result does not depend on them, only the running time does.
    """
    import time

    t0 = time.perf_counter()
    r = world.robot.inflation
    start, goal = world.start.xy, world.goal.xy
    x0, y0, x1, y1 = world.bounds
    ws = box(x0 + r, y0 + r, x1 - r, y1 - r) if world.walled else box(x0, y0, x1, y1)
    obs = list(world.obstacles)
    n_obs = len(obs)
    # coarse polygons of every obstacle, for the subset tests (any valid inner polygon will do there)
    coarse_in = [_buffered(o, r, q_far, False) for o in obs]
    tree = shapely.STRtree(coarse_in)
    seeds = [LineString([start, goal])] + [LineString(s) for s in (seed_paths or []) if len(s) >= 2]
    chosen: set[int] = set()
    for s in seeds:
        chosen.update(int(i) for i in tree.query(s.buffer(margin), predicate="intersects"))
    fine: set[int] = set()
    out: dict[bool, tuple[float, np.ndarray, int]] = {}
    notes: list[str] = []
    it = 0
    for outer in (False, True):
        cache: dict[tuple[int, int], Polygon] = {}

        def poly(i: int, q: int, cache=cache, outer=outer) -> Polygon:
            key = (i, q)
            if key not in cache:
                cache[key] = _buffered(obs[i], r, q, outer)
            return cache[key]

        while True:
            it += 1
            if it > max_iter:
                raise RuntimeError(f"{world.name}: no convergence in {max_iter} iterations")
            idx = sorted(chosen)
            parts = [poly(i, q_near if i in fine else q_far) for i in idx]
            free = ws.difference(shapely.union_all(parts)) if parts else ws
            region = _component(free, start)
            path, length, nv = _solve_region(region, start, goal)
            if path is None:
                raise RuntimeError(f"{world.name}: no path in the free region ({'outer' if outer else 'inner'})")
            line = LineString(path)
            # 1. obstacles outside S that the path enters: add them (relaxation was too loose)
            hit = [int(i) for i in tree.query(line, predicate="intersects") if int(i) not in chosen]
            hit = [i for i in hit if poly(i, q_far).intersection(line).length > 1e-9]
            # 2. obstacles of S the path touches at coarse resolution: refine them
            near = [i for i in idx if i not in fine and poly(i, q_far).distance(line) < touch]
            if not hit and not near:
                out[outer] = (length, path, nv)
                break
            chosen.update(hit)
            fine.update(near)
    lo, hi = out[False][0], out[True][0]
    if hi < lo - 1e-9:
        notes.append(f"upper bound {hi} below lower bound {lo}: polygon error")
    cl = clearance(world, out[True][1])
    if cl < r * (1 - 1e-9) - 1e-9:
        notes.append(f"the upper path comes {cl:.9f} m from an obstacle, less than r = {r} m")
    return ExactResult(lower=lo, upper=hi, path=out[True][1], obstacles_used=len(chosen), obstacles_total=n_obs,
                       vertices=max(out[False][2], out[True][2]), iterations=it,
                       seconds=time.perf_counter() - t0, notes=notes)
