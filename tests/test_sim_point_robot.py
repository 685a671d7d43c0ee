"""``mnhs sim`` on point robots (issue 15): Moving AI worlds (``.map`` and ``.map.scen``) and robots of
radius 0 are driven as the default body, planned for that body, without contact."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import yaml

from mnhs_ompl.cli import main
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.model import Robot
from sim.body import DEFAULT_BODY, body_radius, driven_world
from sim.margin import margin_warning
from movingai_data import BUNDLED_SCEN
from quiet import quiet

#: a short query of the shipped scenario (8.2 cells)
SHORT_QUERY = 33


def _sim(capsys, *args):
    code = main(["sim", *map(str, args), "--json", "--time-limit", "60"])
    cap = capsys.readouterr()
    return code, json.loads(cap.out), quiet(cap.err)


def test_a_moving_ai_scenario_is_driven_as_the_default_body(tmp_path, capsys):
    code, report, err = _sim(capsys, BUNDLED_SCEN, "--query", SHORT_QUERY, "-o", tmp_path)
    assert report["plan"]["status"] == "exact"
    assert "default body, a disc of radius 0.25 m" in report["plan"]["body"]
    assert report["status"] == "reached" and report["contacts"] == 0 and code == 0, report
    assert report["path_margin"] >= DEFAULT_BODY.clearance - 0.2  # planned for the body (0.2 m raster)
    assert err == ""


def _tiny_map(tmp_path, rows):
    h, w = len(rows), len(rows[0])
    p = tmp_path / "tiny.map"
    p.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n")
    return p


def test_a_moving_ai_map_with_one_cell_corridors(tmp_path, capsys):
    """A wall with a one-cell gap: the body (0.5 m across, 1 m cells) fits through; the C-space is refined
    so that the gap stays open for its inflation."""
    rows = ["." * 10 for _ in range(7)]
    rows[3] = "@@@@@.@@@@"
    mp = _tiny_map(tmp_path, rows)
    world, note = driven_world(load_world(mp))
    assert world.resolution == pytest.approx(0.2) and "resolution 0.2 m" in note
    assert world.robot == DEFAULT_BODY
    assert world.grid_blocked.shape == (35, 50) and world.grid_blocked.sum() == 25 * 9
    (tmp_path / "tiny.map.scen").write_text("version 1\n0\ttiny.map\t10\t7\t1\t1\t8\t5\t9.0\n")
    code, report, err = _sim(capsys, tmp_path / "tiny.map.scen", "-o", tmp_path)
    assert report["plan"]["status"] == "exact"
    assert report["status"] == "reached" and report["contacts"] == 0 and code == 0, report
    xs = np.array([w[:2] for w in report["waypoints"]])
    assert np.any(np.abs(xs[:, 0] - 5.5) < 0.11)  # through the gap, whose centre is x = 5.5


def test_a_yaml_robot_of_radius_zero(tmp_path, capsys):
    p = tmp_path / "point.yaml"
    p.write_text(yaml.safe_dump({"name": "point", "workspace": {"width": 4, "height": 3, "resolution": 0.05},
                                 "robot": {"radius": 0.0}, "start": [0.5, 0.5], "goal": [3.5, 2.5],
                                 "obstacles": [{"type": "box", "center": [2.0, 1.5], "size": [0.4, 1.6]}]}))
    code, report, err = _sim(capsys, p, "-o", tmp_path)
    assert "default body" in report["plan"]["body"]
    assert report["status"] == "reached" and report["contacts"] == 0 and code == 0, report
    assert report["path_margin"] >= DEFAULT_BODY.clearance - 0.05
    assert err == ""


def test_a_point_agents_own_path_is_reported_before_driving(tmp_path, capsys):
    """A path planned for the point (it grazes the box) driven with the default body: said up front."""
    world = load_world("small")
    point = dataclasses.replace(world, robot=Robot(radius=0.0))
    wps = [(0.5, 0.9), (2.0, 1.2), (4.0, 1.0)]  # along the top of the box centred (1.5, 1.5)
    msg = margin_warning(point, wps)
    assert msg.startswith("the body (radius 0.25 m) overlaps an obstacle by ")


def test_body_of_other_robots():
    world = load_world("small")
    assert driven_world(world) == (world, "")
    rect = dataclasses.replace(world, robot=Robot(radius=0.0, length=0.6, width=0.4))
    assert driven_world(rect)[0] is rect and body_radius(rect) == pytest.approx(0.5 * np.hypot(0.6, 0.4))
