"""Failure modes of finished episodes, classified from the record alone (pure functions).

The runner stores what this needs in ``EpisodeRecord.extra``:

* ``saw_target_step``: first step at which the agent's info reported ``detections > 0`` or its own
  ``saw_target_step`` (None if it never did). The key is **absent** when the agent never reports ``detections`` at all.
* ``target_in_view_step``: first step at which the simulator saw a target instance in the camera
  image (ground truth; the runner records it), None if never.
* ``collision_steps``: the step numbers (1-based) of blocked moves.
* ``trajectory``: world poses ``[x, y, yaw]``, one per step, the start included.
* ``failure_hint``: the agent's ``extra["failure_hint"]`` on its STOP step (SemNav: ``"no frontier
  left"``, ``"no reachable frontier"``; old records keep it too). ``final_reason``: the ``reason`` of
  its last step record.
* ``final_goal_point``: the agent's goal point on its last step (episode frame, metres) or None;
  the key is **absent** in records written before it existed and for agents without step records.

Rules, first match wins (``near_m`` etc. are the module constants :data:`NEAR_M`,
:data:`WINDOW_STEPS`, :data:`MIN_SPAN_M`, :data:`MAX_WINDOW_COLLISIONS`; no run varies them):

========================  ====================================================================
``success``               STOP inside the success region.
``no_frontier_left``      STOP outside the region because exploration ended: the agent's
                          failure hint (or final reason) says no (reachable) frontier was left
                          (:data:`NO_FRONTIER_REASONS`). Wherever it stood: it did not think it
                          had found the target.
``stopped_too_far``       any other STOP outside the region but within ``near_m`` (geodesic) of it.
``wrong_goal``            STOP farther than ``near_m`` at a goal the agent had detected: it had a
                          goal point on its last step (or, in records without
                          ``final_goal_point``, it had reported seeing the target). A detection
                          of something that is not the target, or a target instance without a
                          success region. (Called ``false_positive`` before.)
``stopped_elsewhere``     any other STOP outside the region (far, no goal, no frontier hint).
``stuck``                 ran out of steps, and over the last ``window_steps`` steps either the
                          positions span less than ``min_span_m`` (bounding-box diagonal) or at
                          least ``max_window_collisions`` moves were blocked.
``timeout_after_seeing``  ran out of steps after seeing the target: the agent reported it, or
                          (for agents that report no detections) it was in view.
``never_saw_target``      ran out of steps without that.
``error``                 the episode crashed (an error record).
========================  ====================================================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from semnav.outcomes.metrics import EpisodeRecord

FAILURE_MODES: tuple[str, ...] = (
    "success",
    "no_frontier_left",
    "stopped_too_far",
    "wrong_goal",
    "stopped_elsewhere",
    "stuck",
    "timeout_after_seeing",
    "never_saw_target",
    "error",
)
"""Every outcome :func:`classify` can return, in table order."""

NO_FRONTIER_REASONS: tuple[str, ...] = ("no frontier left", "no reachable frontier")
"""Stop reasons (case-insensitive prefixes) meaning the agent ended its exploration."""


NEAR_M = 2.0
"""A STOP within this geodesic distance (metres) of the success region is "too far"."""

WINDOW_STEPS = 50
"""The final window (steps) looked at for "stuck"."""

MIN_SPAN_M = 1.0
""""stuck" if the final window's positions span less than this (metres, bounding-box diagonal)."""

MAX_WINDOW_COLLISIONS = 15
""""stuck" if at least this many moves in the final window were blocked."""


def saw_target(extra: Mapping[str, Any]) -> bool | None:
    """Whether the agent reported seeing the target; None if it reports no detections."""
    if "saw_target_step" not in extra:
        return None
    return extra["saw_target_step"] is not None


def gave_up_exploring(extra: Mapping[str, Any]) -> bool:
    """Whether the agent's STOP came from running out of frontiers (see :data:`NO_FRONTIER_REASONS`).

    >>> gave_up_exploring({"failure_hint": "no reachable frontier"}), gave_up_exploring({"final_reason": "goal"})
    (True, False)
    """
    for key in ("failure_hint", "final_reason"):
        text = str(extra.get(key) or "").strip().lower()
        if text and any(text.startswith(r) for r in NO_FRONTIER_REASONS):
            return True
    return False


def stopped_at_goal(extra: Mapping[str, Any]) -> bool:
    """Whether the agent stopped holding a goal point of its own (older records: it saw the target)."""
    if "final_goal_point" in extra:
        return extra["final_goal_point"] is not None
    return bool(saw_target(extra))


def stop_cause(extra: Mapping[str, Any]) -> str:
    """The agent's own words for how the episode ended: its failure hint, else its final reason, else ''."""
    return str(extra.get("failure_hint") or extra.get("final_reason") or "")


def is_stuck(rec: EpisodeRecord, max_window_collisions: int = MAX_WINDOW_COLLISIONS) -> bool:
    """Whether the end of the episode shows little displacement or many blocked moves.

    Over the last :data:`WINDOW_STEPS` steps: at least ``max_window_collisions`` blocked moves, or
    positions spanning less than :data:`MIN_SPAN_M`.
    """
    extra = rec.extra or {}
    w = WINDOW_STEPS
    hits = extra.get("collision_steps") or []
    if sum(1 for s in hits if s > rec.steps - w) >= max_window_collisions:
        return True
    traj = extra.get("trajectory") or []
    if len(traj) >= w + 1:
        xy = np.asarray(traj, dtype=np.float64)[-(w + 1):, :2]
        span = float(np.hypot(*np.ptp(xy, axis=0)))
        return span < MIN_SPAN_M
    return False


def classify(rec: EpisodeRecord, near_m: float = NEAR_M) -> str:
    """The outcome of one episode, one of :data:`FAILURE_MODES` (see the module docstring).

    ``near_m``: metres, the "too far" radius (the reports use :data:`NEAR_M`).

    >>> r = EpisodeRecord("e", "h", "bed", "a", 4.0, 3.0, 1.5, False, True, 20, 0)
    >>> classify(r)
    'stopped_too_far'
    """
    if rec.success:
        return "success"
    extra = rec.extra or {}
    saw = saw_target(extra)
    if rec.stopped:
        if gave_up_exploring(extra):
            return "no_frontier_left"
        d = rec.distance_to_goal
        if math.isfinite(d) and d <= near_m:
            return "stopped_too_far"
        if stopped_at_goal(extra):
            return "wrong_goal"
        return "stopped_elsewhere"
    if is_stuck(rec):
        return "stuck"
    seen = saw if saw is not None else extra.get("target_in_view_step") is not None
    return "timeout_after_seeing" if seen else "never_saw_target"


def classify_row(row: Mapping[str, Any]) -> str:
    """:func:`classify` for a record dict as read from ``episodes.jsonl`` (error records too)."""
    if "error" in row:
        return "error"
    return classify(EpisodeRecord.from_json(row))


__all__ = ["FAILURE_MODES", "MAX_WINDOW_COLLISIONS", "MIN_SPAN_M", "NEAR_M", "NO_FRONTIER_REASONS", "WINDOW_STEPS",
           "classify", "classify_row", "gave_up_exploring",
           "is_stuck", "saw_target", "stop_cause", "stopped_at_goal"]
