"""The node's logic without ROS: messages in, messages out, through :class:`semnav.robot.runner.RobotRunner`.

:class:`NodeCore` takes messages by their fields (from rclpy, or read from a bag by rosbags) and returns
what to publish as :class:`Out` items built with a :class:`~semnav.ros2.kit.MessageKit`. The rclpy node
(:mod:`semnav.ros2.node`) subscribes and publishes around it; ``semnav ros2 record`` and ``replay``
(:mod:`semnav.ros2.bag`) call it directly. It never raises on bad input: a message it cannot use, a camera
it cannot model, a missing input are logged as throttled warnings (one line each, naming the topic) and
the node waits; an odometry gap pauses the robot (zero velocity, no new command).

Every output is in the odometry frame (REP 105 ``odom``; :attr:`NodeConfig.odom_frame` overrides the
name). Stamps are those of the image a command was decided on.
"""

from __future__ import annotations

import json
import logging
import math
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, LabelFrames
from semnav.robot.commands import Command, CommandMode
from semnav.robot.runner import MapView, RobotRunner, RobotStep
from semnav.robot.sensors import CameraInfo, Mount, RobotInputError, camera_spec
from semnav.robot.timing import Odometry
from semnav.ros2 import messages as m
from semnav.ros2.kit import MessageKit
from semnav.ros2.settings import NodeSettings

log = logging.getLogger("semnav.ros2")

WAIT_WARN_S = 1.0
"""Wall seconds a wait of the runner must last before it is warned about."""

KEEP_FRAMES = 8
"""Images (and label images) per topic kept while their partner of the same stamp is awaited."""


@dataclass(frozen=True)
class Out:
    """One thing to publish: ``key`` names the output topic (:class:`~semnav.ros2.settings.TopicsConfig`
    field); ``msg`` is None for ``cancel_goal`` (the shell calls the service)."""

    key: str
    msg: Any


class Throttle:
    """Logs each warning key at most once per ``period_s`` seconds (wall clock)."""

    def __init__(self, period_s: float, logger: logging.Logger = log) -> None:
        self.period_s = period_s
        self.logger = logger
        self._last: dict[str, float] = {}
        self.counts: dict[str, int] = {}

    def warn(self, key: str, text: str) -> bool:
        """Log ``text`` unless ``key`` was logged less than ``period_s`` ago; True when logged."""
        self.counts[key] = self.counts.get(key, 0) + 1
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) < self.period_s:
            return False
        self._last[key] = now
        n = self.counts[key]
        self.logger.warning("%s%s", text, f" ({n} times so far)" if n > 1 else "")
        return True


def _robot_info(msg: Any) -> CameraInfo:
    """A ``sensor_msgs/CameraInfo`` as :class:`semnav.robot.sensors.CameraInfo`."""
    return CameraInfo(width=int(msg.width), height=int(msg.height), k=tuple(float(v) for v in msg.k),
                      d=tuple(float(v) for v in msg.d), distortion_model=str(msg.distortion_model),
                      p=tuple(float(v) for v in msg.p), frame_id=str(msg.header.frame_id))


def _same_camera(a: CameraInfo, b: CameraInfo) -> bool:
    return (a.width, a.height) == (b.width, b.height) and np.allclose(a.k, b.k) and a.frame_id == b.frame_id


class NodeCore:
    """The node: inputs by message, outputs as :class:`Out` lists (see the module docstring).

    Args:
        settings: the node's settings (agent, topics, robot interface).
        kit: how output messages are built.
        runner: a ready runner (tests); default: ``RobotRunner.for_agent`` of the settings.
    """

    def __init__(self, settings: NodeSettings, kit: MessageKit, runner: RobotRunner | None = None) -> None:
        self.settings = settings
        self.kit = kit
        self.topics = settings.node.topics
        self.mode = CommandMode(settings.robot.mode)
        self.runner = runner if runner is not None else RobotRunner.for_agent(
            settings.agent, settings.agent_overrides, settings.robot)
        self.needs_labels = agent_needs_labels(settings.agent, settings.agent_overrides)
        self.throttle = Throttle(settings.node.warn_period_s)
        self.frame_id = settings.node.odom_frame
        self.counts = {"goal_pose": 0, "cmd_vel": 0, "action": 0}
        self.search = 0
        self.room_types: tuple[str, ...] | None = None
        self.room_house = ""
        self._infos: dict[str, CameraInfo] = {}
        self._cameras_set = False
        self._rgb: dict[float, NDArray[np.uint8]] = {}
        self._labels: dict[float, NDArray[np.int32]] = {}
        self._depth_m: dict[float, NDArray[np.float32]] = {}
        self._arrived: dict[float, float] = {}
        self._cancelled = False
        self._last_pose: Odometry | None = None
        self._decisions = 0
        self._cpu_mark = time.process_time()
        self._frame: dict[str, Any] = {}
        self._seen: dict[str, float] = {}
        self._sent: str | None = None
        self._decision: dict[str, Any] = {}
        self._waiting_since: dict[str, float] = {}
        self.base_frame = ""
        self.mount_lookup: Callable[[str, str], Mount | None] | None = None
        self.peers: Callable[[], dict[str, Any]] | None = None
        self.target = ""
        self.frame_stats: list[dict[str, float]] = []
        if settings.target:
            self._set_target(settings.target)

    # ------------------------------------------------------------------ inputs
    def on_target(self, msg: Any) -> None:
        """``std_msgs/String``: a new search for its category; an empty string cancels the search."""
        self._set_target(str(msg.data).strip())

    def _set_target(self, target: str) -> None:
        self.search += 1
        self.target = target
        self._decision = {}  # the last search's decision is not this one's
        self._rgb.clear()
        self._labels.clear()
        self._depth_m.clear()
        try:
            self.runner.set_target(target or None)
        except (RobotInputError, ValueError) as e:
            self.throttle.warn("target", f"target {target!r} on {self.topics.target}: {e}")
            return
        log.info("search %d: %s", self.search, f"looking for {target!r}" if target else "cancelled")

    def on_room_types(self, msg: Any) -> None:
        """The sim's room types of the current house (``std_msgs/String``, JSON ``{"house", "room_types"}``)."""
        try:
            value = json.loads(str(msg.data))
            self.room_types = tuple(str(t) for t in value["room_types"])
            self.room_house = str(value.get("house", ""))
        except (ValueError, KeyError, TypeError) as e:
            self.throttle.warn("room_types", f"room types on {self.topics.room_types}: not JSON with room_types ({e})")

    def on_camera_info(self, which: str, msg: Any) -> None:
        """``sensor_msgs/CameraInfo`` of the ``"rgb"`` or ``"depth"`` camera; the agent is built once both are known."""
        info = _robot_info(msg)
        old = self._infos.get(which)
        if old is not None and self._cameras_set:
            if not _same_camera(old, info):
                self.throttle.warn(f"info-{which}", f"camera_info on {self._info_topic(which)} changed after the "
                                   "agent was built: the first one is kept (restart the node for a new camera)")
            return
        self._infos[which] = info
        self._try_cameras()

    def _info_topic(self, which: str) -> str:
        return self.topics.rgb_info if which == "rgb" else self.topics.depth_info

    def _try_cameras(self) -> None:
        rgb, depth = self._infos.get("rgb"), self._infos.get("depth")
        if rgb is None or depth is None:
            return
        cfg = self.settings.node
        rgb_mount, depth_mount = self._mount(rgb, cfg.rgb_mount), self._mount(depth, cfg.depth_mount)
        if rgb_mount is None or depth_mount is None:
            return
        try:
            dspec = camera_spec(depth, depth_mount, cfg.depth_range, cfg.rectified, name="depth")
            aligned = _same_camera(rgb, depth) and rgb_mount == depth_mount
            rspec = None if aligned else camera_spec(rgb, rgb_mount, cfg.depth_range, cfg.rectified, name="rgb")
            self.runner.set_cameras(dspec, rspec)
        except (RobotInputError, ValueError) as e:
            self.throttle.warn("cameras", f"camera_info on {self.topics.depth_info} / {self.topics.rgb_info}: {e}")
            return
        self._cameras_set = True
        log.info("cameras: depth %dx%d, rgb %s", depth.width, depth.height,
                 "the same (aligned depth)" if rspec is None else f"{rgb.width}x{rgb.height}")

    def _mount(self, info: CameraInfo, fallback: Mount) -> Mount | None:
        """The camera's mount: from tf (``mount_lookup``: base frame -> the CameraInfo's frame) when there is one,
        else the settings'; None while tf has no transform yet (and odometry has not named the base frame)."""
        if self.mount_lookup is None or not info.frame_id:
            return fallback
        if not self.base_frame:
            self.throttle.warn("tf-base", f"tf: waiting for odometry on {self.topics.odom} to name the base frame")
            return None
        mount = self.mount_lookup(self.base_frame, info.frame_id)
        if mount is None:
            self.throttle.warn(f"tf-{info.frame_id}", f"tf: no transform {self.base_frame} -> {info.frame_id} yet "
                               "(set node.use_tf=false to use node.rgb_mount / depth_mount)")
        return mount

    def on_rgb(self, msg: Any) -> None:
        """A colour ``sensor_msgs/Image`` (rgb8, bgr8, rgba8, bgra8, mono8)."""
        try:
            rgb = m.image_rgb(msg, self.topics.rgb)
        except m.BadMessage as e:
            self.throttle.warn("rgb", str(e))
            return
        t = m.stamp_s(msg.header.stamp)
        self._seen["rgb"] = t
        self._arrived[t] = time.perf_counter()
        _trim(self._arrived, 4 * KEEP_FRAMES)
        if self.needs_labels:
            self._rgb[t] = rgb
            _trim(self._rgb, KEEP_FRAMES)
            self._flush_labelled()
        else:
            self._add_rgb(t, rgb, None)

    def on_depth(self, msg: Any) -> None:
        """A depth ``sensor_msgs/Image`` (32FC1 metres, 16UC1 millimetres; REP 118)."""
        try:
            depth = m.image_depth(msg, self.topics.depth)
        except m.BadMessage as e:
            self.throttle.warn("depth", str(e))
            return
        t = m.stamp_s(msg.header.stamp)
        self._seen["depth"] = t
        enc = "16UC1" if depth.dtype == np.uint16 else "32FC1"
        try:
            self.runner.add_depth(t, depth, enc)
        except (RobotInputError, ValueError) as e:
            self.throttle.warn("depth", f"depth on {self.topics.depth}: {e}")
            return
        if self.needs_labels:  # the labels' metric depth: as sent (32FC1), or millimetres with 0 = nothing hit
            self._depth_m[t] = depth if depth.dtype == np.float32 else np.where(
                depth > 0, depth.astype(np.float32) / 1000.0, np.float32(np.inf)).astype(np.float32)
            _trim(self._depth_m, KEEP_FRAMES)
            self._flush_labelled()

    def on_labels(self, msg: Any) -> None:
        """The sim's label image (``32SC3``: semantic, instance, room per pixel), for ground-truth perception."""
        try:
            lab = m.image_labels(msg, self.topics.labels)
        except m.BadMessage as e:
            self.throttle.warn("labels", str(e))
            return
        t = m.stamp_s(msg.header.stamp)
        self._seen["labels"] = t
        self._labels[t] = lab
        _trim(self._labels, KEEP_FRAMES)
        self._flush_labelled()

    def _flush_labelled(self) -> None:
        """Hand the runner every RGB frame whose labels, depth and room types have arrived."""
        if self.room_types is None:
            if self._rgb:
                self.throttle.warn("room_types", f"waiting for the room types on {self.topics.room_types} "
                                   "(ground-truth perception needs `semnav ros2 sim`'s labels)")
            return
        for t in sorted(self._rgb):
            lab, depth = self._labels.get(t), self._depth_m.get(t)
            if lab is None or depth is None:
                continue
            rgb = self._rgb.pop(t)
            labels = LabelFrames(np.ascontiguousarray(lab[..., 0]), np.ascontiguousarray(lab[..., 1]),
                                 np.ascontiguousarray(lab[..., 2]), self.room_types, depth)
            self._labels.pop(t)
            self._add_rgb(t, rgb, labels)

    def _add_rgb(self, t: float, rgb: NDArray[np.uint8], labels: LabelFrames | None) -> None:
        try:
            self.runner.add_rgb(t, rgb, labels)
        except (RobotInputError, ValueError) as e:
            self.throttle.warn("rgb", f"image on {self.topics.rgb}: {e}")

    def on_odometry(self, msg: Any) -> None:
        """``nav_msgs/Odometry`` of the base (pose in the odom frame, twist in the base frame)."""
        try:
            pose = m.odometry(msg, self.topics.odom)
        except m.BadMessage as e:
            self.throttle.warn("odom", str(e))
            return
        if not self.frame_id:
            self.frame_id = pose.frame_id or "odom"
        if not self.base_frame and str(msg.child_frame_id):
            self.base_frame = str(msg.child_frame_id)
            if not self._cameras_set:
                self._try_cameras()
        v, w = m.twist(msg.twist)
        odom = Odometry(pose.t, pose.x, pose.y, pose.yaw, v, w)
        self._last_pose = odom
        self._seen["odom"] = pose.t
        self.runner.add_odometry(odom)

    # ------------------------------------------------------------------ outputs
    def step(self, now: float, trigger: str = "") -> list[Out]:
        """Let the runner decide at ROS time ``now`` (seconds); what to publish.

        ``trigger`` names the input that came (``"odom"``, ``"rgb"``, ...; ``"timer"`` for the periodic
        call): velocities go out on odometry and on each decision, at the odometry's rate.
        """
        if not self._cameras_set:
            missing = [self._info_topic(w) for w in ("rgb", "depth") if w not in self._infos]
            if missing:
                self._note_waiting(f"camera_info on {' and '.join(missing)}", "waiting for ")
            return [self._status(now, None)]
        t0 = time.thread_time()
        rs = self.runner.step(now)
        outs = self._commands(rs, now, trigger)
        self._note_waiting(rs.waiting)
        if rs.acted:
            outs += self._acted(rs, now, time.thread_time() - t0)
            self._decision = {"search": self.search, "image_stamp": rs.image_stamp,
                              "action": None if rs.action is None else Action(rs.action).name,
                              "command": self._sent, "count": self.counts.get(self._sent or "", 0), **self._frame}
        outs.append(self._status(now, rs))
        return outs

    def _note_waiting(self, waiting: str | None, prefix: str = "waiting: ") -> None:
        """Warn (throttled) about a wait that lasts: a frame waiting a moment for its odometry is normal."""
        if waiting is None:
            self._waiting_since.clear()
            return
        key = "waiting:" + re.sub(r"[-+0-9.e]+", "#", waiting)
        since = self._waiting_since.setdefault(key, time.monotonic())
        if time.monotonic() - since >= WAIT_WARN_S:
            self.throttle.warn(key, f"{prefix}{waiting}")

    def _commands(self, rs: RobotStep, now: float, trigger: str) -> list[Out]:
        cmd: Command = rs.command
        k, outs = self.kit, []
        stamp = rs.image_stamp if rs.image_stamp is not None else now
        if cmd.cancel and not self._cancelled:
            self._cancelled = True
            outs += self._cancel_outputs(now)
        elif not cmd.cancel:
            self._cancelled = False
        if cmd.twist is not None and (trigger == "odom" or rs.acted or cmd.cancel):
            outs.append(Out("cmd_vel", m.twist_msg(k, cmd.twist.linear_x, cmd.twist.angular_z)))
        if cmd.goal is not None and cmd.new:
            outs.append(Out("goal_pose", m.pose_stamped_msg(k, stamp, self.frame_id or "odom", cmd.goal.x, cmd.goal.y,
                                                            cmd.goal.yaw)))
        if cmd.action is not None and cmd.new:
            outs.append(Out("action", m.string_msg(k, Action(cmd.action).name)))
        self._sent = None
        for o in outs:
            if o.key in self.counts:
                self.counts[o.key] += 1
                self._sent = o.key
        return outs

    def _cancel_outputs(self, now: float) -> list[Out]:
        """Zero velocity (modes that drive the base) or the navigation goal cancelled (goal_pose)."""
        if self.mode == CommandMode.GOAL_POSE:
            return [Out("cancel_goal", None)]
        return []  # the runner's cancel command carries the zero twist

    def heartbeat(self, now: float) -> list[Out]:
        """The status alone (no step): what a sim-time node publishes periodically."""
        return [self._status(now, None)]

    def shutdown(self, now: float) -> list[Out]:
        """What to publish when the node stops: zero velocity, and in goal_pose mode the goal cancelled."""
        outs = [Out("cmd_vel", m.twist_msg(self.kit, 0.0, 0.0))]
        if self.mode == CommandMode.GOAL_POSE:
            outs.append(Out("cancel_goal", None))
        return outs

    def hold_goal(self, now: float) -> Out | None:
        """A goal at the base's last pose (stops a stack that has no cancel service), or None before odometry."""
        p = self._last_pose
        if p is None:
            return None
        self.counts["goal_pose"] += 1
        return Out("goal_pose", m.pose_stamped_msg(self.kit, now, self.frame_id or "odom", p.x, p.y, p.yaw))

    def _acted(self, rs: RobotStep, now: float, step_cpu_s: float) -> list[Out]:
        self._decisions += 1
        cpu = time.process_time()
        arrived = self._arrived.pop(rs.image_stamp, None) if rs.image_stamp is not None else None
        self._frame = {"step_cpu_ms": round(1000.0 * step_cpu_s, 3),
                       "frame_cpu_ms": round(1000.0 * (cpu - self._cpu_mark), 3),
                       "node_latency_ms": None if arrived is None else round(1000.0 * (time.perf_counter() - arrived), 3)}
        self._cpu_mark = cpu
        self.frame_stats.append(dict(self._frame))
        if (self._decisions - 1) % self.settings.node.map_every:
            return []
        view = self.runner.map_view()
        return [] if view is None else self.map_outputs(view, rs.image_stamp if rs.image_stamp is not None else now)

    def map_outputs(self, view: MapView, t: float) -> list[Out]:
        """The map, the value map, the frontiers (coloured by P_S) and the found object's pose."""
        k, frame = self.kit, self.frame_id or "odom"
        origin = (view.origin.x, view.origin.y, view.origin.yaw)
        occ = np.full(view.explored.shape, -1, dtype=np.int8)
        occ[view.explored] = 0
        occ[view.obstacles] = 100
        val = np.full(view.explored.shape, -1, dtype=np.int8)
        if view.value is not None:
            val[view.explored] = np.clip(np.rint(100.0 * view.value[view.explored]), 0, 100).astype(np.int8)
        outs = [Out("map", m.grid_msg(k, occ, view.resolution, origin, t, frame)),
                Out("value_map", m.grid_msg(k, val, view.resolution, origin, t, frame))]
        markers = [m.marker_msg(k, t, frame, "", 0, m.MARKER_SPHERE, 0.0, m.p_colour(k, 0.0), action=m.MARKER_DELETEALL)]
        for f in view.frontiers:
            markers.append(m.marker_msg(k, t, frame, "frontiers", int(f.id), m.MARKER_SPHERE, 0.4 if f.chosen else 0.25,
                                        m.p_colour(k, f.p), f.x, f.y, text=f"P_S {f.p:.2f}"))
        if view.path:
            markers.append(m.marker_msg(k, t, frame, "path", 0, m.MARKER_LINE_STRIP, 0.05,
                                        k.msg("std_msgs/msg/ColorRGBA", r=0.2, g=0.4, b=1.0, a=0.9), points=view.path))
        outs.append(Out("frontiers", m.marker_array_msg(k, markers)))
        if view.found is not None:
            outs.append(Out("object_pose", m.pose_stamped_msg(k, t, frame, view.found.x, view.found.y, view.found.yaw)))
        return outs

    def _status(self, now: float, rs: RobotStep | None) -> Out:
        st: dict[str, Any] = {"now": now, "search": self.search, "target": self.target, "commands": dict(self.counts),
                              "mode": self.mode.value, "cameras": self._cameras_set, "room_house": self.room_house,
                              "seen": dict(self._seen), "decision": self._decision,
                              "labels": bool(self.needs_labels)}
        if self.peers is not None:
            st["peers"] = self.peers()
        if rs is not None:
            s = rs.status
            st.update({"step": s.step, "found": s.found, "stopped": s.stopped,
                       "stop_reason": s.stop_reason, "agent_mode": s.agent_mode, "reason": s.reason, "paused": s.paused,
                       "waiting": rs.waiting, "warning": s.warning})
            if s.warning:
                self.throttle.warn("target-warning", f"target {s.target!r}: {s.warning}")
        return Out("status", m.json_msg(self.kit, st))

    @property
    def latest_stamp(self) -> float:
        """The newest input stamp seen (seconds; 0 before any)."""
        return max(self._seen.values(), default=0.0)

    def close(self) -> None:
        """Stop the agent's background work."""
        self.runner.close()


def agent_needs_labels(variant: str, overrides: Mapping[str, Any]) -> bool:
    """Whether agent ``variant`` with ``overrides`` reads simulator label frames (ground-truth perception),
    known before the cameras are (the node subscribes the sim's label topics at start-up)."""
    from semnav.agents import make_agent

    agent = make_agent(variant, None, overrides)
    try:
        return "labels" in agent.privileged
    finally:
        agent.close()


def _trim(d: dict[float, Any], keep: int) -> None:
    """Drop the oldest stamps of ``d`` beyond ``keep``."""
    while len(d) > keep:
        d.pop(min(d))


def status_of(msg: Any) -> Mapping[str, Any]:
    """The JSON of a ``/semnav/status`` message as a mapping."""
    return json.loads(str(msg.data))


__all__ = ["KEEP_FRAMES", "NodeCore", "Out", "Throttle", "status_of"]
