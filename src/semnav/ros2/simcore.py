"""The embedded simulator as a ROS 2 robot, without ROS: its topics as messages, commands in, episodes out.

:class:`SimCore` turns :class:`semnav.sim.continuous.ContinuousSim` frames into the messages a robot
publishes (``/clock``, odometry, RGB and depth images with their CameraInfo, and for ground-truth
perception the label image and room types) and applies what comes back (``cmd_vel`` twists, ``goal_pose``
goals for the sim's path follower standing in for Nav2, discrete actions as exact relative motions, the
goal cancel).

:class:`EpisodeDriver` runs episodes **lock-step** through a :class:`Transport` (the middleware for
``semnav ros2 sim`` / ``bench``, direct calls for ``record``): it publishes the inputs of one tick at sim time
``t``, waits for the node's status to show that it has taken every one of them in (and for the commands it
says it sent), then applies the command and advances the simulation. Results therefore do not depend on how
loaded the machine is; wall-clock latency (frame published -> command received) is measured on the way.

Ticks: in ``discrete`` mode one tick per agent decision (the action is applied exactly, as ``semnav eval``
does); in ``goal_pose`` and ``cmd_vel`` modes ticks of ``1 / control_hz`` sim seconds with odometry each
tick and images at ``camera_hz``.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from semnav.datatypes import Action
from semnav.robot.commands import CommandMode
from semnav.ros2 import messages as m
from semnav.ros2.core import Out
from semnav.ros2.kit import MessageKit
from semnav.sim.continuous import ContinuousSim
from semnav.sim.episodes import EpisodeSpec

log = logging.getLogger("semnav.ros2")

CAMERA_FRAME = "camera_optical_frame"
BASE_FRAME = "base_footprint"
ODOM_FRAME = "odom"


@dataclass(frozen=True)
class SimBridgeConfig:
    """How the sim talks to the node (``semnav ros2 sim`` / ``bench`` options).

    Attributes:
        mode: the command mode the node runs in (discrete: one tick per decision).
        camera_hz: images per simulated second in the continuous modes (odometry comes at the sim's
            ``control_hz``).
    """

    mode: str = "discrete"
    camera_hz: float = 5.0

    def __post_init__(self) -> None:
        CommandMode(self.mode)
        if not self.camera_hz > 0:
            raise ValueError(f"camera_hz must be > 0, got {self.camera_hz}")


WAIT_S = 20.0
"""Wall seconds the sim waits for the node's answer to a tick before sending it again."""
RETRIES = 3
"""Sends of a tick before the episode is given up as an error."""
MAX_IDLE_FRAMES = 200
"""Frames in a row the node may leave without a decision before the episode is given up."""


class Transport(Protocol):
    """How the driver reaches the node: the middleware, or direct calls."""

    def send(self, outs: list[Out]) -> None:
        """Publish ``outs`` (keys: :class:`TopicsConfig` fields and ``"clock"``)."""
        ...

    def wait(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Process incoming messages until ``done()`` (True) or ``timeout_s`` wall seconds pass (False)."""
        ...


class SimCore:
    """The sim's messages (see the module docstring). Sim time ``t`` = ``offset`` + the sim's own clock, so
    the ROS clock never goes back between episodes."""

    def __init__(self, sim: ContinuousSim, kit: MessageKit, labels: bool = True) -> None:
        self.sim = sim
        self.kit = kit
        self.labels = labels
        self.offset = 1.0
        self._last_t = 0.0

    @property
    def t(self) -> float:
        """The ROS time of the sim's present (seconds), rounded to whole nanoseconds."""
        return round(self.offset + float(self.sim.time), 9)

    def start(self, spec: EpisodeSpec) -> list[Out]:
        """Reset the sim to ``spec``; the room types of its house (labels on) and the episode's target."""
        self.offset = max(self.offset, self._last_t + 1.0)
        self.sim.reset(spec)
        self.offset = max(self.offset, self._last_t + 1.0 - float(self.sim.time))
        outs = []
        if self.labels:
            rooms = [r.room_type for r in self.sim.world.house.house.rooms]
            outs.append(Out("room_types", m.string_msg(self.kit, json.dumps({"house": spec.house_id, "room_types": rooms}))))
        return outs

    def target(self, category: str) -> Out:
        """The ``/semnav/target`` message of a search for ``category``."""
        return Out("target", m.string_msg(self.kit, category))

    def sensors(self, images: bool) -> list[Out]:
        """``/clock`` and odometry at the present; with ``images`` the camera frames (and labels)."""
        k, t = self.kit, self.t
        self._last_t = t
        pose, (v, w) = self.sim.odometry_pose, self.sim.velocity  # drifts with sim.noise.odometry
        outs = [Out("clock", k.msg("rosgraph_msgs/msg/Clock", clock=m.time_msg(k, t))),
                Out("odom", m.odometry_msg(k, t, pose.x, pose.y, pose.yaw, v, w, ODOM_FRAME, BASE_FRAME))]
        if not images:
            return outs
        frame = self.sim.sense()
        cam = self.sim.camera
        info = m.camera_info_msg(k, cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, t, CAMERA_FRAME)
        outs += [Out("rgb_info", info), Out("depth_info", info),
                 Out("rgb", m.image_msg(k, frame.rgb, t, CAMERA_FRAME)),
                 Out("depth", m.image_msg(k, np.asarray(frame.depth_m, dtype=np.float32), t, CAMERA_FRAME))]
        if self.labels:
            lab = frame.labels
            packed = np.stack([lab.semantic, lab.instance, lab.room], axis=-1).astype(np.int32)
            outs.append(Out("labels", m.image_msg(k, packed, t, CAMERA_FRAME)))
        return outs

    # ------------------------------------------------------------------ commands in
    def on_cmd_vel(self, msg: Any) -> None:
        """``geometry_msgs/Twist``: held until the next one."""
        v, w = m.twist(msg)
        self.sim.set_twist(v, w)

    def on_goal(self, msg: Any) -> None:
        """``geometry_msgs/PoseStamped`` in the odom frame: the path follower's new goal."""
        p = m.pose_stamped(msg)
        self.sim.set_goal(p.x, p.y, p.yaw)

    def on_cancel(self) -> None:
        """The navigation goal is cancelled: the follower stops."""
        self.sim.cancel_goal()


@dataclass
class TickLog:
    """What the driver measured in one episode (wall seconds; sim time in ``t``)."""

    latency_s: list[float] = field(default_factory=list)
    frame_cpu_ms: list[float] = field(default_factory=list)
    step_cpu_ms: list[float] = field(default_factory=list)
    resends: int = 0
    idle_frames: int = 0
    decisions: list[str] = field(default_factory=list)


class NodeLost(RuntimeError):
    """The node did not answer a tick (after the retries)."""


class EpisodeDriver:
    """Runs episodes lock-step with the node (see the module docstring).

    Args:
        core: the sim's messages.
        transport: how they reach the node; its incoming messages must be handed to :meth:`on_status`,
            :meth:`on_command` (``"cmd_vel"``, ``"goal_pose"``, ``"action"``) and :meth:`on_cancel`.
        config: the bridge's settings.
        node_exit: the node process's exit status, None while it runs (``Popen.poll``), when this process
            started it: a node that exited ends the wait for its answer at once instead of after the retries.
    """

    def __init__(self, core: SimCore, transport: Transport, config: SimBridgeConfig,
                 node_exit: Callable[[], int | None] | None = None) -> None:
        self.core = core
        self.transport = transport
        self.config = config
        self.node_exit = node_exit
        self.mode = CommandMode(config.mode)
        control_hz = float(core.sim.kinematics.control_hz)
        self.dt = 1.0 / control_hz
        self.frame_every = max(1, int(round(control_hz / config.camera_hz)))
        self.status: dict[str, Any] = {}
        self.received = {"cmd_vel": 0, "goal_pose": 0, "action": 0}
        self.arrivals: dict[str, list[float]] = {"cmd_vel": [], "goal_pose": [], "action": []}
        self.last_action: str | None = None
        self.log = TickLog()
        self._published: dict[float, float] = {}
        self._last_decision: Any = None
        self._search = 0
        self._idle_run = 0

    # ------------------------------------------------------------------ incoming
    def on_status(self, msg: Any) -> None:
        """The node's ``/semnav/status`` (JSON)."""
        try:
            self.status = json.loads(str(msg.data))
        except ValueError:
            log.warning("status: not JSON: %.80s", msg.data)

    def on_command(self, key: str, msg: Any) -> None:
        """A command from the node: applied to the sim at once (goal, twist) or at the tick's end (action)."""
        self.received[key] += 1
        self.arrivals[key].append(time.perf_counter())
        if key == "cmd_vel":
            self.core.on_cmd_vel(msg)
        elif key == "goal_pose":
            self.core.on_goal(msg)
        else:
            self.last_action = str(msg.data)

    def on_cancel(self) -> None:
        """The node cancelled its navigation goal."""
        self.core.on_cancel()

    # ------------------------------------------------------------------ episodes
    def run(self, spec: EpisodeSpec) -> TickLog:
        """Run ``spec`` to its end (STOP, the step limit); the sim then holds the episode's measures.

        Raises:
            NodeLost: the node stopped answering.
        """
        self.log = TickLog()
        self._last_decision, self._idle_run = None, 0
        outs = self.core.start(spec)
        self._wait(lambda: bool(self.status), "a first status", [])
        if outs and self.status.get("labels"):
            self.transport.send(outs)
            self._wait(lambda: self.status.get("room_house") == spec.house_id, "the room types", outs)
        search0 = int(self.status.get("search", 0))
        first = [self.core.target(spec.object_category)]
        self.transport.send(first)
        self._wait(lambda: int(self.status.get("search", 0)) > search0, "the new target", first)
        self._search = int(self.status.get("search", 0))
        if self.mode == CommandMode.DISCRETE:
            self._run_discrete()
        else:
            self._run_continuous()
        return self.log

    def _wait(self, done: Callable[[], bool], what: str, outs: list[Out]) -> None:
        for _attempt in range(RETRIES):
            if self.transport.wait(done, WAIT_S):
                return
            code = self.node_exit() if self.node_exit is not None else None
            if code is not None:
                raise NodeLost(f"the node exited (status {code}) while the sim waited for {what}")
            self.log.resends += 1
            log.warning("the node did not answer (%s) in %.0f s; sending again", what, WAIT_S)
            self.transport.send(outs)
        raise NodeLost(f"the node did not answer ({what}) after {RETRIES} sends of {WAIT_S:.0f} s each "
                       f"(its last status had seen {self.status.get('seen')}): is `semnav ros2 run` running on the "
                       "same topics?")

    def _seen_all(self, t: float, keys: list[str]) -> bool:
        st = self.status
        seen = st.get("seen") or {}
        if not all(abs(float(seen.get(k, -1.0)) - t) < 1e-6 for k in keys):
            return False
        sent = st.get("commands") or {}
        return all(self.received[k] >= int(sent.get(k, 0)) for k in self.received)

    def _tick(self, images: bool) -> dict[str, Any] | None:
        """Publish one tick's inputs and wait until the node took them all in; the new decision, if any.

        The images go first and the odometry (which completes the frame: it must bracket the image stamp)
        after the node has taken them in, so the node sees its inputs in the same order on every run.
        """
        outs = self.core.sensors(images)
        t = self.core.t
        frame = [o for o in outs if o.key not in ("clock", "odom")]
        base = [o for o in outs if o.key in ("clock", "odom")]
        if frame:
            keys = ["rgb", "depth"] + (["labels"] if self.core.labels and self.status.get("labels") else [])
            self.transport.send(frame)
            self._wait(lambda: self._seen_all(t, keys), f"the images at t={t:.3f}", frame)
            self._published[t] = time.perf_counter()  # the frame is complete once its odometry goes out
            while len(self._published) > 64:
                self._published.pop(min(self._published))
        self.transport.send(base)
        self._wait(lambda: self._seen_all(t, ["odom"]), f"the odometry at t={t:.3f}", base)
        return self._new_decision(self.status)

    def _new_decision(self, st: dict[str, Any]) -> dict[str, Any] | None:
        """The status's decision when it is a new one (and its measurements logged), else None."""
        d = st.get("decision") or {}
        stamp = d.get("image_stamp")
        if stamp is None or stamp == self._last_decision or int(d.get("search", self._search)) != self._search:
            return None  # none yet, the one already taken, or the last search's (sim time restarts at 0 per episode)
        self._last_decision = stamp
        key, n = d.get("command"), int(d.get("count") or 0)
        t_pub = self._published.get(float(stamp))
        if t_pub is not None and key in self.arrivals and 0 < n <= len(self.arrivals[key]):
            self.log.latency_s.append(self.arrivals[key][n - 1] - t_pub)
        for k in ("frame_cpu_ms", "step_cpu_ms"):
            if d.get(k) is not None:
                getattr(self.log, k).append(float(d[k]))
        self.log.decisions.append(str(d.get("action") or "STOP"))
        return d

    def _idle(self, st: dict[str, Any]) -> None:
        self.log.idle_frames += 1
        self._idle_run += 1
        if self._idle_run > MAX_IDLE_FRAMES:
            raise NodeLost(f"the node made no decision for {self._idle_run} frames in a row "
                           f"(waiting: {st.get('waiting')})")

    def _run_discrete(self) -> None:
        sim = self.core.sim
        while not sim.done:
            d = self._tick(images=True)
            if d is None:
                self._idle(self.status)
                sim.advance(self.dt)
                continue
            self._idle_run = 0
            action = Action[str(d.get("action") or "STOP")]
            if self.last_action != action.name:
                log.warning("the action received (%s) is not the status's (%s)", self.last_action, action.name)
            if action == Action.STOP:
                sim.stop()
                sim.world.move(Action.STOP)  # no motion; the trajectory gets the STOP's pose, as semnav eval's does
            else:
                sim.apply_discrete(action)
            sim.end_step(action, None)
            sim.advance(self.dt)

    def _run_continuous(self) -> None:
        sim = self.core.sim
        tick = 0
        while not sim.done:
            images = tick % self.frame_every == 0
            d = self._tick(images)
            if d is not None:
                self._idle_run = 0
                action = Action[str(d.get("action") or "STOP")]
                sim.end_step(action, None)
                if action == Action.STOP:
                    sim.stop()
                    break
            elif images:
                self._idle(self.status)
            sim.advance(self.dt)
            tick += 1


def percentile(xs: list[float], q: float) -> float | None:
    """The ``q``-th percentile of ``xs`` (None when empty)."""
    return None if not xs else float(np.percentile(np.asarray(xs, dtype=np.float64), q))


def finite(x: float | None) -> float | None:
    """``x`` rounded to 3 decimals, None for None or a non-finite value."""
    return None if x is None or not math.isfinite(x) else round(float(x), 3)


__all__ = ["BASE_FRAME", "CAMERA_FRAME", "ODOM_FRAME", "EpisodeDriver", "NodeLost", "SimBridgeConfig", "SimCore",
           "TickLog", "Transport", "finite", "percentile"]
