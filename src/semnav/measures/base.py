"""The :class:`Measure` protocol and the facts every measure is updated with.

Step numbers count actions taken: the facts of a reset have ``step`` 0, those after the first action
``step`` 1. An agent's step record is the record of the action that led to the facts (the record of
the action taken on the observation of step ``step - 1``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from semnav.datatypes import Action, GoalTruth, LabelFrames, Pose2D, StepRecord
from semnav.outcomes.metrics import EpisodeLike


@dataclass(frozen=True)
class EpisodeStart:
    """What a measure is reset with.

    Attributes:
        spec: the episode (id, house, target category, geodesic distance l in metres).
        goal: the success region, or None when the env knows none (e.g. pure habitat-sim truth
            comes from elsewhere).
    """

    spec: EpisodeLike
    goal: GoalTruth | None = None


@dataclass(frozen=True)
class StepFacts:
    """What happened at one step (or at the reset, ``step`` 0 and ``action`` None).

    Attributes:
        step: actions taken so far (STOP included).
        pose: the agent's world pose after the step (metres, radians).
        action: the action just applied, None at the reset.
        collided: this step's MOVE_FORWARD was blocked.
        moved_m: metres the agent moved in this step.
        stopped: the action was STOP.
        labels: the simulator's label frames of the new view, if any.
        record: the agent's step record of ``action`` (None at the reset, or when no runner drives
            an agent, e.g. the Gymnasium env).
    """

    step: int
    pose: Pose2D
    action: Action | None = None
    collided: bool = False
    moved_m: float = 0.0
    stopped: bool = False
    labels: LabelFrames | None = None
    record: StepRecord | None = None


@runtime_checkable
class Measure(Protocol):
    """One episode statistic, updated every step."""

    def reset(self, episode: EpisodeStart) -> None:
        """Forget the last episode; the next facts belong to ``episode``."""
        ...

    def update(self, facts: StepFacts) -> None:
        """Take in one step's facts (the reset's first)."""
        ...

    def result(self) -> Mapping[str, Any]:
        """The named values this measure reports so far (plain JSON values; may be empty)."""
        ...


class MeasureSet:
    """Measures reset and updated together, in order; their results merged in that order.

    Args:
        measures: the measures (a measure that reads another's value comes after it).
    """

    def __init__(self, measures: Iterable[Measure]) -> None:
        self.measures: tuple[Measure, ...] = tuple(measures)

    def reset(self, episode: EpisodeStart) -> None:
        """Reset every measure."""
        for m in self.measures:
            m.reset(episode)

    def update(self, facts: StepFacts) -> None:
        """Update every measure with one step's facts."""
        for m in self.measures:
            m.update(facts)

    def result(self) -> dict[str, Any]:
        """Every measure's result, merged in order."""
        out: dict[str, Any] = {}
        for m in self.measures:
            out.update(m.result())
        return out


__all__ = ["EpisodeStart", "Measure", "MeasureSet", "StepFacts"]
