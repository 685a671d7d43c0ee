"""Exact rasterisation (issue 2): ``rasterize_obstacles``, ``dilate_cells`` and ``border_band`` against
brute force: a cell is blocked iff the distance from its closed square to an obstacle is < r (r = 0:
iff the square overlaps the obstacle's interior)."""

import math

import numpy as np
import pytest
import shapely
from shapely import affinity

from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World
from mnhs_ompl.worlds.raster import border_band, dilate_cells, rasterize_obstacles


def _raster(w, inflation):
    return rasterize_obstacles(w.obstacles, w.shape, w.resolution, w.origin, inflation)


def _cell_boxes(world):
    ny, nx = world.shape
    res = world.resolution
    ox, oy = world.origin
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    return shapely.box(ox + ix * res, oy + iy * res, ox + (ix + 1) * res, oy + (iy + 1) * res)


def brute_raster(world, r):
    boxes = _cell_boxes(world)
    out = np.zeros(world.shape, bool)
    for o in world.obstacles:
        if o.kind == "circle":
            # the true disc (the shapely polygon of a circle is only an inscribed approximation)
            out |= shapely.distance(boxes, shapely.Point(o.center)) - o.radius < r
        elif r == 0:
            out |= shapely.intersects(boxes, o.geometry) & ~shapely.touches(boxes, o.geometry)
        else:
            out |= shapely.distance(boxes, o.geometry) < r
    return out


def _random_obstacles(rng, W, k):
    obs = []
    for _ in range(k):
        kind = rng.choice(["box", "circle", "polygon"])
        c = tuple(rng.uniform(-0.1 * W, 1.1 * W, 2))
        if kind == "box":
            s = tuple(rng.uniform(0.05 * W, 0.4 * W, 2))
            a = float(rng.uniform(0, math.pi))
            g = shapely.box(c[0] - s[0] / 2, c[1] - s[1] / 2, c[0] + s[0] / 2, c[1] + s[1] / 2)
            obs.append(
                Obstacle("box", affinity.rotate(g, a, origin=c, use_radians=True), center=c, size=s, angle=a)
            )
        elif kind == "circle":
            rr = float(rng.uniform(0.02 * W, 0.3 * W))
            obs.append(Obstacle("circle", shapely.Point(c).buffer(rr, quad_segs=32), center=c, radius=rr))
        else:
            # a non-convex L, rotated
            a = rng.uniform(0.1 * W, 0.35 * W)
            t = a * rng.uniform(0.2, 0.5)
            x, y = c
            pts = [(x, y), (x + a, y), (x + a, y + t), (x + t, y + t), (x + t, y + a), (x, y + a)]
            g = affinity.rotate(
                shapely.Polygon(pts), float(rng.uniform(0, 2 * math.pi)), origin=c, use_radians=True
            )
            obs.append(Obstacle("polygon", g, points=tuple(g.exterior.coords)[:-1]))
    return tuple(obs)


@pytest.mark.parametrize("seed", range(6))
def test_rasterize_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    mismatches = []
    for trial in range(25):
        res = float(rng.choice([0.05, 0.1, 1.0]))
        nx, ny = (int(v) for v in rng.integers(6, 28, 2))
        origin = (float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2))) if trial % 3 == 0 else (0.0, 0.0)
        W = max(nx, ny) * res
        obs = tuple(
            Obstacle(
                o.kind,
                affinity.translate(o.geometry, *origin),
                center=None if o.center is None else (o.center[0] + origin[0], o.center[1] + origin[1]),
                radius=o.radius,
                size=o.size,
                angle=o.angle,
                points=o.points,
            )
            for o in _random_obstacles(rng, W, 3)
        )
        w = World("t", nx * res, ny * res, res, Pose(*origin), Pose(*origin), Robot(0.0), obs, origin=origin)
        for r_cells in (0.0, 0.3, 1.0, 1.7, 5.2):
            r = r_cells * res
            fast = _raster(w, r)
            slow = brute_raster(w, r)
            if not np.array_equal(fast, slow):
                mismatches.append((trial, r_cells, int((fast & ~slow).sum()), int((slow & ~fast).sum())))
    assert not mismatches, mismatches


def test_rasterize_touching_box_does_not_block_at_zero_inflation():
    # a box exactly on cell boundaries blocks exactly the cells it covers, not their neighbours
    g = shapely.box(1.0, 1.0, 3.0, 2.0)
    w = World(
        "t",
        5,
        4,
        1.0,
        Pose(0, 0),
        Pose(0, 0),
        Robot(0.0),
        (Obstacle("box", g, center=(2.0, 1.5), size=(2.0, 1.0)),),
    )
    expect = np.zeros((4, 5), bool)
    expect[1, 1:3] = True
    assert np.array_equal(_raster(w, 0.0), expect)
    # with any inflation the 8 surrounding rings touch the box's closed boundary -> distance 0 < r
    grown = _raster(w, 0.01)
    assert np.array_equal(grown, dilate_cells(expect, 0.01))
    assert grown.sum() == 4 * 3


def brute_dilate(b, r):
    ny, nx = b.shape
    ys, xs = np.nonzero(b)
    out = b.copy()
    if r <= 0 or xs.size == 0:
        return out
    for iy in range(ny):
        for ix in range(nx):
            d = np.hypot(np.maximum(np.abs(xs - ix) - 1, 0), np.maximum(np.abs(ys - iy) - 1, 0))
            out[iy, ix] |= bool((d < r).any())
    return out


def test_dilate_cells_matches_brute_force():
    rng = np.random.default_rng(5)
    for _ in range(150):
        ny, nx = (int(v) for v in rng.integers(1, 14, 2))
        b = rng.random((ny, nx)) < rng.uniform(0.0, 0.25)
        r = float(rng.choice([0.0, 0.5, 1.0, 1.01, 1.5, 2.0, 2.3, 3.0, 7.5, 15.0]))
        assert np.array_equal(dilate_cells(b, r), brute_dilate(b, r)), (ny, nx, r)


def test_dilate_cells_radius_larger_than_a_thin_grid():
    # regression: a radius reaching beyond the grid height crashed (shifted slice of the wrong shape)
    b = np.zeros((3, 9), bool)
    b[1, 4] = True
    out = dilate_cells(b, 6.0)
    assert out.all()


def test_dilate_cells_agrees_with_rasterising_the_squares():
    rng = np.random.default_rng(2)
    b = rng.random((15, 17)) < 0.1
    iy, ix = np.nonzero(b)
    obs = tuple(
        Obstacle("cells", shapely.box(x, y, x + 1, y + 1), center=(x + 0.5, y + 0.5), size=(1, 1))
        for x, y in zip(ix.tolist(), iy.tolist())
    )
    w = World("t", 17, 15, 1.0, Pose(0, 0), Pose(0, 0), Robot(0.0), obs)
    for r in (0.0, 0.7, 1.0, 2.5):
        assert np.array_equal(_raster(w, r), dilate_cells(b, r)), r


def test_border_band_matches_brute_force():
    for ny, nx in ((1, 1), (4, 7), (10, 3), (12, 12)):
        for r in (0.0, 0.2, 1.0, 1.5, 2.0, 3.7, 30.0):
            iy, ix = np.mgrid[0:ny, 0:nx]
            # distance from the closed square [ix, ix+1] x [iy, iy+1] to the outside of [0, nx] x [0, ny]
            d = np.minimum.reduce([ix, iy, nx - (ix + 1), ny - (iy + 1)])
            assert np.array_equal(border_band((ny, nx), r), d < r), (ny, nx, r)


@pytest.mark.parametrize("origin", [(0.0, 0.0), (-1.0, 2.5), (0.35, -7.15)])
def test_geometry_on_cell_edges_does_not_depend_on_rounding(origin):
    # regression: a 0.4 m wall on cell edges at 0.05 m/cell came out 8 or 9 cells wide by rounding noise
    res = 0.05
    ox, oy = origin
    walls = []
    for k in range(1, 10):
        x = ox + k * 0.5
        walls.append(
            Obstacle(
                "box",
                shapely.box(x - 0.2, oy + 0.3, x + 0.2, oy + 4.7),
                center=(x, oy + 2.5),
                size=(0.4, 4.4),
            )
        )
    w = World("t", 5.0, 5.0, res, Pose(ox, oy), Pose(ox, oy), Robot(0.0), tuple(walls), origin=origin)
    occ = _raster(w, 0.0)
    assert set(occ.sum(axis=1)[10:90].tolist()) == {9 * 8}
    assert set(occ.sum(axis=0)[occ.sum(axis=0) > 0].tolist()) == {88}
    # a clearance of exactly 2 cells from edge-aligned walls equals the integer dilation
    assert np.array_equal(_raster(w, 2 * res), dilate_cells(occ, 2.0))
