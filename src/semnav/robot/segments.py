"""What the robot does between two decisions of the agent: one *segment* per decision, per mode.

The agent decides in steps (Habitat's actions); the robot moves continuously. After each decision the
runner executes it as a segment until the next decision is due:

* ``discrete``: the action as a :class:`~semnav.robot.commands.RelativeMotion` closed on odometry (or
  sent to the robot as the action); the next decision is due when the motion is done.
* ``cmd_vel``: while the agent follows a path (explore, approach) and steps forward, our
  :class:`~semnav.robot.commands.PathTracker` drives toward the path's next point without stopping
  (an arc, not the step's straight line; steering as if the point were at most half a turn off the
  heading, since the agent checked the step along its heading), never faster than it can brake to a stop by the step's end
  (the agent checked one step ahead on its map, and its next decision may be a turn); its turns (the agent turns where its map says the way ahead
  is not free) and the steps and turns of its other behaviours (spin, escape) are relative motions.
  The next decision is due once the robot has moved a step (``forward_step_m``), turned a turn
  (``turn_rad``, when the action was a turn), stalled (no motion for ``stall_s``: blocked), or after
  ``decision_timeout_s``.
* ``goal_pose``: the goal of the plan (the chosen frontier's waypoint, a point before the goal object
  facing it, or near it the end of the agent's path around it) for a navigation stack, whatever the agent's step on its way there (the stack plans its
  own path); the steps and turns of its other behaviours are the relative motion's end pose. A goal is
  published only when it moves by more than ``goal_change_m`` / ``goal_change_rad``. Decisions are due
  as in ``cmd_vel``.

All poses here are in the odom frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from semnav.datatypes import Action, Mode, Pose2D, StepRecord, wrap_angle
from semnav.robot.commands import (
    GoalPose,
    MotionTolerance,
    PathTracker,
    RelativeMotion,
    Twist,
    VelocityLimits,
)
from semnav.robot.frames import to_odom

FOLLOWING = (Mode.EXPLORE, Mode.APPROACH)
"""Agent modes in which its path is followed (its other behaviours turn and step in place)."""


@dataclass(frozen=True)
class SegmentRule:
    """When the next decision is due and how goals are placed (from :class:`~semnav.robot.runner.RobotConfig`).

    Attributes:
        forward_step_m: a step, metres.
        turn_rad: a turn, radians.
        decision_timeout_s: the longest segment, seconds.
        stall_s: a segment whose robot has not moved (1 cm, 1 degree) for this long is over (blocked).
        goal_change_m, goal_change_rad: a goal pose is re-issued when it moves more than this.
        approach_offset_m: a goal pose toward a found object stops this far before it, facing it (while the
            agent's path does not reach that far; then it is the path's end).
        max_steer_rad: a step forward steers as if the path's next point were at most this off the heading.
    """

    forward_step_m: float
    turn_rad: float
    decision_timeout_s: float = 4.0
    stall_s: float = 1.0
    goal_change_m: float = 0.3
    goal_change_rad: float = math.radians(20.0)
    approach_offset_m: float = 0.6
    max_steer_rad: float = 0.0


class Segment:
    """The execution of one decision.

    Args:
        action: the agent's action.
        record: its step record (mode, path, frontiers, goal point; episode frame).
        origin: the odom pose of the episode frame's origin.
        start: the odom pose at the decision's image stamp (the pose the agent was told).
        now: the time the segment starts, seconds.
        rule: the decision rule.
        limits: speed limits.
        discrete: the action is executed as its relative motion whatever the agent's mode (discrete mode).
        follow_turns: the path is followed whatever the action (goal_pose mode), not only on steps forward.
        tolerance: when a relative motion is done.
    """

    def __init__(self, action: Action, record: StepRecord, origin: Pose2D, start: Pose2D, now: float,
                 rule: SegmentRule, limits: VelocityLimits, discrete: bool = False,
                 tolerance: MotionTolerance = MotionTolerance(), follow_turns: bool = False) -> None:
        self.action = action
        self.start = start
        self.started_at = now
        self.rule = rule
        stepping = action == Action.MOVE_FORWARD or (follow_turns and action != Action.STOP)
        follow = not discrete and record.mode in FOLLOWING and len(record.path) >= 2 and stepping
        self.path: tuple[tuple[float, float], ...] = ()
        if follow:
            self.path = tuple((q.x, q.y) for q in (to_odom(origin, p[0], p[1]) for p in record.path))
        self.motion = RelativeMotion(action, start, now, rule.forward_step_m, rule.turn_rad, limits, tolerance)
        self.tracker = PathTracker(limits)
        self.goal = self._goal(record, origin)
        self.due_at: float | None = None
        self._still: tuple[Pose2D, float] = (start, now)  # the pose it last moved from, and when

    @property
    def follows_path(self) -> bool:
        """The segment drives along the agent's path (else it is the action's relative motion)."""
        return bool(self.path)

    def _goal(self, record: StepRecord, origin: Pose2D) -> GoalPose:
        """The goal pose of this decision for a navigation stack (odom frame)."""
        s = self.start
        if self.follows_path:
            if record.mode == Mode.APPROACH and record.goal_point is not None:
                return self._approach_goal(to_odom(origin, *record.goal_point))
            chosen = [f for f in record.frontiers if f.id == record.chosen_frontier]
            end = to_odom(origin, *chosen[0].waypoint) if chosen else to_odom(origin, *record.path[-1])
            return GoalPose(end.x, end.y, math.atan2(end.y - s.y, end.x - s.x))
        t = self.motion.target
        return GoalPose(t.x, t.y, t.yaw)

    def _approach_goal(self, g: Pose2D) -> GoalPose:
        """The goal pose toward a found object at ``g`` (odom frame), facing it: ``approach_offset_m``
        before it on the straight line while that point lies beyond the agent's path; once the path
        reaches that far, the path's end (the agent's way around the object on its map: a point on the
        straight line near the object can be inside it or behind it, and a stack snapping it to a free
        cell may leave the robot where it is)."""
        s = self.start
        d = math.hypot(g.x - s.x, g.y - s.y)
        k = max(d - self.rule.approach_offset_m, 0.0)
        reach = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(self.path, self.path[1:]))
        if k > reach:
            yaw = math.atan2(g.y - s.y, g.x - s.x)
            return GoalPose(s.x + k * math.cos(yaw), s.y + k * math.sin(yaw), yaw)
        ex, ey = self.path[-1]
        return GoalPose(ex, ey, math.atan2(g.y - ey, g.x - ex))

    def goal_changed(self, previous: GoalPose | None) -> bool:
        """Whether this segment's goal differs enough from ``previous`` to be published."""
        if previous is None:
            return True
        g, r = self.goal, self.rule
        return (math.hypot(g.x - previous.x, g.y - previous.y) > r.goal_change_m
                or abs(wrap_angle(g.yaw - previous.yaw)) > r.goal_change_rad)

    def twist(self, pose: Pose2D, now: float, dt: float) -> Twist:
        """The velocity to hold now (cmd_vel and discrete via cmd_vel)."""
        if self.follows_path:
            steer = None if self.action != Action.MOVE_FORWARD else self.rule.max_steer_rad
            tw = self.tracker.twist(pose, self.path, dt, steer)
            # able to stop by the step's end: the agent checked one step ahead, and may turn next
            left = self.rule.forward_step_m - self.start.distance_to(pose)
            cap = math.sqrt(2.0 * self.tracker.limits.decel_mps2 * max(left, 0.0))
            if tw.linear_x > cap:
                k = cap / tw.linear_x
                return Twist(cap, tw.angular_z * k)
            return tw
        return self.motion.twist(pose, now, dt)

    def progressed(self, pose: Pose2D, now: float, closed_loop: bool = True) -> bool:
        """Whether the robot has done this decision's step by odom ``pose`` at ``now``: the relative
        motion is done (``closed_loop``: we execute it), or it moved a step or turned a turn (a turn
        only counts after a turn action), or the segment timed out."""
        r = self.rule
        if now - self.started_at >= r.decision_timeout_s:
            return True
        still, since = self._still
        if still.distance_to(pose) > 0.01 or abs(wrap_angle(pose.yaw - still.yaw)) > math.radians(1.0):
            self._still = (pose, now)
        elif now - since >= r.stall_s:
            return True
        if not self.follows_path and closed_loop:
            return self.motion.done
        moved = math.hypot(pose.x - self.start.x, pose.y - self.start.y)
        turned = abs(wrap_angle(pose.yaw - self.start.yaw))
        if moved >= 0.95 * r.forward_step_m:
            return True
        return self.action in (Action.TURN_LEFT, Action.TURN_RIGHT) and turned >= 0.95 * r.turn_rad

    def mark_due(self, now: float) -> float:
        """Remember when the next decision became due (the first call wins); return that time."""
        if self.due_at is None:
            self.due_at = now
        return self.due_at


__all__ = ["FOLLOWING", "Segment", "SegmentRule"]
