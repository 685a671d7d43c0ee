"""Merged boxes of grid-sourced worlds (issue 2): disjoint, covering exactly the blocked cells, few."""

import numpy as np
import pytest
import shapely

from mnhs_ompl.worlds.generate import make_world
from mnhs_ompl.worlds.gridworld import make_grid_world
from mnhs_ompl.worlds.merge import merge_cells, merge_rectangles
from mnhs_ompl.worlds.model import Robot
from mnhs_ompl.worlds.raster import border_band, dilate_cells, rasterize_obstacles


def _raster(w, inflation):
    return rasterize_obstacles(w.obstacles, w.shape, w.resolution, w.origin, inflation)


def _paint(rects, shape):
    count = np.zeros(shape, np.int32)
    for ix, iy, w, h in rects.tolist():
        assert w >= 1 and h >= 1
        count[iy : iy + h, ix : ix + w] += 1
    return count


@pytest.mark.parametrize("seed", range(8))
def test_rectangles_cover_exactly_without_overlap(seed):
    rng = np.random.default_rng(seed)
    ny, nx = (int(v) for v in rng.integers(1, 60, 2))
    b = rng.random((ny, nx)) < rng.uniform(0.0, 1.0)
    if seed % 2:
        # blocky structure too, not only noise
        for _ in range(5):
            x, y = rng.integers(0, nx), rng.integers(0, ny)
            b[y : y + rng.integers(1, 20), x : x + rng.integers(1, 20)] = True
    rects = merge_rectangles(b)
    count = _paint(rects, b.shape)
    assert count.max(initial=0) <= 1
    assert np.array_equal(count == 1, b)
    assert int((rects[:, 2] * rects[:, 3]).sum()) == int(b.sum())


def test_simple_shapes_merge_to_few_rectangles():
    assert merge_rectangles(np.zeros((5, 5), bool)).shape == (0, 4)
    assert merge_rectangles(np.ones((1000, 1000), bool)).tolist() == [[0, 0, 1000, 1000]]
    b = np.zeros((10, 10), bool)
    b[2:5, 3:9] = True
    b[7, :] = True
    assert sorted(merge_rectangles(b).tolist()) == [[0, 7, 10, 1], [3, 2, 6, 3]]
    with pytest.raises(ValueError):
        merge_rectangles(np.zeros(4, bool))


def test_a_1000_by_1000_maze_is_a_modest_number_of_bodies():
    occ = make_world("maze").occupancy
    assert occ.shape == (1000, 1000) and occ.sum() > 50_000
    rects = merge_rectangles(occ)
    assert len(rects) < 2_000, len(rects)
    assert np.array_equal(_paint(rects, occ.shape) == 1, occ)


def test_merged_obstacles_are_boxes_in_metres_and_rasterise_back_to_the_grid():
    rng = np.random.default_rng(11)
    b = rng.random((24, 31)) < 0.3
    res, origin = 0.05, (-1.0, 2.5)
    obs = merge_cells(b, res, origin, height=0.7)
    rects = merge_rectangles(b)
    assert len(obs) == len(rects)
    for o, (ix, iy, w, h) in zip(obs, rects.tolist()):
        assert o.kind == "cells" and o.height == 0.7
        x0, y0 = origin[0] + ix * res, origin[1] + iy * res
        assert shapely.equals_exact(
            o.geometry.normalize(),
            shapely.box(x0, y0, x0 + w * res, y0 + h * res).normalize(),
            tolerance=1e-9,
        )
        assert o.center == pytest.approx((x0 + w * res / 2, y0 + h * res / 2))
        assert o.size == pytest.approx((w * res, h * res))
    world = make_grid_world(b, name="t", source="<test>", resolution=res, origin=origin, robot=Robot(0.1))
    assert [(o.center, o.size) for o in world.obstacles] == [(o.center, o.size) for o in obs]
    # the boxes describe the same occupancy as the grid, and their C-space is the dilated grid (+ wall band)
    assert np.array_equal(_raster(world, 0.0), b)
    assert np.array_equal(_raster(world, 0.1), dilate_cells(b, 2.0))
    assert np.array_equal(world.cspace.blocked, dilate_cells(b, 2.0) | border_band(b.shape, 2.0))
    assert shapely.union_all([o.geometry for o in obs]).area == pytest.approx(b.sum() * res * res)
