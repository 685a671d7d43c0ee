"""PlanOutcome: the plain-data answer every planner front end returns (CLI JSON, OMPL runs, sim, notebooks).

``status`` is one of ``exact`` (a path every segment of which is verified collision-free),
``approximate`` (best so far, not verified), ``infeasible`` (proved: no path at unit resolution),
``invalid_start``, ``invalid_goal``, ``timeout`` (no path within the limit).
Waypoints are ``(x, y, yaw)`` in world units (metres; cells for Moving AI maps), yaw along travel: a
sequence of tuples (``Waypoints``, an (n, 3) array read as one, or a list).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, overload

import numpy as np

STATUSES = ("exact", "approximate", "infeasible", "invalid_start", "invalid_goal", "timeout")


class Waypoints(Sequence):
    """An (n, 3) float array of ``(x, y, yaw)`` rows read as a sequence of tuples of Python floats, one
    made when asked for. A grid planner's path of 10^5 waypoints became a list of tuples in 60-160 ms of
    CPU after the planner had returned, outside its time limit (issue 15); wrapping the array costs
    nothing. ``np.asarray(w)`` gives the array back."""

    __slots__ = ("_a",)

    def __init__(self, rows) -> None:
        a = np.asarray(rows, dtype=float)
        if a.size == 0:
            a = a.reshape(0, 3)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"waypoints: expected (n, 3) rows of (x, y, yaw), got shape {a.shape}")
        self._a = a

    def __len__(self) -> int:
        return self._a.shape[0]

    @overload
    def __getitem__(self, i: int) -> tuple[float, float, float]: ...

    @overload
    def __getitem__(self, i: slice) -> list[tuple[float, float, float]]: ...

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [tuple(r) for r in self._a[i].tolist()]
        return tuple(self._a[i].tolist())

    def __iter__(self):
        return iter([tuple(r) for r in self._a.tolist()])

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (Waypoints, list, tuple)):
            return list(self) == list(other)
        return NotImplemented

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        return self._a if dtype is None else self._a.astype(dtype)

    def __repr__(self) -> str:
        return f"Waypoints({len(self)} rows)"


@dataclass
class PlanOutcome:
    status: str
    planner: str
    waypoints: Sequence[tuple[float, float, float]] = field(default_factory=list)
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
                "waypoints": (self.waypoints._a.tolist() if isinstance(self.waypoints, Waypoints)
                              else [[float(a) for a in w] for w in self.waypoints]),
                "generations": self.generations, "message": self.message}
