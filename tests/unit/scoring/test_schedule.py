"""When the agent asks (``decide``) and when answers come back (``PendingScores``)."""

from __future__ import annotations

import logging
import threading

import numpy as np
import pytest
from tests.waiting import HANG_GUARD_S, wait_for

from semnav.config import from_mapping
from semnav.datatypes import Fallback
from semnav.errors import ConfigError, VLMEndpointError
from semnav.scoring.pending import PendingScores
from semnav.scoring.schedule import ScoringConfig, decide

RGB = np.zeros((4, 4, 3), np.uint8)


class Counting:
    """A scorer answering 0.1, 0.2, ... in call order; ``gate`` (if set) holds every call until released."""

    def __init__(self, gate: threading.Event | None = None, fail: BaseException | None = None) -> None:
        self.calls = 0
        self.gate = gate
        self.fail = fail
        self.lock = threading.Lock()

    def score(self, rgb, target, labels=None) -> float:
        with self.lock:
            self.calls += 1
            n = self.calls
        if self.gate is not None:
            assert self.gate.wait(HANG_GUARD_S), "the gate never opened"
        if self.fail is not None:
            raise self.fail
        return n / 10.0


def test_decide_follows_each_rule() -> None:
    new = ScoringConfig(rule="new_view")
    assert decide(new, 0, 1, 0, 0, False, False, 0.9).ask
    assert decide(new, 0, 1, 0, 0, False, False, 0.1).reason == "no gain"
    assert decide(new, 0, 1, 0, 0, True, False, 0.9).reason == "approach"
    assert decide(ScoringConfig(in_approach=True), 0, 1, 0, 0, True, False, 0.9).ask
    assert decide(new, 0, 1, 0, 4, False, True, 0.9).reason == "in flight"
    assert decide(new, 0, 1, 0, 4, False, False, 0.9).ask  # in flight counts only for background calls
    assert decide(new, 3, 2, 0, 0, False, False, 0.9).reason == "not every"
    every = ScoringConfig()
    assert every.rule == "every"
    assert [decide(every, s, 3, 0, 0, True, False, None).ask for s in range(6)] == [True, False, False] * 2
    assert decide(every, 0, 1, 0, 4, False, True, None).reason == "in flight"  # no queue behind a slow endpoint
    with pytest.raises(ValueError, match="gain"):
        decide(new, 0, 1, 0, 0, False, False, None)


@pytest.mark.parametrize("rule", ["every", "new_view"])
def test_the_budget_is_never_exceeded(rule: str) -> None:
    cfg = ScoringConfig(rule=rule, budget=7)
    calls = 0
    for step in range(100):
        if decide(cfg, step, 1, calls, 0, False, False, 1.0).ask:
            calls += 1
    assert calls == 7


@pytest.mark.parametrize("bad", [{"rule": "sometimes"}, {"min_gain": 0.0}, {"min_gain": 1.5}, {"budget": -1},
                                 {"delay_steps": -2}, {"background": "yes"}, {"deliver": "late"},
                                 {"max_in_flight": 0}])
def test_bad_settings_are_refused_naming_the_key(bad) -> None:
    key = next(iter(bad))
    with pytest.raises(ConfigError, match=key):
        from_mapping(ScoringConfig, bad, "agent.scoring")


def test_foreground_answers_come_delay_steps_later_in_order() -> None:
    scorer = Counting()
    p: PendingScores[str] = PendingScores(scorer, delay_steps=2)
    p.submit(0, RGB, "bed", None, "a")
    p.submit(1, RGB, "bed", None, "b")
    assert scorer.calls == 2  # answered at once, held back
    assert p.due(0) == [] and p.due(1) == []
    got = p.due(2)
    assert [(a.step, a.payload, a.score) for a in got] == [(0, "a", 0.1)]
    assert [(a.step, a.payload) for a in p.due(3)] == [(1, "b")]
    assert len(p) == 0


def test_no_delay_means_the_same_step() -> None:
    p: PendingScores[int] = PendingScores(Counting())
    p.submit(5, RGB, "bed", None, 5)
    assert [a.payload for a in p.due(5)] == [5]


def test_background_calls_do_not_block_and_arrive_when_done() -> None:
    gate = threading.Event()
    scorer = Counting(gate)
    p: PendingScores[str] = PendingScores(scorer, background=True, max_workers=2)
    try:
        p.submit(0, RGB, "bed", None, "a")
        p.submit(0, RGB, "bed", None, "b")
        # both calls are held at the gate, so submit returned without waiting for either
        wait_for(lambda: scorer.calls == 2, "both calls started on the pool")
        assert not gate.is_set()
        assert p.due(0) == [] and p.due(1) == []  # in flight: the agent goes on
        gate.set()
        got: list = []
        wait_for(lambda: got.extend(p.due(2)) or len(got) >= 2, "both answers handed out")
        assert sorted(a.payload for a in got) == ["a", "b"] and all(a.step == 0 for a in got)
    finally:
        gate.set()
        p.close()


def test_exact_delivery_waits_for_a_late_answer_at_its_step_only() -> None:
    gate = threading.Event()
    p: PendingScores[str] = PendingScores(Counting(gate), delay_steps=2, background=True, exact=True)
    try:
        p.submit(0, RGB, "bed", None, "a")
        assert p.due(1) == []  # not due yet: no wait
        (req,) = p._queue  # when ``due`` asks this call for its answer, the answer is late; then it comes
        result, asked_while_late = req.future.result, []

        def late_result(timeout: float | None = None) -> float:
            asked_while_late.append(not req.future.done())
            gate.set()
            return result(timeout)

        req.future.result = late_result  # type: ignore[method-assign]
        got = p.due(2)  # due: waits for it
        assert [a.payload for a in got] == ["a"] and asked_while_late == [True]
    finally:
        gate.set()
        p.close()


def test_a_fatal_scorer_error_comes_out_of_due_in_the_background() -> None:
    p: PendingScores[str] = PendingScores(Counting(fail=VLMEndpointError("no endpoint")), background=True,
                                          exact=True)
    try:
        p.submit(0, RGB, "bed", None, "a")
        with pytest.raises(VLMEndpointError):
            p.due(0)
    finally:
        p.close()


def test_clear_drops_what_is_pending() -> None:
    gate = threading.Event()
    p: PendingScores[str] = PendingScores(Counting(gate), background=True, max_workers=1)
    try:
        for k in range(3):
            p.submit(0, RGB, "bed", None, str(k))
        assert p.clear() == 3 and len(p) == 0
        gate.set()
        p.submit(1, RGB, "bed", None, "after")  # one thread: its answer comes after every cleared call ended
        got: list = []
        wait_for(lambda: got.extend(p.due(10)) or got, "the answer asked after the clear")
        assert [a.payload for a in got] == ["after"]  # nothing that was cleared
    finally:
        gate.set()
        p.close()


def test_background_copies_the_frame() -> None:
    seen: list[int] = []
    gate = threading.Event()

    class Peek:
        def score(self, rgb, target, labels=None) -> float:
            assert gate.wait(HANG_GUARD_S)
            seen.append(int(rgb[0, 0, 0]))
            return 0.5

    p: PendingScores[None] = PendingScores(Peek(), background=True, exact=True)
    try:
        frame = np.zeros((2, 2, 3), np.uint8)
        p.submit(0, frame, "bed", None, None)
        frame[:] = 255  # the renderer reuses its buffer for the next frame
        gate.set()
        p.due(0)
        assert seen == [0]
    finally:
        p.close()


def test_refresh_asks_again_after_the_camera_moved_far_enough() -> None:
    cfg = ScoringConfig(rule="new_view", refresh_m=1.5)
    assert decide(cfg, 0, 1, 0, 0, False, False, 0.0, moved_m=1.0).reason == "no gain"
    assert decide(cfg, 0, 1, 0, 0, False, False, 0.0, moved_m=1.6).reason == "moved"
    assert decide(ScoringConfig(rule="new_view"), 0, 1, 0, 0, False, False, 0.0, moved_m=99.0).reason == "no gain"


def test_the_gain_is_measured_only_when_the_rule_needs_it() -> None:
    def never() -> float:
        raise AssertionError("gain measured")

    new = ScoringConfig(rule="new_view", budget=1)
    assert decide(new, 0, 1, 1, 0, False, False, never).reason == "budget"
    assert decide(new, 0, 1, 0, 0, True, False, never).reason == "approach"
    assert decide(new, 0, 1, 0, 4, False, True, never).reason == "in flight"
    assert decide(ScoringConfig(), 0, 1, 0, 0, False, False, never).reason == "every"
    assert decide(new, 0, 1, 0, 0, False, False, lambda: 0.7) == decide(new, 0, 1, 0, 0, False, False, 0.7)


class FallingBack:
    """A scorer whose every other call has no usable answer (its fallback, 0.5, as a ``Fallback``)."""

    def __init__(self) -> None:
        self.calls = 0

    def score(self, rgb, target, labels=None) -> float:
        self.calls += 1
        return Fallback(0.5) if self.calls % 2 else 0.5


@pytest.mark.parametrize("background", [False, True])
def test_answers_say_whether_they_are_the_scorers_fallback(background: bool) -> None:
    p: PendingScores[str] = PendingScores(FallingBack(), background=background, exact=True)
    try:
        p.submit(0, RGB, "bed", None, "a")
        p.submit(0, RGB, "bed", None, "b")
        got = p.due(0)
        assert [(a.payload, a.score, a.answered) for a in got] == [("a", 0.5, False), ("b", 0.5, True)]
        assert not isinstance(got[0].score, Fallback)  # the value itself is a plain float
    finally:
        p.close()


class _OpenOnWait(logging.Handler):
    """Opens ``gate`` when ``PendingScores.close`` says it waits (the calls it waits for are held there)."""

    def __init__(self, gate: threading.Event) -> None:
        super().__init__()
        self.gate, self.messages = gate, []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())
        if "still out" in record.getMessage():
            self.gate.set()


def test_calls_still_running_are_counted_after_a_clear_and_waited_for_at_close() -> None:
    gate = threading.Event()
    scorer = Counting(gate)
    p: PendingScores[str] = PendingScores(scorer, background=True, max_workers=2)
    logger = logging.getLogger("semnav.scoring.pending")
    handler, level = _OpenOnWait(gate), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        p.submit(0, RGB, "bed", None, "a")
        p.submit(0, RGB, "bed", None, "b")
        wait_for(lambda: scorer.calls == 2, "both calls started on the pool")
        assert p.running() == 2
        assert p.clear() == 2 and len(p) == 0
        assert p.running() == 2  # dropped, but their calls still run (a new episode does not end them)
        p.close(wait=True)  # says so, then waits: the handler opens the gate
        assert p.running() == 0
        assert handler.messages == ["waiting for 2 scorer call(s) still out (their answers are not used)"]
    finally:
        gate.set()
        logger.removeHandler(handler)
        logger.setLevel(level)
        p.close()
