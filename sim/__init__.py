"""sim: execute planned paths with a differential-drive robot in a headless pybullet world (issue 5).

``execute_path(world, waypoints)`` builds the world (``world.build_world``), loads the robot
(``robot.urdf``), follows the path (``controller.PathFollower``) at 240 Hz and returns an
``ExecutionReport``. The only package of the project that imports pybullet.
"""
from sim.controller import FollowerParams, Limits, PathFollower
from sim.execution import ExecutionReport, default_max_time, execute_path, ideal_time
from sim.robot import RobotSpec
from sim.world import SimWorld, build_world

__all__ = ["execute_path", "ExecutionReport", "default_max_time", "ideal_time", "build_world", "SimWorld",
           "Limits", "FollowerParams", "PathFollower", "RobotSpec"]
