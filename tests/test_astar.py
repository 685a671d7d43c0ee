"""Unit-grid A* (issue 3, part 1): known answers, the cost model, errors, the expansion order, equality
with a plain-Python A* that follows the documented conventions literally, and every Moving AI query."""
from __future__ import annotations

import dataclasses
import heapq
import math
import threading

import numpy as np
import pytest

from mnhs_ompl.worlds.movingai import read_map, read_scenario
from mnhs_ompl.errors import InvalidEndpointError, NoPathError
from mnhs_ompl.search import GridPath, _astar, grid_astar
from movingai_data import SHARED_ONLY, map_file

SQRT2 = math.sqrt(2.0)


# ---------------------------------------------------------------------------------------------------
# helpers


def free(ny: int, nx: int) -> np.ndarray:
    return np.zeros((ny, nx), dtype=bool)


def assert_valid_path(blocked: np.ndarray, path: GridPath, start, goal, connectivity: int = 8) -> None:
    """Every step is a legal move of the cost model; length is the sum of the step costs."""
    cells = path.cells
    assert cells.ndim == 2 and cells.shape[1] == 2
    assert tuple(cells[0]) == tuple(start) and tuple(cells[-1]) == tuple(goal)
    ny, nx = blocked.shape
    total = 0.0
    for (x0, y0), (x1, y1) in zip(cells[:-1].tolist(), cells[1:].tolist()):
        assert 0 <= x1 < nx and 0 <= y1 < ny and not blocked[y1, x1]
        dx, dy = x1 - x0, y1 - y0
        assert max(abs(dx), abs(dy)) == 1
        if dx and dy:
            assert connectivity == 8, "diagonal step in a 4-connected path"
            assert not blocked[y0, x1] and not blocked[y1, x0], "corner cut"
            total += SQRT2
        else:
            total += 1.0
    assert path.length == pytest.approx(total, abs=1e-9)


def reference_astar(blocked, start, goal, connectivity=8, heuristic="octile", tie_break="fifo"):
    """The documented conventions, literally: heapq on (f, counter, cell), lazy deletion, steps 10-12.
    (LIFO: heapq on (f, -counter, cell).)

    Returns (cells or None, expanded, order [ny, nx]).
    """
    ny, nx = blocked.shape
    if connectivity == 8:
        moves = list(zip(_astar.DX8.tolist(), _astar.DY8.tolist()))
    else:
        moves = list(zip(_astar.DX4.tolist(), _astar.DY4.tolist()))
    gx, gy = goal

    def h(x, y):
        ax, ay = abs(x - gx), abs(y - gy)
        if heuristic == "octile":
            return max(ax, ay) + (SQRT2 - 1.0) * min(ax, ay)
        if heuristic == "euclidean":
            return math.sqrt(float(ax * ax + ay * ay))
        if heuristic == "manhattan":
            return float(ax + ay)
        return 0.0

    def free_cell(x, y):
        return 0 <= x < nx and 0 <= y < ny and not blocked[y, x]

    g = {start: 0.0}
    f = {start: h(*start)}
    parent = {start: None}
    closed = set()
    counter = 0
    heap = [(f[start], counter, start)]
    counter += 1
    order = np.zeros((ny, nx), dtype=np.int32)
    expanded = 0
    while heap:
        fk, _, n = heapq.heappop(heap)
        if n in closed or f[n] != fk:
            continue  # stale
        closed.add(n)
        expanded += 1
        order[n[1], n[0]] = expanded
        if n == goal:
            cells = []
            while n is not None:
                cells.append(n)
                n = parent[n]
            return cells[::-1], expanded, order
        x, y = n
        for dx, dy in moves:
            m = (x + dx, y + dy)
            if not free_cell(*m):
                continue
            if dx and dy and not (free_cell(x + dx, y) and free_cell(x, y + dy)):
                continue
            gm = g[n] + (SQRT2 if dx and dy else 1.0)
            fm = gm + h(*m)
            if m in f and f[m] <= fm:  # open or closed with an equal or better f
                continue
            closed.discard(m)
            g[m], f[m], parent[m] = gm, fm, n
            heapq.heappush(heap, (fm, counter if tie_break == "fifo" else -counter, m))
            counter += 1
    return None, expanded, order


def random_map(rng: np.random.Generator, ny: int, nx: int, density: float) -> np.ndarray:
    return rng.random((ny, nx)) < density


def random_free_cell(rng: np.random.Generator, blocked: np.ndarray, x_range=None) -> tuple[int, int]:
    ys, xs = np.nonzero(~blocked)
    if x_range is not None:
        keep = (xs >= x_range[0]) & (xs < x_range[1])
        ys, xs = ys[keep], xs[keep]
    i = rng.integers(len(xs))
    return int(xs[i]), int(ys[i])


# ---------------------------------------------------------------------------------------------------
# known answers and the cost model


def test_open_grid_diagonal_and_straight():
    p = grid_astar(free(5, 5), (0, 0), (4, 4))
    assert p.cells.tolist() == [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4]]
    assert p.length == pytest.approx(4 * SQRT2)
    p = grid_astar(free(3, 7), (0, 1), (6, 1))
    assert p.length == pytest.approx(6.0)
    assert p.cells[:, 1].tolist() == [1] * 7
    p = grid_astar(free(5, 5), (0, 0), (4, 2))
    assert p.length == pytest.approx(2 + 2 * SQRT2)


def test_wall_detour_known_answer():
    blocked = free(3, 5)
    blocked[0:2, 2] = True  # wall at ix = 2, iy = 0..1
    p = grid_astar(blocked, (0, 0), (4, 0))
    assert p.cells.tolist() == [[0, 0], [1, 1], [1, 2], [2, 2], [3, 2], [3, 1], [4, 0]]
    assert p.length == pytest.approx(4 + 2 * SQRT2)
    assert_valid_path(blocked, p, (0, 0), (4, 0))


def test_u_shaped_obstacle():
    # 7 x 7, a U opening north around the start: the path must leave through the top.
    blocked = free(7, 7)
    blocked[1, 1:6] = True  # bottom of the U
    blocked[1:5, 1] = True
    blocked[1:5, 5] = True
    p = grid_astar(blocked, (3, 2), (3, 0))
    assert_valid_path(blocked, p, (3, 2), (3, 0))
    ref, _, _ = reference_astar(blocked, (3, 2), (3, 0))
    assert p.cells.tolist() == [list(c) for c in ref]
    # Up 3, right 3, down 5, left 3 = 14 unit moves around the U; the corner rule leaves room for a
    # single diagonal, (3, 4) -> (4, 5), which replaces two of them: 12 + sqrt 2.
    assert p.length == pytest.approx(12 + SQRT2)
    assert p.cells.tolist()[2:4] == [[3, 4], [4, 5]]


def test_corner_cutting_is_forbidden():
    # Two blocked cells touching at a corner: no diagonal squeeze between them.
    blocked = np.array([[False, True], [True, False]])
    with pytest.raises(NoPathError):
        grid_astar(blocked, (0, 0), (1, 1))
    # One blocked orthogonal neighbour is enough to forbid the diagonal (Moving AI rule).
    blocked = np.array([[False, True], [False, False]])
    p = grid_astar(blocked, (0, 0), (1, 1))
    assert p.cells.tolist() == [[0, 0], [0, 1], [1, 1]]
    assert p.length == pytest.approx(2.0)
    # Around a single blocked cell in a 3 x 3 grid no diagonal is possible at all.
    blocked = free(3, 3)
    blocked[1, 1] = True
    p = grid_astar(blocked, (0, 0), (2, 2))
    assert p.length == pytest.approx(4.0)
    assert_valid_path(blocked, p, (0, 0), (2, 2))


def test_four_versus_eight_connectivity():
    blocked = free(10, 10)
    p8 = grid_astar(blocked, (0, 0), (9, 9), connectivity=8)
    p4 = grid_astar(blocked, (0, 0), (9, 9), connectivity=4)
    assert p8.length == pytest.approx(9 * SQRT2)
    assert p4.length == pytest.approx(18.0)
    assert_valid_path(blocked, p4, (0, 0), (9, 9), connectivity=4)
    assert_valid_path(blocked, p8, (0, 0), (9, 9), connectivity=8)
    # A diagonal-only gap: passable for neither (corner rule), so both agree there is no path.
    gap = np.array([[False, True], [True, False]])
    for conn in (4, 8):
        with pytest.raises(NoPathError):
            grid_astar(gap, (0, 0), (1, 1), connectivity=conn)


@pytest.mark.parametrize("seed", range(6))
def test_all_admissible_heuristics_agree_on_the_optimum(seed):
    rng = np.random.default_rng(seed)
    blocked = random_map(rng, 40, 50, 0.3)
    s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
    for conn, heuristics in ((8, ("octile", "euclidean", "zero")), (4, ("manhattan", "octile", "zero"))):
        lengths = []
        for h in heuristics:
            try:
                p = grid_astar(blocked, s, t, connectivity=conn, heuristic=h)
            except NoPathError:
                lengths.append(None)
                continue
            assert_valid_path(blocked, p, s, t, conn)
            lengths.append(p.length)
        if lengths[0] is None:
            assert all(v is None for v in lengths)
        else:
            assert max(lengths) - min(lengths) < 1e-9, (conn, lengths)


def test_tighter_heuristic_expands_fewer_cells():
    rng = np.random.default_rng(3)
    blocked = random_map(rng, 60, 60, 0.2)
    blocked[0, 0] = blocked[59, 59] = False
    n = {h: grid_astar(blocked, (0, 0), (59, 59), heuristic=h).expanded
         for h in ("octile", "euclidean", "zero")}
    assert n["octile"] <= n["euclidean"] < n["zero"]


# ---------------------------------------------------------------------------------------------------
# endpoints, degenerate maps, errors


@pytest.mark.parametrize("seed", range(5))
def test_no_path_across_a_wall(seed):
    rng = np.random.default_rng(100 + seed)
    ny, nx = 30 + seed * 7, 40
    blocked = random_map(rng, ny, nx, 0.25)
    wall = int(rng.integers(5, nx - 5))
    blocked[:, wall] = True
    s = random_free_cell(rng, blocked, (0, wall))
    t = random_free_cell(rng, blocked, (wall + 1, nx))
    for conn in (8, 4):
        with pytest.raises(NoPathError, match="no .*-connected path"):
            grid_astar(blocked, s, t, connectivity=conn)
    # A one-cell door makes it solvable again, and the path goes through the door.
    blocked[:, wall - 1 : wall + 2] = False
    door_y = int(rng.integers(ny))
    blocked[:, wall] = True
    blocked[door_y, wall] = False
    try:
        p = grid_astar(blocked, s, t)
    except NoPathError:
        return  # s or t may be enclosed by random obstacles; the wall part above was the point
    assert [wall, door_y] in p.cells.tolist()


def test_blocked_and_out_of_range_endpoints():
    blocked = free(4, 6)
    blocked[2, 3] = True
    with pytest.raises(InvalidEndpointError, match="start cell \\(3, 2\\) is blocked") as e:
        grid_astar(blocked, (3, 2), (0, 0))
    assert e.value.which == "start"
    with pytest.raises(InvalidEndpointError, match="goal cell \\(3, 2\\) is blocked") as e:
        grid_astar(blocked, (0, 0), (3, 2))
    assert e.value.which == "goal"
    for bad in ((6, 0), (0, 4), (-1, 0), (0, -1)):
        with pytest.raises(InvalidEndpointError, match="outside the 6 x 4 grid"):
            grid_astar(blocked, bad, (0, 0))
        with pytest.raises(InvalidEndpointError, match="outside the 6 x 4 grid"):
            grid_astar(blocked, (0, 0), bad)
    for bad in ((1.5, 0), (1,), "ab", None, (1, 2, 3)):
        with pytest.raises(InvalidEndpointError, match="two integers"):
            grid_astar(blocked, bad, (0, 0))
    # numpy integers and integral floats are cells too
    assert grid_astar(blocked, (np.int64(0), np.int32(0)), (5.0, 3.0)).cells[-1].tolist() == [5, 3]


def test_bad_arguments():
    with pytest.raises(ValueError, match="connectivity"):
        grid_astar(free(3, 3), (0, 0), (2, 2), connectivity=6)
    with pytest.raises(ValueError, match="heuristic"):
        grid_astar(free(3, 3), (0, 0), (2, 2), heuristic="chebyshev")
    with pytest.raises(ValueError, match="2-D"):
        grid_astar(np.zeros(5, dtype=bool), (0, 0), (2, 2))
    with pytest.raises(ValueError, match="2-D"):
        grid_astar(np.zeros((0, 3), dtype=bool), (0, 0), (2, 2))


def test_start_equals_goal():
    p = grid_astar(free(4, 4), (2, 1), (2, 1), record_order=True)
    assert p.cells.tolist() == [[2, 1]]
    assert p.length == 0.0 and p.expanded == 1
    assert p.order[1, 2] == 1 and np.count_nonzero(p.order) == 1


def test_one_by_one_and_thin_maps():
    p = grid_astar(free(1, 1), (0, 0), (0, 0))
    assert p.cells.tolist() == [[0, 0]] and p.length == 0.0
    with pytest.raises(InvalidEndpointError):
        grid_astar(np.ones((1, 1), dtype=bool), (0, 0), (0, 0))
    row = free(1, 9)
    for conn in (4, 8):
        p = grid_astar(row, (0, 0), (8, 0), connectivity=conn)
        assert p.length == 8.0 and p.cells[:, 0].tolist() == list(range(9))
        p = grid_astar(row, (7, 0), (2, 0), connectivity=conn)
        assert p.length == 5.0
    col = free(9, 1)
    p = grid_astar(col, (0, 8), (0, 0))
    assert p.length == 8.0 and p.cells[:, 1].tolist() == list(range(8, -1, -1))
    row[0, 4] = True
    with pytest.raises(NoPathError):
        grid_astar(row, (0, 0), (8, 0))
    # Two rows: the detour around a block in a 2-wide strip.
    strip = free(2, 6)
    strip[0, 2:4] = True
    p = grid_astar(strip, (0, 0), (5, 0))
    assert_valid_path(strip, p, (0, 0), (5, 0))
    assert p.length == pytest.approx(3 + 2 * SQRT2)


def test_non_bool_input_and_result_is_frozen():
    grid = np.zeros((5, 5), dtype=np.int64)
    grid[2, 0:4] = 7
    p = grid_astar(grid, (0, 0), (0, 4))
    assert_valid_path(grid != 0, p, (0, 0), (0, 4))
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.length = 0.0  # type: ignore[misc]
    assert p.order is None


# ---------------------------------------------------------------------------------------------------
# expansion order and the exact conventions


def test_expansion_order_is_consistent():
    rng = np.random.default_rng(7)
    for _ in range(10):
        blocked = random_map(rng, 25, 30, 0.25)
        s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
        try:
            p = grid_astar(blocked, s, t, record_order=True)
        except NoPathError:
            continue
        order = p.order
        assert order.shape == blocked.shape and order.dtype == np.int32
        nz = order[order > 0]
        assert len(nz) == p.expanded
        assert sorted(nz.tolist()) == list(range(1, p.expanded + 1))
        assert order[s[1], s[0]] == 1 and order[t[1], t[0]] == p.expanded
        assert not np.any(order[blocked])
        # Every path cell was expanded (in increasing order along the path), except possibly none.
        steps = [order[y, x] for x, y in p.cells.tolist()]
        assert all(v > 0 for v in steps) and steps == sorted(steps)
        # Recording does not change the search.
        q = grid_astar(blocked, s, t)
        assert q.expanded == p.expanded and np.array_equal(q.cells, p.cells)


def test_neighbour_order_and_fifo_tie_break_on_an_open_grid():
    # From the centre of a free 3 x 3 grid with the zero heuristic, all neighbours are generated in
    # the documented order; straight ones (g = 1) are expanded first, FIFO among themselves, then the
    # diagonals (g = sqrt 2), FIFO too. The goal, a corner, is popped last.
    p = grid_astar(free(3, 3), (1, 1), (0, 0), heuristic="zero", record_order=True)
    # generation order: SW(0,0) S(1,0) SE(2,0) E(2,1) NE(2,2) N(1,2) NW(0,2) W(0,1)
    expected = np.zeros((3, 3), dtype=np.int32)
    expected[1, 1] = 1
    for step, (x, y) in enumerate([(1, 0), (2, 1), (1, 2), (0, 1), (0, 0)], start=2):
        expected[y, x] = step
    assert np.array_equal(p.order, expected)
    # 4-connected: S, E, N, W.
    p = grid_astar(free(3, 3), (1, 1), (0, 1), connectivity=4, heuristic="zero", record_order=True)
    assert [p.order[0, 1], p.order[1, 2], p.order[2, 1], p.order[1, 0]] == [2, 3, 4, 5]


CASES = [(conn, h) for conn in (8, 4) for h in ("octile", "euclidean", "manhattan", "zero")]


@pytest.mark.parametrize("conn,heuristic", CASES)
def test_matches_the_literal_reference_one_for_one(conn, heuristic):
    """Same expansions in the same order, same path, as heapq + lazy deletion + steps 10-12."""
    rng = np.random.default_rng(11 + conn)
    compared = 0
    for trial in range(12):
        ny, nx = int(rng.integers(1, 28)), int(rng.integers(1, 28))
        blocked = random_map(rng, ny, nx, float(rng.choice([0.0, 0.15, 0.3, 0.4])))
        if blocked.all():
            continue
        s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
        ref_cells, ref_expanded, ref_order = reference_astar(blocked, s, t, conn, heuristic)
        if ref_cells is None:
            with pytest.raises(NoPathError):
                grid_astar(blocked, s, t, connectivity=conn, heuristic=heuristic)
            continue
        p = grid_astar(blocked, s, t, connectivity=conn, heuristic=heuristic, record_order=True)
        assert p.cells.tolist() == [list(c) for c in ref_cells]
        assert p.expanded == ref_expanded
        assert np.array_equal(p.order, ref_order)
        compared += 1
    assert compared >= 6


@pytest.mark.parametrize("conn", [8, 4])
def test_lifo_tie_break_matches_the_reference(conn):
    rng = np.random.default_rng(21 + conn)
    compared = 0
    for _ in range(10):
        blocked = random_map(rng, 25, 25, 0.2)
        s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
        ref_cells, ref_expanded, ref_order = reference_astar(blocked, s, t, conn, "octile", "lifo")
        if ref_cells is None:
            continue
        p = grid_astar(blocked, s, t, connectivity=conn, tie_break="lifo", record_order=True)
        assert p.cells.tolist() == [list(c) for c in ref_cells]
        assert p.expanded == ref_expanded and np.array_equal(p.order, ref_order)
        compared += 1
    assert compared >= 5


def test_fifo_floods_a_four_connected_plateau_and_lifo_does_not():
    # Manhattan is exact on a free 4-connected grid: every cell of the start-goal rectangle has
    # f = f*. FIFO expands the whole rectangle, LIFO only the path.
    blocked = free(20, 30)
    fifo = grid_astar(blocked, (2, 3), (25, 15), connectivity=4, heuristic="manhattan")
    lifo = grid_astar(blocked, (2, 3), (25, 15), connectivity=4, heuristic="manhattan", tie_break="lifo")
    assert fifo.length == lifo.length == 35.0
    assert fifo.expanded == 24 * 13
    assert lifo.expanded == 36
    with pytest.raises(ValueError, match="tie_break"):
        grid_astar(blocked, (0, 0), (1, 1), tie_break="random")


def test_reopening_matches_the_reference():
    """Manhattan on 8-connectivity is inconsistent, so closed cells get re-opened (steps 10-12):
    the kernel's re-expansions must be the reference's."""
    rng = np.random.default_rng(5)
    reopened = 0
    for _ in range(30):
        blocked = random_map(rng, 30, 30, 0.3)
        s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
        ref_cells, ref_expanded, ref_order = reference_astar(blocked, s, t, 8, "manhattan")
        if ref_cells is None:
            continue
        p = grid_astar(blocked, s, t, heuristic="manhattan", record_order=True)
        assert p.expanded == ref_expanded and np.array_equal(p.order, ref_order)
        assert p.cells.tolist() == [list(c) for c in ref_cells]
        reopened += p.expanded > np.count_nonzero(p.order)
    assert reopened > 0, "no case exercised re-opening"


def test_workspace_reuse_across_maps_and_threads():
    rng = np.random.default_rng(9)
    maps = [random_map(rng, 64, 64, 0.2) for _ in range(3)]
    queries = []
    for m in maps:
        for _ in range(6):
            queries.append((m, random_free_cell(rng, m), random_free_cell(rng, m)))

    def solve(q):
        m, s, t = q
        try:
            p = grid_astar(m, s, t)
            return p.length, p.expanded, p.cells.tolist()
        except NoPathError:
            return None

    serial = [solve(q) for q in queries]
    expected = []
    for m, s, t in queries:
        cells, expanded, _ = reference_astar(m, s, t)
        expected.append(None if cells is None else ([list(c) for c in cells], expanded))
    assert [None if r is None else (r[2], r[1]) for r in serial] == expected

    results: dict[int, list] = {}

    def interleaved(k):
        return list(range(k, len(queries), 2)) + list(range(1 - k, len(queries), 2))

    def worker(k):
        results[k] = [solve(queries[i]) for i in interleaved(k)]

    threads = [threading.Thread(target=worker, args=(k,)) for k in (0, 1)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for k in (0, 1):
        assert results[k] == [serial[i] for i in interleaved(k)]


# ---------------------------------------------------------------------------------------------------
# Moving AI benchmark: every query's optimal length


@pytest.mark.parametrize("name", ["AR0500SR", *SHARED_ONLY])
def test_every_movingai_query_has_its_optimal_length(name):
    """AR0500SR ships in tests/data; the other two maps are in the development workspace only."""
    scen = map_file(name).with_suffix(".map.scen")
    queries = read_scenario(scen)
    blocked = read_map(scen.parent / queries[0].map)
    for k, q in enumerate(queries):
        s, t, optimal = q.start, q.goal, q.optimal
        assert blocked.shape == (q.height, q.width)
        p = grid_astar(blocked, s, t)
        assert abs(p.length - optimal) < 1e-6, (scen.name, k, s, t, p.length, optimal)
        if k % 50 == 0:
            assert_valid_path(blocked, p, s, t)
    assert len(queries) == 200


def test_pyastar2d_cost_model_used_by_the_benchmark():
    """The unit-diagonal, corner-cutting mode (benchmarks/astar_vs_pyastar2d.py "8-same")."""
    from mnhs_ompl.search.astar import grid_astar_unit_diagonals

    gap = np.array([[False, True], [True, False]])
    p = grid_astar_unit_diagonals(gap, (0, 0), (1, 1))
    assert p.cells.tolist() == [[0, 0], [1, 1]] and p.length == 1.0
    rng = np.random.default_rng(4)
    blocked = random_map(rng, 40, 40, 0.25)
    s, t = random_free_cell(rng, blocked), random_free_cell(rng, blocked)
    try:
        steps = grid_astar_unit_diagonals(blocked, s, t)
        dijkstra = grid_astar_unit_diagonals(blocked, s, t, heuristic="zero", tie_break="fifo")
    except NoPathError:
        pytest.fail("seed 4 is expected to give a connected query")
    assert steps.length == dijkstra.length == len(steps.cells) - 1
