"""``semnav ros2 run``: the rclpy node around :class:`~semnav.ros2.core.NodeCore`.

The node subscribes the cameras, their CameraInfo and the odometry with sensor-data QoS (best effort:
reliable publishers match too) and the target with reliable QoS; it publishes the command of its mode,
the status, the maps and the frontiers (:mod:`semnav.ros2.qos`). Every callback hands its message to the
core and publishes what the core returns; a 10 Hz wall-clock timer lets the core notice an odometry gap
when nothing arrives (with ``use_sim_time`` it only repeats the status: the sim's clock stands still between
its ticks, and a step at a wall-clock moment would make runs differ). On shutdown (Ctrl-C, SIGTERM) it publishes zero velocity and, in goal_pose mode,
cancels the navigation goal (``action_msgs/srv/CancelGoal`` on the navigation action's cancel service;
where no such service answers, a goal at the robot's own pose).

It imports only ``rclpy`` and the standard message packages, so it runs on a sourced system ROS 2
(Humble, Jazzy) as on the ``semnav[ros2]`` wheels.
"""

from __future__ import annotations

import logging
import signal
import threading
from typing import Any

from semnav.ros2 import qos
from semnav.ros2._require import require_rclpy
from semnav.ros2.core import NodeCore, Out
from semnav.ros2.kit import RclpyKit
from semnav.ros2.settings import NodeSettings

log = logging.getLogger("semnav.ros2")

OUTPUT_TYPES: dict[str, tuple[str, str]] = {
    "goal_pose": ("geometry_msgs/msg/PoseStamped", "command"), "cmd_vel": ("geometry_msgs/msg/Twist", "command"),
    "action": ("std_msgs/msg/String", "command"), "status": ("std_msgs/msg/String", "command"),
    "map": ("nav_msgs/msg/OccupancyGrid", "latched"), "value_map": ("nav_msgs/msg/OccupancyGrid", "latched"),
    "frontiers": ("visualization_msgs/msg/MarkerArray", "latched"),
    "object_pose": ("geometry_msgs/msg/PoseStamped", "latched"),
}
"""Output key -> (message type, QoS kind)."""

SHUTDOWN_FLUSH_S = 5.0
"""Wall seconds the node waits at shutdown for its zero velocity / goal cancel to be delivered."""

TIMER_PERIOD_S = 0.1
"""Wall seconds between the core's periodic steps (odometry-gap detection)."""


def qos_of(kind: str) -> Any:
    """The QoS profile of a kind: ``sensor``, ``command``, ``latched``."""
    return {"sensor": qos.sensor_qos, "command": qos.command_qos, "latched": qos.latched_qos}[kind]()


class SemnavNode:
    """The ROS 2 node (see the module docstring).

    Args:
        settings: the node's settings.
        name: the node's name.
        namespace: its namespace (relative topic names resolve in it); None: the default.
        context: an rclpy context (None: the global one, initialised by the caller).
        use_sim_time: take the time from ``/clock`` (``semnav ros2 sim``).
    """

    def __init__(self, settings: NodeSettings, name: str = "semnav", namespace: str | None = None,
                 context: Any = None, use_sim_time: bool = False) -> None:
        rclpy = require_rclpy()
        from rclpy.clock import Clock, ClockType
        from rclpy.parameter import Parameter

        self.kit = RclpyKit()
        self.use_sim_time = use_sim_time
        overrides = [Parameter("use_sim_time", Parameter.Type.BOOL, True)] if use_sim_time else []
        self.node = rclpy.create_node(name, namespace=namespace, context=context, parameter_overrides=overrides)
        self.core = NodeCore(settings, self.kit)
        topics = settings.node.topics
        self.publishers: dict[str, Any] = {}
        for key, (typename, kind) in OUTPUT_TYPES.items():
            topic = getattr(topics, key)
            if topic:
                self.publishers[key] = self.node.create_publisher(self.kit.cls(typename), topic, qos_of(kind))
        self._subscribe(topics)
        self.cancel_client = None
        self._cancel_future: Any = None
        if topics.cancel_goal:
            from action_msgs.srv import CancelGoal

            self.cancel_client = self.node.create_client(CancelGoal, topics.cancel_goal)
        if settings.node.use_tf:
            self.core.mount_lookup = self._tf_lookup()
        self.core.peers = self._peers
        self.timer = self.node.create_timer(TIMER_PERIOD_S, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        log.info("semnav node up: mode %s, agent %s, target %r", settings.robot.mode, settings.agent, settings.target)

    def _peers(self) -> dict[str, Any]:
        """Who listens (for the status): subscribers matched per command topic, the cancel service's readiness."""
        out: dict[str, Any] = {k: self.publishers[k].get_subscription_count()
                               for k in ("goal_pose", "cmd_vel", "action") if k in self.publishers}
        if self.cancel_client is not None:
            out["cancel_goal"] = bool(self.cancel_client.service_is_ready())
        return out

    def _tf_lookup(self) -> Any:
        """A base -> camera lookup in tf2 (``Mount.from_optical`` of the optical frame), or None without tf2_ros."""
        try:
            import tf2_ros
        except ImportError:
            log.info("tf2_ros is not installed: the camera mounts come from node.rgb_mount / node.depth_mount")
            return None
        from rclpy.time import Time

        from semnav.robot.sensors import Mount

        self._tf_buffer = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer, self.node)

        def lookup(base: str, camera: str) -> Mount | None:
            try:
                tf = self._tf_buffer.lookup_transform(base, camera, Time())
            except Exception:  # tf2's LookupException, ExtrapolationException, ...: not there yet
                return None
            t, q = tf.transform.translation, tf.transform.rotation
            return Mount.from_optical(t.x, t.y, t.z, q.x, q.y, q.z, q.w)

        return lookup

    def _subscribe(self, topics: Any) -> None:
        core, k = self.core, self.kit
        inputs = [("rgb", "sensor_msgs/msg/Image", core.on_rgb, "sensor"),
                  ("depth", "sensor_msgs/msg/Image", core.on_depth, "sensor"),
                  ("rgb_info", "sensor_msgs/msg/CameraInfo", lambda msg: core.on_camera_info("rgb", msg), "sensor"),
                  ("depth_info", "sensor_msgs/msg/CameraInfo", lambda msg: core.on_camera_info("depth", msg), "sensor"),
                  ("odom", "nav_msgs/msg/Odometry", core.on_odometry, "sensor"),
                  ("target", "std_msgs/msg/String", core.on_target, "command")]
        if core.needs_labels:
            inputs += [("labels", "sensor_msgs/msg/Image", core.on_labels, "command"),  # only the sim: reliable
                       ("room_types", "std_msgs/msg/String", core.on_room_types, "command")]
        self.subscriptions = []
        for key, typename, handler, kind in inputs:
            topic = getattr(topics, key)
            if topic:
                self.subscriptions.append(self.node.create_subscription(
                    k.cls(typename), topic, self._callback(handler, key), qos_of(kind)))

    def _callback(self, handler: Any, trigger: str) -> Any:
        def on_message(msg: Any) -> None:
            handler(msg)
            self.publish(self.core.step(self.now(), trigger))

        return on_message

    def _on_timer(self) -> None:
        if self.use_sim_time:  # sim time stands still between the sim's ticks: no step, the status only
            self.publish(self.core.heartbeat(self.now()))
        else:
            self.publish(self.core.step(self.now(), "timer"))

    def now(self) -> float:
        """The node's ROS time in seconds. With use_sim_time: ``/clock``, or the newest input stamp when that is
        later (the clock's message may come after the tick's inputs: the decision must not depend on it)."""
        t = self.node.get_clock().now().nanoseconds * 1e-9
        return max(t, self.core.latest_stamp) if self.use_sim_time else t

    def publish(self, outs: list[Out]) -> None:
        """Publish the core's outputs (a ``cancel_goal`` calls the cancel service)."""
        for o in outs:
            if o.key == "cancel_goal":
                self._cancel_goal()
                continue
            pub = self.publishers.get(o.key)
            if pub is not None:
                pub.publish(o.msg)

    def _cancel_goal(self) -> None:
        client = self.cancel_client
        if client is not None and client.service_is_ready():
            from action_msgs.srv import CancelGoal

            self._cancel_future = client.call_async(CancelGoal.Request())  # an empty goal_info: cancel every goal
            log.info("navigation goal cancelled (%s)", self.core.topics.cancel_goal)
            return
        held = self.core.hold_goal(self.now())
        if held is not None:
            self.publish([held])
            log.info("no cancel service (%s): sent a goal at the robot's own pose instead", self.core.topics.cancel_goal)

    def shutdown(self) -> None:
        """Publish zero velocity / cancel the goal (and wait until they are delivered), then destroy the node."""
        try:
            outs = self.core.shutdown(self.now())
            self._await_peers([o.key for o in outs])
            self.publish(outs)
            self._flush([o.key for o in outs])
        finally:
            self.core.close()
            self.node.destroy_node()


    def _await_peers(self, keys: list[str], timeout_s: float = SHUTDOWN_FLUSH_S) -> None:
        """Before the last messages: wait (a little) for subscribers the graph shows but this node has not matched
        yet, and for the cancel service — a base or a navigation stack that has only just come up."""
        import time

        deadline = time.monotonic() + timeout_s
        for key in keys:
            pub = self.publishers.get(key)
            if pub is None:
                continue
            topic = pub.topic_name
            while (self.node.count_subscribers(topic) > pub.get_subscription_count() and time.monotonic() < deadline):
                time.sleep(0.02)
        if self.cancel_client is not None and "cancel_goal" in keys:
            self.cancel_client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic()))
        log.debug("shutdown: cmd_vel matched %s, cancel service %s",
                  self.publishers["cmd_vel"].get_subscription_count() if "cmd_vel" in self.publishers else None,
                  self.cancel_client.service_is_ready() if self.cancel_client is not None else None)

    def _flush(self, keys: list[str], timeout_s: float = SHUTDOWN_FLUSH_S) -> None:
        """Wait until the subscribers acknowledged the last messages of ``keys`` (and a cancel call answered)."""
        from rclpy.duration import Duration

        for key in keys:
            pub = self.publishers.get(key)
            if pub is not None and pub.get_subscription_count() > 0:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))
        if self._cancel_future is not None:
            import rclpy

            rclpy.spin_until_future_complete(self.node, self._cancel_future, timeout_sec=timeout_s)


def run_node(settings: NodeSettings, namespace: str | None = None, use_sim_time: bool = False,
             ros_args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C / SIGTERM (``semnav ros2 run``); 0 on a clean stop."""
    rclpy = require_rclpy()
    interruptible()
    rclpy.init(args=["semnav", *(ros_args or [])], signal_handler_options=_no_signal_handlers())
    node = None
    try:
        node = SemnavNode(settings, namespace=namespace, use_sim_time=use_sim_time)
        rclpy.spin(node.node)
    except KeyboardInterrupt:
        log.info("stopping: zero velocity%s", ", goal cancelled" if settings.robot.mode == "goal_pose" else "")
    finally:
        if node is not None:
            node.shutdown()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


def interruptible() -> None:
    """SIGINT raises KeyboardInterrupt here even when this process was started with it ignored.

    A process inherits an ignored SIGINT (a background job of a non-interactive shell, ``nohup``, some
    supervisors) and Python then leaves it ignored, so ``ros2 launch``'s SIGINT or a bench's stop would not
    stop the node: it would be killed later without its zero velocity or goal cancel (and a bench would
    go on waiting for a node that had stopped).
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _no_signal_handlers() -> Any:
    """rclpy's option to leave SIGINT / SIGTERM to semnav's CLI (they raise KeyboardInterrupt there)."""
    from rclpy.signals import SignalHandlerOptions

    return SignalHandlerOptions.NO


__all__ = ["OUTPUT_TYPES", "SemnavNode", "qos_of", "run_node"]
