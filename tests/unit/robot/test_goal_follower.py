"""The navigation stack stand-in (semnav.sim.goal_follower): a robot blocked for stuck_s backs up (Nav2's BackUp
recovery) and then follows the path again; recoveries without progress are limited, then the goal fails."""

from __future__ import annotations

import numpy as np

from semnav.datatypes import Pose2D
from semnav.sim.goal_follower import GoalFollower, GoalFollowerConfig
from semnav.sim.occupancy import OccupancyGrid

DT = 0.05


def open_grid(n: int = 80, res: float = 0.05) -> OccupancyGrid:
    nav = np.ones((n, n), dtype=bool)
    nav[0, :] = nav[-1, :] = nav[:, 0] = nav[:, -1] = False
    z = np.zeros((n, n), dtype=bool)
    return OccupancyGrid((0.0, 0.0), res, ~z, ~nav, nav, z, np.ones((n, n), dtype=np.float32))


def speed(f: GoalFollower, pose: Pose2D) -> float:
    return f.twist(pose, 0.5, 1.0, 1.0, 3.0, DT)[0]


def blocked_for(f: GoalFollower, pose: Pose2D, seconds: float) -> None:
    for _ in range(int(round(seconds / DT))):
        f.moved(pose, 0.0, True, DT)


def until_recovery(f: GoalFollower, pose: Pose2D) -> float:
    """Blocked sub-steps until the follower backs up (or fails); the seconds it took."""
    t = 0.0
    while speed(f, pose) >= 0.0 and f.state == "active" and t < 10.0:
        f.moved(pose, 0.0, True, DT)
        t += DT
    return t


def test_a_blocked_robot_backs_up_then_follows_again() -> None:
    cfg = GoalFollowerConfig()
    f = GoalFollower(cfg)
    pose = Pose2D(1.0, 2.0, 0.0)
    f.set_goal(open_grid(), Pose2D(3.0, 2.0, 0.0))
    assert speed(f, pose) > 0.0
    blocked_for(f, pose, 0.5 * cfg.stuck_s)
    assert speed(f, pose) > 0.0  # not yet
    f.moved(pose, 0.01, False, DT)  # it moved: the blocked time starts again
    assert abs(until_recovery(f, pose) - cfg.stuck_s) <= 1.01 * DT
    assert speed(f, pose) == -cfg.backup_mps  # the recovery
    for _ in range(int(cfg.backup_m / 0.01) - 1):
        f.moved(pose, 0.01, False, DT)
        assert speed(f, pose) < 0.0
    f.moved(pose, 0.02, False, DT)
    assert speed(f, pose) > 0.0 and f.state == "active"


def test_a_blocked_backup_ends_the_recovery() -> None:
    f = GoalFollower()
    pose = Pose2D(1.0, 2.0, 0.0)
    f.set_goal(open_grid(), Pose2D(3.0, 2.0, 0.0))
    until_recovery(f, pose)
    assert speed(f, pose) < 0.0
    f.moved(pose, 0.0, True, DT)  # the way back is blocked too
    assert speed(f, pose) > 0.0


def test_recoveries_without_progress_fail_the_goal_and_progress_resets_them() -> None:
    cfg = GoalFollowerConfig(max_recoveries=2)
    f = GoalFollower(cfg)
    grid = open_grid()
    pose = Pose2D(1.0, 2.0, 0.0)
    f.set_goal(grid, Pose2D(3.5, 2.0, 0.0))
    for _ in range(cfg.max_recoveries):
        until_recovery(f, pose)
        assert f.state == "active" and speed(f, pose) < 0.0
        f.moved(pose, cfg.backup_m, False, DT)
    nearer = Pose2D(2.2, 2.0, 0.0)  # 1.2 m nearer the goal: progress
    f.moved(nearer, 0.05, False, DT)
    until_recovery(f, nearer)
    assert f.state == "active" and speed(f, nearer) < 0.0
    f.moved(nearer, cfg.backup_m, False, DT)
    until_recovery(f, nearer)
    f.moved(nearer, cfg.backup_m, False, DT)
    until_recovery(f, nearer)
    assert f.state == "failed" and speed(f, nearer) == 0.0
    f.set_goal(grid, Pose2D(3.5, 2.0, 0.0))  # a new goal starts afresh
    assert f.state == "active" and speed(f, nearer) > 0.0
