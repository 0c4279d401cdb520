"""The QoS profiles of semnav's ROS 2 topics (rclpy is imported when one is built).

* :func:`sensor_qos` (images, camera info, odometry, labels): best effort, volatile, keep last 5 — ROS 2's
  sensor-data profile. A best-effort subscription matches publishers of **either** reliability (a
  RealSense driver's reliable images, a Gazebo bridge's best-effort ones), so the node never misses a
  camera over a QoS mismatch; a reliable subscription would refuse best-effort publishers.
* :func:`command_qos` (``goal_pose``, ``cmd_vel``, the discrete action, the target, the status): reliable,
  volatile, keep last 10 — what Nav2's ``bt_navigator`` and most base drivers subscribe with; a reliable
  publisher also reaches best-effort subscribers.
* :func:`latched_qos` (the maps, frontiers, found object's pose): reliable, transient local, keep last 1,
  like ``map_server``: rviz (and any late subscriber, volatile or transient local) gets the last map.
"""

from __future__ import annotations

from typing import Any

SENSOR_DEPTH = 5
"""Messages kept per sensor topic (ROS 2's sensor-data profile)."""

COMMAND_DEPTH = 10
"""Messages kept per command topic."""


def sensor_qos() -> Any:
    """Best effort, volatile, keep last :data:`SENSOR_DEPTH` (accepts reliable and best-effort publishers)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SENSOR_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def command_qos() -> Any:
    """Reliable, volatile, keep last :data:`COMMAND_DEPTH`."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=COMMAND_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def latched_qos() -> Any:
    """Reliable, transient local, keep last 1 (a late subscriber gets the last message)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def reliable_sensor_qos() -> Any:
    """Reliable, volatile, keep last :data:`SENSOR_DEPTH`: how the sim publishes its sensors (lock-step: none lost)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SENSOR_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


__all__ = ["COMMAND_DEPTH", "SENSOR_DEPTH", "command_qos", "latched_qos", "reliable_sensor_qos", "sensor_qos"]
