"""Benchmark campaign files (issue 8): worlds x planner configurations x runs, described so they re-run.

A campaign is a YAML mapping::

    name: chunk_sweep                 # optional; default: the file's stem
    description: ...                  # optional
    worlds: [free, single, maze.yaml, {world: arena.map.scen, query: 3}]
    runs: 10                          # runs per (world, planner configuration)
    time_limit: 5.0                   # seconds per run
    memory_mb: 4096                   # optional, OMPL's memory limit per run
    simplify: false                   # optional, OMPL simplifies each solution (simplified_* columns)
    seed: 1                           # optional; task i seeds OMPL with seed + i
    retries: 1                        # optional; a failed task is run again this many times
    task_timeout: 600                 # optional; seconds before a task's process is killed
    planners:
      - rrtconnect                    # a bare planner name: its defaults
      - planner: hmnhs                # or a mapping
        settings: {chunk: 500}        # constructor arguments / OMPL setters (``make_planner``)
        name: HMNHS-c500              # optional; the planner's name in the log and database
        runs: 5                       # optional overrides of runs / time_limit for this planner
        time_limit: 10
      - factory: mypkg.planners:make  # instead of planner: your own ob.Planner, see ``experiment.load_factory``

World entries are bundled names or paths relative to the campaign file. Every field is checked before
anything runs: a ``CampaignError`` names the file, the field (``planners[2].settings``) and the value.
Planner names are ``mnhs_ompl.registry``'s. Planner settings are checked by building each planner once over
a stand-in SE2 space, which also gives the name it will have in the database; two configurations with one name would merge there, so that is
an error too (give them ``name``).

Bundled campaigns (``mnhs bench --campaign NAME``) are the files in ``mnhs_ompl/bench/campaigns/``.
The unit of work is a ``Task``: one (world, planner configuration), i.e. one OMPL Benchmark experiment.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from mnhs_ompl.yamlio import FieldReader, read_yaml
from mnhs_ompl.errors import CampaignError, MnhsError, WorldError
from mnhs_ompl.filenames import safe_stem
from mnhs_ompl.registry import MAX_SECONDS, SEED_MAX, SEED_MIN

TOP_FIELDS = {"name", "description", "worlds", "planners", "runs", "time_limit", "memory_mb", "simplify",
              "seed", "retries", "task_timeout"}
PLANNER_FIELDS = {"planner", "factory", "name", "settings", "runs", "time_limit"}
WORLD_FIELDS = {"world", "query"}
#: upper bounds of the numbers of a campaign (a typo such as 1e9 runs is an error, not a week of work)
MAX_RUNS, MAX_RETRIES, MAX_MEMORY_MB = 100_000, 100, 1e7


@dataclass(frozen=True)
class WorldEntry:
    spec: str  # bundled name or absolute path
    query: int = 0
    name: str = ""  # the world's own name: the experiment name in the database

    def to_data(self) -> Any:
        return self.spec if self.query == 0 else {"world": self.spec, "query": self.query}


@dataclass(frozen=True)
class PlannerEntry:
    planner: str  # normalised planner name (``check_planner_name``), or the factory's "module:callable"
    settings: dict[str, Any] = field(default_factory=dict)
    name: str | None = None  # explicit name in the log
    runs: int | None = None
    time_limit: float | None = None
    log_name: str = ""  # the name the planner has in OMPL's log (explicit or its own)
    factory: bool = False  # ``planner`` is a "module:callable" planner factory

    @property
    def label(self) -> str:
        """Short name of the configuration in task names and messages."""
        if self.name:
            return self.name
        if not self.settings:
            return self.planner
        return f"{self.planner}(" + ",".join(f"{k}={v}" for k, v in self.settings.items()) + ")"

    def to_data(self) -> Any:
        d: dict[str, Any] = {"factory" if self.factory else "planner": self.planner}
        for key in ("name", "runs", "time_limit"):
            if getattr(self, key) is not None:
                d[key] = getattr(self, key)
        if self.settings:
            d["settings"] = dict(self.settings)
        return d if len(d) > 1 or self.factory else self.planner


@dataclass(frozen=True)
class Task:
    """One unit of work: one OMPL Benchmark experiment of one planner configuration on one world."""

    index: int
    world: WorldEntry
    planner: PlannerEntry
    runs: int
    time_limit: float
    memory_mb: float
    simplify: bool
    seed: int | None

    @property
    def name(self) -> str:
        return f"{self.world.name}/{self.planner.label}"

    @property
    def slug(self) -> str:
        """A file name for the task's log: its index and name with unsafe characters replaced."""
        return f"{self.index:03d}-{safe_stem(self.world.name)}--{safe_stem(self.planner.label, 'planner')}"


@dataclass
class Campaign:
    name: str
    worlds: list[WorldEntry]
    planners: list[PlannerEntry]
    runs: int = 10
    time_limit: float = 5.0
    memory_mb: float = 4096.0
    simplify: bool = False
    seed: int | None = None
    retries: int = 1
    task_timeout: float | None = None
    description: str = ""
    source: str = "<campaign>"

    def tasks(self) -> list[Task]:
        out: list[Task] = []
        for w in self.worlds:
            for p in self.planners:
                i = len(out)
                out.append(Task(i, w, p, p.runs or self.runs, p.time_limit or self.time_limit, self.memory_mb,
                                self.simplify, None if self.seed is None else self.seed + i))
        return out

    def timeout_for(self, task: Task) -> float:
        """Wall-clock seconds before a task's process is killed: generous, since OMPL itself enforces the
        time limit of every run; it only catches a hung binding. The base covers a task's first process
        on a cold numba cache: compiling the grid planners' kernels (a minute or more on a loaded 2-core
        machine) and the untimed warm-up solve (up to ``WARM_UP_LIMIT_S``)."""
        if self.task_timeout is not None:
            return self.task_timeout
        return 600.0 + 3.0 * task.runs * task.time_limit

    def to_data(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        d.update(worlds=[w.to_data() for w in self.worlds], runs=self.runs, time_limit=self.time_limit,
                 memory_mb=self.memory_mb, simplify=self.simplify)
        for key in ("seed", "task_timeout"):
            if getattr(self, key) is not None:
                d[key] = getattr(self, key)
        d["retries"] = self.retries
        d["planners"] = [p.to_data() for p in self.planners]
        return d

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_data(), sort_keys=False, default_flow_style=None)


def _bundle_dir() -> Path:
    return Path(str(resources.files("mnhs_ompl.bench") / "campaigns"))


def bundled_campaigns() -> list[str]:
    d = _bundle_dir()
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


def campaign_path(spec: str | Path) -> Path:
    """A campaign file: a path, or the name of a bundled campaign."""
    p = Path(spec)
    if p.is_file():
        return p
    if p.suffix.lower() not in (".yaml", ".yml") and "/" not in str(spec):
        q = _bundle_dir() / f"{spec}.yaml"
        if q.is_file():
            return q
        raise CampaignError(spec, None, str(spec), "no such campaign file and no bundled campaign of that "
                                                   f"name (bundled: {', '.join(bundled_campaigns())})")
    problem = "is a directory, not a campaign file" if p.is_dir() else "file not found"
    raise CampaignError(p, None, str(spec), problem)


def load_campaign(spec: str | Path, **overrides: Any) -> Campaign:
    """Read and check a campaign file (or bundled campaign name); ``overrides`` replace top-level fields
    (``runs=1``) before checking, as the command line's ``--runs`` / ``--time-limit`` do."""
    path = campaign_path(spec)
    _, data = read_yaml(path, CampaignError)
    if isinstance(data, dict):
        data = {**data, **{k: v for k, v in overrides.items() if v is not None}}
    return parse_campaign(data, path, base_dir=path.parent, default_name=path.stem)


def parse_campaign(data: Any, file: str | Path = "<campaign>", *, base_dir: str | Path | None = None,
                   default_name: str = "campaign") -> Campaign:
    """Check a campaign mapping (see the module docstring) and resolve its worlds and planners."""
    rd = FieldReader(file, CampaignError)
    if data is None:
        raise rd.err(None, data, "empty campaign")
    top = rd.mapping(data, None, TOP_FIELDS)
    for key in ("worlds", "planners"):
        if key not in top:
            raise rd.err(key, None, "missing (required)")
    name = rd.text(top, "name", "name", default=default_name, nonempty=True)
    description = rd.text(top, "description", "description", default="")
    runs = rd.integer(top, "runs", "runs", default=10, minimum=1, maximum=MAX_RUNS)
    time_limit = rd.number(top, "time_limit", "time_limit", default=5.0, positive=True, hi=MAX_SECONDS)
    memory = rd.number(top, "memory_mb", "memory_mb", default=4096.0, positive=True, hi=MAX_MEMORY_MB)
    simplify = top.get("simplify", False)
    if not isinstance(simplify, bool):
        raise rd.err("simplify", simplify, "must be true or false")
    seed = rd.integer(top, "seed", "seed", default=None, minimum=SEED_MIN, maximum=SEED_MAX)
    retries = rd.integer(top, "retries", "retries", default=1, minimum=0, maximum=MAX_RETRIES)
    task_timeout = rd.number(top, "task_timeout", "task_timeout", default=None, positive=True,
                             hi=100 * MAX_SECONDS)
    worlds = _worlds(rd, top["worlds"], Path(base_dir) if base_dir is not None else None)
    planners = _planners(rd, top["planners"])
    n_tasks = len(worlds) * len(planners)
    if seed is not None and seed + n_tasks - 1 > SEED_MAX:  # task i uses seed + i
        raise rd.err("seed", seed, f"task {n_tasks - 1} would use seed {seed + n_tasks - 1}, above {SEED_MAX}")
    return Campaign(name=name, worlds=worlds, planners=planners, runs=runs, time_limit=time_limit,
                    memory_mb=memory, simplify=simplify, seed=seed, retries=retries,
                    task_timeout=task_timeout,
                    description=description, source=str(file))


def _worlds(rd: FieldReader, items: Any, base: Path | None) -> list[WorldEntry]:
    from mnhs_ompl.worlds import load_world

    if not isinstance(items, list) or not items:
        raise rd.err("worlds", items, "must be a non-empty list of world names or files")
    out: list[WorldEntry] = []
    for i, item in enumerate(items):
        fld = f"worlds[{i}]"
        query = 0
        if isinstance(item, dict):
            obj = rd.mapping(item, fld, WORLD_FIELDS)
            if "world" not in obj:
                raise rd.err(f"{fld}.world", None, "missing (required)")
            spec = obj["world"]
            query = rd.integer(obj, "query", f"{fld}.query", default=0, minimum=0)
        else:
            spec = item
        if not isinstance(spec, str) or not spec.strip():
            raise rd.err(fld, spec, "must be a world name or file path")
        spec = spec.strip()
        if base is not None and (base / spec).exists():
            spec = str((base / spec).resolve())
        elif Path(spec).exists():
            spec = str(Path(spec).resolve())
        try:
            world = load_world(spec, query=query or None)  # 0: the default, also for non-Moving-AI worlds
        except WorldError as e:
            raise rd.err(fld, item, f"cannot load the world: {e}") from None
        out.append(WorldEntry(spec, query, world.name))
    seen: dict[str, int] = {}
    for i, w in enumerate(out):
        if w.name in seen:
            raise rd.err(f"worlds[{i}]", items[i], f"the world is named {w.name!r} like "
                         f"worlds[{seen[w.name]}]; experiments are named after their world")
        seen[w.name] = i
    return out


_PROBE: dict[str, Any] = {}


def _probe_si() -> Any:
    """A stand-in SE2 space to build planners on once, for their settings and names."""
    if "si" not in _PROBE:
        import ompl.base as ob
        import ompl.geometric as og

        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0.0)
        bounds.setHigh(1.0)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(lambda _s: True)
        _PROBE["ss"] = ss
        _PROBE["si"] = ss.getSpaceInformation()
    return _PROBE["si"]


def _planners(rd: FieldReader, items: Any) -> list[PlannerEntry]:
    from mnhs_ompl.bench.experiment import build_planner, load_factory
    from mnhs_ompl.ompl_bridge.baselines import check_planner_name

    if not isinstance(items, list) or not items:
        raise rd.err("planners", items, "must be a non-empty list of planners")
    out: list[PlannerEntry] = []
    names: dict[str, int] = {}
    for i, item in enumerate(items):
        fld = f"planners[{i}]"
        obj = {"planner": item} if isinstance(item, str) else rd.mapping(item, fld, PLANNER_FIELDS)
        if ("planner" in obj) == ("factory" in obj):
            raise rd.err(f"{fld}.planner", None, "give either planner (a name) or factory (module:callable)")
        kind = "factory" if "factory" in obj else "planner"
        raw = obj[kind]
        if not isinstance(raw, str) or not raw.strip():
            raise rd.err(f"{fld}.{kind}", raw, "must be a planner name" if kind == "planner" else
                         "must be 'module:callable'")
        settings = obj.get("settings", {}) or {}
        if not isinstance(settings, dict) or not all(isinstance(k, str) for k in settings):
            raise rd.err(f"{fld}.settings", settings, "must be a mapping of setting names to values")
        for k, v in settings.items():
            if not isinstance(v, (bool, int, float, str)):
                raise rd.err(f"{fld}.settings.{k}", v, "must be a number, a string or true/false")
        label = rd.text(obj, "name", f"{fld}.name", default=None, nonempty=True)
        runs = rd.integer(obj, "runs", f"{fld}.runs", default=None, minimum=1, maximum=MAX_RUNS)
        tl = rd.number(obj, "time_limit", f"{fld}.time_limit", default=None, positive=True, hi=MAX_SECONDS)
        try:
            if kind == "factory":
                key = raw.strip()
                make = load_factory(key)
            else:
                key = check_planner_name(raw)
        except MnhsError as e:
            raise rd.err(f"{fld}.{kind}", raw, str(e)) from None
        try:
            if kind == "factory":
                log_name = make(_probe_si(), None, dict(settings), label).getName()
            else:
                log_name = build_planner(key, _probe_si(), None, dict(settings), label).getName()
        except Exception as e:  # a bad setting: any error the constructor or an OMPL setter raises
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise rd.err(f"{fld}.settings", settings, f"bad setting for {key}: {msg}") from None
        if log_name in names:
            raise rd.err(fld, item, f"planners[{names[log_name]}] has the same name {log_name!r} in the "
                                    "database; give one of them a distinct 'name'")
        names[log_name] = i
        out.append(PlannerEntry(key, dict(settings), label, runs, tl, log_name, kind == "factory"))
    return out
