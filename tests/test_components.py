"""Connectivity-aware cells and the components engine of HMNHS (issue 11)."""
from collections import deque

import numpy as np
import pytest

from mnhs_ompl.cells.components import ComponentMap, clear_cache, component_map
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.hierarchy import _anyangle as A
from mnhs_ompl.pathgeom import polyline_free, polyline_length
from mnhs_ompl.search import grid_astar
from reference import dijkstra, polyline_free_sampled, random_map


def _reference_components(b: np.ndarray, c: int) -> np.ndarray:
    """Per-chunk 4-connected labels by BFS (ids only need to agree up to renaming)."""
    ny, nx = b.shape
    lab = np.full(b.shape, -1)
    k = 0
    for y0 in range(0, ny, c):
        for x0 in range(0, nx, c):
            for y in range(y0, min(y0 + c, ny)):
                for x in range(x0, min(x0 + c, nx)):
                    if b[y, x] or lab[y, x] >= 0:
                        continue
                    lab[y, x] = k
                    q = deque([(x, y)])
                    while q:
                        u, v = q.popleft()
                        for du, dv in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                            U, V = u + du, v + dv
                            if (x0 <= U < min(x0 + c, nx) and y0 <= V < min(y0 + c, ny) and not b[V, U]
                                    and lab[V, U] < 0):
                                lab[V, U] = k
                                q.append((U, V))
                    k += 1
    return lab


@pytest.mark.parametrize("kind", ["random", "blocks", "maze"])
@pytest.mark.parametrize("chunk", [1, 3, 8])
def test_components_and_portals_match_a_reference(kind, chunk):
    rng = np.random.default_rng(7 + chunk)
    for _ in range(4):
        ny, nx = int(rng.integers(5, 40)), int(rng.integers(5, 40))
        b = random_map(rng, ny, nx, kind)
        ny, nx = b.shape
        cm = ComponentMap(CSpaceGrid(b), chunk)
        lab = cm.label.reshape(ny, nx)
        ref = _reference_components(b, chunk)
        assert cm.n == ref.max() + 1
        assert np.array_equal(lab < 0, b)
        # the same partition: a bijection between our ids and the reference's
        pairs = set(zip(lab[~b].tolist(), ref[~b].tolist()))
        assert len(pairs) == cm.n
        assert np.array_equal(np.bincount(lab[~b], minlength=cm.n), cm.size)
        # every crossing between 4-adjacent free cells of different chunks is in exactly one portal
        crossings = set()
        for y in range(ny):
            for x in range(nx):
                if b[y, x]:
                    continue
                if x + 1 < nx and (x + 1) % chunk == 0 and not b[y, x + 1]:
                    crossings.add(("v", x + 1, y))
                if y + 1 < ny and (y + 1) % chunk == 0 and not b[y + 1, x]:
                    crossings.add(("h", x, y + 1))
        covered = set()
        for a, c, x0, y0, x1, y1 in cm.portals.tolist():
            if x0 == x1:  # vertical border at x0, rows y0..y1-1
                for y in range(y0, y1):
                    assert lab[y, x0 - 1] == a and lab[y, x0] == c
                    covered.add(("v", x0, y))
            else:
                for x in range(x0, x1):
                    assert lab[y0 - 1, x] == a and lab[y0, x] == c
                    covered.add(("h", x, y0))
        assert covered == crossings
        assert len(covered) == sum(max(r[4] - r[2], r[5] - r[3]) for r in cm.portals.tolist())
        for k in range(cm.n):
            assert set(cm.neighbors(k).tolist()) <= set(range(cm.n))
        assert np.all((cm.gray > 0) & (cm.gray <= 1))


def test_component_map_is_cached_per_grid():
    clear_cache()
    g1 = CSpaceGrid(np.zeros((40, 40), bool))
    g2 = CSpaceGrid(np.zeros((40, 40), bool))
    a = component_map(g1, 8)
    assert component_map(g1, 8) is a
    assert component_map(g2, 8) is not a
    assert component_map(g1, 8, cache=False) is not a
    assert component_map(g1, 4) is not a


@pytest.mark.parametrize("kind", ["random", "blocks", "wall", "maze"])
def test_engine_is_resolution_complete_and_never_shorter_than_possible(kind):
    """Path exactly when the 8-connected unit grid has one; the unit path is never below its optimum."""
    rng = np.random.default_rng(31)
    n_path = 0
    for _ in range(12):
        ny, nx = int(rng.integers(6, 60)), int(rng.integers(6, 60))
        b = random_map(rng, ny, nx, kind)
        ny, nx = b.shape
        free = np.argwhere(~b)
        if len(free) < 2:
            continue
        i, j = rng.choice(len(free), 2, replace=False)
        s = (free[i][1] + 0.5, free[i][0] + 0.5)
        g = (free[j][1] + 0.5, free[j][0] + 0.5)
        ref = dijkstra(b, (int(s[0]), int(s[1])), (int(g[0]), int(g[1])))
        grid = CSpaceGrid(b)
        for p in (HMNHSParams(chunk=5, flat_below=0), HMNHSParams(chunk=16, alpha=1, beta=0, corridor_ring=0,
                                                                  corridor_weight=1.0, flat_below=0),
                  HMNHSParams(chunk=5, flat_below=0, corridor_heuristic="route"),
                  HMNHSParams(chunk=5, flat_below=0, corridor_heuristic="portals"),
                  HMNHSParams(chunk=5, flat_below=0, corridor_heuristic="fields"),
                  HMNHSParams(chunk=5, flat_below=0, goal_neuron="any", route_fitness=None),
                  HMNHSParams(chunk=5, flat_below=0, corridor_ring=1), HMNHSParams()):
            if ref is None:
                with pytest.raises(NoPathError):
                    hmnhs(grid, s, g, p)
                continue
            r = hmnhs(grid, s, g, p)
            assert r.certain and not r.stopped
            assert polyline_free(b, r.path_uv) and polyline_free_sampled(b, r.path_uv)
            assert np.allclose(r.path_uv[0], s) and np.allclose(r.path_uv[-1], g)
            if len(r.generations) == 1 and r.path_uv.shape == (2, 2):  # the straight segment was free
                assert r.length <= ref + 1e-9
            elif len(r.generations) == 1:  # a short query: the unit search alone (flat_below)
                assert r.generations[0].cost == pytest.approx(ref) and r.length <= ref + 1e-9
            else:
                unit = r.generations[-1].cost  # the 8-connected cell path of generation 2
                assert unit >= ref - 1e-9
                assert r.length <= unit + 1e-9
            n_path += 1
    assert n_path > 0


def _rooms(rng, side: int, k: int) -> np.ndarray:
    """Rooms of side k between 1-cell walls; each wall between two rooms has a 1-cell door with p = 0.6."""
    b = np.zeros((side, side), bool)
    per = k + 1
    b[per - 1::per, :] = True
    b[:, per - 1::per] = True
    n = -(-side // per)
    for i in range(n):
        for j in range(n):
            if (i + 1) * per - 1 < side and rng.random() < 0.6:
                b[(i + 1) * per - 1, int(rng.integers(j * per, min(j * per + k, side)))] = False
            if (j + 1) * per - 1 < side and rng.random() < 0.6:
                b[int(rng.integers(i * per, min(i * per + k, side))), (j + 1) * per - 1] = False
    return b


@pytest.mark.parametrize("seed", [1, 3])
def test_rooms_route_is_no_detour(seed):
    """Worst length <= 1.05 x the 8-connected optimum on rooms maps where the paper's step 6 (any neuron
    holding the goal ends the search) with eq. 5's grayness made the coarse route a 1.13-1.26 x detour."""
    rng = np.random.default_rng(seed)
    b = _rooms(rng, 400, 32)
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    worst, n = 0.0, 0
    for _ in range(10):
        i, j = rng.choice(len(free), 2, replace=False)
        s, g = (int(free[i][1]), int(free[i][0])), (int(free[j][1]), int(free[j][0]))
        try:
            a = grid_astar(b, s, g)
        except NoPathError:
            with pytest.raises(NoPathError):
                hmnhs(grid, (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5))
            continue
        r = hmnhs(grid, (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5))
        assert r.certain and polyline_free(b, r.path_uv)
        worst = max(worst, r.length / a.length)
        n += 1
    assert n >= 3 and worst <= 1.05


def test_corridor_optimum_on_a_maze_equals_astar():
    """With weight 1 and the corridor of the whole route, a maze's unique corridor gives A*'s length."""
    b = np.ones((41, 41), bool)
    b[1:40:2, 1:40] = False  # horizontal corridors
    for k, y in enumerate(range(2, 40, 2)):  # one opening per wall, alternating sides
        b[y, 1 if k % 2 else 39] = False
    grid = CSpaceGrid(b)
    a = grid_astar(b, (1, 1), (39, 39))
    r = hmnhs(grid, (1.5, 1.5), (39.5, 39.5), HMNHSParams(chunk=8, corridor_weight=1.0, flat_below=0))
    assert r.generations[-1].cost == pytest.approx(a.length)
    assert r.certain and r.length < a.length


def test_stop_between_generations():
    b = np.zeros((200, 200), bool)
    b[20:180, 100] = True
    grid = CSpaceGrid(b)
    with pytest.raises(SearchStopped):
        hmnhs(grid, (1, 1), (199, 199), HMNHSParams(), stop=lambda: True)
    seen = []
    r = hmnhs(grid, (1, 1), (199, 199), HMNHSParams(), stop=lambda: len(seen) >= 1, on_generation=seen.append)
    assert r.stopped and not r.certain and len(r.generations) == 1


def test_direct_segment_when_free():
    b = np.zeros((50, 80), bool)
    b[30:, 40] = True
    grid = CSpaceGrid(b)
    r = hmnhs(grid, (1.5, 1.5), (78.5, 20.5))
    assert r.certain and r.path_uv.shape == (2, 2) and len(r.generations) == 1
    r = hmnhs(grid, (1.5, 48.5), (78.5, 48.5))
    assert r.certain and len(r.generations) == 2 and r.path_uv.shape[0] > 2
    r = hmnhs(grid, (35.5, 48.5), (45.5, 48.5))  # closer than flat_below: the unit search alone
    assert r.certain and len(r.generations) == 1 and r.path_uv.shape[0] > 2
    r = hmnhs(grid, (1.5, 1.5), (78.5, 20.5), HMNHSParams(direct_check=False))
    assert r.certain and len(r.generations) == 2


def test_funnel_through_a_cell_chain_is_free_and_not_longer():
    rng = np.random.default_rng(5)
    done = 0
    for _ in range(60):
        b = rng.random((14, 14)) < 0.3
        fr = np.argwhere(~b)
        i, j = rng.choice(len(fr), 2, replace=False)
        s, g = (int(fr[i][1]), int(fr[i][0])), (int(fr[j][1]), int(fr[j][0]))
        try:
            p = grid_astar(b, s, g)
        except NoPathError:
            continue
        flat = (p.cells[:, 1] * 14 + p.cells[:, 0]).astype(np.int32)
        if flat.size < 2:
            continue
        left = np.empty((2 * flat.size, 2))
        right = np.empty((2 * flat.size, 2))
        k = A.chain_portals(flat, 14, b, left, right)
        out = np.empty((k + 2, 2))
        m = A.funnel(s[0] + 0.5, s[1] + 0.5, g[0] + 0.5, g[1] + 0.5, left, right, k, out)
        taut = out[:m]
        assert polyline_free_sampled(b, taut)
        assert polyline_length(taut) <= p.length + 1e-9
        done += 1
    assert done > 20


def test_short_paths_get_the_any_angle_steps_of_long_ones_in_one_call(monkeypatch):
    """A cell path up to FUSED_CELLS long runs taut, shortcut and tighten in one kernel call
    (``_anyangle.final_path``): the same final path as step by step, which longer paths take."""
    import mnhs_ompl.hierarchy.corridor as corridor
    from reference import polyline_free_exact

    rng = np.random.default_rng(17)
    b = random_map(rng, 120, 120, "random")
    grid = CSpaceGrid(b)
    fr = np.argwhere(~b)
    pairs = [tuple(fr[i][::-1] + 0.5 for i in rng.choice(len(fr), 2, replace=False)) for _ in range(40)]
    runs = {}
    limit = corridor.FUSED_CELLS
    for fused in (limit, 0):
        monkeypatch.setattr(corridor, "FUSED_CELLS", fused)
        runs[fused] = []
        for s, g in pairs:
            try:
                r = hmnhs(grid, tuple(s), tuple(g), HMNHSParams(direct_check=False))
            except NoPathError:
                r = None
            runs[fused].append(r)
    tightened = 0
    for a, c in zip(runs[limit], runs[0]):
        assert (a is None) == (c is None)
        if a is None:
            continue
        assert a.certain and c.certain and np.array_equal(a.path_uv, c.path_uv)
        assert polyline_free_exact(b, a.path_uv)
        tightened += not np.isin(a.path_uv % 1.0, (0.0, 0.5)).all()  # a corner cut off the grid
    assert sum(r is not None for r in runs[0]) > 25 and tightened > 5


def test_a_grid_that_learns_its_cells_runs_the_leaf_engine():
    """A CSpaceGrid subclass (the OMPL planner's lazily sampled grid) may change between searches: the
    components engine, which labels a grid once and keeps it, is not used for it."""

    class Learning(CSpaceGrid):
        pass

    b = np.zeros((120, 120), bool)
    b[10:110, 60] = True
    plain = hmnhs(CSpaceGrid(b), (1.5, 1.5), (118.5, 118.5))
    learning = hmnhs(Learning(b), (1.5, 1.5), (118.5, 118.5))
    assert plain.cellmap is None and learning.cellmap is not None
    assert plain.certain and learning.certain


def test_reduced_set_picks_beta_by_rank_and_marks_their_chains():
    """The transfer kernel: beta open vertices at the ranks np.unique(np.round(np.linspace(0, n - 1, beta)))
    of the open list (goal skipped); marked = route + the picks' parent chains + ring-1 neighbours."""
    from mnhs_ompl.hierarchy import _corridor as K
    from mnhs_ompl.search._openlist import new_skiplist, sl_insert

    rng = np.random.default_rng(3)
    for n_open, beta in ((0, 4), (3, 10), (40, 10), (41, 1), (25, 7)):
        cap = 60
        fwd, lvl, rstate = new_skiplist(cap)
        key = rng.random(cap)
        tie = np.arange(cap, dtype=np.int64)
        opened = rng.choice(cap, n_open, replace=False)
        for x in opened:
            sl_insert(fwd, lvl, rstate, key, tie, int(x))
        goal = int(opened[0]) if n_open else -2
        parent = np.where(rng.random(cap) < 0.7, rng.integers(0, cap, cap), -1).astype(np.int32)
        parent[parent >= np.arange(cap)] = -1  # chains run to lower ids: no cycles
        ring_nbr = [(v + 1) % cap for v in range(cap)]  # one neighbour each
        indptr = np.arange(cap + 1, dtype=np.int64)
        nbr = np.array(ring_nbr, np.int32)
        route = np.array([5, 6], np.int32)
        cmark = np.zeros(cap, np.int32)
        picks = np.empty(max(beta, 1), np.int32)
        vcomp = np.arange(cap, dtype=np.int32)  # vertices are components here
        npk, nmark = K.reduced_set(fwd, parent, vcomp, route, 2, goal, beta, indptr, nbr, 1, cmark, 1,
                                   np.empty(cap, np.int32), np.empty(cap, np.int32), picks)
        order = [int(v) for v in sorted(opened, key=lambda v: key[v]) if v != goal]
        if len(order) <= beta:
            want = order
        else:
            want = [order[i] for i in np.unique(np.round(np.linspace(0, len(order) - 1, beta)).astype(int))]
        assert list(picks[:npk]) == want
        marked = set(route.tolist())
        for c in want:
            while c != -1:
                marked.add(c)
                c = int(parent[c])
        marked |= {ring_nbr[c] for c in marked}
        assert set(np.flatnonzero(cmark == 1).tolist()) == marked and nmark == len(marked)


@pytest.mark.parametrize("kind", ["random", "maze", "wall"])
def test_short_queries_on_a_labelled_grid_are_astar(kind):
    """A short query (``flat_below``) on a grid whose component map is cached runs the stamped corridor
    kernel over every component: A*'s length, NoPathError exactly when A* has no path."""
    rng = np.random.default_rng(11)
    seen_none = seen_path = 0
    for _ in range(10):
        b = random_map(rng, int(rng.integers(20, 70)), int(rng.integers(20, 70)), kind)
        grid = CSpaceGrid(b)
        p = HMNHSParams(chunk=8, flat_below=1e9, direct_check=False)
        component_map(grid, p.chunk)
        free = np.argwhere(~b)
        for _ in range(6):
            i, j = rng.choice(len(free), 2, replace=False)
            s, g = (int(free[i][1]), int(free[i][0])), (int(free[j][1]), int(free[j][0]))
            ref = dijkstra(b, s, g)
            if ref is None:
                with pytest.raises(NoPathError):
                    hmnhs(grid, (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5), p)
                seen_none += 1
                continue
            r = hmnhs(grid, (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5), p)
            assert len(r.generations) == 1 and r.generations[0].cost == pytest.approx(ref)
            assert r.certain and polyline_free(b, r.path_uv) and r.length <= ref + 1e-9
            assert np.allclose(r.path_uv[0], (s[0] + 0.5, s[1] + 0.5)) and np.allclose(r.path_uv[-1], (g[0] + 0.5, g[1] + 0.5))
            seen_path += 1
    assert seen_path > 0 and (kind != "wall" or seen_none > 0)


def test_crossings_merge_close_portals_of_one_pair_along_a_border():
    """A border broken into portals of one component pair by gaps of at most CROSSING_GAP cells is one
    crossing spanning them; a wider gap starts a new crossing; every portal lies inside its crossing."""
    from mnhs_ompl.cells.components import CROSSING_GAP

    b = np.zeros((60, 100), bool)  # chunk 50: one vertical border at x = 50, two chunk rows (border y = 50)
    b[5, 49:51] = True  # gap of 1
    b[10:10 + CROSSING_GAP, 49:51] = True  # gap of CROSSING_GAP: still merged
    b[30:30 + CROSSING_GAP + 1, 49:51] = True  # one more: a new crossing
    cm = ComponentMap(CSpaceGrid(b), 50)
    vertical = [tuple(r) for r in cm.crossings.tolist() if r[2] == 50 and r[4] == 50 and r[5] <= 50]
    assert sorted(v[3:6:2] for v in vertical) == [(0, 30), (30 + CROSSING_GAP + 1, 50)]
    assert sum(1 for r in cm.portals.tolist() if r[2] == 50 and r[4] == 50 and r[5] <= 50) == 4
    for p in cm.portals.tolist():  # each portal inside one crossing of the same pair
        assert any(x[:2] == p[:2] and x[2] <= p[2] and x[3] <= p[3] and p[4] <= x[4] and p[5] <= x[5]
                   for x in cm.crossings.tolist())


def test_route_cost_is_the_length_through_its_crossings():
    """Generation 1's cost is the length of its polyline (start, crossing midpoints, goal): a route is
    costed by where a path passes, not by detours to component centroids (issue 11: city streets)."""
    rng = np.random.default_rng(5)
    b = np.zeros((300, 300), bool)  # city-like: blocks of buildings between streets of varying width
    for y in range(0, 300, 37):
        for x in range(0, 300, 29):
            b[y + int(rng.integers(3, 9)):y + 37 - int(rng.integers(0, 4)),
              x + int(rng.integers(3, 9)):x + 29 - int(rng.integers(0, 4))] = True
    grid = CSpaceGrid(b)
    free = np.argwhere(~b)
    seen = 0
    for _ in range(6):
        i, j = rng.choice(len(free), 2, replace=False)
        s, g = (free[i][1] + 0.5, free[i][0] + 0.5), (free[j][1] + 0.5, free[j][0] + 0.5)
        try:
            r = hmnhs(grid, s, g, HMNHSParams(flat_below=0, direct_check=False))
        except NoPathError:
            continue
        g1 = r.generations[0]
        assert g1.cost == pytest.approx(polyline_length(g1.path_uv))
        assert len(g1.cells) == g1.path_uv.shape[0] - 1
        seen += 1
    assert seen >= 3
