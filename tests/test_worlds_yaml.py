"""The YAML world format (worlds/README.md): round trips and every error case of issue 2."""

import math

import numpy as np
import pytest
import shapely
import yaml

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds import bundled_world_path, bundled_worlds, load_world, parse_world, world_to_yaml
from mnhs_ompl.worlds.generate import BUNDLED, make_world

BASE = {
    "name": "t",
    "workspace": {"width": 5.0, "height": 4.0, "resolution": 0.05},
    "robot": {"radius": 0.2, "clearance": 0.05},
    "start": [0.5, 0.5],
    "goal": [4.5, 3.5, 1.0],
    "obstacles": [{"type": "box", "center": [2.5, 2.0], "size": [1.0, 0.5]}],
}


def _same_world(a, b):
    assert (a.name, a.description, a.width, a.height, a.resolution, a.origin) == (
        b.name,
        b.description,
        b.width,
        b.height,
        b.resolution,
        b.origin,
    )
    assert (a.start, a.goal, a.robot) == (b.start, b.goal, b.robot)
    assert len(a.obstacles) == len(b.obstacles)
    for p, q in zip(a.obstacles, b.obstacles):
        assert (p.kind, p.center, p.size, p.angle, p.radius, p.points, p.height) == (
            q.kind,
            q.center,
            q.size,
            q.angle,
            q.radius,
            q.points,
            q.height,
        )
        assert shapely.equals_exact(p.geometry, q.geometry, tolerance=1e-12)


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_files_round_trip_and_match_their_generator(name):
    w = load_world(name)
    assert name in bundled_worlds()
    again = parse_world(yaml.safe_load(world_to_yaml(w)), w.source)
    _same_world(w, again)
    # the bundled file is what the generator makes (python -m mnhs_ompl.worlds.generate worlds)
    gen = make_world(name)
    gen.source = w.source
    _same_world(w, gen)


def test_round_trip_of_every_obstacle_kind_and_robot_shape(tmp_path):
    data = {
        "name": "kinds",
        "description": "every kind",
        "workspace": {"width": 6.0, "height": 3.0, "resolution": 0.1, "origin": [-1.0, 2.0]},
        "robot": {"radius": 0.1, "clearance": 0.02, "length": 0.5, "width": 0.3, "height": 0.2},
        "start": {"x": -0.5, "y": 2.5, "yaw": -math.pi / 2},
        "goal": [4.5, 4.5],
        "obstacles": [
            {"type": "box", "center": [1.0, 3.0], "size": [0.8, 0.3], "angle": 0.7, "height": 0.4},
            {"type": "box", "center": [2.0, 3.5], "size": [0.2, 0.2]},
            {"type": "circle", "center": [3.0, 3.0], "radius": 0.35, "height": 2.0},
            {"type": "polygon", "points": [[0, 4], [1, 4], [1, 4.2], [0.2, 4.2], [0.2, 4.8], [0, 4.8]]},
        ],
    }
    w = parse_world(data, "kinds.yaml")
    assert w.robot.is_rectangle and w.robot.inflation == pytest.approx(math.hypot(0.5, 0.3) / 2 + 0.02)
    assert w.start.yaw == pytest.approx(-math.pi / 2) and w.goal.yaw == 0.0
    assert [o.height for o in w.obstacles] == [0.4, 1.0, 2.0, 1.0]
    assert not w.obstacles[3].is_convex and w.obstacles[0].is_convex
    p = tmp_path / "kinds.yaml"
    p.write_text(world_to_yaml(w))
    again = load_world(p)
    w.source = again.source
    _same_world(w, again)
    assert np.array_equal(w.occupancy, again.occupancy)
    assert np.array_equal(w.cspace.blocked, again.cspace.blocked)


def test_defaults():
    d = {"workspace": {"width": 2, "height": 1, "resolution": 0.5}, "start": [0, 0], "goal": [2, 1]}
    w = parse_world(d, "d.yaml")
    assert (w.name, w.origin, w.obstacles, w.kind, w.walled) == ("d", (0.0, 0.0), (), "vector", True)
    assert (w.robot.radius, w.robot.clearance, w.robot.height, w.robot.length) == (0.25, 0.0, 0.15, None)
    assert (w.nx, w.ny) == (4, 2)


def _expect_error(path_or_data, field, value, tmp_path=None, match=None):
    if isinstance(path_or_data, dict):
        with pytest.raises(WorldError) as ei:
            parse_world(path_or_data, "w.yaml")
        file = "w.yaml"
    else:
        with pytest.raises(WorldError) as ei:
            load_world(path_or_data)
        file = str(path_or_data)
    e = ei.value
    assert e.file == file
    assert e.field == field
    assert e.value == value
    msg = str(e)
    assert file in msg and (field is None or f"'{field}'" in msg) and repr(value)[:60] in msg
    assert "\n" not in msg
    if match:
        assert match in msg
    return e


def _with(path, value):
    d = yaml.safe_load(yaml.safe_dump(BASE))
    keys = path.split(".")
    cur = d
    for k in keys[:-1]:
        cur = cur[int(k)] if isinstance(cur, list) else cur[k]
    if value is KeyError:
        del cur[keys[-1]]
    else:
        cur[keys[-1]] = value
    return d


BAD = [
    # (dotted path to change, new value, field in the error, value in the error)
    ("colour", "red", "colour", "red"),  # unknown top-level field
    ("robot.speed", 2, "robot.speed", 2),  # unknown robot field
    ("obstacles.0.colour", "red", "obstacles[0].colour", "red"),  # unknown obstacle field
    ("workspace.depth", 1, "workspace.depth", 1),
    ("workspace.resolution", "fine", "workspace.resolution", "fine"),  # wrong type
    ("workspace.resolution", True, "workspace.resolution", True),
    ("workspace.resolution", -0.05, "workspace.resolution", -0.05),  # negative resolution
    ("workspace.resolution", 0, "workspace.resolution", 0.0),
    ("workspace.width", 5.01, "workspace.width", 5.01),  # not whole cells
    ("workspace.origin", [0, "a"], "workspace.origin[1]", "a"),
    ("workspace", KeyError, "workspace", None),
    ("robot.radius", -1, "robot.radius", -1.0),
    ("robot", "big", "robot", "big"),
    ("start", [9.0, 0.5], "start", [9.0, 0.5]),  # outside
    ("goal", [4.5, -0.1], "goal", [4.5, -0.1]),
    ("start", "home", "start", "home"),
    ("start", {"x": 1, "z": 2}, "start.z", 2),
    ("goal", KeyError, "goal", None),
    ("obstacles", {"a": 1}, "obstacles", {"a": 1}),
    ("obstacles.0.type", "cone", "obstacles[0].type", "cone"),
    ("obstacles.0.center", "middle", "obstacles[0].center", "middle"),
    ("obstacles.0.size", [1.0, -0.5], "obstacles[0].size[1]", -0.5),
    ("obstacles.0.angle", "45deg", "obstacles[0].angle", "45deg"),
    ("obstacles.0.height", 0, "obstacles[0].height", 0.0),
    ("name", 7, "name", 7),
]


@pytest.mark.parametrize("change,value,field,shown", BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_every_bad_field_names_file_field_and_value(change, value, field, shown):
    _expect_error(_with(change, value), field, shown)


def test_bad_polygons():
    d = _with("obstacles", [{"type": "polygon", "points": [[0, 0], [1, 1], [1, 0], [0, 1]]}])
    _expect_error(d, "obstacles[0].points", [[0, 0], [1, 1], [1, 0], [0, 1]], match="simple polygon")
    d = _with("obstacles", [{"type": "polygon", "points": [[0, 0], [1, 1]]}])
    _expect_error(d, "obstacles[0].points", [[0, 0], [1, 1]])
    d = _with("obstacles", [{"type": "polygon", "points": [[0, 0], [1, "x"], [1, 0]]}])
    _expect_error(d, "obstacles[0].points[1][1]", "x")  # the coordinate itself is named
    d = _with("obstacles", [{"type": "circle", "center": [1, 1], "radius": 0.5, "size": [1, 1]}])
    _expect_error(d, "obstacles[0].size", [1, 1])


def test_file_level_errors(tmp_path):
    p = tmp_path / "malformed.yaml"
    p.write_text("name: x\nworkspace: {width: 5, height: 5\nresolution: 1}\n")
    _expect_error(p, "line 3", "resolution: 1}", match="malformed YAML")
    p = tmp_path / "list.yaml"
    p.write_text("- 1\n- 2\n")
    _expect_error(p, None, [1, 2], match="expected a mapping")
    p = tmp_path / "empty.yaml"
    p.write_text("")
    _expect_error(p, None, None, match="expected a mapping")
    p = tmp_path / "binary.yaml"
    p.write_bytes(bytes(range(128, 256)))
    _expect_error(p, None, str(p), match="UTF-8")
    _expect_error(tmp_path / "missing.yaml", None, str(tmp_path / "missing.yaml"), match="not found")
    _expect_error(tmp_path, None, str(tmp_path), match="directory")
    with pytest.raises(WorldError, match="no bundled world"):
        load_world("no_such_world")
    p = tmp_path / "world.txt"
    p.write_text("x")
    _expect_error(p, None, ".txt", match="unknown world file type")


def test_start_or_goal_in_an_obstacle_is_not_a_load_error():
    d = _with("start", [2.5, 2.0])  # the centre of the box
    w = parse_world(d, "w.yaml")
    assert not w.cspace.is_free_point(w.start.x, w.start.y)
    assert w.cspace.is_free_point(w.goal.x - 0.5, w.goal.y - 0.5)


def test_bundled_world_path_and_scales():
    for name in bundled_worlds():
        assert bundled_world_path(name).is_file()
        w = load_world(name)
        assert w.resolution == 0.05 and 0.2 <= w.robot.radius <= 0.3
        assert (w.nx, w.ny) == ((100, 100) if name == "small" else (1000, 1000))


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    # YAML 1.1 (PyYAML) reads ``5e-2`` as a string; a world file means the number
    text = bundled_world_path("free").read_text().replace("resolution: 0.05", "resolution: 5e-2")
    text = text.replace("width: 50.0", "width: 5E1")
    p = tmp_path / "exp.yaml"
    p.write_text(text)
    w = load_world(p)
    assert w.resolution == pytest.approx(0.05) and w.width == pytest.approx(50.0)
    # a quoted exponent stays a string and is refused, naming the field
    p.write_text(text.replace("resolution: 5e-2", "resolution: '5e-2'"))
    _expect_error(p, "workspace.resolution", "5e-2", match="expected a number")
