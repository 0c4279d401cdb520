"""Threading clutter (issue 27): a gap 0.1 m wider than the robot is passed, a robot inside the
inflation gets out, and the lattice search finds its moves on the robot's own action lattice.

The world here is exact geometry (boxes, a disk robot of the embodiment's radius); the agent's map is
built the way depth builds it (the cells that hold points of the boxes' surfaces, inflated by the
map's rule), and the follower plans on it with the same grid and fields as the agent.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.datatypes import Action, Embodiment, Pose2D
from semnav.mapping.grid import GridFrame
from semnav.mapping.obstacle import ObstacleConfig, ObstacleMap
from semnav.navigation.controller import ControllerConfig, NavStatus, PathFollower
from semnav.navigation.lattice import MoveCheck, clearance_mask, thread
from semnav.planning.fields import NavGrid, goal_disk

EMB = Embodiment()
R = EMB.agent_radius_m
Box = tuple  # (x0, y0, x1, y1) metres


def wall_with_gap(y_lo: float, gap: float, x0: float = 1.0, thick: float = 0.1) -> list[Box]:
    """A wall x in [x0, x0 + thick] from y = -2 to 2 with a gap [y_lo, y_lo + gap], plus a closed box around."""
    return [(x0, -2.0, x0 + thick, y_lo), (x0, y_lo + gap, x0 + thick, 2.0),
            (-1.5, -2.1, 3.5, -2.0), (-1.5, 2.0, 3.5, 2.1), (-1.6, -2.1, -1.5, 2.1), (3.5, -2.1, 3.6, 2.1)]


def box_distance(x: float, y: float, b: Box) -> float:
    dx = max(b[0] - x, 0.0, x - b[2])
    dy = max(b[1] - y, 0.0, y - b[3])
    return math.hypot(dx, dy)


def moves_in_world(boxes: list[Box], pose: Pose2D) -> Pose2D:
    """The forward step in the exact world: blocked (the robot stays) if the disk touches a box on the way."""
    for t in np.linspace(0.0, 1.0, 11)[1:]:
        x = pose.x + t * EMB.forward_step_m * math.cos(pose.yaw)
        y = pose.y + t * EMB.forward_step_m * math.sin(pose.yaw)
        if min(box_distance(x, y, b) for b in boxes) <= R:
            return pose
    return Pose2D(pose.x + EMB.forward_step_m * math.cos(pose.yaw), pose.y + EMB.forward_step_m * math.sin(pose.yaw),
                  pose.yaw)


def map_of(boxes: list[Box], frame: GridFrame) -> ObstacleMap:
    """Obstacle cells where depth would put points: on the boxes' surfaces (sampled every 5 mm)."""
    om = ObstacleMap(frame, ObstacleConfig(), R)
    pts = []
    for x0, y0, x1, y1 in boxes:
        e = 1e-6
        xs = np.arange(x0 + e, x1, 0.005)
        ys = np.arange(y0 + e, y1, 0.005)
        for x in (x0 + e, x1 - e):
            pts += [(x, y) for y in ys]
        for y in (y0 + e, y1 - e):
            pts += [(x, y) for x in xs]
    om.add_cells(frame.world_to_cell(np.array(pts)))
    return om


def drive(boxes: list[Box], start: Pose2D, goal: tuple[float, float], max_steps: int = 150,
          config: ControllerConfig = ControllerConfig()) -> tuple[Pose2D, NavStatus, int]:
    """Follow fields to ``goal`` on the map of ``boxes`` (rebuilt as the agent does), moving in the exact world."""
    frame = GridFrame.around((1.0, 0.0), 3.0, 0.05)
    nav = map_of(boxes, frame).navigable
    follower = PathFollower(config, EMB)
    pose, status, collisions = start, NavStatus.MOVING, 0
    for _ in range(max_steps):
        if follower.wants_field("g"):
            grid = NavGrid.build(frame, nav, 2, keep_xy=pose.xy, keep_radius_m=R)
            follower.set_field(grid.field(goal_disk(grid, goal, 0.3)), "g")
        action, status = follower.step(frame, nav, pose)
        if action is None:
            break
        if action == Action.MOVE_FORWARD:
            moved = moves_in_world(boxes, pose)
            if moved is pose:
                collisions += 1
                follower.note_collision(pose)
            pose = moved
        else:
            sign = 1.0 if action == Action.TURN_LEFT else -1.0
            pose = Pose2D(pose.x, pose.y, pose.yaw + sign * EMB.turn_rad)
    return pose, status, collisions


@pytest.mark.parametrize("offset", [0.0, 0.013, 0.027, 0.04])
def test_a_gap_0_1_m_wider_than_the_robot_is_passed(offset: float) -> None:
    """A 0.46 m gap (a 0.36 m robot): the robot's headings are 15 degrees off the gap's axis, in four
    alignments of the gap with the map's cells; it gets through to the goal behind the wall."""
    gap = 2 * R + 0.1
    boxes = wall_with_gap(-0.23 + offset, gap)
    pose, status, _ = drive(boxes, Pose2D(0.0, 0.4, math.radians(15.0)), (2.5, 0.0))
    assert pose.x > 1.4, f"stopped at {pose} ({status.value}) before the gap"
    assert status == NavStatus.REACHED


def test_the_greedy_follower_alone_does_not_pass_every_such_gap() -> None:
    """Without the lattice search (``thread_budget=0``) some alignment of the same gap is not passed:
    the search is what passes them (the test above would not fail for want of it otherwise)."""
    gap = 2 * R + 0.1
    passed = []
    for offset in (0.0, 0.013, 0.027, 0.04):
        pose, _, _ = drive(wall_with_gap(-0.23 + offset, gap), Pose2D(0.0, 0.4, math.radians(15.0)), (2.5, 0.0),
                           config=ControllerConfig(thread_budget=0))
        passed.append(pose.x > 1.4)
    assert not all(passed)


def test_a_gap_narrower_than_the_robot_is_not_passed() -> None:
    boxes = wall_with_gap(-0.17, 2 * R - 0.02)
    pose, status, _ = drive(boxes, Pose2D(0.0, 0.4, math.radians(15.0)), (2.5, 0.0), max_steps=120)
    assert pose.x < 1.0
    assert status != NavStatus.REACHED


def test_a_robot_whose_cell_is_inside_the_inflation_gets_out() -> None:
    """A chair leg 0.19 m beside the robot (the robot clears it by 1 cm) lies in a map cell whose centre is
    0.15 m from the robot's: the robot's cell is inside the inflation. The planning grid keeps the robot's
    footprint open, the goal stays reachable and the robot leaves."""
    boxes = [(-0.02, 0.19, 0.02, 0.23), (-1.6, -2.1, 3.6, -2.0), (-1.6, 2.0, 3.6, 2.1)]  # a 4 cm leg
    frame = GridFrame.around((1.0, 0.0), 3.0, 0.05)
    nav = map_of(boxes, frame).navigable
    here = frame.world_to_cell(np.array([0.0, 0.0]))
    assert not nav[here[0], here[1]], "the set-up must put the robot's cell inside the inflation"
    grid = NavGrid.build(frame, nav, 2, keep_xy=(0.0, 0.0), keep_radius_m=R)
    assert math.isfinite(grid.field(goal_disk(grid, (2.0, -1.0), 0.3)).value((0.0, 0.0)))
    pose, status, _ = drive(boxes, Pose2D(0.0, 0.0, math.radians(100.0)), (2.0, -1.0))
    assert status == NavStatus.REACHED, pose


def test_the_lattice_search_uses_the_robot_s_own_moves() -> None:
    """On an open floor the search's plan, replayed with the robot's kinematics, ends 0.75 m closer on the field."""
    frame = GridFrame.around((0.0, 0.0), 2.0, 0.05)
    free = np.ones(frame.shape, dtype=bool)
    start = Pose2D(0.0, 0.0, math.radians(100.0))
    plan = thread(start, EMB, MoveCheck(frame, free, EMB), lambda x, y: math.hypot(x - 1.5, y), 0.75, 2000)
    assert plan is not None and Action.MOVE_FORWARD in plan
    x, y, yaw = start.x, start.y, start.yaw
    for a in plan:
        if a == Action.MOVE_FORWARD:
            x, y = x + EMB.forward_step_m * math.cos(yaw), y + EMB.forward_step_m * math.sin(yaw)
        else:
            yaw += EMB.turn_rad if a == Action.TURN_LEFT else -EMB.turn_rad
    assert math.hypot(x - 1.5, y) <= 1.5 - 0.75 + 1e-9
    blocked = thread(start, EMB, MoveCheck(frame, np.zeros(frame.shape, dtype=bool), EMB),
                     lambda x, y: math.hypot(x - 1.5, y), 0.75, 2000)
    assert blocked is None


def test_the_clearance_mask_is_the_navigable_layer_less_half_a_cell() -> None:
    frame = GridFrame.around((0.0, 0.0), 1.0, 0.05)
    om = ObstacleMap(frame, ObstacleConfig(), R)
    om.add_cells(frame.world_to_cell(np.array([[0.0, 0.0]])))
    nav = om.navigable
    strict = clearance_mask(frame, nav)
    assert not (strict & ~nav).any()
    assert (nav & ~strict).sum() > 0
    # every strict-free cell centre is farther than radius + half a cell from the obstacle cell's centre
    c = frame.cell_to_world(frame.world_to_cell(np.array([0.0, 0.0])))
    pts = frame.cell_to_world(np.argwhere(strict))
    assert np.min(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1])) > R + frame.res / 2 - 1e-9
