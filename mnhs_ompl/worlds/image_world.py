"""Occupancy-image worlds: a PNG or PGM picture where dark pixels are obstacles (the paper's input).

A pixel is an obstacle when its intensity is below 50 % of full scale: grey level 0-127 of 0-255
(0-32767 for 16-bit images). Colour pictures are first reduced to grey by Pillow's luma conversion
(L = 0.299 R + 0.587 G + 0.114 B); transparent pixels are composited over white, so what is not drawn is
free. One pixel is one unit cell of ``resolution`` metres. Rows are flipped so that ``iy = 0`` is the
bottom row of the picture and y grows upwards, as in ROS map_server.

A picture carries no start or goal: unless given, they are chosen by the rule of
``mnhs_ompl.worlds.gridworld`` (the free C-space cells nearest the bottom-left and top-right corners).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from mnhs_ompl.errors import WorldError
from mnhs_ompl.filenames import special_file
from mnhs_ompl.worlds.fields import MAX_RESOLUTION, MIN_RESOLUTION, check_grid_size, pose_arg, robot_arg
from mnhs_ompl.worlds.gridworld import make_grid_world
from mnhs_ompl.worlds.model import Pose, Robot, World

__all__ = ["load_image_world", "read_image", "image_channels", "DARK_THRESHOLD"]

#: fraction of full-scale intensity below which a pixel is an obstacle
DARK_THRESHOLD = 0.5


def read_image(path: str | Path, *, file: str | Path | None = None, field: str = "image"):
    """Open and fully decode an image with Pillow; any failure is a ``WorldError`` (file, field, value)."""
    from PIL import Image

    path = Path(path)
    where = str(file if file is not None else path)
    special = special_file(path)
    if special:
        raise WorldError(where, field, str(path), special)
    try:
        with warnings.catch_warnings():
            # Pillow warns (on stderr) above 89 Mpx and refuses above 179 Mpx; the refusal stays an
            # error below, the warning is noise on a run that succeeds (our own caps: fields.check_grid_size)
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img = Image.open(path)
            try:
                # the size is in the header: refuse a huge picture before decoding it
                w, h = img.size
                if w == 0 or h == 0:
                    raise WorldError(where, field, str(path), f"image has no pixels ({w}x{h})")
                check_grid_size(where, field, w, h, what="pixels")
                img.load()
            except BaseException:
                img.close()  # a refused image must not leave its file open (ResourceWarning)
                raise
    except FileNotFoundError:
        raise WorldError(where, field, str(path), "image file not found") from None
    except IsADirectoryError:
        raise WorldError(where, field, str(path), "is a directory, not an image") from None
    except (OSError, ValueError, SyntaxError, EOFError, MemoryError, Image.DecompressionBombError) as e:
        if isinstance(e, WorldError):
            raise
        # Pillow reports unknown formats as UnidentifiedImageError (an OSError), truncated data as
        # OSError or EOFError, bad PGM headers as ValueError/SyntaxError
        raise WorldError(where, field, str(path), f"cannot read image: {e}") from None
    return img


def _is_16bit(img) -> bool:
    return img.mode in ("I", "I;16", "I;16B", "I;16L", "I;16N")


def image_channels(img) -> np.ndarray:
    """Pixels as ``uint8 [row, col, channel]`` with 1 (grey), 3 (RGB) or 4 (RGBA) channels.

    This is what SDL_image hands ROS map_server: grey stays one channel, 16-bit grey keeps its high
    byte, grey + alpha becomes RGBA. Palette pictures are expanded to their colours (map_server would
    read the palette index: a known map_server defect we do not copy).
    """
    mode = img.mode
    if _is_16bit(img):
        a = np.asarray(img, dtype=np.int64)
        return np.clip(a >> 8, 0, 255).astype(np.uint8)[:, :, None]
    if mode == "F":
        a = np.asarray(img, dtype=np.float64)
        return np.clip(np.round(a), 0, 255).astype(np.uint8)[:, :, None]
    if mode in ("1", "L"):
        return np.asarray(img.convert("L"), dtype=np.uint8)[:, :, None]
    has_alpha = mode in ("RGBA", "LA", "PA", "La", "RGBa") or (mode == "P" and "transparency" in img.info)
    return np.asarray(img.convert("RGBA" if has_alpha else "RGB"), dtype=np.uint8)


def dark_pixels(img) -> np.ndarray:
    """``[row, col]`` True where a pixel is darker than ``DARK_THRESHOLD`` (rows as in the picture)."""
    if _is_16bit(img):
        return np.asarray(img, dtype=np.int64) < DARK_THRESHOLD * 65535
    if img.mode in ("1", "L"):
        return np.asarray(img.convert("L"), dtype=np.float64) < DARK_THRESHOLD * 255
    from PIL import Image

    rgba = img.convert("RGBA")
    white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
    grey = Image.alpha_composite(white, rgba).convert("L")
    return np.asarray(grey, dtype=np.float64) < DARK_THRESHOLD * 255


def load_image_world(
    path: str | Path,
    *,
    resolution: float = 0.05,
    robot: Robot | dict | None = None,
    start: Pose | tuple | None = None,
    goal: Pose | tuple | None = None,
    origin: tuple[float, float] = (0.0, 0.0),
    name: str | None = None,
) -> World:
    """A ``World(kind="grid")`` from a PNG/PGM picture: dark pixels are obstacles, one pixel per cell.

    ``robot`` defaults to the YAML format's default robot (a disc of 0.25 m, no clearance); ``start`` and
    ``goal`` (a Pose or ``(x, y[, yaw])`` in metres) default to the rule in the module docstring.
    """
    path = Path(path)
    file = str(path)
    if (
        isinstance(resolution, bool)
        or not isinstance(resolution, (int, float))
        or not math.isfinite(resolution)
    ):
        raise WorldError(file, "resolution", resolution, "expected a finite number (metres per pixel)")
    if resolution <= 0:
        raise WorldError(file, "resolution", resolution, "must be positive")
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        raise WorldError(file, "resolution", resolution, f"must be in [{MIN_RESOLUTION:g}, {MAX_RESOLUTION:g}]")
    rob = robot_arg(robot, file)
    sp = pose_arg(start, file, "start")
    gp = pose_arg(goal, file, "goal")
    img = read_image(path)
    desc = (f"occupancy image {path.name} ({img.size[0]}x{img.size[1]} px, "
            f"dark < {DARK_THRESHOLD:.0%} = obstacle)")
    return make_grid_world(dark_pixels(img)[::-1], name=name or path.stem, source=file,
                           resolution=float(resolution), origin=(float(origin[0]), float(origin[1])),
                           robot=rob, start=sp, goal=gp, description=desc)
