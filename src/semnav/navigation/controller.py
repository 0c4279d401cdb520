"""Waypoint following on the agent's own map: descend a distance field with discrete actions.

All coordinates are in the episode frame (x forward, y left, metres). The follower does not plan:
it follows a :class:`~semnav.planning.fields.DistanceField` handed to it by the agent, the same
field the frontier planner measured its distances on (so what the planner calls reachable is what
the follower can reach). Each step it

1. reports REACHED when the agent stands on a goal cell of the field, UNREACHABLE when its cell has
   no finite distance, STUCK when the distance has not dropped by ``stuck_progress_m`` over
   ``stuck_window`` steps;
2. otherwise evaluates the moves the robot can make after 0, 1, 2, ... turns (one forward step of
   the :class:`~semnav.datatypes.Embodiment` along each reachable heading) on the map's navigable
   cells and on the field, and moves forward when the current heading's free move descends the
   field as well as any other (within 2 cm), else turns toward the best heading and keeps turning
   toward it at that spot (no dithering);
3. where that greedy choice fails (two forward moves collided without the robot moving between them,
   no free heading descends, or the robot
   stayed within ``cycle_radius_m`` for ``cycle_window`` steps, whatever its goals), it searches the
   robot's own moves instead (:func:`semnav.navigation.lattice.thread`: the lattice of poses its step
   and turn reach, at the simulator's clearance first) for a way ``thread_progress_m`` down the field,
   and sends that plan's actions while its moves stay free; a second cycle reports the goal STUCK.

:meth:`PathFollower.wants_field` tells the agent when to hand it a fresh field (new goal, after a
collision, or every ``replan_every`` steps).
"""

from __future__ import annotations

import enum
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, Embodiment, Pose2D, wrap_angle
from semnav.interfaces import Part, PartBase
from semnav.mapping.grid import GridFrame
from semnav.navigation.lattice import MoveCheck, clearance_mask, thread
from semnav.planning.fields import DistanceField

log = logging.getLogger(__name__)


def field_lookup(field: DistanceField) -> Callable[[float, float], float]:
    """``(x, y) -> metres`` of ``field`` at a point (inf off its grid): :meth:`DistanceField.value` for one point, fast."""
    fr = field.grid.frame
    dist = field.dist
    res, r0, c0 = fr.res, fr.row0, fr.col0
    rows, cols = dist.shape

    def value(x: float, y: float) -> float:
        r = math.floor(y / res) - r0
        c = math.floor(x / res) - c0
        return float(dist[r, c]) if 0 <= r < rows and 0 <= c < cols else math.inf

    return value


class NavStatus(enum.Enum):
    """What the follower says about its goal."""

    MOVING = "moving"
    REACHED = "reached"
    UNREACHABLE = "unreachable"
    STUCK = "stuck"


@runtime_checkable
class Controller(Part, Protocol):
    """A local controller: follows the distance field the agent hands it with discrete actions.

    Registered in :data:`semnav.navigation.CONTROLLERS`; :class:`ControllerBase` gives defaults of
    :meth:`start_episode`, :meth:`observe` and :meth:`note_collision`. ``reset`` (of
    :class:`~semnav.interfaces.Part`) forgets the current goal, not the episode.
    """

    def start_episode(self) -> None:
        """A new episode: forget everything (the goal and what the episode taught)."""
        ...

    def observe(self, depth_m: NDArray[np.floating[Any]], pose: Pose2D) -> None:
        """This step's (H, W) metric depth image and episode-frame pose, before :meth:`step`."""
        ...

    def note_collision(self, pose: Pose2D) -> None:
        """A forward move from ``pose`` did not move the robot."""
        ...

    def invalidate(self) -> None:
        """Ask for a fresh field at the next step (after a collision or a map edit)."""
        ...

    def wants_field(self, goal_key: object) -> bool:
        """Whether the agent should hand a fresh field for ``goal_key`` before :meth:`step`."""
        ...

    def set_field(self, field: DistanceField, goal_key: object) -> None:
        """Follow ``field`` toward the goal ``goal_key``."""
        ...

    def step(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> tuple[Action | None, NavStatus]:
        """One control step: (action, status), action None when REACHED, UNREACHABLE or STUCK."""
        ...

    @property
    def path(self) -> NDArray[np.float64]:
        """(K, 2) episode-frame metres: the path from the agent toward the goal (for records)."""
        ...


class ControllerBase(PartBase):
    """Defaults of :class:`Controller`: a new episode is a :meth:`reset`; depth images and
    collisions are not used."""

    def start_episode(self) -> None:
        """Forget the goal (:meth:`reset`)."""
        self.reset()

    def observe(self, depth_m: NDArray[np.floating[Any]], pose: Pose2D) -> None:
        """Not used."""

    def note_collision(self, pose: Pose2D) -> None:
        """Not used (the agent invalidates the field)."""


@dataclass(frozen=True)
class ControllerConfig:
    """Path-following settings (``agent.controller.*`` of the ``fmm`` controller).

    Step and turn sizes come from the :class:`~semnav.datatypes.Embodiment`, not from here.

    Attributes:
        lookahead_m: length of the path kept for plots, metres.
        replan_every: ask for a fresh field at least every this many steps.
        stuck_window: steps over which the geodesic distance to the goal must drop ...
        stuck_progress_m: ... by at least this many metres, else the goal is reported STUCK.
        thread_budget: poses the lattice search (:func:`semnav.navigation.lattice.thread`) may
            expand when the greedy heading fails (after ``thread_after_collisions`` collisions without
            moving, with no free descending heading, or in a cycle); 0: never search.
        thread_after_collisions: collisions in a row (the robot not moving between them) before the
            search takes over from the greedy choice (one collision: the greedy choice tries the
            next heading, as before; searching after every one made paths longer).
        thread_progress_m: the search ends at a pose this much closer to the goal on the field (or in it).
        cycle_window: steps over which ...
        cycle_radius_m: ... a robot that never left a disk of this radius (while following a field,
            whatever its goal) is in a cycle: the first time it searches its way out, the second
            time the goal is reported STUCK.
    """

    lookahead_m: float = 0.6
    replan_every: int = 5
    stuck_window: int = 25
    stuck_progress_m: float = 0.5
    thread_budget: int = 3000
    thread_progress_m: float = 0.75
    thread_after_collisions: int = 2
    cycle_window: int = 40
    cycle_radius_m: float = 0.5

    def __post_init__(self) -> None:
        if self.replan_every < 1 or self.stuck_window < 2 or self.cycle_window < 2:
            raise ValueError("replan_every must be >= 1, stuck_window and cycle_window >= 2")
        if not (self.lookahead_m >= 0 and self.stuck_progress_m >= 0 and self.thread_progress_m > 0
                and self.cycle_radius_m >= 0):
            raise ValueError("lookahead_m, stuck_progress_m and cycle_radius_m must be >= 0 metres, "
                             "thread_progress_m > 0")
        if self.thread_budget < 0 or self.thread_after_collisions < 1:
            raise ValueError(f"need thread_budget >= 0 and thread_after_collisions >= 1, got {self.thread_budget}, "
                             f"{self.thread_after_collisions}")


class PathFollower(ControllerBase):
    """Follows distance fields to goal regions on a changing map (state per instance).

    Args:
        config: settings.
        embodiment: the robot (forward step, turn angle).
    """

    config_cls = ControllerConfig

    def __init__(self, config: ControllerConfig = ControllerConfig(), embodiment: Embodiment | None = None) -> None:
        self.config = config
        self.embodiment = embodiment if embodiment is not None else Embodiment()
        self.start_episode()

    def start_episode(self) -> None:
        """Forget everything, the failed moves too (:meth:`reset` keeps those)."""
        self._failed: list[tuple[float, float, float]] = []  # (x, y, yaw) of forward moves that collided
        self._trail: list[tuple[float, float]] = []  # positions of the last cycle_window steps, any goal
        self._cycles = 0
        self._streak = 0  # collisions since the robot last moved
        self.reset()

    def note_collision(self, pose: Pose2D) -> None:
        """A forward move from ``pose`` did not move the robot: never try that move again.

        The memory is of the move only (position within 5 cm, heading within half a turn): the
        follower then tries the neighbouring headings, which is how a robot works itself through a
        doorway barely wider than itself. Marking an obstacle in front instead (inflated by the
        radius) shuts such a doorway for good.
        """
        self._failed.append((pose.x, pose.y, pose.yaw))
        self._streak += 1
        if self._streak >= self.config.thread_after_collisions:
            self._trouble = True
        self._plan.clear()
        self.invalidate()

    @classmethod
    def from_config(cls, config: ControllerConfig, embodiment: Embodiment) -> PathFollower:
        """Build from its config and the robot (the registry's constructor)."""
        return cls(config, embodiment)

    def reset(self) -> None:
        """Forget the goal, the field and the progress history."""
        self._goal_key: object = None
        self._field: DistanceField | None = None
        self._age = 0
        self._history: list[float] = []
        self._path: NDArray[np.float64] = np.zeros((0, 2))
        self._force = False
        self._commit: tuple[float, float, float] | None = None  # (x, y, yaw): turning toward yaw at x, y
        self._plan: list[Action] = []  # actions of a lattice search still to send
        self._trouble = False  # search before the next greedy choice

    @property
    def path(self) -> NDArray[np.float64]:
        """(K, 2) episode-frame metres: the last path from the agent toward the goal."""
        return self._path

    @property
    def goal_key(self) -> object:
        """The key of the goal being followed (None when none)."""
        return self._goal_key

    def invalidate(self) -> None:
        """Ask for a fresh field at the next step (after a collision or a map edit)."""
        self._force = True

    def wants_field(self, goal_key: object) -> bool:
        """Whether the agent should hand a fresh field for ``goal_key`` before :meth:`step`."""
        return (self._field is None or self._force or goal_key != self._goal_key
                or self._age >= self.config.replan_every)

    def set_field(self, field: DistanceField, goal_key: object) -> None:
        """Follow ``field`` toward the goal ``goal_key`` (a new key resets progress tracking)."""
        if goal_key != self._goal_key:
            self._goal_key = goal_key
            self._history = []
            self._commit = None
            self._plan = []
        self._field = field
        self._age = 0
        self._force = False

    def distance_to_goal(self, pose: Pose2D) -> float:
        """Geodesic metres from the agent to the goal on the current field (inf if unknown)."""
        if self._field is None:
            return math.inf
        return self._field.value(pose.xy)

    def step(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> tuple[Action | None, NavStatus]:
        """One control step on the current field.

        Args:
            frame: the map frame ``navigable`` lives on.
            navigable: (rows, cols) bool cells the robot's centre may occupy (move check).
            pose: agent pose, episode frame.

        Returns:
            (action, status): action None when REACHED, UNREACHABLE or STUCK.
        """
        cfg = self.config
        if self._field is None:
            raise RuntimeError("PathFollower.step before set_field")
        self._age += 1
        d = self.distance_to_goal(pose)
        if d <= 0.0:
            return None, NavStatus.REACHED
        if not math.isfinite(d):
            self._path = np.zeros((0, 2))
            return None, NavStatus.UNREACHABLE
        self._history.append(d)
        if len(self._history) > cfg.stuck_window:
            self._history.pop(0)
            if self._history[0] - min(self._history[1:]) < cfg.stuck_progress_m:
                return None, NavStatus.STUCK
        n = max(2, int(math.ceil(cfg.lookahead_m * 2.0 / self._field.grid.frame.res)))
        self._path = self._field.descend(pose.xy, n)
        if self._trail and math.hypot(pose.x - self._trail[-1][0], pose.y - self._trail[-1][1]) > 0.05:
            self._streak = 0
        if self._in_cycle(pose):
            self._cycles += 1
            if self._cycles >= 2:
                self._cycles = 0
                return None, NavStatus.STUCK
            self._trouble = True
        action = self._next_planned(frame, navigable, pose)
        if action is None:
            action = self._choose_heading(frame, navigable, pose)
        return action, NavStatus.MOVING

    def _in_cycle(self, pose: Pose2D) -> bool:
        """Whether the robot has stayed within ``cycle_radius_m`` for ``cycle_window`` steps (any goal)."""
        cfg = self.config
        self._trail = (self._trail + [(pose.x, pose.y)])[-cfg.cycle_window:]
        if len(self._trail) < cfg.cycle_window:
            return False
        pts = np.array(self._trail)
        if float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1))) > cfg.cycle_radius_m:
            return False
        self._trail = []
        return True

    def _next_planned(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> Action | None:
        """The next action of a lattice plan (searching one first when in trouble), or None (greedy)."""
        if self._trouble and self.config.thread_budget > 0:
            self._trouble = False
            self._plan = self._search(frame, navigable, pose) or []
        while self._plan:
            action = self._plan.pop(0)
            if action != Action.MOVE_FORWARD or MoveCheck(frame, self._near_free(frame, navigable, pose),
                                                           self.embodiment, self._failed)(pose.x, pose.y, pose.yaw):
                self._commit = None
                return action
            self._plan = []  # the map changed under the plan
        return None

    def _near_free(self, frame: GridFrame, free: NDArray[np.bool_], pose: Pose2D) -> NDArray[np.bool_]:
        """``free`` with the cells within 5 cm of the robot set: where it stands is passable."""
        out = np.array(free, dtype=bool, copy=True)
        win, m = frame.disk(pose.xy, 0.05)
        if not win.empty:
            out[win.slices] |= m
        return out

    def _search(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> list[Action] | None:
        """A lattice search toward the field's goal: at the simulator's clearance first, then on the map's."""
        assert self._field is not None
        cfg = self.config
        value = field_lookup(self._field)
        for free in (clearance_mask(frame, navigable), navigable):
            check = MoveCheck(frame, self._near_free(frame, free, pose), self.embodiment, self._failed)
            plan = thread(pose, self.embodiment, check, value, cfg.thread_progress_m, cfg.thread_budget)
            if plan:
                log.debug("lattice plan of %d actions from %s", len(plan), pose)
                return plan
        return None

    def _choose_heading(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> Action:
        """Forward if the move is free and no other heading descends the field clearly faster, else turn."""
        emb = self.embodiment
        turn = emb.turn_rad
        half = turn / 2.0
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
        n = emb.turns_per_circle
        ks = np.array([0] + [k for j in range(1, n // 2 + 1) for k in (j, -j)][: n - 1])
        yaws = pose.yaw + turn * ks
        best_k, best_v = None, math.inf
        step = emb.forward_step_m
        for k, yaw in zip(ks, yaws):
            q = Pose2D(pose.x + step * math.cos(yaw), pose.y + step * math.sin(yaw), yaw)
            if not self._move_free(frame, navigable, Pose2D(pose.x, pose.y, float(yaw))):
                continue
            v = self.distance_to_goal(q)
            # prefer small turns: a heading must beat the current best by a margin to win
            if v < best_v - 0.02:
                best_k, best_v = int(k), v
        if best_k is None or not math.isfinite(best_v):
            self._force = True
            if self.config.thread_budget > 0 and not self._plan:
                self._plan = self._search(frame, navigable, pose) or []
                if self._plan:
                    return self._plan.pop(0)
            return Action.TURN_LEFT
        if best_k == 0:
            return Action.MOVE_FORWARD
        self._commit = (pose.x, pose.y, pose.yaw + turn * best_k)
        return Action.TURN_LEFT if best_k > 0 else Action.TURN_RIGHT

    def _move_free(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> bool:
        half = self.embodiment.turn_rad / 2.0
        for x, y, yaw in self._failed:
            if math.hypot(pose.x - x, pose.y - y) < 0.05 and abs(wrap_angle(pose.yaw - yaw)) < half:
                return False
        step = self.embodiment.forward_step_m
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
