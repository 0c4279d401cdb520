"""A stand-in for a navigation stack (Nav2 on ``/goal_pose``) in the embedded simulator.

Given a goal pose (world frame), it plans on the house's ground-truth navigable cells (one geodesic
field from the goal, :mod:`semnav.geometry.fmm`: Nav2 with a known map), then follows the field's
steepest descent with pure pursuit (:mod:`semnav.geometry.pursuit`) and turns to the goal's heading
at the end. A goal off the navigable cells moves to the nearest navigable cell within ``snap_m``;
farther, or unreachable, the goal is rejected (:attr:`GoalFollower.state` ``"failed"``), as Nav2
aborts a goal it cannot plan to.

The pursuit arc can run the robot's centre into an obstacle cell that the straight line to the
lookahead point just missed (at a doorway's jamb, a furniture corner): every sub-step is then
blocked and, left alone, the robot would push there for ever. As Nav2's default behaviour tree does
(``BackUp`` among its recoveries), a robot blocked for ``stuck_s`` backs up ``backup_m`` (less where
the way back is blocked) and then follows the path again; after ``max_recoveries`` in a row without
progress the goal fails, as Nav2 aborts a goal whose recoveries are spent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.datatypes import Pose2D, wrap_angle
from semnav.geometry.fmm import distance_from_cell
from semnav.geometry.pursuit import approach_speed, pursuit_twist
from semnav.sim.occupancy import OccupancyGrid

_NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


@dataclass(frozen=True)
class GoalFollowerConfig:
    """The navigation stack stand-in's settings (``--set kinematics.goal.<key>``).

    Attributes:
        tolerance_m: the goal is reached within this many metres ...
        yaw_tolerance_deg: ... and degrees of its heading.
        snap_m: a goal off the navigable cells moves to the nearest one within this, metres.
        lookahead_m: pure pursuit's lookahead along the planned path, metres.
        rotate_in_place_deg: heading errors above this turn in place first, degrees.
        stuck_s: a robot whose moves are all blocked for this long starts a recovery, seconds.
        backup_m, backup_mps: the recovery backs up this far at this speed (Nav2's default tree: 0.3 m).
        max_recoveries: recoveries in a row without progress (the robot 0.5 m nearer the goal) before the
            goal fails.
    """

    tolerance_m: float = 0.1
    yaw_tolerance_deg: float = 10.0
    snap_m: float = 0.5
    lookahead_m: float = 0.35
    rotate_in_place_deg: float = 20.0
    stuck_s: float = 1.0
    backup_m: float = 0.3
    backup_mps: float = 0.15
    max_recoveries: int = 6

    def __post_init__(self) -> None:
        if isinstance(self.max_recoveries, bool) or not isinstance(self.max_recoveries, int) or self.max_recoveries < 0:
            raise ValueError(f"max_recoveries must be an integer >= 0, got {self.max_recoveries!r}")
        for name in ("tolerance_m", "yaw_tolerance_deg", "snap_m", "lookahead_m", "rotate_in_place_deg", "stuck_s",
                     "backup_m", "backup_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")


class GoalFollower:
    """Drives to one goal pose at a time on a ground-truth grid (state per instance).

    Args:
        config: settings.

    Attributes:
        state: ``"idle"`` (no goal), ``"active"``, ``"succeeded"`` or ``"failed"``.
    """

    def __init__(self, config: GoalFollowerConfig = GoalFollowerConfig()) -> None:
        self.config = config
        self.state = "idle"
        self.goal: Pose2D | None = None
        self._field: NDArray[np.float64] | None = None
        self._grid: OccupancyGrid | None = None
        self._recovery_reset()

    def _recovery_reset(self) -> None:
        self._blocked_s = 0.0  # how long every move has been blocked
        self._backup_left = 0.0  # metres still to back up (a recovery under way)
        self._recoveries = 0  # recoveries since the last progress
        self._best = math.inf  # the geodesic metres to the goal at the last progress

    def cancel(self) -> None:
        """Drop the goal (the robot stops)."""
        self.state, self.goal, self._field = "idle", None, None
        self._backup_left = self._blocked_s = 0.0

    def moved(self, pose: Pose2D, moved_m: float, collided: bool, dt: float) -> None:
        """What one sub-step of ``dt`` seconds did (the robot's world ``pose`` after it, metres driven, blocked):
        counts blocked time, starts and ends recoveries, fails the goal when they are spent."""
        if self.state != "active":
            return
        cfg = self.config
        if self._backup_left > 0.0:
            self._backup_left = 0.0 if collided else self._backup_left - moved_m
            return
        to_goal = self._to_goal(pose)
        if to_goal < self._best - 0.5:
            self._best, self._recoveries = to_goal, 0
        self._blocked_s = self._blocked_s + dt if collided and moved_m == 0.0 else 0.0
        if self._blocked_s < cfg.stuck_s:
            return
        self._blocked_s = 0.0
        if self._recoveries >= cfg.max_recoveries:
            self.state = "failed"
            return
        self._recoveries += 1
        self._backup_left = cfg.backup_m

    def _to_goal(self, pose: Pose2D) -> float:
        """Geodesic metres from ``pose`` to the goal (straight-line off the field)."""
        assert self._field is not None and self._grid is not None and self.goal is not None
        rc = self._grid.to_cell(pose.xy)
        if self._grid.inside(rc) and math.isfinite(self._field[rc[0], rc[1]]):
            return float(self._field[rc[0], rc[1]])
        return pose.distance_to(self.goal)

    def set_goal(self, grid: OccupancyGrid, goal: Pose2D) -> None:
        """Plan to ``goal`` (world frame) on ``grid``'s navigable cells."""
        self._grid = grid
        cell = grid.to_cell(goal.xy)
        nav = grid.navigable
        if not (grid.inside(cell) and nav[cell[0], cell[1]]):
            dist, idx = ndimage.distance_transform_edt(~nav, return_indices=True)
            if not grid.inside(cell) or dist[cell[0], cell[1]] * grid.resolution > self.config.snap_m:
                self.state, self.goal, self._field = "failed", goal, None
                return
            cell = np.array([idx[0][cell[0], cell[1]], idx[1][cell[0], cell[1]]])
            xy = grid.to_world(cell)
            goal = Pose2D(float(xy[0]), float(xy[1]), goal.yaw)
        self.goal = goal
        self._field = distance_from_cell(nav, (int(cell[0]), int(cell[1])), grid.resolution)
        self.state = "active"
        self._blocked_s = self._backup_left = 0.0
        self._recoveries, self._best = 0, math.inf

    def _lookahead(self, pose: Pose2D) -> tuple[tuple[float, float], float]:
        """The farthest point within ``lookahead_m`` down the field from ``pose`` that the robot can drive
        to in a straight line, and the geodesic metres to the goal."""
        assert self._field is not None and self._grid is not None and self.goal is not None
        grid, field = self._grid, self._field
        rc = grid.to_cell(pose.xy)
        if not grid.inside(rc) or not math.isfinite(field[rc[0], rc[1]]):
            return (self.goal.x, self.goal.y), pose.distance_to(self.goal)
        to_goal = float(field[rc[0], rc[1]])
        steps = max(1, int(math.ceil(self.config.lookahead_m / grid.resolution)))
        h, w = field.shape
        cells = []
        for _ in range(steps):
            nb = rc + _NEIGHBOURS
            ok = (nb[:, 0] >= 0) & (nb[:, 0] < h) & (nb[:, 1] >= 0) & (nb[:, 1] < w)
            nb = nb[ok]
            vals = field[nb[:, 0], nb[:, 1]]
            k = int(np.argmin(vals))
            if not vals[k] < field[rc[0], rc[1]]:
                break
            rc = nb[k]
            cells.append(rc)
        if not cells or field[rc[0], rc[1]] == 0.0 and pose.distance_to(self.goal) <= self.config.lookahead_m:
            return (self.goal.x, self.goal.y), to_goal
        pts = grid.to_world(np.array(cells))
        free = grid.moves_free(pose.xy, pts) if len(pts) else np.zeros(0, dtype=bool)
        i = int(np.flatnonzero(free)[-1]) if free.any() else 0
        return (float(pts[i, 0]), float(pts[i, 1])), to_goal

    def twist(self, pose: Pose2D, vmax: float, wmax: float, decel: float, angular_decel: float,
              dt: float) -> tuple[float, float]:
        """(v, w) toward the goal from world ``pose``; (0, 0) when idle, done or failed."""
        if self.state != "active" or self.goal is None:
            return 0.0, 0.0
        cfg, g = self.config, self.goal
        if self._backup_left > 0.0:
            return -min(cfg.backup_mps, vmax), 0.0
        if pose.distance_to(g) <= cfg.tolerance_m:
            err = wrap_angle(g.yaw - pose.yaw)
            if abs(err) <= math.radians(cfg.yaw_tolerance_deg):
                self.state = "succeeded"
                return 0.0, 0.0
            return 0.0, approach_speed(err, wmax, angular_decel, dt)
        target, to_goal = self._lookahead(pose)
        return pursuit_twist(pose.x, pose.y, pose.yaw, target, to_goal, vmax, wmax, decel, angular_decel,
                             math.radians(cfg.rotate_in_place_deg), dt)


__all__ = ["GoalFollower", "GoalFollowerConfig"]
