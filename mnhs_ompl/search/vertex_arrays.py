"""The per-vertex arrays of an MNHS search (paper section 2), shared by the leaf-graph search
(``search.mnhs.SearchState``) and the component-graph route of the components engine
(``hierarchy.corridor``): both kernels read and write the same bundle, so it is allocated in one place.
"""
from __future__ import annotations

import numpy as np

from mnhs_ompl.search._openlist import RNG_SEED, new_skiplist


class VertexArrays:
    """Arrays over vertex ids 0..n-1: cost ``g``, summed log-grayness ``lg`` (eq. 4-5), ``key``,
    ``parent``, ``state`` (0 unseen), push counter ``tie``, vertex point ``px, py``, the skip-list open
    list ``fwd, lvl, rng`` and ``counters`` int64 counters ``ctr`` (their meaning is the kernel's).

    ``parent`` is written when a vertex is first generated and read only along traced paths, and a
    skip-list row only after its insert: left unfilled, so a 16 M-cell unit map costs no O(cells) pass
    before the first expansion (the zeroed arrays are calloc'ed: untouched pages cost nothing either).
    """

    def __init__(self, n: int, counters: int):
        self.g = np.zeros(n)
        self.lg = np.zeros(n)
        self.key = np.zeros(n)
        self.parent = np.empty(n, np.int32)
        self.state = np.zeros(n, np.uint8)
        self.tie = np.zeros(n, np.int64)
        self.px = np.zeros(n)
        self.py = np.zeros(n)
        self.fwd, self.lvl, self.rng = new_skiplist(n)
        self.ctr = np.zeros(counters, np.int64)

    def reset(self) -> None:
        """Ready for a new search: only the list head and the states are read before being written."""
        self.state[:] = 0
        self.fwd[-1, :] = -1
        self.lvl[-1] = 0
        self.rng[0] = RNG_SEED
        self.ctr[:] = 0
