"""The main job (``mnhs demo``, issue 6): plan a bundled world with HMNHS and RRT* through OMPL, drive
both paths in pybullet, and write a report folder of pictures.

Both planners run through ``mnhs_ompl.ompl_bridge.solve_world``: the same SE2 problem, python-fcl
validity checker and motion resolution, so the comparison is the one an OMPL user would make.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.outcome import PlanOutcome
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.model import World


@dataclass
class DemoRow:
    planner: str
    plan: PlanOutcome
    run: Any = None  # sim.execution.ExecutionReport, or None when there was no path to drive

    def cells(self) -> dict[str, Any]:
        r = self.run
        return {
            "planner": self.plan.planner,
            "status": self.plan.status,
            "plan_time_s": self.plan.time_s,
            "length_m": self.plan.length,
            "sim": None if r is None else r.status,
            "contacts": None if r is None else r.contacts,
            "min_clearance_m": None if r is None else r.min_clearance,
            "max_deviation_m": None if r is None else r.max_deviation,
            "sim_time_s": None if r is None else r.sim_time_s,
        }


@dataclass
class DemoReport:
    world: World
    rows: list[DemoRow] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def run_demo(world_name: str = "scalability", out_dir: str | Path = "report", *, rrt_time: float = 2.0,
             hmnhs_time: float = 10.0, seed: int = 1, simulate: bool = True,
             step: Callable[[str], None] | None = None) -> DemoReport:
    """Plan, simulate and draw; ``step(text)`` is called before each stage (progress display)."""
    from mnhs_ompl.ompl_bridge.solve import set_ompl_log_level, solve_world

    say = step or (lambda text: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    set_ompl_log_level("warn")
    say(f"loading {world_name} and its C-space grid")
    world = load_world(world_name)
    world.cspace  # noqa: B018 - per-map work, done once before planners are timed
    report = DemoReport(world)
    say("loading the compiled kernels (numba cache; not part of any planner's time)")
    _warm_up()
    say("planning with HMNHS (OMPL planner over SE2)")
    # the seed must reach OMPL before its first random number generator exists (an OMPL rule)
    hm = solve_world(world, "hmnhs", time_limit=hmnhs_time, seed=seed,
                     params=HMNHSParams(record_leaves=True))
    say(f"planning with RRT* ({rrt_time:g} s)")
    rrt = solve_world(world, "rrtstar", time_limit=rrt_time, seed=seed)
    report.rows = [DemoRow("hmnhs", hm), DemoRow("rrtstar", rrt)]
    if simulate:
        from sim.execution import execute_path

        for row in report.rows:
            if row.plan.solved and len(row.plan.waypoints) >= 2:
                say(f"driving the {row.planner} path in pybullet")
                row.run = execute_path(world, row.plan.waypoints)
    say("drawing the report")
    report.files = draw_report(report, out)
    return report


def _warm_up() -> None:
    from mnhs_ompl.hierarchy import warm_up

    warm_up()


def draw_report(report: DemoReport, out: Path) -> list[Path]:
    from mnhs_ompl.draw import draw_path, draw_world, plt, save

    world = report.world
    files = []
    # 1. the world with both paths and the driven trajectories
    fig, ax = plt.subplots(figsize=(8, 8))
    draw_world(ax, world)
    colors = {"hmnhs": "tab:orange", "rrtstar": "tab:blue"}
    for row in report.rows:
        if row.plan.waypoints:
            draw_path(ax, [w[:2] for w in row.plan.waypoints], color=colors[row.planner], lw=2.0,
                      label=f"{row.plan.planner} plan ({row.plan.length:.1f} m)")
        if row.run is not None and len(row.run.trajectory):
            tr = np.asarray(row.run.trajectory)
            ax.plot(tr[:, 0], tr[:, 1], ":", color=colors[row.planner], lw=1.2,
                    label=f"{row.planner} driven ({row.run.status}, {row.run.contacts} contacts)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{world.name}: HMNHS and RRT* through OMPL, driven in pybullet")
    files.append(save(fig, out / "paths.png"))
    res = report.rows[0].plan.extra.get("result") if report.rows else None
    gens = getattr(res, "generations", None) or []
    if gens:
        files.append(save(_generations_figure(world, gens), out / "generations.png"))
        files.append(save(_measures_figure(gens), out / "fitness.png"))
    return files


def _generations_figure(world: World, gens):
    from matplotlib.collections import PolyCollection

    from mnhs_ompl.draw import plt

    n = len(gens)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.2 * rows), squeeze=False)
    res = world.resolution
    for ax, g in zip(axes.ravel(), gens):
        if g.leaf_rects is not None:
            lr = g.leaf_rects
            x0 = lr[:, 0] * res
            y0 = lr[:, 1] * res
            x1 = x0 + lr[:, 2] * res
            y1 = y0 + lr[:, 3] * res
            verts = np.stack([np.stack([x0, y0], 1), np.stack([x1, y0], 1), np.stack([x1, y1], 1),
                              np.stack([x0, y1], 1)], 1)
            gray = lr[:, 4]
            ax.add_collection(PolyCollection(verts, facecolors=np.stack([gray, gray, gray, np.ones_like(gray)], 1),
                                             edgecolors=(0.2, 0.4, 0.8, 0.4), linewidths=0.2))
        xs, ys = world.cspace.from_units(g.path_uv[:, 0], g.path_uv[:, 1])
        ax.plot(xs, ys, color="tab:orange", lw=1.2)
        ax.set_xlim(0, world.width)
        ax.set_ylim(0, world.height)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"generation {g.index}: {g.leaves} cells", fontsize=8)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.suptitle("HMNHS path and cell map at each generation (cf. paper figures 9-10, 19-20)")
    return fig


def _measures_figure(gens):
    from mnhs_ompl.draw import plt

    idx = [g.index for g in gens]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    # C (eq. 5) is within 1e-3 of 1 for a long path (f_n saturates), so plot 1 - C on a log axis
    ax[0].semilogy(idx, [max(1.0 - g.fitness, 1e-300) for g in gens], "o-", label="1 - fitness C (eq. 5)")
    ax[0].semilogy(idx, [max(g.grayness, 1e-300) for g in gens], "s-", label="grayness Grey(P) (eq. 4)")
    ax[0].set_xlabel("generation")
    ax[0].set_xticks(idx)
    ax[0].legend(fontsize=8, loc="upper left")
    ax2 = ax[0].twinx()
    ax2.plot(idx, [g.cost for g in gens], "^--", color="tab:green", label="cost f (cells)")
    ax2.set_ylabel("cost f (cells)")
    ax2.legend(loc="lower right", fontsize=8)
    ax[0].set_title("cost, fitness and grayness per generation (cf. figures 11, 16, 21, 26)")
    ax[1].bar(idx, [g.time_s * 1e3 for g in gens])
    ax[1].set_xticks(idx)
    ax[1].set_xlabel("generation")
    ax[1].set_ylabel("time (ms)")
    ax[1].set_title("time per generation (cf. figures 13, 18, 23, 28)")
    fig.tight_layout()
    return fig
