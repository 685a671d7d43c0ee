"""MNHS (paper section 2) on the leaf graph and the unit grid."""
import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.errors import InvalidEndpointError, NoPathError
from mnhs_ompl.cspace import CSpaceGrid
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
    # an open field with the goal behind a long wall: A* dives at the wall, more neurons spread out
    b = np.zeros((40, 40), bool)
    b[5:35, 20] = True
    grid = CSpaceGrid(b)
    s, g = (2.5, 20.5), (37.5, 20.5)
    runs = {a: mnhs(CellMap(grid, 1), s, g, alpha=a, record_order=True) for a in (1, 5, 50)}
    distinct = {a: int(np.count_nonzero(r.order)) for a, r in runs.items()}
    # the higher cost bands get their own neurons, so strictly more of the field is explored
    assert distinct[1] < distinct[5] < distinct[50]
    # and vertices are re-expanded (steps 11-15: a closed vertex reached more cheaply is re-opened)
    assert runs[5].expanded > distinct[5]
    assert runs[1].expanded == distinct[1]  # A* with a consistent heuristic never re-opens


@pytest.mark.parametrize("kind", ["random", "blocks", "maze"])
def test_kernel_follows_the_listing_expansion_for_expansion(kind):
    """The numba MNHS expands the same vertices in the same order as a plain-Python transcription of the
    paper's listing (``reference.mnhs_reference``): step 5 (the best vertex plus the best vertex of each
    of the other alpha - 1 equal cost bands), step 6, steps 10-15 (discard, re-open)."""
    from reference import mnhs_reference

    rng = np.random.default_rng(5 + len(kind))
    compared = reopened = 0
    for _ in range(12):
        b = random_map(rng, int(rng.integers(6, 28)), int(rng.integers(6, 28)), kind)
        if (~b).sum() < 2:
            continue
        s, g = _endpoints(rng, b)
        for alpha in (2, 3, 5, 8):
            ref = mnhs_reference(b, s, g, alpha)
            cm = CellMap(CSpaceGrid(b), 1)
            su, gu = (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5)
            if ref is None:
                with pytest.raises(NoPathError):
                    mnhs(cm, su, gu, alpha=alpha)
                continue
            r = mnhs(cm, su, gu, alpha=alpha, record_order=True)
            order = np.zeros(b.shape, np.int32)
            ids = np.arange(cm.n)
            order[cm.y0[ids], cm.x0[ids]] = r.order[ids]
            assert r.expanded == ref[1]
            assert np.array_equal(order, ref[0])
            assert r.length == pytest.approx(ref[2], abs=1e-9)
            compared += 1
            reopened += r.expanded > np.count_nonzero(order)
    assert compared >= 10
    if kind != "maze":  # a perfect maze has one path to every vertex: nothing to re-open
        assert reopened >= 1  # the re-opening branch was exercised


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


def _two_corridors():
    # a wall with the gap at the top; the short way along the bottom runs through gray 4 x 4 cells
    b = np.zeros((40, 40), bool)
    b[0:30, 18:22] = True
    b[10:30:3, 16] = True
    return CSpaceGrid(b), (2.0, 2.0), (38.0, 2.0)


@pytest.mark.parametrize("mode,scale", [("log", 1e6), ("literal", 1.0)])
def test_fitness_prefers_free_cells_over_gray_ones(mode, scale):
    """Eq. 4-5: when distance is cheap (log with a huge K; literal f / f_max is ~0.01 here) the grayness
    decides, so the search takes the all-free detour that plain distance (eq. 1) does not."""
    grid, s, g = _two_corridors()
    cm = CellMap(grid, 4)
    r = mnhs(cm, s, g, alpha=1, mode=mode, fitness_scale=scale)
    assert float(np.prod(cm.gray[r.cells])) == 1.0
    cm2 = CellMap(grid, 4)
    r2 = mnhs(cm2, s, g, alpha=1, mode="distance")
    assert float(np.prod(cm2.gray[r2.cells])) < 0.5
    assert r.length > r2.length + 20  # the detour is long: only grayness can make it the choice


def test_log_fitness_trades_distance_against_grayness():
    """With K = 16 (4 x chunk) one unit of -ln(grayness) is worth 16 cells: the short gray way wins."""
    grid, s, g = _two_corridors()
    cm = CellMap(grid, 4)
    r = mnhs(cm, s, g, alpha=1, mode="log", fitness_scale=16.0)
    assert float(np.prod(cm.gray[r.cells])) < 1.0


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
