"""HMNHS on connectivity-aware cells: a coarse generation over components, a unit one in its corridor.

The paper's generations (3.4) search a coarse probabilistic map, decompose the path's cells and search
again; on gray-heavy maps (mazes, clutter, game maps) the coarse graph claims crossings that gray cells do
not have, so generation after generation is refuted (issue 11). This engine keeps the scheme and makes
the coarse graph honest:

- *Generation 1* runs MNHS (alpha neurons) over the ``ComponentMap``: free 4-connected components of
  a chunk, adjacent only through real crossings (portals). Its vertices are the crossings (a pair's
  portals close together on a border merged), as in HPA*'s abstract graph (Botea, Mueller, Schaeffer
  2004), with edges between the crossings of one component costed midpoint to midpoint, so the route's
  cost tracks a real path's length (a vertex per component at its centroid charged large components a
  detour to the centre). Its path is never refuted: every component is connected and every portal is
  a crossing, so it ranks by distance (``route_fitness``; eq. 4-5 with each component's grayness on
  request) and ends when neuron 1 holds the goal (``goal_neuron``).
- *Transfer* (3.4): beta open vertices spread from best to worst key are picked and their paths traced;
  the components on them, the found path's components (and with ``corridor_ring`` their neighbours)
  form the *reduced graph set*.
- *Generation 2* decomposes all of those components to unit cells at once and runs the paper's local A*
  over the reduced graph set at unit resolution; the section-4 remark that "the entire path is generated
  by this A* algorithm in negligible time" is literal here. Backup paths are the beta paths: the local A*
  takes one of them where it is shorter. Where the route winds (mazes, rooms) its estimate is the route's
  cost with exact distances inside each narrow component (``corridor_heuristic="fields"``, HPA*'s
  intra-cluster distances), kept per map: on a maze it expands about its path's cells.
- The cell path is pulled taut through its cells (funnel), shortened by line of sight and checked with
  the exact segment test; any-angle paths come out shorter than the 8-connected optimum.
- *Anytime* (section 3: stopped at any time, the robot moves along "the best path generated so far"):
  a local A* not done after ``FIRST_AFTER`` expansions waits while generation 1's route is refined into
  unit cells component by component (an A* inside each component from the crossing it enters by to the
  next crossing, bounded by the component's size: HPA*'s path refinement, in arrays of its own), pulled
  taut and checked: a first collision-free answer in time about its length (``first_answer``; a
  component whose exact distances to the next one a fields-guided query on this map made is walked
  down them instead of searched). A stop
  after it returns that path, complete and exact; the local A*'s path replaces it when shorter (a stop
  in the any-angle step leaves the local A*'s cell path). A query the local A* answers sooner needs no
  earlier answer and pays for none.

Resolution complete: the start's and goal's components are joined by a component path exactly when a
unit path joins the cells, and the local A* over the path's components always reaches the goal.
"""
from __future__ import annotations

import math
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from mnhs_ompl.cells import _components as CK
from mnhs_ompl.cells.components import ComponentMap, cached_component_map, component_map
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.hierarchy import _anyangle as A
from mnhs_ompl.hierarchy.trace import GenerationTrace, PlanResult
from mnhs_ompl.pathgeom import (SHORTCUT_SAMPLES, TIGHTEN_MIN_GAIN, TIGHTEN_STEPS, drop_straight, polyline_free,
                                polyline_free_in_slices, polyline_length, segment_free, tighten)
from mnhs_ompl.hierarchy import _corridor as K
from mnhs_ompl.hierarchy import _refine as R
from mnhs_ompl.hierarchy import _regions as L
from mnhs_ompl.hierarchy.transit import TransitSpace
from mnhs_ompl.search.astar import STOP_EVERY, grid_astar
from mnhs_ompl.search.vertex_arrays import VertexArrays


_MODES = {"distance": 0, "log": 1, "literal": 2}
#: unit-cell expansions of the local A* between two calls of stop() (about a millisecond)
CELL_BUDGET = 1 << 13
#: entries of a per-cell array touched between two calls of stop() by ``_CellSpace.fault_in``
FAULT_SLICE = 1 << 18
#: a cell path up to this long gets its any-angle steps in one kernel call (``_anyangle.final_path``,
#: well under a millisecond); a longer one step by step with stop() asked between the steps
FUSED_CELLS = 2048
#: cells of a long final path traced (``_trace``) or turned into points (``_final``) between two calls
#: of stop(): ~10-15 ms under load (the trace reads the parent array at random; a 4000 x 4000 maze's
#: path has ~2 x 10^5 cells, 90-100 ms to trace and 30-80 ms to turn into points in one call each)
PATH_SLICE = 1 << 15
#: funnel steps (``_anyangle.funnel_part``) of a long path's taut path between two calls of stop()
FUNNEL_SLICE = 1 << 15
#: cells walked by the exact segment tests of a long path's shortcut and check (``shortcut_forward_part``,
#: ``first_blocked_from``) between two calls of stop(): a few milliseconds
TEST_SLICE = 1 << 17


class _RouteSpace(VertexArrays):
    """Arrays of the generation-1 search, kept with the ComponentMap between queries: per vertex (2x + j
    crosses crossing x into component ``crossings[x, j]``, then the start and the goal: ``vcomp``) and
    per component."""

    def __init__(self, cm: ComponentMap):
        n = cm.n
        nv = 2 * cm.ncross + 2
        super().__init__(nv, 2)
        self.sv, self.tv = nv - 2, nv - 1
        self.vcomp = np.empty(nv, np.int32)
        self.vcomp[:nv - 2] = cm.crossings[:, :2].reshape(-1)
        self.entered = np.empty(nv, np.int32)
        self.cmark = np.zeros(n, np.int32)
        self.cstamp = 0
        self.touched = np.empty(n, np.int32)
        self.buf = np.empty(max(n, nv), np.int32)
        self.hc = np.empty(n)
        self.exit_box = np.empty((n, 4))
        self.succ = np.empty(n, np.int32)
        self.hrest = np.empty(n)
        # the guidance tables of the local A* and the first answer (``_fill_guidance``, ``_portal_estimate``):
        # sized here, so that a prepared grid's queries allocate nothing O(map)
        self.dkey = np.empty(2 * cm.npor + 2)
        self.hp = np.empty(cm.npor)
        self.toward = np.empty(cm.npor, np.int32)
        self.dnode = np.empty(2 * cm.npor + 2, np.int32)
        self.cpos = np.empty(n, np.int32)  # heap slots of the components (route_heuristic)
        self.ppos = np.empty(cm.npor, np.int32)  # and of the portals (portal_heuristic)
        self.picks = np.empty(16, np.int32)
        self.unmarked = np.zeros(n, np.int32)  # every component at stamp 0: the whole grid (``_flat``)
        self.fl: tuple | None = None  # the field arrays of ``corridor_heuristic="fields"`` (``_fields``)
        self.transit: TransitSpace | None = None  # ``corridor_heuristic="transit"``'s graph and fields
        # the first answer's search (``_refine.refine_route``): a chunk's worth, indexed by a cell's place
        # in its component's chunk, so that the local A* keeps its arrays while the first answer is made
        self.refine = _CellSpace(cm.chunk * cm.chunk)
        self.levels: dict[int, _Regions] = {}  # generation 1's second level by block size (``_region_route``)


class _Regions:
    """Generation 1's second level (``_regions``): regions of ``group x group`` chunks' components, their
    graph over the crossings between them and the per-query arrays of the route over it, kept with the
    route space (a prepared map's queries allocate nothing O(map))."""

    def __init__(self, cm: ComponentMap, group: int):
        self.region = np.empty(cm.n, np.int32)
        nr = self.nr = int(L.build_regions(cm.n, cm.crossings, cm.ncross, cm.comp_chunk, cm.mx, group, self.region))
        # the region graph over the crossings between two regions; ``pid`` the crossing's row in
        # ``cm.crossings``, so that a route vertex 2x + j is the same crossing at both levels
        ra, rb = self.region[cm.crossings[:, 0]], self.region[cm.crossings[:, 1]]
        border = np.flatnonzero(ra != rb).astype(np.int32)
        pairs = np.stack([ra[border], rb[border]], 1).astype(np.int32)
        self.indptr = np.empty(nr + 1, np.int64)
        self.nbr = np.empty(2 * border.size, np.int32)
        row = np.empty(2 * border.size, np.int32)
        CK.build_csr(nr, pairs, border.size, self.indptr, self.nbr, row)
        self.pid = border[row]
        nv = 2 * cm.ncross + 2
        self.vcomp = np.empty(nv, np.int32)
        self.vcomp[:nv - 2] = self.region[cm.crossings[:, :2].reshape(-1)]
        # grayness of a region (eq. 3 over it): its unit cells over its block's
        self.gray = np.bincount(self.region, weights=cm.size, minlength=nr) / float((group * cm.chunk) ** 2)
        order = np.argsort(self.region, kind="stable").astype(np.int32)
        self.clist = order
        self.cindptr = np.zeros(nr + 1, np.int64)
        np.cumsum(np.bincount(self.region, minlength=nr), out=self.cindptr[1:])
        self.rmark = np.zeros(nr, np.int32)
        self.allow = np.zeros(cm.n, np.int32)
        self.stamp = 0
        self.order = np.empty(nr, np.int32)
        self.oindptr = np.empty(cm.n + 1, np.int64)
        self.onbr = np.empty(2 * cm.ncross, np.int32)
        self.opid = np.empty(2 * cm.ncross, np.int32)

    def next_stamp(self) -> int:
        if self.stamp >= 2**31 - 2:
            self.rmark[:] = 0
            self.allow[:] = 0
            self.stamp = 0
        self.stamp += 1
        return self.stamp


class _CellSpace:
    """Per-unit-cell arrays of the generation-2 local A*, reused between queries through a stamp."""

    def __init__(self, n: int):
        self.seen = np.zeros(n, np.int32)
        self.stamp = 0
        self.closed = np.empty(n, np.uint8)
        self.g = np.empty(n)
        self.parent = np.empty(n, np.int32)
        self.pos = np.empty(n, np.int32)
        self.hkey = np.empty(n)
        self.hcell = np.empty(n, np.int32)
        self.ctr = np.zeros(4, np.int64)
        self.out = np.empty(n, np.int32)
        self.faulted = np.zeros(-(-n // FAULT_SLICE), bool)  # blocks ``fault_in`` touched

    def fault_in(self, lo: int, hi: int, stop: Callable[[], bool]) -> bool:
        """Touch the pages of entries ``lo .. hi - 1`` of the cell-indexed arrays, a block of
        ``FAULT_SLICE`` entries at a time with ``stop()`` asked between them; False when it said stop.

        Their first touch zero-fills fresh memory (numpy asks for huge pages: 2 MB at a time), ~21 bytes
        a cell, about 0.15-0.5 s on a 16 M cell grid; left to the local A* it lands inside one of its
        budgets (issue 15: +0.1-0.5 s over the limit on a 4000 x 4000 map's first query). Blocks done
        stay done for later queries.
        """
        first = True
        for blk in range(lo // FAULT_SLICE, -(-hi // FAULT_SLICE)):
            if self.faulted[blk]:
                continue
            if not first and stop():  # the caller asked just before
                return False
            first = False
            i, j = blk * FAULT_SLICE, min((blk + 1) * FAULT_SLICE, self.seen.shape[0])
            for arr in (self.seen, self.closed, self.g, self.parent, self.pos):
                arr[i:j] = 0  # contents do not matter (``seen`` must be 0, the others are stamped)
            self.faulted[blk] = True
        return True

    def next_stamp(self, n: int = 1) -> int:
        """The first of ``n`` fresh stamps (``stamp`` is the last)."""
        if self.stamp + n >= 2**31 - 1:
            self.seen[:] = 0
            self.stamp = 0
        self.stamp += n
        return self.stamp - n + 1


_spaces_lock = threading.Lock()
_route_spaces: dict[int, tuple[ComponentMap, _RouteSpace]] = {}
_cell_spaces: dict[int, _CellSpace] = {}


def _take(cm: ComponentMap, ncells: int) -> tuple[_RouteSpace, _CellSpace]:
    with _spaces_lock:
        r = _route_spaces.pop(id(cm), None)
        c = _cell_spaces.pop(ncells, None)
    rs = r[1] if r is not None and r[0] is cm else _RouteSpace(cm)
    cs = c if c is not None else _CellSpace(ncells)
    return rs, cs


def _give(cm: ComponentMap | None, rs: _RouteSpace | None, cs: _CellSpace, ncells: int) -> None:
    with _spaces_lock:
        if cm is not None:
            while len(_route_spaces) >= 4:
                _route_spaces.pop(next(iter(_route_spaces)))
            _route_spaces[id(cm)] = (cm, rs)
        while len(_cell_spaces) >= 2:
            _cell_spaces.pop(next(iter(_cell_spaces)))
        _cell_spaces[ncells] = cs


def prepare_components(grid: CSpaceGrid, p: Any, stop: Callable[[], bool] | None) -> ComponentMap:
    """Everything the queries of ``grid`` share, built before them (``hierarchy.prepare``): the component
    map (cached per grid, ``cells.components``), the generation-1 route space of its crossings, the local
    A*'s per-cell arrays with every page touched. Queries
    then do no O(map) work of their own. ``stop`` is asked between slices
    (``SearchStopped``); what was done is kept and the next call or query goes on from there."""
    cm = component_map(grid, p.chunk, cache=True, stop=stop)
    go = stop if stop is not None else (lambda: False)
    ncells = grid.nx * grid.ny
    rs, cs = _take(cm, ncells)
    try:
        if not cs.fault_in(0, ncells, go):
            raise SearchStopped("stopped while touching the local A*'s memory")
    finally:
        _give(cm, rs, cs, ncells)
    return cm


_free_labels: "weakref.WeakKeyDictionary[CSpaceGrid, np.ndarray]" = weakref.WeakKeyDictionary()
_ONE_MARK = np.zeros(1, np.int32)  # label 0 (every free cell of a free label) at stamp 0


def _free_label(grid: CSpaceGrid) -> np.ndarray:
    """-1 for a blocked cell, 0 for a free one (flat, int32): the whole grid as one corridor, for short
    queries on a grid without a component map; kept for the last two grids."""
    with _spaces_lock:
        lab = _free_labels.get(grid)
    if lab is None:
        lab = np.where(grid.blocked.reshape(-1), np.int32(-1), np.int32(0)).astype(np.int32)
        with _spaces_lock:
            while len(_free_labels) >= 2:
                _free_labels.pop(next(iter(_free_labels.keys())))
            _free_labels[grid] = lab
    return lab


def _cell_of(grid: CSpaceGrid, uv) -> tuple[int, int]:
    return min(int(uv[0]), grid.nx - 1), min(int(uv[1]), grid.ny - 1)


def plan_components(grid: CSpaceGrid, start: tuple[float, float], goal: tuple[float, float], p: Any,
                    stop: Callable[[], bool] | None, on_generation: Callable[[GenerationTrace], None] | None,
                    t0: float, fmax: float) -> PlanResult:
    """The component engine behind ``hmnhs`` (endpoints already validated; ``p`` is its HMNHSParams)."""
    if p.direct_check and segment_free(grid.blocked, start, goal):
        return _straight(start, goal, p, fmax, on_generation, t0)
    sx, sy = _cell_of(grid, start)
    gx, gy = _cell_of(grid, goal)
    dx, dy = abs(sx - gx), abs(sy - gy)
    if max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy) < p.flat_below:
        return _flat(grid, start, goal, (sx, sy), (gx, gy), p, stop, on_generation, t0, fmax)
    if stop is not None and stop():  # the component map is O(cells) to build on a map's first query
        raise SearchStopped("stopped before the first path (0 expansions)")
    try:
        # built in slices under stop(); with keep_map an interrupted build is resumed by the next query
        cm = component_map(grid, p.chunk, cache=p.keep_map, stop=stop)
    except SearchStopped as e:
        raise SearchStopped(f"stopped before the first path (0 expansions): {e}") from None
    nx = grid.nx
    ncells = grid.nx * grid.ny
    s_cell = sy * nx + sx
    t_cell = gy * nx + gx
    tc = int(cm.label[t_cell])
    rs, cs = _take(cm, ncells)
    try:
        g1 = _route(cm, rs, start, goal, int(cm.label[s_cell]), tc, p, fmax, stop, t0)
        tr1 = g1.trace
        traces = [tr1]
        ncorr = _transfer(cm, rs, g1, p)
        if on_generation is not None:
            on_generation(tr1)
        reached = p.certainty is not None and g1.grey >= p.certainty  # the abstract's stop rule
        # the local A* touches cells of the marked components only: the rows of their chunks
        chunks = cm.comp_chunk[rs.touched[:ncorr]]  # chunk ids are row-major: their rows span min..max // mx
        span = (int(chunks.min()) // cm.mx * cm.chunk * nx, min(cm.ny, (int(chunks.max()) // cm.mx + 1) * cm.chunk) * nx)
        if reached or (stop is not None and (stop() or not cs.fault_in(span[0], span[1], stop))):
            return _coarse(g1, traces, t0, reached)
        tg = time.perf_counter()
        exp1 = tr1.expanded
        made = []  # the anytime first answer, when the local A* asks for it (``_local_astar``)

        def first_answer() -> bool:  # generation 1's route refined to unit cells; False: stop() said stop
            made.append(_first_path(grid, cm, rs, cs, g1, s_cell, t_cell, start, goal, stop))
            return made[0] is not None and not (stop is not None and stop())

        # -- generation 2: the local A* over the reduced graph set at unit resolution -------------------
        code = _local_astar(grid, cm, rs, cs, s_cell, t_cell, tc, start, goal, g1.cost, p, stop,
                            first_answer if p.first_answer else None)
        first = made[0] if made else None
        if code == PAUSED:  # stopped in or right after the first answer
            if first is None:
                return _coarse(g1, traces, t0, False)
            return _first_result(traces, first, exp1, int(cs.ctr[0]), t0, g1.t_first, tg, tr1, p, fmax, on_generation,
                                 True, nx)
        exp2 = int(cs.ctr[0])
        exp_first = first[3] if first is not None else 0
        if code == K.EXHAUSTED:  # cannot happen (the route's components are connected); keep the promise anyway
            raise RuntimeError(f"local A* found no path inside a connected corridor ({start} -> {goal})")
        if code == K.BUDGET and first is not None:
            # out of time after the first answer: the best path so far, complete and collision-free
            return _first_result(traces, first, exp1, exp2, t0, g1.t_first, tg, tr1, p, fmax, on_generation,
                                 True, nx)
        if code == K.BUDGET:
            # out of time in the local A*: the cell path to the expanded cell nearest the goal, a valid
            # path that stops short (approximate)
            kc = K.trace_cells(cs.parent, s_cell, int(cs.ctr[2]), cs.out)
            part = cs.out[:kc]
            pts = np.stack([part % nx, part // nx], 1) + 0.5
            pts[0] = start
            pts = drop_straight(pts)  # valid by construction (see _any_angle): no O(length) check
            return _stopped(traces, pts, g1.route, exp1 + exp2 + exp_first, t0, g1.t_first, tg, tr1, p, fmax,
                            on_generation)
        kc = _trace(cs, s_cell, t_cell, stop)
        if kc < 0:  # out of time tracing a long path: the first answer, else the coarse route
            if first is not None:
                return _first_result(traces, first, exp1, exp2, t0, g1.t_first, tg, tr1, p, fmax, on_generation,
                                     True, nx)
            return _coarse(g1, traces, t0, False)
        flat = cs.out[:kc].copy()
        ulen = float(cs.g[t_cell])
        res = _final(grid, flat, ulen, start, goal, traces, first, exp1, exp2, exp_first, t0, g1.t_first, tg, p,
                     fmax, stop, on_generation, g1)
        if p.length_bound is None or not res.certain or res.stopped or _guided(start, goal, g1.cost, p):
            return res
        better = _second_look(grid, cm, rs, cs, s_cell, t_cell, res.length / p.length_bound,
                              max(SECOND_MIN, int(SECOND_CAP * (exp1 + exp2))), stop)
        if better is None:
            return res
        flat2, ulen2, exp3 = better
    finally:
        _give(cm, rs, cs, ncells)
    # with the first answer, so that its time stays the time to the first free path
    res2 = _final(grid, flat2, ulen2, start, goal, traces[:1], first, exp1, exp2 + exp3, exp_first, t0, g1.t_first,
                  tg, p, fmax, stop, None, g1)
    if not res2.certain or res2.length >= res.length:
        return res
    if on_generation is not None:
        on_generation(res2.generations[-1])
    return res2


#: the bounded second look (``HMNHSParams.length_bound``) gives up after this many times the expansions
#: of generations 1 and 2 (at least ``SECOND_MIN``): it then keeps the first path, unproven
SECOND_CAP = 4.0
SECOND_MIN = 1 << 14
#: expansions of the second look between two looks at its lower bound (and at stop())
SECOND_SLICE = 1 << 10
#: the second look is tried only where the bound it must reach is at most this times the octile
#: distance: paths up to 1.03 x 1.05 = 1.08 x it (nearly straight queries: the weighted local A*'s
#: staircase around city blocks, fresh-202 city1408 1.061 -> 0.956). There the shell of cells it closes
#: is thin (tune maps: +4-15 % CPU in all); at 1.1 it cost +20-45 % (rooms, city), the octile bound
#: being weak wherever the path bends
SECOND_SPAN = 1.03


def _second_look(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, cs: _CellSpace, s_cell: int, t_cell: int,
                 target: float, cap: int, stop: Callable[[], bool] | None):
    """A bounded-suboptimality check of the final path (its length / ``length_bound`` is ``target``).

    An unweighted A* over the whole grid (octile estimate: consistent, so the least key of its open list
    never falls and never exceeds the 8-connected optimum) runs until that bound reaches ``target``
    (the path is proven within ``length_bound`` x the optimum: None) or it pops the goal first (the
    optimum itself: (flat cells, cost, expansions)). Where the path is within the bound of the octile
    distance it is proven before the first expansion. It closes every cell whose key lies between the
    octile distance and ``target``: a thin shell around the straight line while ``target`` is at most
    ``SECOND_SPAN`` x the octile distance; beyond, nearly what A* closes, so it is tried only when the
    ellipse that holds every such cell (foci the start and the goal, axis ``target``) has at most
    ``cap`` cells (a short query with a detour: fresh seed 777123's city1664, 1.076 x).
    None too after ``cap`` expansions (unproven) or when stop() says stop (asked every
    ``SECOND_SLICE`` expansions).
    """
    nx = grid.nx
    sx, sy, gx, gy = s_cell % nx, s_cell // nx, t_cell % nx, t_cell // nx
    ax, ay = abs(sx - gx), abs(sy - gy)
    octile = max(ax, ay) + (math.sqrt(2.0) - 1.0) * min(ax, ay)
    if octile >= target:
        return None
    # every cell it closes has g + h < target, so it lies in the ellipse |s n| + |n t| < target
    a = 0.5 * target
    b = math.sqrt(max(a * a - 0.25 * (ax * ax + ay * ay), 0.0))
    if target > SECOND_SPAN * octile and math.pi * (a + 1.0) * (b + 1.0) > cap:
        return None
    stamp = cs.next_stamp()
    cs.ctr[:] = 0
    while True:
        if stop is not None and stop():
            return None
        code = K.corridor_astar(grid.blocked, cm.label, rs.unmarked, 0, s_cell, t_cell, 1.0, 0, 1.0, _NO_BOX, _NO_F, -1,
                                0.0, 0.0, _NO_I64, _NO_I32, _NO_PORTALS, _NO_F, _NO_I32, _NO_FIELDS, _NO_TRANSIT,
                                cs.seen, stamp,
                                cs.closed, cs.g, cs.parent, cs.pos, cs.hkey, cs.hcell, cs.ctr, SECOND_SLICE)
        if code == K.FOUND:
            kc = K.trace_cells(cs.parent, s_cell, t_cell, cs.out)
            return cs.out[:kc].copy(), float(cs.g[t_cell]), int(cs.ctr[0])
        # key = f - 1e-9 g <= f: the least key bounds every path still open from below
        if code != K.BUDGET or cs.hkey[0] >= target or cs.ctr[0] >= cap:
            return None


def _trace(cs: _CellSpace, s_cell: int, t_cell: int, stop: Callable[[], bool] | None) -> int:
    """``K.trace_cells`` into ``cs.out`` (the same cells), ``PATH_SLICE`` steps at a time with stop()
    asked between them; -1 when it said stop."""
    if stop is None:
        return K.trace_cells(cs.parent, s_cell, t_cell, cs.out)
    out = cs.out
    out[0] = t_cell
    k = 1
    while out[k - 1] != s_cell:
        if k > 1 and stop():
            return -1
        k = K.trace_part(cs.parent, s_cell, out, k, PATH_SLICE)
    K.reverse(out, k)
    return k


def _straight(start, goal, p: Any, fmax: float, on_generation, t0: float) -> PlanResult:
    """The straight segment is free: it is the shortest path, no generation can improve on it."""
    seg = np.array([start, goal], float)
    now = time.perf_counter()
    length = polyline_length(seg)
    tr = GenerationTrace(index=1, cells=np.empty(0, np.int32), cell_rects=np.empty((0, 4), np.int64), path_uv=seg,
                         length=length, cost=length, grayness=1.0, fitness=_fitness(length, 1.0, p, fmax), leaves=0,
                         time_s=now - t0, elapsed_s=now - t0)
    if on_generation is not None:
        on_generation(tr)
    return PlanResult(path_uv=seg, raw_uv=seg, length=length, raw_length=length, certain=True, stopped=False,
                      cells=np.empty((0, 2), np.int64), generations=[tr], expanded=0, time_s=now - t0,
                      time_to_first_s=now - t0, cellmap=None, time_to_first_free_s=now - t0, from_generation=1)


@dataclass
class _Generation1:
    """What generation 1 hands on: its trace, the route's components and points, cost and grayness."""
    trace: GenerationTrace
    route: np.ndarray
    k: int
    route_pts: np.ndarray
    cost: float
    grey: float
    t_first: float  # seconds from the query's start to the coarse path


def _route(cm: ComponentMap, rs: _RouteSpace, start, goal, sc: int, tc: int, p: Any, fmax: float,
           stop: Callable[[], bool] | None, t0: float) -> _Generation1:
    """Generation 1: MNHS over the crossings of the component graph (route_fitness: distance or eq. 4-5).
    Raises SearchStopped, and NoPathError when the start's free region does not reach the goal."""
    tg = time.perf_counter()
    mode = _MODES[p.route_fitness or p.fitness]
    invk = 1.0 / p.scale
    sv, tv = rs.sv, rs.tv
    sel = np.empty(max(p.alpha, 1), np.int32)
    budget = 1 << 62 if stop is None else max(p.budget, 1)
    graph, exp0 = (cm.xindptr, cm.xnbr, cm.xid), 0
    if p.route_regions is not None and cm.ncross >= REGION_MIN_CROSSINGS:
        lv = rs.levels.get(p.route_regions)
        if lv is None:
            lv = rs.levels[p.route_regions] = _Regions(cm, p.route_regions)
        lv.vcomp[sv], lv.vcomp[tv] = lv.region[sc], lv.region[tc]
        _route_search(rs, lv.indptr, lv.nbr, lv.pid, cm.xmx, cm.xmy, lv.gray, lv.vcomp, start, goal, p, mode, invk,
                      fmax, budget, sel, stop, 0)
        exp0 = int(rs.ctr[1])
        nchain = K.trace(rs.parent, tv, rs.buf)
        stamp = lv.next_stamp()
        L.allow_route(rs.buf, nchain, lv.vcomp, lv.indptr, lv.nbr, REGION_RING, lv.rmark, stamp, lv.order,
                      lv.cindptr, lv.clist, lv.allow, stamp)
        L.masked_csr(cm.n, cm.xindptr, cm.xnbr, cm.xid, lv.allow, stamp, lv.oindptr, lv.onbr, lv.opid)
        graph = (lv.oindptr, lv.onbr, lv.opid)
    rs.vcomp[sv], rs.vcomp[tv] = sc, tc
    _route_search(rs, *graph, cm.xmx, cm.xmy, cm.gray, rs.vcomp, start, goal, p, mode, invk, fmax, budget, sel, stop,
                  exp0)
    nchain = K.trace(rs.parent, tv, rs.buf)
    route = np.empty(nchain - 1, np.int32)
    k = K.route_components(rs.buf, nchain, rs.vcomp, route, rs.entered)
    route_pts = np.empty((k + 1, 2))
    rects = np.empty((k, 4), np.int64)
    grey, route_len = K.route_points(route, k, rs.entered, cm.xmx, cm.xmy, cm.gray, cm.comp_chunk, cm.mx,
                                     cm.chunk, cm.nx, cm.ny, start[0], start[1], goal[0], goal[1], route_pts, rects)
    cost = float(rs.g[tv])
    now = time.perf_counter()
    tr1 = GenerationTrace(index=1, cells=route, cell_rects=rects, path_uv=route_pts, length=route_len,
                          cost=cost, grayness=grey, fitness=_fitness(cost, grey, p, fmax), leaves=cm.n,
                          expanded=exp0 + int(rs.ctr[1]), time_s=now - tg, elapsed_s=now - t0)
    return _Generation1(tr1, route, k, route_pts, cost, grey, now - t0)


#: generation 1 routes over regions first (``HMNHSParams.route_regions``) on a component map with at
#: least this many crossings; on a smaller one the route over the components is cheap already
REGION_MIN_CROSSINGS = 1 << 12
#: the route over the components may use the regions on the region route and their neighbours this
#: many steps out in the region graph
REGION_RING = 1


def _route_search(rs: _RouteSpace, indptr, nbr, pid, pmx, pmy, gray, vcomp, start, goal, p: Any, mode: int,
                  invk: float, fmax: float, budget: int, sel, stop: Callable[[], bool] | None, before: int) -> None:
    """MNHS from the start to the goal over the route graph ``indptr, nbr, pid`` (components or regions,
    their vertices ``vcomp``) into ``rs``'s vertex arrays. Raises SearchStopped, and NoPathError when the
    start's free region does not reach the goal (``before``: expansions of an earlier level, reported)."""
    sv, tv = rs.sv, rs.tv
    rs.reset()
    K.route_init(sv, gray[vcomp[sv]], start[0], start[1], goal[0], goal[1], mode, invk, fmax, rs.g, rs.lg,
                 rs.key, rs.parent, rs.state, rs.tie, rs.px, rs.py, rs.fwd, rs.lvl, rs.rng, rs.ctr)
    while True:
        if stop is not None and stop():
            raise SearchStopped(f"stopped before the first path ({before + int(rs.ctr[1])} expansions)")
        code = K.route_search(indptr, nbr, pid, pmx, pmy, gray, vcomp, sv, tv, goal[0], goal[1], p.alpha, mode, invk,
                              fmax, p.route_weight, p.goal_neuron == "best", budget, rs.g, rs.lg, rs.key, rs.parent,
                              rs.state, rs.tie, rs.px, rs.py, rs.fwd, rs.lvl, rs.rng, rs.ctr, sel)
        if code != K.BUDGET:
            break
    if code == K.EXHAUSTED:
        raise NoPathError(f"no path from {start} to {goal}: the start's free region does not reach the goal "
                          f"({before + int(rs.ctr[1])} portal crossings expanded)")


def _coarse(g1: _Generation1, traces: list, t0: float, reached: bool) -> PlanResult:
    """Out of time before a unit path (or the ``certainty`` rule reached): generation 1's path through the
    crossings is all there is (anytime; not verified)."""
    tr1 = g1.trace
    return PlanResult(path_uv=g1.route_pts, raw_uv=g1.route_pts, length=tr1.length, raw_length=tr1.length,
                      certain=False, stopped=not reached, cells=g1.route, generations=traces, expanded=tr1.expanded,
                      time_s=time.perf_counter() - t0, time_to_first_s=g1.t_first, cellmap=None, from_generation=1,
                      reached_certainty=reached)


def _transfer(cm: ComponentMap, rs: _RouteSpace, g1: _Generation1, p: Any) -> int:
    """Transfer (3.4): beta points spread over the open list; their paths, the route's components (and
    ``corridor_ring`` neighbours) are marked as the reduced graph set. Returns how many were marked."""
    rs.cstamp += 1
    if rs.cstamp >= 2**31 - 1:
        rs.cmark[:] = 0
        rs.cstamp = 1
    if rs.picks.shape[0] < max(p.beta, 1):
        rs.picks = np.empty(max(p.beta, 1), np.int32)
    npk, ncorr = K.reduced_set(rs.fwd, rs.parent, rs.vcomp, g1.route, g1.k, rs.tv, p.beta, cm.indptr, cm.nbr,
                               p.corridor_ring, rs.cmark, rs.cstamp, rs.touched, rs.buf, rs.picks)
    picks = rs.picks[:npk]
    tr1 = g1.trace
    tr1.beta_points = np.empty((npk, 2))  # (np.stack costs ~10 us of Python a query)
    tr1.beta_points[:, 0] = rs.px[picks]
    tr1.beta_points[:, 1] = rs.py[picks]
    tr1.passed = int(ncorr)
    return int(ncorr)


def _fill_guidance(cm: ComponentMap, rs: _RouteSpace, tc: int, goal, guided: int) -> None:
    """The tables of the local A*'s estimate ``guided`` (0 octile, 1 route, 2 portals, 3 fields) for the
    marked set."""
    if guided == 2:
        _portal_estimate(cm, rs, tc, goal)
    elif guided in (1, 3):
        K.route_heuristic(cm.indptr, cm.nbr, cm.pid, cm.portals, cm.pmx, cm.pmy, cm.cx, cm.cy, rs.cmark,
                          rs.cstamp, tc, goal[0], goal[1], rs.hc, rs.exit_box, rs.hrest, rs.succ, _dheap(rs, cm),
                          rs.dnode, rs.cpos)


def _guided(start, goal, cost: float, p: Any) -> int:
    """Which estimate the local A* takes (0 octile, 1 route, 2 portals, 3 fields) for a route of ``cost``."""
    if p.corridor_heuristic == "auto":
        # the route winds (a maze, rooms, a large obstacle): let it guide the unit search; it runs
        # nearly straight (clutter): the octile distance does better, route guidance only bends it
        straight = math.hypot(goal[0] - start[0], goal[1] - start[1])
        return 3 if cost > p.winding_above * max(straight, 1e-9) else 0
    return {"octile": 0, "route": 1, "portals": 2, "fields": 3, "transit": 4}[p.corridor_heuristic]


#: components whose fields (``corridor_heuristic="fields"``) are made between two calls of stop() before
#: the local A* starts (each a Dijkstra over at most a chunk's cells)
FIELD_SLICE = 32
#: bytes of the arena of exact in-component distances kept per component map (``_fields``)
FIELD_BYTES = 64 * 2**20
#: components of grayness (their share of their chunk) below this get a field; in a mostly free chunk
#: the octile distance to the exit is near exact and a field would cost more than it saves
FIELD_GRAY = 0.5


def _fields(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, t_cell: int) -> tuple:
    """The field arrays of ``corridor_heuristic="fields"`` (``_corridor.resolve_field``), kept with the
    route space: the fields already computed are knowledge about the map (bounded by ``FIELD_BYTES``,
    emptied when three quarters full); the per-query entries are stamped with ``rs.cstamp``."""
    c2 = cm.chunk * cm.chunk
    if rs.fl is None:
        cells = min(4 * int(cm.size.sum()) + c2, FIELD_BYTES // 8)
        n = cm.n
        rs.fl = (np.empty(max(cells, 2 * c2), np.float64), np.full(2 * cm.npor, -1, np.int64),
                 np.empty(grid.nx * grid.ny, np.int32), np.empty(n, np.int64), np.empty(n), np.zeros(n, np.int32),
                 rs.succ, rs.hc, np.empty(n, np.int32), np.empty(c2), np.empty(c2), np.empty(c2, np.int32),
                 np.empty(c2, np.int32), np.array([0, cm.mx, cm.chunk, 0, 0], np.int64), cm.comp_chunk, cm.nbr,
                 (cm.gray < FIELD_GRAY).astype(np.uint8), rs.exit_box, rs.hrest, np.zeros(n, np.uint8),
                 np.zeros(c2, np.int64))
    fl = rs.fl
    meta = fl[13]
    if meta[0] > 0.75 * (fl[0].shape[0] - c2):
        fl[1][:] = -1
        meta[0] = 0
    if rs.cstamp == 1:  # the stamps started again
        fl[5][:] = 0
    meta[3] = t_cell
    return fl


def _portal_estimate(cm: ComponentMap, rs: _RouteSpace, tc: int, goal) -> None:
    """Fill ``rs.hp`` / ``rs.toward``: each marked portal's cost on to the goal (``portal_heuristic``)."""
    if rs.hp.shape[0] < cm.npor or rs.ppos.shape[0] < cm.npor:
        rs.hp = np.empty(cm.npor)
        rs.toward = np.empty(cm.npor, np.int32)
        rs.ppos = np.empty(cm.npor, np.int32)
    K.portal_heuristic(cm.indptr, cm.nbr, cm.pid, cm.portals, rs.cmark, rs.cstamp, tc, goal[0], goal[1], rs.hp,
                       rs.toward, _dheap(rs, cm), rs.dnode, rs.ppos)


#: the local A* still running after this many expansions (1.5-2 ms CPU) waits for the anytime first
#: answer (``_first_path``); a query it answers sooner needs no earlier answer, and the first answer's
#: own search (~20-30 % of a query's time on generated maps) is not made. A fields-guided one (a
#: winding route) makes its fields as it starts (bundled maze: ~3.5 ms): there the first answer comes
#: before it
FIRST_AFTER = 1 << 12
#: ``_local_astar``: stop() said stop in the first answer or right after it
PAUSED = -1


def _local_astar(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, cs: _CellSpace, s_cell: int, t_cell: int,
                 tc: int, start, goal, cost: float, p: Any, stop: Callable[[], bool] | None,
                 first_answer: Callable[[], bool] | None = None) -> int:
    """Generation 2: the local A* over the reduced graph set in budgets under ``stop``. Returns the
    kernel's code, or ``PAUSED``; counters in cs.ctr. Not done after ``FIRST_AFTER`` expansions (or its
    first budget, if smaller; guided by fields: before it starts) it calls ``first_answer`` once, before
    it first asks ``stop``, and goes on only if that returns True.

    An octile-guided search (``corridor_heuristic="auto"`` on a nearly straight route) still going after
    ``fields_after`` x the route's cost in expansions (at least ``FIELDS_AFTER_MIN``) is filling the
    pocket in front of an obstacle the route goes round (bundled single: 187k expansions for a path of
    1.5k cells): from there on the route's fields guide it, which know the way round. Its open cells
    are keyed again (``rekey_open``); what it closed stays closed, so the work done is kept.
    """
    guided = _guided(start, goal, cost, p)
    limit = 1 << 62
    if guided == 0 and p.corridor_heuristic == "auto" and p.fields_after is not None:
        limit = max(FIELDS_AFTER_MIN, int(p.fields_after * cost))
    _fill_guidance(cm, rs, tc, goal, guided)
    fl = _fields(grid, cm, rs, t_cell) if guided == 3 else _NO_FIELDS
    if first_answer is not None and guided == 3:
        if not first_answer():
            return PAUSED
        first_answer = None
    stamp = cs.next_stamp()
    cs.ctr[:] = 0
    if guided == 3 and stop is not None and not _resolve_fields(grid, cm, rs, tc, fl, (int(cm.label[s_cell]),), stop):
        # the route's fields (the first expansion resolves the start's chain of components to the goal),
        # FIELD_SLICE components at a time under stop(); stopped: no expansion, the start the best cell
        cs.ctr[2] = s_cell
        return K.BUDGET
    tf = _NO_TRANSIT
    if guided == 4:
        if rs.transit is None:
            rs.transit = TransitSpace(cm)
        if rs.transit.search(cm, grid.blocked, rs.cmark, rs.cstamp, s_cell, t_cell, stop) is None:
            cs.ctr[2] = s_cell  # stopped before the first expansion, as above
            return K.BUDGET
        tf = rs.transit.arrays()
    pending = [first_answer]
    code = _run_local(grid, cm, rs, cs, s_cell, t_cell, tc, goal, guided, fl, stamp, p, stop, limit, pending, tf)
    if code == K.BUDGET and int(cs.ctr[0]) >= limit and not (stop is not None and stop()):
        _fill_guidance(cm, rs, tc, goal, 3)
        fl = _fields(grid, cm, rs, t_cell)
        opened = np.unique(cm.label[cs.hcell[:int(cs.ctr[1])]])
        if stop is not None and not _resolve_fields(grid, cm, rs, tc, fl, opened, stop):
            return K.BUDGET  # out of time: the best cell so far (cs.ctr[2]) as after any budget
        K.rekey_open(grid.blocked, cm.label, rs.cmark, rs.cstamp, t_cell, p.corridor_weight, p.field_guide,
                     rs.exit_box, rs.hrest, tc, cm.indptr, fl, cs.g, cs.pos, cs.hkey, cs.hcell, cs.ctr, cs.out)
        code = _run_local(grid, cm, rs, cs, s_cell, t_cell, tc, goal, 3, fl, stamp, p, stop, 1 << 62, pending,
                          _NO_TRANSIT)
    return code


#: ``HMNHSParams.fields_after`` never switches the local A* before this many expansions (a short
#: query's search is cheap whatever its estimate)
FIELDS_AFTER_MIN = 1 << 12


def _resolve_fields(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, tc: int, fl: tuple, comps,
                    stop: Callable[[], bool]) -> bool:
    """The fields of the chains of components ``comps`` to the goal's, ``FIELD_SLICE`` components at a
    time with stop() asked between; False when it said stop."""
    for c in comps:
        while not K.resolve_field_part(grid.blocked, cm.label, rs.cmark, rs.cstamp, cm.indptr, tc, int(c), fl,
                                       FIELD_SLICE):
            if stop():
                return False
    return True


def _run_local(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, cs: _CellSpace, s_cell: int, t_cell: int,
               tc: int, goal, guided: int, fl: tuple, stamp: int, p: Any, stop: Callable[[], bool] | None,
               limit: int, pending: list, tf: tuple) -> int:
    """The local A* (estimate ``guided``, its tables filled) until it ends, ``stop`` says stop or it has
    made ``limit`` expansions in all (then BUDGET); ``pending[0]``: the first answer as in
    ``_local_astar`` (None once made)."""
    cbudget = 1 << 62 if stop is None else CELL_BUDGET
    budget = cbudget if pending[0] is None else min(cbudget, max(FIRST_AFTER - int(cs.ctr[0]), 1))
    while True:
        code = K.corridor_astar(grid.blocked, cm.label, rs.cmark, rs.cstamp, s_cell, t_cell,
                                p.corridor_weight, guided, p.field_guide if guided == 3 else p.route_guide,
                                rs.exit_box, rs.hrest, tc, goal[0], goal[1], cm.indptr, cm.pid, cm.portals, rs.hp,
                                rs.toward, fl, tf, cs.seen, stamp, cs.closed, cs.g, cs.parent, cs.pos, cs.hkey,
                                cs.hcell, cs.ctr, min(budget, limit - int(cs.ctr[0])))
        if code == K.BUDGET and pending[0] is not None and int(cs.ctr[0]) >= FIRST_AFTER:
            if not pending[0]():
                return PAUSED
            pending[0] = None
            budget = cbudget
            if int(cs.ctr[0]) < limit:
                continue
        if code == K.BUDGET and int(cs.ctr[0]) >= limit:
            break  # the switch to the fields (``_local_astar``)
        if code == K.BUDGET and pending[0] is not None:
            budget = min(cbudget, max(FIRST_AFTER - int(cs.ctr[0]), 1))
            continue
        if code != K.BUDGET or (stop is not None and stop()):
            break
    return code


def _final(grid: CSpaceGrid, flat: np.ndarray, ulen: float, start, goal, traces: list, first, exp1: int, exp2: int,
           exp_first: int, t0: float, t_first: float, tg: float, p: Any, fmax: float, stop, on_generation,
           g1: _Generation1) -> PlanResult:
    """The local A*'s cell path made any-angle: the final answer (or the first one, when shorter). Out of
    time while a long path's points are made: the first answer, else generation 1's route."""
    nx = grid.nx
    tr1 = traces[0]
    pts = _points(flat, nx, start, goal, stop)
    if pts is None:
        if first is not None:
            return _first_result(traces, first, exp1, exp2, t0, t_first, tg, tr1, p, fmax, on_generation, True, nx)
        return _coarse(g1, traces, t0, False)
    cells_xy, raw, rects2, raw_len = pts
    # the first collision-free path: the cell path is complete and valid by construction (the local A*
    # checked every cell it enters and both edge neighbours of every corner it turns: no squeezing);
    # a stop in the any-angle step returns it, whose paths are shorter (taut through the same cells)
    t_free = time.perf_counter()
    # out of time after the local A*: the taut path without line-of-sight shortening (issue 15)
    shorten_now = p.shorten and not (stop is not None and stop())
    path, certain = _any_angle(grid, flat, start, goal, raw, shorten_now, p.tighten_max_vertices, p.tighten_passes,
                               stop)
    length = raw_len if path is raw else polyline_length(path)
    if first is not None and (not certain or first[2] < length):
        # anytime answers only get shorter: the first answer stays if the final path is longer (a stop in
        # the any-angle step may leave the cell path)
        return _first_result(traces, first, exp1, exp2, t0, t_first, tg, tr1, p, fmax, on_generation,
                             stop is not None and stop(), nx)
    now = time.perf_counter()
    tr2 = GenerationTrace(index=2, cells=flat, cell_rects=rects2, path_uv=raw, length=raw_len, cost=ulen, grayness=1.0,
                          fitness=_fitness(ulen, 1.0, p, fmax), leaves=int(tr1.passed), passed=0,
                          expanded=exp2, local_expanded=exp2, time_s=now - tg, elapsed_s=now - t0)
    traces.append(tr2)
    if on_generation is not None:
        on_generation(tr2)
    return PlanResult(path_uv=path, raw_uv=raw, length=length, raw_length=raw_len, certain=certain, stopped=False,
                      cells=cells_xy, generations=traces, expanded=exp1 + exp2 + exp_first,
                      time_s=now - t0, time_to_first_s=now - t0, cellmap=None,
                      time_to_first_free_s=(first[4] if first is not None else t_free) - t0 if certain else None,
                      from_generation=len(traces), first_free_length=first[2] if first is not None else None)


#: weight of the octile estimate in the first answer's search inside each route component
#: (``_refine.refine_route``; 1: the shortest path to the next crossing inside the component)
FIRST_WEIGHT = 1.5
#: a first answer up to this many cells is pulled taut and checked (each O(length) without a stop(): a
#: few milliseconds at this length); a longer one is the cell path (valid by construction)
FIRST_TAUT_CELLS = 1 << 14


def _first_path(grid: CSpaceGrid, cm: ComponentMap, rs: _RouteSpace, cs: _CellSpace, g1: _Generation1, s_cell: int,
                t_cell: int, start, goal, stop: Callable[[], bool] | None):
    """The anytime first answer (section 3: "the best path generated so far" when stopped): generation
    1's route refined component by component into unit cells (``_refine.refine_route``, HPA*'s path
    refinement), valid by construction, in time about its length; pulled taut through its cells and
    checked with the exact segment test (the cell path itself when that fails or time is short).
    It searches in its own arrays (``rs.refine``, a chunk's worth) and writes its path to ``cs.out``,
    which the local A* waiting for it does not use. A route component whose exact distances to the next
    one a fields-guided local A* made on this map (``_fields``, kept per map) is walked down them,
    without a search.

    (flat cells, path, length, expansions, time ready, the cell path's 8-connected length), or None when
    ``stop`` said stop first.
    """
    rf = rs.refine
    fl = rs.fl
    fa = (_NO_F, _NO_I32, _NO_I64, _NO_I64, _NO_I32) if fl is None else (fl[0], fl[2], fl[1], cm.indptr, cm.nbr)
    base = rf.next_stamp(g1.k)
    rf.ctr[:] = 0
    budget = 1 << 62 if stop is None else CELL_BUDGET
    while True:
        n = R.refine_route(grid.blocked, cm.label, g1.route, g1.k, rs.entered, cm.crossings, cm.xmx, cm.xmy,
                           cm.comp_chunk, cm.mx, cm.chunk, s_cell, t_cell, FIRST_WEIGHT, rf.seen, base, rf.closed, rf.g,
                           rf.parent, rf.pos, rf.hkey, rf.hcell, cs.out, rf.ctr, budget, *fa)
        if n != R.MORE:
            break
        if stop is not None and stop():
            return None
    if n == 0:  # cannot happen (every route component is connected, every crossing holds a portal)
        raise RuntimeError(f"the route's components hold no path ({start} -> {goal})")
    flat = cs.out[:n].copy()
    expanded = int(rf.ctr[0])
    cost = _cell_cost(flat, grid.nx, stop)
    if cost is None:
        return None
    if n <= FIRST_TAUT_CELLS and not (stop is not None and stop()):
        path = _taut(grid, flat, start, goal)
        if polyline_free(grid.blocked, path):  # the funnel's corners touch cell borders: checked
            return flat, path, polyline_length(path), expanded, time.perf_counter(), cost
    pts = _points(flat, grid.nx, start, goal, stop)
    if pts is None:
        return None
    path = drop_straight(pts[1])  # valid by construction
    return flat, path, polyline_length(path), expanded, time.perf_counter(), cost


def _dheap(rs: _RouteSpace, cm: ComponentMap) -> np.ndarray:
    if rs.dkey.shape[0] < 2 * cm.npor + 2:
        rs.dkey = np.empty(2 * cm.npor + 2)
        rs.dnode = np.empty(2 * cm.npor + 2, np.int32)
    return rs.dkey


def _first_result(traces: list, first, exp1: int, exp2: int, t0: float, t_first: float, tg: float,
                  tr1: GenerationTrace, p: Any, fmax: float, on_generation, stopped: bool, nx: int) -> PlanResult:
    """The first answer of ``_first_path`` as the result: out of time before the final path, or shorter."""
    flat, path, length, exp_first, t_ready, cost = first
    expanded = exp1 + exp2 + exp_first
    now = time.perf_counter()
    tr2 = GenerationTrace(index=2, cells=flat, cell_rects=np.empty((0, 4), np.int64), path_uv=path, length=length,
                          cost=cost, grayness=1.0, fitness=_fitness(cost, 1.0, p, fmax), leaves=int(tr1.passed),
                          passed=0, expanded=exp2, local_expanded=exp2, time_s=now - tg, elapsed_s=now - t0)
    traces.append(tr2)
    if on_generation is not None:
        on_generation(tr2)
    return PlanResult(path_uv=path, raw_uv=path, length=length, raw_length=length, certain=True, stopped=stopped,
                      cells=np.stack([flat % nx, flat // nx], 1).astype(np.int64), generations=traces,
                      expanded=expanded, time_s=now - t0, time_to_first_s=t_first, cellmap=None, from_generation=2,
                      time_to_first_free_s=t_ready - t0, first_free_length=length)


def _flat(grid: CSpaceGrid, start, goal, s_cell, g_cell, p: Any, stop, on_generation, t0: float,
          fmax: float) -> PlanResult:
    """A short query: the unit-resolution search alone (A*, i.e. MNHS with alpha = 1), then any-angle.

    Short as the crow flies, not always to walk (a maze): the A* asks ``stop`` (``SearchStopped``).
    With the grid's component map at hand (``keep_map``: an earlier long query built it) the A* is the
    corridor kernel over every component, with weight 1: its per-cell arrays are reused through a stamp,
    so the query costs the cells it touches, not a pass over the grid."""
    if p.keep_map:
        flat, cost, expanded = _flat_search(grid, cached_component_map(grid, p.chunk),
                                            s_cell[1] * grid.nx + s_cell[0], g_cell[1] * grid.nx + g_cell[0], start,
                                            goal, stop)
    else:
        try:
            gp = grid_astar(grid.blocked, s_cell, g_cell, stop=stop)
        except NoPathError:
            raise NoPathError(f"no path from {start} to {goal}: the start's free region does not reach the goal")
        flat = (gp.cells[:, 1] * grid.nx + gp.cells[:, 0]).astype(np.int32)
        cost, expanded = gp.length, gp.expanded
    pts = _points(flat, grid.nx, start, goal, stop)
    if pts is None:  # out of time turning a long walk's cells into points: it is not a path yet
        raise SearchStopped(f"stopped after {expanded} expansions (the path found, not yet made points)")
    cells_xy, raw, rects, raw_len = pts
    path, certain = _any_angle(grid, flat, start, goal, raw, p.shorten and not (stop is not None and stop()),
                               p.tighten_max_vertices, p.tighten_passes, stop)
    now = time.perf_counter()
    tr = GenerationTrace(index=1, cells=flat, cell_rects=rects, path_uv=raw, length=raw_len, cost=cost, grayness=1.0,
                         fitness=_fitness(cost, 1.0, p, fmax), leaves=0, expanded=expanded,
                         time_s=now - t0, elapsed_s=now - t0)
    if on_generation is not None:
        on_generation(tr)
    return PlanResult(path_uv=path, raw_uv=raw, length=raw_len if path is raw else polyline_length(path),
                      raw_length=raw_len, certain=certain, stopped=False, cells=cells_xy, generations=[tr],
                      expanded=expanded,
                      time_s=now - t0, time_to_first_s=now - t0, cellmap=None,
                      time_to_first_free_s=(now - t0) if certain else None)


def _flat_search(grid: CSpaceGrid, cm: ComponentMap | None, s_cell: int, t_cell: int, start, goal,
                 stop: Callable[[], bool] | None) -> tuple[np.ndarray, float, int]:
    """A* (weight 1, octile) over the whole grid with the corridor kernel: (flat cells, length, expanded).
    Every component is in the corridor (the component map's labels, all at stamp 0), or without a
    component map every free cell (``_free_label``)."""
    ncells = grid.nx * grid.ny
    if cm is not None:
        rs, cs = _take(cm, ncells)
        label, mark = cm.label, rs.unmarked
    else:
        label, mark = _free_label(grid), _ONE_MARK
        with _spaces_lock:
            cs = _cell_spaces.pop(ncells, None)
        rs, cs = None, cs if cs is not None else _CellSpace(ncells)
    try:
        stamp = cs.next_stamp()
        cs.ctr[:] = 0
        budget = 1 << 62 if stop is None else STOP_EVERY  # as often as the grid A* asks
        while True:
            if stop is not None and stop():
                raise SearchStopped(f"stopped after {int(cs.ctr[0])} expansions")
            code = K.corridor_astar(grid.blocked, label, mark, 0, s_cell, t_cell, 1.0, 0, 1.0, _NO_BOX, _NO_F, -1,
                                    goal[0], goal[1], _NO_I64, _NO_I32, _NO_PORTALS, _NO_F, _NO_I32, _NO_FIELDS,
                                    _NO_TRANSIT,
                                    cs.seen, stamp, cs.closed, cs.g, cs.parent, cs.pos, cs.hkey, cs.hcell, cs.ctr,
                                    budget)
            if code != K.BUDGET:
                break
        if code == K.EXHAUSTED:
            raise NoPathError(f"no path from {start} to {goal}: the start's free region does not reach the goal")
        kc = K.trace_cells(cs.parent, s_cell, t_cell, cs.out)
        return cs.out[:kc].copy(), float(cs.g[t_cell]), int(cs.ctr[0])
    finally:
        _give(cm, rs, cs, ncells)


# the corridor kernel's route-guidance arrays, unread with guided = 0
_NO_BOX = np.empty((0, 4))
_NO_F = np.empty(0)
_NO_I32 = np.empty(0, np.int32)
_NO_I64 = np.empty(0, np.int64)
_NO_PORTALS = np.empty((0, 6), np.int32)
_NO_FIELDS = (np.empty(0), _NO_I64, _NO_I32, _NO_I64, _NO_F, _NO_I32, _NO_I32, _NO_F, _NO_I32, _NO_F, _NO_F,
              _NO_I32, _NO_I32, np.zeros(5, np.int64), _NO_I32, _NO_I32, np.empty(0, np.uint8), _NO_BOX,
              _NO_F, np.empty(0, np.uint8), _NO_I64)
_NO_TRANSIT = (np.zeros(2, np.int64), _NO_I32, _NO_I32, _NO_I64, _NO_I32, _NO_I32, _NO_F, _NO_I64, _NO_I32, _NO_F)


def _taut(grid: CSpaceGrid, flat: np.ndarray, start, goal, stop: Callable[[], bool] | None = None
          ) -> np.ndarray | None:
    """The funnel's shortest path from ``start`` to ``goal`` through the chain of unit cells ``flat``.
    With ``stop``: in slices (``PATH_SLICE`` cells of portals, ``FUNNEL_SLICE`` funnel steps) with
    stop() asked between them; None when it said stop."""
    m = flat.size
    if m < 2:
        return np.array([start, goal], float)
    left = np.empty((2 * (m - 1), 2))
    right = np.empty((2 * (m - 1), 2))
    sx, sy, gx, gy = float(start[0]), float(start[1]), float(goal[0]), float(goal[1])
    if stop is None:
        npor = A.chain_portals(flat, grid.nx, grid.blocked, left, right)
        out = np.empty((npor + 2, 2))
        k = A.funnel(sx, sy, gx, gy, left, right, npor, out)
        return out[:k].copy()
    npor = 0
    for i0 in range(0, m - 1, PATH_SLICE):
        if i0 and stop():
            return None
        npor = A.chain_portals_part(flat, grid.nx, grid.blocked, left, right, i0, min(i0 + PATH_SLICE, m - 1), npor)
    if stop():
        return None
    out = np.empty((npor + 2, 2))
    st, fs = A.funnel_start(sx, sy, gx, gy, out)
    while not A.funnel_part(left, right, npor, out, st, fs, FUNNEL_SLICE):
        if stop():
            return None
    return out[:st[0]].copy()


def _points(flat: np.ndarray, nx: int, start, goal, stop: Callable[[], bool] | None):
    """``K.cell_points`` of a cell path, ``PATH_SLICE`` cells at a time with stop() asked between
    them: (cells, points, cell rectangles, length), or None when it said stop."""
    kc = flat.shape[0]
    cells_xy = np.empty((kc, 2), np.int64)
    raw = np.empty((kc, 2))
    rects = np.empty((kc, 4), np.int64)
    raw_len = 0.0
    for i0 in range(0, kc, PATH_SLICE):
        if i0 and stop is not None and stop():
            return None
        raw_len = K.cell_points(flat, nx, start[0], start[1], goal[0], goal[1], cells_xy, raw, rects, i0,
                                min(i0 + PATH_SLICE, kc), raw_len)
    return cells_xy, raw, rects, raw_len


def _cell_cost(flat: np.ndarray, nx: int, stop: Callable[[], bool] | None) -> float | None:
    """The 8-connected length of a cell path (its corner steps cost sqrt 2), ``PATH_SLICE`` cells at a
    time with stop() asked between them; None when it said stop."""
    diag = 0
    for i0 in range(0, flat.shape[0] - 1, PATH_SLICE):
        if i0 and stop is not None and stop():
            return None
        part = flat[i0:i0 + PATH_SLICE + 1]
        diag += int(np.count_nonzero((np.diff(part % nx) != 0) & (np.diff(part // nx) != 0)))
    return (flat.shape[0] - 1 - diag) + math.sqrt(2.0) * diag


def _shortcut_steps(blocked: np.ndarray, pts: np.ndarray, stop: Callable[[], bool]) -> np.ndarray | None:
    """``A.shortcut_forward`` of ``pts`` in slices of ``TEST_SLICE`` cells tested, stop() asked between
    them; None when it said stop."""
    keep = np.empty(pts.shape[0], np.int64)
    keep[0] = 0
    st = np.array([0, 1, 0], np.int64)
    while not A.shortcut_forward_part(blocked, pts, keep, st, TEST_SLICE):
        if stop():
            return None
    return pts[keep[:st[1]]]


def _stopped(traces: list, pts: np.ndarray, route: np.ndarray, expanded: int, t0: float, t_first: float, tg: float,
             tr1: GenerationTrace, p: Any, fmax: float, on_generation) -> PlanResult:
    """Out of time inside generation 2: ``pts`` (a path that stops short of the goal) as its raw path."""
    now = time.perf_counter()
    ln = polyline_length(pts)
    tr2 = GenerationTrace(index=2, cells=np.empty(0, np.int32), cell_rects=np.empty((0, 4), np.int64), path_uv=pts,
                          length=ln, cost=ln, grayness=1.0, fitness=_fitness(ln, 1.0, p, fmax),
                          leaves=int(tr1.passed), passed=0, expanded=expanded - tr1.expanded,
                          local_expanded=expanded - tr1.expanded, time_s=now - tg, elapsed_s=now - t0)
    traces.append(tr2)
    if on_generation is not None:
        on_generation(tr2)
    return PlanResult(path_uv=pts, raw_uv=pts, length=ln, raw_length=ln, certain=False, stopped=True, cells=route,
                      generations=traces, expanded=expanded, time_s=now - t0, time_to_first_s=t_first,
                      cellmap=None, from_generation=2, valid_short=True)


def _any_angle(grid: CSpaceGrid, flat: np.ndarray, start, goal, raw: np.ndarray, do_shorten: bool,
               tighten_max: int, tighten_passes: int, stop: Callable[[], bool] | None = None):
    """The first of (tightened, shortcut, taut, cell path) that passes the exact segment test.

    A cell path up to ``FUSED_CELLS`` long in one kernel call (``_anyangle.final_path``); a longer one
    step by step (``_any_angle_steps``) with ``stop`` asked before each step, each O(path length) (tens
    of milliseconds on a 4000 x 4000 maze's 2 x 10^5 cell path). Out of time, the cell path without the
    interior points of its straight runs: valid by construction (free cells joined by edges, or by
    corners whose two edge neighbours are free: the local A* allows no corner cutting), so returned as
    verified without the check (issue 15).
    """
    def late() -> bool:
        return stop is not None and stop()

    if late():
        return drop_straight(raw), True
    if flat.size > FUSED_CELLS:
        return _any_angle_steps(grid, flat, start, goal, raw, do_shorten, tighten_max, tighten_passes, stop)
    blocked = grid.blocked
    path, rank = A.final_path(blocked, flat, grid.nx, float(start[0]), float(start[1]), float(goal[0]),
                              float(goal[1]), do_shorten, tighten_max, tighten_passes, TIGHTEN_STEPS,
                              TIGHTEN_MIN_GAIN, SHORTCUT_SAMPLES)
    if rank < 3:
        return path, True
    if late():
        return drop_straight(raw), True
    return raw, polyline_free(blocked, raw)


def _any_angle_steps(grid: CSpaceGrid, flat: np.ndarray, start, goal, raw: np.ndarray, do_shorten: bool,
                     tighten_max: int, tighten_passes: int, stop: Callable[[], bool] | None = None):
    """``_any_angle`` of a long cell path: each step in slices with ``stop`` asked between them (a
    step of a 4000 x 4000 maze's path took 60-250 ms in one call); out of time, the cell path without
    its straight runs' interior points, valid by construction (see ``_any_angle``)."""
    go = stop if stop is not None else (lambda: False)
    blocked = grid.blocked
    taut = _taut(grid, flat, start, goal, go)
    if taut is None:
        return drop_straight(raw), True
    candidates = []
    if do_shorten and not go():
        short = _shortcut_steps(blocked, taut, go)
        if short is None:
            return drop_straight(raw), True
        if 0 < short.shape[0] - 2 <= tighten_max and not go():  # bounded: at most tighten_max vertices
            candidates.append(tighten(blocked, short, passes=tighten_passes))
        candidates.append(short)
    candidates.append(taut)
    candidates.append(raw)
    for c in candidates:
        if go():
            return drop_straight(raw), True
        free = polyline_free_in_slices(blocked, c, go, TEST_SLICE)
        if free is None:
            return drop_straight(raw), True
        if free:
            return c, True
    return raw, False


def warm_up_steps() -> None:
    """Load the kernels of ``_any_angle_steps`` (cell paths longer than ``FUSED_CELLS``, which the
    warm-up queries on a small map do not reach) on a short path, and those of ``_trace``'s slices:
    loaded inside a time limit they cost tens of milliseconds (issue 15)."""
    b = np.zeros((4, 8), bool)
    b[1:3, 3] = True
    flat = np.array([9, 10, 3, 4, 5, 14], np.int32)  # (1,1) (2,1) (3,0) (4,0) (5,0) (6,1): over the block
    start, goal = (1.5, 1.5), (6.5, 1.5)
    raw = np.stack([flat % 8, flat // 8], 1) + 0.5
    _any_angle_steps(CSpaceGrid(b), flat, start, goal, raw, True, 32, 2, lambda: False)
    cs = _CellSpace(4)  # and _trace's slices (paths over PATH_SLICE cells)
    cs.parent[:3] = (0, 0, 1)
    _trace(cs, 0, 2, lambda: False)
    K.trace_cells(cs.parent, 0, 2, cs.out)  # a local A* stopped on its budget traces its best cell with it
    drop_straight(raw)  # the answer of a stop in the any-angle steps
    # the first answer's refinement, which a small map's local A* does not wait for (``FIRST_AFTER``):
    # two chunks joined by a gap, the route through them twice (the loop cut too)
    b = np.zeros((12, 24), bool)
    b[:, 12] = True
    b[5:7, 12] = False
    cm = ComponentMap(CSpaceGrid(b), 12)
    left, right = int(cm.label[2 * 24 + 2]), int(cm.label[2 * 24 + 20])
    x = next(i for i in range(cm.ncross) if {int(cm.crossings[i, 0]), int(cm.crossings[i, 1])} == {left, right})
    rf = _CellSpace(12 * 12)
    R.refine_route(b, cm.label, np.array([left, right, left, right], np.int32), 4, np.array([-1, x, x, x], np.int32),
                   cm.crossings, cm.xmx, cm.xmy, cm.comp_chunk, cm.mx, cm.chunk, 2 * 24 + 2, 9 * 24 + 20, FIRST_WEIGHT,
                   rf.seen, rf.next_stamp(4), rf.closed, rf.g, rf.parent, rf.pos, rf.hkey, rf.hcell,
                   np.empty(b.size, np.int32), rf.ctr, CELL_BUDGET, _NO_F, _NO_I32, _NO_I64, _NO_I64, _NO_I32)
    # generation 1's second level (``_Regions``), which only a large component map reaches
    lv = _Regions(cm, 2)
    stamp = lv.next_stamp()
    L.allow_route(np.array([0, 1], np.int32), 2, lv.vcomp, lv.indptr, lv.nbr, REGION_RING, lv.rmark, stamp, lv.order,
                  lv.cindptr, lv.clist, lv.allow, stamp)
    L.masked_csr(cm.n, cm.xindptr, cm.xnbr, cm.xid, lv.allow, stamp, lv.oindptr, lv.onbr, lv.opid)
    # and the switch of an octile-guided local A* to the fields (``_local_astar``), on an empty open list
    fl = _NO_FIELDS
    K.rekey_open(np.zeros((4, 8), bool), np.zeros(32, np.int32), np.zeros(1, np.int32), 0, 0, 1.0, 1.0, _NO_BOX, _NO_F, 0, _NO_I64, fl,
                 cs.g, cs.pos, cs.hkey, cs.hcell, np.zeros(4, np.int64), cs.out)


def _fitness(cost: float, grey: float, p: Any, fmax: float) -> float:
    if p.fitness == "log":
        fn = 1.0 - math.exp(-cost / p.scale)
    else:
        fn = min(1.0, cost / fmax)
    return fn * grey + 1.0 - grey
