"""The approach: walk to a confirmed goal point, and STOP there.

``stop_rule="distance"`` (the paper, VLFM) stops as soon as the goal point is within
``stop_radius_m``; ``"confirmed"`` (ours) only with the goal in view and re-detected in this frame
and in most of the last close views (or, for an object above or below the view, with its last
close views detected and nothing on the map in between). The walk goes to the first reachable of
:meth:`Approach.cells`; at its end the agent turns to look again for a full turn's worth of steps,
then stops at a well-confirmed goal about within the stop radius or rejects it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from semnav.agents.semnav.behaviours.verify import Verify
from semnav.agents.semnav.shared import Decision, Shared, turn_toward
from semnav.datatypes import Action, Mode, Pose2D, wrap_angle
from semnav.mapping.sight import sees
from semnav.navigation.controller import NavStatus
from semnav.perception.goal_point import in_view, min_view_distance

if TYPE_CHECKING:
    from semnav.agents.semnav.state import EpisodeState

log = logging.getLogger(__name__)


@dataclass
class ApproachState:
    """Per-episode state of :class:`Approach`.

    Attributes:
        redetect: re-detect turns made at the approach's end.
        goal_id: the goal the approach cells below were for.
        avoid: (2,) episode-frame metres where the way to this goal's approach cells failed (the
            follower stuck or in a cycle): the cells within ``AVOID_M`` of them are not approached
            again, so the next try aims at the goal's view points on another side of the clutter.
    """

    redetect: int = 0
    goal_id: int | None = None
    avoid: list[NDArray[np.float64]] = field(default_factory=list)


AVOID_M = 0.6
"""Metres around a failed approach's aim within which the goal's approach cells are given up."""

APPROACH_TRIES = 3
"""Ways to one goal tried (each from other approach cells) before the goal is rejected."""


def _approach(action: Action, reason: str) -> Decision:
    return Decision(action, reason, Mode.APPROACH)


class Approach:
    """Walk to the tracker's confirmed goal point (mode ``approach``; see module docstring)."""

    def __init__(self, shared: Shared, verify: Verify) -> None:
        self.shared = shared
        self.verify = verify

    def new_state(self) -> ApproachState:
        """No re-detect turns yet."""
        return ApproachState()

    def step(self, ep: EpisodeState, pose: Pose2D, seen: bool) -> Decision | None:
        """The next approach action or STOP; None when the goal was rejected (or the verifier said no)."""
        sh = self.shared
        cfg = sh.config
        goal = sh.tracker.point
        assert goal is not None
        dist = float(np.hypot(goal[0] - pose.x, goal[1] - pose.y))
        bearing = wrap_angle(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.yaw)
        if dist <= cfg.stop_radius_m:
            decided, close = self._close(ep, goal, pose, seen, bearing)
            if decided:
                return close
        frame = sh.map.frame
        nav = sh.map.navigable
        st = ep.approach
        if st.goal_id != sh.tracker.goal_id:
            st.goal_id, st.avoid = sh.tracker.goal_id, []
        key = ("goal", sh.tracker.goal_id, len(st.avoid))
        if sh.follower.wants_field(key):
            self._hand_field(goal, pose, nav, key, st.avoid)
        action, status = sh.follower.step(frame, nav, pose)
        if status == NavStatus.STUCK and len(st.avoid) + 1 < APPROACH_TRIES:
            path = sh.follower.path
            st.avoid.append(np.array(path[-1] if len(path) else pose.xy, dtype=np.float64))
            log.debug("goal %s: the way to %s failed, trying other approach cells", goal, st.avoid[-1])
            key = ("goal", sh.tracker.goal_id, len(st.avoid))
            self._hand_field(goal, pose, nav, key, st.avoid)
            action, status = sh.follower.step(frame, nav, pose)
        if action is not None:
            return _approach(action, f"approach ({dist:.2f} m)")
        if status == NavStatus.REACHED:
            if dist <= cfg.stop_radius_m + 0.3 and not in_view(goal, pose, sh.rgb_camera, margin=0.05):
                return _approach(Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT, "turn toward the goal")
            # close but not stopped at (not re-detected, or just beyond the stop radius): look again by
            # turning, for at most a full turn's worth of steps; then a well-confirmed goal about
            # within the stop radius is stopped at, another rejected
            ep.approach.redetect += 1
            if ep.approach.redetect <= sh.embodiment.turns_per_circle:
                return _approach(turn_toward(bearing), "re-detect")
            ep.approach.redetect = 0
            if dist <= cfg.stop_radius_m + 0.05 and sh.tracker.hits >= 2 * sh.tracker.config.min_hits:
                return self.verify.stop(ep, "goal within stop radius, not re-detected after a full look")
            status = NavStatus.STUCK
        log.debug("goal %s %s: rejected", goal, status.value)
        sh.tracker.reject()
        sh.follower.reset()
        return None

    def _close(self, ep: EpisodeState, goal: NDArray[np.float64], pose: Pose2D, seen: bool,
               bearing: float) -> tuple[bool, Decision | None]:
        """Within the stop radius: (True, STOP or a turn toward the goal), (True, None) when the
        verifier said no at the STOP, (False, None) to walk on."""
        sh = self.shared
        heights = sh.tracker.heights
        if sh.config.stop_rule == "distance":  # the paper's and VLFM's stop
            return True, self.verify.stop(ep, "goal within stop radius")
        if in_view(goal, pose, sh.rgb_camera, margin=0.0, heights=heights):
            if seen and sh.tracker.ready_to_stop():
                return True, self.verify.stop(ep, "goal within stop radius and in view")
        elif (in_view(goal, pose, sh.rgb_camera, margin=0.0) and sh.tracker.ready_to_stop()
              and sh.in_sight(goal, pose.xy, heights)):
            # in front but above or below the view (a wall-mounted tv from under it): its last
            # close views detected it, and nothing on the map stands between
            return True, self.verify.stop(ep, "goal within stop radius, out of the vertical view")
        if not in_view(goal, pose, sh.rgb_camera, margin=0.05):
            return True, _approach(Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT, "turn toward the goal")
        return False, None

    def _hand_field(self, goal: NDArray[np.float64], pose: Pose2D, nav: NDArray[np.bool_], key: object,
                    avoid: list[NDArray[np.float64]] | None = None) -> None:
        """Hand the controller a field to the first reachable set of :meth:`cells` (else the last:
        the controller then says unreachable); cells within :data:`AVOID_M` of ``avoid`` points are
        left out of every set that keeps some other cell."""
        sh = self.shared
        cfg = sh.config
        frame = sh.map.frame
        traversable = sh.map.free | (frame.disk_mask(goal, cfg.approach_open_radius_m) & nav)
        options = self.cells(goal, sh.tracker.heights, nav)
        if avoid:
            near = np.zeros(frame.shape, dtype=np.bool_)
            for p in avoid:
                near |= frame.disk_mask(p, AVOID_M)
            options = [c & ~near if (c & ~near).any() else c for c in options]
        grid = sh.grid(traversable, frame.disk_mask(goal, cfg.stop_radius_m), pose)
        for cells in options:
            fld = grid.field(grid.coarse_mask(cells))
            if math.isfinite(fld.value(pose.xy)):
                break
        sh.follower.set_field(fld, key)

    def cells(self, goal: NDArray[np.float64], heights: tuple[float, float] | None,
              nav: NDArray[np.bool_]) -> list[NDArray[np.bool_]]:
        """Cell sets ((rows, cols) bool) to approach a goal point from, best first.

        First the navigable cells near enough to stop, far enough that the object's height range is
        inside the vertical view, and with a line of sight to it on the map (the success region's
        rule on the agent's own map, :mod:`semnav.mapping.sight`); then that ring without the sight
        test, the ring out to the stop radius, and the plain disk. The first set the robot can reach
        is approached.
        """
        sh = self.shared
        cfg = sh.config
        frame = sh.map.frame
        outer = max(cfg.stop_radius_m - 0.2, 0.3)
        inner = min_view_distance(heights, sh.rgb_camera) if heights is not None else 0.0
        hole = frame.disk_mask(goal, inner) if inner > 0 else np.zeros(frame.shape, dtype=np.bool_)
        out: list[NDArray[np.bool_]] = []
        # the controller reaches a set when its coarse cell touches it: up to a coarse cell's half
        # diagonal (0.07 m at 0.1 m cells) beyond the set, so the wider ring stays a cell inside
        for r_out in (outer, cfg.stop_radius_m - cfg.grid_cell_m):
            ring = frame.disk_mask(goal, r_out) & ~hole & nav
            if ring.any():
                visible = sees(frame, sh.map.heights, sh.rgb_camera.height_m, goal, heights, ring, cfg.sight_ignore_m)
                out += [visible, ring] if visible.any() else [ring]
        disk = frame.disk_mask(goal, outer)
        out.append(disk & nav if (disk & nav).any() else disk)
        return out


__all__ = ["Approach", "ApproachState"]
