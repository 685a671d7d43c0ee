"""``mnhs plan`` and ``mnhs movingai`` as a user runs them (subprocesses, JSON parsed back)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from mnhs_ompl.pathgeom import polyline_free
from mnhs_ompl.worlds import load_world
from reference import dijkstra


def mnhs(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mnhs_ompl", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def test_plan_json_fields_and_collision_free_waypoints(tmp_path):
    r = mnhs("plan", "small", "--json", "-o", tmp_path / "plan.png")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 1
    out = json.loads(lines[0])
    assert out["status"] == "exact"
    assert {"length", "raw_length", "time_s", "waypoints", "generations"} <= set(out)
    assert out["length"] <= out["raw_length"] + 1e-9
    gens = out["generations"]
    assert gens and [g["index"] for g in gens] == list(range(1, len(gens) + 1))
    assert {"index", "length", "fitness", "grayness", "leaves", "passed", "time_s"} <= set(gens[0])
    world = load_world("small")
    wps = np.array(out["waypoints"])
    assert wps.shape[1] == 3
    assert np.allclose(wps[0, :2], world.start.xy) and np.allclose(wps[-1, :2], world.goal.xy)
    uv = (wps[:, :2] - np.array(world.origin)) / world.resolution
    assert polyline_free(world.cspace.blocked, uv)
    assert (tmp_path / "plan.png").stat().st_size > 10_000
    assert "nanobind" not in r.stderr + r.stdout


def test_plan_with_an_ompl_planner_prints_clean_json():
    r = mnhs("plan", "small", "--planner", "rrtconnect", "--time-limit", "1", "--seed", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)  # one object, no OMPL log lines mixed in
    assert out["status"] == "exact" and len(out["waypoints"]) >= 2
    assert "nanobind" not in r.stderr + r.stdout


def test_plan_reports_endpoint_in_collision(tmp_path):
    data = yaml.safe_load(Path(load_world("small").source).read_text())
    data["start"] = [1.5, 1.5, 0.0]  # inside the first box
    f = tmp_path / "bad_start.yaml"
    f.write_text(yaml.safe_dump(data))
    r = mnhs("plan", f, "--json")
    assert r.returncode == 1
    assert json.loads(r.stdout)["status"] == "invalid_start"


def test_plan_bad_arguments_are_one_line_errors():
    for args in (["plan", "small", "--alpha", "0"], ["plan", "small", "--time-limit", "-1"],
                 ["plan", "nowhere.yaml"], ["plan", "small", "--planner", "nope"]):
        r = mnhs(*args)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_movingai_command_on_a_written_scenario(tmp_path):
    rows = ["." * 12 for _ in range(8)]
    rows[3] = "." + "@" * 10 + "."
    (tmp_path / "t.map").write_text("type octile\nheight 8\nwidth 12\nmap\n" + "\n".join(rows) + "\n")
    blocked = np.array([[c == "@" for c in row] for row in rows])
    lines = ["version 1"]
    for (sx, sy), (gx, gy) in (((1, 1), (1, 6)), ((0, 0), (11, 7))):
        opt = dijkstra(blocked, (sx, sy), (gx, gy))  # the 8-connected optimum, as the benchmark defines it
        lines.append(f"0\tt.map\t12\t8\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}")
    (tmp_path / "t.map.scen").write_text("\n".join(lines) + "\n")
    r = mnhs("movingai", tmp_path / "t.map.scen", "--json", "--chunk", "4")
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in r.stdout.strip().splitlines()]
    queries, summary = lines[:-1], lines[-1]
    assert len(queries) == 2 and summary["solved"] == 2
    # the map is prepared once, before its first query, and timed apart from the queries
    assert queries[0]["prepare_s"] > 0 and queries[1]["prepare_s"] == 0
    assert summary["maps"] == 1 and summary["prepare_s"] == queries[0]["prepare_s"]
    for q in queries:
        assert q["status"] == "exact"
        # any-angle paths are never longer than the 8-connected optimum
        assert q["length"] <= q["optimal"] + 1e-6
        assert q["waypoints"][0] == [q["start"][0] + 0.5, q["start"][1] + 0.5]


def test_plan_exits_1_when_the_answer_is_not_final():
    """A run cut short by the time limit returns its best verified path, but the answer is not final."""
    r = mnhs("plan", "scalability", "--literal", "--time-limit", "0.3", "--json")
    assert r.returncode == 1, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] in ("exact", "approximate") and "stopped" in out["message"]
    assert ("verified path so far" in out["message"]) == (out["status"] == "exact")
    text = mnhs("plan", "scalability", "--literal", "--time-limit", "0.3")
    assert text.returncode == 1 and "paper-literal" in text.stdout and "exact segment test" in text.stdout


def test_plan_certainty_stops_at_the_first_path_that_gray():
    full = json.loads(mnhs("plan", "scatter", "--json").stdout)["generations"]
    grays = [x["grayness"] for x in full]
    level = grays[0]  # reached by the first generation's path
    want = next(i for i, x in enumerate(grays, 1) if x >= level)
    assert 0.0 < level < 1.0 and want == 1 < len(grays)  # the threshold ends the run early
    r = mnhs("plan", "scatter", "--certainty", repr(level), "--json")
    out = json.loads(r.stdout)
    assert len(out["generations"]) == want
    assert r.returncode == (0 if out["status"] == "exact" else 1)
    bad = mnhs("plan", "scatter", "--certainty", "1.5")
    assert bad.returncode == 2 and "certainty" in bad.stderr and "Traceback" not in bad.stderr
