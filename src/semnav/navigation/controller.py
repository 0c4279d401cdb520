"""Waypoint following on the agent's own map: a geodesic field to the goal, then discrete actions.

All coordinates are in the episode frame (x forward, y left, metres) on the agent's
:class:`~semnav.mapping.grid.GridFrame`. The follower:

1. computes a fast-marching distance field to the goal cells over a traversable mask, on a grid
   ``coarse_factor`` times coarser than the map (a coarse cell is traversable only if ALL its fine
   cells are, so paths never squeeze through gaps the robot cannot pass), cropped to the cells
   that matter; it is recomputed when the goal or the map's obstacles change, after a collision,
   and every ``replan_every`` steps;
2. evaluates the moves the robot can make after 0, 1, 2, ... turns (a 0.25 m step along each
   heading) on the map and the field, and moves forward when the current heading's free move
   descends the field as well as any other (within 2 cm), else turns toward the best heading.

It reports progress so the agent can give up on goals it cannot reach (:class:`NavStatus`).
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass

import numpy as np
import skfmm
from numpy.typing import NDArray
from scipy import ndimage

from semnav.mapping.grid import GridFrame
from semnav.datatypes import Action, Pose2D, wrap_angle

log = logging.getLogger(__name__)

_NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
_STEP_LEN = np.hypot(_NEIGHBOURS[:, 0], _NEIGHBOURS[:, 1])


class NavStatus(enum.Enum):
    """What the follower says about its goal."""

    MOVING = "moving"
    REACHED = "reached"
    UNREACHABLE = "unreachable"
    STUCK = "stuck"


@dataclass(frozen=True)
class ControllerConfig:
    """Path-following settings.

    Attributes:
        turn_deg: degrees per TURN_LEFT / TURN_RIGHT (to evaluate the reachable headings).
        lookahead_m: length of the path kept for plots, metres.
        replan_every: recompute the field at least every this many steps.
        coarse_factor: planning cell = map cell x this (ALL-rule downsampling).
        crop_margin_m: margin around the agent, goal and traversable cells when cropping, metres.
        stuck_window: steps over which the geodesic distance to the goal must drop ...
        stuck_progress_m: ... by at least this many metres, else the goal is reported STUCK.
        forward_step: metres per MOVE_FORWARD (to test moves against the map).
    """

    turn_deg: float = 30.0
    lookahead_m: float = 0.6
    replan_every: int = 5
    coarse_factor: int = 2
    crop_margin_m: float = 1.0
    stuck_window: int = 25
    stuck_progress_m: float = 0.5
    forward_step: float = 0.25

    def __post_init__(self) -> None:
        if self.coarse_factor < 1 or self.replan_every < 1 or self.stuck_window < 2:
            raise ValueError("coarse_factor and replan_every must be >= 1, stuck_window >= 2")


@dataclass(frozen=True, eq=False)
class _Field:
    r0: int
    c0: int
    factor: int
    dist: NDArray[np.float64]  # coarse (h, w) metres, inf where unreachable
    free: NDArray[np.bool_]


class PathFollower:
    """Follows a geodesic path to a goal region on a changing map (state per instance)."""

    def __init__(self, config: ControllerConfig = ControllerConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """Forget the goal and the progress history."""
        self._goal_key: object = None
        self._field: _Field | None = None
        self._age = 0
        self._history: list[float] = []
        self._path: NDArray[np.float64] = np.zeros((0, 2))
        self._force = False
        self._commit: tuple[float, float, float] | None = None  # (x, y, yaw): turning toward yaw at x, y

    @property
    def path(self) -> NDArray[np.float64]:
        """(K, 2) episode-frame metres: the last planned path from the agent toward the goal."""
        return self._path

    def invalidate(self) -> None:
        """Recompute the field at the next step (after a collision or a map edit)."""
        self._force = True

    def distance_to_goal(self, frame: GridFrame, pose: Pose2D) -> float:
        """Geodesic metres from the agent to the goal on the last field (inf if unknown)."""
        if self._field is None:
            return math.inf
        return self._value_at(self._field, frame.world_to_cell(pose.xy))

    def step(self, frame: GridFrame, traversable: NDArray[np.bool_], navigable: NDArray[np.bool_],
             goal: NDArray[np.bool_], pose: Pose2D, goal_key: object) -> tuple[Action | None, NavStatus]:
        """One control step.

        Args:
            frame: the map frame.
            traversable: (rows, cols) bool cells a path may use.
            navigable: (rows, cols) bool cells the robot's centre may occupy (move check).
            goal: (rows, cols) bool goal cells (need not be traversable).
            pose: agent pose, episode frame.
            goal_key: identifies the goal; a new key resets progress tracking.

        Returns:
            (action, status): action None when REACHED, UNREACHABLE or STUCK.
        """
        cfg = self.config
        cell = frame.world_to_cell(pose.xy)
        if goal_key != self._goal_key:
            self._goal_key = goal_key
            self._history = []
            self._field = None
            self._commit = None
        if 0 <= cell[0] < goal.shape[0] and 0 <= cell[1] < goal.shape[1] and goal[cell[0], cell[1]]:
            return None, NavStatus.REACHED
        self._age += 1
        if self._field is None or self._force or self._age >= cfg.replan_every or frame.shape != self._frame_shape:
            self._field = self._plan(frame, traversable, goal, cell)
            self._frame_shape = frame.shape
            self._age = 0
            self._force = False
        d = self.distance_to_goal(frame, pose)
        if not math.isfinite(d):
            self._path = np.zeros((0, 2))
            return None, NavStatus.UNREACHABLE
        self._history.append(d)
        if len(self._history) > cfg.stuck_window:
            self._history.pop(0)
            if self._history[0] - min(self._history[1:]) < cfg.stuck_progress_m:
                return None, NavStatus.STUCK
        self._path = self._descend(frame, cell)
        return self._choose_heading(frame, navigable, pose, d), NavStatus.MOVING

    def _choose_heading(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D, here: float) -> Action:
        """Forward if the move is free and no other heading descends the field clearly faster, else turn."""
        cfg = self.config
        half = math.radians(cfg.turn_deg) / 2.0
        if self._commit is not None:
            cx, cy, cyaw = self._commit
            if math.hypot(pose.x - cx, pose.y - cy) < 0.01:
                rem = wrap_angle(cyaw - pose.yaw)
                if abs(rem) > half:  # keep turning toward the heading chosen at this spot (no dithering)
                    return Action.TURN_LEFT if rem > 0 else Action.TURN_RIGHT
                self._commit = None
                if self._move_free(frame, navigable, pose):
                    return Action.MOVE_FORWARD
            self._commit = None
        n = int(round(360.0 / cfg.turn_deg))
        ks = np.array([0] + [k for j in range(1, n // 2 + 1) for k in (j, -j)][: n - 1])
        yaws = pose.yaw + np.radians(cfg.turn_deg) * ks
        best_k, best_v = None, math.inf
        for k, yaw in zip(ks, yaws, strict=True):
            q = Pose2D(pose.x + cfg.forward_step * math.cos(yaw), pose.y + cfg.forward_step * math.sin(yaw), yaw)
            if not self._move_free(frame, navigable, Pose2D(pose.x, pose.y, float(yaw))):
                continue
            v = self.distance_to_goal(frame, q)
            # prefer small turns: a heading must beat the current best by a margin to win
            if v < best_v - 0.02:
                best_k, best_v = int(k), v
        if best_k is None or not math.isfinite(best_v):
            self._force = True
            return Action.TURN_LEFT
        if best_k == 0:
            return Action.MOVE_FORWARD
        self._commit = (pose.x, pose.y, pose.yaw + math.radians(cfg.turn_deg) * best_k)
        return Action.TURN_LEFT if best_k > 0 else Action.TURN_RIGHT

    # ------------------------------------------------------------------ internals
    _frame_shape: tuple[int, int] = (0, 0)

    def _plan(self, frame: GridFrame, traversable: NDArray[np.bool_], goal: NDArray[np.bool_],
              cell: NDArray[np.int64]) -> _Field:
        """The goal's distance field on the coarse grid; on the map's own grid if the coarse one
        (ALL rule) closes a passage that is open at full resolution."""
        fld = self._plan_at(frame, traversable, goal, cell, self.config.coarse_factor)
        if self.config.coarse_factor > 1 and not math.isfinite(self._value_at(fld, cell)):
            fld = self._plan_at(frame, traversable, goal, cell, 1)
        return fld

    @staticmethod
    def _value_at(fld: _Field, cell: NDArray[np.int64]) -> float:
        rc = ((int(cell[0]) - fld.r0) // fld.factor, (int(cell[1]) - fld.c0) // fld.factor)
        if not (0 <= rc[0] < fld.dist.shape[0] and 0 <= rc[1] < fld.dist.shape[1]):
            return math.inf
        return float(fld.dist[rc])

    def _plan_at(self, frame: GridFrame, traversable: NDArray[np.bool_], goal: NDArray[np.bool_],
                 cell: NDArray[np.int64], f: int) -> _Field:
        cfg = self.config
        rows, cols = traversable.shape
        keep = traversable | goal
        pts = np.argwhere(goal)
        occupied = np.argwhere(keep)
        lo = np.minimum(occupied.min(axis=0), cell) if len(occupied) else cell.copy()
        hi = np.maximum(occupied.max(axis=0), cell) if len(occupied) else cell.copy()
        if len(pts):
            lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        m = int(round(cfg.crop_margin_m / frame.res))
        r0, c0 = max(0, int(lo[0]) - m), max(0, int(lo[1]) - m)
        r1, c1 = min(rows, int(hi[0]) + m + 1), min(cols, int(hi[1]) + m + 1)
        # align the crop to coarse blocks
        h = ((r1 - r0) + f - 1) // f
        w = ((c1 - c0) + f - 1) // f
        pad_t = np.zeros((h * f, w * f), dtype=bool)
        pad_g = np.zeros((h * f, w * f), dtype=bool)
        pad_t[: r1 - r0, : c1 - c0] = traversable[r0:r1, c0:c1]
        pad_g[: r1 - r0, : c1 - c0] = goal[r0:r1, c0:c1]
        free: NDArray[np.bool_] = np.asarray(pad_t.reshape(h, f, w, f).all(axis=(1, 3)))
        gl: NDArray[np.bool_] = np.asarray(pad_g.reshape(h, f, w, f).any(axis=(1, 3)))
        ar, ac = (int(cell[0]) - r0) // f, (int(cell[1]) - c0) // f
        free[ar, ac] = True
        free |= gl
        dist = np.full((h, w), np.inf)
        lab, _ = ndimage.label(free)  # 4-connected, as fast marching propagates
        src_labels = np.unique(lab[gl & free])
        if lab[ar, ac] not in src_labels or not gl.any():
            return _Field(r0, c0, f, dist, free)
        region = np.isin(lab, src_labels)
        phi = np.ma.MaskedArray(np.where(gl, -1.0, 1.0), mask=~region)
        try:
            d = skfmm.distance(phi, dx=frame.res * f)
            dist = np.where(region, np.maximum(np.ma.filled(d, np.inf), 0.0), np.inf)
        except ValueError:  # no zero contour: the goal fills its component
            dist = np.where(region, 0.0, np.inf)
        dist[gl] = 0.0
        return _Field(r0, c0, f, dist, free)

    def _descend(self, frame: GridFrame, cell: NDArray[np.int64]) -> NDArray[np.float64]:
        fld = self._field
        assert fld is not None
        f = fld.factor
        cur = np.array([(cell[0] - fld.r0) // f, (cell[1] - fld.c0) // f])
        h, w = fld.dist.shape
        steps = [cur.copy()]
        n = max(2, int(math.ceil(self.config.lookahead_m * 2.0 / (frame.res * f))))
        for _ in range(n):
            if fld.dist[cur[0], cur[1]] <= 0.0:
                break
            nb = cur[None, :] + _NEIGHBOURS
            ok = (nb[:, 0] >= 0) & (nb[:, 0] < h) & (nb[:, 1] >= 0) & (nb[:, 1] < w)
            vals = np.full(len(nb), np.inf)
            vals[ok] = fld.dist[nb[ok, 0], nb[ok, 1]]
            slope = (fld.dist[cur[0], cur[1]] - vals) / _STEP_LEN
            k = int(np.argmax(slope))
            if not slope[k] > 0:
                break
            cur = nb[k]
            steps.append(cur.copy())
        coarse = np.array(steps)
        fine = coarse * f + fld.factor // 2 + np.array([fld.r0, fld.c0])
        return frame.cell_to_world(fine)

    def _move_free(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> bool:
        step = self.config.forward_step
        t = np.linspace(0.0, 1.0, 6)[1:, None]
        d = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
        pts = pose.xy[None, :] + t * step * d[None, :]
        rc = frame.world_to_cell(pts)
        inside = frame.contains(rc)
        if not inside.all():
            return True
        here = frame.world_to_cell(pose.xy)
        if frame.contains(here) and not navigable[here[0], here[1]]:
            return True  # already inside the inflated margin: let the move be tried
        return bool(navigable[rc[:, 0], rc[:, 1]].all())
