"""The progress line of a cold numba cache (issue 15): one line on stderr when a command compiles, none
when the cache is warm; a cold command compiles only the kernels it uses."""
from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

from numba import njit

from mnhs_ompl.compile_notice import MESSAGE, compile_notice


def test_one_line_on_the_first_compilation_and_none_without():
    @njit
    def twice(x):
        return 2 * x

    out = io.StringIO()
    with compile_notice(out):
        assert twice(2) == 4
        assert twice(3.5) == 7.0  # a second specialisation: still one line
    assert out.getvalue() == MESSAGE + "\n"
    out = io.StringIO()
    with compile_notice(out):
        assert twice(5) == 10  # compiled already
    assert out.getvalue() == ""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_line_counts_the_kernels_and_ends_when_the_block_ends():
    @njit
    def thrice(x):
        return 3 * x

    out = _Terminal()
    with compile_notice(out):
        assert thrice(2) == 6
        assert thrice(1.5) == 4.5
    text = out.getvalue()
    assert text.startswith(MESSAGE) and text.endswith("\n") and text.count("\n") == 1, text
    last = text.rsplit("\r", 1)[-1]
    assert last.startswith(MESSAGE + " 2 kernels, "), text  # both specialisations counted
    out = _Terminal()
    with compile_notice(out):
        assert thrice(4) == 12
    assert out.getvalue() == ""


def _mnhs(args, cache: Path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    exe = Path(sys.executable).with_name("mnhs")
    return subprocess.run([str(exe), *args], env=env, capture_output=True, text=True, timeout=900)


def test_a_cold_command_says_it_compiles_and_a_warm_one_is_quiet(tmp_path):
    cache = tmp_path / "numba-cache"
    args = ["plan", "small", "--planner", "astar", "--json"]
    cold = _mnhs(args, cache)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.splitlines() == [MESSAGE]
    compiled = {p.name.split(".")[0] for p in cache.rglob("*.nbi")}
    # A* and the path geometry kernels; HMNHS's generation search and cell map are not needed
    assert any(n.startswith("_astar") for n in compiled), compiled
    assert not any(n.startswith(("_mnhs", "_kernels")) for n in compiled), compiled
    warm = _mnhs(args, cache)
    assert warm.returncode == 0 and warm.stderr == "", warm.stderr
    a, b = json.loads(cold.stdout), json.loads(warm.stdout)
    assert a["status"] == b["status"] == "exact" and a["waypoints"] == b["waypoints"]


_PROBE = """
import json, sys
from mnhs_ompl.hierarchy import HMNHSParams, warm_up
from mnhs_ompl.parallel_compile import _path_kernels
warm_up(HMNHSParams())
ks = _path_kernels()
print(json.dumps({k.py_func.__name__: [sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())]
                  for k in ks}))
"""


def test_the_path_kernels_compiled_by_the_child_are_the_ones_a_query_loads(tmp_path):
    # the second process of a cold start (parallel_compile) must compile the specialisations a query
    # runs: a query's warm-up on its cache then loads every path kernel and compiles none of them
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), MNHS_COMPILE_CHILD="1")
    child = subprocess.run([sys.executable, "-c", "from mnhs_ompl.parallel_compile import _compile; _compile()"],
                           env=env, capture_output=True, text=True, timeout=900)
    assert child.returncode == 0, child.stderr
    probe = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=900)
    assert probe.returncode == 0, probe.stderr
    counts = json.loads(probe.stdout.strip().splitlines()[-1])
    assert len(counts) == 9
    for name, (hits, misses) in counts.items():
        assert hits >= 1 and misses == 0, (name, hits, misses)
