"""The robot interface: sensor streams in, commands out, any semnav agent in between (no ROS, no threads).

A driver (a ROS node, a robot SDK loop, the in-process simulator loop) feeds :class:`RobotRunner`
camera specs (:func:`~semnav.robot.sensors.camera_spec` of each CameraInfo and mount), a target,
odometry and stamped RGB and depth images as they come, and calls :meth:`RobotRunner.step` at its
control rate. Each step returns the :class:`~semnav.robot.commands.Command` to send now and, when the
agent decided at this step, what it decided on (the image stamp, the action, its StepRecord).

The agent decides in steps; the robot moves continuously between them (see
:mod:`semnav.robot.segments`). A decision is made on the newest RGB + depth pair (stamps within
``sync_tolerance_s``) taken after the last segment was done, with the odometry interpolated at the
depth image's stamp: **the agent works from the pose it is told, not the one it asked for**. Frames
older than ``max_frame_age_s`` are dropped; an odometry gap longer than ``odom_timeout_s`` pauses the
robot (zero velocity, no new goal) until odometry comes back.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import GOAL_ID
from semnav.datatypes import (
    Action,
    CameraSpec,
    Embodiment,
    LabelFrames,
    Observation,
    Pose2D,
    Privileged,
    StepRecord,
)
from semnav.interfaces import Agent
from semnav.robot.commands import Command, CommandMode, GoalPose, MotionTolerance, Twist, VelocityLimits
from semnav.robot.frames import MapView, gps_compass, map_view
from semnav.robot.segments import Segment, SegmentRule
from semnav.robot.sensors import RobotInputError, decode_depth, decode_rgb, normalize_depth_m
from semnav.robot.timing import FramePairer, Odometry, OdometryBuffer, StampedImage

log = logging.getLogger(__name__)

MODES = tuple(m.value for m in CommandMode)
"""The command modes by name."""
DISCRETE_VIA = ("cmd_vel", "action")
"""How discrete actions are executed: by our executor closed on odometry (velocities), or by the robot."""


@dataclass(frozen=True)
class RobotConfig:
    """Settings of the robot interface (``--set robot.<key>`` of ``semnav bench robot``; the node's parameters).

    Attributes:
        mode: ``goal_pose``, ``cmd_vel`` or ``discrete``.
        discrete_via: ``cmd_vel`` (our executor closes each action on odometry) or ``action`` (the robot
            executes the action itself; the next decision waits for a newer frame).
        sync_tolerance_s: RGB and depth images are a pair when their stamps differ by at most this, seconds.
        odom_tolerance_s: odometry must bracket an image stamp within this, seconds.
        max_frame_age_s: frames older than this (against ``now``) are dropped, seconds.
        odom_timeout_s: no odometry for this long pauses the robot, seconds.
        max_linear_mps, max_angular_rps: speed limits, m/s and rad/s.
        decel_mps2, angular_decel_rps2: the braking our velocity controllers plan with.
        lookahead_m: the path tracker's lookahead, metres.
        rotate_in_place_deg: the path tracker turns in place while its lookahead point is farther off the
            heading than this, degrees.
        max_steer_deg: in cmd_vel mode a step forward steers as if the path's next point were at most this
            far off the heading the agent checked, degrees (0: straight along it; steering off the checked
            heading costs collisions: SR 0.75 at 15 degrees on 20 ProcTHOR episodes, 1.0 of 5 hard ones at 0).
        forward_step_m, turn_deg: the agent's step (metres) and turn (degrees).
        agent_radius_m: the robot's radius, metres.
        max_steps: decisions per search before it gives up.
        decision_timeout_s: the longest a decision's segment runs, seconds.
        stall_s: a segment in which the robot has not moved for this long is over (blocked), seconds.
        goal_change_m, goal_change_deg: a goal pose is re-published when it moves more than this.
        approach_offset_m: a goal pose toward a found object stops this far before it, metres (while the
            agent's path does not reach that far; then the goal is the path's end).
        motion_tolerance_m, motion_tolerance_deg: a relative motion is done within this of its target.
        control_dt_s: the control period assumed at the first step, seconds.
    """

    mode: str = "cmd_vel"
    discrete_via: str = "cmd_vel"
    sync_tolerance_s: float = 0.05
    odom_tolerance_s: float = 0.1
    max_frame_age_s: float = 0.5
    odom_timeout_s: float = 0.5
    max_linear_mps: float = 0.5
    max_angular_rps: float = 1.0
    decel_mps2: float = 0.8
    angular_decel_rps2: float = 2.5
    lookahead_m: float = 0.3
    rotate_in_place_deg: float = 25.0
    max_steer_deg: float = 0.0
    forward_step_m: float = 0.25
    turn_deg: float = 30.0
    agent_radius_m: float = 0.18
    max_steps: int = 500
    decision_timeout_s: float = 4.0
    stall_s: float = 1.0
    goal_change_m: float = 0.3
    goal_change_deg: float = 20.0
    approach_offset_m: float = 0.6
    motion_tolerance_m: float = 0.005
    motion_tolerance_deg: float = 0.5
    control_dt_s: float = 0.05

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.discrete_via not in DISCRETE_VIA:
            raise ValueError(f"discrete_via must be one of {', '.join(DISCRETE_VIA)}, got {self.discrete_via!r}")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1, got {self.max_steps!r}")
        for name in ("sync_tolerance_s", "odom_tolerance_s", "max_frame_age_s", "odom_timeout_s", "forward_step_m",
                     "turn_deg", "decision_timeout_s", "stall_s", "goal_change_m", "goal_change_deg", "motion_tolerance_m",
                     "motion_tolerance_deg", "control_dt_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not (math.isfinite(self.agent_radius_m) and self.agent_radius_m >= 0.0 and self.approach_offset_m >= 0.0):
            raise ValueError("agent_radius_m and approach_offset_m must be >= 0 metres")
        if not (math.isfinite(self.max_steer_deg) and 0.0 <= self.max_steer_deg <= 90.0):
            raise ValueError(f"max_steer_deg must be in [0, 90] degrees, got {self.max_steer_deg}")
        self.limits  # noqa: B018 - VelocityLimits' own checks

    @property
    def command_mode(self) -> CommandMode:
        """:attr:`mode` as a :class:`CommandMode`."""
        return CommandMode(self.mode)

    @property
    def limits(self) -> VelocityLimits:
        """The speed limits of our controllers."""
        return VelocityLimits(self.max_linear_mps, self.max_angular_rps, self.decel_mps2, self.angular_decel_rps2,
                              self.lookahead_m, math.radians(self.rotate_in_place_deg))

    @property
    def rule(self) -> SegmentRule:
        """The decision rule of the segments."""
        return SegmentRule(self.forward_step_m, math.radians(self.turn_deg), self.decision_timeout_s, self.stall_s,
                           self.goal_change_m, math.radians(self.goal_change_deg), self.approach_offset_m,
                           math.radians(self.max_steer_deg))

    def embodiment(self, depth: CameraSpec, rgb: CameraSpec | None = None) -> Embodiment:
        """The agent's robot with these cameras (``rgb`` None or equal to ``depth``: aligned images)."""
        return Embodiment(camera=depth, forward_step_m=self.forward_step_m, turn_rad=math.radians(self.turn_deg),
                          agent_radius_m=self.agent_radius_m, max_steps=self.max_steps,
                          rgb_camera=None if rgb is None or rgb == depth else rgb)


@dataclass(frozen=True)
class RobotStatus:
    """What the node publishes on ``/semnav/status``.

    Attributes:
        mode: the command mode.
        target: the category searched for (None: no search).
        step: decisions so far in this search.
        found: the agent stopped at a confirmed goal.
        stopped: the search is over (STOP, max steps, cancelled).
        stop_reason: why it stopped ("" while running).
        agent_mode: the agent's mode at its last decision (spin, explore, approach, ...).
        reason: the agent's reason at its last decision.
        paused: why the robot is paused now (None: not paused).
        warning: a standing warning about the search (a target the detector has no class for), or None.
    """

    mode: str
    target: str | None
    step: int
    found: bool
    stopped: bool
    stop_reason: str
    agent_mode: str
    reason: str
    paused: str | None
    warning: str | None = None


@dataclass(frozen=True, eq=False)
class RobotStep:
    """The result of one :meth:`RobotRunner.step`.

    Attributes:
        command: what to send now.
        acted: the agent decided at this step.
        image_stamp: the depth stamp of the frame it decided on (None: it did not decide).
        action: its action (None: it did not decide).
        record: its StepRecord (episode frame; None: it did not decide).
        waiting: why nothing new happens (a frame, odometry, camera info...), for a throttled warning.
        status: the status now.
        episode_origin: the odom pose of the episode frame's origin (None before the first decision).
    """

    command: Command
    acted: bool
    image_stamp: float | None
    action: Action | None
    record: StepRecord | None
    waiting: str | None
    status: RobotStatus
    episode_origin: Pose2D | None


AgentFactory = Callable[[Embodiment], Agent]
"""Builds the agent for a robot (called when the cameras are known)."""


class RobotRunner:
    """Runs an agent on sensor streams (see the module docstring).

    Args:
        agent_factory: builds the agent from the robot's :class:`~semnav.datatypes.Embodiment`.
        config: the interface's settings.
    """

    def __init__(self, agent_factory: AgentFactory, config: RobotConfig = RobotConfig()) -> None:
        self._factory = agent_factory
        self.config = config
        self.mode = config.command_mode
        self._limits = config.limits
        self._rule = config.rule
        self._tolerance = MotionTolerance(config.motion_tolerance_m, math.radians(config.motion_tolerance_deg),
                                          config.decision_timeout_s)
        self._odom = OdometryBuffer(config.odom_tolerance_s)
        self._frames = FramePairer(config.sync_tolerance_s)
        self.agent: Agent | None = None
        self.embodiment: Embodiment | None = None
        self._target: str | None = None
        self._warning: str | None = None
        self._last_now: float | None = None
        self._cancel_pending = False
        self._origin: Pose2D | None = None
        self._segment: Segment | None = None
        self._record: StepRecord | None = None
        self._published: GoalPose | None = None
        self._steps = 0
        self._stopped = False
        self._found = False
        self._stop_reason = ""
        self._paused: str | None = None
        self._new_search()

    @classmethod
    def for_agent(cls, name: str = "semnav", overrides: Mapping[str, Any] | None = None,
                  config: RobotConfig = RobotConfig()) -> RobotRunner:
        """A runner of the registered agent ``name`` (``--agent``'s names) with config ``overrides``."""
        from semnav.agents import make_agent

        return cls(lambda emb: make_agent(name, emb, overrides), config)

    # ------------------------------------------------------------------ inputs
    def set_cameras(self, depth: CameraSpec, rgb: CameraSpec | None = None) -> None:
        """The depth camera (the map's) and the RGB camera (None: aligned with the depth image); builds
        the agent, or rebuilds it (and restarts the search) when they change."""
        emb = self.config.embodiment(depth, rgb)
        if emb == self.embodiment:
            return
        if self.agent is not None:
            self.agent.close()
        self.embodiment = emb
        self.agent = self._factory(emb)
        if self._target is not None:
            self.set_target(self._target)

    def set_target(self, target: str | None) -> None:
        """Start a new search for ``target`` (a category name); None or "" cancels the search.

        Odometry and images received before are dropped (a simulator may have teleported the robot to
        the next episode's start); the search starts on the first frame after the next odometry.

        Raises:
            RobotInputError: the agent refuses the target (its message, one line).
        """
        target = (target or "").strip() or None
        self._new_search()
        self._odom.clear()
        self._target = target
        self._warning = None
        if target is None:
            self._cancel_pending = True
            self._stop_reason = "cancelled"
            return
        if self.agent is not None:
            try:
                self.agent.reset(target)
            except ValueError as e:
                self._target = None
                raise RobotInputError(f"target {target!r}: {e}") from None
            if self.agent.episode_facts().get("target_undetectable"):
                self._warning = (f"the detector has no class for {target!r}: the agent explores by its scores "
                                 "but cannot confirm and stop at one")

    def add_odometry(self, odom: Odometry) -> bool:
        """One odometry sample (odom frame); False when ignored (not finite, or older than the newest).

        A clock that jumps back (by more than a second: a simulator reset, a bag played again) drops
        the images kept and restarts a search under way.
        """
        if self._odom.jumped_back(odom.stamp):
            self._frames.clear()
            self._last_now = None
            if self._segment is not None:
                self._new_search_keep_target()
        return self._odom.add(odom)

    def add_rgb(self, stamp: float, rgb: NDArray[Any], labels: LabelFrames | None = None,
                encoding: str = "rgb8") -> None:
        """One RGB image (as received, in ``encoding``) and, for ground-truth perception, its label frames.

        Raises:
            RobotInputError: an unknown encoding, or an image of another size than the RGB camera's.
        """
        img = decode_rgb(rgb, encoding)
        cam = self._rgb_camera
        if cam is not None and img.shape[:2] != (cam.height, cam.width):
            raise RobotInputError(f"rgb image is {img.shape[1]}x{img.shape[0]}, its camera_info says {cam.width}x{cam.height}")
        self._frames.add_rgb(StampedImage(float(stamp), img, labels))

    def add_depth(self, stamp: float, depth: NDArray[Any], encoding: str = "32FC1") -> None:
        """One depth image as received (REP 118: ``32FC1`` metres or ``16UC1`` millimetres).

        Raises:
            RobotInputError: an encoding that is not REP 118 depth, or another size than the depth camera's.
        """
        m = decode_depth(depth, encoding)
        emb = self.embodiment
        if emb is not None and m.shape != (emb.camera.height, emb.camera.width):
            raise RobotInputError(f"depth image is {m.shape[1]}x{m.shape[0]}, its camera_info says "
                                  f"{emb.camera.width}x{emb.camera.height}")
        self._frames.add_depth(StampedImage(float(stamp), m))

    # ------------------------------------------------------------------ reads
    @property
    def needs_labels(self) -> bool:
        """Whether the agent reads simulator label frames (ground-truth perception)."""
        return self.agent is not None and "labels" in self.agent.privileged

    @property
    def status(self) -> RobotStatus:
        """The status now."""
        rec = self._record
        return RobotStatus(self.mode.value, self._target, self._steps, self._found, self._stopped, self._stop_reason,
                           rec.mode.value if rec is not None else "", rec.reason if rec is not None else "",
                           self._paused, self._warning)

    @property
    def episode_origin(self) -> Pose2D | None:
        """The odom pose of the episode frame's origin (None before the first decision)."""
        return self._origin

    @property
    def last_record(self) -> StepRecord | None:
        """The agent's last StepRecord (episode frame)."""
        return self._record

    def map_view(self) -> MapView | None:
        """The agent's map, frontiers, path and found object in the odom frame (None: nothing yet)."""
        if self._record is None or self._origin is None:
            return None
        return map_view(self._origin, self._record)

    def frame_wanted(self, now: float) -> bool:
        """Whether a decision is due and waits for a newer frame (a simulator renders only then)."""
        if self.agent is None or self._target is None or self._stopped:
            return False
        latest = self._odom.latest
        return latest is not None and self._due(latest.pose, now) is not None and self._pair(now) is None

    def close(self) -> None:
        """Stop the agent's background work."""
        if self.agent is not None:
            self.agent.close()

    # ------------------------------------------------------------------ the step
    def step(self, now: float) -> RobotStep:
        """What to do at time ``now`` (seconds, the sensors' clock): decide if a decision is due and a
        usable frame is there, and return the command to send now."""
        dt = self.config.control_dt_s if self._last_now is None else min(max(now - self._last_now, 1e-3), 0.5)
        self._last_now = now
        self._paused = None
        if self.agent is None:
            return self._idle("no camera_info yet (depth and rgb)")
        if self._target is None or self._stopped:
            return self._idle(None if self._target is not None else "no target")
        latest = self._odom.latest
        if latest is None or self._odom.gap(now) > self.config.odom_timeout_s:
            gap = self._odom.gap(now)
            self._paused = "no odometry yet" if latest is None else f"odometry gap: none for {gap:.2f} s"
            return self._idle(self._paused, cancel=False)
        pose = latest.pose
        acted: tuple[float, Action, StepRecord] | None = None
        waiting = None
        not_before = self._due(pose, now)
        if not_before is not None:
            out = self._act(now, not_before)
            if isinstance(out, str):
                waiting = out
            else:
                acted = out
        return self._result(self._command(pose, now, dt, acted is not None), acted, waiting)

    def _due(self, pose: Pose2D, now: float) -> float | None:
        """The earliest stamp of a frame the next decision may use, or None when no decision is due."""
        seg = self._segment
        if seg is None:
            return -math.inf
        if self.mode == CommandMode.DISCRETE and self.config.discrete_via == "action":
            return math.nextafter(seg.started_at, math.inf)  # the robot executed it: any later frame
        if not seg.progressed(pose, now, closed_loop=self.mode != CommandMode.GOAL_POSE):
            return None
        return seg.mark_due(now)

    def _pair(self, now: float) -> tuple[StampedImage, StampedImage] | None:
        seg = self._segment
        if self.mode == CommandMode.DISCRETE and self.config.discrete_via == "action" and seg is not None:
            return self._frames.newest_pair(math.nextafter(seg.started_at, math.inf))
        return self._frames.newest_pair(-math.inf if seg is None or seg.due_at is None else seg.due_at)

    def _act(self, now: float, not_before: float) -> tuple[float, Action, StepRecord] | str:
        """Decide on the newest usable frame: (stamp, action, record), or why not (a waiting reason)."""
        pair = self._frames.newest_pair(not_before)
        if pair is None:
            return "waiting for an rgb + depth pair" + ("" if not_before == -math.inf else f" after t={not_before:.3f}")
        rgb, depth = pair
        stamp = depth.stamp
        if now - stamp > self.config.max_frame_age_s:
            self._frames.drop_until(stamp)
            return f"dropped a stale frame (stamp {stamp:.3f}, now {now:.3f})"
        at = self._odom.pose_at(stamp)
        if at is None:
            latest = self._odom.latest
            if latest is not None and latest.stamp < stamp:
                return f"waiting for odometry past the image stamp {stamp:.3f}"
            self._frames.drop_until(stamp)
            return f"no odometry within {self.config.odom_tolerance_s:g} s of the image stamp {stamp:.3f}: frame dropped"
        self._frames.drop_until(stamp)
        if self._origin is None:
            self._origin = at
        action, record = self._decide(rgb, depth, at)
        self._steps += 1
        self._record = record
        self._segment = Segment(action, record, self._origin, at, now, self._rule, self._limits,
                                discrete=self.mode == CommandMode.DISCRETE, tolerance=self._tolerance,
                                follow_turns=self.mode == CommandMode.GOAL_POSE)
        if action == Action.STOP or self._steps >= self.config.max_steps:
            self._stopped = True
            self._found = action == Action.STOP and record.goal_confirmed
            self._stop_reason = record.reason if action == Action.STOP else f"max_steps ({self.config.max_steps}) reached"
            self._cancel_pending = True
        return stamp, action, record

    def _decide(self, rgb: StampedImage, depth: StampedImage, at: Pose2D) -> tuple[Action, StepRecord]:
        """The agent's action on one frame taken at odom pose ``at``."""
        assert self.agent is not None and self.embodiment is not None and self._origin is not None
        gps, compass = gps_compass(self._origin, at)
        goal = GOAL_ID.get(self._target or "", 0)
        obs = Observation(rgb.data, normalize_depth_m(depth.data, self.embodiment.camera), gps, compass,
                          np.array([goal], dtype=np.int64))
        priv = Privileged(labels=rgb.labels) if "labels" in self.agent.privileged else None
        action, record = self.agent.act(obs, priv)
        return Action(int(action)), record

    def _command(self, pose: Pose2D, now: float, dt: float, acted: bool) -> Command:
        seg, mode = self._segment, self.mode
        if seg is None:
            return Command(mode, twist=Twist() if mode != CommandMode.GOAL_POSE else None)
        if self._stopped:
            cancel, self._cancel_pending = self._cancel_pending, False
            return Command(mode, twist=Twist() if mode != CommandMode.GOAL_POSE else None, cancel=cancel,
                           action=seg.action if mode == CommandMode.DISCRETE and acted else None, new=acted)
        if mode == CommandMode.GOAL_POSE:
            new = acted and seg.goal_changed(self._published)
            if new:
                self._published = seg.goal
            return Command(mode, goal=self._published, new=new)
        if mode == CommandMode.DISCRETE and self.config.discrete_via == "action":
            return Command(mode, action=seg.action, new=acted)
        twist = seg.twist(pose, now, dt)
        return Command(mode, twist=twist, action=seg.action if mode == CommandMode.DISCRETE else None, new=acted)

    def _idle(self, waiting: str | None, cancel: bool | None = None) -> RobotStep:
        """Nothing to do: zero velocity (cmd_vel, discrete), the goal cancelled once after a stop."""
        c = self._cancel_pending if cancel is None else cancel
        if cancel is None:
            self._cancel_pending = False
        twist = None if self.mode == CommandMode.GOAL_POSE else Twist()
        return self._result(Command(self.mode, twist=twist, cancel=c), None, waiting)

    def _result(self, command: Command, acted: tuple[float, Action, StepRecord] | None, waiting: str | None) -> RobotStep:
        if acted is None:
            return RobotStep(command, False, None, None, None, waiting, self.status, self._origin)
        stamp, action, record = acted
        return RobotStep(command, True, stamp, action, record, None, self.status, self._origin)

    def _new_search_keep_target(self) -> None:
        """The clock jumped back during a search: start it again (the agent too)."""
        target = self._target
        self._new_search()
        if target is not None and self.agent is not None:
            self.agent.reset(target)

    def _new_search(self) -> None:
        """Forget the last search's progress (not the sensors)."""
        self._origin = None
        self._segment = None
        self._record = None
        self._published = None
        self._steps = 0
        self._stopped = False
        self._found = False
        self._stop_reason = ""
        self._paused = None
        self._frames.clear()

    @property
    def _rgb_camera(self) -> CameraSpec | None:
        emb = self.embodiment
        if emb is None:
            return None
        return emb.rgb_camera if emb.rgb_camera is not None else emb.camera


__all__ = ["DISCRETE_VIA", "MODES", "AgentFactory", "RobotConfig", "RobotRunner", "RobotStatus", "RobotStep"]
