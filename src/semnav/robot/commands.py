"""Commands for a robot in three modes, and the two controllers that make velocities.

* ``goal_pose``: a waypoint as a pose for a navigation stack (Nav2's ``/goal_pose``), re-issued only
  when the plan changes;
* ``cmd_vel``: velocities (``geometry_msgs/Twist``: forward m/s, yaw rate rad/s, base frame) from our
  own :class:`PathTracker` toward the next point of the agent's path, within speed limits;
* ``discrete``: Habitat's actions as relative motions (0.25 m ahead, 30 degrees), executed by
  :class:`RelativeMotion` as velocities closed on odometry (as VLFM does on Spot), or by the robot.

Poses are in the odometry frame (metres, radians; REP 103/105).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

from semnav.datatypes import Action, Pose2D, wrap_angle
from semnav.geometry.pursuit import approach_speed, pursuit_twist


class CommandMode(str, enum.Enum):
    """How the agent's decisions reach the robot."""

    GOAL_POSE = "goal_pose"
    CMD_VEL = "cmd_vel"
    DISCRETE = "discrete"


@dataclass(frozen=True)
class Twist:
    """A velocity command in the base frame: ``linear_x`` m/s forward, ``angular_z`` rad/s CCW."""

    linear_x: float = 0.0
    angular_z: float = 0.0

    @property
    def is_zero(self) -> bool:
        """Whether it commands no motion."""
        return self.linear_x == 0.0 and self.angular_z == 0.0


@dataclass(frozen=True)
class GoalPose:
    """A goal for a navigation stack: position (metres) and heading (radians) in the odom frame."""

    x: float
    y: float
    yaw: float

    @property
    def pose(self) -> Pose2D:
        """As a :class:`Pose2D`."""
        return Pose2D(self.x, self.y, self.yaw)


@dataclass(frozen=True)
class Command:
    """What to send the robot now (one per :meth:`~semnav.robot.runner.RobotRunner.step`).

    Attributes:
        mode: the command mode.
        twist: the velocity to publish now (``cmd_vel``; ``discrete`` executed via cmd_vel; a zero
            twist while paused), or None (nothing to publish on cmd_vel).
        goal: the goal in force (``goal_pose``), or None.
        action: the action decided at this step (``discrete``), or None.
        new: ``goal`` is a new goal to publish (the plan changed), or ``action`` a new action.
        cancel: stop: zero velocity and cancel the goal (STOP, a cancelled search, a pause in goal_pose mode).
    """

    mode: CommandMode
    twist: Twist | None = None
    goal: GoalPose | None = None
    action: Action | None = None
    new: bool = False
    cancel: bool = False


@dataclass(frozen=True)
class VelocityLimits:
    """Speed limits and gains of our velocity controllers.

    Attributes:
        max_linear_mps: forward speed limit, m/s (never backwards).
        max_angular_rps: yaw rate limit, rad/s.
        decel_mps2: the deceleration the robot can brake at, m/s^2 (speed is planned to stop on target).
        angular_decel_rps2: the yaw deceleration, rad/s^2.
        lookahead_m: the path tracker's lookahead distance, metres.
        rotate_in_place_rad: heading errors above this turn in place before driving.
    """

    max_linear_mps: float = 0.5
    max_angular_rps: float = 1.0
    decel_mps2: float = 0.8
    angular_decel_rps2: float = 2.5
    lookahead_m: float = 0.3
    rotate_in_place_rad: float = math.radians(25.0)

    def __post_init__(self) -> None:
        for name in ("max_linear_mps", "max_angular_rps", "decel_mps2", "angular_decel_rps2", "lookahead_m",
                     "rotate_in_place_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")


class PathTracker:
    """Pure pursuit toward a lookahead point of a path (``cmd_vel`` mode).

    Args:
        limits: speed limits and gains.
    """

    def __init__(self, limits: VelocityLimits = VelocityLimits()) -> None:
        self.limits = limits

    def twist(self, pose: Pose2D, path: Sequence[tuple[float, float]], dt: float,
              max_steer_rad: float | None = None) -> Twist:
        """The velocity toward ``path`` (odom (x, y) metres, from near the robot to its end) from ``pose``.

        Without ``max_steer_rad``: turns in place while the lookahead point is more than
        ``rotate_in_place_rad`` off the heading, else drives with pure pursuit's curvature, slowing to
        stop at the path's end. With it: never turns in place, and steers toward the lookahead point as
        if it were at most ``max_steer_rad`` off the heading (a step forward the agent checked along its
        heading stays near that heading). An empty path: zero.
        """
        if not path:
            return Twist()
        lim = self.limits
        end = path[-1]
        target = end
        for p in path:
            if math.hypot(p[0] - pose.x, p[1] - pose.y) >= lim.lookahead_m:
                target = p
                break
        to_end = math.hypot(end[0] - pose.x, end[1] - pose.y)
        if max_steer_rad is not None:
            alpha = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.yaw)
            alpha = max(-max_steer_rad, min(max_steer_rad, alpha))
            dist = max(math.hypot(target[0] - pose.x, target[1] - pose.y), 4.0 * lim.lookahead_m)  # gentle arcs
            target = (pose.x + dist * math.cos(pose.yaw + alpha), pose.y + dist * math.sin(pose.yaw + alpha))
            to_end = max(to_end, dist)
        v, w = pursuit_twist(pose.x, pose.y, pose.yaw, target, to_end, lim.max_linear_mps, lim.max_angular_rps,
                             lim.decel_mps2, lim.angular_decel_rps2,
                             lim.rotate_in_place_rad if max_steer_rad is None else math.pi, dt)
        return Twist(v, w)


@dataclass(frozen=True)
class MotionTolerance:
    """When a relative motion is done: within ``distance_m`` metres and ``angle_rad`` radians of its target,
    or after ``timeout_s`` seconds (blocked: the agent then sees it did not move)."""

    distance_m: float = 0.005
    angle_rad: float = math.radians(0.5)
    timeout_s: float = 4.0


class RelativeMotion:
    """One discrete action as a relative motion from the odometry pose it starts at, closed on odometry.

    MOVE_FORWARD: ``forward_step_m`` along the start heading (the heading held); TURN_LEFT / TURN_RIGHT:
    ``turn_rad`` about the start position; STOP: nothing (done at once).

    Args:
        action: the action.
        start: the odom pose the motion starts from.
        started_at: its start time, seconds.
        forward_step_m, turn_rad: the step and turn sizes (the agent's embodiment's).
        limits: speed limits.
        tolerance: when it is done.
    """

    def __init__(self, action: Action, start: Pose2D, started_at: float, forward_step_m: float, turn_rad: float,
                 limits: VelocityLimits = VelocityLimits(), tolerance: MotionTolerance = MotionTolerance()) -> None:
        self.action = action
        self.start = start
        self.started_at = started_at
        self.limits = limits
        self.tolerance = tolerance
        self._forward = forward_step_m if action == Action.MOVE_FORWARD else 0.0
        sign = {Action.TURN_LEFT: 1.0, Action.TURN_RIGHT: -1.0}.get(action, 0.0)
        self._turn = sign * turn_rad
        self.done = action not in (Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)
        self.timed_out = False

    @property
    def target(self) -> Pose2D:
        """The odom pose the motion ends at."""
        s = self.start
        return Pose2D(s.x + self._forward * math.cos(s.yaw), s.y + self._forward * math.sin(s.yaw),
                      wrap_angle(s.yaw + self._turn))

    def twist(self, pose: Pose2D, now: float, dt: float) -> Twist:
        """The velocity to hold for the next ``dt`` seconds from odom ``pose`` (zero once done)."""
        if self.done:
            return Twist()
        tol, lim, s, t = self.tolerance, self.limits, self.start, self.target
        c, sn = math.cos(s.yaw), math.sin(s.yaw)
        along = (t.x - pose.x) * c + (t.y - pose.y) * sn
        yaw_err = wrap_angle(t.yaw - pose.yaw)
        if (abs(along) <= tol.distance_m and abs(yaw_err) <= tol.angle_rad) or now - self.started_at > tol.timeout_s:
            self.timed_out = now - self.started_at > tol.timeout_s
            self.done = True
            return Twist()
        v = approach_speed(along, lim.max_linear_mps, lim.decel_mps2, dt) if self._forward else 0.0
        w = approach_speed(yaw_err, lim.max_angular_rps, lim.angular_decel_rps2, dt)
        return Twist(v, w)


__all__ = ["Command", "CommandMode", "GoalPose", "MotionTolerance", "PathTracker", "RelativeMotion", "Twist",
           "VelocityLimits"]
