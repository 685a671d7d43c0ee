"""Issue 15: every numeric field of every world format is bounded (finite, a sensible range, the cell caps
of ``worlds.fields``), so a hostile number is a one-line ``WorldError`` naming the file, the field and the
value, never an OverflowError, a RecursionError or gigabytes of allocation."""
from __future__ import annotations

import copy
import time

import numpy as np
import pytest
import yaml
from PIL import Image

from mnhs_ompl.cli import main
from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.fields import MAX_CELLS, MAX_CELLS_PER_SIDE, MAX_COORD
from mnhs_ompl.worlds.raster import border_band, dilate_cells

BASE = {
    "name": "t",
    "workspace": {"width": 5.0, "height": 4.0, "resolution": 0.05, "origin": [0.0, 0.0]},
    "robot": {"radius": 0.2, "clearance": 0.05, "height": 0.15},
    "start": [0.5, 0.5],
    "goal": [4.5, 3.5, 1.0],
    "obstacles": [
        {"type": "box", "center": [2.5, 2.0], "size": [1.0, 0.5], "angle": 0.3, "height": 0.5},
        {"type": "circle", "center": [1.0, 3.0], "radius": 0.3},
        {"type": "polygon", "points": [[3.5, 0.5], [4.5, 0.5], [4.0, 1.5]]},
    ],
}

HUGE = 1e308


def _set(data, path, value):
    d = data
    keys = path.replace("]", "").replace("[", ".").split(".")
    for k in keys[:-1]:
        d = d[int(k)] if k.isdigit() else d[k]
    last = keys[-1]
    if last.isdigit():
        d[int(last)] = value
    else:
        d[last] = value


# (field path to mutate, value, field named by the error)
CASES = [
    ("workspace.resolution", 1e-320, "workspace.resolution"),
    ("workspace.resolution", 1e-7, "workspace.resolution"),
    ("workspace.resolution", 5e3, "workspace.resolution"),
    ("workspace.width", HUGE, "workspace.width"),
    ("workspace.height", HUGE, "workspace.height"),
    ("workspace.width", 10**400, "workspace.width"),  # a YAML integer too large for a float
    ("workspace.width", 2000.0, "workspace.width"),  # 40000 cells per side
    ("workspace.origin[0]", HUGE, "workspace.origin[0]"),
    ("workspace.origin[1]", -HUGE, "workspace.origin[1]"),
    ("robot.radius", HUGE, "robot.radius"),
    ("robot.clearance", HUGE, "robot.clearance"),
    ("robot.height", HUGE, "robot.height"),
    ("start[0]", HUGE, "start[0]"),
    ("goal[2]", HUGE, "goal[2]"),
    ("obstacles[0].center[0]", HUGE, "obstacles[0].center[0]"),
    ("obstacles[0].size[0]", HUGE, "obstacles[0].size[0]"),
    ("obstacles[0].angle", HUGE, "obstacles[0].angle"),
    ("obstacles[0].height", HUGE, "obstacles[0].height"),
    ("obstacles[1].radius", HUGE, "obstacles[1].radius"),
    ("obstacles[1].center[1]", -HUGE, "obstacles[1].center[1]"),
    ("obstacles[2].points[1][0]", HUGE, "obstacles[2].points[1][0]"),
    ("obstacles[2].points[1][1]", float("nan"), "obstacles[2].points[1][1]"),
    ("obstacles[2].points[2][0]", 10**400, "obstacles[2].points[2][0]"),
]


@pytest.mark.parametrize("path,value,field", CASES, ids=[f"{c[0]}={c[1]!r:.12}" for c in CASES])
def test_hostile_numbers_name_the_field(tmp_path, path, value, field):
    data = copy.deepcopy(BASE)
    _set(data, path, value)
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError) as ei:
        load_world(f)
    e = ei.value
    assert (e.file, e.field) == (str(f), field), str(e)
    assert "\n" not in str(e)


def test_the_bounds_allow_their_limits(tmp_path):
    data = copy.deepcopy(BASE)
    data["workspace"] = {"width": 10.0, "height": 10.0, "resolution": 1.0, "origin": [MAX_COORD - 10, -MAX_COORD]}
    data["start"] = [MAX_COORD - 7.5, -MAX_COORD + 2.5]
    data["goal"] = [MAX_COORD - 2.5, -MAX_COORD + 7.5]
    data["robot"] = {"radius": 0.2}
    data["obstacles"] = [{"type": "circle", "center": [-MAX_COORD, MAX_COORD], "radius": 1.0}]
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    w = load_world(f)
    assert w.cspace.is_free_point(*w.start.xy) and w.cspace.is_free_point(*w.goal.xy)


def test_total_cell_cap(tmp_path):
    n = int(np.ceil(np.sqrt(MAX_CELLS))) + 1
    assert n <= MAX_CELLS_PER_SIDE  # the total cap is the one that fires
    data = copy.deepcopy(BASE)
    data["workspace"] = {"width": float(n), "height": float(n), "resolution": 1.0}
    data["obstacles"] = []
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError, match="in all is not supported") as ei:
        load_world(f)
    assert ei.value.field == "workspace"


def test_a_robot_larger_than_the_map_is_cheap_to_rasterise():
    blocked = np.zeros((50, 60), dtype=bool)
    blocked[10, 10] = True
    t0 = time.process_time()
    out = dilate_cells(blocked, 1e12)  # offsets are clipped to the grid, not looped over
    assert out.all()
    assert border_band((50, 60), 1e12).all()
    assert time.process_time() - t0 < 5.0  # generous: the unclipped loop would run for days


def test_robot_at_the_coordinate_bound_reports_an_endpoint_in_collision(tmp_path):
    data = copy.deepcopy(BASE)
    data["robot"] = {"radius": MAX_COORD}
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    w = load_world(f)
    assert w.cspace.blocked.all()


def test_yaml_nested_5000_deep_is_one_line(tmp_path, capsys):
    f = tmp_path / "deep.yaml"
    f.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(WorldError, match="nested too deeply"):
        load_world(f)
    assert main(["plan", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nested too deeply" in err and str(f) in err


def test_yaml_alias_bomb_error_message_stays_small(tmp_path):
    # nine levels of nine aliases: 387 million leaves if the message printed the value in full
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    lines += ["workspace: *l9"]
    f = tmp_path / "bomb.yaml"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(WorldError) as ei:
        load_world(f)
    assert len(str(ei.value)) < 400


# ---------------------------------------------------------------- ROS map_server
def _ros(tmp_path, **keys):
    Image.fromarray(np.full((8, 8), 255, np.uint8), "L").save(tmp_path / "map.pgm")
    data = {"image": "map.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0]}
    data.update(keys)
    data = {k: v for k, v in data.items() if v is not KeyError}
    y = tmp_path / "map.yaml"
    y.write_text(yaml.safe_dump(data))
    return y


ROS_CASES = [
    (dict(origin=[HUGE, 0.0, 0.0]), "origin[0]"),
    (dict(origin=[0.0, -HUGE, 0.0]), "origin[1]"),
    (dict(origin=[0.0, 0.0, HUGE]), "origin[2]"),
    (dict(resolution=-0.05), "resolution"),
    (dict(resolution=1e-320), "resolution"),
    (dict(resolution=HUGE), "resolution"),
    (dict(resolution=0), "resolution"),
    (dict(occupied_thresh=1.01), "occupied_thresh"),
    (dict(occupied_thresh=-0.5), "occupied_thresh"),
    (dict(free_thresh=-0.1), "free_thresh"),
    (dict(free_thresh=2), "free_thresh"),
    (dict(image=None), "image"),
    (dict(image="missing.png"), "image"),
    (dict(image=""), "image"),
    (dict(robot={"radius": HUGE}), "robot.radius"),
    (dict(start=[HUGE, 0.1]), "start[0]"),
]


@pytest.mark.parametrize("keys,field", ROS_CASES, ids=[c[1] + "=" + repr(c[0])[:30] for c in ROS_CASES])
def test_ros_map_fields_are_bounded(tmp_path, keys, field, capsys):
    y = _ros(tmp_path, **keys)
    with pytest.raises(WorldError) as ei:
        load_world(y)
    assert (ei.value.file, ei.value.field) == (str(y), field), str(ei.value)
    for cmd in (["show", str(y), "-o", str(tmp_path / "x.png")], ["plan", str(y)]):
        assert main(cmd) == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_ros_map_far_from_the_origin_plans_and_draws(tmp_path, capsys):
    y = _ros(tmp_path, origin=[MAX_COORD - 1.0, -MAX_COORD, 0.0], robot={"radius": 0.1})
    w = load_world(y)
    assert w.cspace.is_free_point(*w.start.xy) and w.cspace.is_free_point(*w.goal.xy)
    assert main(["plan", str(y), "--planner", "astar"]) == 0
    assert main(["show", str(y), "-o", str(tmp_path / "far.png")]) == 0
    assert "collision" not in capsys.readouterr().out


# ---------------------------------------------------------------- images
def test_huge_image_headers_are_refused_before_decoding(tmp_path):
    wide = tmp_path / "wide.pgm"
    wide.write_bytes(f"P5\n{MAX_CELLS_PER_SIDE + 1} 2\n255\n".encode())  # no pixel data at all
    big = tmp_path / "big.pgm"
    big.write_bytes(b"P5\n9000 9000\n255\n")
    with pytest.raises(WorldError, match="per side"):
        load_world(wide)
    with pytest.raises(WorldError, match="in all"):
        load_world(big)


@pytest.mark.parametrize("header", [b"P5\n0 0\n255\n", b"P5\n-3 4\n255\n", b"P5\n4 4\n0\n", b"P5\n4 4\n70000\n",
                                    b"P5\n4 4\n255\n\x00\x01"])
def test_malformed_pgm_is_a_world_error(tmp_path, header):
    f = tmp_path / "bad.pgm"
    f.write_bytes(header)
    with pytest.raises(WorldError) as ei:
        load_world(f)
    assert ei.value.field == "image" and "\n" not in str(ei.value)


def test_16_bit_palette_and_bilevel_images_load(tmp_path):
    g16 = tmp_path / "g16.png"
    a = np.full((12, 12), 60000, np.uint16)
    a[4:8, 4:8] = 100
    Image.fromarray(a).save(g16)
    pal = tmp_path / "pal.png"
    Image.fromarray(np.where(np.arange(144).reshape(12, 12) % 12 == 6, 0, 255).astype(np.uint8)).convert(
        "P").save(pal)
    bw = tmp_path / "bw.png"
    Image.new("1", (12, 12), 1).save(bw)
    w16 = load_world(g16, )
    assert w16.occupancy.sum() == 16 and w16.occupancy[4:8, 4:8].all()
    assert load_world(pal).occupancy[:, 6].all() and load_world(pal).occupancy.sum() == 12
    assert not load_world(bw).occupancy.any()


def test_image_loader_resolution_and_origin_arguments_are_bounded(tmp_path):
    from mnhs_ompl.worlds.image_world import load_image_world

    f = tmp_path / "free.png"
    Image.new("L", (10, 10), 255).save(f)
    for res in (1e-320, HUGE, float("inf"), -1.0):
        with pytest.raises(WorldError) as ei:
            load_image_world(f, resolution=res)
        assert ei.value.field == "resolution"
    with pytest.raises(WorldError) as ei:
        load_image_world(f, origin=(HUGE, 0.0))
    assert ei.value.field == "origin[0]"


# ---------------------------------------------------------------- Moving AI
@pytest.mark.parametrize("text,field", [
    ("type octile\nheight 9000\nwidth 9000\nmap\n", "height x width"),
    (f"type octile\nheight 2\nwidth {MAX_CELLS_PER_SIDE + 1}\nmap\n", "width"),
    ("type octile\nheight 99999999999999999999999\nwidth 2\nmap\n", "height"),
    ("type octile\nheight 2.5\nwidth 2\nmap\n..\n..\n", "height"),
    ("type octile\nheight 2\nwidth 0x2\nmap\n..\n..\n", "width"),
    ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "height"),
    ("type octile\nheight 2\nwidth 2\nmap\n...\n..\n", "line 5"),
])
def test_moving_ai_headers_are_bounded(tmp_path, text, field):
    f = tmp_path / "m.map"
    f.write_text(text)
    with pytest.raises(WorldError) as ei:
        load_world(f)
    assert ei.value.field == field, str(ei.value)


# ---------------------------------------------------------------- found by tests/test_cli_fuzz.py
def test_an_obstacle_type_that_is_a_mapping_is_a_field_error(tmp_path):
    data = copy.deepcopy(BASE)
    data["obstacles"][0]["type"] = {"x": 1}
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError) as ei:
        load_world(f)
    assert ei.value.field == "obstacles[0].type"


def test_a_nul_character_in_yaml_is_one_line_naming_the_line(tmp_path, capsys):
    f = tmp_path / "nul.yaml"
    f.write_text("workspace: {width: 5, height: 5,\x00 resolution: 0.05}\n")
    with pytest.raises(WorldError) as ei:
        load_world(f)
    assert ei.value.field == "line 1" and "\n" not in str(ei.value)
    assert main(["plan", str(f)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_campaign_upper_bounds_name_the_field():
    from mnhs_ompl.bench.campaign import parse_campaign
    from mnhs_ompl.errors import CampaignError

    base = {"worlds": ["small"], "planners": ["astar"]}
    for key, value, match in (("time_limit", 1e9, "at most"), ("runs", 10**9, "<="), ("seed", 2**32, "<="),
                              ("seed", 2**32 - 1 + 0, None), ("memory_mb", 1e300, "at most")):
        if match is None:
            parse_campaign({**base, key: value})  # the largest seed of a one-task campaign
            continue
        with pytest.raises(CampaignError, match=match) as ei:
            parse_campaign({**base, key: value})
        assert ei.value.field == key
    with pytest.raises(CampaignError, match="above") as ei:  # task 1 would use seed 2**32
        parse_campaign({**base, "planners": ["astar", "hmnhs"], "seed": 2**32 - 1})
    assert ei.value.field == "seed"


# ---------------------------------------------------------------- files that are not regular files
def _small_ros(tmp_path, image: str):
    (tmp_path / "r.yaml").write_text(f"image: {image}\nresolution: 0.1\norigin: [0, 0, 0]\n")
    return tmp_path / "r.yaml"


@pytest.mark.parametrize("kind", ["world.yaml", "world.map", "world.map.scen", "world.png", "ros image"])
def test_a_fifo_is_refused_not_read_forever(tmp_path, capsys, kind):
    """Reading a FIFO blocks until a writer comes: a world, image, map or scenario that is a pipe, a
    socket or a device is one line, at once."""
    import os

    if kind == "ros image":
        os.mkfifo(tmp_path / "m.pgm")
        f = _small_ros(tmp_path, "m.pgm")
    else:
        f = tmp_path / kind
        os.mkfifo(f)
    with pytest.raises(WorldError, match="not a regular file"):
        load_world(f)
    assert main(["plan", str(f), "--planner", "astar"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a regular file" in err


def test_a_fifo_campaign_and_path_file_are_refused(tmp_path, capsys):
    import os

    os.mkfifo(tmp_path / "c.yaml")
    os.mkfifo(tmp_path / "p.json")
    assert main(["bench", "--campaign", str(tmp_path / "c.yaml"), "-o", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert main(["sim", "small", "--path", str(tmp_path / "p.json"), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a regular file" in err


# ---------------------------------------------------------------- how much a YAML world may hold
def test_too_many_obstacles_is_one_line_before_any_geometry(tmp_path):
    from mnhs_ompl.worlds.fields import MAX_OBSTACLES

    data = copy.deepcopy(BASE)
    data["obstacles"] = [{"type": "circle", "center": [1.0, 1.0], "radius": 0.1}] * (MAX_OBSTACLES + 1)
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))  # aliases: a small file
    t0 = time.process_time()
    with pytest.raises(WorldError, match="obstacles is not supported") as ei:
        load_world(f)
    assert ei.value.field == "obstacles" and str(MAX_OBSTACLES + 1) in str(ei.value)
    assert time.process_time() - t0 < 5  # refused before the shapely geometry (~1 ms an obstacle)
    data["obstacles"] = data["obstacles"][:MAX_OBSTACLES // 100]
    f.write_text(yaml.safe_dump(data))
    assert len(load_world(f).obstacles) == MAX_OBSTACLES // 100


def test_too_many_polygon_points_is_one_line(tmp_path):
    import math

    from mnhs_ompl.worlds.fields import MAX_POLYGON_POINTS

    n = MAX_POLYGON_POINTS // 2 + 1
    ring = [[2.5 + math.cos(t * 6.2 / n), 2.0 + math.sin(t * 6.2 / n)] for t in range(n)]
    data = copy.deepcopy(BASE)
    data["obstacles"] = [{"type": "polygon", "points": ring}, {"type": "polygon", "points": ring}]
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError, match="polygon points in all is not supported"):
        load_world(f)


def test_a_yaml_file_above_the_size_cap_is_refused_unread(tmp_path, monkeypatch):
    import mnhs_ompl.yamlio as yamlio

    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(BASE) + "#" * 4096 + "\n")
    monkeypatch.setattr(yamlio, "MAX_YAML_BYTES", 4096)
    with pytest.raises(WorldError, match="larger than"):
        load_world(f)


def test_a_workspace_far_from_the_origin_names_its_bounds_exactly(tmp_path):
    # :g printed [1e+06, 1e+06] x [1e+06, 1e+06] for a 5 m workspace at 10^6
    data = copy.deepcopy(BASE)
    data["workspace"]["origin"] = [1e6, 2e6]
    f = tmp_path / "w.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError, match=r"outside the workspace \[1000000, 1000005\] x \[2000000, 2000004\]"):
        load_world(f)


@pytest.mark.parametrize("text,line", [("a: b\x00c\n", 1), ("name: \u00e9\u00e9\u00e9\nb: \x07\n", 2),
                                       ("a: [1,\n", 2)])
def test_malformed_yaml_names_its_line(tmp_path, text, line):
    f = tmp_path / "w.yaml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(WorldError, match="malformed YAML") as ei:
        load_world(f)
    assert ei.value.field == f"line {line}" and "\n" not in str(ei.value)


@pytest.mark.parametrize("option, value", [("--alpha", "4097"), ("--alpha", "2147483648"), ("--beta", "100001"),
                                           ("--chunk", "65537"), ("--chunk", str(2**31))])
@pytest.mark.parametrize("planner", ["hmnhs", "mnhs"])
def test_huge_search_settings_are_one_line(option, value, planner, capsys, tmp_path):
    """--alpha 2^31 ran for ever under a 2 s limit, --chunk 10^5 asked for 37 GiB: bounded and named."""
    assert main(["plan", "small", "--planner", planner, option, value, "--time-limit", "1", "-o",
                 str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and value in err[0], err


def test_a_chunk_larger_than_the_map_plans_as_one_chunk():
    from mnhs_ompl.cells.components import component_map
    from mnhs_ompl.hierarchy import HMNHSParams, hmnhs
    world = load_world("small")
    grid = world.cspace
    side = max(grid.blocked.shape)
    assert component_map(grid, 1 << 16, cache=False).chunk == side
    s, g = grid.to_units(*world.start.xy), grid.to_units(*world.goal.xy)
    big = hmnhs(grid, s, g, HMNHSParams(chunk=1 << 16))
    whole = hmnhs(grid, s, g, HMNHSParams(chunk=side))
    assert big.certain and whole.certain and abs(big.length - whole.length) < 1e-9
