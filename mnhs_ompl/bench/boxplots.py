"""Box plots of a benchmark: time to solution and path length per planner, one PNG per world."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt

from mnhs_ompl.bench.stats import PlannerSummary  # noqa: E402


def box_plots(world: str, summaries: Sequence[PlannerSummary], path: str | Path, time_limit: float) -> Path:
    """Two panels (time, length) with one box per planner over its successful runs."""
    fig, axes = plt.subplots(1, 2, figsize=(max(8.0, 1.3 * len(summaries) + 4.0), 4.2))
    labels = [f"{s.planner}\n{100 * s.success_rate:.0f}% ok" for s in summaries]
    for ax, attr, title, unit in ((axes[0], "times", "time to solution", "s"),
                                  (axes[1], "lengths", "path length", "m")):
        data = [getattr(s, attr) or [float("nan")] for s in summaries]
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(f"{world}: {title} (successful runs)")
        ax.set_ylabel(unit)
        ax.grid(axis="y", alpha=0.3)
        if attr == "times":
            ax.axhline(time_limit, color="tab:red", lw=0.8, ls="--", label=f"limit {time_limit:g} s")
            ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
