"""The figure-8 experiment (paper section 6): vertices explored before the goal, MNHS vs A*."""
import numpy as np

from mnhs_ompl.experiments import (PAPER_EXPLORED, PAPER_GOAL, PAPER_START, explore, grid_maze, maze_array)


def test_paper_maze_reproduces_figure_8_counts():
    b = maze_array()
    assert b.shape == (9, 10)
    astar = explore(b, PAPER_START, PAPER_GOAL, alpha=1)
    counts = {a: explore(b, PAPER_START, PAPER_GOAL, alpha=a).explored for a in (2, 3, 5)}
    # Figure 8 numbers the goal as the 54th (A*) and 41st (MNHS) explored vertex. We count expansions
    # before the goal is popped: 54 for A* and 41 for two neurons, so the paper's claim (MNHS explores
    # fewer) holds for alpha = 2; with 3 or 5 neurons it explores as many as A* on this maze.
    assert (astar.explored, counts[2]) == (PAPER_EXPLORED["astar"], PAPER_EXPLORED["mnhs"])
    assert counts[3] == counts[5] == astar.explored
    # every explored cell is free, steps are 1..explored without gaps
    steps = astar.order[astar.order > 0]
    assert not b[astar.order > 0].any()
    assert sorted(steps.tolist()) == list(range(1, astar.explored + 1))
    assert astar.order[PAPER_GOAL[1], PAPER_GOAL[0]] == 0  # the goal is reached, not expanded


def test_larger_mazes_give_same_length_for_alpha_one_and_complete_for_all():
    for seed in range(3):
        b = grid_maze(15, 15, seed)
        goal = (b.shape[1] - 2, b.shape[0] - 2)
        a1 = explore(b, (1, 1), goal, 1)
        for alpha in (2, 5):
            r = explore(b, (1, 1), goal, alpha)
            # a perfect maze has exactly one simple path: every neuron count finds it
            assert r.length == a1.length
            assert r.explored >= 1
        assert np.count_nonzero(a1.order) == a1.explored
