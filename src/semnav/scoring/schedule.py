"""When the agent asks its frontier scorer, and how it waits for the answer (``agent.scoring.*``).

The paper asks the VLM about every frame: one call per step, most of them about views that add
nothing (turning in place over cells just scored, walking down a corridor already seen, walking to
a target already detected). The ``new_view`` rule asks only when a score would change the value
map: when the view's *gain* (:meth:`semnav.mapping.value.ValueMap.gain`, the confidence it would
add over every view scored or asked about so far, in [0, 1]) is at least ``min_gain``. Frames not
scored still update obstacles, explored area and frontiers; only the value fusion is skipped.

Answers need not come at once (:mod:`semnav.scoring.pending`): a score is fused into the cells of
the view it was asked about, whenever it comes. ``delay_steps`` holds every answer that many
steps (any scorer: it makes the effect of latency measurable with the instant stand-in), and
``background`` sends calls from a thread pool so the agent walks on while they are in flight.

Rules (``agent.scoring.rule``):

* ``every`` (the default): ask about every ``score_every``-th frame (``agent.score_every``; 1 is the
  paper's schedule).
* ``new_view``: ask when the gain is at least ``min_gain`` (or ``closer``, ``refresh_m``), and not while
  approaching a confirmed target (``in_approach``). On 200 episodes it sends 0.22 calls per step for
  an SPL 0.025 lower than ``every`` (``docs/vlm-economy.md``), so it is not the default.

With either rule: at most ``budget`` calls an episode, and with background calls no new call while
``max_in_flight`` are out (the frame is skipped: a slow endpoint never builds up a queue).

What the value map got is counted (the agent's ``agent_counters``: frames asked, skipped for want of a
free slot, answers fused, late, still out at the episode's end), and a run whose value map got answers
for less than ``min_answered`` of the frames its rule wanted scored is flagged in its summary
(:data:`MIN_ANSWERED`, ``docs/vlm-economy.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

SCORING_RULES = ("new_view", "every")
"""Values of :attr:`ScoringConfig.rule`."""
BACKGROUND_MODES = ("auto", "on", "off")
"""Values of :attr:`ScoringConfig.background`."""
DELIVERY_MODES = ("asap", "exact")
"""Values of :attr:`ScoringConfig.deliver`."""
MIN_ANSWERED = 0.5
"""Default of :attr:`ScoringConfig.min_answered`: a run whose value map got answers for fewer than half of
the frames its rule wanted scored is flagged."""


@dataclass(frozen=True)
class ScoringConfig:
    """When to ask the scorer and when its answers are fused (see the module docstring).

    Attributes:
        rule: ``"every"`` or ``"new_view"``.
        min_gain: with ``new_view``, ask when the view's gain is at least this, in (0, 1].
        closer: with ``new_view``, a cell seen from at most this share of the shortest distance it
            was asked about from counts as new (a much closer look); in [0, 1), 0: off.
        refresh_m: with ``new_view``, also ask when the camera is this many metres from where it
            last asked (0: off).
        budget: at most this many calls an episode (0: no limit); any rule.
        in_approach: also ask while walking to a confirmed target (False: the value map is not
            consulted then, so its calls are skipped).
        delay_steps: an answer is fused at the earliest this many steps after the frame it is
            about (0: at once); any scorer.
        background: ``"on"``: calls run in a thread pool and the agent goes on; ``"off"``: each
            call is answered before the step goes on; ``"auto"``: on for remote scorers (those
            with ``remote = True``, e.g. ``openai``), off for local ones.
        deliver: with background calls, ``"asap"``: an answer is fused at the first step at least
            ``delay_steps`` after its frame at which it has arrived (the agent never waits; the
            trajectory depends on the latency); ``"exact"``: at exactly ``delay_steps`` after its
            frame, waiting for it if it is late (reproducible: the same answers at the same steps
            for any latency below ``delay_steps`` steps).
        max_in_flight: with background calls, at most this many unanswered calls, any rule (a
            frame that would be asked about meanwhile is not; with ``new_view`` its gain is still
            there at the next step).
        min_answered: the summary warns about an agent whose value map got answers (fused, on time
            or late) for less than this share of the frames its rule wanted scored (those asked
            about, and those skipped because ``max_in_flight`` calls were out), over all its
            episodes; in [0, 1], 0: never.
    """

    rule: str = "every"
    min_gain: float = 0.4
    closer: float = 0.5
    refresh_m: float = 0.0
    budget: int = 0
    in_approach: bool = False
    delay_steps: int = 0
    background: str = "auto"
    deliver: str = "asap"
    max_in_flight: int = 4
    min_answered: float = MIN_ANSWERED

    def __post_init__(self) -> None:
        if self.rule not in SCORING_RULES:
            raise ValueError(f"rule must be one of {SCORING_RULES}, got {self.rule!r}")
        if self.background not in BACKGROUND_MODES:
            raise ValueError(f"background must be one of {BACKGROUND_MODES}, got {self.background!r}")
        if self.deliver not in DELIVERY_MODES:
            raise ValueError(f"deliver must be one of {DELIVERY_MODES}, got {self.deliver!r}")
        if not (math.isfinite(self.min_gain) and 0.0 < self.min_gain <= 1.0):
            raise ValueError(f"min_gain must be in (0, 1], got {self.min_gain}")
        if not (0.0 <= self.closer < 1.0):
            raise ValueError(f"closer must be in [0, 1), got {self.closer}")
        if not (math.isfinite(self.refresh_m) and self.refresh_m >= 0.0):
            raise ValueError(f"refresh_m must be >= 0 metres, got {self.refresh_m}")
        if self.budget < 0 or self.delay_steps < 0:
            raise ValueError(f"budget and delay_steps must be >= 0, got {self.budget}, {self.delay_steps}")
        if self.max_in_flight < 1:
            raise ValueError(f"max_in_flight must be >= 1, got {self.max_in_flight}")
        if not (0.0 <= self.min_answered <= 1.0):
            raise ValueError(f"min_answered must be in [0, 1], got {self.min_answered}")


@dataclass(frozen=True)
class ScoreDecision:
    """Whether to ask about one frame, and why.

    Attributes:
        ask: send the frame to the scorer.
        reason: ``"every"``, ``"new view"``, ``"not every"`` (not a ``score_every`` frame),
            ``"no gain"``, ``"budget"``, ``"approach"`` or ``"in flight"``.
        gain: the view's gain when the rule measured it, else None.
    """

    ask: bool
    reason: str
    gain: float | None = None


def decide(config: ScoringConfig, step: int, score_every: int, calls: int, in_flight: int,
           approaching: bool, background: bool, gain: float | Callable[[], float] | None,
           moved_m: float = 0.0) -> ScoreDecision:
    """Apply ``config`` to one frame.

    Args:
        config: the scoring settings.
        step: the frame's step in the episode (0 first).
        score_every: only every this many steps is a candidate (``agent.score_every``).
        calls: calls sent this episode so far.
        in_flight: calls sent and not yet fused.
        approaching: the agent walks to a confirmed target.
        background: calls run in the background (``max_in_flight`` applies).
        gain: the view's gain (:meth:`~semnav.mapping.value.ValueMap.gain`), or a function that
            measures it (called only when the rule gets that far); needed by ``new_view``.
        moved_m: metres from the camera's position at the last call (inf before the first).

    >>> decide(ScoringConfig(rule="new_view"), 3, 1, 0, 0, False, False, 0.8)
    ScoreDecision(ask=True, reason='new view', gain=0.8)
    >>> decide(ScoringConfig(budget=2), 3, 1, 2, 0, False, False, 0.8).reason
    'budget'
    """
    if step % score_every != 0:
        return ScoreDecision(False, "not every")
    if config.budget and calls >= config.budget:
        return ScoreDecision(False, "budget")
    if background and in_flight >= config.max_in_flight:
        return ScoreDecision(False, "in flight")
    if config.rule == "every":
        return ScoreDecision(True, "every")
    if approaching and not config.in_approach:
        return ScoreDecision(False, "approach")
    if gain is None:
        raise ValueError("the new_view rule needs the view's gain")
    if callable(gain):
        gain = float(gain())
    if gain >= config.min_gain:
        return ScoreDecision(True, "new view", gain)
    if config.refresh_m > 0.0 and moved_m >= config.refresh_m:
        return ScoreDecision(True, "moved", gain)
    return ScoreDecision(False, "no gain", gain)
