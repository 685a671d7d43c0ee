"""A long final path is traced and turned into points in slices with stop() asked between them (issue 15:
a time limit is kept within 50 ms in every phase; a 4000 x 4000 maze's ~2 x 10^5-cell path took 90-100
ms to trace and 30-80 ms to turn into points in one kernel call each).

With tiny slices the answer is the same path, to the bit, as in one call; a stop in a slice returns the
first answer or generation 1's route (its valid prefix: approximate), never an unverified "exact".
"""
import numpy as np

import mnhs_ompl.hierarchy.corridor as corridor
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
from mnhs_ompl.planning import _status_and_path
from segments_reference import polyline_free_exact

START, GOAL = (1.5, 1.5), (94.5, 94.5)


def _serpentine() -> np.ndarray:
    """96 x 96, walls from alternate sides every 6 rows: a cell path of ~800 cells."""
    b = np.zeros((96, 96), bool)
    for k, y in enumerate(range(5, 92, 6)):
        if k % 2:
            b[y, 4:] = True
        else:
            b[y, :92] = True
    return b


def _run(monkeypatch, slice_cells: int, stop=None, p: HMNHSParams | None = None):
    monkeypatch.setattr(corridor, "PATH_SLICE", slice_cells)
    return hmnhs(CSpaceGrid(_serpentine()), START, GOAL, p or HMNHSParams(first_answer=False), stop=stop)


def test_sliced_trace_and_points_give_the_same_path_to_the_bit(monkeypatch):
    whole = _run(monkeypatch, 1 << 30, stop=lambda: False)
    assert whole.certain and not whole.stopped and len(whole.cells) > 500
    for n in (1, 7, 64):
        sliced = _run(monkeypatch, n, stop=lambda: False)
        assert np.array_equal(sliced.path_uv, whole.path_uv)
        assert np.array_equal(sliced.raw_uv, whole.raw_uv) and sliced.raw_length == whole.raw_length
        assert np.array_equal(sliced.cells, whole.cells) and sliced.length == whole.length


def test_a_stop_inside_the_slices_is_an_honest_answer(monkeypatch):
    b = _serpentine()
    grid = CSpaceGrid(b)
    calls = {"n": 0, "at": None}
    real_trace = corridor.K.trace_part

    def counting(*a):
        calls["at"] = calls["at"] if calls["at"] is not None else calls["n"]  # first slice: stop from here on
        return real_trace(*a)

    monkeypatch.setattr(corridor.K, "trace_part", counting)

    def stop() -> bool:
        calls["n"] += 1
        return calls["at"] is not None

    res = _run(monkeypatch, 16, stop=stop)
    assert calls["at"] is not None, "the trace was not sliced"
    assert res.stopped and not res.certain  # generation 1's route: not verified
    status, path, _ = _status_and_path(grid, np.asarray(res.path_uv, float), res.certain, res.stopped,
                                       res.valid_short)
    assert status in ("approximate", "timeout")
    if status == "approximate":
        ok, why = polyline_free_exact(b, path)
        assert ok, why
        assert np.allclose(path[0], START)
