"""The controller knows the room along the path (issue 15): a plan that is valid with millimetres to
spare is driven without contact, and ``mnhs sim`` says before driving when the margin is below the
controller's tracking error. The corridor world is written here: 0.44 m wide for a robot 0.40 m across.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from mnhs_ompl.cli import main
from mnhs_ompl.planning import plan_world
from mnhs_ompl.worlds import load_world
from sim.controller import TRACKING_ERROR, FollowerParams, PathFollower
from sim.margin import margin_profile, margin_warning
from sim.execution import execute_path
from quiet import quiet


def corridor(tmp_path, width: float = 0.44, start_y: float = 0.6, goal_y: float = 2.4,
             clearance: float = 0.0) -> str:
    """A 6 x 3 m arena with a straight corridor of ``width`` from x = 1.5 to 4.5 (centre line y = 1.5);
    start and goal off the centre line, so the shortest path enters and leaves at an angle and hugs
    the corridor's corners."""
    lo, hi = 1.5 - width / 2, 1.5 + width / 2
    w = {"name": f"corridor{width:g}", "workspace": {"width": 6.0, "height": 3.0, "resolution": 0.02},
         "robot": {"radius": 0.2, "clearance": clearance, "height": 0.15},
         "start": [0.5, start_y, 0.0], "goal": [5.5, goal_y, 0.0],
         "obstacles": [{"type": "box", "center": [3.0, lo / 2], "size": [3.0, lo]},
                       {"type": "box", "center": [3.0, (hi + 3.0) / 2], "size": [3.0, 3.0 - hi]}]}
    p = tmp_path / f"corridor{width:g}-{start_y:g}-{goal_y:g}.yaml"
    p.write_text(yaml.safe_dump(w))
    return str(p)


def test_margin_profile_is_the_distance_to_the_obstacles_minus_the_body(tmp_path):
    p = tmp_path / "box.yaml"
    p.write_text(yaml.safe_dump({"workspace": {"width": 5, "height": 5, "resolution": 0.05},
                                 "robot": {"radius": 0.25}, "start": [1, 1.5], "goal": [4, 1.5],
                                 "obstacles": [{"type": "box", "center": [2.5, 2.5], "size": [1, 1]}]}))
    world = load_world(p)
    wps = [(1.0, 1.5), (4.0, 1.5)]  # 0.5 m below the box, 1 m or more from the walls
    prof = margin_profile(world, wps, body_radius=0.25, step=0.05)
    assert prof.s[0] == 0.0 and prof.s[-1] == pytest.approx(3.0)
    assert prof.margin[0] == pytest.approx(min(math.hypot(1.0, 0.5), 1.0) - 0.25)
    k = int(np.argmin(np.abs(prof.xy[:, 0] - 2.5)))
    assert prof.margin[k] == pytest.approx(0.25)
    assert prof.least == pytest.approx(0.25) and prof.where[1] == pytest.approx(1.5)
    assert margin_warning(world, wps) == ""
    near = [(1.0, 2.0 - 0.25 - 0.001), (4.0, 2.0 - 0.25 - 0.001)]  # 1 mm from the box
    assert margin_profile(world, near, 0.25).least == pytest.approx(0.001)
    assert "passes 1.0 mm from an obstacle" in margin_warning(world, near)
    bad = [(1.0, 2.5), (4.0, 2.5)]  # through the box
    assert margin_profile(world, bad, 0.25).least == pytest.approx(-0.25)
    assert "overlaps an obstacle by 250.0 mm" in margin_warning(world, bad)


def test_follower_tightens_stops_and_turns_only_where_the_margin_is_small():
    wps = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0)]  # two 90-degree corners: stop points
    s = np.linspace(0.0, 3.0, 301)
    m = np.where(np.abs(s - 1.0) < 0.2, 0.002, 0.2)  # tight around the first corner only
    P = FollowerParams()
    f = PathFollower(wps, params=P, margin=(s, m))
    assert f.stops == [1, 2, 3]
    stop1, head1 = f.tolerances[0]
    assert stop1 == pytest.approx(0.001 if 0.001 > P.min_stop_tolerance else P.min_stop_tolerance)
    assert head1 < P.heading_tolerance and head1 >= P.min_heading_tolerance
    assert f.tolerances[1] == (P.stop_tolerance, P.heading_tolerance)  # plenty of room at the second
    assert f.least_margin(0.0, 3.0) == pytest.approx(0.002)
    plain = PathFollower(wps, params=P)
    assert all(v == (P.stop_tolerance, P.heading_tolerance) for v in plain.tolerances.values())
    assert plain.least_margin(0.0, 3.0) == math.inf


@pytest.fixture(scope="module")
def tight_corridor(tmp_path_factory):
    path = corridor(tmp_path_factory.mktemp("corridor"))
    world = load_world(path)
    out = plan_world(world, "hmnhs", time_limit=60)
    assert out.status == "exact", out
    return path, world, out.waypoints


def test_a_plan_with_millimetres_to_spare_is_driven_without_contact(tight_corridor):
    _path, world, wps = tight_corridor
    margin = margin_profile(world, wps, world.robot.radius).least
    assert 0.0 < margin < 0.005  # valid, with only millimetres to spare
    report = execute_path(world, wps)
    assert report.status == "reached" and report.contacts == 0, report.summary()
    assert report.path_margin == pytest.approx(margin)
    assert report.min_clearance > 0.0


def test_the_controller_without_margins_touches_in_that_corridor(tight_corridor):
    """The case is real: with tightening switched off the robot touches the corridor's corner."""
    _path, world, wps = tight_corridor
    report = execute_path(world, wps, params=FollowerParams(tight_margin=0.0))
    assert report.contacts > 0 and report.status == "collision"


def test_mnhs_sim_warns_before_driving_when_the_margin_is_below_the_tracking_error(tight_corridor, tmp_path,
                                                                                 capsys):
    path, world, _ = tight_corridor
    code = main(["sim", path, "--json", "-o", str(tmp_path), "--time-limit", "60"])
    cap = capsys.readouterr()
    err = quiet(cap.err)
    report = json.loads(cap.out)
    assert report["contacts"] == 0 and code == 0
    if report["path_margin"] < TRACKING_ERROR:
        (line,) = err.strip().splitlines()
        assert line.startswith("mnhs sim: warning: the body (radius 0.2 m) passes ")
        assert f"{report['path_margin'] * 1e3:.1f} mm" in line and "tracking error" in line
    else:
        assert err == ""


@pytest.mark.parametrize("width,start_y,goal_y", [(0.44, 2.4, 0.6), (0.46, 0.6, 2.4), (0.5, 1.5, 1.5)])
def test_neighbouring_corridors(tmp_path, capsys, width, start_y, goal_y):
    """Mirrored entry, a little wider, and straight through: no contact; no warning where there is room."""
    path = corridor(tmp_path, width, start_y, goal_y)
    code = main(["sim", path, "--json", "-o", str(tmp_path), "--time-limit", "60"])
    cap = capsys.readouterr()
    report = json.loads(cap.out)
    assert report["plan"]["status"] == "exact"
    assert report["contacts"] == 0 and report["status"] == "reached" and code == 0, report
    assert report["path_margin"] > 0
    assert (quiet(cap.err) != "") == (report["path_margin"] < TRACKING_ERROR), cap.err
