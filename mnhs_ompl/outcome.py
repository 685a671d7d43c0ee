"""PlanOutcome: the plain-data answer every planner front end returns (CLI JSON, OMPL runs, sim, notebooks).

``status`` is one of ``exact`` (a path every segment of which is verified collision-free),
``approximate`` (best so far, not verified), ``infeasible`` (proved: no path at unit resolution),
``invalid_start``, ``invalid_goal``, ``timeout`` (no path within the limit).
Waypoints are ``(x, y, yaw)`` in world units (metres; cells for Moving AI maps), yaw along travel.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

STATUSES = ("exact", "approximate", "infeasible", "invalid_start", "invalid_goal", "timeout")


@dataclass
class PlanOutcome:
    status: str
    planner: str
    waypoints: list[tuple[float, float, float]] = field(default_factory=list)
    length: float | None = None
    raw_length: float | None = None
    time_s: float = 0.0
    generations: list[dict[str, Any]] = field(default_factory=list)
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}; expected one of {STATUSES}")

    @property
    def solved(self) -> bool:
        return self.status in ("exact", "approximate")

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``mnhs plan --json``. ``extra`` is left out: it holds Python objects (the
        search's ``PlanResult``, OMPL strings) for callers in the same process."""
        return {"status": self.status, "planner": self.planner, "length": self.length,
                "raw_length": self.raw_length, "time_s": self.time_s,
                "waypoints": [[float(a) for a in w] for w in self.waypoints],
                "generations": self.generations, "message": self.message}
