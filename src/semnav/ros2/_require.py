"""The optional ROS 2 imports, each behind one clear line when missing.

``rclpy`` and the message packages come from a sourced system ROS 2 (Humble, Jazzy, Kilted: ``source
/opt/ros/<distro>/setup.bash``) or from the ROS 2 Kilted wheels of ``pip install "semnav[ros2]"`` (Python
3.11 on x86-64 Linux). ``rosbags`` (bags without ROS) is a plain pip package in the same extra.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from semnav.errors import DependencyNotInstalled

ROS_HINT = ("or source a ROS 2 install (source /opt/ros/<distro>/setup.bash); the wheels of the extra are for "
            "Python 3.11 on x86-64 Linux")


def require_rclpy() -> ModuleType:
    """``rclpy``, importable and with a middleware behind it.

    Raises:
        DependencyNotInstalled: rclpy or one of the message packages is missing (one line naming the fix).
    """
    try:
        rclpy = importlib.import_module("rclpy")
        for pkg in ("std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "visualization_msgs"):
            importlib.import_module(f"{pkg}.msg")
    except ImportError as e:
        raise DependencyNotInstalled(f"semnav's ROS 2 node ({e.name or 'rclpy'} is missing; {ROS_HINT})",
                                     "ros2", "rclpy") from None
    return rclpy


def require_rosbags() -> Any:
    """The ``rosbags`` package (rosbag2 files without ROS).

    Raises:
        DependencyNotInstalled: it is not installed.
    """
    try:
        return importlib.import_module("rosbags.rosbag2")
    except ImportError:
        raise DependencyNotInstalled("semnav ros2 record / replay (bags without ROS)", "ros2", "rosbags") from None


__all__ = ["ROS_HINT", "require_rclpy", "require_rosbags"]
