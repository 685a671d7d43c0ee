"""The generated judging maps of issue 11 (benchmarks/maps.py): deterministic, valid Moving AI files,
queries inside one component with the true 8-connected optimum, tune and holdout sets disjoint."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import maps as M  # noqa: E402
from reference import dijkstra  # noqa: E402

from mnhs_ompl.worlds.movingai import read_map, read_scenario  # noqa: E402

SMALL = [("rooms", 64, {"k": 8}), ("clutter", 64, {"density": 0.3}), ("maze", 65, {"w": 3}),
         ("caves", 256, {}), ("city", 96, {})]


@pytest.mark.parametrize("kind,side,params", SMALL)
def test_maps_are_deterministic_and_queries_are_valid(tmp_path, kind, side, params):
    a = M.generate(kind, side, 5, **params)
    assert a.shape == (side, side) and a.dtype == bool
    assert np.array_equal(a, M.generate(kind, side, 5, **params))
    assert not np.array_equal(a, M.generate(kind, side, 6, **params))
    assert 0.02 < a.mean() < 0.8
    spec = M.MapSpec(kind, side, 5, params)
    scen = M.build(spec, tmp_path, 6)
    b = read_map(scen.with_name(f"{spec.name}.map"))
    assert np.array_equal(a, b)
    qs = read_scenario(scen)
    assert len(qs) >= 3
    lab, _ = M.components(b)
    for q in qs:
        (sx, sy), (gx, gy) = q.start, q.goal
        assert lab[sy, sx] == lab[gy, gx] > 0
        assert q.optimal == pytest.approx(dijkstra(b, q.start, q.goal), abs=1e-6)


def test_maze_corridors_have_the_asked_width():
    b = M.maze_map(41, 4, seed=1)  # 8 x 8 rooms of 4 x 4 cells and 1-cell walls
    assert b[0].all() and b[:, 0].all() and b[5].sum() >= 41 // 2
    assert not b[1:5, 1:5].any()


def test_rooms_all_connect_and_sets_are_disjoint():
    b = M.rooms_map(100, 16, seed=3)
    _, size = M.components(b)
    assert len(size) == 2  # one component: the doors of a spanning tree connect every room
    tune = {(s.kind, s.side, s.seed) for s in M.SETS["tune"]}
    hold = {(s.kind, s.side, s.seed) for s in M.SETS["holdout"]}
    assert not {s for _, _, s in tune} & {s for _, _, s in hold}
    assert {k for k, _, _ in tune} == {k for k, _, _ in hold} == set(M.KINDS)
