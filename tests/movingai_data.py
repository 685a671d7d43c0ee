"""Where the tests find Moving AI maps: the one shipped in tests/data, and (development workspace only)
the other benchmark maps in ../shared/movingai."""
from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data"
#: shipped with the repository (see tests/data/README.md)
BUNDLED_MAP = DATA / "AR0500SR.map"
BUNDLED_SCEN = DATA / "AR0500SR.map.scen"
#: the development workspace's copy of further benchmark maps (absent on a fresh clone)
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "movingai"
SHARED_ONLY = ("random512-20-0", "maze512-2-5")


def map_file(name: str) -> Path:
    """``NAME.map``: from tests/data when shipped there, else from ../shared (skipping, with the reason,
    when the development workspace is absent)."""
    p = DATA / f"{name}.map"
    if p.exists():
        return p
    p = SHARED / f"{name}.map"
    if not p.exists():
        pytest.skip(f"{p} not present (only in the development workspace; {BUNDLED_MAP.name} is in tests/data)")
    return p
