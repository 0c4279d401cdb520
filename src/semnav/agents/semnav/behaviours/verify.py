"""The verifier's second look at a goal: when it is first confirmed, and again before STOP.

The question is about this frame's detection of the goal (nothing is asked without one). Answers
are votes about the goal's place (within the tracker's ``associate_m``): the goal is rejected while
its place has more "no" than "yes" answers, and the place banned for the episode once the "no"
answers lead by ``verify_bans_after``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from semnav.agents.semnav.shared import Decision, Shared
from semnav.datatypes import Action, Mode

if TYPE_CHECKING:
    from semnav.agents.semnav.state import EpisodeState

log = logging.getLogger(__name__)


@dataclass
class VerifyState:
    """Per-episode state of :class:`Verify`.

    Attributes:
        verified: tracker goal ids the verifier said yes (or nothing) about.
        no_votes: (place, "no" minus "yes" answers about it); places are (2,) episode-frame metres.
        frame_dets: this frame's (goal point, detection) pairs.
        frame: this frame's rgb and labels (None before the first frame).
    """

    verified: set[int] = field(default_factory=set)
    no_votes: list[tuple[NDArray[np.float64], int]] = field(default_factory=list)
    frame_dets: list[tuple[NDArray[np.float64], Any]] = field(default_factory=list)
    frame: tuple[NDArray[np.uint8], Any] | None = None


class Verify:
    """Asks the verifier about the active goal (see module docstring)."""

    def __init__(self, shared: Shared) -> None:
        self.shared = shared

    def new_state(self) -> VerifyState:
        """Nothing verified, no votes, no frame."""
        return VerifyState()

    def check(self, ep: EpisodeState) -> bool:
        """Ask about the active goal's detection in this frame; False: the goal was rejected (or
        banned), because the "no" answers about its place now outnumber the "yes" ones."""
        sh = self.shared
        st = ep.verify
        tracker = sh.tracker
        goal, goal_id = tracker.point, tracker.goal_id
        if goal is None or goal_id is None or not sh.verifier.asks or st.frame is None:
            return True
        near = [(float(np.linalg.norm(p - goal)), i) for i, (p, _) in enumerate(st.frame_dets)]
        near = [x for x in near if x[0] <= tracker.config.associate_m]
        if not near:
            return True
        det = st.frame_dets[min(near)[1]][1]
        rgb, labels = st.frame
        ep.counters.verify_calls += 1
        answer = sh.verifier.verify(rgb, det.box, ep.target, labels)
        if answer is None:
            st.verified.add(goal_id)
            return True
        k = self._vote(st, goal, -1 if answer else 1)
        if st.no_votes[k][1] <= 0:  # yes, or no after as many yes about the place: kept
            st.verified.add(goal_id)
            return True
        ep.counters.verify_rejects += 1
        if st.no_votes[k][1] >= sh.config.verify_bans_after:
            ep.counters.verify_bans += 1
            log.debug("goal %s: the verifier said no again; banned", goal)
            tracker.ban()
        else:
            log.debug("goal %s: the verifier said no; rejected", goal)
            tracker.reject()
        sh.follower.reset()
        return False

    def _vote(self, st: VerifyState, goal: NDArray[np.float64], vote: int) -> int:
        """Add ``vote`` to the place of ``goal`` (a new place if none is near); its index."""
        radius = self.shared.tracker.config.associate_m
        for k, (place, n) in enumerate(st.no_votes):
            if float(np.linalg.norm(place - goal)) < radius:
                st.no_votes[k] = (place, n + vote)
                return k
        st.no_votes.append((goal.copy(), vote))
        return len(st.no_votes) - 1

    def stop(self, ep: EpisodeState, why: str) -> Decision | None:
        """STOP, after the verifier's second look (None: it said no, the goal is gone)."""
        ep.verify.verified.discard(self.shared.tracker.goal_id or -1)
        if not self.check(ep):
            return None
        return Decision(Action.STOP, why, Mode.STOP)


__all__ = ["Verify", "VerifyState"]
