"""Failure modes of hand-made records, one per rule, and the rule order."""

from __future__ import annotations

import math

import pytest

from semnav.outcomes.failures import (
    FAILURE_MODES,
    classify,
    classify_row,
    is_stuck,
    stop_cause,
)
from semnav.outcomes.metrics import EpisodeRecord


def rec(success: bool = False, stopped: bool = True, d: float = 5.0, steps: int = 100, **extra) -> EpisodeRecord:
    return EpisodeRecord("e", "h", "bed", "a", 6.0, 8.0, d, success, stopped, steps, 0, extra)


def moving(n: int) -> list[list[float]]:
    """n + 1 poses walking 0.25 m per step along +x."""
    return [[0.25 * i, 0.0, 0.0] for i in range(n + 1)]


def test_success_and_stops() -> None:
    assert classify(rec(success=True, d=0.0)) == "success"
    assert classify(rec(d=1.9)) == "stopped_too_far"
    assert classify(rec(d=2.0)) == "stopped_too_far"  # within near_m, inclusive
    # records without final_goal_point (older runs): having seen the target stands for "stopped at a goal"
    assert classify(rec(d=2.5, saw_target_step=40)) == "wrong_goal"
    assert classify(rec(d=2.5, saw_target_step=None)) == "stopped_elsewhere"  # reported, never saw
    assert classify(rec(d=2.5)) == "stopped_elsewhere"  # agent reports no detections
    assert classify(rec(d=math.inf, saw_target_step=3)) == "wrong_goal"
    # near wins over "saw": a stop 1 m short after seeing is "too far", not a false positive
    assert classify(rec(d=1.0, saw_target_step=3)) == "stopped_too_far"
    assert classify(rec(d=2.5, saw_target_step=3), near_m=3.0) == "stopped_too_far"


def test_no_frontier_left_is_told_apart_from_a_wrong_goal() -> None:
    # SemNav's two "exploration ended" hints, whatever else the record says
    for hint in ("no frontier left", "no reachable frontier"):
        assert classify(rec(d=6.0, failure_hint=hint, final_reason=hint, final_goal_point=None)) == "no_frontier_left"
        # it had seen the target once and still gave up exploring: not a wrong goal (was "false_positive")
        assert classify(rec(d=6.0, failure_hint=hint, saw_target_step=12)) == "no_frontier_left"
        # a give-up 1 m from the region is still a give-up, not a stop "too far" at the target
        assert classify(rec(d=1.0, failure_hint=hint)) == "no_frontier_left"
        # an old record without the hint but with the reason
        assert classify(rec(d=6.0, final_reason=hint.upper())) == "no_frontier_left"
    # stopped at its own goal point, far from the region: the goal was not the target
    goal = [3.0, -1.5]
    assert classify(rec(d=6.0, final_goal_point=goal, final_reason="goal within stop radius and in view",
                        saw_target_step=30)) == "wrong_goal"
    # the same stop next to the region is "too far", as before
    assert classify(rec(d=1.5, final_goal_point=goal, saw_target_step=30)) == "stopped_too_far"
    # final_goal_point decides over "saw" when the record has it: no goal at the stop, no wrong goal
    assert classify(rec(d=6.0, final_goal_point=None, saw_target_step=30, final_reason="stopped")) == "stopped_elsewhere"
    # another agent's hint (the oracle's) is neither
    assert classify(rec(d=6.0, failure_hint="oracle found no path")) == "stopped_elsewhere"
    # a success never becomes a failure mode, whatever the hint
    assert classify(rec(success=True, d=0.0, failure_hint="no frontier left")) == "success"
    # timeouts are judged as timeouts even if the last reason named frontiers
    assert classify(rec(stopped=False, steps=500, trajectory=moving(500), final_reason="no frontier left",
                        saw_target_step=None)) == "never_saw_target"


def test_stop_cause_prefers_the_hint() -> None:
    assert stop_cause({"failure_hint": "no frontier left", "final_reason": "x"}) == "no frontier left"
    assert stop_cause({"final_reason": "goal within stop radius and in view"}) == "goal within stop radius and in view"
    assert stop_cause({}) == ""


def test_timeouts() -> None:
    walk = moving(500)
    assert classify(rec(stopped=False, steps=500, trajectory=walk, saw_target_step=200)) == "timeout_after_seeing"
    assert classify(rec(stopped=False, steps=500, trajectory=walk, saw_target_step=None)) == "never_saw_target"
    # an agent that reports no detections: the simulator's "in view" decides
    assert classify(rec(stopped=False, steps=500, trajectory=walk, target_in_view_step=7)) == "timeout_after_seeing"
    assert classify(rec(stopped=False, steps=500, trajectory=walk, target_in_view_step=None)) == "never_saw_target"
    # an agent that reports detections but never detected: in view alone does not count
    assert classify(rec(stopped=False, steps=500, trajectory=walk, saw_target_step=None,
                        target_in_view_step=7)) == "never_saw_target"


def test_stuck_by_span_and_by_collisions() -> None:
    # walked, then 50 turns in place: the last 50 steps span 0 m
    traj = moving(450) + [[112.5, 0.0, 0.1 * k] for k in range(50)]
    assert len(traj) == 501
    r = rec(stopped=False, steps=500, trajectory=traj, saw_target_step=10)
    assert is_stuck(r) and classify(r) == "stuck"
    # oscillating inside 0.9 m for the last 50 steps is still stuck (span < 1 m) ...
    osc = moving(450) + [[112.5 + 0.3 * (k % 4 == 1) + 0.6 * (k % 4 == 2), 0.0, 0.0] for k in range(50)]
    assert classify(rec(stopped=False, steps=500, trajectory=osc)) == "stuck"
    # ... but walking 12.5 m in them is not
    assert not is_stuck(rec(stopped=False, steps=500, trajectory=moving(500)))
    # many blocked moves in the final window; an equal number earlier does not count
    late = list(range(470, 501, 2))  # 16 hits in steps (450, 500]
    assert classify(rec(stopped=False, steps=500, trajectory=moving(500), collision_steps=late)) == "stuck"
    early = list(range(10, 42, 2))
    assert classify(rec(stopped=False, steps=500, trajectory=moving(500), collision_steps=early)) == "never_saw_target"
    assert not is_stuck(rec(stopped=False, steps=500, collision_steps=late), max_window_collisions=17)
    # a stop is never "stuck", whatever the end looked like
    assert classify(rec(stopped=True, d=9.0, trajectory=traj)) == "stopped_elsewhere"


def test_rows_and_errors() -> None:
    assert classify_row({"episode_id": "e", "agent": "a", "error": "boom"}) == "error"
    assert classify_row(rec(d=1.0).to_json()) == "stopped_too_far"
    assert set(FAILURE_MODES) == {"success", "no_frontier_left", "stopped_too_far", "wrong_goal", "stopped_elsewhere",
                                  "stuck", "timeout_after_seeing", "never_saw_target", "error"}
    assert classify_row(rec(d=4.0, failure_hint="no frontier left").to_json()) == "no_frontier_left"


@pytest.mark.parametrize("n", [10, 49])
def test_short_trajectories_are_not_judged_by_span(n: int) -> None:
    assert not is_stuck(rec(stopped=False, steps=n, trajectory=[[0.0, 0.0, 0.0]] * (n + 1)))
