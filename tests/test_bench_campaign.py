"""Benchmark campaigns (issue 8): one OMPL experiment per (world, planner configuration) in its own
process, serial / ``--workers 2`` / a local Ray cluster, merged with OMPL's statistics script; crashed
tasks reported, retried once, the rest kept; campaign files checked field by field.

Crashes come from the planner factories of ``tests/crash_planners.py`` (campaign entries
``factory: crash_planners:...``, this folder on ``PYTHONPATH``): ``abort_once`` aborts its process in the
second run of its first attempt (the retry succeeds), ``segv`` raises SIGSEGV in the second run of every
attempt.
"""
from __future__ import annotations

import importlib.util
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from mnhs_ompl.bench.campaign import bundled_campaigns, load_campaign, parse_campaign
from mnhs_ompl.bench.campaign_run import run_campaign
from mnhs_ompl.bench.execute import LocalPool
from mnhs_ompl.bench.stats import run_keys
from mnhs_ompl.cli import main
from mnhs_ompl.errors import CampaignError

MNHS = [str(Path(sys.executable).with_name("mnhs"))]
HAVE_RAY = importlib.util.find_spec("ray") is not None
TESTS = str(Path(__file__).resolve().parent)
ABORT_ONCE = {"factory": "crash_planners:abort_once", "name": "TestAbortOnce"}
SEGV = {"factory": "crash_planners:segv", "name": "TestSegv"}

#: runs=2, 0.2 s: two planners that succeed, one grid planner, one task that recovers, one that never does
SMALL = {"name": "small-test", "worlds": ["small"], "runs": 2, "time_limit": 0.2, "seed": 7,
         "planners": ["rrtconnect", {"planner": "hmnhs", "settings": {"chunk": 25}}, ABORT_ONCE, SEGV]}
OK_PLANNERS = ["geometric_RRTConnect", "geometric_HMNHS[a5,b10,c25]", "geometric_TestAbortOnce"]
EXPECTED_ROWS = sorted(("small", p, i) for p in OK_PLANNERS for i in range(2))


def _with_tests_on_path(env) -> None:
    """The crash factories' module importable in this process and in every task's process."""
    if TESTS not in sys.path:
        sys.path.insert(0, TESTS)
    env.setenv("PYTHONPATH", os.pathsep.join(p for p in (TESTS, os.environ.get("PYTHONPATH", "")) if p))


@pytest.fixture
def campaign(monkeypatch):
    _with_tests_on_path(monkeypatch)
    return parse_campaign(SMALL, "<test>")


def _check_campaign_result(res, out: Path) -> None:
    assert [r.task.name for r in res.failed] == ["small/TestSegv"]
    seg = res.failed[0]
    assert [a.reason for a in seg.attempts] == ["crashed (SIGSEGV)"] * 2
    assert [r.task.name for r in res.recovered] == ["small/TestAbortOnce"]
    assert res.recovered[0].attempts[0].reason == "crashed (SIGABRT)"
    # the crashed attempts' first runs never reach the database; every other run does, exactly once
    assert run_keys(res.database) == EXPECTED_ROWS
    con = sqlite3.connect(res.database)
    try:
        assert con.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == 3  # one per finished task
    finally:
        con.close()
    assert sorted(p.name for p in (out / "logs").iterdir()) == [
        "000-small--rrtconnect.log", "001-small--hmnhs_chunk=25_.log", "002-small--TestAbortOnce.log"]
    assert sorted(p.name for p in (out / "failures").iterdir()) == [
        "002-small--TestAbortOnce.attempt1.txt", "003-small--TestSegv.attempt1.txt",
        "003-small--TestSegv.attempt2.txt"]
    assert "reason: crashed (SIGSEGV)" in (out / "failures" / "003-small--TestSegv.attempt2.txt").read_text()
    summ = {s.planner: s for s in res.summaries["small"]}
    assert list(summ) == [p.removeprefix("geometric_") for p in OK_PLANNERS]  # campaign order
    assert all(s.runs == 2 and s.successes == 2 for s in summ.values())
    assert (out / "campaign.yaml").is_file() and res.plots == []


@pytest.mark.parametrize("workers", [1, 2], ids=["serial", "workers2"])
def test_campaign_locally_keeps_every_finished_run_and_reports_the_crash(campaign, tmp_path, workers):
    seen = []
    res = run_campaign(campaign, tmp_path, LocalPool(workers), plots=False,
                       on_attempt=lambda rep, r, final: seen.append((rep.task.name, r.ok, final)))
    _check_campaign_result(res, tmp_path)
    assert sorted(seen) == sorted([("small/rrtconnect", True, True), ("small/hmnhs(chunk=25)", True, True),
                                   ("small/TestAbortOnce", False, False), ("small/TestAbortOnce", True, True),
                                   ("small/TestSegv", False, False), ("small/TestSegv", False, True)])


@pytest.mark.skipif(not HAVE_RAY, reason="ray is not installed (pip install '.[ray]')")
def test_campaign_on_a_local_ray_cluster_gives_the_same_rows(campaign, tmp_path):
    from mnhs_ompl.bench.ray_pool import RayPool

    pool = RayPool(num_cpus=2)
    assert pool.slots == 2 and "local Ray cluster (2 CPUs" in pool.describe()
    res = run_campaign(campaign, tmp_path, pool, plots=False)
    _check_campaign_result(res, tmp_path)
    assert "Ray" in res.pool


def test_rerun_into_the_same_folder_replaces_the_database(tmp_path):
    one = parse_campaign({**SMALL, "planners": ["rrtconnect"]}, "<test>")
    run_campaign(one, tmp_path, LocalPool(1), plots=False)
    res = run_campaign(one, tmp_path, LocalPool(1), plots=False)
    assert run_keys(res.database) == [("small", "geometric_RRTConnect", 0),
                                      ("small", "geometric_RRTConnect", 1)]


def test_cli_workers_prints_progress_tables_and_the_failure_summary(tmp_path, monkeypatch):
    camp = tmp_path / "c.yaml"
    camp.write_text("worlds: [small]\nruns: 2\ntime_limit: 0.1\nplanners: [rrtconnect, "
                    "{factory: 'crash_planners:segv'}]\n")
    _with_tests_on_path(monkeypatch)
    env = dict(os.environ)
    cmd = [*MNHS, "bench", "--campaign", str(camp), "--workers", "2", "-o", str(tmp_path / "o")]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300, env=env)
    assert proc.returncode == 1, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "2 local processes" in proc.stdout and "tasks" in proc.stdout and "2/2" in proc.stdout
    assert "RRTConnect" in proc.stdout and "100% (2/2)" in proc.stdout
    assert "task small/crash_planners:segv failed, retrying once: crashed (SIGSEGV)" in proc.stdout
    assert "1/2 tasks done" in proc.stdout and "1 failed" in proc.stdout
    assert "small/crash_planners:segv: attempt 1: crashed (SIGSEGV); attempt 2: crashed (SIGSEGV)" in proc.stderr
    assert "Traceback" not in proc.stderr and "nanobind" not in proc.stdout + proc.stderr
    assert (tmp_path / "o" / "small.png").is_file()
    again = load_campaign(tmp_path / "o" / "campaign.yaml")  # the campaign as run reads back
    assert [p.planner for p in again.planners] == ["rrtconnect", "crash_planners:segv"] and again.runs == 2
    assert [p.factory for p in again.planners] == [False, True]


def test_cli_ray_without_ray_says_how_to_install_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    assert main(["bench", "small", "--ray"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'mnhs-ompl[ray]'" in err[0]


@pytest.mark.parametrize("args, needle", [
    (["small", "--workers", "0"], "--workers must be >= 1"),
    *([(["--ray", "small"], "put --ray after the worlds")] if HAVE_RAY else []),
    (["--campaign", "no_such_campaign"],
     "no bundled campaign of that name (bundled: chunk_sweep, five_worlds)"),
    (["small", "--campaign", "five_worlds"], "not both"),
    ([], "give WORLD... or --campaign FILE"),
])
def test_cli_argument_errors_are_one_line(args, needle, capsys):
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_bundled_campaigns_are_the_paper_sweep_and_the_five_world_comparison():
    assert bundled_campaigns() == ["chunk_sweep", "five_worlds"]
    worlds = ["free", "single", "scalability", "scatter", "maze"]
    sweep = load_campaign("chunk_sweep")
    assert [w.name for w in sweep.worlds] == worlds
    assert [p.settings["chunk"] for p in sweep.planners] == [500, 250, 125, 100, 50, 25, 10, 5]
    assert {p.planner for p in sweep.planners} == {"hmnhs"} and len(sweep.tasks()) == 40
    assert len({p.log_name for p in sweep.planners}) == 8
    five = load_campaign("five_worlds", runs=1, time_limit=0.5)
    assert [w.name for w in five.worlds] == worlds
    assert [p.planner for p in five.planners] == ["hmnhs", "mnhs", "astar", "rrtstar", "prm", "rrtconnect",
                                                   "bitstar"]
    assert len(five.tasks()) == 35 and five.runs == 1 and five.time_limit == 0.5
    assert [t.seed for t in five.tasks()[:3]] == [1, 2, 3]


def _error(data, tmp_path=None) -> CampaignError:
    with pytest.raises(CampaignError) as e:
        parse_campaign(data, "c.yaml", base_dir=tmp_path)
    return e.value


BASE = {"worlds": ["small"], "planners": ["rrtconnect"]}


@pytest.mark.parametrize("change, field, needle", [
    ({"runz": 3}, "runz", "unknown field"),
    ({"runs": 0}, "runs", "must be >= 1"),
    ({"runs": 2.5}, "runs", "expected an integer"),
    ({"time_limit": -1}, "time_limit", "must be positive"),
    ({"time_limit": "fast"}, "time_limit", "expected a number"),
    ({"seed": 0}, "seed", "must be >= 1"),
    ({"simplify": "yes"}, "simplify", "true or false"),
    ({"worlds": []}, "worlds", "non-empty list"),
    ({"worlds": ["nowhere.yaml"]}, "worlds[0]", "file not found"),
    ({"worlds": ["small", "small"]}, "worlds[1]", "named 'small' like worlds[0]"),
    ({"worlds": [{"file": "small"}]}, "worlds[0].file", "unknown field"),
    ({"planners": "rrtconnect"}, "planners", "non-empty list"),
    ({"planners": ["rrtstr"]}, "planners[0].planner", "unknown planner 'rrtstr'"),
    ({"planners": [{"settings": {}}]}, "planners[0].planner", "either planner"),
    ({"planners": [{"planner": "prm", "factory": "crash_planners:segv"}]}, "planners[0].planner",
     "either planner"),
    ({"planners": [{"factory": "crash_planners"}]}, "planners[0].factory", "not 'module:callable'"),
    ({"planners": [{"factory": "no_such_module_xyz:f"}]}, "planners[0].factory", "cannot import"),
    ({"planners": [{"factory": "crash_planners:nothing"}]}, "planners[0].factory", "no planner factory"),
    ({"planners": [{"planner": "hmnhs", "settings": {"chunkk": 3}}]}, "planners[0].settings", "chunkk"),
    ({"planners": [{"planner": "hmnhs", "settings": {"chunk": -3}}]}, "planners[0].settings",
     "chunk must be"),
    ({"planners": [{"planner": "rrtstar", "settings": {"goal_bias": "x"}}]}, "planners[0].settings",
     "bad setting for rrtstar"),
    ({"planners": [{"planner": "rrtstar", "settings": {"warp": 9}}]}, "planners[0].settings",
     "no setting 'warp'"),
    ({"planners": [{"planner": "rrtstar", "settings": {"range": [1, 2]}}]}, "planners[0].settings.range",
     "must be a number"),
    ({"planners": ["rrtstar", {"planner": "rrtstar", "settings": {"goal_bias": 0.2}}]}, "planners[1]",
     "same name 'RRTstar'"),
    ({"planners": [{"planner": "prm", "runs": 0}]}, "planners[0].runs", "must be >= 1"),
    ({"planners": ["_segv"]}, "planners[0].planner", "unknown planner '_segv'"),
])
def test_campaign_errors_name_file_field_and_value(change, field, needle, monkeypatch):
    _with_tests_on_path(monkeypatch)
    e = _error({**BASE, **change})
    assert e.file == "c.yaml" and e.field == field, str(e)
    assert needle in str(e) and str(e).startswith(f"c.yaml: field '{field}': ")


def test_campaign_missing_required_field_and_not_a_mapping():
    assert _error({"worlds": ["small"]}).field == "planners"
    assert "expected a mapping" in str(_error(["small"]))
    assert "empty campaign" in str(_error(None))


def test_campaign_file_malformed_yaml_names_the_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("worlds: [small\nplanners: [prm]\n")
    with pytest.raises(CampaignError) as e:
        load_campaign(f)
    assert e.value.file == str(f) and e.value.field.startswith("line ") and "malformed YAML" in str(e.value)


def test_campaign_worlds_resolve_relative_to_the_file_and_names_come_from_the_file(tmp_path):
    from mnhs_ompl.worlds import bundled_world_path

    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.yaml").write_text(bundled_world_path("small").read_text())
    f = tmp_path / "sweep.yaml"
    f.write_text("worlds: [sub/mine.yaml]\nplanners: [{planner: prm, name: PRM-default, time_limit: 0.5}]\n")
    c = load_campaign(f, runs=3)
    assert c.name == "sweep" and c.runs == 3 and c.worlds[0].spec == str(tmp_path / "sub" / "mine.yaml")
    t = c.tasks()[0]
    assert t.name == "small/PRM-default" and t.time_limit == 0.5 and t.planner.log_name == "PRM-default"


def test_cli_bad_campaign_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "c.yaml"
    f.write_text("worlds: [small]\nruns: zero\nplanners: [prm]\n")
    assert main(["bench", "--campaign", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{f}: field 'runs': expected an integer (value: 'zero')" in err[0]


def test_a_log_the_statistics_script_rejects_fails_only_its_task(tmp_path):
    from mnhs_ompl.bench.campaign_run import TaskReport, _merge
    from mnhs_ompl.bench.execute import AttemptResult
    from mnhs_ompl.bench.experiment import benchmark_experiment
    from mnhs_ompl.worlds import load_world

    camp = parse_campaign({**BASE, "planners": ["rrtconnect", "prm"], "runs": 1, "time_limit": 0.1}, "<test>")
    good, bad = (TaskReport(t, [AttemptResult(True)]) for t in camp.tasks())
    benchmark_experiment(load_world("small"), [("rrtconnect", {}, None)], tmp_path / "good.log", runs=1,
                         time_limit=0.1)
    (tmp_path / "bad.log").write_text("OMPL version 2.0.1\nthis is not a benchmark log\n")
    db = tmp_path / "b.db"
    _merge([(good, tmp_path / "good.log"), (bad, tmp_path / "bad.log")], db)
    assert good.ok and good.log == tmp_path / "good.log"
    assert not bad.ok and bad.log is None and bad.attempts[-1].reason.startswith("merging its log failed")
    assert not (tmp_path / "bad.log").exists()
    assert run_keys(db) == [("small", "geometric_RRTConnect", 0)]  # the failed batch left no duplicate
