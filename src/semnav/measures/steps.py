"""Per-step statistics an episode record's ``extra`` keeps (failure analysis and pictures).

* :class:`CollisionSteps`: ``collision_steps`` (1-based step numbers of blocked moves) and
  ``max_collision_streak``;
* :class:`TargetInView`: ``target_in_view_step``, the first step whose image shows at least
  :data:`VIEW_MIN_FRACTION` of its pixels on an instance of the target within the camera's depth
  range (simulator truth; None if never);
* :class:`SawTarget`: ``saw_target_step``, the first step at which the agent's record had
  ``detections > 0`` or named its own ``saw_target_step`` (a detection the verifier rejected at once
  counts; None if never; absent for an agent without a detector, ``detections`` None);
* :class:`Modes`: ``modes`` (steps per :class:`~semnav.datatypes.Mode`), ``final_mode``,
  ``final_reason`` and ``final_goal_point`` (episode frame, metres, rounded to mm; or None);
* :class:`FailureHint`: ``failure_hint``, the last ``extra["failure_hint"]`` the agent gave;
* :class:`AgentCounters`: ``agent_counters``, the integer values of the last record's ``extra``;
* :class:`AgentMaps`: ``agent_map``, snapshots of the agent's map at the last change of mode to
  approach and at its last step with a map (:mod:`semnav.outcomes.agent_map`);
* :class:`RecordedUsage`: ``vlm_usage``, the last ``vlm_usage`` of the agent's records.

An agent's record of the action taken on the observation of step ``s`` arrives with the facts of
step ``s + 1``; the statistics of records use ``s``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Mode, StepRecord
from semnav.measures.base import EpisodeStart, Measure, StepFacts
from semnav.outcomes.agent_map import AGENT_MAP_KEY, LAYER_NAMES, encode_snapshot

VIEW_MIN_FRACTION = 1e-3
"""Fraction of the image a target must cover to count as in view (at least one pixel)."""


def map_snapshot(step: int, rec: StepRecord) -> dict[str, Any] | None:
    """The compact snapshot (:func:`~semnav.outcomes.agent_map.encode_snapshot`) of a step record's map.

    Returns None when the record carries no map, or none of its bool layers of
    :data:`~semnav.outcomes.agent_map.LAYER_NAMES` has the frame's shape (a
    :class:`~semnav.mapping.episode_map.MapSnapshot` has ``explored`` and ``obstacles``, ``navigable`` and
    ``visited`` when kept).
    """
    amap = rec.map
    if amap is None:
        return None
    frame = amap.frame
    shape = (int(frame.rows), int(frame.cols))
    by_name = {"explored": amap.explored, "obstacles": amap.obstacles, "navigable": amap.navigable,
               "visited": amap.visited}
    layers = {}
    for name in LAYER_NAMES:
        a = by_name[name]
        if a is not None:
            a = np.asarray(a)
            if a.shape == shape and a.dtype == np.bool_:
                layers[name] = a
    if not layers:
        return None
    return encode_snapshot(step, Mode(rec.mode).value, rec.reason, frame.res, frame.row0, frame.col0, layers,
                           rec.frontiers, rec.chosen_frontier, rec.goal_point, rec.goal_confirmed, rec.path)


class CollisionSteps:
    """``collision_steps`` and ``max_collision_streak`` (consecutive blocked moves)."""

    def __init__(self) -> None:
        self.steps: list[int] = []
        self.streak = 0
        self.max_streak = 0

    def reset(self, episode: EpisodeStart) -> None:
        self.steps, self.streak, self.max_streak = [], 0, 0

    def update(self, facts: StepFacts) -> None:
        if facts.collided:
            self.steps.append(facts.step)
            self.streak += 1
            self.max_streak = max(self.max_streak, self.streak)
        else:
            self.streak = 0

    def result(self) -> Mapping[str, Any]:
        return {"collision_steps": self.steps, "max_collision_streak": self.max_streak}


class TargetInView:
    """``target_in_view_step``, from the simulator's label frames.

    Args:
        max_depth: metres; target pixels farther than this do not count (the camera's depth range).
    """

    def __init__(self, max_depth: float) -> None:
        self.max_depth = max_depth
        self.sem_id = -10
        self.step: int | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self.sem_id = SEMANTIC_ID.get(episode.spec.object_category, -10)
        self.step = None

    def update(self, facts: StepFacts) -> None:
        labels = facts.labels
        if self.step is not None or labels is None:
            return
        sem = labels.semantic
        hit = sem == self.sem_id
        if labels.depth_m is not None:
            hit &= labels.depth_m <= self.max_depth
        if int(np.count_nonzero(hit)) >= max(1, int(VIEW_MIN_FRACTION * sem.size)):
            self.step = facts.step

    def result(self) -> Mapping[str, Any]:
        return {"target_in_view_step": self.step}


class SawTarget:
    """``saw_target_step``, reported only for an agent whose records count detections."""

    def __init__(self) -> None:
        self.step: int | None = None
        self.reports = False

    def reset(self, episode: EpisodeStart) -> None:
        self.step, self.reports = None, False

    def update(self, facts: StepFacts) -> None:
        rec = facts.record
        if rec is None or rec.detections is None:
            return
        self.reports = True
        # the tracked goal's detections, or the agent's own first detection: a goal the verifier
        # rejected in the step it was confirmed leaves detections at 0, yet it was seen
        if self.step is None and (rec.detections > 0 or rec.saw_target_step is not None):
            self.step = facts.step - 1

    def result(self) -> Mapping[str, Any]:
        return {"saw_target_step": self.step} if self.reports else {}


class Modes:
    """``modes``, ``final_mode``, ``final_reason`` and ``final_goal_point`` (when the agent acted)."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.final_mode: str | None = None
        self.final_reason: str | None = None
        self.final_goal: list[float] | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self.counts, self.final_mode, self.final_reason, self.final_goal = {}, None, None, None

    def update(self, facts: StepFacts) -> None:
        rec = facts.record
        if rec is None:
            return
        mode = Mode(rec.mode).value
        self.counts[mode] = self.counts.get(mode, 0) + 1
        self.final_mode = mode
        self.final_reason = rec.reason
        self.final_goal = None if rec.goal_point is None else [float(rec.goal_point[0]), float(rec.goal_point[1])]

    def result(self) -> Mapping[str, Any]:
        if not self.counts:
            return {}
        return {"modes": self.counts, "final_mode": self.final_mode, "final_reason": self.final_reason,
                "final_goal_point": None if self.final_goal is None else [round(v, 3) for v in self.final_goal]}


class FailureHint:
    """``failure_hint``: the last non-empty ``extra["failure_hint"]`` of the agent's records."""

    def __init__(self) -> None:
        self.hint: str | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self.hint = None

    def update(self, facts: StepFacts) -> None:
        hint = None if facts.record is None else facts.record.extra.get("failure_hint")
        if hint:
            self.hint = str(hint)

    def result(self) -> Mapping[str, Any]:
        return {} if self.hint is None else {"failure_hint": self.hint}


class AgentCounters:
    """``agent_counters``: the integer (not bool) values of the last record's ``extra`` that had any."""

    def __init__(self) -> None:
        self.counters: dict[str, int] = {}

    def reset(self, episode: EpisodeStart) -> None:
        self.counters = {}

    def update(self, facts: StepFacts) -> None:
        if facts.record is None:
            return
        counters = {k: int(v) for k, v in facts.record.extra.items()
                    if isinstance(v, (int, np.integer)) and not isinstance(v, bool)}
        if counters:
            self.counters = counters

    def result(self) -> Mapping[str, Any]:
        return {"agent_counters": self.counters} if self.counters else {}


class AgentMaps:
    """``agent_map``: the map at the last switch to approach and at the last step with a map."""

    def __init__(self) -> None:
        self.approach: dict[str, Any] | None = None
        self.last_step = 0
        self.last_record: StepRecord | None = None
        self._mode: str | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self.approach, self.last_step, self.last_record, self._mode = None, 0, None, None

    def update(self, facts: StepFacts) -> None:
        rec = facts.record
        if rec is None:
            return
        step, mode = facts.step - 1, Mode(rec.mode).value
        if mode == Mode.APPROACH.value and self._mode != mode and rec.map is not None:
            self.approach = map_snapshot(step, rec)
        self._mode = mode
        if rec.map is not None:
            self.last_step, self.last_record = step, rec

    def result(self) -> Mapping[str, Any]:
        maps: dict[str, Any] = {}
        if self.approach is not None:
            maps["approach"] = self.approach
        if self.last_record is not None:
            final = map_snapshot(self.last_step, self.last_record)
            if final is not None:
                maps["final"] = final
        return {AGENT_MAP_KEY: maps} if maps else {}


def usage_counts(x: Mapping[str, Any] | None) -> dict[str, int] | None:
    """Integer counters of a usage mapping (non-numbers dropped), or None."""
    if x is None:
        return None
    return {str(k): int(v) for k, v in x.items() if isinstance(v, (int, float, np.integer))}


class RecordedUsage:
    """``vlm_usage``: the last ``vlm_usage`` of the agent's records, taken as this episode's counts."""

    def __init__(self) -> None:
        self.usage: dict[str, int] | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self.usage = None

    def update(self, facts: StepFacts) -> None:
        u = None if facts.record is None else usage_counts(facts.record.vlm_usage)
        if u is not None:
            self.usage = u

    def result(self) -> Mapping[str, Any]:
        return {} if self.usage is None else {"vlm_usage": self.usage}


def step_measures(max_depth: float) -> list[Measure]:
    """The statistics of a record's ``extra``, in the order of its keys (usage left out).

    Args:
        max_depth: the camera's depth range in metres (:class:`TargetInView`).
    """
    return [CollisionSteps(), TargetInView(max_depth), SawTarget(), Modes(), FailureHint(), AgentCounters(),
            AgentMaps()]


__all__ = ["VIEW_MIN_FRACTION", "AgentCounters", "AgentMaps", "CollisionSteps", "FailureHint", "Modes",
           "RecordedUsage", "SawTarget", "TargetInView", "map_snapshot", "step_measures", "usage_counts"]
