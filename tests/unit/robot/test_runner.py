"""Time and commands of the robot interface, with a scripted agent (no simulator)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from semnav.camera import CameraSpec
from semnav.datatypes import Action, FrontierInfo, Mode, Observation, Pose2D, Privileged, StepRecord
from semnav.interfaces import AgentBase
from semnav.robot.commands import RelativeMotion, Twist, VelocityLimits
from semnav.robot.runner import RobotConfig, RobotRunner
from semnav.robot.segments import Segment, SegmentRule
from semnav.robot.sensors import RobotInputError
from semnav.robot.timing import Odometry, OdometryBuffer

CAM = CameraSpec(width=8, height=6)


class Scripted(AgentBase):
    """Returns the next (action, record) of a script and keeps the observations it was given."""

    def __init__(self, script: list[tuple[Action, StepRecord]]) -> None:
        self.script = script
        self.seen: list[Observation] = []

    def reset(self, target: str) -> None:
        if target == "unicorn":
            raise ValueError("no such category")
        self.seen = []

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        self.seen.append(observation)
        return self.script[min(len(self.seen) - 1, len(self.script) - 1)]


def frame(r: RobotRunner, stamp: float) -> None:
    r.add_rgb(stamp, np.zeros((6, 8, 3), np.uint8))
    r.add_depth(stamp, np.full((6, 8), 2.0, np.float32))


def runner(script: list[tuple[Action, StepRecord]], **cfg: Any) -> tuple[RobotRunner, Scripted]:
    agent = Scripted(script)
    r = RobotRunner(lambda emb: agent, RobotConfig(**cfg))
    r.set_cameras(CAM)
    r.set_target("chair")
    return r, agent


def test_odometry_is_interpolated_at_the_image_stamp() -> None:
    b = OdometryBuffer(tolerance_s=0.1)
    b.add(Odometry(1.0, 0.0, 0.0, math.pi - 0.1))
    b.add(Odometry(1.1, 1.0, 2.0, -math.pi + 0.1))  # across the wrap: the short way round
    p = b.pose_at(1.05)
    assert p is not None and math.isclose(p.x, 0.5) and math.isclose(p.y, 1.0)
    assert math.isclose(abs(p.yaw), math.pi, abs_tol=1e-9)
    assert b.pose_at(1.1) == Pose2D(1.0, 2.0, -math.pi + 0.1)  # a sample's own stamp: exact
    assert b.pose_at(1.2) is None  # past the newest: wait
    b.add(Odometry(1.5, 2.0, 2.0, 0.0))
    assert b.pose_at(1.3) is None  # a gap of 0.4 s > the tolerance: no pose
    assert not b.add(Odometry(1.4, 0.0, 0.0, 0.0))  # out of order


def test_the_agent_gets_the_pose_at_the_image_stamp_not_the_latest() -> None:
    r, agent = runner([(Action.TURN_LEFT, StepRecord(mode=Mode.SPIN))], mode="discrete", discrete_via="action")
    r.add_odometry(Odometry(0.0, 0.0, 0.0, 0.0))
    r.add_odometry(Odometry(0.1, 0.2, 0.0, 0.0))
    frame(r, 0.05)
    r.add_odometry(Odometry(0.2, 0.4, 0.0, 0.0))
    st = r.step(0.2)
    assert st.acted and st.image_stamp == 0.05
    assert np.allclose(agent.seen[0].gps, [0.0, 0.0])  # the episode origin is the pose at the first frame
    frame(r, 0.2)  # taken as the action was sent: not after it, not used
    assert not r.step(0.2).acted
    frame(r, 0.25)
    r.add_odometry(Odometry(0.3, 0.6, 0.0, 0.0))
    st = r.step(0.3)
    assert st.acted and np.allclose(agent.seen[1].gps, [0.4, 0.0])  # 0.5 - 0.1: told where it was at 0.25


def test_stale_frames_are_dropped_and_an_odometry_gap_pauses() -> None:
    r, agent = runner([(Action.MOVE_FORWARD, StepRecord(mode=Mode.SPIN))], mode="cmd_vel", max_frame_age_s=0.5)
    r.add_odometry(Odometry(0.0, 0.0, 0.0, 0.0))
    frame(r, 0.0)
    r.add_odometry(Odometry(1.0, 0.0, 0.0, 0.0))
    st = r.step(1.0)
    assert not st.acted and "stale" in (st.waiting or "") and agent.seen == []
    st = r.step(2.0)  # no odometry for a second
    assert st.status.paused is not None and "odometry gap" in st.status.paused
    assert st.command.twist == Twist() and st.command.goal is None and not st.acted


def test_no_camera_info_yet_and_bad_targets_are_one_line() -> None:
    r = RobotRunner(lambda emb: Scripted([]), RobotConfig())
    assert r.step(0.0).waiting == "no camera_info yet (depth and rgb)"
    r.set_cameras(CAM)
    with pytest.raises(RobotInputError, match="target 'unicorn': no such category"):
        r.set_target("unicorn")
    with pytest.raises(RobotInputError, match="is not REP 118 depth"):
        r.add_depth(0.0, np.zeros((6, 8, 3), np.uint8), "rgb8")
    with pytest.raises(RobotInputError, match="camera_info says 8x6"):
        r.add_rgb(0.0, np.zeros((4, 4, 3), np.uint8))


def test_discrete_actions_are_relative_motions_closed_on_odometry() -> None:
    """A robot that turns 20% slower than commanded still ends each action on its target."""
    motion = RelativeMotion(Action.TURN_LEFT, Pose2D(1.0, 1.0, 3.0), 0.0, 0.25, math.radians(30.0))
    pose, t, dt = Pose2D(1.0, 1.0, 3.0), 0.0, 0.05
    while not motion.done and t < 5.0:
        tw = motion.twist(pose, t, dt)
        pose = Pose2D(pose.x, pose.y, pose.yaw + 0.8 * tw.angular_z * dt)
        t += dt
    assert motion.done and not motion.timed_out
    assert abs(math.remainder(pose.yaw - (3.0 + math.radians(30.0)), 2 * math.pi)) <= math.radians(0.5)
    fwd = RelativeMotion(Action.MOVE_FORWARD, Pose2D(0.0, 0.0, 0.5), 0.0, 0.25, math.radians(30.0))
    pose, t = Pose2D(0.0, 0.0, 0.5), 0.0
    while not fwd.done and t < 5.0:
        tw = fwd.twist(pose, t, dt)
        assert tw.linear_x <= 0.5 and abs(tw.angular_z) <= 1.0  # within the speed limits
        d = 1.1 * tw.linear_x * dt
        pose = Pose2D(pose.x + d * math.cos(pose.yaw), pose.y + d * math.sin(pose.yaw), pose.yaw)
        t += dt
    assert fwd.done and abs(pose.distance_to(Pose2D(0.0, 0.0, 0.5)) - 0.25) <= 0.005


def _explore(frontier: int, waypoint: tuple[float, float]) -> StepRecord:
    return StepRecord(mode=Mode.EXPLORE, chosen_frontier=frontier, frontiers=(FrontierInfo(frontier, waypoint, 0.5),),
                      path=((0.0, 0.0), (0.3, 0.0), (0.6, 0.0)))


def test_goal_pose_is_reissued_only_when_the_plan_changes() -> None:
    script = [(Action.MOVE_FORWARD, _explore(3, (4.0, 0.0)))] * 3 + [(Action.MOVE_FORWARD, _explore(7, (0.0, 5.0)))]
    r, _ = runner(script, mode="goal_pose")
    new_goals, x, t = [], 0.0, 0.0
    while len(new_goals) < 2 and t < 20.0:
        r.add_odometry(Odometry(t, x, 0.0, 0.0))
        frame(r, t)
        st = r.step(t)
        if st.command.new:
            assert st.command.goal is not None
            new_goals.append((st.status.step, st.command.goal))
        x += 0.025  # the navigation stack drives ahead at 0.5 m/s
        t = round(t + 0.05, 6)
    assert [s for s, _ in new_goals] == [1, 4]  # decisions 2 and 3 kept frontier 3's goal: not re-published
    assert (new_goals[0][1].x, new_goals[0][1].y) == (4.0, 0.0) and (new_goals[1][1].x, new_goals[1][1].y) == (0.0, 5.0)


def test_cmd_vel_follows_the_path_within_the_speed_limits_and_stop_zeroes_it() -> None:
    script = [(Action.MOVE_FORWARD, _explore(3, (4.0, 0.0)))] * 2 + [(Action.STOP, StepRecord(mode=Mode.STOP, reason="goal"))]
    r, _ = runner(script, mode="cmd_vel", max_linear_mps=0.3)
    x, t, twists, cancelled = 0.0, 0.0, [], False
    while t < 10.0 and not r.status.stopped:
        r.add_odometry(Odometry(t, x, 0.0, 0.0))
        frame(r, t)
        st = r.step(t)
        if st.command.twist is not None:
            twists.append(st.command.twist)
            x += st.command.twist.linear_x * 0.05
        cancelled |= st.command.cancel
        t = round(t + 0.05, 6)
    assert r.status.stopped and r.status.stop_reason == "goal" and cancelled
    assert max(tw.linear_x for tw in twists) == pytest.approx(0.3) and all(tw.linear_x <= 0.3 for tw in twists)
    assert twists[-1] == Twist() and r.status.step == 3


def test_goal_pose_near_a_found_object_follows_the_agents_path_around_it() -> None:
    """Far from the goal point the goal pose lies on the straight line, ``approach_offset_m`` before it;
    once the agent's path reaches that far, it is the path's end facing the goal point (the straight
    line's point, here inside the object, was snapped back to the robot's cell and the robot stood)."""
    rule = SegmentRule(forward_step_m=0.25, turn_rad=math.radians(30.0))
    start, origin = Pose2D(0.0, 0.0, 0.0), Pose2D(0.0, 0.0, 0.0)
    around = ((0.0, 0.0), (0.2, 0.3), (0.5, 0.5), (0.9, 0.5))  # around an object between robot and goal
    near = StepRecord(mode=Mode.APPROACH, goal_point=(1.1, 0.0), path=around)
    g = Segment(Action.TURN_LEFT, near, origin, start, 0.0, rule, VelocityLimits(), follow_turns=True).goal
    assert (g.x, g.y) == (0.9, 0.5) and math.isclose(g.yaw, math.atan2(-0.5, 0.2))
    far = StepRecord(mode=Mode.APPROACH, goal_point=(4.0, 0.0), path=around)
    g = Segment(Action.MOVE_FORWARD, far, origin, start, 0.0, rule, VelocityLimits(), follow_turns=True).goal
    assert math.isclose(g.x, 4.0 - rule.approach_offset_m) and g.y == 0.0 and g.yaw == 0.0
