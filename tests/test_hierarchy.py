"""Hierarchical MNHS (paper sections 3-5): completeness, degenerate cases, traces, stop rule."""
import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.errors import InvalidEndpointError, NoPathError
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.pathgeom import polyline_free
from mnhs_ompl.search.mnhs import SearchStopped, mnhs
from reference import dijkstra, polyline_free_sampled, random_map


def _check_path(b, res, s, g):
    assert res.certain and not res.stopped
    assert np.allclose(res.path_uv[0], s) and np.allclose(res.path_uv[-1], g)
    assert polyline_free(b, res.path_uv)
    assert polyline_free_sampled(b, res.path_uv)
    assert res.length <= res.raw_length + 1e-9


def _check_honest(b, res, s, g):
    """A paper-literal answer may cross blocked cells or cut corners; it may only claim what it is."""
    assert np.allclose(res.path_uv[0], s) and np.allclose(res.path_uv[-1], g)
    assert res.certain == polyline_free(b, res.path_uv)
    if res.certain:
        assert polyline_free_sampled(b, res.path_uv)


@pytest.mark.parametrize("kind", ["random", "blocks", "wall", "maze"])
@pytest.mark.parametrize("chunk", [4, 7, 16])
def test_resolution_complete_on_random_maps(kind, chunk):
    """Whenever unit-grid search finds a path HMNHS returns a free one; when none exists, NoPathError.
    The paper-literal reading keeps blocked cells as vertices, so it always returns a path, and says
    whether it is collision-free (never when none exists)."""
    rng = np.random.default_rng(100 + chunk)
    n_path = n_none = n_lit_free = 0
    for _ in range(10):
        ny, nx = int(rng.integers(8, 48)), int(rng.integers(8, 48))
        b = random_map(rng, ny, nx, kind)
        free = np.argwhere(~b)
        if len(free) < 2:
            continue
        i, j = rng.choice(len(free), 2, replace=False)
        s = (free[i][1] + rng.uniform(0.05, 0.95), free[i][0] + rng.uniform(0.05, 0.95))
        g = (free[j][1] + rng.uniform(0.05, 0.95), free[j][0] + rng.uniform(0.05, 0.95))
        ref = dijkstra(b, (int(s[0]), int(s[1])), (int(g[0]), int(g[1])))
        grid = CSpaceGrid(b)
        for params in (HMNHSParams(chunk=chunk), HMNHSParams(chunk=chunk, alpha=1, beta=0, flat_below=0),
                       HMNHSParams(chunk=chunk, corridor_ring=0, corridor_weight=1.0, route_weight=1.0, flat_below=0),
                       HMNHSParams.leaves(chunk=chunk), HMNHSParams.leaves(chunk=chunk, alpha=1, beta=0),
                       HMNHSParams.leaves(chunk=chunk, fitness="literal", refine_free=True, refine_depth=1)):
            if ref is None:
                with pytest.raises(NoPathError):
                    hmnhs(grid, s, g, params)
                n_none += 1
            else:
                _check_path(b, hmnhs(grid, s, g, params), s, g)
                n_path += 1
        lit = hmnhs(grid, s, g, HMNHSParams.paper_literal(chunk=chunk))
        _check_honest(b, lit, s, g)
        if ref is None:
            assert not lit.certain
        n_lit_free += lit.certain
    assert n_path > 0
    if kind == "wall":
        assert n_none > 0


def test_chunk_one_is_flat_mnhs():
    rng = np.random.default_rng(4)
    b = random_map(rng, 30, 30, "random")
    b[0, 0] = b[29, 29] = False
    grid = CSpaceGrid(b)
    if dijkstra(b, (0, 0), (29, 29)) is None:
        b[:, :] = False
        grid = CSpaceGrid(b)
    p = HMNHSParams.leaves(chunk=1, alpha=3)
    res = hmnhs(grid, (0.5, 0.5), (29.5, 29.5), p)
    flat = mnhs(CellMap(grid, 1), (0.5, 0.5), (29.5, 29.5), alpha=3, mode="log", fitness_scale=p.scale)
    assert len(res.generations) == 1
    assert list(res.cells) == list(flat.cells)


def test_degenerate_maps_and_endpoints():
    one = CSpaceGrid(np.zeros((1, 1), bool))
    r = hmnhs(one, (0.2, 0.3), (0.8, 0.9))
    assert r.certain and r.length == pytest.approx(np.hypot(0.6, 0.6))
    r = hmnhs(one, (0.5, 0.5), (0.5, 0.5))
    assert r.length == 0.0 and r.certain
    thin = np.zeros((1, 300), bool)
    r = hmnhs(CSpaceGrid(thin), (0.5, 0.5), (299.5, 0.5))
    assert r.certain and r.length == pytest.approx(299.0)
    thin[0, 150] = True
    with pytest.raises(NoPathError):
        hmnhs(CSpaceGrid(thin), (0.5, 0.5), (299.5, 0.5))
    tall = np.zeros((257, 1), bool)
    assert hmnhs(CSpaceGrid(tall), (0.5, 0.5), (0.5, 256.5)).length == pytest.approx(256.0)
    b = np.zeros((20, 20), bool)
    b[5, 5] = True
    grid = CSpaceGrid(b)
    with pytest.raises(InvalidEndpointError, match="start"):
        hmnhs(grid, (5.5, 5.5), (1, 1))
    with pytest.raises(InvalidEndpointError, match="goal"):
        hmnhs(grid, (1, 1), (5.5, 5.5))
    with pytest.raises(InvalidEndpointError, match="outside"):
        hmnhs(grid, (1, 1), (25, 5))
    # start and goal in one coarse cell that is not free: it is refined until the path is certain
    for p in (HMNHSParams(chunk=20), HMNHSParams(chunk=20, flat_below=0), HMNHSParams.leaves(chunk=20)):
        r = hmnhs(grid, (4.5, 4.5), (6.5, 6.5), p)
        assert r.certain and polyline_free(b, r.path_uv)


def test_traces_record_each_generation():
    rng = np.random.default_rng(8)
    b = rng.random((120, 120)) < 0.15
    b[:3, :3] = False
    b[-3:, -3:] = False
    grid = CSpaceGrid(b)
    s, g = (1.5, 1.5), (118.5, 118.5)
    assert dijkstra(b, (1, 1), (118, 118)) is not None  # the seed gives a connected map
    res = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30, record_leaves=True))
    gens = res.generations
    assert len(gens) >= 2
    assert [t.index for t in gens] == list(range(1, len(gens) + 1))
    assert all(t.leaves >= 16 for t in gens)
    assert all(gens[i].leaves <= gens[i + 1].leaves for i in range(len(gens) - 1))
    assert all(gens[i].elapsed_s <= gens[i + 1].elapsed_s for i in range(len(gens) - 1))
    assert gens[0].passed == 0 and all(t.passed > 0 for t in gens[1:])
    for t in gens:
        assert 0.0 <= t.grayness <= 1.0 and 0.0 <= t.fitness <= 1.0
        assert t.leaf_rects is not None and t.leaf_rects.shape[1] == 5
        # leaves tile the map
        assert int((t.leaf_rects[:, 2] * t.leaf_rects[:, 3]).sum()) == 120 * 120
        assert t.cell_rects.shape == (len(t.cells), 4)
    assert gens[-1].grayness == pytest.approx(1.0)  # the final path is certain


def test_stop_returns_best_so_far_or_raises():
    b = np.zeros((400, 400), bool)
    b[50:350, 200] = True
    grid = CSpaceGrid(b)
    with pytest.raises(SearchStopped):
        hmnhs(grid, (1, 1), (399, 399), stop=lambda: True)
    def after_first_generation():
        return len(seen) >= 1

    seen = []
    for p in (HMNHSParams(), HMNHSParams.leaves(chunk=50)):
        seen = []
        res = hmnhs(grid, (1, 1), (399, 399), p, stop=after_first_generation, on_generation=seen.append)
        # the generation-1 path, certain only when it passes the exact segment test (issue 13)
        assert res.stopped and (not res.certain or polyline_free(b, res.path_uv))
        assert len(res.generations) == 1
        assert res.path_uv.shape[0] >= 2
        full = hmnhs(grid, (1, 1), (399, 399), p)
        assert full.certain and len(full.generations) > 1


def test_params_are_validated():
    for bad in ({"alpha": 0}, {"beta": -1}, {"chunk": 0}, {"fitness": "x"}, {"fitness_scale": 0},
                {"engine": "x"}, {"chunk": 0}, {"corridor_ring": -1}, {"corridor_weight": 0.5},
                {"route_weight": 0.9}, {"goal_neuron": "x"}, {"corridor_heuristic": "x"}, {"route_fitness": "x"},
                {"tighten_passes": 0}):
        with pytest.raises(ValueError):
            HMNHSParams(**bad)


def _scatter_120():
    rng = np.random.default_rng(8)
    b = rng.random((120, 120)) < 0.15
    b[:3, :3] = False
    b[-3:, -3:] = False
    return b, CSpaceGrid(b), (1.5, 1.5), (118.5, 118.5)


@pytest.mark.parametrize("mode", ["log", "literal"])
def test_search_key_at_the_goal_is_eq5_of_the_found_path(mode):
    """The kernel ranks by eq. 5 of the path so far: its key at the goal, read back as C, equals
    ``path_fitness`` (eq. 4: the product of the path cells' grayness; eq. 5) of the path it returns."""
    from mnhs_ompl.hierarchy.fitness import path_fitness
    from mnhs_ompl.search.mnhs import SearchState, fitness_bound

    _, grid, s, g = _scatter_120()
    cm = CellMap(grid, 30)
    cm.decompose(np.arange(cm.n))  # mixed sizes and gray values along the way
    fmax = fitness_bound(grid)
    # one neuron: with several, the goal can be popped while a vertex of its chain waits re-opened with
    # a better key, and the chain then no longer matches the key the goal was reached with
    st = SearchState(cm, s, g, alpha=1, mode=mode, fitness_scale=120.0, fmax=fmax)
    st.seed_start()
    st.run()
    cells = st.path_to(st.goal_leaf)
    grays = cm.gray[cells]
    assert grays.min() < 1.0  # the test means something only when grayness enters
    pf = path_fitness(float(st.g[st.goal_leaf]), grays, mode=mode, scale=120.0, fmax=fmax)
    assert pf.grayness == pytest.approx(float(np.prod(grays)))
    key = float(st.key[st.goal_leaf])
    c = key if mode == "literal" else 1.0 - np.exp(-key)
    assert c == pytest.approx(pf.fitness, rel=1e-12)
    fn = pf.cost / fmax if mode == "literal" else 1.0 - np.exp(-pf.cost / 120.0)
    assert pf.fitness == pytest.approx(fn * pf.grayness + 1.0 - pf.grayness)


def test_beta_points_are_spread_from_best_to_worst_and_seed_the_next_generation():
    """Section 3.4: beta open vertices from the best to the worst cost; their traced paths join the
    reduced graph set, so more beta hands more vertices to the next generation."""
    from mnhs_ompl.hierarchy.transfer import select_beta
    from mnhs_ompl.search.mnhs import SearchState

    _, grid, s, g = _scatter_120()
    st = SearchState(CellMap(grid, 10), s, g, alpha=5, mode="log", fitness_scale=40.0)
    st.seed_start()
    st.run(max_rounds=40)
    order = st.open_in_order()
    assert order.size > 20
    picks = select_beta(st, 6)
    assert picks.size == 6
    assert picks[0] == order[0] and picks[-1] == order[-1]
    assert np.all(np.diff(st.key[picks]) >= 0)
    assert select_beta(st, 0).size == 0
    passed = [hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30, beta=beta)).generations[1].passed for beta in (0, 3, 10)]
    assert passed[0] < passed[1] < passed[2]


def test_paper_literal_sets_every_setting_to_the_paper():
    from mnhs_ompl.hierarchy.generations import PAPER

    p, d = HMNHSParams.paper_literal(), HMNHSParams()
    assert set(PAPER) >= {"fitness", "refine_free", "refine_depth", "shorten", "waypoints", "enter_blocked",
                          "corner_rule", "endpoints", "beta_spacing", "local_search"}
    for k, v in PAPER.items():
        assert getattr(p, k) == v and getattr(d, k) != v, k
    assert HMNHSParams.paper_literal(chunk=7).chunk == 7
    assert HMNHSParams.paper_literal(corner_rule=True).corner_rule is True
    _, grid, s, g = _scatter_120()
    lit = hmnhs(grid, s, g, HMNHSParams.paper_literal(chunk=30))
    dflt = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30))
    # one split per generation, free cells too: many more generations to reach unit-size path cells
    assert len(lit.generations) > 3 * len(dflt.generations)


@pytest.mark.parametrize("literal", [False, True])
def test_every_decomposable_path_cell_is_split_before_the_next_generation(literal):
    """Section 3.3: the cells of a generation's path are decomposed into 4 (default: the gray ones,
    paper: all of them), so none of them is a leaf afterwards (splits are never undone)."""
    _, grid, s, g = _scatter_120()
    p = HMNHSParams.paper_literal(chunk=30) if literal else HMNHSParams.leaves(chunk=30)
    res = hmnhs(grid, s, g, p)
    cm = res.cellmap
    assert len(res.generations) >= 2
    for t in res.generations[:-1]:
        big = (cm.w[t.cells] > 1) | (cm.h[t.cells] > 1)
        gray = cm.gray[t.cells] < 1.0
        todo = big & (gray | literal)
        assert todo.any()
        assert not cm.alive[t.cells[todo]].any()
        if not literal:  # our default keeps fully free cells whole
            assert cm.alive[t.cells[big & ~gray]].all()


# -- the paper-literal settings, one by one (README, "Where we deviate"; issue 13) ----------------------

def test_waypoints_centres_put_each_generation_path_through_cell_centres():
    _, grid, s, g = _scatter_120()
    res = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30, waypoints="centres"))
    cm = res.cellmap
    for t in res.generations:
        centres = np.stack([cm.x0[t.cells] + 0.5 * cm.w[t.cells], cm.y0[t.cells] + 0.5 * cm.h[t.cells]], 1)
        pts = np.vstack([[s], centres, [g]])
        pts = pts[np.r_[True, np.hypot(*np.diff(pts, axis=0).T) > 1e-12]]  # a unit start cell's centre is s
        assert np.allclose(t.path_uv, pts)
    dflt = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30))
    assert not np.array_equal(dflt.generations[0].path_uv, res.generations[0].path_uv)


def test_enter_blocked_keeps_blocked_cells_as_vertices_with_fitness_one():
    b = np.zeros((40, 40), bool)
    b[:, 20] = True  # no way across
    grid = CSpaceGrid(b)
    with pytest.raises(NoPathError):
        hmnhs(grid, (2.5, 20.5), (37.5, 20.5), HMNHSParams.leaves(chunk=8))
    for fitness in ("literal", "log"):
        res = hmnhs(grid, (2.5, 20.5), (37.5, 20.5), HMNHSParams.leaves(chunk=8, enter_blocked=True, fitness=fitness))
        last = res.generations[-1]
        assert last.grayness == 0.0 and last.fitness == pytest.approx(1.0)  # eq. 5 with Grey(P) = 0
        assert (res.cellmap.gray[last.cells] == 0.0).any()
        assert not res.certain and not polyline_free(b, res.path_uv)


def test_corner_rule_off_moves_between_diagonally_blocked_cells():
    b = np.array([[0, 1], [1, 0]], bool)  # free (0, 0) and (1, 1) touch only at a corner
    grid = CSpaceGrid(b)
    with pytest.raises(NoPathError):
        hmnhs(grid, (0.5, 0.5), (1.5, 1.5), HMNHSParams.leaves(chunk=1))
    res = hmnhs(grid, (0.5, 0.5), (1.5, 1.5), HMNHSParams.leaves(chunk=1, corner_rule=False))
    assert len(res.cells) == 2 and res.length == pytest.approx(np.sqrt(2.0))
    assert not res.certain  # the exact test forbids the squeeze: the answer says so


def test_endpoints_centres_measure_from_the_cell_centres():
    grid = CSpaceGrid(np.zeros((20, 20), bool))
    s, g = (1.0, 1.0), (19.0, 19.0)
    exact = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=10))
    centres = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=10, endpoints="centres"))
    assert exact.generations[0].cost == pytest.approx(np.hypot(18.0, 18.0))
    assert centres.generations[0].cost == pytest.approx(np.hypot(10.0, 10.0))  # (5, 5) to (15, 15)
    assert np.allclose(centres.path_uv[[0, -1]], [s, g])  # the robot still starts and ends at its points


def test_beta_spacing_by_cost_takes_the_first_vertex_at_each_equally_spaced_cost():
    from mnhs_ompl.hierarchy.transfer import select_beta
    from mnhs_ompl.search.mnhs import SearchState

    _, grid, s, g = _scatter_120()
    st = SearchState(CellMap(grid, 10), s, g, alpha=5, mode="log", fitness_scale=40.0)
    st.seed_start()
    st.run(max_rounds=40)
    order = st.open_in_order()
    order = order[order != st.goal_leaf]  # the goal is never a beta point
    keys = st.key[order]
    picks = select_beta(st, 6, "cost")
    targets = np.linspace(keys[0], keys[-1], 6)
    want = np.unique([order[min(int(np.searchsorted(keys, t)), order.size - 1)] for t in targets])
    assert sorted(picks.tolist()) == sorted(want.tolist())
    assert picks.tolist() != select_beta(st, 6, "rank").tolist()


def test_local_search_entire_expands_outside_the_reduced_set():
    from mnhs_ompl.search.mnhs import SearchState

    _, grid, s, g = _scatter_120()
    cm = CellMap(grid, 10)
    first = SearchState(cm, s, g, alpha=5, mode="log", fitness_scale=40.0)
    first.seed_start()
    first.run()
    path = first.path_to(first.goal_leaf)
    reduced = path[: len(path) // 2]  # half the path: its other half lies outside the set
    outside = np.setdiff1d(np.arange(cm.n), reduced)
    runs = {}
    for entire in (False, True):
        st = SearchState(cm, s, g, alpha=5, mode="log", fitness_scale=40.0)
        seeds = st.seed_from(reduced, entire=entire)
        runs[entire] = (seeds, int((st.order[outside] > 0).sum()))
    assert runs[False][1] == 0  # parked: nothing outside the set is expanded
    assert runs[True][1] > 0 and runs[True][0].expanded > runs[False][0].expanded
    assert runs[True][0].passed > runs[False][0].passed


def test_certainty_ends_the_run_at_the_first_path_that_gray():
    _, grid, s, g = _scatter_120()
    full = hmnhs(grid, s, g, HMNHSParams.paper_literal(chunk=30))
    grays = [t.grayness for t in full.generations]
    level = 0.5 * (min(grays) + 1.0)
    want = next(i for i, x in enumerate(grays, 1) if x >= level)
    assert want < len(grays)
    res = hmnhs(grid, s, g, HMNHSParams.paper_literal(chunk=30, certainty=level))
    assert len(res.generations) == want and res.reached_certainty and not res.stopped
    assert res.generations[-1].grayness >= level > max(t.grayness for t in res.generations[:-1])
    with pytest.raises(ValueError):
        HMNHSParams(certainty=0.0)


def test_literal_fmax_octile_is_twice_the_octile_distance():
    from mnhs_ompl.search.mnhs import fitness_bound

    _, grid, s, g = _scatter_120()
    dx, dy = abs(g[0] - s[0]), abs(g[1] - s[1])
    octile = max(dx, dy) + (np.sqrt(2) - 1) * min(dx, dy)
    for norm, fmax in (("octile", 2 * octile), ("free_cells", fitness_bound(grid))):
        res = hmnhs(grid, s, g, HMNHSParams.leaves(chunk=30, fitness="literal", literal_fmax=norm))
        for t in res.generations:
            fn = min(1.0, t.cost / fmax)
            assert t.fitness == pytest.approx(fn * t.grayness + 1 - t.grayness)


def test_a_stopped_run_returns_its_best_verified_path_shortened():
    b = np.zeros((400, 400), bool)
    b[50:350, 200] = True
    grid = CSpaceGrid(b)
    p = HMNHSParams.leaves(chunk=50, fitness="literal", refine_free=True, refine_depth=1)
    seen = []
    res = hmnhs(grid, (1, 1), (399, 399), p, stop=lambda: len(seen) >= 4, on_generation=seen.append)
    assert res.stopped and len(res.generations) == 4
    assert res.generations[-1].grayness == 1.0  # a free raw path exists: return it shortened and verified
    assert res.certain and polyline_free(b, res.path_uv) and polyline_free_sampled(b, res.path_uv)
    assert res.length < res.generations[-1].length - 1.0
    assert res.from_generation == 4
    # stopped after generation 1, whose path is gray: nothing verified, the raw path says so
    seen.clear()
    one = hmnhs(grid, (1, 1), (399, 399), p, stop=lambda: len(seen) >= 1, on_generation=seen.append)
    assert one.generations[0].grayness < 1.0
    assert not one.certain and one.stopped
