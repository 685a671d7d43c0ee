"""stderr of a successful run, less the one line a cold numba cache adds (``mnhs_ompl.compile_notice``):
tests that a run is quiet must not depend on whether an earlier test already filled the cache."""
from __future__ import annotations

from mnhs_ompl.compile_notice import MESSAGE


def quiet(err: str) -> str:
    return "".join(ln for ln in err.splitlines(keepends=True) if ln.rstrip("\n") != MESSAGE)
