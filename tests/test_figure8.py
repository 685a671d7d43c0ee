"""The figure-8 experiment (paper section 6): vertices explored before the goal, MNHS vs A*."""
import numpy as np

from mnhs_ompl.experiments import (PAPER_EXPLORED, PAPER_GOAL, PAPER_GOAL_LABEL, PAPER_START, explore,
                                   maze_array)
from mnhs_ompl.worlds.generate import grid_maze
from reference import mnhs_reference


def test_paper_maze_alpha_sweep_follows_the_listing():
    """Figure 8 labels the goal 54 (A*) and 41 (MNHS): 53 and 40 vertices explored before it. We compare
    that same quantity (``explored``; ``goal_step`` = explored + 1 is the label) for alpha = 1..10, each
    run checked against the plain-Python listing, not against a number typed in here."""
    b = maze_array()
    assert b.shape == (9, 10)
    assert PAPER_EXPLORED == {k: v - 1 for k, v in PAPER_GOAL_LABEL.items()}
    free = int((~b).sum())
    sweep = {}
    for a in range(1, 11):
        r = explore(b, PAPER_START, PAPER_GOAL, alpha=a)
        order, explored, length = mnhs_reference(b, PAPER_START, PAPER_GOAL, a)
        assert r.explored == explored and np.array_equal(r.order, order)
        assert r.goal_step == r.explored + 1
        assert length == r.length
        sweep[a] = r.explored
    # A* explores every other free cell first: the goal is the last free cell, as in figure 8(b) whose
    # labels cover all free cells (its label 07 is printed twice, so the goal reads 54, not 55)
    assert sweep[1] == free - 1
    assert abs(sweep[1] - PAPER_EXPLORED["astar"]) == 1
    # some number of neurons explores fewer vertices than A* on this maze (the paper's claim) ...
    better = [a for a in sweep if sweep[a] < sweep[1]]
    assert better
    # ... and the best of them is within one vertex of the paper's MNHS count
    assert min(abs(sweep[a] - PAPER_EXPLORED["mnhs"]) for a in better) <= 1
    astar = explore(b, PAPER_START, PAPER_GOAL, alpha=1)
    steps = astar.order[astar.order > 0]
    assert not b[astar.order > 0].any()
    assert sorted(steps.tolist()) == list(range(1, astar.explored + 1))
    assert astar.order[PAPER_GOAL[1], PAPER_GOAL[0]] == 0  # the goal is reached, not expanded


def test_larger_mazes_give_same_length_for_every_alpha_and_follow_the_listing():
    for seed in range(3):
        b = grid_maze(15, 15, seed)
        goal = (b.shape[1] - 2, b.shape[0] - 2)
        a1 = explore(b, (1, 1), goal, 1)
        for alpha in (2, 5):
            r = explore(b, (1, 1), goal, alpha)
            # a perfect maze has exactly one simple path: every neuron count finds it
            assert r.length == a1.length
            assert r.explored == mnhs_reference(b, (1, 1), goal, alpha)[1]
            # no vertex is expanded twice on a tree, and every expansion is numbered
            assert np.count_nonzero(r.order) == r.explored
        assert np.count_nonzero(a1.order) == a1.explored
