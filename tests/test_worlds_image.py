"""Occupancy images (PNG/PGM, dark = obstacle) and ROS map_server maps (issue 2): round trips, map_server
semantics, default endpoints and error cases. Every picture is written by the test with Pillow."""

import math

import numpy as np
import pytest
import yaml
from PIL import Image

from mnhs_ompl.errors import WorldError
from mnhs_ompl.worlds import load_world
from mnhs_ompl.worlds.image_world import load_image_world
from mnhs_ompl.worlds.model import Pose, Robot
from mnhs_ompl.worlds.raster import border_band, dilate_cells


def _grey(rng, h, w):
    g = rng.integers(0, 256, (h, w)).astype(np.uint8)
    g[rng.random((h, w)) < 0.5] = 255
    return g


@pytest.mark.parametrize("suffix", [".png", ".pgm"])
def test_grey_image_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(1)
    g = _grey(rng, 23, 37)
    p = tmp_path / f"occ{suffix}"
    Image.fromarray(g, "L").save(p)
    w = load_world(p)
    assert (w.kind, w.nx, w.ny, w.resolution, w.walled) == ("grid", 37, 23, 0.05, True)
    assert w.width == pytest.approx(37 * 0.05) and w.height == pytest.approx(23 * 0.05)
    # dark (< 50 % of full scale: grey 0-127) = obstacle; picture row 0 is the top (iy = ny - 1)
    assert np.array_equal(w.occupancy, (g < 128)[::-1])
    assert np.array_equal(w.grid_blocked, w.occupancy)
    r = w.robot.inflation / w.resolution
    assert np.array_equal(w.cspace.blocked, dilate_cells(w.occupancy, r) | border_band(w.shape, r))
    assert w.robot == Robot(0.25)  # the YAML format's default robot


def test_colour_alpha_16bit_and_bilevel_images(tmp_path):
    px = np.array(
        [
            [
                [255, 0, 0, 255],
                [0, 255, 0, 255],
                [0, 0, 255, 255],
                [127, 127, 127, 255],
                [128, 128, 128, 255],
                [0, 0, 0, 0],
                [0, 0, 0, 255],
                [0, 0, 0, 100],
            ]
        ],
        np.uint8,
    )
    # luma: red 76, green 150, blue 29 -> blocked, free, blocked; grey 127 blocked, 128 free;
    # transparent black over white is white (free); alpha 100 black over white is 155 (free)
    expect = np.array([[True, False, True, True, False, False, True, False]])
    Image.fromarray(px, "RGBA").save(tmp_path / "rgba.png")
    Image.fromarray(px[:, :, :3], "RGB").save(tmp_path / "rgb.png")
    one = dict(resolution=1.0, robot=Robot(0.0))
    assert np.array_equal(load_image_world(tmp_path / "rgba.png", **one).occupancy, expect)
    rgb_expect = expect.copy()
    rgb_expect[0, [5, 7]] = True  # without alpha those pixels are black
    assert np.array_equal(load_image_world(tmp_path / "rgb.png", **one).occupancy, rgb_expect)
    Image.fromarray(np.array([[0, 32767, 32768, 65535]], np.uint16)).save(tmp_path / "deep.png")
    assert load_image_world(tmp_path / "deep.png", **one).occupancy.tolist() == [[True, True, False, False]]
    Image.fromarray(np.array([[0, 255], [255, 255]], np.uint8)).convert("1").save(tmp_path / "bw.png")
    assert load_image_world(tmp_path / "bw.png", **one).occupancy.tolist() == [[False, False], [True, False]]
    pal = Image.fromarray(np.array([[0, 1]], np.uint8), "P")
    pal.putpalette([255, 255, 255, 0, 0, 0])  # index 0 white, 1 black
    pal.save(tmp_path / "pal.png")
    assert load_image_world(tmp_path / "pal.png", **one).occupancy.tolist() == [[False, True]]


def brute_default_endpoints(world):
    free = ~world.cspace.blocked
    ny, nx = free.shape
    best = []
    for cu, cv in ((0, 0), (nx, ny)):
        cand = [
            ((ix + 0.5 - cu) ** 2 + (iy + 0.5 - cv) ** 2, iy, ix)
            for iy in range(ny)
            for ix in range(nx)
            if free[iy, ix]
        ]
        _, iy, ix = min(cand)
        best.append(world.cspace.cell_center(ix, iy))
    return best


def test_default_start_goal_are_the_free_cells_nearest_the_corners(tmp_path):
    rng = np.random.default_rng(4)
    g = np.full((40, 50), 255, np.uint8)
    g[rng.random(g.shape) < 0.25] = 0
    g[25:, :30] = 0  # block the picture's bottom-left corner region (rows 25.. are the bottom)
    Image.fromarray(g).save(tmp_path / "m.png")
    w = load_image_world(tmp_path / "m.png", resolution=0.1, robot={"radius": 0.1})
    s, gl = brute_default_endpoints(w)
    assert (w.start.x, w.start.y) == pytest.approx(s) and (w.goal.x, w.goal.y) == pytest.approx(gl)
    assert w.cspace.is_free_point(*w.start.xy) and w.cspace.is_free_point(*w.goal.xy)
    assert w.start.yaw == pytest.approx(math.atan2(w.goal.y - w.start.y, w.goal.x - w.start.x))
    # fully blocked: loads anyway, endpoints at the corner cells
    Image.fromarray(np.zeros((5, 6), np.uint8)).save(tmp_path / "black.png")
    b = load_image_world(tmp_path / "black.png", resolution=1.0)
    assert (b.start.x, b.start.y, b.goal.x, b.goal.y) == (0.5, 0.5, 5.5, 4.5)


def test_given_start_goal_robot_and_errors(tmp_path):
    g = np.full((20, 30), 255, np.uint8)
    g[5:10, 5:10] = 0
    p = tmp_path / "m.pgm"
    Image.fromarray(g).save(p)
    w = load_image_world(
        p, resolution=0.1, robot=Robot(0.2, 0.05), start=(0.5, 0.5), goal=Pose(2.5, 1.5, 1.0)
    )
    assert (w.start, w.goal, w.robot) == (Pose(0.5, 0.5, 0.0), Pose(2.5, 1.5, 1.0), Robot(0.2, 0.05))
    # start inside the dark square (picture rows 5-9 -> iy 10-14): not a load error
    inside = load_image_world(p, resolution=0.1, start=(0.75, 1.25))
    assert not inside.cspace.is_free_point(*inside.start.xy)
    cases = [
        (dict(resolution=-0.1), "resolution", -0.1),
        (dict(resolution=0), "resolution", 0),
        (dict(resolution="1"), "resolution", "1"),
        (dict(start=(3.5, 0.5)), "start", [3.5, 0.5]),
        (dict(goal=(0.5, -0.01)), "goal", [0.5, -0.01]),
        (dict(start="corner"), "start", "corner"),
        (dict(robot={"radius": -1}), "robot.radius", -1.0),
        (dict(robot=3), "robot", 3),
    ]
    for kw, field, value in cases:
        kw = {"resolution": 0.1, **kw}
        with pytest.raises(WorldError) as ei:
            load_image_world(p, **kw)
        assert (ei.value.file, ei.value.field, ei.value.value) == (str(p), field, value), kw
        assert str(p) in str(ei.value) and f"'{field}'" in str(ei.value)


def test_unreadable_images(tmp_path):
    p = tmp_path / "junk.png"
    p.write_bytes(b"\x89PNG\r\n\x1a\n" + b"not really a png" * 10)
    q = tmp_path / "text.pgm"
    q.write_text("hello")
    good = tmp_path / "good.png"
    Image.fromarray(np.zeros((50, 50), np.uint8)).save(good)
    cut = tmp_path / "cut.png"
    cut.write_bytes(good.read_bytes()[:60])
    for f in (p, q, cut):
        with pytest.raises(WorldError) as ei:
            load_world(f)
        e = ei.value
        assert (e.file, e.field, e.value) == (str(f), "image", str(f))
        assert "cannot read image" in str(e)
    with pytest.raises(WorldError, match="not found"):
        load_world(tmp_path / "none.png")


def test_an_image_refused_by_the_size_cap_is_closed(tmp_path):
    import gc
    import warnings

    from mnhs_ompl.worlds.fields import MAX_CELLS_PER_SIDE

    tall = tmp_path / "tall.png"
    Image.fromarray(np.full((MAX_CELLS_PER_SIDE + 1, 1), 255, np.uint8)).save(tall)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with pytest.raises(WorldError, match="per side") as ei:
            load_world(tall)
        del ei
        gc.collect()
    assert not [w for w in seen if issubclass(w.category, ResourceWarning)]


# ---------------------------------------------------------------- ROS map_server
def _ros(tmp_path, pixels, mode_img, **keys):
    sub = tmp_path / "maps"
    sub.mkdir(exist_ok=True)
    Image.fromarray(pixels, mode_img).save(sub / "map.png" if mode_img != "L" else sub / "map.pgm")
    data = {
        "image": "maps/map.png" if mode_img != "L" else "maps/map.pgm",
        "resolution": 0.1,
        "origin": [-1.0, 2.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    data.update(keys)
    data = {k: v for k, v in data.items() if v is not KeyError}
    y = tmp_path / "map.yaml"
    y.write_text(yaml.safe_dump(data))
    return y


def _expected_grey(v, negate, occ_th, free_th):
    # map_server: p = (255 - v) / 255, or v / 255 when negated; free iff p < free_thresh and not occupied
    p = v / 255.0 if negate else (255.0 - v) / 255.0
    return ~((p < free_th) & ~(p > occ_th))


@pytest.mark.parametrize(
    "negate,occ_th,free_th",
    [(0, 0.65, 0.196), (1, 0.65, 0.196), (0, 0.9, 0.5), (1, 0.3, 0.1), (True, 0.65, 0.196)],
)
@pytest.mark.parametrize("mode", ["trinary", "scale", None])
def test_ros_grey_map_thresholds_and_negate(tmp_path, negate, occ_th, free_th, mode):
    v = np.arange(256, dtype=np.uint8).reshape(16, 16)
    y = _ros(
        tmp_path,
        v,
        "L",
        negate=negate,
        occupied_thresh=occ_th,
        free_thresh=free_th,
        mode=mode if mode else KeyError,
    )
    w = load_world(y)
    assert (w.kind, w.resolution, w.origin, w.nx, w.ny) == ("grid", 0.1, (-1.0, 2.0), 16, 16)
    assert w.bounds == pytest.approx((-1.0, 2.0, 0.6, 3.6))
    assert np.array_equal(w.occupancy, _expected_grey(v.astype(float), negate, occ_th, free_th)[::-1])


def test_ros_raw_mode(tmp_path):
    v = np.arange(256, dtype=np.uint8).reshape(16, 16)
    w = load_world(_ros(tmp_path, v, "L", mode="raw", free_thresh=0.196))
    # raw publishes the value itself: 0-100 a percentage (free below free_thresh), above 100 unknown
    assert np.array_equal(w.occupancy, ~(v < 20)[::-1])
    w = load_world(_ros(tmp_path, v, "L", mode="raw", negate=1, free_thresh=0.5))
    nv = 255 - v.astype(int)
    assert np.array_equal(w.occupancy, ~((nv <= 100) & (nv < 50))[::-1])


def test_ros_alpha_is_averaged_in_trinary_mode_only(tmp_path):
    # transparent white: trinary averages alpha in ((3*255 + 0) / 4 -> p = 0.25, unknown -> blocked);
    # scale averages RGB only (p = 0 -> free). Opaque white is free in both, opaque black blocked.
    px = np.array([[[255, 255, 255, 0], [255, 255, 255, 255], [0, 0, 0, 255]]], np.uint8)
    tri = load_world(_ros(tmp_path, px, "RGBA", mode="trinary"))
    sca = load_world(_ros(tmp_path, px, "RGBA", mode="scale"))
    assert tri.occupancy.tolist() == [[True, False, True]]
    assert sca.occupancy.tolist() == [[False, False, True]]
    rgb = load_world(
        _ros(tmp_path, np.array([[[255, 255, 255], [200, 230, 255], [10, 250, 10]]], np.uint8), "RGB")
    )
    # RGB: the mean of the three channels: 255 free, 228.3 free, 90 blocked
    assert rgb.occupancy.tolist() == [[False, False, True]]


def test_ros_extras_start_goal_robot(tmp_path):
    v = np.full((10, 20), 254, np.uint8)
    v[2:5, 8:12] = 0
    y = _ros(
        tmp_path,
        v,
        "L",
        start=[-0.5, 2.5, 0.3],
        goal={"x": 0.5, "y": 2.5},
        robot={"radius": 0.1},
        name="lab",
        description="our lab",
    )
    w = load_world(y)
    assert (w.name, w.description, w.start, w.goal, w.robot) == (
        "lab",
        "our lab",
        Pose(-0.5, 2.5, 0.3),
        Pose(0.5, 2.5, 0.0),
        Robot(0.1),
    )
    d = load_world(_ros(tmp_path, v, "L", negate=KeyError, occupied_thresh=KeyError, free_thresh=KeyError))
    assert d.name == "map" and d.occupancy.sum() == 12  # map_saver's defaults apply
    assert d.cspace.is_free_point(*d.start.xy) and d.cspace.is_free_point(*d.goal.xy)


ROS_BAD = [
    (dict(colour="red"), "colour", "red"),
    (dict(negate=2), "negate", 2),
    (dict(negate="yes"), "negate", "yes"),
    (dict(mode="binary"), "mode", "binary"),
    (dict(occupied_thresh=1.5), "occupied_thresh", 1.5),
    (dict(free_thresh="low"), "free_thresh", "low"),
    (dict(free_thresh=0.8), "free_thresh", 0.8),  # above occupied_thresh
    (dict(resolution=-0.05), "resolution", -0.05),
    (dict(resolution=KeyError), "resolution", None),
    (dict(origin=[0, 0]), "origin", [0, 0]),
    (dict(origin="zero"), "origin", "zero"),
    (dict(image=5), "image", 5),
    (dict(image="maps/none.png"), "image", "maps/none.png"),
    (dict(start=[99, 2.5]), "start", [99.0, 2.5]),
    (dict(goal=[0.0]), "goal", [0.0]),
    (dict(robot={"radius": "big"}), "robot.radius", "big"),
]


@pytest.mark.parametrize("keys,field,value", ROS_BAD, ids=[b[1] + "=" + repr(b[2]) for b in ROS_BAD])
def test_ros_errors_name_file_field_value(tmp_path, keys, field, value):
    y = _ros(tmp_path, np.full((4, 4), 255, np.uint8), "L", **keys)
    with pytest.raises(WorldError) as ei:
        load_world(y)
    e = ei.value
    shown = str(tmp_path / value) if field == "image" and isinstance(value, str) else value
    assert (e.file, e.field, e.value) == (str(y), field, shown)
    assert str(y) in str(e) and f"'{field}'" in str(e)


def test_ros_unreadable_image(tmp_path):
    y = _ros(tmp_path, np.full((4, 4), 255, np.uint8), "L")
    (tmp_path / "maps" / "map.pgm").write_bytes(b"P5\n4 4\n255\n\x00")  # truncated pixel data
    with pytest.raises(WorldError) as ei:
        load_world(y)
    assert (ei.value.file, ei.value.field) == (str(y), "image") and "cannot read image" in str(ei.value)
