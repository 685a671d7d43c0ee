"""The probabilistic cell map (paper 3.1, 3.3; eq. 3) against brute force (issue 2).

Grayness = 1 - blocked / covered unit cells; decomposition into floor/ceil halves preserves area and
blocked count; leaves are neighbours iff their closed rectangles touch, where a corner-only contact is an
edge only when the two other unit cells at that corner are free (no corner cutting).
"""

import zlib

import numpy as np
import pytest

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cspace import CSpaceGrid, summed_area_table


def _grid(rng, ny, nx, p=None):
    return CSpaceGrid(rng.random((ny, nx)) < (rng.uniform(0.05, 0.5) if p is None else p))


def brute_gray(blocked, x0, y0, w, h):
    return 1.0 - blocked[y0 : y0 + h, x0 : x0 + w].sum() / (w * h)


def test_summed_area_table_and_grayness_match_brute_force():
    rng = np.random.default_rng(0)
    for _ in range(20):
        ny, nx = (int(v) for v in rng.integers(1, 40, 2))
        g = _grid(rng, ny, nx)
        sat = summed_area_table(g.blocked)
        assert sat[-1, -1] == g.blocked.sum()
        x0 = rng.integers(0, nx, 50)
        y0 = rng.integers(0, ny, 50)
        w = np.array([rng.integers(1, nx - a + 1) for a in x0])
        h = np.array([rng.integers(1, ny - b + 1) for b in y0])
        vec = g.grayness(x0, y0, w, h)
        for k in range(50):
            expect = brute_gray(g.blocked, x0[k], y0[k], w[k], h[k])
            assert g.grayness(int(x0[k]), int(y0[k]), int(w[k]), int(h[k])) == pytest.approx(
                expect, abs=1e-12
            )
            assert vec[k] == pytest.approx(expect, abs=1e-12)
            assert (
                g.blocked_count(int(x0[k]), int(y0[k]), int(w[k]), int(h[k]))
                == g.blocked[y0[k] : y0[k] + h[k], x0[k] : x0[k] + w[k]].sum()
            )


def _random_decompositions(cm, rng, rounds):
    for _ in range(rounds):
        ids = cm.leaf_ids()
        pick = ids[rng.random(ids.size) < 0.3]
        cm.decompose(pick)


def _check_partition(cm):
    ny, nx = cm.grid.shape
    lv = cm.leaves()
    assert int((lv["w"] * lv["h"]).sum()) == nx * ny
    seen = np.zeros((ny, nx), np.int32)
    owner = cm.owner  # may be materialised on demand: fetch once
    for c, x0, y0, w, h in zip(lv["id"], lv["x0"], lv["y0"], lv["w"], lv["h"]):
        seen[y0 : y0 + h, x0 : x0 + w] += 1
        assert (owner[y0 : y0 + h, x0 : x0 + w] == c).all()
    assert (seen == 1).all()


CASES = [
    ((37, 23), 7),
    ((50, 50), 50),
    ((41, 29), (5, 9)),
    ((1, 17), 4),
    ((13, 1), 3),
    ((64, 64), 16),
    ((9, 11), 1),
    ((25, 31), 40),
]


@pytest.mark.parametrize("shape,chunk", CASES)
def test_gray_and_partition_after_random_decompositions(shape, chunk):
    rng = np.random.default_rng(zlib.crc32(repr((shape, chunk)).encode()))
    g = _grid(rng, *shape)
    cm = CellMap(g, chunk)
    _check_partition(cm)
    for _ in range(4):
        _random_decompositions(cm, rng, 1)
        _check_partition(cm)
        lv = cm.leaves()
        for c, x0, y0, w, h, gr in zip(lv["id"], lv["x0"], lv["y0"], lv["w"], lv["h"], lv["gray"]):
            assert gr == pytest.approx(brute_gray(g.blocked, x0, y0, w, h), abs=1e-12)
            assert cm.grayness(int(c)) == gr


def test_initial_chunks_border_chunks_smaller():
    g = CSpaceGrid(np.zeros((23, 37), bool))
    cm = CellMap(g, 10)
    lv = cm.leaves()
    assert cm.n_leaves == 4 * 3
    assert sorted(set(lv["w"].tolist())) == [7, 10]
    assert sorted(set(lv["h"].tolist())) == [3, 10]
    cm2 = CellMap(g, (8, 5))
    assert cm2.n_leaves == 5 * 5
    assert sorted(set(cm2.leaves()["w"].tolist())) == [5, 8]
    assert sorted(set(cm2.leaves()["h"].tolist())) == [3, 5]
    with pytest.raises(ValueError):
        CellMap(g, 0)


def test_decompose_preserves_area_and_blocked_count_floor_ceil():
    rng = np.random.default_rng(3)
    g = _grid(rng, 31, 45, 0.3)
    cm = CellMap(g, (45, 31))  # one cell of odd size
    (root,) = cm.leaf_ids()
    kids = cm.decompose([root])
    assert not cm.is_leaf(root) and list(cm.children(root)) == list(kids)
    assert sorted({int(cm.w[k]) for k in kids}) == [22, 23]
    assert sorted({int(cm.h[k]) for k in kids}) == [15, 16]
    area = sum(int(cm.w[k] * cm.h[k]) for k in kids)
    blocked = sum(round((1 - cm.gray[k]) * cm.w[k] * cm.h[k]) for k in kids)
    assert area == 45 * 31
    assert blocked == int(g.blocked.sum())
    # the lower-left child takes the floor halves
    ll = min(kids, key=lambda k: (cm.y0[k], cm.x0[k]))
    assert cm.rect(int(ll)) == (0, 0, 22, 15)
    for _ in range(12):
        ids = cm.leaf_ids()
        for c in ids:
            w, h = int(cm.w[c]), int(cm.h[c])
            b = round((1 - cm.gray[c]) * w * h)
            ch = cm.decompose([c])
            if w == 1 and h == 1:
                assert ch.size == 0 and cm.is_leaf(int(c))
                continue
            assert ch.size == (2 if min(w, h) == 1 else 4)
            assert sum(int(cm.w[k] * cm.h[k]) for k in ch) == w * h
            assert sum(round((1 - cm.gray[k]) * cm.w[k] * cm.h[k]) for k in ch) == b
            assert sorted({int(cm.w[k]) for k in ch}) == sorted({w // 2, w - w // 2} if w > 1 else {1})
            assert sorted({int(cm.h[k]) for k in ch}) == sorted({h // 2, h - h // 2} if h > 1 else {1})
            assert sorted(cm.descendant_leaves(int(c))) == sorted(int(k) for k in ch)
    # eventually everything is unit cells and decomposing changes nothing
    assert cm.n_leaves == 45 * 31
    n = cm.n
    assert cm.decompose(cm.leaf_ids()).size == 0 and cm.n == n
    _check_partition(cm)


def test_descendant_leaves_and_leaf_at():
    rng = np.random.default_rng(4)
    g = _grid(rng, 20, 20)
    cm = CellMap(g, 10)
    root = cm.leaf_at(2.5, 3.5)
    first = cm.decompose([root])
    cm.decompose(first[:2])
    leaves = cm.descendant_leaves(root)
    assert sum(int(cm.w[c] * cm.h[c]) for c in leaves) == 100
    assert all(cm.is_leaf(c) for c in leaves)
    for u, v in ((0.0, 0.0), (2.5, 3.5), (9.99, 9.99), (20.0, 20.0), (19.5, 0.2)):
        c = cm.leaf_at(u, v)
        x0, y0, w, h = cm.rect(c)
        ix, iy = min(int(u), 19), min(int(v), 19)
        assert x0 <= ix < x0 + w and y0 <= iy < y0 + h and cm.is_leaf(c)
    with pytest.raises(ValueError):
        cm.leaf_at(-0.1, 3)
    with pytest.raises(ValueError):
        cm.neighbors(root)  # no longer a leaf


def brute_neighbors(cm):
    """Leaf id -> set of neighbour ids by the definition, over all pairs."""
    lv = cm.leaves()
    ids, x0, y0 = lv["id"], lv["x0"].astype(np.int64), lv["y0"].astype(np.int64)
    x1, y1 = x0 + lv["w"], y0 + lv["h"]
    blocked = cm.grid.blocked
    out = {int(c): set() for c in ids}
    for i in range(ids.size):
        ox = np.minimum(x1[i], x1) - np.maximum(x0[i], x0)
        oy = np.minimum(y1[i], y1) - np.maximum(y0[i], y0)
        touch = (ox >= 0) & (oy >= 0)
        touch[i] = False
        for j in np.flatnonzero(touch):
            if ox[j] > 0 or oy[j] > 0:
                out[int(ids[i])].add(int(ids[j]))
                continue
            # corner-only contact at (px, py): the other two unit cells there must be free
            px = x1[i] if x1[i] == x0[j] else x0[i]
            py = y1[i] if y1[i] == y0[j] else y0[i]
            a = (px - 1 if px == x1[i] else px, py - 1 if py == y1[i] else py)  # i's cell at the corner
            b = (px if a[0] == px - 1 else px - 1, py if a[1] == py - 1 else py - 1)  # j's cell
            if not blocked[b[1], a[0]] and not blocked[a[1], b[0]]:
                out[int(ids[i])].add(int(ids[j]))
    return out


def _on_boundary(rect, x, y):
    x0, y0, w, h = rect
    inside = x0 <= x <= x0 + w and y0 <= y <= y0 + h
    return inside and (x in (x0, x0 + w) or y in (y0, y0 + h))


@pytest.mark.parametrize("shape,chunk", CASES)
def test_neighbors_symmetric_and_complete_against_brute_force(shape, chunk):
    rng = np.random.default_rng(zlib.crc32(repr(("nb", shape, chunk)).encode()))
    g = _grid(rng, *shape, p=0.35)
    cm = CellMap(g, chunk)
    for step in range(4):
        expect = brute_neighbors(cm)
        got = {}
        for c in cm.leaf_ids():
            nb = cm.neighbors(int(c))
            assert len(set(nb.tolist())) == nb.size, "duplicates"
            got[int(c)] = set(nb.tolist())
        assert got == expect
        for a, nbs in got.items():
            for b in nbs:
                assert a in got[b]
                px0, py0, px1, py1 = cm.portal(a, b)
                for x, y in ((px0, py0), (px1, py1), ((px0 + px1) / 2, (py0 + py1) / 2)):
                    assert _on_boundary(cm.rect(a), x, y) and _on_boundary(cm.rect(b), x, y)
                # an edge portal is the whole shared segment, a corner portal a point
                ax0, ay0, aw, ah = cm.rect(a)
                bx0, by0, bw, bh = cm.rect(b)
                ox = min(ax0 + aw, bx0 + bw) - max(ax0, bx0)
                oy = min(ay0 + ah, by0 + bh) - max(ay0, by0)
                assert (px1 - px0, py1 - py0) == (max(ox, 0), max(oy, 0))
        _random_decompositions(cm, rng, 1)


def test_unit_leaf_lists_eight_neighbours_in_ring_order_and_corner_rule():
    b = np.zeros((3, 3), bool)
    cm = CellMap(CSpaceGrid(b), 1)
    centre = cm.leaf_at_cell(1, 1)
    ring = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1)]  # SW S SE E NE N NW W
    assert cm.neighbors(centre).tolist() == [cm.leaf_at_cell(x, y) for x, y in ring]
    b2 = b.copy()
    b2[1, 2] = True  # east blocked: the NE and SE corner moves are cut, the others stay
    cm2 = CellMap(CSpaceGrid(b2), 1)
    got = set(cm2.neighbors(cm2.leaf_at_cell(1, 1)).tolist())
    assert got == {cm2.leaf_at_cell(x, y) for x, y in ring if (x, y) not in ((2, 0), (2, 2))}


def test_copy_is_independent():
    rng = np.random.default_rng(8)
    cm = CellMap(_grid(rng, 16, 16), 8)
    cp = cm.copy()
    cm.decompose(cm.leaf_ids())
    assert cp.n_leaves == 4 and cm.n_leaves == 16
    _check_partition(cp)
