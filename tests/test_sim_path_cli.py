"""``mnhs sim WORLD --path FILE.json``: drive a given waypoint list; table, JSON, pictures, errors."""
from __future__ import annotations

import json

import numpy as np
import shapely
from PIL import Image

from mnhs_ompl.cli import main
from mnhs_ompl.worlds.model import Obstacle, Pose, Robot, World
from sim import execute_path
from sim.render import plot_execution


def _write(tmp_path, name, data):
    f = tmp_path / name
    f.write_text(json.dumps(data))
    return str(f)


def test_path_file_is_driven_and_reported_as_a_table(tmp_path, capsys):
    path = _write(tmp_path, "p.json", [[0.5, 0.5], [4.5, 0.5], [4.5, 4.5, 1.57]])
    code = main(["sim", "small", "--path", path, "-o", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0
    rows = dict(line.split(None, 1) for line in out.strip().splitlines())
    for key in ("reached", "contacts", "min_clearance", "max_deviation", "sim_time_s", "status"):
        assert key in rows
    assert rows["reached"] == "True" and rows["status"] == "reached" and rows["contacts"].startswith("0 ")
    assert (tmp_path / "out" / "small-path-sim.png").stat().st_size > 10_000


def test_plan_outcome_json_with_a_collision_gives_json_and_exit_1(tmp_path, capsys):
    # the shape of `mnhs plan --json` output: an object with waypoints
    path = _write(tmp_path, "plan.json", {"status": "exact", "planner": "hand",
                                          "waypoints": [[0.5, 1.5, 0.0], [2.5, 1.5, 0.0]]})
    code = main(["sim", "small", "--path", path, "--json", "-o", str(tmp_path), "--max-time", "6"])
    report = json.loads(capsys.readouterr().out)
    assert code == 1
    assert report["status"] == "collision" and report["contacts"] > 0
    assert report["first_contact"]["obstacle"] == 0
    assert "trajectory" not in report  # the full report with the trajectory goes to the file
    full = json.loads((tmp_path / "small-path-sim.json").read_text())
    assert np.asarray(full["trajectory"]).shape[1] == 4


def test_video_is_a_small_gif(tmp_path, capsys):
    path = _write(tmp_path, "p.json", [[0.5, 0.5, 0.0], [1.5, 0.5, 0.0]])
    code = main(["sim", "small", "--path", path, "--video", "-o", str(tmp_path)])
    assert code == 0
    gif = tmp_path / "small-path-sim.gif"
    with Image.open(gif) as im:
        assert im.size == (320, 240) and im.n_frames >= 5
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    assert last.std() > 5  # not a blank picture
    assert gif.stat().st_size < 2_000_000


def test_bad_path_files_are_one_line_errors(tmp_path, capsys):
    cases = {
        "missing.json": None,
        "notjson.json": "not json",
        "empty.json": json.dumps([]),
        "badpoint.json": json.dumps([[0.5, 0.5], ["a", 1]]),
        "nowaypoints.json": json.dumps({"status": "exact"}),
    }
    for name, text in cases.items():
        f = tmp_path / name
        if text is not None:
            f.write_text(text)
        code = main(["sim", "small", "--path", str(f), "-o", str(tmp_path)])
        err = capsys.readouterr().err
        assert code == 2, name
        assert err.startswith("mnhs sim: error: ") and len(err.strip().splitlines()) == 1, err
        assert str(f) in err


def test_grid_world_of_merged_cells_runs_and_draws(tmp_path):
    res, n = 0.05, 80
    grid = np.zeros((n, n), dtype=bool)
    grid[20:60, 30:40] = True  # a wall of cells across the middle, x 1.5-2.0, y 1.0-3.0
    obstacle = Obstacle("cells", shapely.box(30 * res, 20 * res, 40 * res, 60 * res), height=0.5)
    world = World("grid", n * res, n * res, res, Pose(0.5, 2.0), Pose(3.5, 2.0), Robot(0.2, 0.05),
                  (obstacle,),
                  grid_blocked=grid, kind="grid")
    around = [(0.5, 2.0), (1.0, 3.4), (2.5, 3.4), (3.5, 2.0)]
    r = execute_path(world, around)
    assert r.status == "reached" and r.contacts == 0
    through = execute_path(world, [(0.5, 2.0), (3.5, 2.0)], stop_on_contact=True)
    assert through.status == "collision" and through.first_contact.obstacle == 0
    assert abs(through.first_contact.x - 1.5) < 0.01  # the wall's near face
    png = plot_execution(world, through, tmp_path / "grid.png")
    assert png.stat().st_size > 10_000
