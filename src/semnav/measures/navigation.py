"""Navigation measures: collisions, path length, distance to goal, success, SPL and SoftSPL.

Definitions follow habitat-lab (``Collisions``, ``DistanceToGoal``, ``Success``, ``SPL``,
``SoftSPL``); the SPL formulas are :func:`semnav.outcomes.metrics.spl` and
:func:`~semnav.outcomes.metrics.soft_spl`, applied to the episode so far.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from semnav.datatypes import GoalTruth
from semnav.measures.base import EpisodeStart, StepFacts
from semnav.outcomes.metrics import EpisodeLike, EpisodeRecord, soft_spl, spl


class Collisions:
    """Blocked moves so far (``collisions``)."""

    def __init__(self) -> None:
        self.value = 0

    def reset(self, episode: EpisodeStart) -> None:
        self.value = 0

    def update(self, facts: StepFacts) -> None:
        self.value += int(facts.collided)

    def result(self) -> Mapping[str, Any]:
        return {"collisions": self.value}


class PathLength:
    """Metres walked so far (``path_length``): the sum of each step's ``moved_m``."""

    def __init__(self) -> None:
        self.value = 0.0

    def reset(self, episode: EpisodeStart) -> None:
        self.value = 0.0

    def update(self, facts: StepFacts) -> None:
        self.value += facts.moved_m

    def result(self) -> Mapping[str, Any]:
        return {"path_length": self.value}


class DistanceToGoal:
    """Geodesic metres from the current pose to the nearest view point (``distance_to_goal``; inf
    when unreachable or when the episode has no goal)."""

    def __init__(self) -> None:
        self.value = math.inf
        self._goal: GoalTruth | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self._goal = episode.goal
        self.value = math.inf

    def update(self, facts: StepFacts) -> None:
        self.value = math.inf if self._goal is None else self._goal.distance_at(facts.pose.xy)

    def result(self) -> Mapping[str, Any]:
        return {"distance_to_goal": self.value}


class Success:
    """STOP inside the success region (``success``): decided on the step that stops."""

    def __init__(self) -> None:
        self.value = False
        self._goal: GoalTruth | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self._goal = episode.goal
        self.value = False

    def update(self, facts: StepFacts) -> None:
        self.value = bool(facts.stopped and self._goal is not None and self._goal.is_success(facts.pose.xy))

    def result(self) -> Mapping[str, Any]:
        return {"success": self.value}


def _progress_record(spec: EpisodeLike, success: bool, path_length: float, distance: float) -> EpisodeRecord:
    """A record of the episode so far holding what SPL and SoftSPL read (l, p, d_T, success)."""
    return EpisodeRecord(spec.episode_id, spec.house_id, spec.object_category, "", spec.geodesic_distance,
                         path_length, distance, success, success, 0, 0)


class SPL:
    """Success weighted by path length so far (``spl``), from the :class:`Success` and
    :class:`PathLength` measures it is given (update those first)."""

    def __init__(self, success: Success, path: PathLength) -> None:
        self._success, self._path = success, path
        self._spec: EpisodeLike | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self._spec = episode.spec

    def update(self, facts: StepFacts) -> None:
        """Nothing of its own: it reads its inputs when asked."""

    @property
    def value(self) -> float:
        """SPL in [0, 1] (0.0 before a reset)."""
        if self._spec is None:
            return 0.0
        return spl(_progress_record(self._spec, self._success.value, self._path.value, math.inf))

    def result(self) -> Mapping[str, Any]:
        return {"spl": self.value}


class SoftSPL:
    """Habitat's SoftSPL so far (``soft_spl``), from the :class:`DistanceToGoal` and
    :class:`PathLength` measures it is given (update those first)."""

    def __init__(self, distance: DistanceToGoal, path: PathLength) -> None:
        self._distance, self._path = distance, path
        self._spec: EpisodeLike | None = None

    def reset(self, episode: EpisodeStart) -> None:
        self._spec = episode.spec

    def update(self, facts: StepFacts) -> None:
        """Nothing of its own: it reads its inputs when asked."""

    @property
    def value(self) -> float:
        """SoftSPL in [0, 1] (0.0 before a reset)."""
        if self._spec is None:
            return 0.0
        return soft_spl(_progress_record(self._spec, False, self._path.value, self._distance.value))

    def result(self) -> Mapping[str, Any]:
        return {"soft_spl": self.value}


__all__ = ["SPL", "Collisions", "DistanceToGoal", "PathLength", "SoftSPL", "Success"]
