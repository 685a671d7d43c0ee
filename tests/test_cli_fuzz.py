"""Issue 15: fuzzing the command line with mutated inputs: the promise is checked on inputs nobody wrote.

Deterministic (fixed seeds), bounded (a few hundred runs of fast commands, in this process) mutations of
the bundled YAML world, a ROS map, a Moving AI map and scenario, occupancy images, and of the command
line's options. Every run must exit 0, 1 or 2 (3 is an internal error: a bug), never print a traceback,
and an exit-2 run says what is wrong in exactly one line of stderr.
"""
from __future__ import annotations

import copy
import math
import random
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from mnhs_ompl.cli import main as _main

ROOT = Path(__file__).resolve().parents[1]
SMALL = yaml.safe_load((ROOT / "worlds" / "small.yaml").read_text())

HOSTILE = [None, True, False, "x", "", -1, 0, 1, 2.5, -0.0, 1e308, -1e308, 1e-320, float("nan"), float("inf"),
           -float("inf"), 10**400, -(10**400), [], {}, [1], [1, 2, 3], [None, None], ["a", "b"], {"x": 1},
           "1e308", [[[[[]]]]], 2**31, 2**63, 1e7, 20001, 0.05]


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = _main([str(a) for a in argv])
    except SystemExit as e:  # argparse
        code = int(e.code)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def check(argv, capsys, note: str = "") -> int:
    code, out, err = run(argv, capsys)
    where = f"{' '.join(map(str, argv))} {note}"
    assert code in (0, 1, 2), f"exit {code}: {where}\n{err[-2000:]}"
    assert "Traceback" not in err and "Traceback" not in out, f"traceback: {where}\n{err[-2000:]}"
    if code == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, f"exit 2 with {len(lines)} lines: {where}\n{err}"
    return code


# ---------------------------------------------------------------- YAML worlds
def _paths(obj, prefix=()):
    """Every (path, value) of a nested YAML structure."""
    yield prefix, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


def _mutate(data, rng: random.Random):
    d = copy.deepcopy(data)
    for _ in range(rng.choice([1, 1, 2, 3])):
        paths = [p for p, _ in _paths(d) if p]
        path = rng.choice(paths)
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        op = rng.random()
        if op < 0.7:
            parent[path[-1]] = copy.deepcopy(rng.choice(HOSTILE))
        elif op < 0.85 and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent["bogus_" + str(rng.randrange(9))] = 1
        else:
            parent.append(copy.deepcopy(rng.choice(HOSTILE)))
    return d


def _dump(d) -> str:
    # yaml cannot write nan/inf/huge ints as such in every position: safe_dump handles floats; a 10**400
    # int is written as digits
    return yaml.safe_dump(d, default_flow_style=None, allow_unicode=True)


@pytest.mark.parametrize("seed", range(6))
def test_mutated_yaml_worlds(tmp_path, capsys, seed):
    rng = random.Random(1000 + seed)
    for i in range(12):
        d = _mutate(SMALL, rng)
        f = tmp_path / f"w{i}.yaml"
        f.write_text(_dump(d))
        cmd = rng.choice([["worlds", f], ["plan", f, "--planner", "astar", "--time-limit", "0.5"],
                          ["plan", f, "--planner", "hmnhs", "--time-limit", "0.5", "--json"],
                          ["show", f, "-o", tmp_path / "s.png"]])
        check(cmd, capsys, f"(world {d!r:.300})")


@pytest.mark.parametrize("seed", range(3))
def test_byte_mutated_yaml_text(tmp_path, capsys, seed):
    rng = random.Random(2000 + seed)
    text = (ROOT / "worlds" / "small.yaml").read_text()
    for i in range(15):
        t = list(text)
        for _ in range(rng.randint(1, 6)):
            k = rng.randrange(len(t))
            op = rng.random()
            if op < 0.4:
                t[k] = rng.choice(list(":-[]{},'\"\t\n#&*!|>%@` 0123456789e.+"))
            elif op < 0.7:
                del t[k]
            else:
                t.insert(k, rng.choice(["[", "]", "{", "- ", ": ", "&a ", "*a", "!!python/object ", "\x00", "\u2028"]))
        f = tmp_path / f"t{i}.yaml"
        f.write_text("".join(t), encoding="utf-8", errors="surrogatepass")
        check(["plan", f, "--planner", "astar", "--time-limit", "0.5"], capsys, f"(seed {seed}, file {i})")


# ---------------------------------------------------------------- ROS maps and images
def _ros_files(tmp_path: Path, rng: random.Random, i: int) -> Path:
    h, w = rng.choice([(1, 1), (4, 7), (30, 40)])
    px = np.full((h, w), 255, np.uint8)
    px[h // 3: 2 * h // 3, w // 3: 2 * w // 3] = 0
    mode = rng.choice(["L", "RGB", "RGBA", "P", "1", "I;16", "LA"])
    img = Image.fromarray(px, "L")
    if mode == "I;16":
        img = Image.fromarray(px.astype(np.uint16) * 257)
    elif mode != "L":
        img = img.convert(mode)
    name = f"m{i}.png" if mode != "L" or rng.random() < 0.5 else f"m{i}.pgm"
    img.save(tmp_path / name)
    data = {"image": name, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0, "occupied_thresh": 0.65,
            "free_thresh": 0.196, "robot": {"radius": 0.1}}
    d = _mutate(data, rng) if rng.random() < 0.8 else data
    y = tmp_path / f"m{i}.yaml"
    y.write_text(_dump(d))
    return y


@pytest.mark.parametrize("seed", range(4))
def test_mutated_ros_maps(tmp_path, capsys, seed):
    rng = random.Random(3000 + seed)
    for i in range(12):
        y = _ros_files(tmp_path, rng, i)
        cmd = rng.choice([["worlds", y], ["plan", y, "--planner", "astar", "--time-limit", "0.5"],
                          ["show", y, "-o", tmp_path / "r.png"]])
        check(cmd, capsys, f"({y.read_text()!r:.300})")


@pytest.mark.parametrize("seed", range(3))
def test_mutated_image_bytes(tmp_path, capsys, seed):
    rng = random.Random(4000 + seed)
    base = tmp_path / "base.png"
    px = np.full((20, 30), 255, np.uint8)
    px[5:15, 10:12] = 0
    Image.fromarray(px).save(base)
    pgm = b"P5\n30 20\n255\n" + px.tobytes()
    for i in range(12):
        raw = bytearray(base.read_bytes() if i % 2 else pgm)
        for _ in range(rng.randint(1, 8)):
            k = rng.randrange(len(raw))
            op = rng.random()
            if op < 0.5:
                raw[k] = rng.randrange(256)
            elif op < 0.8:
                del raw[k:k + rng.randint(1, 50)]
            else:
                raw[k:k] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        f = tmp_path / (f"i{i}.png" if i % 2 else f"i{i}.pgm")
        f.write_bytes(bytes(raw))
        check(rng.choice([["plan", f, "--planner", "astar", "--time-limit", "0.5"], ["worlds", f]]), capsys,
              f"(seed {seed}, image {i})")


def test_hostile_pgm_headers(tmp_path, capsys):
    headers = [b"P5\n0 0\n255\n", b"P5\n99999999 1\n255\n", b"P5\n1 99999999\n255\n", b"P5\n5000 5000\n255\n",
               b"P5\n-1 -1\n255\n", b"P5\n3 3\n0\n", b"P5\n3 3\n65536\n", b"P5\n3 3\n65535\n" + b"\x00" * 18,
               b"P2\n3 3\n255\n1 2 3\n", b"P5\n3\n", b"P6\n3 3\n255\n" + b"\x00" * 27, b"P4\n8 1\n\xff",
               b"P5 3 3 255 " + b"\x80" * 9, b"P5\n1e3 1\n255\n"]
    for i, h in enumerate(headers):
        f = tmp_path / f"h{i}.pgm"
        f.write_bytes(h)
        check(["plan", f, "--planner", "astar", "--time-limit", "0.5"], capsys)


# ---------------------------------------------------------------- Moving AI
MAP = "type octile\nheight 6\nwidth 8\nmap\n........\n.@@@@...\n......T.\n..@.....\n..@..W..\n........\n"


def _mutate_text(text: str, rng: random.Random) -> str:
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        k = rng.randrange(len(lines))
        op = rng.random()
        if op < 0.3 and lines[k].split():
            parts = lines[k].split()
            parts[-1] = str(rng.choice(["0", "-3", "2.5", "x", "99999999999", "20001", "1e3", "", "6", "7"]))
            lines[k] = " ".join(parts)
        elif op < 0.5:
            del lines[k]
        elif op < 0.7:
            lines.insert(k, rng.choice(["", "map", "type hex", "height 6", "........", "\t", "version 1"]))
        else:
            s = list(lines[k])
            if s:
                s[rng.randrange(len(s))] = rng.choice(list(".@TSGW \t\x00é"))
            lines[k] = "".join(s)
    return "\n".join(lines)


@pytest.mark.parametrize("seed", range(4))
def test_mutated_moving_ai(tmp_path, capsys, seed):
    rng = random.Random(5000 + seed)
    for i in range(10):
        d = tmp_path / f"d{i}"
        d.mkdir()
        m = d / "a.map"
        m.write_text(_mutate_text(MAP, rng) if rng.random() < 0.7 else MAP, encoding="utf-8")
        scen = "version 1\n0\ta.map\t8\t6\t0\t0\t7\t5\t9.48528137\n1\ta.map\t8\t6\t7\t0\t0\t5\t9.6\n"
        s = d / "a.map.scen"
        s.write_text(_mutate_text(scen, rng) if rng.random() < 0.7 else scen, encoding="utf-8")
        q = rng.choice(["0", "1", "2", "-1"])
        cmd = rng.choice([["plan", s, "--planner", "astar", "--query", q],
                          ["plan", m, "--planner", "hmnhs"], ["worlds", m], ["movingai", s, "--planner", "astar"],
                          ["show", s, "-o", d / "x.png", "--query", q]])
        check(cmd, capsys, f"({m.read_text()!r:.200} / {s.read_text()!r:.200})")


# ---------------------------------------------------------------- command-line options
OPTION_VALUES = ["0", "-1", "1", "5", "1e9", "nan", "inf", "-inf", "x", "", "2.5", "99999999999999999999",
                 "0x10", "1_000", " 3"]


@pytest.mark.parametrize("seed", range(6))
def test_mutated_options(tmp_path, capsys, seed):
    rng = random.Random(6000 + seed)
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.png").mkdir(exist_ok=True)
    outs = [tmp_path / "o.png", tmp_path / "afile" / "o.png", tmp_path / "adir.png", tmp_path / "o.txt",
            tmp_path / "new" / "o.png"]
    for _ in range(14):
        cmd = rng.choice(["plan", "plan", "show", "movingai", "bench"])
        if cmd == "plan":
            argv = ["plan", rng.choice(["small", "free", "nosuch", "small.yaml", str(tmp_path)])]
            argv += ["--planner", rng.choice(["astar", "hmnhs", "mnhs", "rrtconnect", "RRTConnect", "nope", ""])]
            for opt in rng.sample(["--alpha", "--beta", "--chunk", "--time-limit", "--seed", "--query"], 3):
                argv += [f"{opt}={rng.choice(OPTION_VALUES)}"]
            if rng.random() < 0.3:
                argv += ["-o", rng.choice(outs)]
        elif cmd == "show":
            argv = ["show", "small", "-o", rng.choice(outs), f"--cells={rng.choice(OPTION_VALUES)}"]
        elif cmd == "movingai":
            argv = ["movingai", rng.choice([str(ROOT / "tests" / "data" / "AR0500SR.map.scen"), "x.scen"]),
                    "--limit", rng.choice(["1", "0", "-2", "x"]), "--planner", "astar",
                    f"--{rng.choice(['alpha', 'beta', 'chunk'])}={rng.choice(OPTION_VALUES)}"]
        else:
            argv = ["bench", "small", "--planners", rng.choice(["astar,astar", "", ",", "nope", "astar"]),
                    f"--runs={rng.choice(['0', '-1', 'x', '1e9'])}", "-o", rng.choice(outs)]
        code = check(argv, capsys)
        if cmd == "bench":
            assert code == 2  # every bench line above has a bad option: nothing is run


# ---------------------------------------------------------------- odd but valid worlds
def _odd_world(rng: random.Random) -> dict:
    res = rng.choice([0.05, 0.1, 0.5, 1.0, 1e-3])
    nx, ny = rng.choice([(1, 1), (2, 50), (40, 40), (100, 60)])
    w, h = nx * res, ny * res
    ox, oy = rng.choice([(0.0, 0.0), (-5.0, 3.0), (9.99e6 - w, -9.99e6)])  # obstacles stay within 1e7
    obs = []
    for _ in range(rng.randint(0, 6)):
        cx, cy = ox + rng.uniform(-0.5, 1.5) * w, oy + rng.uniform(-0.5, 1.5) * h
        kind = rng.choice(["box", "circle", "polygon"])
        s = rng.choice([res / 10, res, w / 3, 10 * w])
        if kind == "box":
            obs.append({"type": "box", "center": [cx, cy], "size": [s, rng.choice([s, res / 7])],
                        "angle": rng.uniform(-10, 10)})
        elif kind == "circle":
            obs.append({"type": "circle", "center": [cx, cy], "radius": s})
        else:
            obs.append({"type": "polygon", "points": [[cx, cy], [cx + s, cy], [cx, cy + s]]})
    start = [ox + rng.uniform(0, 1) * w, oy + rng.uniform(0, 1) * h]
    goal = start if rng.random() < 0.15 else [ox + rng.uniform(0, 1) * w, oy + rng.uniform(0, 1) * h]
    robot = {"radius": rng.choice([0.0, res / 3, 0.25 * w, 2 * w])}
    return {"name": rng.choice(["odd", "../odd", "a b", "ü"]), "workspace": {"width": w, "height": h,
            "resolution": res, "origin": [ox, oy]}, "robot": robot, "start": start, "goal": goal,
            "obstacles": obs}


@pytest.mark.parametrize("seed", range(4))
def test_odd_valid_worlds_plan(tmp_path, capsys, seed):
    rng = random.Random(7000 + seed)
    for i in range(8):
        d = _odd_world(rng)
        f = tmp_path / f"odd{i}.yaml"
        f.write_text(_dump(d))
        planner = rng.choice(["astar", "hmnhs", "mnhs", "rrtconnect"])
        code = check(["plan", f, "--planner", planner, "--time-limit", "0.3", "--json"], capsys,
                     f"({d!r:.400})")
        assert code in (0, 1), f"a valid world is not an input error: {d!r:.400}"


# ---------------------------------------------------------------- campaign files
CAMPAIGN = {"name": "c", "worlds": ["small", {"world": "small", "query": 0}], "runs": 2, "time_limit": 1.0,
            "seed": 1, "memory_mb": 1024, "retries": 1, "simplify": False,
            "planners": [{"planner": "hmnhs", "settings": {"alpha": 5, "chunk": 25}, "name": "h"}, "astar",
                         {"planner": "rrtconnect", "settings": {"range": 1.0}, "runs": 1, "time_limit": 0.5}]}


@pytest.mark.parametrize("seed", range(3))
def test_mutated_campaigns_are_campaign_errors(tmp_path, capsys, seed):
    from mnhs_ompl.bench.campaign import parse_campaign
    from mnhs_ompl.errors import MnhsError

    rng = random.Random(8000 + seed)
    for i in range(15):
        d = _mutate(CAMPAIGN, rng)
        try:
            c = parse_campaign(d, f"c{i}.yaml", base_dir=tmp_path)
        except MnhsError as e:
            assert "\n" not in str(e) and str(e).startswith(f"c{i}.yaml"), str(e)
        else:
            assert c.tasks()  # a campaign that parses can be planned
