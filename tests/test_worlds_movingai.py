"""Moving AI maps and scenarios (issue 2): parsing, frame conventions, errors, the benchmark maps (one
shipped in tests/data)."""

import math

import numpy as np
import pytest

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.movingai import (
    Query,
    load_movingai_scenario_world,
    load_movingai_world,
    read_map,
    read_scenario,
)
from movingai_data import map_file

MAP = """type octile
height 4
width 6
map
..@...
.T..G.
S...@.
@@..WO
"""
SCEN = (
    "version 1\n"
    + "\t".join("0 tiny.map 6 4 0 2 5 0 6.41421356".split())
    + "\n"
    + "\t".join("1 tiny.map 6 4 1 0 3 3 3.82842712".split())
    + "\n"
)


@pytest.fixture
def tiny(tmp_path):
    (tmp_path / "tiny.map").write_text(MAP)
    return tmp_path / "tiny.map"


def test_map_parsing_no_flip(tiny):
    b = read_map(tiny)
    rows = MAP.splitlines()[4:]
    assert b.shape == (4, 6)
    assert np.array_equal(b, np.array([[c not in ".GS" for c in r] for r in rows]))
    w = load_movingai_world(tiny)  # no scenario beside it: default endpoints
    assert (w.kind, w.resolution, w.origin, w.walled, w.nx, w.ny) == (
        "movingai",
        1.0,
        (0.0, 0.0),
        False,
        6,
        4,
    )
    assert (w.robot.radius, w.robot.clearance, w.robot.inflation) == (0.0, 0.0, 0.0)
    assert np.array_equal(w.occupancy, b) and np.array_equal(w.cspace.blocked, b)  # point agent: no inflation
    assert (w.start.x, w.start.y) == (0.5, 0.5)  # cell (0, 0), the first character of the first row
    assert (w.goal.x, w.goal.y) == (5.5, 2.5)  # nearest free cell to (6, 4): (5, 2)
    assert sum(o.size[0] * o.size[1] for o in w.obstacles) == b.sum()
    assert all(o.kind == "cells" for o in w.obstacles)


def test_scenario_queries_and_worlds(tiny):
    scen = tiny.with_name("tiny.map.scen")
    scen.write_text(SCEN)
    qs = read_scenario(scen)
    assert qs == [
        Query(0, "tiny.map", 6, 4, (0, 2), (5, 0), 6.41421356, 2),
        Query(1, "tiny.map", 6, 4, (1, 0), (3, 3), 3.82842712, 3),
    ]
    w = load_movingai_world(tiny)  # the scen beside the map gives query 0
    assert (w.start.x, w.start.y, w.goal.x, w.goal.y) == (0.5, 2.5, 5.5, 0.5)
    assert w.start.yaw == pytest.approx(math.atan2(-2, 5))
    w1 = load_world(scen, query=1)
    assert (w1.start.x, w1.start.y, w1.goal.x, w1.goal.y) == (1.5, 0.5, 3.5, 3.5)
    assert w1.source == str(scen) and w1.name == "tiny" and "query 1 of 2" in w1.description
    assert load_world(tiny, query=1).start == w1.start
    assert load_movingai_scenario_world(scen).start == w.start
    # the scenario may sit elsewhere only if the map is beside it; the map name may carry a folder
    sub = tiny.parent / "scens"
    sub.mkdir()
    (sub / "tiny.map").write_text(MAP)
    (sub / "x.scen").write_text(SCEN.replace("tiny.map", "maps/tiny.map"))
    assert load_movingai_scenario_world(sub / "x.scen", 1).goal == w1.goal


def _err(fn, *args, file, field, value=..., match=None, **kw):
    with pytest.raises(WorldError) as ei:
        fn(*args, **kw)
    e = ei.value
    assert (e.file, e.field) == (str(file), field), str(e)
    if value is not ...:
        assert e.value == value
    msg = str(e)
    assert str(file) in msg and (field is None or f"'{field}'" in msg) and "\n" not in msg
    if match:
        assert match in msg
    return e


@pytest.mark.parametrize(
    "text,field,value",
    [
        (MAP.replace("height 4\n", ""), "height", None),
        (MAP.replace("height 4", "height four"), "height", "four"),
        (MAP.replace("width 6", "width -6"), "width", -6),
        (MAP.replace("type octile", "kind octile"), "line 1", "kind octile"),
        (MAP.replace(".T..G.", ".T..G"), "line 6", ".T..G"),
        (MAP.replace("@@..WO\n", ""), "height", 4),
        (MAP + "......\n", "line 9", "......"),
        (MAP.replace("map\n", ""), "line 4", "..@..."),
        ("", "map", None),
        # a character outside the format's terrain was silently an obstacle
        (MAP.replace(".T..G.", ".T..?."), "line 6", "?"),
        (MAP.replace(".T..G.", ".T..g."), "line 6", "g"),
        (MAP.replace("S...@.", "S..\x00@."), "line 7", "\x00"),
        (MAP.replace("@@..WO", "@@.. O"), "line 8", " "),
    ],
)
def test_bad_maps(tmp_path, text, field, value):
    p = tmp_path / "bad.map"
    p.write_text(text)
    _err(load_world, p, file=p, field=field, value=value)


@pytest.mark.parametrize(
    "line,match",
    [
        ("0\ttiny.map\t6\t4\t0\t2\t5\t0", "9 tab-separated fields"),
        ("0\ttiny.map\t6\t4\t0\t2\t5\tzero\t1.0", "whole numbers"),
        ("0\ttiny.map\t6\t4\t0\t2\t5\t0\tfar", "whole numbers"),
        ("0\ttiny.map\t6\t4\t6\t2\t5\t0\t1.0", "start (6, 2) is outside"),
        ("0\ttiny.map\t6\t4\t0\t2\t5\t-1\t1.0", "goal (5, -1) is outside"),
        ("0\ttiny.map\t6\t4\t0\t2\t5\t0\t-3", "optimal length"),
        # shorter than any 8-connected path: octile (0, 2) -> (5, 0) = 5 + 2 (sqrt 2 - 1) = 5.83
        ("0\ttiny.map\t6\t4\t0\t2\t5\t0\t5.8", "shorter than the octile distance 5.828427"),
        ("0\ttiny.map\t6\t4\t0\t2\t0\t2\t0.5", None),  # start == goal: optimum 0 (0.5 is longer: fine)
    ],
)
def test_bad_scenario_lines(tiny, line, match):
    scen = tiny.with_name("tiny.map.scen")
    scen.write_text(SCEN + line + "\n")
    if match is None:  # a neighbour of a bad line that is fine
        assert read_scenario(scen)[-1].optimal == float(line.split("\t")[-1])
        return
    _err(read_scenario, scen, file=scen, field="line 4", value=line.strip(), match=match)
    _err(load_world, scen, file=scen, field="line 4", match=match)


def test_scenario_level_errors(tiny, tmp_path):
    scen = tiny.with_name("tiny.map.scen")
    scen.write_text(SCEN)
    _err(load_world, scen, query=2, file=scen, field="query", value=2, match="0..1")
    _err(load_world, tiny, query=-1, file=scen, field="query", value=-1)
    scen.write_text(SCEN.replace("\t6\t4\t", "\t7\t4\t"))
    _err(load_world, tiny, file=scen, field="line 2", match="map size differs")
    scen.write_text("version 2\n")
    _err(read_scenario, scen, file=scen, field="line 1", value="version 2")
    scen.write_text("version 1\n")
    _err(load_world, scen, file=scen, field="query", value=0, match="no queries")
    other = tmp_path / "lost.map.scen"
    other.write_text(SCEN.replace("tiny.map", "elsewhere.map"))
    _err(load_world, other, file=other, field="map", value="elsewhere.map", match="not found")
    scen.unlink()
    _err(load_world, tiny, query=3, file=tiny, field="query", value=3, match="no scenario file")
    binary = tmp_path / "bin.map"
    binary.write_bytes(b"type octile\n\xff\xfe")
    _err(
        load_world,
        binary,
        file=binary,
        field=None,
        match="not an ASCII text map file (byte 0xff at offset 12)",
    )


def test_every_terrain_character_of_the_format_loads(tmp_path):
    p = tmp_path / "all.map"
    p.write_text("type octile\nheight 1\nwidth 7\nmap\n.G@OTSW\n")
    assert read_map(p).tolist() == [[False, False, True, True, True, False, True]]


def test_start_goal_in_an_obstacle_loads(tiny):
    scen = tiny.with_name("tiny.map.scen")
    scen.write_text("version 1\n" + "\t".join("0 tiny.map 6 4 2 0 0 3 4.0".split()) + "\n")
    w = load_world(scen)
    assert not w.cspace.is_free_point(*w.start.xy) and not w.cspace.is_free_point(*w.goal.xy)


@pytest.mark.parametrize("name,size", [("AR0500SR", 320), ("random512-20-0", 512), ("maze512-2-5", 512)])
def test_benchmark_maps_and_their_200_queries(name, size):
    """AR0500SR ships in tests/data; the other two are read from ../shared when it is there."""
    mp = map_file(name)
    qs = read_scenario(mp.with_suffix(".map.scen"))
    assert len(qs) == 200
    b = read_map(mp)
    assert b.shape == (size, size)
    for q in qs:
        assert (q.map, q.width, q.height) == (f"{name}.map", size, size)
        # every benchmark query joins two passable cells
        assert not b[q.start[1], q.start[0]] and not b[q.goal[1], q.goal[0]]
        assert q.optimal >= max(abs(q.goal[0] - q.start[0]), abs(q.goal[1] - q.start[1])) - 1e-9
    w = load_world(mp, query=7)
    assert (w.start.x, w.start.y) == (qs[7].start[0] + 0.5, qs[7].start[1] + 0.5)
    assert w.cspace.is_free_point(*w.start.xy) and w.cspace.is_free_point(*w.goal.xy)
    # merged boxes: far fewer bodies than blocked cells, covering them exactly
    assert len(w.obstacles) < 0.75 * b.sum()
    assert sum(o.size[0] * o.size[1] for o in w.obstacles) == b.sum()
