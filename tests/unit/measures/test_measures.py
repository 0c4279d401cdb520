"""Each measure on tiny hand-made episodes: values worked out by hand, including the ones easy to get wrong."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Action, LabelFrames, Mode, Pose2D, StepRecord
from semnav.measures.base import EpisodeStart, MeasureSet, StepFacts
from semnav.measures.navigation import SPL, Collisions, DistanceToGoal, PathLength, SoftSPL, Success
from semnav.measures.steps import (
    AgentCounters,
    CollisionSteps,
    FailureHint,
    Modes,
    RecordedUsage,
    SawTarget,
    TargetInView,
    step_measures,
)
from semnav.outcomes.metrics import EpisodeRecord, soft_spl, spl
from semnav.sim.episodes import EpisodeSpec

SPEC = EpisodeSpec("e", "h", (0.0, 0.0), 0.0, "bed", 4.0)


class LineGoal:
    """A goal at x = 4 on a straight corridor: distance |4 - x| metres, success within 0.5 m of it."""

    def distance_at(self, xy: np.ndarray) -> float:
        return abs(4.0 - float(xy[0]))

    def is_success(self, xy: np.ndarray) -> bool:
        return self.distance_at(xy) <= 0.5


def at(x: float) -> Pose2D:
    return Pose2D(x, 0.0, 0.0)


def walk(measures: list, steps: list[StepFacts], goal: LineGoal | None = LineGoal()) -> MeasureSet:
    ms = MeasureSet(measures)
    ms.reset(EpisodeStart(SPEC, goal))
    ms.update(StepFacts(0, at(0.0)))
    for f in steps:
        ms.update(f)
    return ms


def forward(step: int, x: float, moved: float = 1.0, collided: bool = False, stopped: bool = False) -> StepFacts:
    return StepFacts(step, at(x), Action.STOP if stopped else Action.MOVE_FORWARD, collided, moved, stopped)


def test_collisions_count_and_streaks() -> None:
    pattern = [False, True, True, False, True, True, True, False]
    facts = [forward(i + 1, 0.0, 0.0, c) for i, c in enumerate(pattern)]
    c, s = Collisions(), CollisionSteps()
    walk([c, s], facts)
    assert c.result() == {"collisions": 5}
    assert s.result() == {"collision_steps": [2, 3, 5, 6, 7], "max_collision_streak": 3}


def test_collision_streak_of_a_run_that_ends_blocked() -> None:
    s = CollisionSteps()
    walk([s], [forward(1, 0.0, 0.0, True), forward(2, 0.0, 0.0, True)])
    assert s.result() == {"collision_steps": [1, 2], "max_collision_streak": 2}


def test_path_length_distance_and_success_of_a_known_path() -> None:
    """Walk 1 m, turn, walk back 1 m, then 4 m to x = 4 and stop: p = 6 m, d_T = 0, l = 4 m."""
    p, d, ok = PathLength(), DistanceToGoal(), Success()
    spl_m, soft = SPL(ok, p), SoftSPL(d, p)
    facts = [forward(1, 1.0), StepFacts(2, at(1.0), Action.TURN_LEFT), forward(3, 0.0),
             forward(4, 1.0), forward(5, 2.0), forward(6, 3.0), forward(7, 4.0)]
    ms = walk([p, d, ok, spl_m, soft], facts)
    assert ok.value is False  # on the region, but not stopped
    ms.update(forward(8, 4.0, 0.0, stopped=True))
    assert ms.result() == {"path_length": 6.0, "distance_to_goal": 0.0, "success": True,
                           "spl": pytest.approx(4.0 / 6.0), "soft_spl": pytest.approx(4.0 / 6.0)}
    # the same numbers as the record formulas of outcomes.metrics
    rec = EpisodeRecord("e", "h", "bed", "a", 4.0, 6.0, 0.0, True, True, 8, 0)
    assert spl_m.value == spl(rec) and soft.value == soft_spl(rec)


def test_stop_short_of_the_region_fails_and_soft_spl_counts_progress() -> None:
    """Stop at x = 3 after 5 m walked: 1 m short (outside the 0.5 m region), SoftSPL (1 - 1/4) * 4/5 = 0.6."""
    p, d, ok = PathLength(), DistanceToGoal(), Success()
    facts = [forward(1, 1.0), forward(2, 2.0), forward(3, 1.0), forward(4, 2.0), forward(5, 3.0),
             forward(6, 3.0, 0.0, stopped=True)]
    walk([p, d, ok, SPL(ok, p), s := SoftSPL(d, p)], facts)
    assert ok.value is False and d.value == 1.0 and p.value == 5.0
    assert s.value == pytest.approx(0.6)
    assert SPL(ok, p).result() == {"spl": 0.0}


def test_spl_when_the_path_is_shorter_than_the_geodesic() -> None:
    """p < l (the start was already near the region): SPL is l / max(p, l) = 1."""
    p, ok = PathLength(), Success()
    m = SPL(ok, p)
    walk([p, ok, m], [forward(1, 3.5, 3.5), forward(2, 3.5, 0.0, stopped=True)])
    assert ok.value is True and m.value == 1.0


def test_without_a_goal_distance_is_infinite_and_nothing_succeeds() -> None:
    d, ok = DistanceToGoal(), Success()
    walk([d, ok], [forward(1, 4.0, stopped=True)], goal=None)
    assert d.value == math.inf and ok.value is False


def test_reset_forgets_the_last_episode() -> None:
    c, p, s = Collisions(), PathLength(), CollisionSteps()
    ms = walk([c, p, s], [forward(1, 0.0, 0.0, True), forward(2, 1.0)])
    ms.reset(EpisodeStart(SPEC, LineGoal()))
    assert ms.result() == {"collisions": 0, "path_length": 0.0, "collision_steps": [], "max_collision_streak": 0}


def labels(n_target: int, depth_m: float, side: int = 10) -> LabelFrames:
    sem = np.full((side, side), -1, np.int32)
    sem.flat[:n_target] = SEMANTIC_ID["bed"]
    z = np.zeros((side, side), np.int32)
    return LabelFrames(sem, z, z, (), np.full((side, side), depth_m, np.float32))


def test_target_in_view_needs_a_pixel_within_the_depth_range() -> None:
    m = TargetInView(max_depth=5.0)
    walk([m], [StepFacts(1, at(0.0), labels=labels(30, 6.0)),  # beyond the camera's range
               StepFacts(2, at(0.0), labels=labels(0, 1.0)),  # nothing of the target
               StepFacts(3, at(0.0), labels=labels(1, 2.0)),  # one pixel is enough on a 10 x 10 image
               StepFacts(4, at(0.0), labels=labels(50, 2.0))])
    assert m.result() == {"target_in_view_step": 3}


def test_target_in_view_on_a_large_image_needs_a_thousandth() -> None:
    m = TargetInView(max_depth=5.0)
    walk([m], [StepFacts(1, at(0.0), labels=labels(9, 1.0, side=100)),  # 9 < 10 pixels of 10 000
               StepFacts(2, at(0.0), labels=labels(10, 1.0, side=100))])
    assert m.step == 2


def rec(mode: Mode = Mode.EXPLORE, detections: int | None = None, **extra: object) -> StepRecord:
    return StepRecord(mode, "r", detections=detections, extra=extra)


def agent_step(step: int, r: StepRecord) -> StepFacts:
    """The facts of step ``step`` carry the record of the action taken at step ``step - 1``."""
    return StepFacts(step, at(0.0), Action.TURN_LEFT, record=r)


def test_saw_target_uses_the_step_of_the_observation_acted_on() -> None:
    m = SawTarget()
    walk([m], [agent_step(1, rec(detections=0)), agent_step(2, rec(detections=0)), agent_step(3, rec(detections=2))])
    assert m.result() == {"saw_target_step": 2}


def test_saw_target_counts_a_detection_the_agent_dropped_at_once() -> None:
    m = SawTarget()  # the verifier rejected the goal in the step it was confirmed: no tracked detection
    dropped = StepRecord(Mode.EXPLORE, "x", detections=0, saw_target_step=2)
    walk([m], [agent_step(1, rec(detections=0)), agent_step(2, rec(detections=0)), agent_step(3, dropped)])
    assert m.result() == {"saw_target_step": 2}


def test_saw_target_is_left_out_for_an_agent_without_a_detector() -> None:
    m = SawTarget()
    walk([m], [agent_step(1, rec()), agent_step(2, rec())])
    assert m.result() == {}


def test_modes_count_and_keep_the_last_reason_and_goal_point() -> None:
    m = Modes()
    last = StepRecord(Mode.STOP, "goal within stop radius", goal_point=(1.23456, -2.0004))
    walk([m], [agent_step(1, rec(Mode.SPIN)), agent_step(2, rec(Mode.SPIN)), agent_step(3, rec(Mode.APPROACH)),
               agent_step(4, last)])
    assert m.result() == {"modes": {"spin": 2, "approach": 1, "stop": 1}, "final_mode": "stop",
                          "final_reason": "goal within stop radius", "final_goal_point": [1.235, -2.0]}
    assert Modes().result() == {}  # no agent acted: no keys


def test_failure_hint_keeps_the_last_non_empty_one() -> None:
    m = FailureHint()
    walk([m], [agent_step(1, rec(failure_hint="stuck")), agent_step(2, rec(failure_hint="")), agent_step(3, rec())])
    assert m.result() == {"failure_hint": "stuck"}


def test_counters_are_the_integers_of_the_last_record_that_had_any() -> None:
    m = AgentCounters()
    walk([m], [agent_step(1, rec(plans=3, defers=np.int64(1), flag=True, note="x")),
               agent_step(2, rec(flag=False))])
    assert m.result() == {"agent_counters": {"plans": 3, "defers": 1}}
    assert type(m.result()["agent_counters"]["defers"]) is int


def test_recorded_usage_is_the_last_records_usage() -> None:
    m = RecordedUsage()
    r1 = StepRecord(Mode.EXPLORE, vlm_usage={"calls": 1, "requests": 1})
    r2 = StepRecord(Mode.EXPLORE, vlm_usage={"calls": 4, "requests": 2, "model": "x"})  # type: ignore[dict-item]
    walk([m], [agent_step(1, r1), agent_step(2, r2), agent_step(3, StepRecord(Mode.STOP))])
    assert m.result() == {"vlm_usage": {"calls": 4, "requests": 2}}


def test_step_measures_merge_in_the_record_key_order() -> None:
    ms = walk(step_measures(5.0), [StepFacts(1, at(0.0), Action.MOVE_FORWARD, True,
                                             record=rec(Mode.STOP, detections=1, failure_hint="h", plans=2))])
    assert list(ms.result()) == ["collision_steps", "max_collision_streak", "target_in_view_step", "saw_target_step",
                                 "modes", "final_mode", "final_reason", "final_goal_point", "failure_hint",
                                 "agent_counters"]
