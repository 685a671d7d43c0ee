"""``mnhs sim WORLD`` end to end: plan with ``mnhs_ompl.planning.plan_world``, drive, report, draw.

The planning time limit is generous: with a cold numba cache (a fresh clone, or this test run alone)
the first HMNHS call compiles its kernels inside the limit (about 5-7 s), and at 5 s it returned an
approximate, unverified path through the obstacles (measured), which the robot then drove into."""
from __future__ import annotations

import json

from mnhs_ompl.cli import main


def test_sim_plans_and_drives_the_small_world_without_contact(tmp_path, capsys):
    code = main(["sim", "small", "--json", "-o", str(tmp_path), "--time-limit", "120"])
    out = capsys.readouterr().out
    report = json.loads(out)
    assert report["plan"]["status"] == "exact", report["plan"]
    assert report["status"] == "reached" and report["reached"] is True, report
    assert report["contacts"] == 0 and report["first_contact"] is None
    assert report["min_clearance"] > 0.0
    assert report["max_deviation"] < 0.05  # within the planner's clearance
    assert code == 0
    assert (tmp_path / "small-hmnhs-sim.png").stat().st_size > 10_000
    full = json.loads((tmp_path / "small-hmnhs-sim.json").read_text())
    assert len(full["trajectory"]) > 10 and len(full["trajectory"][0]) == 4
