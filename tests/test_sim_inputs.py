"""``mnhs sim`` inputs (issue 15): limits and path files that are not finite, outside the workspace or
malformed are one-line input errors (exit 2); a zero-length plan (start == goal) is a success in plan,
sim, sim --path and the OMPL planner."""
from __future__ import annotations

import json

import pytest
import yaml

from mnhs_ompl.cli import main
from mnhs_ompl.worlds import load_world
from sim.execution import MAX_SIM_TIME_S, execute_path
from quiet import quiet


def _err(capsys, *args):
    code = main(["sim", *map(str, args)])
    cap = capsys.readouterr()
    return code, quiet(cap.err)


@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "0", "-1", "1e9", str(MAX_SIM_TIME_S * 1.01)])
def test_max_time_out_of_range_is_an_input_error(tmp_path, capsys, value):
    code, err = _err(capsys, "small", f"--max-time={value}", "-o", tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert err.startswith("mnhs sim: error: --max-time must be a positive number of seconds up to 14400")


PATHS = {
    "far.json": ("[[0.5, 0.5], [1e9, 0.5]]",
                 "waypoint 1 (1e+09, 0.5) is outside the workspace [0, 5] x [0, 5]"),
    "below.json": ("[[0.5, 0.5], [0.5, -0.2, 0]]", "waypoint 1 (0.5, -0.2) is outside the workspace"),
    "nan.json": ("[[0.5, 0.5], [NaN, 0.5]]", "waypoint 1: not finite"),
    "inf.json": ('{"waypoints": [[0.5, 0.5], [Infinity, 0.5]]}', "waypoint 1: not finite"),
    "huge.json": ("[[0.5, 0.5], [1e999, 0.5]]", "waypoint 1: not finite"),
    "badyaw.json": ("[[0.5, 0.5, NaN], [1.0, 0.5]]", "waypoint 0: not finite"),
    "truncated.json": ("[[0.5, 0.5], [1.0,", "not a readable JSON file"),
    "empty.json": ("[]", "expected a non-empty list"),
    "nested.json": ("[[[0.5, 0.5]], [1.0, 0.5]]", "field 'waypoints[0]'"),
    "string.json": ('"0.5 0.5"', "expected a non-empty list"),
}


@pytest.mark.parametrize("name", PATHS)
def test_bad_path_files_are_one_line_errors(tmp_path, capsys, name):
    text, expect = PATHS[name]
    f = tmp_path / name
    f.write_text(text)
    code, err = _err(capsys, "small", "--path", f, "-o", tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"mnhs sim: error: {f}") and expect in err, err
    assert not list(tmp_path.glob("*.png"))  # nothing was driven or drawn


def test_a_waypoint_on_the_workspace_border_is_accepted():
    world = load_world("small")
    r = execute_path(world, [(0.5, 0.5), (0.5, 0.5)], max_time=1.0)
    assert r.status == "reached"
    with pytest.raises(Exception, match="outside the workspace"):
        execute_path(world, [(0.5, 0.5), (5.0 + 1e-3, 0.5)])


@pytest.fixture()
def same_world(tmp_path):
    p = tmp_path / "same.yaml"
    p.write_text(yaml.safe_dump({"name": "same", "workspace": {"width": 5, "height": 5, "resolution": 0.05},
                                 "robot": {"radius": 0.25, "clearance": 0.05}, "start": [1.0, 1.0, 0.3],
                                 "goal": [1.0, 1.0, 0.3],
                                 "obstacles": [{"type": "box", "center": [2.5, 2.5], "size": [1, 1]}]}))
    return p


@pytest.mark.parametrize("planner", ["hmnhs", "astar", "rrtconnect"])
def test_start_equals_goal_is_a_success_in_plan_and_sim(same_world, tmp_path, capsys, planner):
    assert main(["plan", str(same_world), "--planner", planner, "--json", "--time-limit", "5"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["status"] == "exact" and plan["length"] == 0.0 and 1 <= len(plan["waypoints"]) <= 2
    code = main(["sim", str(same_world), "--planner", planner, "--json", "-o", str(tmp_path),
                 "--time-limit", "5"])
    cap = capsys.readouterr()
    report = json.loads(cap.out)
    assert code == 0 and report["status"] == "reached" and report["contacts"] == 0, report
    assert report["path_length"] == 0.0 and report["goal_error"] < 0.01 and quiet(cap.err) == ""
    # the plan's own JSON (one waypoint for hmnhs) is a drivable path file
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(plan))
    assert main(["sim", str(same_world), "--path", str(f), "-o", str(tmp_path)]) == 0
    assert "reached" in capsys.readouterr().out


def test_execute_path_takes_a_single_waypoint(same_world):
    r = execute_path(load_world(same_world), [(1.0, 1.0, 0.3)])
    assert r.status == "reached" and r.path_length == 0.0 and r.sim_time_s < 1.0
