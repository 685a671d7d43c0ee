"""The differential-drive robot: URDF in sync with its spec, footprint, masses, wheels inside the disc."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from sim._pb import p
from sim.robot import DiffDriveRobot, RobotSpec, reference_urdf_path, urdf_text


def test_committed_urdf_is_the_reference_spec():
    text = reference_urdf_path().read_text()
    assert text == urdf_text(RobotSpec()), "sim/robot.urdf is stale: write urdf_text(RobotSpec()) into it"
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["left_wheel_joint"].get("type") == "continuous"
    assert joints["right_wheel_joint"].get("type") == "continuous"
    assert {j.get("type") for n, j in joints.items() if "caster" in n} == {"fixed"}
    assert float(joints["left_wheel_joint"].find("limit").get("effort")) > 0


def _loaded(spec: RobotSpec, tmp_path: Path):
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    return cid, DiffDriveRobot(cid, spec, 0.0, 0.0, 0.0, tmp_path)


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_footprint_is_the_chassis_and_wheels_are_inside(radius, tmp_path):
    spec = RobotSpec.for_footprint(radius, 0.15 * radius / 0.25)
    cid, robot = _loaded(spec, tmp_path)
    try:
        robot.settle()
        lo, hi = p.getAABB(robot.body, -1, physicsClientId=cid)
        assert (hi[0] - lo[0]) / 2 == pytest.approx(radius, abs=0.01 * radius)
        assert (hi[1] - lo[1]) / 2 == pytest.approx(radius, abs=0.01 * radius)
        x, y, _ = robot.pose()
        for j in range(p.getNumJoints(robot.body, physicsClientId=cid)):
            jlo, jhi = p.getAABB(robot.body, j, physicsClientId=cid)
            far = max(math.hypot(a - x, b - y) for a in (jlo[0], jhi[0]) for b in (jlo[1], jhi[1]))
            assert far < radius, f"link {j} reaches {far:.3f} m from the centre, outside the footprint"
        # it stands on its wheels and casters, chassis clear of the ground, level
        pos, orn = p.getBasePositionAndOrientation(robot.body, physicsClientId=cid)
        assert pos[2] == pytest.approx(spec.chassis_z, abs=0.01 * radius)
        roll, pitch, _ = p.getEulerFromQuaternion(orn)
        assert abs(roll) < 0.01 and abs(pitch) < 0.01
        mass = sum(p.getDynamicsInfo(robot.body, j, physicsClientId=cid)[0]
                   for j in range(-1, p.getNumJoints(robot.body, physicsClientId=cid)))
        assert mass == pytest.approx(spec.total_mass)
        assert 10.0 <= RobotSpec().chassis_mass <= 20.0
    finally:
        p.disconnect(cid)


def test_wheel_commands_drive_and_turn_the_robot(tmp_path):
    cid, robot = _loaded(RobotSpec(), tmp_path)
    try:
        robot.settle()
        for _ in range(480):  # 2 s at 0.3 m/s straight ahead
            robot.drive(0.3, 0.0)
            p.stepSimulation(physicsClientId=cid)
        x, y, yaw = robot.pose()
        assert x == pytest.approx(0.6, abs=0.03) and abs(y) < 0.01 and abs(yaw) < 0.01
        for _ in range(480):  # 2 s turning in place at 0.5 rad/s
            robot.drive(0.0, 0.5)
            p.stepSimulation(physicsClientId=cid)
        x2, y2, yaw2 = robot.pose()
        assert math.hypot(x2 - x, y2 - y) < 0.02  # on the spot
        assert yaw2 == pytest.approx(1.0, abs=0.1)
    finally:
        p.disconnect(cid)


def test_wheel_torque_is_limited(tmp_path):
    """Against an immovable wall the wheels cannot deliver more than the torque limit."""
    spec = RobotSpec()
    cid, robot = _loaded(spec, tmp_path)
    try:
        wall = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 1, 0.5],
                                                          physicsClientId=cid),
                                 basePosition=[0.4, 0, 0.5], physicsClientId=cid)
        assert wall >= 0
        for _ in range(480):
            robot.drive(0.5, 0.0)
            p.stepSimulation(physicsClientId=cid)
        torques = [abs(p.getJointState(robot.body, j, physicsClientId=cid)[3])
                   for j in (robot.left, robot.right)]
        assert max(torques) <= spec.wheel_torque * 1.0001
        assert min(torques) > 0.9 * spec.wheel_torque  # saturated: the motors push as hard as allowed
        assert robot.pose()[0] < 0.4 - 0.1 - spec.radius + 0.01  # held by the wall
    finally:
        p.disconnect(cid)
