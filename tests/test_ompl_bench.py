"""OMPL benchmark runs: ``ompl.tools.Benchmark`` -> OMPL's log -> OMPL's statistics script -> SQLite,
read back; and the ``mnhs bench`` command (issue 4, "Baselines and benchmark runs")."""
from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from mnhs_ompl.bench import read_summaries, run_benchmark, stats_script
from mnhs_ompl.bench.stats import runs_per_planner
from mnhs_ompl.worlds import load_world

MNHS = [str(Path(sys.executable).with_name("mnhs"))]


def test_benchmark_rrtstar_and_prm_writes_log_and_database(tmp_path):
    world = load_world("small")
    seen = []
    res = run_benchmark([world], ["rrtstar", "prm"], runs=2, time_limit=0.2, out_dir=tmp_path,
                        on_run=lambda w, p, i, done: seen.append((w, p, i, done)))
    log = tmp_path / "small.log"
    assert res.logs == [log] and log.read_text().startswith("OMPL version")
    assert res.database == tmp_path / "benchmark.db"
    con = sqlite3.connect(res.database)
    try:
        rows = con.execute("SELECT p.name, COUNT(*) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id "
                           "GROUP BY p.name ORDER BY p.name").fetchall()
        exp = con.execute("SELECT name, runcount, timelimit, cells FROM experiments").fetchall()
    finally:
        con.close()
    assert rows == [("geometric_PRM", 2), ("geometric_RRTstar", 2)]
    assert exp == [("small", 2, 0.2, 10000)]
    assert runs_per_planner(res.database) == {("small", "PRM"): 2, ("small", "RRTstar"): 2}
    summ = read_summaries(res.database)["small"]
    assert [s.planner for s in summ] == ["RRTstar", "PRM"]
    for s in summ:
        assert s.runs == 2 and s.successes == 2
        assert len(s.lengths) == 2 and all(5.6 < x < 12 for x in s.lengths)
        assert all(f <= t for f, t in zip(s.first_times, s.times))
    assert [x for x in seen if x[3]] == [("small", "RRTstar", 0, True), ("small", "RRTstar", 1, True),
                                         ("small", "PRM", 0, True), ("small", "PRM", 1, True)]
    assert [p.name for p in res.plots] == ["small.png"] and res.plots[0].stat().st_size > 10_000


def test_the_statistics_script_is_ompls_own():
    path = stats_script()
    assert path.name == "ompl_benchmark_statistics.py" and path.parent.name == "ompl"


def _mnhs(*args, cwd):
    return subprocess.run([*MNHS, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_mnhs_bench_command_prints_tables_and_no_nanobind_noise(tmp_path):
    proc = _mnhs("bench", "small", "--planners", "rrtconnect,prm", "--runs", "2", "--time-limit", "0.1",
                 "-o", str(tmp_path / "out"), cwd=tmp_path)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    assert "nanobind" not in text and "leaked" not in text
    assert "RRTConnect" in proc.stdout and "PRM" in proc.stdout and "benchmark.db" in proc.stdout
    for name in ("logs/000-small--rrtconnect.log", "logs/001-small--prm.log", "benchmark.db", "small.png"):
        assert (tmp_path / "out" / name).is_file()


def test_mnhs_bench_runs_a_grid_planner(tmp_path):
    proc = _mnhs("bench", "small", "--planners", "hmnhs", "--runs", "1", "--time-limit", "1",
                 "-o", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "HMNHS" in proc.stdout


@pytest.mark.parametrize("args, needle", [(["--planners", "rrtstr"], "unknown planner"),
                                          (["--runs", "0"], "--runs"),
                                          (["--time-limit", "-1"], "--time-limit")])
def test_mnhs_bench_bad_arguments_are_one_line(tmp_path, args, needle):
    proc = _mnhs("bench", "small", *args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]
