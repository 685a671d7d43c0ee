"""Issue 15: runs that succeed print nothing on stderr (no library warnings); ``--query`` on a world that
is not Moving AI is an error; a Moving AI map of another ``type`` is refused; ``mnhs movingai`` plans
each query on the map its line names."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from PIL import Image

from mnhs_ompl.cli import main
from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds.image_world import read_image
from movingai_data import BUNDLED_MAP
from segments_reference import polyline_free_exact
from quiet import quiet


def _run(capsys, *args):
    code = main([str(a) for a in args])
    cap = capsys.readouterr()
    return code, cap.out, quiet(cap.err)


@pytest.fixture(scope="module")
def picture_worlds(tmp_path_factory):
    d = tmp_path_factory.mktemp("pictures")
    a = np.full((80, 100), 254, np.uint8)
    a[20:50, 30:60] = 0
    Image.fromarray(a).save(d / "map.pgm")
    Image.fromarray(a).save(d / "map.png")
    Image.fromarray(a).convert("RGBA").save(d / "rgba.png")
    pal = Image.fromarray(a).convert("P")
    pal.save(d / "pal.png", transparency=0)
    (d / "ros.yaml").write_text("image: map.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.4]\nnegate: 0\n"
                                "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return d


@pytest.mark.parametrize("world", ["small", "map.pgm", "map.png", "rgba.png", "pal.png", "ros.yaml", "movingai"])
def test_successful_runs_are_quiet_on_stderr(world, picture_worlds, tmp_path, capsys):
    w = str(BUNDLED_MAP) if world == "movingai" else (world if world == "small" else picture_worlds / world)
    for args in (["worlds", w], ["show", w, "-o", tmp_path / "w.png"], ["plan", w, "--json"]):
        code, out, err = _run(capsys, *args)
        assert code in (0, 1) and err == "", (args, err)


def test_a_large_picture_gives_no_decompression_bomb_warning(tmp_path):
    """Pillow warns above 89 Mpx: our own cap (fields.check_grid_size) answers instead, with one error."""
    p = tmp_path / "big.png"
    Image.new("1", (9500, 9500), 1).save(p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(WorldError, match="pixels in all is not supported"):
            read_image(p)


@pytest.mark.parametrize("command", ["plan", "show", "sim"])
@pytest.mark.parametrize("query", ["0", "3"])
def test_query_on_a_world_that_is_not_moving_ai_is_an_error(command, query, tmp_path, capsys):
    extra = ["-o", tmp_path / "x.png"] if command == "show" else (["-o", tmp_path] if command == "sim" else [])
    code, out, err = _run(capsys, command, "small", "--query", query, *extra)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "field 'query'" in err and "not a Moving AI world" in err


def test_query_still_selects_a_moving_ai_line(capsys):
    code, out, err = _run(capsys, "plan", BUNDLED_MAP.with_suffix(".map.scen"), "--query", "5", "--json")
    plan = json.loads(out)
    assert code == 0 and plan["status"] == "exact" and err == ""


def _map(path, rows, kind="octile"):
    head = f"type {kind}\n" if kind else ""
    path.write_text(head + f"height {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows) + "\n")


@pytest.mark.parametrize("kind", ["hex", "tile", "Octile"])
def test_map_types_other_than_octile_are_refused(kind, tmp_path, capsys):
    _map(tmp_path / "h.map", ["....", "...."], kind)
    code, out, err = _run(capsys, "worlds", tmp_path / "h.map")
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "field 'type'" in err and kind in err and "expected 'octile'" in err


def test_a_map_without_a_type_line_is_read_as_octile(tmp_path, capsys):
    _map(tmp_path / "n.map", ["....", "...."], kind=None)
    code, out, err = _run(capsys, "worlds", tmp_path / "n.map")
    assert code == 0 and err == ""


def _two_maps(tmp_path):
    a = ["." * 8 for _ in range(6)]
    b = ["." * 10 for _ in range(7)]
    b[3] = "@@@@@@@@@."  # a wall with a gap at the far right
    _map(tmp_path / "a.map", a)
    _map(tmp_path / "b.map", b)
    return np.array([[c == "@" for c in r] for r in a]), np.array([[c == "@" for c in r] for r in b])


def test_movingai_plans_each_query_on_its_own_map(tmp_path, capsys):
    blocked_a, blocked_b = _two_maps(tmp_path)
    lines = ["version 1",
             "0\ta.map\t8\t6\t0\t0\t7\t5\t9.07106781",
             "0\tb.map\t10\t7\t0\t1\t0\t5\t20.0",  # around the wall of b (straight down on a)
             "0\ta.map\t8\t6\t1\t4\t6\t1\t6.24264069"]
    (tmp_path / "two.map.scen").write_text("\n".join(lines) + "\n")
    code, out, err = _run(capsys, "movingai", tmp_path / "two.map.scen", "--json", "--planner", "astar")
    rows = [json.loads(x) for x in out.strip().splitlines()]
    queries, summary = rows[:-1], rows[-1]
    assert code == 0 and err == "" and summary["exact"] == 3
    assert [q["map"] for q in queries] == ["a.map", "b.map", "a.map"]
    for q in queries:
        blocked = blocked_a if q["map"] == "a.map" else blocked_b
        ok, why = polyline_free_exact(blocked, q["waypoints"])
        assert ok, (q, why)
    assert queries[1]["length"] > 12  # the detour through the gap at x = 9, not the straight 4 cells


def test_movingai_refuses_a_line_whose_size_disagrees_with_its_map(tmp_path, capsys):
    _two_maps(tmp_path)
    (tmp_path / "bad.map.scen").write_text("version 1\n0\ta.map\t8\t6\t0\t0\t7\t5\t9.07106781\n"
                                           "0\tb.map\t8\t6\t0\t0\t7\t5\t9.07106781\n")
    code, out, err = _run(capsys, "movingai", tmp_path / "bad.map.scen")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
    assert "line 3" in err and "map size differs from b.map (10x7)" in err
