"""One planner registry (``mnhs_ompl.registry``): every name it lists plans, everywhere, and the docs agree."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.hierarchy import HMNHSParams
from mnhs_ompl.outcome import STATUSES
from mnhs_ompl.planning import plan_world
from mnhs_ompl.registry import DEFAULT_BENCH_PLANNERS, GRID_PLANNERS, OMPL_PLANNERS, planner_key, planner_names
from mnhs_ompl.worlds import load_world

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small():
    return load_world("small")


@pytest.mark.parametrize("name", planner_names())
def test_every_listed_planner_plans_on_the_small_world(small, name):
    out = plan_world(small, name, time_limit=1.0, seed=1)
    assert out.status in STATUSES
    if out.status == "timeout":
        # the name planned, but a loaded CI machine gave it too little of the second (FMT*, BFMT* sample
        # a fixed batch first): what is tested is that every name plans, not how fast
        out = plan_world(small, name, time_limit=10.0, seed=1)
    assert out.solved, (name, out.status, out.message)
    assert len(out.waypoints) >= 2 and out.length > 0
    assert out.waypoints[0][:2] == pytest.approx(small.start.xy, abs=1e-6)


def test_names_are_case_blind_and_unknown_ones_list_the_table():
    assert planner_key(" RRTStar ") == "rrtstar"
    with pytest.raises(MnhsError, match="kpiece1"):
        planner_key("kpiece")


def test_the_ompl_adapter_knows_exactly_the_registry():
    from mnhs_ompl.ompl_bridge.baselines import GRID, SAMPLING
    from mnhs_ompl.ompl_bridge.baselines import planner_names as built

    assert list(GRID) == list(GRID_PLANNERS) and SAMPLING == OMPL_PLANNERS
    assert built() == planner_names()  # this OMPL build has them all
    assert set(DEFAULT_BENCH_PLANNERS) <= set(planner_names())


def test_readme_lists_the_registry():
    readme = (ROOT / "README.md").read_text()
    para = readme.split("`PLANNER` names are one table", 1)[1].split("\n\n", 1)[0]
    assert re.findall(r"`([a-z0-9]+)`", para.split("alike:")[1].split("The defaults")[0]) == planner_names()
    d = HMNHSParams()
    assert f"({d.alpha}, {d.beta}, {d.chunk})" in para


def test_cli_defaults_are_hmnhs_params():
    from mnhs_ompl.cli import build_parser

    args = build_parser().parse_args(["plan", "small"])
    d = HMNHSParams()
    assert (args.alpha, args.beta, args.chunk) == (d.alpha, d.beta, d.chunk)


@pytest.mark.parametrize("argv, option", [
    (["movingai", "no.map.scen", "--alpha", "0"], "--alpha"),
    (["plan", "small", "--beta", "-1"], "--beta"),
    (["plan", "small", "--planner", "mnhs", "--chunk", "0"], "--chunk"),
    (["plan", "small", "--planner", "kpiece"], "unknown planner"),
    (["sim", "small", "--planner", "nope"], "unknown planner"),
])
def test_bad_settings_are_one_line_exit_2(capsys, argv, option):
    from mnhs_ompl.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0], err


def test_plan_outcome_json_is_plain_json(small):
    import json

    out = plan_world(small, "hmnhs", time_limit=5.0)
    assert "result" in out.extra  # the PlanResult stays in extra, for Python callers
    back = json.loads(json.dumps(out.to_json()))
    assert back["status"] == out.status and len(back["waypoints"]) == len(out.waypoints)
    assert [g["index"] for g in back["generations"]] == list(range(1, len(out.generations) + 1))


@pytest.mark.parametrize("planner", GRID_PLANNERS)
def test_grid_waypoints_read_as_tuples_of_floats(small, planner):
    """A grid planner's waypoints are an (n, 3) array read as a sequence of (x, y, yaw) tuples (a list
    of tuples of a long path cost 60-160 ms after the time limit, issue 15): indexing, slicing,
    iteration, equality, truth and JSON behave as the list's would."""
    import json

    import numpy as np

    out = plan_world(small, planner, time_limit=5.0)
    w = out.waypoints
    rows = list(w)
    assert len(rows) == len(w) >= 2 and all(type(r) is tuple and len(r) == 3 for r in rows)
    assert all(type(v) is float for r in rows for v in r)
    assert w[0] == rows[0] and w[-1] == rows[-1] and w[1:] == rows[1:] and w == rows and bool(w)
    assert np.asarray(w).shape == (len(w), 3) and np.array_equal(np.asarray(w), np.array(rows))
    assert json.loads(json.dumps(out.to_json()))["waypoints"] == [list(r) for r in rows]
    assert [x for x, _, _ in w] == [r[0] for r in rows]
