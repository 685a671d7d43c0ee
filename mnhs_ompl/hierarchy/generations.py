"""Hierarchical MNHS (paper sections 3-5): generations of MNHS on a refining probabilistic cell map.

Two engines run the scheme (``HMNHSParams.engine``):
- ``"components"`` (the default, issue 11; ``hierarchy.corridor``): generation 1 is MNHS over
  connectivity-aware cells (a vertex per free component of a chunk, adjacent only through real crossings,
  grayness per component), generation 2 decomposes the path's and the beta paths' components to unit
  cells at once and runs the local A* over that reduced graph set; then any-angle string pulling.
- ``"leaves"`` (the previous default, and the paper-literal mode): the quadtree leaf graph of
  ``CellMap``, refined generation by generation as described below. It also runs, whatever ``engine``
  says, on a grid that is not a plain ``CSpaceGrid`` (a lazily sampled grid learns its cells as it
  goes; the components engine needs the whole grid, fixed).

Generation 1 searches the initial chunk map with MNHS and the probability-based fitness (eq. 4-5).
After each generation every decomposable cell of the found path is split into 4 and its grayness
recomputed (3.3); beta open-list points are carried to the next generation through a local A* over the
reduced graph set (3.4, ``transfer``); the next MNHS continues from those seeds, so the other beta paths
are the *backup paths* when refinement shows the best path blocked. The loop stops when no cell of the
path can be decomposed, when ``stop()`` says so (anytime: the best path so far is returned), or when the
open list runs empty (no path exists: the leaf graph over-approximates the free unit grid, since any
free unit path visits only cells of grayness > 0 that are adjacent in sequence).

Deliberate deviations from the paper (the default; ``HMNHSParams.paper_literal()`` restores the text):
- *Fully free cells (grayness 1) are not decomposed* (``refine_free=False``). The paper refines every path
  cell down to unit cells; splitting a free cell changes no grayness, only the cell-centre distance
  estimate, and that is what the final funnel + line-of-sight shortening on the unit grid replaces.
  Refining them made generations thrash between near-equal routes (hundreds of generations).
  ``free_split_above=S`` splits free cells larger than S unit cells if finer distances are wanted.
- *f is normalised as f_n = 1 - exp(-f/K)* (``fitness="log"``), which makes eq. 5 rank vertices like the
  additive cost f/K + sum(-ln Grey) (see ``fitness``). The literal min(1, f/f_max) is ``fitness="literal"``.
- *A gray path cell is decomposed down to pure pieces in one generation* (``refine_depth=None``): its
  mixed descendants are split until each is fully free, fully blocked or a unit cell (a region quadtree
  of the cell). The paper splits once per generation (``refine_depth=1``); on mazes that took 200-670
  generations and 1-80 s per query on the Moving AI maze512 map, against 7-15 generations and 0.1-3 s.
- The other readings (``shorten``, ``waypoints``, ``enter_blocked``, ``corner_rule``, ``endpoints``,
  ``beta_spacing``, ``local_search``, ``literal_fmax``) are listed with ``PAPER`` and in the README.

The answer is the best *verified* path: the last generation's through the final geometry, else the newest
earlier generation's that passes the exact segment test (a stopped run, or a paper-literal path through a
blocked cell or a cut corner), else the last raw path with ``certain=False``. ``certainty`` is the
abstract's stop rule: end after the first generation whose path has Grey(P) >= certainty.

Deviations of the components engine (each a setting; ``engine="leaves"`` turns them all off):
- *Cells are (chunk, free component) pairs* joined through real crossings, not gray squares joined by
  touching (``engine``); their grayness is the component's share of its chunk (eq. 3 per component).
- *Two generations*: all components of the reduced graph set are decomposed to unit cells at once (the
  leaf engine's ``refine_depth=None`` taken to the end), since no refinement can refute their path.
- *The reduced graph set is widened* by the neighbours of its components (``corridor_ring``), so the
  unit search can leave a coarse route that centroid distances chose badly (clutter).
- *Generation 1 ranks by distance* (``route_fitness="distance"``): a component path always has a unit path
  inside its components, so eq. 5's grayness product is no collision risk there, only a pull towards
  big components that made the coarse route a detour (``route_fitness=None`` restores eq. 4-5).
- *Only neuron 1 ends generation 1* (``goal_neuron="best"``): the paper's step 6 stops when any neuron
  holds the goal, so a worse band's detour could become the route (tune rooms1024: 2.05 x the optimum).
- *Weighted heuristics*: generation 1's MNHS uses ``route_weight`` x h, the unit-resolution local A*
  ``corridor_weight`` x octile (``corridor_heuristic="route"``/``"portals"``/``"fields"``: guided by the
  generation-1 route) and does not re-open closed cells; any-angle shortening follows.
- *Exact distances inside components guide the local A* on a winding route* (``corridor_heuristic``
  "auto" -> "fields", ``field_guide``): HPA*'s intra-cluster distances (Botea, Mueller, Schaeffer 2004)
  as the estimate of the paper's local A*, kept per map (``hierarchy.corridor.FIELD_BYTES``).
- *The straight segment is tried first* (``direct_check``), queries over short distances skip the
  coarse generation (``flat_below``), short final paths are tightened (``tighten_max_vertices``).
- *An earlier first answer* (``first_answer``): a local A* not done after ``corridor.FIRST_AFTER``
  expansions (guided by fields, a winding route: before it starts) waits while generation 1's route is
  refined component by component into a unit path
  (HPA*'s path refinement), a first collision-free path in time about its length: the paper's "best
  path generated so far" for a stop before the final one (False, or a local A* done sooner: the local
  A*'s path is the first).
- *The labelled component map is kept per grid* (``keep_map``, bounded by
  ``cells.components.CACHE_BYTES``): it depends on the map only. ``prepare(grid, params)`` builds it
  (and the per-grid search arrays) before the queries, as HPA* preprocesses its map.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cspace import CSpaceGrid, check_endpoints
from mnhs_ompl.errors import NoPathError, SearchStopped
from mnhs_ompl.hierarchy.fitness import path_fitness
from mnhs_ompl.hierarchy.trace import GenerationTrace, PlanResult
from mnhs_ompl.hierarchy.transfer import reduced_graph_set, select_beta, traced_cells
from mnhs_ompl.pathgeom import geometric_path, polyline_free, polyline_length, raw_path
from mnhs_ompl.search.mnhs import MAX_ALPHA, SearchResult, SearchState, Transfer, fitness_bound


@dataclass(frozen=True)
class HMNHSParams:
    """Settings of hierarchical MNHS; defaults as in the paper's experiments (alpha 5, beta 10, chunk 50)."""

    alpha: int = 5
    beta: int = 10
    chunk: int = 50
    fitness: str = "log"  # "log" | "literal" | "distance"
    fitness_scale: float | None = None  # K in grid units; None: 4 x the engine's chunk
    refine_free: bool = False
    free_split_above: int | None = None
    max_generations: int = 100_000
    shorten: bool = True
    record_leaves: bool = False
    budget: int = 256  # MNHS rounds between two calls of stop()
    #: levels of decomposition applied to a gray path cell per generation (paper: 1). None: split its
    #: mixed descendants until every piece is fully free, fully blocked or a unit cell.
    refine_depth: int | None = None
    #: stop rule of the abstract ("break after a certain degree of certainty"): end the run after the first
    #: generation whose path has Grey(P) >= certainty (None: run until no path cell can be decomposed)
    certainty: float | None = None
    # -- how literally the paper is read (README, "Where we deviate"); paper_literal() sets the paper's --
    #: per-generation path points: "portals" (start, portal midpoints, goal) or "centres" (cell centres)
    waypoints: str = "portals"
    #: fully blocked cells are vertices of the graph with C = 1 (paper 3.1, 5) instead of never entered
    enter_blocked: bool = False
    #: corner moves need both side cells free (Moving AI rule); False: "irrespective of ... obstacles"
    corner_rule: bool = True
    #: the start and goal vertices are the exact points ("exact") or their cells' centres ("centres")
    endpoints: str = "exact"
    #: beta points spaced evenly by rank in the open list ("rank") or by cost ("cost")
    beta_spacing: str = "rank"
    #: the transfer's local A* parks vertices outside the reduced set ("reduced") or expands them too
    #: ("entire": "we also expand the nodes in the entire graph") until the set is done
    local_search: str = "reduced"
    #: f_max of the literal normalisation f_n = min(1, f / f_max): "free_cells" (sqrt 2 x free cells, an
    #: upper bound on any simple path) or "octile" (2 x the octile start-goal distance, much tighter)
    literal_fmax: str = "free_cells"
    #: "components" (connectivity-aware cells, corridor A*; issue 11) or "leaves" (the quadtree leaf
    #: graph refined generation by generation; the paper-literal mode uses it)
    engine: str = "components"
    #: ``chunk`` is the initial cell size of both engines (components engine: the chunk split into
    #: components).
    #: components engine: widen the reduced graph set by the neighbours of its components this many
    #: steps out in the component graph (0: the path's and the beta paths' components only)
    #: (2: tune rooms1024 worst length 1.074 -> 1.035 x the optimum, caves1024 1.048 -> 1.027, the same
    #: unit expansions within +-10 % elsewhere except bundled single, +29 %)
    corridor_ring: int = 2
    #: components engine: weight of the octile heuristic in the unit-resolution local A* (1: optimal
    #: inside the corridor; w: at most w times that, before the any-angle shortening)
    corridor_weight: float = 1.3
    #: components engine: estimate of the cost-to-goal in the unit-resolution local A*: "octile"
    #: (corridor_weight x the octile distance to the goal), "route" (the larger of that and route_guide
    #: x the cost along the generation-1 route from the exit of the cell's component: it steers the
    #: search where the route winds), "portals" (the same over every portal of the reduced set),
    #: "fields" (as "route", but inside a component of a mostly blocked chunk the exact distance to its
    #: exit, and the cost on from there through those distances: ``field_guide`` x that), "transit"
    #: (``route_guide`` x the cost to the goal through HPA*'s transition points, at most 8 border cells
    #: apart, with exact distances inside each component, kept per map: ``hierarchy.transit``) or "auto"
    #: (fields where the route winds, see ``winding_above``; octile elsewhere)
    corridor_heuristic: str = "auto"
    #: components engine, ``corridor_heuristic="auto"``: "route" when the generation-1 route is longer
    #: than this times the straight start-goal distance, else "octile". Routes through centroids run
    #: 1.0-1.5 x the straight distance in clutter and 2.3-6.7 x in mazes (bundled scatter 1.40, maze 2.34;
    #: Moving AI random512 median 1.25, maze512 10th percentile 2.76; measured with the route through
    #: component centroids, which the route through crossings replaced: its costs are a little lower)
    winding_above: float = 1.8
    #: components engine, ``corridor_heuristic="auto"``: an octile-guided local A* (a route that does not
    #: wind) still searching after this many times the route's cost in expansions (at least 4096) is
    #: filling the pocket in front of an obstacle the route goes round; from there on it is guided as
    #: "fields" (its open cells keyed again, its closed cells kept). Searches that are not stuck stay
    #: under it (fresh rooms, city, clutter: 1-11 x); bundled single 187k -> 25k expansions. None: never
    fields_after: float | None = 8.0
    #: components engine: factor on the route estimate of ``corridor_heuristic="route"``
    route_guide: float = 1.0
    #: components engine: factor on the estimate of ``corridor_heuristic="fields"`` (exact distances
    #: inside each component to its exit on the route plus the cost on from there: a lower bound that
    #: leaves about half a cell per crossing of slack, enough on a maze for the local A* to fill every
    #: dead end shorter than the slack; 1.05 takes it up: maze512-2-5, 12 queries from an empty arena,
    #: 12.5 x the path's cells with "route", 1.8 x with fields, the same lengths)
    field_guide: float = 1.05
    #: components engine: which MNHS neuron may end generation 1 by holding the goal: "any" (the paper's
    #: step 6) or "best" (only neuron 1, the best key: a goal reached in a worse band waits while the
    #: other neurons go on expanding their bands, so the coarse route is not a detour the corridor cannot
    #: undo; with ``route_fitness="distance"`` it costs few expansions: tune caves1024 worst length
    #: 1.19 -> 1.05 x the optimum)
    goal_neuron: str = "best"
    #: components engine: the key of generation 1's MNHS over components: "distance" (g + route_weight
    #: x h along portal midpoints and centroids) or None (``fitness``: eq. 4-5 with each component's
    #: grayness). Every component path has a unit path inside its components, so the grayness product
    #: is no collision risk there, only a pull towards big components: it made the coarse route a
    #: detour the corridor could not undo (tune rooms1024 worst 2.05 x the optimum, clutter1024 1.06)
    #: and cost 1.5-9 x the unit expansions on the tune rooms, clutter, city maps and bundled single
    route_fitness: str | None = "distance"
    #: components engine: weight of the heuristic in the generation-1 MNHS over components (1: the paper)
    route_weight: float = 1.5
    #: components engine: on a large component map (``corridor.REGION_MIN_CROSSINGS`` crossings or more)
    #: generation 1 first routes over regions, the components of blocks of this many chunks a side joined
    #: inside their block (HPA*'s next abstraction level), then over the components of the regions on
    #: that route and their neighbours only. None (the default: its length was not yet measured on large
    #: rooms, clutter and caves maps): one level, over the components
    route_regions: int | None = None
    #: components engine: keep the labelled component map of a grid for later queries (bounded cache,
    #: ``cells.components.CACHE_BYTES``): it is knowledge about the map, not about the query
    keep_map: bool = True
    #: components engine: first test the straight segment start-goal with the exact segment test; when
    #: it is free it is the shortest path and the answer (no generation runs)
    direct_check: bool = True
    #: components engine: after line-of-sight shortening, cut the remaining corners as deep as the grid
    #: allows (``pathgeom.tighten``, as the leaf engine's final geometry does) when the path has at most
    #: this many interior vertices (0: never). Its cost grows with the vertices (about 15 exact segment
    #: tests per vertex and pass): on maze512 it would triple the query time for 2 % of length.
    tighten_max_vertices: int = 32
    #: components engine: passes of that corner cutting (each pass cuts every corner once, by a binary
    #: search of 14 exact segment tests; repeated passes pull the path taut). One pass halves the median
    #: time of short queries (tune clutter512 35 %: 2.6 -> 1.3 x A*) for 0.1-0.4 % of length, but leaves
    #: kinks a robot's tracking controller can turn into contact (tests/test_sim_margin.py), so 12
    tighten_passes: int = 12
    #: components engine: a query whose ends are closer than this (octile distance, grid units) is
    #: answered by the unit-resolution search alone (A*, MNHS with alpha = 1): over such distances the
    #: coarse generation costs more than it saves
    flat_below: float = 50.0
    #: components engine: the anytime first answer. A local A* still running after
    #: ``corridor.FIRST_AFTER`` expansions (a fields-guided one: before it starts, its fields cost
    #: milliseconds) waits while the generation-1 route is refined component by
    #: component into unit cells (an A* inside each component to the next crossing) and pulled taut; a
    #: stop after it returns that path (complete, exact), the local A*'s path replaces it when shorter.
    #: False (or a local A* done sooner): the first path is the local A*'s
    first_answer: bool = True
    #: components engine: a bounded second look at the final path of an octile-guided local A*
    #: (``corridor._second_look``): an unweighted A* whose lower bound either proves the path within
    #: this factor of the 8-connected optimum or, failing that, finds the optimum, whose any-angle path
    #: replaces it when shorter. Free where the path is within the factor of the octile distance; tried
    #: only for paths up to ``corridor.SECOND_SPAN`` x further (nearly straight queries, where the octile
    #: bound is tight), within an expansion cap. None: never
    length_bound: float | None = 1.05

    def __post_init__(self) -> None:
        for name, low in _MINIMA.items():
            v = getattr(self, name)
            if v is not None and v < low:
                raise ValueError(f"{name} must be >= {low}{' or None' if name in _OPTIONAL else ''}, got {v}")
            if v is not None and name in _MAXIMA and v > _MAXIMA[name]:
                raise ValueError(f"{name} must be <= {_MAXIMA[name]}, got {v}")
        for name, allowed in _CHOICES.items():
            if getattr(self, name) not in allowed:
                shown = ", ".join(str(a) for a in allowed)
                raise ValueError(f"{name} must be one of {shown}, got {getattr(self, name)!r}")
        if self.fitness_scale is not None and not self.fitness_scale > 0:
            raise ValueError(f"fitness_scale must be positive, got {self.fitness_scale}")
        if not self.field_guide >= 1.0:
            raise ValueError(f"field_guide must be >= 1, got {self.field_guide}")
        if not (self.corridor_weight >= 1.0 and self.route_weight >= 1.0):
            raise ValueError(f"corridor_weight and route_weight must be >= 1, got {self.corridor_weight}, "
                             f"{self.route_weight}")
        if self.fields_after is not None and not self.fields_after > 0:
            raise ValueError(f"fields_after must be positive or None, got {self.fields_after}")
        if self.length_bound is not None and not self.length_bound >= 1.0:
            raise ValueError(f"length_bound must be >= 1 or None, got {self.length_bound}")
        if self.certainty is not None and not 0.0 < self.certainty <= 1.0:
            raise ValueError(f"certainty must be in (0, 1], got {self.certainty}")

    @classmethod
    def paper_literal(cls, **kw) -> HMNHSParams:
        """The algorithm as the paper words it (every setting of ``PAPER``): f_n = f / f_max, every path
        cell split once per generation down to unit cells, blocked cells as vertices, corner moves
        regardless of obstacles, vertices and paths at cell centres, beta spaced by cost, the local A*
        over the entire graph, no path geometry. Its paths may cross blocked cells or cut corners: the
        result is ``certain`` only when the returned path passes the exact segment test."""
        for k, v in PAPER.items():
            kw.setdefault(k, v)
        return cls(**kw)

    @property
    def scale(self) -> float:
        if self.fitness_scale is not None:
            return float(self.fitness_scale)
        return 4.0 * self.chunk

    @classmethod
    def leaves(cls, **kw) -> HMNHSParams:
        """The leaf-graph engine with its own defaults (the default before issue 11)."""
        kw.setdefault("engine", "leaves")
        return cls(**kw)

    def tag(self) -> str:
        t = f"a{self.alpha},b{self.beta},c{self.chunk}"
        if all(getattr(self, k) == v for k, v in PAPER.items()):
            return t + ",paper"
        if self.engine != "components":
            t += f",{self.engine}"
        else:
            d = HMNHSParams()
            for name, short in (("corridor_ring", "ring"), ("corridor_weight", "cw"), ("corridor_heuristic", "ch"),
                                ("route_weight", "rw"), ("keep_map", "keep"),
                                ("direct_check", "direct"), ("route_guide", "guide"), ("field_guide", "fguide"),
                                ("tighten_max_vertices", "tighten"), ("tighten_passes", "tpass"), ("flat_below", "flat"),
                                ("winding_above", "winding"), ("goal_neuron", "goal"), ("first_answer", "first"),
                                ("route_fitness", "rf"), ("length_bound", "bound"),
                                ("fields_after", "fafter"), ("route_regions", "regions")):
                if getattr(self, name) != getattr(d, name):
                    t += f",{short}={getattr(self, name)}"
        if self.fitness != "log":
            t += f",{self.fitness}"
        if self.refine_free:
            t += ",refine"
        if self.refine_depth is not None:
            t += f",depth{self.refine_depth}"
        for k, v in PAPER.items():
            if k not in ("engine", "fitness", "refine_free", "refine_depth") and getattr(self, k) == v:
                t += f",{k}={v}"
        if self.certainty is not None:
            t += f",certainty{self.certainty:g}"
        return t


#: the smallest value of each whole-number setting (``_OPTIONAL`` ones may also be None)
_MINIMA = {"alpha": 1, "beta": 0, "chunk": 1, "refine_depth": 1, "max_generations": 1, "tighten_passes": 1,
           "tighten_max_vertices": 0, "corridor_ring": 0, "route_regions": 2}
_OPTIONAL = {"refine_depth", "route_regions"}
#: the largest value of a whole-number setting where a larger one only costs memory or time: alpha as
#: the search's MAX_ALPHA; beta points each carry a local A* (10^5 took seconds on bundled small); a chunk
#: over the grid's side is the whole grid (``components.fit_chunk``), and 2^16 covers any map we load
_MAXIMA = {"alpha": MAX_ALPHA, "beta": 100_000, "chunk": 1 << 16}
#: the values each choice setting accepts
_CHOICES = {"waypoints": ("portals", "centres"), "endpoints": ("exact", "centres"),
            "beta_spacing": ("rank", "cost"), "local_search": ("reduced", "entire"),
            "literal_fmax": ("free_cells", "octile"), "fitness": ("log", "literal", "distance"),
            "engine": ("components", "leaves"), "goal_neuron": ("any", "best"),
            "route_fitness": (None, "log", "literal", "distance"),
            "corridor_heuristic": ("auto", "octile", "route", "portals", "fields", "transit")}

#: the paper's reading of every setting where our default deviates (README, "Where we deviate")
PAPER = {"engine": "leaves", "fitness": "literal", "refine_free": True, "refine_depth": 1, "shorten": False, "waypoints": "centres",
         "enter_blocked": True, "corner_rule": False, "endpoints": "centres", "beta_spacing": "cost",
         "local_search": "entire"}


def _decomposable(cmap: CellMap, cells: np.ndarray, p: HMNHSParams) -> np.ndarray:
    w = cmap.w[cells]
    h = cmap.h[cells]
    big = (w > 1) | (h > 1)
    gray = cmap.gray[cells]
    want = gray < 1.0
    if p.refine_free:
        want |= True
    elif p.free_split_above is not None:
        want |= np.maximum(w, h) > p.free_split_above
    return cells[big & want]


@dataclass
class _Run:
    """What one call of ``hmnhs`` carries from generation to generation."""

    start: tuple[float, float]
    goal: tuple[float, float]
    p: HMNHSParams
    cmap: CellMap
    fmax: float
    t0: float
    traces: list[GenerationTrace] = field(default_factory=list)
    reduced: np.ndarray | None = None  # reduced graph set for the next generation's transfer (3.4)
    best_cells: np.ndarray | None = None
    best_raw: np.ndarray | None = None
    t_first: float = 0.0
    expanded: int = 0


def _search(run: _Run, stop: Callable[[], bool] | None) -> tuple[SearchState, SearchResult, Transfer | None]:
    """One generation's MNHS (section 2), seeded from the previous generation's transfer when there is one."""
    p = run.p
    st = SearchState(run.cmap, run.start, run.goal, alpha=p.alpha, mode=p.fitness, fitness_scale=p.scale,
                     fmax=run.fmax, endpoints=p.endpoints, enter_blocked=p.enter_blocked,
                     corner_rule=p.corner_rule)
    if run.reduced is None:
        st.seed_start()
        seeds = None
    else:
        seeds = st.seed_from(run.reduced, entire=p.local_search == "entire", stop=stop)
    code = st.run_until(stop, budget=p.budget)
    run.expanded += st.expanded + (seeds.expanded if seeds is not None else 0)
    return st, code, seeds


def _trace(run: _Run, st: SearchState, seeds: Transfer | None) -> GenerationTrace:
    """The found path of this generation and its fitness (eq. 4-5), as the trace records it."""
    cmap, p = run.cmap, run.p
    cells = st.path_to(st.goal_leaf)
    raw = _generation_path(run, cells)
    pf = path_fitness(float(st.g[st.goal_leaf]), cmap.gray[cells], mode=p.fitness, scale=p.scale, fmax=run.fmax)
    tr = GenerationTrace(
        index=len(run.traces) + 1, cells=cells.copy(),
        cell_rects=np.stack([cmap.x0[cells], cmap.y0[cells], cmap.w[cells], cmap.h[cells]], 1),
        path_uv=raw, length=polyline_length(raw), cost=pf.cost, grayness=pf.grayness, fitness=pf.fitness,
        leaves=cmap.n_leaves, passed=seeds.passed if seeds is not None else 0,
        passed_points=seeds.points if seeds is not None else None, expanded=st.expanded,
        local_expanded=seeds.expanded if seeds is not None else 0)
    if p.record_leaves:
        ids = cmap.leaf_ids()
        tr.leaf_rects = np.stack([cmap.x0[ids], cmap.y0[ids], cmap.w[ids], cmap.h[ids], cmap.gray[ids]], 1)
    run.best_cells, run.best_raw = cells, raw
    if not run.traces:
        run.t_first = time.perf_counter() - run.t0
    return tr


def _refine(cmap: CellMap, todo: np.ndarray, p: HMNHSParams) -> None:
    """Split the decomposable path cells into 4 (3.3), then their mixed pieces down to ``refine_depth``."""
    new = cmap.decompose(todo)
    depth = 1
    while new.size and (p.refine_depth is None or depth < p.refine_depth):
        g_new = cmap.gray[new]
        mixed = new[(g_new > 0.0) & (g_new < 1.0) & ((cmap.w[new] > 1) | (cmap.h[new] > 1))]
        new = cmap.decompose(mixed) if mixed.size else mixed
        depth += 1


def _refine_and_transfer(run: _Run, st: SearchState, tr: GenerationTrace, todo: np.ndarray) -> None:
    """Pick beta open points, refine the path cells, and keep the reduced graph set for the next
    generation (3.4): the traced cells are read on the old map, before the decomposition replaces them."""
    picks = select_beta(st, run.p.beta, run.p.beta_spacing)
    tr.beta_points = np.stack([st.px[picks], st.py[picks]], 1) if picks.size else np.empty((0, 2))
    old = traced_cells(st, picks, tr.cells)
    _refine(run.cmap, todo, run.p)
    run.reduced = reduced_graph_set(run.cmap, old)


def _generation_path(run: _Run, cells: np.ndarray) -> np.ndarray:
    """A generation's path: start, portal midpoints (or cell centres, ``waypoints="centres"``), goal."""
    if run.p.waypoints == "portals":
        return raw_path(run.cmap, cells, run.start, run.goal)
    c = run.cmap
    centres = np.stack([c.x0[cells] + 0.5 * c.w[cells], c.y0[cells] + 0.5 * c.h[cells]], 1)
    pts = np.vstack([[run.start], centres, [run.goal]])
    keep = np.r_[True, np.hypot(*np.diff(pts, axis=0).T) > 1e-12]
    return pts[keep]


def _geometry(run: _Run, cells: np.ndarray, stop: Callable[[], bool] | None = None
              ) -> tuple[np.ndarray, np.ndarray, bool]:
    """(raw, final, verified) for a leaf path: the final geometry (funnel, line-of-sight shortening,
    corner tightening) when ``shorten``, else the generation's own path; checked with the exact test.
    ``stop`` (the time limit) leaves only the funnel path and the raw path to try."""
    raw = _generation_path(run, cells)
    if run.p.shorten:
        _, path, ok = geometric_path(run.cmap, cells, run.start, run.goal, shorten_los=True, stop=stop)
        if ok:
            return raw, path, True
    return raw, raw, polyline_free(run.cmap.grid.blocked, raw)


#: earlier generations tried for a verified path when the last one's fails the exact test
_FALLBACKS = 3


def _result(run: _Run, stopped: bool, reached: bool = False, stop: Callable[[], bool] | None = None
            ) -> PlanResult:
    """The best verified path: the last generation's through the final geometry; if that one fails the
    exact segment test (stopped early, or a paper-literal path through blocked cells or cut corners), the
    newest earlier generation whose path passes it (anytime, section 3: "the best path generated so
    far"), else the last generation's path, not verified."""
    if run.best_cells is None:
        raise SearchStopped(f"stopped before the first path ({run.expanded} expansions)")
    assert run.best_raw is not None
    raw, path, certain = _geometry(run, run.best_cells, stop)
    cells, gen = run.best_cells, len(run.traces)
    if not certain:
        tried = {tuple(cells)}
        for tr in reversed(run.traces):
            if len(tried) > _FALLBACKS:
                break
            key = tuple(tr.cells)
            if key in tried or tr.grayness < 1.0:  # a path through gray cells has no free geometry to find
                continue
            tried.add(key)
            r2, p2, ok = _geometry(run, tr.cells, stop)
            if ok:
                raw, path, certain, cells, gen = r2, p2, True, tr.cells, tr.index
                break
    return PlanResult(path_uv=path, raw_uv=raw, length=polyline_length(path), raw_length=polyline_length(raw),
                      certain=certain, stopped=stopped, cells=cells, generations=run.traces,
                      expanded=run.expanded, time_s=time.perf_counter() - run.t0, time_to_first_s=run.t_first,
                      cellmap=run.cmap, from_generation=gen, reached_certainty=reached,
                      time_to_first_free_s=(time.perf_counter() - run.t0) if certain else None)


def hmnhs(grid: CSpaceGrid, start_uv, goal_uv, params: HMNHSParams | None = None, *,
          stop: Callable[[], bool] | None = None,
          on_generation: Callable[[GenerationTrace], None] | None = None) -> PlanResult:
    """Plan from ``start_uv`` to ``goal_uv`` (grid units) with hierarchical MNHS.

    Raises InvalidEndpointError (start/goal outside or blocked), NoPathError (proved: none exists at the
    unit resolution) and SearchStopped (``stop`` fired before the first path).
    """
    p = params or HMNHSParams()
    t0 = time.perf_counter()
    start = (float(start_uv[0]), float(start_uv[1]))
    goal = (float(goal_uv[0]), float(goal_uv[1]))
    check_endpoints(grid, start, goal)
    # the components engine labels the whole grid once and keeps the labels: it needs a grid that is
    # fully known and does not change. A subclass of CSpaceGrid that learns its cells as it goes (the
    # OMPL planner's LazyValidityGrid, issue 12) runs the leaf engine, which reads only what it refines.
    if p.engine == "components" and type(grid) is CSpaceGrid:
        from mnhs_ompl.hierarchy.corridor import plan_components

        return plan_components(grid, start, goal, p, stop, on_generation, t0, fitness_bound(grid))
    run = _Run(start, goal, p, CellMap(grid, p.chunk), _fmax(grid, start, goal, p), t0)
    while True:
        tg = time.perf_counter()
        st, code, seeds = _search(run, stop)
        if code == SearchResult.STOPPED:
            return _result(run, stopped=True, stop=stop)
        if code == SearchResult.EXHAUSTED:
            raise NoPathError(f"no path from {start} to {goal}: the open list ran empty in generation "
                              f"{len(run.traces) + 1} ({run.expanded} expansions)")
        tr = _trace(run, st, seeds)
        todo = _decomposable(run.cmap, tr.cells, p)
        reached = p.certainty is not None and tr.grayness >= p.certainty
        final = todo.size == 0 or reached
        if not final and len(run.traces) + 1 < p.max_generations:
            _refine_and_transfer(run, st, tr, todo)
        now = time.perf_counter()
        tr.time_s = now - tg
        tr.elapsed_s = now - t0
        run.traces.append(tr)
        if on_generation is not None:
            on_generation(tr)
        if final:
            return _result(run, stopped=False, reached=reached, stop=stop)  # the geometry honours the limit
        if len(run.traces) >= p.max_generations or (stop is not None and stop()):
            return _result(run, stopped=True, stop=stop)


@dataclass(frozen=True)
class Preparation:
    """What ``prepare`` built for a grid, kept for the grid's later queries."""

    #: seconds the preparation took (this call; a resumed one counts only its own part)
    time_s: float
    #: False: nothing is kept for this engine and grid (the leaf engine refines its map per query; a
    #: grid that learns its cells, or ``keep_map=False``, is labelled per query)
    kept: bool
    #: the component map's vertices (free components of chunks) and crossings (route vertices)
    components: int = 0
    crossings: int = 0
    #: bytes of the component map (the per-cell arrays of the local A* come on top: ~21 bytes a cell
    #: touched, twice with the first answer)
    nbytes: int = 0
    #: the stop condition fired first (``planning.prepare``; ``prepare`` raises SearchStopped): the part
    #: built is kept and the next preparation or query goes on from it
    stopped: bool = False


def prepare(grid: CSpaceGrid, params: HMNHSParams | None = None, *,
            stop: Callable[[], bool] | None = None) -> Preparation:
    """Build what every query of ``hmnhs(grid, ..., params)`` shares, once, before the queries.

    With the default components engine: the labelled component map (free components of the chunks,
    portals, crossings), the generation-1 search arrays over its crossings and the local A*'s per-cell
    arrays with their memory touched. It is knowledge about the map, not about a query (HPA*'s
    preprocessing): a query after it does no O(map) work, so the first long query costs what the
    others cost. Without it the first query that needs the map builds it inside its own time.

    Kept in bounded caches (``cells.components.CACHE_BYTES`` of component maps, oldest dropped first;
    the per-cell arrays of the last two grid sizes) and forgotten with the grid; ``grid.blocked`` must
    not change afterwards. ``stop`` is asked between slices of a few milliseconds (``SearchStopped``):
    the part built is kept and the next ``prepare`` or query goes on from it. Call ``warm_up`` first
    when compilation should not count (``planning.prepare`` does both).
    """
    p = params or HMNHSParams()
    t0 = time.perf_counter()
    if p.engine != "components" or type(grid) is not CSpaceGrid or not p.keep_map:
        return Preparation(time.perf_counter() - t0, False)
    from mnhs_ompl.hierarchy.corridor import prepare_components

    cm = prepare_components(grid, p, stop)
    return Preparation(time.perf_counter() - t0, True, cm.n, cm.ncross, cm.nbytes)


def _fmax(grid: CSpaceGrid, start, goal, p: HMNHSParams) -> float:
    """f_max of the literal normalisation (``literal_fmax``); the paper only says f is "normalized to lie
    between 0 and 1", so both bounds are our choice."""
    if p.literal_fmax == "octile":
        dx, dy = abs(goal[0] - start[0]), abs(goal[1] - start[1])
        return max(2.0 * (max(dx, dy) + (np.sqrt(2.0) - 1.0) * min(dx, dy)), 1.0)
    return fitness_bound(grid)


_warmed: set[str] = set()


def _warm_grid() -> CSpaceGrid:
    """64 x 64 cells, three walls with their gaps at alternate ends: a winding query that runs both
    generations of the components engine (longer than ``flat_below``, no straight segment)."""
    b = np.zeros((64, 64), bool)
    for i, x in enumerate((16, 32, 48)):
        if i % 2 == 0:
            b[:56, x] = True
        else:
            b[8:, x] = True
    return CSpaceGrid(b)


def warm_up(params: HMNHSParams | None = None) -> None:
    """Load (or, on a cold cache, compile) the numba kernels HMNHS runs with ``params``, once per process.

    ``params`` None: the three engines' defaults (components, leaves, the paper-literal setting). Front
    ends call it before they start a time limit: compiling is not planning (a cold cache costs several
    seconds once after installation; a warm one a few hundred milliseconds per process). Every phase
    is run on a small map with a stop callback, as a timed query runs it: a kernel loaded inside the time
    limit costs tens of milliseconds even from a warm cache (issue 15), a compiled one seconds.
    """
    todo = [params] if params is not None else [HMNHSParams(alpha=2, beta=3), HMNHSParams.leaves(alpha=2, beta=3),
                                                 HMNHSParams.paper_literal(alpha=2, beta=3)]
    for p in todo:
        q = replace(p, chunk=6)
        key = repr(q)
        if key in _warmed:
            continue
        grid = _warm_grid()
        for s, g in (((1.5, 1.5), (62.5, 62.5)), ((14.5, 60.5), (17.5, 60.5)), ((1.5, 60.5), (9.5, 62.5))):
            # winding (both generations), short across a wall (the flat A*), straight (the direct segment)
            try:
                hmnhs(grid, s, g, q, stop=lambda: False)
            except NoPathError:  # the paper-literal setting may miss; only the kernels matter here
                pass
        if q.engine == "components":
            from mnhs_ompl.hierarchy.corridor import warm_up_steps

            warm_up_steps()  # a long cell path's any-angle steps, which the small map does not reach
        _warmed.add(key)


__all__ = ["HMNHSParams", "PlanResult", "Preparation", "hmnhs", "prepare", "warm_up"]
