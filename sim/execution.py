"""Execute a planned path in pybullet and report what happened (issue 5, "What an execution reports").

Physics runs at 240 Hz (``TIME_STEP``); the controller runs every physics step. Every step the robot's
pybullet contact points with obstacle bodies (never the ground) are read; a step *touches* an obstacle
when any of its contact points has a contact distance <= 0 (Bullet also lists points a little apart,
which are not touches). Report fields:

- ``contacts``: number of physics steps in which the robot touches any obstacle (or wall);
  ``contact_events``: number of distinct touches (maximal runs of touching steps, per obstacle);
- ``first_contact``: where (the contact point on the robot), when, and which obstacle (index into
  ``world.obstacles``; -1 for the workspace walls), or None;
- ``min_clearance``: least distance in metres from the robot to any obstacle over the run (pybullet
  ``getClosestPoints`` every step against the bodies its broadphase finds near the robot; negative = depth
  of penetration), or None when nothing came within the query distance ``clearance_query``;
- ``max_deviation``: largest distance from the robot's centre to the planned polyline, over all steps;
- ``path_margin``: least distance from the body to any obstacle along the *planned* path (before
  driving; the controller tightens its stops and turns where it is small, ``sim.margin``);
- ``max_speed``, ``max_yaw_rate``: the largest planar speed and yaw rate of the chassis, each averaged
  over 0.25 s (the chassis rocks a little between its casters; instantaneous readings jitter);
- ``status``: ``collision`` if anything was touched (even if the goal was reached), else ``reached`` if
  the robot came to rest within ``goal_tolerance`` of the last waypoint, else ``timeout`` (time limit, or
  no progress along the path for ``STALL_S`` simulated seconds; ``message`` says which).
"""
from __future__ import annotations

import math
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np
from sim._pb import p

from mnhs_ompl.errors import MnhsError
from mnhs_ompl.pathgeom import polyline_length, yaw_along
from sim.body import DEFAULT_BODY, body_radius
from sim.controller import FollowerParams, Limits, PathFollower, Polyline
from sim.margin import MarginProfile, margin_profile
from sim.robot import DiffDriveRobot, RobotSpec
from sim.world import TIME_STEP, SimWorld, build_world

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import World

STATUSES = ("reached", "collision", "timeout")
#: A run that makes no progress along its path for this long (simulated seconds) is stopped.
STALL_S = 10.0
#: A step touches an obstacle when a contact point is at most this far apart (metres).
TOUCH_DISTANCE = 0.0


@dataclass
class Contact:
    x: float
    y: float
    t: float
    obstacle: int
    robot_x: float
    robot_y: float


@dataclass
class ExecutionReport:
    world: str
    status: str
    reached: bool
    contacts: int
    contact_events: int
    first_contact: Contact | None
    min_clearance: float | None
    max_deviation: float
    sim_time_s: float
    path_length: float
    driven_length: float
    goal_error: float
    max_speed: float
    max_yaw_rate: float
    limits: Limits
    goal_tolerance: float
    clearance_query: float
    time_step: float = TIME_STEP
    wall_time_s: float = 0.0
    message: str = ""
    #: least distance (m) from the driven body to any obstacle along the planned path (sim.margin)
    path_margin: float | None = None
    #: driven trajectory, one row (x, y, yaw, t) every ``record_every`` physics steps and at the end
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)), repr=False)
    #: planned waypoints (x, y, yaw) as executed
    waypoints: list[tuple[float, float, float]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}; expected one of {STATUSES}")

    @property
    def ok(self) -> bool:
        return self.status == "reached"

    def summary(self) -> dict[str, Any]:
        """The headline numbers (what ``mnhs sim`` prints)."""
        return {k: getattr(self, k) for k in ("reached", "contacts", "min_clearance", "max_deviation",
                                              "sim_time_s", "status")}

    def to_json(self, *, trajectory: bool = True) -> dict[str, Any]:
        d = asdict(self)
        d["first_contact"] = asdict(self.first_contact) if self.first_contact else None
        d["limits"] = asdict(self.limits)
        d["waypoints"] = [[float(a) for a in w] for w in self.waypoints]
        if trajectory:
            d["trajectory"] = np.round(self.trajectory, 4).tolist()
        else:
            d.pop("trajectory")
        for k, v in d.items():
            if isinstance(v, (np.floating, np.integer)):
                d[k] = v.item()
        return d


def ideal_time(waypoints: Sequence[Sequence[float]], limits: Limits = Limits(),
               params: FollowerParams = FollowerParams()) -> float:
    """Simulated time of an ideal run: driving at full speed, turning at full rate, and one acceleration
    and one deceleration (linear and angular) at every stop point."""
    wps = _check_waypoints(waypoints)
    f = PathFollower(wps, limits, params)
    path = f.path
    turns = sum(path.turn_at(i) for i in range(1, path.n_segments))
    if path.n_segments:
        turns += abs(math.remainder(float(path.heading[0]) - wps[0][2], 2 * math.pi))
    return (path.length / limits.v_max + turns / limits.w_max
            + len(f.stops) * (limits.v_max / limits.a_max + limits.w_max / limits.alpha_max))


def default_max_time(waypoints: Sequence[Sequence[float]], limits: Limits = Limits(),
                     params: FollowerParams = FollowerParams()) -> float:
    """Twice the time of an ideal run (``ideal_time``) plus 10 s."""
    return 2.0 * ideal_time(waypoints, limits, params) + 10.0


#: Speeds are reported as averages over windows of this many steps (0.25 s): the chassis rocks a little
#: between its casters, so the instantaneous velocity of its centre jitters by a few per cent.
RATE_WINDOW = 60


def _window_rates(xy: np.ndarray, yaw: np.ndarray) -> tuple[float, float]:
    """Largest planar speed and yaw rate, each averaged over a RATE_WINDOW-step window."""
    k = min(RATE_WINDOW, len(xy) - 1)
    if k < 1:
        return 0.0, 0.0
    d = xy[k:] - xy[:-k]
    th = np.unwrap(yaw)
    dt = k * TIME_STEP
    return float(np.hypot(d[:, 0], d[:, 1]).max() / dt), float(np.abs(th[k:] - th[:-k]).max() / dt)


#: the longest simulated run (seconds): the trajectory buffers hold one row per 1/240 s step
MAX_SIM_TIME_S = 4 * 3600.0


def check_waypoints(world: World | None,
                    waypoints: Sequence[Sequence[float]]) -> list[tuple[float, float, float]]:
    """Waypoints as (x, y, yaw) tuples, or an MnhsError naming the first bad one: fewer than 2, not
    finite, or (given a world) outside its workspace. A missing yaw points along travel."""
    out = _check_waypoints(waypoints)
    if world is not None:
        x0, y0, x1, y1 = world.bounds
        tol = 1e-9 * max(x1 - x0, y1 - y0)
        for i, (x, y, _) in enumerate(out):
            if not (x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol):
                raise MnhsError(f"waypoint {i} ({x:g}, {y:g}) is outside the workspace "
                                f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] of world {world.name!r}")
    return out


def _check_waypoints(waypoints: Sequence[Sequence[float]]) -> list[tuple[float, float, float]]:
    out = []
    for i, w in enumerate(waypoints):
        if len(w) not in (2, 3):
            raise MnhsError(f"waypoint {i}: expected (x, y) or (x, y, yaw), got {w!r}")
        vals = [float(a) for a in w]
        if not all(math.isfinite(a) for a in vals):
            raise MnhsError(f"waypoint {i}: not finite: {w!r}")
        if len(vals) == 2:
            vals.append(math.nan)
        out.append((vals[0], vals[1], vals[2]))
    if not out:
        raise MnhsError("a path needs at least 1 waypoint, got none")
    if len(out) == 1:  # start == goal: a zero-length path (stay where you are)
        out.append(out[0])
    along = yaw_along([(x, y) for x, y, _ in out])
    for i in range(len(out)):  # a missing yaw points along travel
        if math.isnan(out[i][2]):
            out[i] = (out[i][0], out[i][1], float(along[i]))
    return out


def execute_path(world: World, waypoints: Sequence[Sequence[float]], *, max_time: float | None = None,
                 gui: bool = False, record_every: int = 24, limits: Limits = Limits(),
                 params: FollowerParams = FollowerParams(), stop_on_contact: bool = False,
                 frame_every: float | None = None,
                 on_frame: Callable[[SimWorld, DiffDriveRobot, float], None] | None = None,
                 ) -> ExecutionReport:
    """Drive ``waypoints`` [(x, y, yaw), ...] (metres) in a pybullet copy of ``world``; report the run.

    The robot starts at the first waypoint with its yaw and follows the polyline (see
    ``sim.controller``). ``max_time`` defaults to ``default_max_time`` (at most ``MAX_SIM_TIME_S``);
    waypoints must lie in the world's workspace. ``stop_on_contact`` ends
    the run at the first touch. ``on_frame(sim, robot, t)`` is called every ``frame_every`` simulated
    seconds (pictures; ``sim.render``).
    """
    wps = check_waypoints(world, waypoints)
    if record_every < 1:
        raise MnhsError(f"record_every must be a positive number of steps, got {record_every}")
    if max_time is None:
        max_time = min(default_max_time(wps, limits, params), MAX_SIM_TIME_S)
    if not 0 < max_time <= MAX_SIM_TIME_S:
        raise MnhsError(f"max_time must be positive and at most {MAX_SIM_TIME_S:g} s, got {max_time}")
    # a point robot is driven as the default body (sim.body); a rectangle as its bounding disc
    spec = RobotSpec.for_footprint(body_radius(world), world.robot.height or DEFAULT_BODY.height)
    # the controller tightens where the body has little room along the path (sim.margin)
    margin = margin_profile(world, wps, spec.radius)
    t_wall = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mnhs_sim_") as tmp, \
            build_world(world, gui=gui, visual=on_frame is not None) as sim:
        x0, y0, yaw0 = wps[0]
        robot = DiffDriveRobot(sim.client, spec, x0, y0, yaw0, Path(tmp))
        robot.settle()
        report = _run(sim, robot, wps, float(max_time), record_every, limits, params, stop_on_contact,
                      frame_every, on_frame, t_wall, margin)
    report.path_margin = margin.least if math.isfinite(margin.least) else None
    return report


@dataclass
class _Touches:
    """The robot's touches of obstacle bodies, step by step (the ground is not an obstacle)."""

    contacts: int = 0  # steps with a touch
    events: int = 0  # distinct touches: runs of touching steps, per obstacle
    first: Contact | None = None
    prev: set[int] = field(default_factory=set)

    def update(self, sim: SimWorld, robot: DiffDriveRobot, t: float, x: float, y: float) -> set[int]:
        touching: set[int] = set()
        for c in p.getContactPoints(bodyA=robot.body, physicsClientId=sim.client) or ():
            body = c[2]
            if body in sim.obstacle_of and c[8] <= TOUCH_DISTANCE:
                idx = sim.obstacle_of[body]
                if not touching:
                    self.contacts += 1
                if self.first is None:
                    self.first = Contact(float(c[5][0]), float(c[5][1]), t, idx, x, y)
                touching.add(idx)
        self.events += len(touching - self.prev)
        self.prev = touching
        return touching


def _clearance(sim: SimWorld, robot: DiffDriveRobot, query: float) -> float:
    """Least exact distance to the obstacle bodies the broadphase finds within ``query`` of the robot's box
    (inf when there are none)."""
    cid = sim.client
    aabb_min, aabb_max = p.getAABB(robot.body, -1, physicsClientId=cid)
    lo = [aabb_min[0] - query, aabb_min[1] - query, aabb_min[2]]
    hi = [aabb_max[0] + query, aabb_max[1] + query, aabb_max[2]]
    best = math.inf
    for body in sim.bodies_near(lo, hi):
        for q in p.getClosestPoints(robot.body, body, query, physicsClientId=cid) or ():
            best = min(best, q[8])
    return best


class _EndRule:
    """When a run ends before its time limit: at rest after the last waypoint, or stalled."""

    def __init__(self, follower: PathFollower):
        self.follower = follower
        self.stall_steps = int(STALL_S / TIME_STEP)
        self.last_progress, self.last_step = follower.progress, 0
        self.rest_steps = 0

    def reason(self, step: int) -> str | None:
        """None to go on; otherwise the report's message ("" when the robot came to rest)."""
        f = self.follower
        if f.done:
            self.rest_steps = self.rest_steps + 1 if abs(f.v) < 1e-9 and abs(f.w) < 1e-9 else 0
            if self.rest_steps >= 24:  # commands at zero for 0.1 s: the robot is at rest
                return ""
        prog = f.progress
        if prog[1] != self.last_progress[1] or prog[0] > self.last_progress[0] + 0.02:
            self.last_progress, self.last_step = prog, step
        elif step - self.last_step > self.stall_steps:
            return f"no progress along the path for {STALL_S:g} s (stalled)"
        return None


def _run(sim: SimWorld, robot: DiffDriveRobot, wps, max_time: float, record_every: int, limits: Limits,
         params: FollowerParams, stop_on_contact: bool, frame_every, on_frame,
         t_wall: float, margin: MarginProfile | None = None) -> ExecutionReport:
    """The control loop: drive, step the physics, watch touches and clearance, stop by the end rules."""
    follower = PathFollower(wps, limits, params, margin=margin.as_arrays() if margin is not None else None)
    query = 4.0 * robot.spec.radius
    n_steps = int(math.ceil(max_time / TIME_STEP))
    frame_steps = max(1, int(round(frame_every / TIME_STEP))) if (on_frame and frame_every) else 0
    xy = np.empty((n_steps + 1, 2))
    yaws = np.empty(n_steps + 1)
    touches = _Touches()
    end = _EndRule(follower)
    min_clear = math.inf
    message = ""
    step = 0
    x, y, yaw = robot.pose()
    xy[0] = (x, y)
    yaws[0] = yaw
    rows: list[tuple[float, float, float, float]] = [(x, y, yaw, 0.0)]
    if frame_steps:
        on_frame(sim, robot, 0.0)
    while step < n_steps:
        v, w = follower.step(x, y, yaw, TIME_STEP)
        robot.drive(v, w)
        p.stepSimulation(physicsClientId=sim.client)
        step += 1
        if sim.gui:  # a person is watching: real time
            time.sleep(TIME_STEP)
        t = step * TIME_STEP
        x, y, yaw = robot.pose()
        xy[step] = (x, y)
        yaws[step] = yaw
        touching = touches.update(sim, robot, t, x, y)
        min_clear = min(min_clear, _clearance(sim, robot, query))
        if step % record_every == 0:
            rows.append((x, y, yaw, t))
        if frame_steps and step % frame_steps == 0:
            on_frame(sim, robot, t)
        if stop_on_contact and touching:
            message = "stopped at the first contact"
            break
        reason = end.reason(step)
        if reason is not None:
            message = reason
            break
    else:
        message = f"time limit of {max_time:.1f} s reached"
    t_end = step * TIME_STEP
    if rows[-1][3] != t_end:
        rows.append((x, y, yaw, t_end))
    return _report(sim, follower, touches, xy[: step + 1], yaws[: step + 1], rows, t_end, min_clear, query,
                   limits, params, message, t_wall, wps)


def _report(sim: SimWorld, follower: PathFollower, touches: _Touches, xy: np.ndarray, yaws: np.ndarray,
            rows, t_end: float, min_clear: float, query: float, limits: Limits, params: FollowerParams,
            message: str, t_wall: float, wps) -> ExecutionReport:
    """The report of a finished run (the fields are defined in the module docstring)."""
    path: Polyline = follower.path
    x, y = xy[-1]
    goal = path.pts[-1]
    goal_error = float(math.hypot(x - goal[0], y - goal[1]))
    reached = bool(follower.done and goal_error <= params.goal_tolerance)
    status = "collision" if touches.contacts else ("reached" if reached else "timeout")
    if status == "collision" and not message:
        message = "touched an obstacle" + (" (and reached the goal)" if reached else "")
    max_speed, max_yaw_rate = _window_rates(xy, yaws)
    return ExecutionReport(
        world=sim.world.name, status=status, reached=reached, contacts=touches.contacts,
        contact_events=touches.events, first_contact=touches.first,
        min_clearance=None if math.isinf(min_clear) else float(min_clear),
        max_deviation=float(path.distance(xy).max()), sim_time_s=round(t_end, 6), path_length=path.length,
        driven_length=polyline_length(xy), goal_error=goal_error,
        max_speed=max_speed, max_yaw_rate=max_yaw_rate, limits=limits, goal_tolerance=params.goal_tolerance,
        clearance_query=query, wall_time_s=time.perf_counter() - t_wall, message=message,
        trajectory=np.asarray(rows, dtype=float), waypoints=list(wps))
