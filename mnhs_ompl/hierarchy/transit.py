"""Transit guidance of the components engine's local A* (issue 11): HPA*'s transition points with exact
intra-cluster distances (Botea, Mueller, Schaeffer 2004), kept per component map.

Owner of the arrays of ``hierarchy._transit`` (see there for the method). The points and each vertex's
field are knowledge about the map: a field is made the first time a query's backward search needs its
vertex and kept with the component map's route space, within ``TRANSIT_BYTES`` (emptied between
queries when three quarters full); the per-query arrays are reused through a stamp.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from mnhs_ompl.cells.components import ComponentMap
from mnhs_ompl.hierarchy import _transit as T

#: border cells per transition point at most: a point is then at most 4 cells from where a shortest
#: path crosses, which costs it well under a cell (AR0500SR: the estimate at the start 1.007 x the
#: optimum at the median; 16: 1.018 and 1.10 at worst)
TRANSIT_SPACING = 8
#: bytes of the fields kept per component map (float64, a component's cells per vertex)
TRANSIT_BYTES = 64 * 2**20
#: the backward search goes on until its least key is this far (relative) past the start's cost, so
#: the vertices beside a shortest path have final costs too
TRANSIT_MARGIN = 0.05
#: weight of the octile estimate (towards the start) in the backward search: 1 makes every cost it
#: finalises exact along the points
TRANSIT_WEIGHT = 1.0
#: fields made between two calls of stop() (each a Dijkstra over at most a chunk's cells: up to ~0.5 ms)
TRANSIT_SLICE = 16


class TransitSpace:
    """The transit graph of a component map (points, per-component vertex lists, the field arena) and
    the arrays of its per-query search."""

    def __init__(self, cm: ComponentMap, spacing: int | None = None, max_bytes: int | None = None):
        spacing = TRANSIT_SPACING if spacing is None else spacing
        max_bytes = TRANSIT_BYTES if max_bytes is None else max_bytes
        npts = int(T.count_points(cm.label, cm.crossings, cm.ncross, cm.nx, spacing))
        cells = np.empty((npts, 2), np.int32)
        T.transit_points(cm.label, cm.crossings, cm.ncross, cm.nx, spacing, cells)
        self.vcell = cells.reshape(-1).copy()  # vertex 2i + j: point i, on the side of its crossing's column j
        nv = self.nv = self.vcell.shape[0]
        self.vcomp = cm.label[self.vcell].astype(np.int32)
        self.vindptr = np.empty(cm.n + 1, np.int64)
        self.vlist = np.empty(nv, np.int32)
        T.component_vertices(self.vcomp, cm.n, self.vindptr, self.vlist)
        c2 = cm.chunk * cm.chunk
        need = int(cm.size[self.vcomp].sum()) + c2 if nv else c2  # every vertex's field
        self.arena = np.empty(max(c2, min(need, max_bytes // 8)))  # pages touched as fields are made
        self.whole = self.arena.shape[0] >= need  # every field fits: never emptied
        self.voff = np.full(nv, -1, np.int64)
        self.lidx = np.empty(cm.nx * cm.ny, np.int32)  # a cell's place in its component's fields
        self.numbered = np.zeros(cm.n, np.uint8)
        self.meta = np.zeros(4, np.int64)  # arena entries used, -, fields made, field token
        w = max(nv, 1)
        self.H = np.empty(w)
        self.hst = np.zeros(w, np.int32)
        self.closed = np.zeros(w, np.int32)
        self.via = np.zeros(w, np.uint8)
        self.qstamp = 0
        self.hkey = np.empty(w)
        self.hnode = np.empty(w, np.int32)
        self.hpos = np.empty(w, np.int32)
        self.touched = np.empty(w, np.int32)
        self.lst = np.empty(w, np.int32)
        self.cst = np.zeros(cm.n, np.int32)
        self.coff = np.empty(cm.n, np.int64)
        self.ccnt = np.empty(cm.n, np.int32)
        self.fd = np.empty(c2)
        self.fmark = np.zeros(c2, np.int64)
        self.fkey = np.empty(c2)
        self.fnode = np.empty(c2, np.int32)
        self.fpos = np.empty(c2, np.int32)
        self.res = np.zeros(5)
        self.tq = np.array([0, -1], np.int64)  # this query's stamp, the goal's component

    def arrays(self) -> tuple:
        """What the local A*'s ``guided == 4`` reads (``_corridor._corridor_loop``)."""
        return (self.tq, self.lidx, self.cst, self.coff, self.ccnt, self.lst, self.H, self.voff, self.vcell,
                self.arena)

    def search(self, cm: ComponentMap, blocked: np.ndarray, cmark: np.ndarray, cstamp: int, s_cell: int,
               t_cell: int, stop: Callable[[], bool] | None) -> float | None:
        """The backward search of a query (marked components ``cmark == cstamp``), its results ready for
        ``arrays()``: the start's cost along the points (inf if the marked set does not join the two), or
        None when ``stop()`` said stop (asked every ``TRANSIT_SLICE`` fields made)."""
        if not self.whole and self.meta[0] > 0.75 * self.arena.shape[0]:  # between queries: room again
            self.voff[:] = -1
            self.meta[0] = 0
        if self.qstamp >= 2**31 - 2:
            self.hst[:] = 0
            self.closed[:] = 0
            self.cst[:] = 0
            self.qstamp = 0
        self.qstamp += 1
        q = self.qstamp
        self.res[:] = 0
        budget = 1 << 62 if stop is None else TRANSIT_SLICE
        while True:
            code = T.transit_search(blocked, cm.label, cmark, cstamp, cm.comp_chunk, cm.mx, cm.chunk, self.vcell,
                                    self.vcomp, self.vindptr, self.vlist, self.voff, self.arena, self.meta, self.lidx,
                                    self.numbered, s_cell, t_cell, TRANSIT_WEIGHT, TRANSIT_MARGIN, self.H, self.hst,
                                    self.closed, self.via, q, self.hkey, self.hnode, self.hpos, self.fd, self.fmark,
                                    self.fkey, self.fnode, self.fpos, self.touched, self.res, budget)
            if code == T.DONE:
                break
            if stop is not None and stop():
                return None
        T.component_lists(self.touched, int(self.res[1]), self.vcomp, self.H, self.via, self.cst, self.coff,
                          self.ccnt, q, self.lst)
        self.tq[0] = q
        self.tq[1] = cm.label[t_cell]
        return float(self.res[2])
