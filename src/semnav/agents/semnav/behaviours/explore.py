"""Exploration: the planner chooses a frontier over P_S and geodesic distances; walk to its waypoint.

One grid per planning step: the planner's distances and the controller's field come from the same
:class:`~semnav.planning.fields.NavGrid` (``grid_cell_m`` cells; traversable = explored free cells
bridged ``bridge_cells`` into navigable unknown cells), so a frontier the planner calls reachable is
one the controller can reach. A frontier unreachable on today's map is set aside for
``unreachable_retry_steps``; one whose way failed ``frontier_failures`` times, or that was reached
without revealing anything, is blacklisted. With no frontier left the agent takes a last look
around (:meth:`~semnav.agents.semnav.behaviours.spin.Spin.last_look`), goes back to a goal it
dropped earlier (:meth:`Explore.revisit`, ``revisits``), then stops.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.agents.semnav.behaviours.spin import Spin
from semnav.agents.semnav.shared import Decision, Shared, turn_toward
from semnav.datatypes import Action, Mode, Pose2D, wrap_angle
from semnav.errors import NoFrontiers
from semnav.navigation.controller import NavStatus
from semnav.planning.fields import connected_goal, frontier_fields, goal_disk
from semnav.planning.selection import ranking
from semnav.plans import FrontierCandidates

if TYPE_CHECKING:
    from semnav.agents.semnav.state import EpisodeState

log = logging.getLogger(__name__)


@dataclass
class ExploreState:
    """Per-episode state of :class:`Explore`.

    Attributes:
        target_id: the frontier pursued (None: none).
        since_plan: exploring steps since the last planner run.
        blacklist_ids: frontiers never to be pursued again.
        blacklist_pts: (2,) episode-frame metres of their waypoints (frontiers near them are skipped).
        deferred: frontier id -> the step until which it is set aside.
        failures: frontier id -> failed attempts (stuck, escapes).
    """

    target_id: int | None = None
    since_plan: int = 0
    blacklist_ids: set[int] = field(default_factory=set)
    blacklist_pts: list[NDArray[np.float64]] = field(default_factory=list)
    deferred: dict[int, int] = field(default_factory=dict)
    failures: dict[int, int] = field(default_factory=dict)


class Explore:
    """Frontier exploration (mode ``explore``; see module docstring)."""

    def __init__(self, shared: Shared, spin: Spin) -> None:
        self.shared = shared
        self.spin = spin

    def new_state(self) -> ExploreState:
        """No target, nothing set aside."""
        return ExploreState()

    def step(self, ep: EpisodeState, pose: Pose2D) -> Decision:
        """Walk toward the chosen frontier (re-planning when due); a few re-plans if targets turn
        out unreachable; STOP (after a last look) when no frontier is left."""
        sh = self.shared
        st = ep.explore
        for _ in range(4):
            frontiers = self.candidates(ep)
            if not frontiers and any(st.deferred.get(f.id, -1) > ep.steps for f in sh.map.frontiers):
                st.deferred.clear()  # only set-aside frontiers remain: try them again
                frontiers = self.candidates(ep)
            ids = {f.id for f in frontiers}
            if not frontiers:
                return self.give_up(ep, pose, "no frontier left")
            st.since_plan += 1
            key = ("frontier", st.target_id)
            if st.target_id not in ids or st.since_plan >= sh.config.plan_every or sh.follower.wants_field(key):
                self.plan(ep, pose, frontiers)
                if st.target_id is None:
                    continue
            fid = st.target_id
            assert fid is not None
            action, status = sh.follower.step(sh.map.frame, sh.map.navigable, pose)
            if action is not None:
                return Decision(action, f"to frontier {fid}", Mode.EXPLORE)
            # reached but still a frontier (nothing revealed): never again; unreachable on today's
            # map: set aside for a while; stuck: set aside, and never again after repeated failures
            log.debug("frontier %d: %s", fid, status.value)
            if status == NavStatus.UNREACHABLE:
                self.defer(ep, fid)
            elif status == NavStatus.STUCK:
                self.failed(ep, fid)
            else:
                self.blacklist(ep, fid)
            sh.follower.reset()
        return self.give_up(ep, pose, "no reachable frontier")

    def give_up(self, ep: EpisodeState, pose: Pose2D, why: str) -> Decision:
        """STOP for want of frontiers, after one last look around from here (:meth:`Spin.last_look`)
        and the goals dropped earlier (:meth:`revisit`)."""
        look = self.spin.last_look(ep.spin, pose.xy, why)
        if look is not None:
            ep.explore.deferred.clear()
            return look
        back = self.revisit(ep, pose, why)
        if back is not None:
            return back
        return Decision(Action.STOP, why, Mode.STOP)

    def revisit(self, ep: EpisodeState, pose: Pose2D, why: str) -> Decision | None:
        """Make a goal hypothesis (a goal dropped earlier, a detection too rare to confirm) the active
        goal (:meth:`~semnav.perception.goal_point.GoalTracker.reinstate`), its place's verifier votes
        forgotten, and turn toward it (the approach walks there from the next step); None when
        ``revisits`` are used up or no such goal is left.

        Nothing is lost by it: the alternative is a STOP far from any goal. A true target rejected
        by a wrong "no" or a failed first approach, or seen in one frame only, gets a new look, from
        closer.
        """
        sh = self.shared
        if ep.counters.revisits >= sh.config.revisits:
            return None
        p = sh.tracker.reinstate(pose)
        if p is None:
            return None
        ep.counters.revisits += 1
        r = sh.tracker.config.associate_m
        ep.verify.no_votes = [(q, n) for q, n in ep.verify.no_votes if float(np.linalg.norm(q - p)) >= r]
        sh.follower.reset()
        log.debug("%s: back to the goal dropped at %s", why, p)
        bearing = wrap_angle(math.atan2(p[1] - pose.y, p[0] - pose.x) - pose.yaw)
        return Decision(turn_toward(bearing), f"{why}: back to a goal hypothesis", Mode.APPROACH)

    def defer(self, ep: EpisodeState, fid: int) -> None:
        """Set aside a frontier that is unreachable on today's map; the map may open later."""
        st = ep.explore
        st.deferred[fid] = ep.steps + self.shared.config.unreachable_retry_steps
        ep.counters.defers += 1
        if st.target_id == fid:
            st.target_id = None

    def failed(self, ep: EpisodeState, fid: int) -> None:
        """The way to a frontier failed (the controller was stuck, or collisions forced an escape):
        set it aside like an unreachable one, and blacklist it only after ``frontier_failures`` such
        failures (a cluttered doorway often passes on the next try, from another side)."""
        st = ep.explore
        n = st.failures.get(fid, 0) + 1
        st.failures[fid] = n
        if n >= self.shared.config.frontier_failures:
            self.blacklist(ep, fid)
        else:
            self.defer(ep, fid)

    def blacklist(self, ep: EpisodeState, fid: int) -> None:
        """Never again: the frontier was reached without revealing anything, or could not be reached."""
        st = ep.explore
        st.blacklist_ids.add(fid)
        ep.counters.blacklists += 1
        for f in self.shared.map.frontiers:
            if f.id == fid:
                st.blacklist_pts.append(np.array(f.waypoint))
        if st.target_id == fid:
            st.target_id = None

    def candidates(self, ep: EpisodeState) -> list[Any]:
        """The map's frontiers that are neither blacklisted, set aside, nor near a blacklisted waypoint."""
        st = ep.explore
        out = []
        for f in self.shared.map.frontiers:
            if f.id in st.blacklist_ids or st.deferred.get(f.id, -1) > ep.steps:
                continue
            wp = np.array(f.waypoint)
            if any(np.linalg.norm(wp - p) < 0.5 for p in st.blacklist_pts):
                continue
            out.append(f)
        return out

    def plan(self, ep: EpisodeState, pose: Pose2D, frontiers: list[Any]) -> None:
        """One planning step: one grid, one field per frontier; the planner's choice goes to the controller."""
        sh = self.shared
        cfg = sh.config
        st = ep.explore
        frame = sh.map.frame
        ep.counters.plans += 1
        keep = np.zeros(frame.shape, dtype=np.bool_)
        for f in frontiers:
            win, m = frame.disk(f.waypoint, cfg.waypoint_tolerance_m)
            if not win.empty:
                keep[win.slices] |= m
        grid = sh.grid(self.traversable(), keep, pose)
        if cfg.frontier_goal == "connected":
            nav = sh.map.navigable
            goals = [connected_goal(grid, f.waypoint, cfg.waypoint_tolerance_m, nav) for f in frontiers]
        else:
            goals = [goal_disk(grid, f.waypoint, cfg.waypoint_tolerance_m) for f in frontiers]
        dm, fields = frontier_fields(grid, pose.xy, goals)
        for i in dm.dropped:
            log.debug("frontier %d unreachable on the map, deferred", frontiers[i].id)
            self.defer(ep, frontiers[i].id)
        st.since_plan = 0
        if dm.kept.size == 0:
            st.target_id = None
            return
        ids = np.array([f.id for f in frontiers])
        probs = np.array([sh.map.frontier_probability(f) for f in frontiers])
        cands = FrontierCandidates.from_reachable(ids, probs, dm)
        vlfm_rule = cfg.selection.rule == "vlfm"
        try:
            decision = sh.planner.choose(cands, None if vlfm_rule else st.target_id)
        except NoFrontiers:
            st.target_id = None
            return
        chosen = decision.frontier_id
        if vlfm_rule:
            wps = np.array([frontiers[int(i)].waypoint for i in dm.kept], dtype=np.float64).reshape(-1, 2)
            straight = np.hypot(wps[:, 0] - pose.x, wps[:, 1] - pose.y)
            sel = sh.selector.select(ranking(decision.values, decision.lower_is_better), cands.ids,
                                     cands.probabilities, wps, straight, (pose.x, pose.y))
            chosen = sel.frontier_id
            ep.counters.add_cyclic_skips(sel.skipped)
        if chosen != st.target_id:
            sh.follower.reset()
        st.target_id = chosen
        k = int(np.flatnonzero(ids[dm.kept] == chosen)[0])
        sh.follower.set_field(fields[k], ("frontier", chosen))

    def traversable(self) -> NDArray[np.bool_]:
        """(rows, cols) bool free cells, bridged ``bridge_cells`` into navigable unknown cells."""
        sh = self.shared
        free = sh.map.free
        if sh.config.bridge_cells == 0:
            return free
        grown = ndimage.binary_dilation(free, iterations=sh.config.bridge_cells)
        return np.asarray(grown & sh.map.navigable)


__all__ = ["Explore", "ExploreState"]
