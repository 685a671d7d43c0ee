"""MNHS (paper section 2) on the leaf graph and the unit grid."""
import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.errors import InvalidEndpointError, NoPathError
from mnhs_ompl.grid import CSpaceGrid
from mnhs_ompl.search.mnhs import SearchStopped, mnhs
from reference import dijkstra, random_map


def _endpoints(rng, b):
    free = np.argwhere(~b)
    i, j = rng.choice(len(free), 2, replace=False)
    (sy, sx), (gy, gx) = free[i], free[j]
    return (int(sx), int(sy)), (int(gx), int(gy))


@pytest.mark.parametrize("kind", ["random", "blocks", "wall", "maze"])
def test_alpha_one_is_optimal_and_every_alpha_is_complete(kind):
    rng = np.random.default_rng(11)
    for _ in range(12):
        b = random_map(rng, int(rng.integers(5, 25)), int(rng.integers(5, 25)), kind)
        if (~b).sum() < 2:
            continue
        s, g = _endpoints(rng, b)
        ref = dijkstra(b, s, g)
        grid = CSpaceGrid(b)
        for alpha in (1, 3, 5, 50):
            cm = CellMap(grid, 1)
            su, gu = (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5)
            if ref is None:
                with pytest.raises(NoPathError):
                    mnhs(cm, su, gu, alpha=alpha)
                continue
            r = mnhs(cm, su, gu, alpha=alpha)
            if alpha == 1:
                assert r.length == pytest.approx(ref, abs=1e-9)
            else:
                assert r.length >= ref - 1e-9
            # the path is a chain of adjacent free cells from start to goal
            assert r.cells[0] == cm.leaf_at(*su) and r.cells[-1] == cm.leaf_at(*gu)
            for a, c in zip(r.cells[:-1], r.cells[1:]):
                assert c in set(cm.neighbors(int(a)).tolist())
            assert not b[cm.y0[r.cells], cm.x0[r.cells]].any()


def test_many_neurons_explore_more_broadly_before_the_goal():
    # an open field with the goal behind a long wall: A* dives at the wall, many neurons spread out
    b = np.zeros((40, 40), bool)
    b[5:35, 20] = True
    grid = CSpaceGrid(b)
    s, g = (2.5, 20.5), (37.5, 20.5)
    a1 = mnhs(CellMap(grid, 1), s, g, alpha=1, record_order=True)
    a50 = mnhs(CellMap(grid, 1), s, g, alpha=50, record_order=True)
    # the explored cells of a large alpha reach further back (away from the goal) than those of A*
    def back_reach(res):
        cm_x = np.arange(40 * 40) % 40
        explored = res.order[: 1600] > 0
        return cm_x[explored].min()
    assert back_reach(a50) <= back_reach(a1)
    assert a50.length >= a1.length - 1e-9


def test_endpoints_and_stop():
    b = np.zeros((5, 5), bool)
    b[2, 2] = True
    cm = CellMap(CSpaceGrid(b), 1)
    with pytest.raises(InvalidEndpointError, match="start"):
        mnhs(cm, (2.5, 2.5), (0.5, 0.5))
    with pytest.raises(InvalidEndpointError, match="goal"):
        mnhs(cm, (0.5, 0.5), (7.0, 0.5))
    r = mnhs(cm, (0.5, 0.5), (0.5, 0.5))
    assert r.length == 0.0 and list(r.cells) == [cm.leaf_at(0.5, 0.5)]
    with pytest.raises(SearchStopped):
        mnhs(CellMap(CSpaceGrid(np.zeros((200, 200), bool)), 1), (0.5, 0.5), (199.5, 199.5),
             stop=lambda: True)


def test_log_fitness_prefers_free_cells_over_gray_ones():
    # two corridors of coarse cells; the direct one is gray, the detour is free
    b = np.zeros((40, 40), bool)
    b[0:30, 18:22] = True  # wall with the gap at the top, and the short way through gray cells
    b[10:30:3, 16] = True
    grid = CSpaceGrid(b)
    cm = CellMap(grid, 4)
    s, g = (2.0, 2.0), (38.0, 2.0)
    r = mnhs(cm, s, g, alpha=1, mode="log", fitness_scale=1e6)  # distance almost free: grayness decides
    assert np.all(cm.gray[r.cells] > 0)
    grey = float(np.prod(cm.gray[r.cells]))
    r2 = mnhs(CellMap(grid, 4), s, g, alpha=1, mode="distance")
    cm2 = CellMap(grid, 4)
    grey2 = float(np.prod(cm2.gray[r2.cells]))
    assert grey >= grey2


def test_one_search_stopped_under_mnhs_error():
    import importlib

    from mnhs_ompl import errors, search

    mnhs_module = importlib.import_module("mnhs_ompl.search.mnhs")

    assert search.SearchStopped is mnhs_module.SearchStopped is errors.SearchStopped
    assert issubclass(errors.SearchStopped, errors.MnhsError)


def test_search_state_reports_a_public_result():
    from mnhs_ompl.search.mnhs import SearchResult, SearchState

    b = np.zeros((6, 6), bool)
    b[:, 3] = True
    cm = CellMap(CSpaceGrid(b), 1)
    st = SearchState(cm, (0.5, 0.5), (5.5, 5.5))
    st.seed_start()
    assert st.run() is SearchResult.EXHAUSTED
    b[0, 3] = False
    cm = CellMap(CSpaceGrid(b), 1)
    st = SearchState(cm, (0.5, 0.5), (5.5, 5.5))
    st.seed_start()
    assert st.run_until(lambda: True) is SearchResult.STOPPED
    assert st.run() is SearchResult.FOUND
    assert st.path_to(st.goal_leaf)[-1] == st.goal_leaf
