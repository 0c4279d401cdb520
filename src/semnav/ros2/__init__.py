"""semnav on ROS 2: the node, the simulator as a ROS 2 robot, the closed-loop bench, bags without ROS.

* :mod:`semnav.ros2.messages`, :mod:`semnav.ros2.kit`: message fields <-> numpy values, for rclpy messages
  and rosbags dataclasses alike (no ROS import of their own);
* :mod:`semnav.ros2.core`: the node's logic without ROS (messages in, messages out, through
  :class:`semnav.robot.runner.RobotRunner`); :mod:`semnav.ros2.node` is its rclpy shell (``semnav ros2 run``);
* :mod:`semnav.ros2.simcore` / :mod:`semnav.ros2.simnode`: the embedded simulator's topics
  (``semnav ros2 sim``), lock-stepped with the node so results do not depend on machine load;
* :mod:`semnav.ros2.bench`: the sim and the node as two processes over the middleware (``semnav ros2 bench``);
* :mod:`semnav.ros2.bag`: ``semnav ros2 record`` / ``replay`` with the pure-Python ``rosbags``.

Importing this package imports neither rclpy nor rosbags (extra ``semnav[ros2]``, or a sourced system ROS 2).

:data:`SHM_PROFILE` is the shared-memory-only Fast DDS profile the tests and the bench run every ROS 2
process with (``FASTDDS_DEFAULT_PROFILES_FILE``): no UDP socket, nothing leaves the host.
"""

from __future__ import annotations

from pathlib import Path

SHM_PROFILE = Path(__file__).with_name("fastdds_shm_only.xml")
"""The Fast DDS profile with the built-in (UDP) transports off and shared memory only."""

__all__ = ["SHM_PROFILE"]
