"""``mnhs worlds`` and ``mnhs show`` (issue 2) on every bundled world, the shared Moving AI maps and bad
input: a user error prints exactly one line on stderr and exits non-zero."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from mnhs_ompl.cli import main
from mnhs_ompl.worlds import bundled_worlds
from movingai_data import map_file

MOVINGAI = {"AR0500SR": 320, "random512-20-0": 512, "maze512-2-5": 512}


def _png_ok(path):
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(path) as im:
        assert im.size[0] > 200 and im.size[1] > 200


def test_worlds_lists_every_bundled_world(capsys):
    assert main(["worlds"]) == 0
    out = capsys.readouterr().out.splitlines()
    names = [ln.split()[0] for ln in out[1:]]
    assert names == bundled_worlds() and len(names) == 6
    assert all("1000x1000" in ln for ln in out[1:] if not ln.startswith("small"))
    assert main(["worlds", "--json"]) == 0
    rows = [json.loads(ln) for ln in capsys.readouterr().out.splitlines()]
    assert {r["name"] for r in rows} == set(bundled_worlds())
    assert all(r["resolution"] == 0.05 and len(r["start"]) == 3 for r in rows)


@pytest.mark.parametrize("name", bundled_worlds())
def test_show_every_bundled_world(tmp_path, capsys, name):
    out = tmp_path / f"{name}.png"
    args = ["show", name, "-o", str(out)] + (["--cells", "50"] if name in ("scalability", "small") else [])
    assert main(args) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"  # no endpoint in collision
    _png_ok(out)


@pytest.mark.parametrize("name", MOVINGAI)
def test_worlds_and_show_on_the_moving_ai_maps(name, tmp_path, capsys):
    """AR0500SR ships in tests/data; the other two are read from ../shared when it is there."""
    mp = map_file(name)
    assert main(["worlds", "--json", str(mp)]) == 0
    (row,) = [json.loads(ln) for ln in capsys.readouterr().out.splitlines()]
    assert row["name"] == name and row["cells"] == [MOVINGAI[name]] * 2
    assert row["obstacles"] > 100 and row["robot_radius"] == 0.0
    out = tmp_path / f"{name}.png"
    assert main(["show", str(mp), "--cells", "32", "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    _png_ok(out)
    out = tmp_path / "scen.png"
    assert main(["show", str(mp.with_suffix(".map.scen")), "--query", "3", "-o", str(out)]) == 0
    _png_ok(out)


def test_show_marks_an_endpoint_in_collision(tmp_path, capsys):
    w = {
        "workspace": {"width": 5, "height": 5, "resolution": 0.05},
        "start": [2.5, 2.5],
        "goal": [4.5, 4.5],
        "obstacles": [{"type": "circle", "center": [2.5, 2.5], "radius": 0.5}],
    }
    p = tmp_path / "blocked.yaml"
    p.write_text(yaml.safe_dump(w))
    out = tmp_path / "b.png"
    assert main(["show", str(p), "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out} (start is in collision)"
    _png_ok(out)
    g = np.full((40, 40), 255, np.uint8)
    g[:, 30:] = 0  # right quarter dark
    Image.fromarray(g).save(tmp_path / "img.png")
    ros = tmp_path / "ros.yaml"
    ros.write_text(
        yaml.safe_dump(
            {
                "image": "img.png",
                "resolution": 0.1,
                "origin": [0, 0, 0],
                "negate": 0,
                "occupied_thresh": 0.65,
                "free_thresh": 0.196,
                "goal": [3.5, 2.0],
            }
        )
    )
    assert main(["show", str(ros), "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out} (goal is in collision)"


def _bad_files(tmp_path):
    """(file, field the message must name, value it must show) for one bad input of every kind."""
    out = []
    p = tmp_path / "malformed.yaml"
    p.write_text("workspace: {width: 5\nresolution: 1}\n")
    out.append((p, "line 2", "resolution: 1}"))
    p = tmp_path / "unknown.yaml"
    p.write_text(
        yaml.safe_dump(
            {
                "workspace": {"width": 5, "height": 5, "resolution": 0.05},
                "start": [1, 1],
                "goal": [2, 2],
                "colour": "red",
            }
        )
    )
    out.append((p, "colour", "red"))
    p = tmp_path / "negative.yaml"
    p.write_text(
        yaml.safe_dump(
            {"workspace": {"width": 5, "height": 5, "resolution": -0.05}, "start": [1, 1], "goal": [2, 2]}
        )
    )
    out.append((p, "workspace.resolution", "-0.05"))
    p = tmp_path / "outside.yaml"
    p.write_text(
        yaml.safe_dump(
            {"workspace": {"width": 5, "height": 5, "resolution": 0.05}, "start": [1, 1], "goal": [7, 2]}
        )
    )
    out.append((p, "goal", "[7.0, 2.0]"))
    p = tmp_path / "junk.png"
    p.write_bytes(b"definitely not an image")
    out.append((p, "image", str(p)))
    p = tmp_path / "ros.yaml"
    p.write_text(yaml.safe_dump({"image": "junk.png", "resolution": 0.05, "origin": [0, 0, 0], "negate": 3}))
    out.append((p, "negate", "3"))
    p = tmp_path / "bad.map"
    p.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n..\n")
    out.append((p, "line 6", "'..'"))
    (tmp_path / "ok.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    p = tmp_path / "ok.map.scen"
    p.write_text("version 1\n0\tok.map\t3\t2\t0\t0\t2\n")
    out.append((p, "line 2", "ok.map"))
    return out


@pytest.mark.parametrize("command", ["worlds", "show"])
def test_bad_input_is_one_line_on_stderr(tmp_path, capsys, command):
    for f, field, value in _bad_files(tmp_path):
        args = ["worlds", str(f)] if command == "worlds" else ["show", str(f), "-o", str(tmp_path / "x.png")]
        assert main(args) == 2, f
        cap = capsys.readouterr()
        lines = cap.err.splitlines()
        assert len(lines) == 1, cap.err
        assert (
            lines[0].startswith(f"mnhs {command}: error: {f}")
            and f"'{field}'" in lines[0]
            and value in lines[0]
        )
        assert cap.out == ""
    assert main(["show", "no_such_world", "-o", str(tmp_path / "x.png")]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_the_real_command_line_exits_non_zero_with_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("workspace: {width: 5, height: 5, resolution: -1}\nstart: [1, 1]\ngoal: [2, 2]\n")
    script = Path(sys.executable).with_name("mnhs")
    cmds = [[sys.executable, "-m", "mnhs_ompl", "show", str(bad), "-o", str(tmp_path / "x.png")]]
    if script.exists():
        cmds.append([str(script), "worlds", str(bad)])
    for cmd in cmds:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2
        assert r.stderr.count("\n") == 1 and "workspace.resolution" in r.stderr and str(bad) in r.stderr
        assert r.stdout == ""
    r = subprocess.run(
        [sys.executable, "-m", "mnhs_ompl", "worlds"], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0 and r.stderr == "" and "scalability" in r.stdout
