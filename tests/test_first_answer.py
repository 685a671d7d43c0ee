"""The anytime first answer of the components engine (issue 11: "anytime answers after that only get
shorter"; paper section 3: stopped at any time, the robot moves along the best path generated so far).

A local A* that floods a pocket pauses for a greedy search (``HMNHSParams.first_path_after``); its path
is the first collision-free answer, a stop after it returns that path complete and exact, and the final
path replaces it only when shorter.
"""
import numpy as np
import pytest

import mnhs_ompl.hierarchy.corridor as corridor
import mnhs_ompl.planning as planning
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.planning import plan_grid
from reference import random_map
from segments_reference import polyline_free_exact

START, GOAL = (10.5, 10.5), (230.5, 230.5)


def _pocket() -> np.ndarray:
    """240 x 240: a wall across the diagonal from START to GOAL (the bundled world "single", smaller).
    The way round it is short (the route runs nearly straight, so the local A* is octile-guided), and
    the octile estimate fills the pocket before the wall first (11 000 expansions, 27 x the route)."""
    y, x = np.mgrid[0:240, 0:240] + 0.5
    return (np.abs(x + y - 240) / 2**0.5 <= 5) & (np.abs(x - y) / 2**0.5 <= 60)


def _exact(b, res, start, goal) -> bool:
    ok, why = polyline_free_exact(b, res.path_uv)
    return ok and np.allclose(res.path_uv[0], start) and np.allclose(res.path_uv[-1], goal)


def test_a_flooding_local_astar_gives_a_first_answer_and_the_final_path_is_no_longer():
    b = _pocket()
    grid = CSpaceGrid(b)
    res = hmnhs(grid, START, GOAL)  # default settings: the pocket floods, the first answer runs
    plain = hmnhs(grid, START, GOAL, HMNHSParams(first_path_after=None))
    assert res.first_free_length is not None and plain.first_free_length is None
    assert res.certain and not res.stopped and _exact(b, res, START, GOAL)
    assert res.length <= res.first_free_length
    assert res.length == pytest.approx(plain.length, abs=1e-9)  # the final path is the one without it
    assert res.time_to_first_free_s is not None and res.time_to_first_free_s <= res.time_s


def test_a_stop_right_after_the_first_answer_returns_it_complete_and_exact(monkeypatch):
    b = _pocket()
    grid = CSpaceGrid(b)
    ready = []
    real = corridor._first_path

    def recording(*a, **k):
        out = real(*a, **k)
        if a[0] is grid:  # not a warm-up query (plan_grid loads the kernels on small maps first)
            ready.append(out)
        return out

    monkeypatch.setattr(corridor, "_first_path", recording)
    asked_after = []

    def stop() -> bool:
        if ready:
            asked_after.append(1)
        return bool(ready)

    res = hmnhs(grid, START, GOAL, stop=stop)
    assert len(ready) == 1 and ready[0] is not None and len(asked_after) == 1  # stopped at its first ask
    assert res.stopped and res.certain and _exact(b, res, START, GOAL)
    assert res.length == pytest.approx(ready[0][2]) and res.first_free_length == pytest.approx(res.length)
    final = hmnhs(grid, START, GOAL)
    assert final.length < res.length  # the stop cut a longer search short: the first answer is all there is
    ready.clear()
    asked_after.clear()
    monkeypatch.setattr(planning, "_deadline", lambda limit: stop)
    out = plan_grid(grid, START, GOAL, "hmnhs", time_limit=5.0)
    assert out.status == "exact" and len(ready) == 1
    assert out.length == pytest.approx(res.length * grid.resolution)


@pytest.mark.parametrize("kind,seed", [("random", 3), ("random", 5), ("blocks", 7), ("blocks", 11)])
def test_the_final_path_is_never_longer_than_the_first_answer(kind, seed):
    """With the first answer forced on every long query (``first_path_after=0``): every answer exact,
    the final path no longer than the first and as long as without the first answer."""
    rng = np.random.default_rng(seed)
    b = random_map(rng, 160, 160, kind)
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    forced = HMNHSParams(first_path_after=0.0)
    plain = HMNHSParams(first_path_after=None)
    firsts = 0
    for _ in range(12):
        (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
        s, g = (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5)
        try:
            ref = hmnhs(grid, s, g, plain)
        except Exception as e:  # noqa: BLE001 - the same answer (NoPathError) is required of both
            with pytest.raises(type(e)):
                hmnhs(grid, s, g, forced)
            continue
        res = hmnhs(grid, s, g, forced)
        assert res.certain and _exact(b, res, s, g)
        assert res.length == pytest.approx(ref.length, abs=1e-9)
        if res.first_free_length is not None:
            firsts += 1
            assert res.length <= res.first_free_length + 1e-9
    assert firsts > 0


def test_warm_up_runs_the_first_answer():
    """warm_up's query for the first answer's kernels (loaded inside a time limit they cost tens of
    milliseconds, issue 15) does reach the greedy search."""
    from dataclasses import replace

    from mnhs_ompl.hierarchy import generations as G

    q = replace(HMNHSParams(alpha=2, beta=3), chunk=6, first_path_after=0.0)
    res = hmnhs(G._warm_block(), *G.WARM_FIRST, q, stop=lambda: False)
    assert res.first_free_length is not None and res.certain
