"""Issue 15: command-line options, output paths and internal errors. Bad input is one line and exit 2; an
internal error is one line and exit 3 (the traceback only with --debug / MNHS_DEBUG); file names derived
from a world's name never leave the output directory."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mnhs_ompl.cli import INTERNAL_ERROR
from mnhs_ompl.cli import main as _main
from mnhs_ompl.filenames import safe_stem
from mnhs_ompl.registry import SEED_MAX


def main(argv: list[str]) -> int:
    """The exit status, also of argparse's errors (raised as SystemExit)."""
    try:
        return _main(argv)
    except SystemExit as e:
        return int(e.code)


def _one_line(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in err, err
    return err


@pytest.mark.parametrize("seed", ["-1", "0", str(2**32), str(2**64), "18446744073709551616", "1.5", "x"])
def test_bad_seeds_are_one_line(capsys, seed):
    for cmd in (["plan", "small", "--planner", "rrtstar"], ["bench", "small", "--planners", "rrtstar"],
                ["demo", "--no-sim"]):
        assert main([*cmd, f"--seed={seed}"]) == 2
        _one_line(capsys, "--seed", str(SEED_MAX))


def test_seed_range_ends_are_accepted_and_quiet(capsys):
    for seed in ("1", str(SEED_MAX)):
        assert main(["plan", "small", "--planner", "rrtconnect", "--seed", seed, "--time-limit", "2"]) == 0
        cap = capsys.readouterr()
        assert cap.err == "" and "exact" in cap.out


def test_seed_range_is_in_the_help(capsys):
    assert main(["plan", "--help"]) == 0
    assert f"1..{SEED_MAX}" in capsys.readouterr().out


@pytest.mark.parametrize("value", ["inf", "nan", "-1", "0", "1e300", "soon"])
def test_bad_time_limits_are_one_line(capsys, value):
    for cmd in (["plan", "small"], ["sim", "small"], ["bench", "small"]):
        assert main([*cmd, f"--time-limit={value}"]) == 2
        _one_line(capsys, "--time-limit")


def test_argparse_errors_are_one_line(capsys):
    for argv in ([], ["plan"], ["plan", "small", "--alpha", "x"], ["nosuchcommand"], ["plan", "small", "--bogus"]):
        assert main(argv) == 2
        _one_line(capsys, "error:", "--help")


def test_output_paths_that_cannot_be_written(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("afile").write_text("x")
    for argv in (["plan", "small", "-o", "afile/x.png"], ["show", "small", "-o", "afile/x.png"],
                 ["show", "small", "-o", "afile/deeper/x.png"], ["sim", "small", "-o", "afile/sub"],
                 ["sim", "small", "-o", "afile"], ["bench", "small", "--planners", "astar", "-o", "afile"],
                 ["bench", "small", "--planners", "astar", "-o", "afile/sub"], ["demo", "-o", "afile"]):
        assert main(argv) == 2, argv
        _one_line(capsys, "-o/--output", "afile")
    Path("adir.png").mkdir()
    assert main(["show", "small", "-o", "adir.png"]) == 2
    _one_line(capsys, "directory")
    assert Path("afile").read_text() == "x"


@pytest.mark.parametrize("value,needle", [("", "is empty"), ("  ", "is empty"), ("a\0b.png", "NUL"),
                                          ("sub/a\0b", "NUL")])
@pytest.mark.parametrize("command", ["plan", "show", "sim", "bench", "demo"])
def test_empty_and_nul_output_paths_are_one_line(tmp_path, capsys, monkeypatch, command, value, needle):
    """``-o ''`` wrote sim's and bench's files into the working directory (or, for plan, nothing at all);
    a NUL character was a ValueError (exit 3) from the first open()."""
    monkeypatch.chdir(tmp_path)
    argv = {"plan": ["plan", "small", "--planner", "astar"], "show": ["show", "small"],
            "sim": ["sim", "small", "--planner", "astar"], "bench": ["bench", "small", "--planners", "astar"],
            "demo": ["demo", "--no-sim"]}[command]
    assert main([*argv, "-o", value]) == 2
    _one_line(capsys, "-o/--output", needle)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["plan", "show"])
@pytest.mark.parametrize("name", [".png", "sub/.png", "x.jpg", "x.png.txt", "x"])
def test_picture_outputs_must_have_a_png_suffix(tmp_path, capsys, monkeypatch, command, name):
    # ".png" is a hidden file without a suffix: matplotlib wrote it as ".png.png"
    monkeypatch.chdir(tmp_path)
    argv = ["plan", "small", "--planner", "astar"] if command == "plan" else ["show", "small"]
    assert main([*argv, "-o", name]) == 2
    _one_line(capsys, "must name a .png file")
    assert list(tmp_path.iterdir()) == []


def test_a_png_suffix_in_capitals_is_a_png(tmp_path, capsys):
    assert main(["show", "small", "-o", str(tmp_path / "S.PNG")]) == 0
    assert (tmp_path / "S.PNG").stat().st_size > 1000


def test_plan_output_in_a_new_directory_is_made(tmp_path, capsys):
    assert main(["plan", "small", "--planner", "astar", "-o", str(tmp_path / "new" / "dir" / "p.png")]) == 0
    assert (tmp_path / "new" / "dir" / "p.png").stat().st_size > 1000


def test_internal_errors_exit_3_with_one_line(capsys, monkeypatch):
    import mnhs_ompl.planning

    def boom(*a, **k):
        raise RuntimeError("kaboom\nsecond line")

    monkeypatch.setattr(mnhs_ompl.planning, "plan_world", boom)
    monkeypatch.delenv("MNHS_DEBUG", raising=False)
    assert main(["plan", "small"]) == INTERNAL_ERROR == 3
    err = _one_line(capsys, "internal error", "RuntimeError: kaboom second line", "MNHS_DEBUG")
    assert err.startswith("mnhs plan: internal error")
    assert main(["--debug", "plan", "small"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().splitlines()[-1].startswith("mnhs plan: internal error")
    monkeypatch.setenv("MNHS_DEBUG", "1")
    assert main(["plan", "small"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_readme_states_the_internal_error_code():
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert "3 with a one-line" in text and "MNHS_DEBUG" in text


# ---------------------------------------------------------------- bench when nothing solves
def test_bench_with_no_solved_run_prints_a_table_of_failures(tmp_path):
    w = yaml.safe_load((Path(__file__).resolve().parents[1] / "worlds" / "small.yaml").read_text())
    w["start"] = [1.5, 1.5]  # inside the first box
    f = tmp_path / "blocked.yaml"
    f.write_text(yaml.safe_dump(w))
    r = subprocess.run([sys.executable, "-m", "mnhs_ompl", "bench", str(f), "--planners", "astar,rrtconnect",
                        "--runs", "2", "--time-limit", "0.5", "-o", str(tmp_path / "bo")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "OperationalError" not in r.stderr
    rows = [ln for ln in r.stdout.splitlines() if "0% (0/2)" in ln]
    assert len(rows) == 2 and all("Invalid start: 2" in ln for ln in rows), r.stdout
    from mnhs_ompl.bench.stats import read_summaries

    s = read_summaries(tmp_path / "bo" / "benchmark.db")["small"]
    assert [(x.runs, x.successes, x.times, x.lengths) for x in s] == [(2, 0, [], [])] * 2


# ---------------------------------------------------------------- file names derived from input
@pytest.mark.parametrize("name,stem", [("../../escaped", "_escaped"), ("a/b", "a_b"), ("..", "world"),
                                       ("", "world"), ("/etc/passwd", "_etc_passwd"), (".hidden", "hidden"),
                                       ("map.v2", "map.v2"), ("a\\..\\b", "a_b"), ("x" * 300, "x" * 100),
                                       ("hmnhs[a5,b10]", "hmnhs_a5,b10_"), ("_abort_once", "_abort_once"),
                                       ("./.", "world"), ("\x00", "world")])
def test_safe_stem(name, stem):
    s = safe_stem(name)
    assert s == stem
    assert "/" not in s and "\\" not in s and ".." not in s and not s.startswith(".")


def _escaping_world(tmp_path) -> Path:
    w = yaml.safe_load((Path(__file__).resolve().parents[1] / "worlds" / "small.yaml").read_text())
    w["name"] = "../../escaped"
    f = tmp_path / "esc.yaml"
    f.write_text(yaml.safe_dump(w))
    return f


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file()}


def test_sim_writes_only_inside_its_output_directory(tmp_path):
    world = _escaping_world(tmp_path)
    path = tmp_path / "path.json"
    path.write_text(json.dumps([[0.5, 0.5], [0.9, 0.9]]))
    out = tmp_path / "a" / "b" / "simout"
    before = _files(tmp_path)
    r = subprocess.run([sys.executable, "-m", "mnhs_ompl", "sim", str(world), "--path", str(path), "--json",
                        "-o", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode in (0, 1), r.stderr
    new = _files(tmp_path) - before
    assert new and all(out in p.parents for p in new), new
    assert {p.name for p in new} == {"_escaped-path-sim.png", "_escaped-path-sim.json"}
    assert json.loads(r.stdout)["world"] == "../../escaped"  # the name itself is kept, only files are safe


def test_bench_writes_only_inside_its_output_directory(tmp_path):
    world = _escaping_world(tmp_path)
    out = tmp_path / "a" / "b" / "bo"
    before = _files(tmp_path)
    r = subprocess.run([sys.executable, "-m", "mnhs_ompl", "bench", str(world), "--planners", "astar",
                        "--runs", "1", "--time-limit", "1", "-o", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    new = _files(tmp_path) - before
    assert all(out in p.parents for p in new), new
    assert (out / "_escaped.png").is_file()
    assert [p.name for p in (out / "logs").iterdir()] == ["000-_escaped--astar.log"]
