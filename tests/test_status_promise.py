"""A status is a promise (README, "Commands"): "exact" = the whole path passes the exact segment test;
"approximate" = a valid path that stops short of the goal; "timeout" = nothing valid to return.

The stop rule is made deterministic (it fires after a fixed number of polls) so that the runs which are
cut short before any path is verified are reproducible: the paper-literal mode's per-generation paths go
through cell centres and cut through gray cells, so its early answers are not collision-free.
"""
from __future__ import annotations

import numpy as np
import pytest

from mnhs_ompl import planning
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.pathgeom import polyline_free, segment_free
from mnhs_ompl.worlds.generate import grid_maze


def _polls(n: int):
    calls = {"n": 0}

    def deadline(_time_limit):
        def stop() -> bool:
            calls["n"] += 1
            return calls["n"] > n
        return stop
    return deadline


@pytest.fixture(scope="module")
def maze() -> CSpaceGrid:
    # corridors 3 cells wide, so that the chunks of the literal mode are gray and its early paths cut them
    return CSpaceGrid(np.kron(grid_maze(12, 12, seed=3), np.ones((3, 3), bool)))


def _ends(grid: CSpaceGrid) -> tuple[tuple[float, float], tuple[float, float]]:
    free = np.argwhere(~grid.blocked)
    (y0, x0), (y1, x1) = free[0], free[-1]
    return (x0 + 0.5, y0 + 0.5), (x1 + 0.5, y1 + 0.5)


def test_valid_prefix_stops_before_the_first_blocked_segment():
    b = np.zeros((5, 5), bool)
    b[2, 2] = True
    pts = np.array([[0.5, 0.5], [0.5, 4.5], [4.5, 0.5], [4.5, 4.5]])  # the 2nd segment crosses (2, 2)
    assert segment_free(b, pts[0], pts[1]) and not segment_free(b, pts[1], pts[2])
    assert np.array_equal(planning.valid_prefix(b, pts), pts[:2])


@pytest.mark.parametrize("polls", [1, 2, 3, 5, 8, 13, 40])
def test_every_returned_path_keeps_its_status_promise(maze, monkeypatch, polls):
    monkeypatch.setattr(planning, "_deadline", _polls(polls))
    start, goal = _ends(maze)
    out = planning.plan_grid(maze, start, goal, "hmnhs", params=HMNHSParams.paper_literal(chunk=8), time_limit=1.0)
    assert out.status in ("exact", "approximate", "timeout"), out.message
    pts = np.array([w[:2] for w in out.waypoints]) if out.waypoints else np.empty((0, 2))
    if out.status == "exact":
        assert polyline_free(maze.blocked, pts) and np.allclose(pts[-1], goal)
    elif out.status == "approximate":
        assert len(pts) >= 1 and np.allclose(pts[0], start)
        assert len(pts) < 2 or polyline_free(maze.blocked, pts), out.message


def test_an_unverified_literal_answer_is_cut_to_its_valid_prefix(maze, monkeypatch):
    """Some early stop yields a literal answer that is not collision-free: it must come back as its
    valid prefix (or as timeout), never as the colliding path with status "approximate"."""
    start, goal = _ends(maze)
    seen = []
    for polls in (1, 2, 3, 5, 8, 13, 40):
        monkeypatch.setattr(planning, "_deadline", _polls(polls))
        out = planning.plan_grid(maze, start, goal, "hmnhs", params=HMNHSParams.paper_literal(chunk=8), time_limit=1.0)
        seen.append((out.status, "valid prefix" in out.message or "no valid prefix" in out.message))
    assert any(cut for _, cut in seen), seen
