"""NavGrid and distance fields: one grid, one field per goal, shared by planner and follower."""

from __future__ import annotations

import math

import numpy as np

from semnav.datatypes import Embodiment, Pose2D
from semnav.mapping.grid import GridFrame
from semnav.navigation.controller import NavStatus, PathFollower
from semnav.planning.fields import NavGrid, frontier_fields, goal_disk


def corridor() -> tuple[GridFrame, np.ndarray]:
    """A 6 m x 1 m free corridor along x at y in [0, 1] (5 cm cells), unknown elsewhere."""
    f = GridFrame(res=0.05, row0=-20, col0=-20, rows=60, cols=160)
    free = np.zeros(f.shape, dtype=bool)
    c = f.cell_centers()
    free[(c[..., 0] > 0) & (c[..., 0] < 6) & (c[..., 1] > 0) & (c[..., 1] < 1)] = True
    return f, free


def test_goal_regions_in_unknown_space_have_finite_distances_between_them() -> None:
    f, free = corridor()
    robot = np.array([0.5, 0.5])
    # two goals just beyond the corridor's walls of unknown: their disks lie mostly in unknown cells
    goals_xy = [(3.0, 1.45), (5.0, -0.45)]
    grid = NavGrid.build(f, free, 2, keep=f.disk_mask((3.0, 1.45), 0.4) | f.disk_mask((5.0, -0.45), 0.4), keep_xy=robot)
    goals = [goal_disk(grid, g, 0.4) for g in goals_xy]
    dm, fields = frontier_fields(grid, robot, goals)
    assert dm.kept.tolist() == [0, 1]
    assert np.all(np.isfinite(dm.frontier_to_frontier))
    assert 1.0 < dm.frontier_to_frontier[0, 1] < 3.0  # about 2 m along the corridor
    assert 2.0 < dm.robot_to_frontier[0] < dm.robot_to_frontier[1] < 5.0


def test_the_follower_reaches_what_the_planner_calls_reachable() -> None:
    f, free = corridor()
    emb = Embodiment()
    pose = Pose2D(0.5, 0.5, math.pi / 2)  # facing the wall
    goal_xy = (5.5, 0.5)
    grid = NavGrid.build(f, free, 2, keep=f.disk_mask(goal_xy, 0.4), keep_xy=pose.xy)
    dm, fields = frontier_fields(grid, pose.xy, [goal_disk(grid, goal_xy, 0.4)])
    assert dm.kept.tolist() == [0]
    follower = PathFollower(embodiment=emb)
    follower.set_field(fields[0], ("frontier", 0))
    status = NavStatus.MOVING
    for _ in range(80):  # simulate the actions on the free cells
        action, status = follower.step(f, free, pose)
        if action is None:
            break
        if action.name == "MOVE_FORWARD":
            pose = Pose2D(pose.x + emb.forward_step_m * math.cos(pose.yaw),
                          pose.y + emb.forward_step_m * math.sin(pose.yaw), pose.yaw)
        else:
            pose = Pose2D(pose.x, pose.y, pose.yaw + (emb.turn_rad if action.name == "TURN_LEFT" else -emb.turn_rad))
    assert status == NavStatus.REACHED
    assert math.hypot(pose.x - goal_xy[0], pose.y - goal_xy[1]) < 0.4 + 0.1 * math.sqrt(2)


def test_unreachable_goals_are_dropped_and_coarsening_is_any() -> None:
    f, free = corridor()
    grid = NavGrid.build(f, free, 2, keep=f.disk_mask((3.0, 5.0), 0.2), keep_xy=(0.5, 0.5))
    dm, fields = frontier_fields(grid, (0.5, 0.5), [goal_disk(grid, (3.0, 5.0), 0.2)])
    assert dm.kept.size == 0 and dm.dropped == (0,)
    one = np.zeros(f.shape, dtype=bool)
    one[30, 30] = True
    cf, c = f.coarsen(one, 4)
    assert int(c.sum()) == 1 and cf.res == 0.2
    assert c[tuple(cf.world_to_cell(f.cell_to_world(np.array([30, 30]))))]


def test_a_frontier_goal_region_does_not_reach_through_a_wall() -> None:
    """A waypoint 0.25 m below a wall (its inflation between): the plain 0.4 m disk holds cells on the wall's
    far side, the connected region does not; the robot on the far side is then as far as the way round."""
    from semnav.mapping.obstacle import ObstacleConfig, ObstacleMap
    from semnav.planning.fields import connected_goal

    frame = GridFrame.around((0.0, 0.0), 3.0, 0.05)
    om = ObstacleMap(frame, ObstacleConfig(), 0.18)
    xs = np.arange(-2.0, 1.0, 0.02)
    om.add_cells(frame.world_to_cell(np.stack([xs, np.full_like(xs, 0.5)], axis=1)))  # a wall y = 0.5, x < 1
    nav = om.navigable
    grid = NavGrid.build(frame, nav, 2)
    wp = (0.0, 0.25)
    disk = goal_disk(grid, wp, 0.4)
    conn = connected_goal(grid, wp, 0.4, nav)
    above = grid.frame.cell_to_world(np.argwhere(disk))[:, 1] > 0.5
    assert above.any(), "the set-up: the disk reaches past the wall"
    assert not (grid.frame.cell_to_world(np.argwhere(conn))[:, 1] > 0.55).any()
    assert (conn & disk).sum() == conn.sum() and conn.sum() < disk.sum()
    robot = (0.0, 0.9)  # above the wall: the way round its end at x = 1 is about 2.3 m
    assert grid.field(disk).value(robot) < 0.6
    assert grid.field(conn).value(robot) > 1.8
