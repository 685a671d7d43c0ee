"""The skip list behind the MNHS open list agrees with a sorted reference under random operations."""
import numpy as np

from mnhs_ompl.search._openlist import (new_skiplist, sl_ceiling, sl_first, sl_insert, sl_last, sl_remove,
                                        sl_to_array)


def test_skiplist_matches_sorted_reference():
    rng = np.random.default_rng(0)
    cap = 300
    fwd, lvl, rng_state = new_skiplist(cap)
    key = np.zeros(cap)
    tie = np.zeros(cap, np.int64)
    live: dict[int, tuple[float, int]] = {}
    counter = 0
    for step in range(4000):
        x = int(rng.integers(cap))
        if x in live and rng.random() < 0.5:
            sl_remove(fwd, lvl, key, tie, x)
            del live[x]
        elif x not in live:
            key[x] = float(rng.integers(0, 40))  # many equal keys: the tie counter must order them
            tie[x] = counter
            counter += 1
            sl_insert(fwd, lvl, rng_state, key, tie, x)
            live[x] = (key[x], tie[x])
        ref = sorted(live, key=lambda v: live[v])
        if step % 37 == 0:
            out = np.empty(cap, np.int32)
            k = sl_to_array(fwd, out)
            assert list(out[:k]) == ref
        if ref:
            assert sl_first(fwd) == ref[0]
            assert sl_last(fwd, lvl) == ref[-1]
            a = float(rng.uniform(-1, 41))
            exp = next((v for v in ref if live[v][0] >= a), -1)
            assert sl_ceiling(fwd, lvl, key, a) == exp
        else:
            assert sl_first(fwd) == -1 and sl_last(fwd, lvl) == -1
