"""The SemNav agent's per-episode state: one :class:`EpisodeState`, made at ``reset``, and its counters."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from semnav.agents.semnav.behaviours.approach import ApproachState
from semnav.agents.semnav.behaviours.escape import EscapeState
from semnav.agents.semnav.behaviours.explore import ExploreState
from semnav.agents.semnav.behaviours.spin import SpinState
from semnav.agents.semnav.behaviours.verify import VerifyState
from semnav.datatypes import Action, Detection, Mode, Pose2D


@dataclass
class Counters:
    """What the agent did this episode (``agent_counters`` in records, in this order).

    Attributes:
        plans: planner runs.
        defers: frontiers set aside (unreachable on the map, or a failed way).
        blacklists: frontiers given up for the episode.
        score_calls: frames sent to the scorer.
        scores_late: answers fused at a later step than they were asked at.
        scores_fused: answers fused into the value map (on time or late) ...
        scores_fallback: ... and those among them that were the scorer's fallback, no answer
            (:class:`~semnav.datatypes.Fallback`).
        scores_out: frames sent whose answer is not fused yet; in the last step's record, those still
            out when the episode ended (their answers, if they ever come, are not used).
        score_skips_busy: frames the rule would have sent but did not, because ``max_in_flight``
            calls were out (background scoring).
        verify_calls: questions to the verifier.
        verify_rejects: goals the verifier's answers rejected ...
        verify_bans: ... and those among them whose place was banned.
        revisits: goals dropped earlier and gone back to with no frontier left (``agent.revisits``).
        cyclic_skips: frontiers the acyclic enforcer skipped (None: not counted, the selection rule
            is not ``vlfm``).
        stale_frames: late frames left out of the map and the detector (``skip_stale_frames``); in the
            record only when there was one.
    """

    plans: int = 0
    defers: int = 0
    blacklists: int = 0
    score_calls: int = 0
    scores_late: int = 0
    scores_fused: int = 0
    scores_fallback: int = 0
    scores_out: int = 0
    score_skips_busy: int = 0
    verify_calls: int = 0
    verify_rejects: int = 0
    verify_bans: int = 0
    revisits: int = 0
    cyclic_skips: int | None = None
    stale_frames: int = 0

    def add_cyclic_skips(self, n: int) -> None:
        """Count ``n`` more skips of the acyclic enforcer (counted from 0 if not counted yet)."""
        self.cyclic_skips = (self.cyclic_skips or 0) + n

    def as_dict(self) -> dict[str, int]:
        """The counters in field order; ``cyclic_skips`` only when counted."""
        out = dataclasses.asdict(self)
        if out["cyclic_skips"] is None:
            del out["cyclic_skips"]
        if not out["stale_frames"]:
            del out["stale_frames"]
        return out


@dataclass
class EpisodeState:
    """Everything the agent knows about the episode under way (replaced whole at ``reset``).

    Attributes:
        target: the category looked for.
        counters: what the agent did so far.
        spin, escape, explore, approach, verify: each behaviour's own state.
        steps: steps taken so far (the step being decided, during ``act``).
        mode: the mode of the last step (before the first: ``spin``).
        last_action: the last action sent (None before the first).
        last_pose: the pose the last action was sent from.
        asked_at: the camera pose of the last frame sent to the scorer.
        saw_target_step: the first step with a goal point from a detection.
        frame_detections: the detector's detections of the target in the last image (its pixels).
    """

    target: str
    counters: Counters
    spin: SpinState
    escape: EscapeState
    explore: ExploreState
    approach: ApproachState
    verify: VerifyState
    steps: int = 0
    mode: Mode = Mode.SPIN
    last_action: Action | None = None
    last_pose: Pose2D | None = None
    asked_at: Pose2D | None = None
    saw_target_step: int | None = None
    frame_detections: tuple[Detection, ...] = ()


__all__ = ["Counters", "EpisodeState"]
