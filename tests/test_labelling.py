"""The component map's labelling (issue 11, the preparation): the bit-mask kernel ``label_bits`` (chunks
up to 64 columns) gives what the run kernel ``label_bands`` (kept for wider chunks) gives, and both give
scipy's 4-connected labelling of each chunk, numbered chunk by chunk in the order of a component's first
cell, with its cell count, centroid, chunk and grayness."""
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from mnhs_ompl.cells import _components as K
from mnhs_ompl.cells import components as CC
from mnhs_ompl.cspace import CSpaceGrid
from reference import random_map

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import maps as M  # noqa: E402

FOUR = ndimage.generate_binary_structure(2, 1)


def _arrays(cap: int):
    return [np.full(cap, -7, np.int64), np.full(cap, np.nan), np.full(cap, np.nan), np.full(cap, -7, np.int32),
            np.full(cap, -7, np.int64)]


def _grown(out, ncomp, extra):
    return [np.concatenate([a[:ncomp], np.empty(2 * a.shape[0] + extra, a.dtype)]) for a in out]


def _by_bands(b: np.ndarray, c: int) -> tuple:
    """label_bands over the whole grid, per-component arrays grown when it asks."""
    g = CSpaceGrid(b)
    ny, nx = b.shape
    nrun = K.band_runs(nx, c)
    work = [np.empty(nrun, np.int32) for _ in range(4)] + [np.empty(c * -(-nx // c) + 1, np.int32)]
    label = np.full(nx * ny, -7, np.int32)
    out = _arrays(8)
    nb, bi, n = -(-ny // c), 0, 0
    while bi < nb:
        bi, n = K.label_bands(g.blocked, g.sat, c, label, *work, bi, nb, n, *out)
        if bi < nb:  # the per-component arrays were short
            out = _grown(out, n, nrun)
    return (label, n, *(a[:n] for a in out))


def _by_bits(b: np.ndarray, c: int, per: int) -> tuple:
    """label_bits, ``per`` bands a call with the words of those bands only (as the build slices it)."""
    ny, nx = b.shape
    nrun = CC.K.band_runs(nx, c)
    m = c * ((c + 1) // 2) + 2
    work = [np.empty(c, np.uint64)] + [np.empty(m, np.int32) for _ in range(4)] + [np.empty(m, np.int64),
                                                                                   np.empty(c + 1, np.int32)]
    label = np.full(nx * ny, -7, np.int32)
    out = _arrays(8)
    nb, bi, n = -(-ny // c), 0, 0
    while bi < nb:
        b1 = min(nb, bi + per)
        words = CC._free_words(b[bi * c:min(b1 * c, ny)])
        bi, n = K.label_bits(words, bi * c, nx, ny, c, label, bi, b1, n, *out, *work)
        if bi < b1:
            out = _grown(out, n, nrun)
    return (label, n, *(a[:n] for a in out))


def _check_reference(b: np.ndarray, c: int, got: tuple) -> None:
    """The labels, numbering and per-component arrays against scipy, chunk by chunk."""
    label, n, size, sx, sy, chunk_of, area = got
    ny, nx = b.shape
    lab = label.reshape(ny, nx)
    assert np.array_equal(lab < 0, b) and np.all(lab[b] == -1)
    mx = -(-nx // c)
    k = 0
    for y0 in range(0, ny, c):
        for x0 in range(0, nx, c):
            free = ~b[y0:y0 + c, x0:x0 + c]
            ref, m = ndimage.label(free, FOUR)
            mine = lab[y0:y0 + c, x0:x0 + c]
            # ours are the next m ids, in the order of each component's first cell (row-major in the chunk)
            first = [int(np.flatnonzero(ref.reshape(-1) == j)[0]) for j in range(1, m + 1)]
            order = np.argsort(first)
            for rank, j in enumerate(order):
                cells = ref == j + 1
                assert np.all(mine[cells] == k + rank)
                ys, xs = np.nonzero(cells)
                assert size[k + rank] == cells.sum()
                assert sx[k + rank] == np.sum(xs + x0 + 0.5) and sy[k + rank] == np.sum(ys + y0 + 0.5)
                assert chunk_of[k + rank] == (y0 // c) * mx + x0 // c and area[k + rank] == free.size
            k += m
    assert n == k


def _maps():
    rng = np.random.default_rng(20261220)
    for i in range(48):
        kind = ("random", "blocks", "wall", "maze")[i % 4]
        ny, nx = int(rng.integers(3, 150)), int(rng.integers(3, 150))
        yield random_map(rng, ny, nx, kind)
    yield np.zeros((70, 130), bool)
    yield np.ones((70, 130), bool)
    yield rng.random((1, 200)) < 0.3
    yield rng.random((200, 1)) < 0.3
    checker = (np.add.outer(np.arange(90), np.arange(130)) % 2).astype(bool)  # the most components a chunk has
    yield checker
    yield ~checker


@pytest.mark.parametrize("c", [1, 2, 3, 7, 16, 50, 63, 64])
def test_bit_masks_label_as_the_runs_do(c):
    for b in _maps():
        want = _by_bands(b, c)
        got = _by_bits(b, c, per=2)
        for x, y in zip(want, got):
            assert np.array_equal(np.asarray(x), np.asarray(y))


@pytest.mark.parametrize("kind,kw", [("rooms", {"k": 8}), ("clutter", {"density": 0.1}), ("clutter", {"density": 0.35}),
                                     ("maze", {"w": 1}), ("maze", {"w": 3}), ("caves", {}), ("city", {})])
def test_labels_are_scipys_per_chunk_on_generated_maps(kind, kw):
    b = M.generate(kind, 256, 11, **kw)
    b = b[:243, :250]  # chunks cut by both sides
    for c in (50, 64):
        got = _by_bits(b, c, per=1)
        _check_reference(b, c, got)
        assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(got, _by_bands(b, c)))
    _check_reference(b, 80, _by_bands(b, 80))  # wider than a word: the run kernel
    cm = CC.ComponentMap(CSpaceGrid(b), 50)
    label, n, size, sx, sy, chunk_of, area = _by_bits(b, 50, per=1)
    assert cm.n == n and np.array_equal(cm.label, label) and np.array_equal(cm.size, size)
    assert np.array_equal(cm.cx, sx / size) and np.array_equal(cm.cy, sy / size)
    assert np.array_equal(cm.gray, size / area) and np.array_equal(cm.comp_chunk, chunk_of)


def test_a_sliced_build_labels_as_one_call(monkeypatch):
    b = M.generate("clutter", 300, 5, density=0.3)
    whole = CC.ComponentMap(CSpaceGrid(b), 50)
    monkeypatch.setattr(CC, "BUILD_SLICE", 1)  # a band a slice, stop() asked between them
    asked = []
    sliced = CC.ComponentMap(CSpaceGrid(b), 50, stop=lambda: asked.append(1) and False)
    assert len(asked) > 6
    for f in ("label", "size", "cx", "cy", "gray", "comp_chunk", "portals", "crossings"):
        assert np.array_equal(getattr(whole, f), getattr(sliced, f))
