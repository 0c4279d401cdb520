"""``semnav ros2 sim``: the embedded simulator as a ROS 2 robot (the rclpy side of :mod:`semnav.ros2.simcore`).

It publishes ``/clock`` (run the node with ``use_sim_time``; ``semnav ros2 run --sim-time``), odometry,
the RGB and depth images with their CameraInfo, and for ground-truth perception the label image and room
types; it subscribes ``cmd_vel``, ``goal_pose`` and the discrete action and serves the navigation action's
cancel service (``action_msgs/srv/CancelGoal``), as a Nav2 robot would. Sensors are published reliable
(nothing is lost in lock-step); the node's best-effort subscriptions accept them.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from semnav.ros2 import qos
from semnav.ros2._require import require_rclpy
from semnav.ros2.core import Out
from semnav.ros2.kit import RclpyKit
from semnav.ros2.settings import TopicsConfig
from semnav.ros2.simcore import EpisodeDriver

log = logging.getLogger("semnav.ros2")

SIM_OUTPUTS: dict[str, tuple[str, str]] = {
    "rgb": ("sensor_msgs/msg/Image", "sensor"), "depth": ("sensor_msgs/msg/Image", "sensor"),
    "rgb_info": ("sensor_msgs/msg/CameraInfo", "sensor"), "depth_info": ("sensor_msgs/msg/CameraInfo", "sensor"),
    "odom": ("nav_msgs/msg/Odometry", "sensor"), "labels": ("sensor_msgs/msg/Image", "sensor"),
    "room_types": ("std_msgs/msg/String", "command"), "target": ("std_msgs/msg/String", "command"),
}
"""The sim's outputs: key -> (type, QoS kind); plus ``/clock``."""


class RosTransport:
    """The driver's :class:`~semnav.ros2.simcore.Transport` over rclpy: publishers, subscriptions, a spin."""

    def __init__(self, topics: TopicsConfig, namespace: str | None = None, context: Any = None) -> None:
        rclpy = require_rclpy()
        self.rclpy = rclpy
        self.kit = RclpyKit()
        self.node = rclpy.create_node("semnav_sim", namespace=namespace, context=context)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.context = context
        self.topics = topics
        self.driver: EpisodeDriver | None = None
        kinds = {"sensor": qos.reliable_sensor_qos(), "command": qos.command_qos()}
        self.publishers = {key: self.node.create_publisher(self.kit.cls(t), getattr(topics, key), kinds[kind])
                           for key, (t, kind) in SIM_OUTPUTS.items() if getattr(topics, key)}
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.publishers["clock"] = self.node.create_publisher(
            self.kit.cls("rosgraph_msgs/msg/Clock"), "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        cq = qos.command_qos()
        self.subs = [
            self.node.create_subscription(self.kit.cls("std_msgs/msg/String"), topics.status, self._status, cq),
            self.node.create_subscription(self.kit.cls("geometry_msgs/msg/Twist"), topics.cmd_vel,
                                          self._command("cmd_vel"), cq),
            self.node.create_subscription(self.kit.cls("geometry_msgs/msg/PoseStamped"), topics.goal_pose,
                                          self._command("goal_pose"), cq),
            self.node.create_subscription(self.kit.cls("std_msgs/msg/String"), topics.action, self._command("action"), cq),
        ]
        from action_msgs.srv import CancelGoal

        self.cancel_service = self.node.create_service(CancelGoal, topics.cancel_goal, self._cancel)

    def attach(self, driver: EpisodeDriver) -> None:
        """The driver incoming messages go to."""
        self.driver = driver

    def _status(self, msg: Any) -> None:
        if self.driver is not None:
            self.driver.on_status(msg)

    def _command(self, key: str) -> Callable[[Any], None]:
        def on_command(msg: Any) -> None:
            if self.driver is not None:
                self.driver.on_command(key, msg)

        return on_command

    def _cancel(self, request: Any, response: Any) -> Any:
        if self.driver is not None:
            self.driver.on_cancel()
        response.return_code = 0  # ERROR_NONE
        return response

    def send(self, outs: list[Out]) -> None:
        for o in outs:
            pub = self.publishers.get(o.key)
            if pub is not None:
                pub.publish(o.msg)

    def wait(self, done: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not done():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.executor.spin_once(timeout_sec=min(0.05, left))
        return True

    def wait_for_node(self, timeout_s: float, labels: bool = False) -> bool:
        """Wait until a node subscribes every input (the labels' too with ``labels``) and publishes a status."""
        keys = ["target", "rgb", "depth", "rgb_info", "depth_info", "odom"] + (["labels", "room_types"] if labels else [])
        pubs = [self.publishers[k] for k in keys if k in self.publishers]
        status = self.node.resolve_topic_name(self.topics.status)
        return self.wait(lambda: all(p.get_subscription_count() > 0 for p in pubs)
                         and self.node.count_publishers(status) > 0, timeout_s)

    def close(self) -> None:
        """Destroy the node."""
        self.executor.remove_node(self.node)
        self.executor.shutdown()
        self.node.destroy_node()


__all__ = ["SIM_OUTPUTS", "RosTransport"]
