"""The differential-drive robot (issue 5, "World and robot"): its dimensions, its URDF and its handle.

The reference robot, ``robot.urdf`` beside this module, has the footprint of the bundled worlds' robot
(a disc of radius 0.25 m, 0.15 m tall). ``RobotSpec.for_footprint(radius, height)`` scales it to another
world's robot; ``urdf_text(spec)`` writes the URDF of a spec (``robot.urdf`` is exactly
``urdf_text(RobotSpec())``; a test keeps them equal).

Layout (x forward, y left, z up; base_link frame at the chassis centre):
- chassis: a cylinder of the footprint radius from ``ground_clearance`` to ``height`` above the ground,
  ~12 kg at the reference size (a small indoor base); it is the only part reaching the footprint edge;
- two driven wheels on one axle through the centre (continuous joints about y), track 0.7 R each side of
  the centre, wheel radius 0.2 R: wholly inside the footprint disc;
- two passive casters (fixed spheres, front and back) with zero lateral, rolling and spinning friction,
  which stands in for a freely swivelling caster wheel.
Masses scale with the footprint area, the wheel torque limit with mass x wheel radius (the same
acceleration capability at any size). Inertias are those of solid cylinders and spheres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from sim._pb import p

REFERENCE_RADIUS = 0.25


@dataclass(frozen=True)
class RobotSpec:
    radius: float = REFERENCE_RADIUS
    height: float = 0.15
    ground_clearance: float = 0.02
    chassis_mass: float = 12.0
    wheel_radius: float = 0.05
    wheel_width: float = 0.025
    wheel_mass: float = 0.6
    #: distance between the two wheel centres
    track: float = 0.35
    caster_radius: float = 0.025
    caster_mass: float = 0.1
    #: caster centres at +-caster_x on the x axis
    caster_x: float = 0.15
    #: per wheel, N m (a geared hub motor; traction limit at mu = 1 is ~3.2 N m)
    wheel_torque: float = 2.0
    wheel_friction: float = 1.0
    chassis_friction: float = 0.5

    @classmethod
    def for_footprint(cls, radius: float, height: float = 0.15) -> RobotSpec:
        """The reference robot scaled to a disc footprint of ``radius`` and a chassis top at ``height``."""
        if not (radius > 0 and math.isfinite(radius)):
            raise ValueError(f"robot radius must be positive, got {radius!r}")
        s = radius / REFERENCE_RADIUS
        ref = cls()
        clearance = ref.ground_clearance * s
        height = max(height, clearance + 0.2 * radius)
        return cls(radius=radius, height=height, ground_clearance=clearance,
                   chassis_mass=ref.chassis_mass * s * s, wheel_radius=ref.wheel_radius * s,
                   wheel_width=ref.wheel_width * s, wheel_mass=ref.wheel_mass * s * s, track=ref.track * s,
                   caster_radius=ref.caster_radius * s, caster_mass=ref.caster_mass * s * s,
                   caster_x=ref.caster_x * s, wheel_torque=ref.wheel_torque * s ** 3)

    @property
    def chassis_length(self) -> float:
        return self.height - self.ground_clearance

    @property
    def chassis_z(self) -> float:
        """Height of the base_link frame (chassis centre) above the ground when at rest."""
        return self.ground_clearance + self.chassis_length / 2.0

    @property
    def total_mass(self) -> float:
        return self.chassis_mass + 2 * self.wheel_mass + 2 * self.caster_mass


def _cyl_inertia(m: float, r: float, h: float) -> tuple[float, float]:
    """(about the axis, about a diameter through the centre) of a solid cylinder."""
    return m * r * r / 2.0, m * (3 * r * r + h * h) / 12.0


def _f(x: float) -> str:
    return f"{x:.6g}"


def _link(name: str, friction: dict[str, float], mass: float, inertia: tuple[float, float], geometry: str,
          material: str, origin: str = "") -> str:
    """A URDF link: ``friction`` by kind (lateral, rolling, spinning), ``inertia`` (ixx = iyy, izz) and
    one ``geometry`` seen and colliding, all three in the frame ``origin`` (an ``<origin>`` element)."""
    o = f"\n      {origin}" if origin else ""
    contact = "".join(f'\n      <{kind}_friction value="{_f(v)}"/>' for kind, v in friction.items())
    return f"""
  <link name="{name}">
    <contact>{contact}
    </contact>
    <inertial>{o}
      <mass value="{_f(mass)}"/>
      <inertia ixx="{_f(inertia[0])}" ixy="0" ixz="0" iyy="{_f(inertia[0])}" iyz="0" izz="{_f(inertia[1])}"/>
    </inertial>
    <visual>{o}
      <geometry>{geometry}</geometry>
      <material name="{material}"/>
    </visual>
    <collision>{o}
      <geometry>{geometry}</geometry>
    </collision>
  </link>"""


def _joint(child: str, kind: str, x: float, y: float, z: float, more: str = "") -> str:
    """The joint ``{child}_joint`` from base_link to ``child`` at (x, y, z); ``more``: its extra elements."""
    return f"""
  <joint name="{child}_joint" type="{kind}">
    <parent link="base_link"/>
    <child link="{child}"/>
    <origin xyz="{_f(x)} {_f(y)} {_f(z)}" rpy="0 0 0"/>{more}
  </joint>"""


def urdf_text(spec: RobotSpec) -> str:
    """The URDF of a robot spec (see the module docstring for the layout)."""
    s = spec
    ca, cd = _cyl_inertia(s.chassis_mass, s.radius, s.chassis_length)
    wa, wd = _cyl_inertia(s.wheel_mass, s.wheel_radius, s.wheel_width)
    ci = 0.4 * s.caster_mass * s.caster_radius ** 2
    zw = s.wheel_radius - s.chassis_z
    zc = s.caster_radius - s.chassis_z
    wheel_speed = 2.0 / s.wheel_radius  # joint velocity limit: 2 m/s at the rim
    wheel_shape = f'<cylinder radius="{_f(s.wheel_radius)}" length="{_f(s.wheel_width)}"/>'
    wheel_axis = f"""
    <axis xyz="0 1 0"/>
    <limit effort="{_f(s.wheel_torque)}" velocity="{_f(wheel_speed)}"/>"""
    parts = [_link("base_link", {"lateral": s.chassis_friction}, s.chassis_mass, (cd, ca),
                   f'<cylinder radius="{_f(s.radius)}" length="{_f(s.chassis_length)}"/>', "body")]
    for side, y in (("left", s.track / 2), ("right", -s.track / 2)):
        # the wheel's cylinder axis (z in its own frame) turned onto the axle (y)
        parts.append(_link(f"{side}_wheel", {"lateral": s.wheel_friction, "rolling": 0.0, "spinning": 0.001},
                           s.wheel_mass, (wd, wa), wheel_shape, "rubber", '<origin xyz="0 0 0" rpy="1.5707963 0 0"/>')
                     + _joint(f"{side}_wheel", "continuous", 0.0, y, zw, wheel_axis))
    for name, x in (("front", s.caster_x), ("rear", -s.caster_x)):
        parts.append(_link(f"{name}_caster", {"lateral": 0.0, "rolling": 0.0, "spinning": 0.0}, s.caster_mass,
                           (ci, ci), f'<sphere radius="{_f(s.caster_radius)}"/>', "steel")
                     + _joint(f"{name}_caster", "fixed", x, 0.0, zc))
    body = "\n".join(parts)
    return f"""<?xml version="1.0"?>
<!-- Differential-drive robot for sim (see sim/robot.py for the layout and the numbers).
     Footprint: a disc of radius {_f(s.radius)} m;
     chassis from {_f(s.ground_clearance)} m to {_f(s.height)} m above the ground.
     Total mass {_f(s.total_mass)} kg; wheel torque limit {_f(s.wheel_torque)} N m per wheel.
     Written by urdf_text(RobotSpec(...)); edit robot.py, not this file. -->
<robot name="mnhs_diffdrive">
  <material name="body"><color rgba="0.15 0.45 0.8 1"/></material>
  <material name="rubber"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="steel"><color rgba="0.7 0.7 0.7 1"/></material>
{body}

</robot>
"""


def reference_urdf_path() -> Path:
    """The committed URDF of the reference robot (package data of sim, installed or in a checkout alike)."""
    return Path(str(resources.files("sim") / "robot.urdf"))


class DiffDriveRobot:
    """A loaded robot: pose, velocity and wheel commands (velocity control with the torque limit)."""

    def __init__(self, client: int, spec: RobotSpec, x: float, y: float, yaw: float, urdf_dir: Path):
        self.client = client
        self.spec = spec
        if spec == RobotSpec():
            path = reference_urdf_path()
        else:
            path = urdf_dir / "robot.urdf"
            path.write_text(urdf_text(spec))
        self.body = p.loadURDF(str(path), [x, y, spec.chassis_z], p.getQuaternionFromEuler([0, 0, yaw]),
                               physicsClientId=client)
        names = {p.getJointInfo(self.body, j, physicsClientId=client)[1].decode(): j
                 for j in range(p.getNumJoints(self.body, physicsClientId=client))}
        self.left = names["left_wheel_joint"]
        self.right = names["right_wheel_joint"]
        #: rolling radius used for commands; ``settle`` measures it (pybullet's cylinder-plane contact
        #: lets a wheel ride ~1 mm above its nominal radius, i.e. 1.7 % fast at the reference size)
        self.rolling_radius = spec.wheel_radius
        self.set_wheel_speeds(0.0, 0.0)

    def settle(self, steps: int = 60) -> None:
        """Let the robot come to rest on its wheels, then calibrate the rolling radius from the
        height of the wheel centres (as one calibrates odometry on a real base)."""
        self.set_wheel_speeds(0.0, 0.0)
        for _ in range(steps):
            p.stepSimulation(physicsClientId=self.client)
        z = [p.getLinkState(self.body, j, physicsClientId=self.client)[4][2] for j in (self.left, self.right)]
        r = sum(z) / 2.0
        if 0.9 * self.spec.wheel_radius < r < 1.1 * self.spec.wheel_radius:
            self.rolling_radius = r

    def pose(self) -> tuple[float, float, float]:
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        yaw = p.getEulerFromQuaternion(orn)[2]
        return float(pos[0]), float(pos[1]), float(yaw)

    def velocity(self) -> tuple[float, float]:
        """(planar speed in m/s, yaw rate in rad/s) of the chassis."""
        lin, ang = p.getBaseVelocity(self.body, physicsClientId=self.client)
        return math.hypot(lin[0], lin[1]), float(ang[2])

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Wheel joint target speeds in rad/s; each motor delivers at most ``spec.wheel_torque``."""
        for j, w in ((self.left, left), (self.right, right)):
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=w,
                                    force=self.spec.wheel_torque, physicsClientId=self.client)

    def drive(self, v: float, omega: float) -> tuple[float, float]:
        """Unicycle command (v m/s, omega rad/s) -> wheel speeds (differential-drive kinematics)."""
        s = self.spec
        left = (v - omega * s.track / 2.0) / self.rolling_radius
        right = (v + omega * s.track / 2.0) / self.rolling_radius
        self.set_wheel_speeds(left, right)
        return left, right
