"""Pictures of an execution (issue 5, "Command line and pictures").

``plot_execution``: a top-down PNG of the world (``mnhs_ompl.draw.draw_world``) with the planned path,
the driven trajectory and the first contact (``draw_execution`` draws a run on any axes, e.g. one panel
of a grid of runs). ``GifRecorder``: an optional headless video, frames from pybullet's TinyRenderer
(``ER_TINY_RENDERER``, no display or GPU needed) written as a GIF with Pillow.
The camera follows the robot from behind and above in large worlds and shows the whole arena in
small ones (at most ``SMALL_WORLD`` metres across).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from sim._pb import p

from mnhs_ompl.draw import draw_path, save, world_figure

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import World
    from sim.robot import DiffDriveRobot
    from sim.execution import ExecutionReport
    from sim.world import SimWorld

SMALL_WORLD = 12.0


def plot_execution(world: World, report: ExecutionReport, path: str | Path, *,
                   title: str | None = None) -> Path:
    """Write the top-down picture of a run to ``path`` (PNG) and return the path."""
    fig, ax = world_figure(world, title=f"{title or world.name}\n{headline(report)}")
    draw_execution(ax, world, report)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    return save(fig, path)


def headline(report: ExecutionReport) -> str:
    """One line: status, contacts, min clearance, max deviation, simulated time."""
    return (f"{report.status}: contacts {report.contacts}, min clearance "
            f"{_fmt(report.min_clearance)} m, max deviation {report.max_deviation:.3f} m, "
            f"{report.sim_time_s:.1f} s")


def draw_execution(ax, world: World, report: ExecutionReport, *, lw: float = 1.4,
                   marker_size: float = 13) -> None:
    """Planned path, driven trajectory, first contact and the robot's final pose on an axes that already
    shows the world (``mnhs_ompl.draw.draw_world``); for a figure of one run or a grid of runs."""
    draw_path(ax, [w[:2] for w in report.waypoints], color="tab:blue", lw=0.85 * lw, ls="--", marker=".",
              ms=4 * lw / 1.4, label="planned path")
    tr = report.trajectory
    draw_path(ax, tr[:, :2], color="tab:orange", lw=lw, label="driven", zorder=6)
    if report.first_contact is not None:
        c = report.first_contact
        ax.plot(c.x, c.y, "X", color="m", ms=marker_size, mec="k", zorder=8,
                label=f"first contact (obstacle {c.obstacle}, t={c.t:.1f} s)")
    if len(tr):
        x, y, yaw = tr[-1, :3]
        r = world.robot.radius
        ax.add_patch(_disc(x, y, r))
        ax.plot([x, x + r * math.cos(yaw)], [y, y + r * math.sin(yaw)], color="k", lw=1, zorder=7)


def _disc(x: float, y: float, r: float):
    from matplotlib.patches import Circle

    return Circle((x, y), r, facecolor=(1.0, 0.6, 0.1, 0.4), edgecolor="k", lw=0.8, zorder=7)


def _fmt(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3f}"


class GifRecorder:
    """Collect TinyRenderer frames during a run (pass ``recorder.frame`` as ``on_frame``); ``save``."""

    def __init__(self, width: int = 320, height: int = 240, max_frames: int = 150):
        self.width = width
        self.height = height
        self.max_frames = max_frames
        self.frames: list[np.ndarray] = []
        self.times: list[float] = []

    def frame(self, sim: SimWorld, robot: DiffDriveRobot, t: float) -> None:
        if len(self.frames) >= self.max_frames:
            return
        w = sim.world
        x, y, yaw = robot.pose()
        if max(w.width, w.height) <= SMALL_WORLD:
            x0, y0, x1, y1 = w.bounds
            target = [(x0 + x1) / 2, (y0 + y1) / 2, 0.0]
            dist, cam_yaw, pitch = 1.25 * max(w.width, w.height), 0.0, -70.0
        else:
            target = [x, y, 0.0]
            dist, cam_yaw, pitch = max(3.0, 14 * robot.spec.radius), math.degrees(yaw) - 90.0, -45.0
        view = p.computeViewMatrixFromYawPitchRoll(target, dist, cam_yaw, pitch, 0.0, 2,
                                                   physicsClientId=sim.client)
        proj = p.computeProjectionMatrixFOV(55.0, self.width / self.height, 0.05, 4 * dist + 10.0,
                                            physicsClientId=sim.client)
        img = p.getCameraImage(self.width, self.height, view, proj, renderer=p.ER_TINY_RENDERER,
                               physicsClientId=sim.client)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (self.height, self.width, 4))
        self.frames.append(rgba[:, :, :3].copy())
        self.times.append(t)

    def save(self, path: str | Path, frame_s: float) -> Path:
        from PIL import Image

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not self.frames:
            raise ValueError("no frames were recorded")
        images = [Image.fromarray(f).quantize(colors=128) for f in self.frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=max(int(1000 * frame_s), 20),
                       loop=0, optimize=True)
        return path


def frame_interval(sim_time_estimate: float, max_frames: int = 150) -> float:
    """Simulated seconds between frames so that a run of the estimated length fits in ``max_frames``."""
    return max(0.25, sim_time_estimate / max_frames)
