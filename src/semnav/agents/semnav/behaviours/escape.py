"""Collisions, and the escape after repeated ones (a quarter turn left, then one step forward).

A MOVE_FORWARD that does not move the agent (less than a fifth of a step) is a collision: the
controller is told (it remembers the failed move) and asked for a fresh field; with
``mark_collisions`` the cells in front are marked as obstacles too. After
``escape_after_collisions`` collisions in a row the agent escapes, and the frontier it was walking
to counts one failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from semnav.agents.semnav.behaviours.explore import Explore
from semnav.agents.semnav.shared import Decision, Shared
from semnav.datatypes import Action, Mode, Pose2D

if TYPE_CHECKING:
    from semnav.agents.semnav.state import EpisodeState


@dataclass
class EscapeState:
    """Per-episode state of :class:`Escape`.

    Attributes:
        plan: the escape's actions still to send.
        streak: collisions in a row.
        collisions: collisions this episode.
    """

    plan: list[Action] = field(default_factory=list)
    streak: int = 0
    collisions: int = 0


class Escape:
    """Collision counting and the escape turn (mode ``escape``)."""

    def __init__(self, shared: Shared, explore: Explore) -> None:
        self.shared = shared
        self.explore = explore

    def new_state(self) -> EscapeState:
        """No collisions, no escape under way."""
        return EscapeState()

    def check_collision(self, st: EscapeState, pose: Pose2D, last_action: Action | None,
                        last_pose: Pose2D | None) -> None:
        """Count a collision if the last MOVE_FORWARD (from ``last_pose``) left the agent at ``pose``."""
        sh = self.shared
        emb = sh.embodiment
        if last_action == Action.MOVE_FORWARD and last_pose is not None:
            if pose.distance_to(last_pose) < 0.2 * emb.forward_step_m:
                st.collisions += 1
                st.streak += 1
                if sh.config.mark_collisions:
                    r = emb.agent_radius_m
                    d = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
                    n = np.array([-d[1], d[0]])
                    pts = [pose.xy + d * (r + 0.1) + n * o for o in np.linspace(-0.12, 0.12, 5)]
                    sh.map.mark_obstacles(np.array(pts))
                sh.follower.note_collision(pose)
                sh.follower.invalidate()
                return
        if last_action == Action.MOVE_FORWARD:
            st.streak = 0

    def step(self, ep: EpisodeState) -> Decision | None:
        """The escape's next action (starting one after a streak of collisions), or None."""
        st = ep.escape
        if st.plan:
            return Decision(st.plan.pop(0), "escaping after collisions", Mode.ESCAPE)
        if st.streak < self.shared.config.escape_after_collisions:
            return None
        st.streak = 0
        quarter = max(1, int(round((math.pi / 2) / self.shared.embodiment.turn_rad)))
        st.plan = [Action.TURN_LEFT] * quarter + [Action.MOVE_FORWARD]
        if ep.mode == Mode.EXPLORE and ep.explore.target_id is not None:
            self.explore.failed(ep, ep.explore.target_id)
        return Decision(st.plan.pop(0), "escape", Mode.ESCAPE)

__all__ = ["Escape", "EscapeState"]
