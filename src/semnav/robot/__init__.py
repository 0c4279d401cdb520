"""The robot interface: any semnav agent on real sensor streams, usable from any robot SDK or from ROS.

No ROS here (nothing imports rclpy): inputs are plain values read from messages' fields, outputs plain
commands. See ``docs/robot.md`` and :mod:`semnav.robot.runner`.

* :mod:`~semnav.robot.sensors`: CameraInfo-like intrinsics (refusing distortion unless rectified), the
  base -> camera mount, REP 118 depth (``32FC1`` metres, ``16UC1`` millimetres), RGB encodings;
* :mod:`~semnav.robot.timing`: odometry interpolated at image stamps, RGB + depth pairing;
* :mod:`~semnav.robot.commands`: ``goal_pose``, ``cmd_vel`` and ``discrete`` commands and our controllers;
* :mod:`~semnav.robot.segments`: what the robot does between two decisions of the agent;
* :mod:`~semnav.robot.frames`: the episode frame <-> odom, and the map, frontiers and found object for publishing;
* :mod:`~semnav.robot.runner`: :class:`RobotRunner`, frames in, commands out.
"""

from __future__ import annotations

from semnav.robot.commands import Command, CommandMode, GoalPose, Twist, VelocityLimits
from semnav.robot.frames import FrontierMarker, MapView, to_episode, to_odom
from semnav.robot.runner import RobotConfig, RobotRunner, RobotStatus, RobotStep
from semnav.robot.sensors import (
    CameraInfo,
    DepthRange,
    Mount,
    RobotInputError,
    camera_spec,
    decode_depth,
    decode_rgb,
    image_from_buffer,
    normalize_depth_m,
    yaw_from_quaternion,
)
from semnav.robot.timing import Odometry, OdometryBuffer

__all__ = ["CameraInfo", "Command", "CommandMode", "DepthRange", "FrontierMarker", "GoalPose", "MapView", "Mount",
           "Odometry", "OdometryBuffer", "RobotConfig", "RobotInputError", "RobotRunner", "RobotStatus", "RobotStep",
           "Twist", "VelocityLimits", "camera_spec", "decode_depth", "decode_rgb", "image_from_buffer",
           "normalize_depth_m", "to_episode", "to_odom", "yaw_from_quaternion"]
