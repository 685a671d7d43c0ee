"""Campaign tasks on a Ray cluster (issue 8): ``mnhs bench ... --ray [ADDRESS]``.

Ray is an optional extra (``pip install 'mnhs-ompl[ray]'``); it is imported only when a ``RayPool`` is
made, and without it the pool raises one ``MnhsError`` that says how to install it.

Each attempt is one Ray task (``num_cpus=1``) that calls ``execute.run_attempt`` on whichever node Ray
picks: the experiment still runs in a child process of that Ray worker, so a crash in a binding kills
that child, not the Ray worker, and comes back as an ordinary failed ``AttemptResult``. Ray's own
retries are off (``max_retries=0``): the campaign retries a failed task itself, the same way for every
backend, so the failure report does not depend on where it ran. A lost worker or node surfaces as a
``RayError`` and is reported as a failed attempt too. The world of a task is put in Ray's object store
once per world; the OMPL log comes back as text and the driver merges it into the database.

Without an address a local cluster is started (``ray.init(num_cpus=...)``) and shut down at the end;
with one (``auto``, ``HOST:PORT`` or ``ray://HOST:10001``) the driver joins that cluster, whose nodes
must have this package installed in the Python that Ray runs.
"""
from __future__ import annotations

import logging
import os
from collections.abc import Callable
from typing import Any

from mnhs_ompl.bench.execute import AttemptResult, collect_finished, run_attempt
from mnhs_ompl.errors import MnhsError

INSTALL_HINT = ("--ray needs Ray, an optional extra: pip install 'mnhs-ompl[ray]' "
                "(from a source tree: pip install '.[ray]')")


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise MnhsError(INSTALL_HINT) from None
    return ray


class RayPool:
    kind = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None):
        ray = import_ray()
        self._ray = ray
        opts: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.WARNING,
                                "log_to_driver": False}
        try:
            if address:
                ray.init(address=address, **opts)
            else:
                ray.init(num_cpus=num_cpus or os.cpu_count() or 1, **opts)
        except Exception as e:  # ConnectionError, RuntimeError, ...: one line, not Ray's traceback
            raise MnhsError(f"--ray: cannot start or join a Ray cluster at {address or 'a new local one'}: "
                            f"{str(e).splitlines()[0] if str(e) else type(e).__name__}") from None
        self.address = address or "local"
        self.slots = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = ray.remote(num_cpus=1, max_retries=0)(run_attempt)
        self._refs: dict[Any, Any] = {}
        self._blobs: dict[int, Any] = {}

    def describe(self) -> str:
        nodes = len([n for n in self._ray.nodes() if n.get("Alive")])
        where = "a local Ray cluster" if self.address == "local" else f"the Ray cluster at {self.address}"
        return f"{where} ({self.slots} CPUs on {nodes} node{'s' if nodes != 1 else ''})"

    def _blob_ref(self, blob: bytes) -> Any:
        key = id(blob)
        if key not in self._blobs:
            self._blobs[key] = (blob, self._ray.put(blob))  # keep blob alive so its id stays unique
        return self._blobs[key][1]

    def submit(self, key: Any, name: str, spec: dict[str, Any], world_blob: bytes, timeout: float) -> None:
        ref = self._remote.options(name=name).remote(spec, self._blob_ref(world_blob), timeout)
        self._refs[ref] = key

    def pending(self) -> int:
        return len(self._refs)

    def wait(self, on_tick: Callable[[], None] | None = None) -> list[tuple[Any, AttemptResult]]:
        return collect_finished(self._refs, lambda refs: self._ray.wait(refs, num_returns=1, timeout=0.5)[0],
                                self._result, on_tick)

    def _result(self, ref: Any) -> AttemptResult:
        try:
            return self._ray.get(ref)
        except self._ray.exceptions.RayError as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else ""
            return AttemptResult(False, f"Ray: {type(e).__name__}: {first}")

    def close(self, kill: bool = False) -> None:
        if kill:
            for ref in list(self._refs):
                try:
                    self._ray.cancel(ref, force=True)
                except Exception:  # already finished or the cluster is gone
                    pass
        self._refs.clear()
        self._blobs.clear()
        self._ray.shutdown()
