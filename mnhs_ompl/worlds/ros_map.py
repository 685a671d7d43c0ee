"""ROS map_server maps: a YAML file naming an image, with resolution, origin and thresholds (issue 2).

Pixel classification follows ROS 1 map_server (``image_loader.cpp``) exactly:

- the pixel's channels are averaged: grey = 1 channel, RGB = 3, RGBA = 4 in ``trinary`` mode (alpha is
  averaged in, as map_server does "to preserve existing behavior") and 3 in ``scale``/``raw`` mode;
- ``negate: 1`` replaces the average ``v`` by ``255 - v``;
- ``trinary`` (the default) and ``scale``: ``p = (255 - v) / 255``; occupied if ``p > occupied_thresh``,
  free if ``p < free_thresh``, otherwise unknown (``scale`` would publish a value 1-99 there);
- ``raw``: the value ``int(v)`` is published as is: 0-100 an occupancy percentage, above 100 unknown;
  we apply ``free_thresh`` to ``value / 100``.

Our planning grid is binary: occupied *and unknown* cells are blocked (a robot should not plan through
space nobody has seen), and so is an in-between ``scale`` value; only free cells are free. In effect a
cell is free iff ``p < free_thresh`` (``occupied_thresh`` is checked and kept but cannot free a cell).
The image path is relative to the YAML file. Row 0 of the picture is the top, so rows are flipped:
cell ``(0, 0)`` is the bottom-left pixel, at ``origin``. The origin's yaw is read but ignored, as
costmap_2d and most of ROS ignore it: the world frame is the map's axis-aligned grid frame.

Deliberate leniency: map_server requires ``negate``, ``occupied_thresh`` and ``free_thresh``; we default
them to the values map_saver writes (0, 0.65, 0.196).

Our extra keys, all optional, with the shapes of the YAML world format: ``start``, ``goal`` (``[x, y]``,
``[x, y, yaw]`` or ``{x, y, yaw}`` in metres), ``robot`` (``radius``, ``clearance``, ...), ``name``,
``description``. Without start/goal the default rule of ``mnhs_ompl.worlds.gridworld`` applies.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mnhs_ompl.worlds.fields import parse_pose, parse_resolution, parse_robot, world_reader
from mnhs_ompl.worlds.gridworld import make_grid_world
from mnhs_ompl.worlds.image_world import image_channels, read_image
from mnhs_ompl.worlds.model import World

__all__ = ["load_ros_map", "classify_pixels", "ROS_FIELDS", "MODES"]

ROS_FIELDS = {
    "image",
    "resolution",
    "origin",
    "occupied_thresh",
    "free_thresh",
    "negate",
    "mode",
    "start",
    "goal",
    "robot",
    "name",
    "description",
}
MODES = ("trinary", "scale", "raw")
DEFAULTS = {"occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0, "mode": "trinary"}


def classify_pixels(
    pixels: np.ndarray, *, occupied_thresh: float, free_thresh: float, negate: bool, mode: str = "trinary"
) -> np.ndarray:
    """map_server's classification of ``uint8 [row, col, channel]`` pixels -> int8 occupancy values.

    Returns the value map_server would publish (0 free, 100 occupied, -1 unknown, 1-99 for ``scale``;
    the raw value for ``raw``), with rows still in picture order.
    """
    n_channels = pixels.shape[2]
    avg_channels = n_channels if (mode == "trinary" or n_channels in (1, 3)) else n_channels - 1
    px = pixels.astype(np.float64)
    color_avg = px[:, :, :avg_channels].sum(axis=2) / avg_channels
    alpha = np.ones(color_avg.shape) if n_channels == 1 else px[:, :, n_channels - 1]
    if negate:
        color_avg = 255.0 - color_avg
    if mode == "raw":
        # map_server assigns the double to an unsigned char (truncation), published as int8
        return np.trunc(color_avg).astype(np.uint8).view(np.int8)
    occ = (255.0 - color_avg) / 255.0
    out = np.full(occ.shape, -1, dtype=np.int8)
    occupied = occ > occupied_thresh
    free = ~occupied & (occ < free_thresh)
    out[occupied] = 100
    out[free] = 0
    if mode == "scale":
        mid = ~occupied & ~free & ~(alpha < 1.0)
        ratio = (occ[mid] - free_thresh) / (occupied_thresh - free_thresh)
        out[mid] = (1 + 98 * ratio).astype(np.int8)
    return out


def _blocked_from_values(values: np.ndarray, mode: str, free_thresh: float) -> np.ndarray:
    if mode == "raw":
        v = values.view(np.uint8).astype(np.int64)
        return ~((v <= 100) & (v / 100.0 < free_thresh))
    return values != 0


def load_ros_map(path: str | Path, data: Any) -> World:
    """A ``World(kind="grid")`` from a map_server YAML file at ``path`` whose parsed content is ``data``."""
    path = Path(path)
    file = str(path)
    rd = world_reader(file)
    rd.mapping(data, None, ROS_FIELDS)
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise rd.err("image", image, "expected the image file name (relative to the YAML file)")
    res = parse_resolution(rd, data, "resolution", "resolution")
    origin = rd.vector(data, "origin", "origin", 3)  # [x, y, yaw]; the yaw is ignored (module docstring)
    occ_th, free_th = (rd.number(data, k, k, default=DEFAULTS[k], lo=0.0, hi=1.0)
                       for k in ("occupied_thresh", "free_thresh"))
    if free_th > occ_th:
        raise rd.err("free_thresh", free_th, f"must not exceed occupied_thresh ({occ_th:g})")
    negate = data.get("negate", DEFAULTS["negate"])
    if negate not in (0, 1) or not isinstance(negate, (int, bool)):
        raise rd.err("negate", negate, "expected 0 or 1 (or true/false)")
    mode = data.get("mode", DEFAULTS["mode"])
    if mode not in MODES:
        raise rd.err("mode", mode, f"expected one of {', '.join(MODES)}")
    name = rd.text(data, "name", "name", default=path.stem)
    desc = rd.text(data, "description", "description", default="")
    robot = parse_robot(rd, data)
    start = parse_pose(rd, data, "start") if "start" in data else None
    goal = parse_pose(rd, data, "goal") if "goal" in data else None

    img_path = Path(image) if Path(image).is_absolute() else path.parent / image
    img = read_image(img_path, file=file, field="image")
    values = classify_pixels(
        image_channels(img), occupied_thresh=occ_th, free_thresh=free_th, negate=bool(negate), mode=mode
    )
    blocked = _blocked_from_values(values, mode, free_th)[::-1]
    desc = desc or (f"ROS map {path.name}: {img_path.name} {img.size[0]}x{img.size[1]} px, "
                     f"{res:g} m/px, mode {mode}, negate {int(negate)}")
    return make_grid_world(blocked, name=name or path.stem, source=file, resolution=res,
                           origin=(origin[0], origin[1]), robot=robot, start=start, goal=goal,
                           description=desc)
