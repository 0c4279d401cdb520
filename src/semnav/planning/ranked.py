"""Myopic frontier choice: rank the frontiers by one key, go to the first, keep the current with hysteresis.

One planner, :class:`RankedPlanner`, two keys, each with its own config (the registry's names):

* ``greedy`` (:class:`GreedyConfig`): the highest P_S first, ties to the nearer (SemNav-Greedy's and
  VLFM's rule); ``PlanDecision.values`` are the probabilities; hysteresis in probability units.
* ``nearest`` (:class:`NearestConfig`): the smallest geodesic robot distance first, ties to the
  likelier (classical frontier exploration); ``PlanDecision.values`` are the robot distances in
  metres; hysteresis in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Union

import numpy as np
from numpy.typing import NDArray

from semnav.errors import NoFrontiers
from semnav.planning.base import current_index, hysteresis_choice
from semnav.plans import FrontierCandidates, PlanDecision


@dataclass(frozen=True)
class RankKey:
    """What a :class:`RankedPlanner` ranks the frontiers by.

    Attributes:
        value_name: ``PlanDecision.value_name`` of the key: ``"probability"`` (P_S) or
            ``"distance_m"`` (geodesic robot distance, metres).
        lower_is_better: whether small values rank first.
    """

    value_name: str
    lower_is_better: bool

    def values(self, candidates: FrontierCandidates) -> NDArray[np.float64]:
        """(m,) float64 per-candidate value of this key."""
        if self.value_name == "probability":
            return candidates.probabilities
        return candidates.distances.robot_to_frontier

    def best(self, candidates: FrontierCandidates) -> int:
        """Position of the first-ranked candidate (ties broken by the other key)."""
        prob = candidates.probabilities
        dist = candidates.distances.robot_to_frontier
        if self.value_name == "probability":
            return int(np.lexsort((dist, -prob))[0])  # primary key: -P_S, then distance
        return int(np.lexsort((-prob, dist))[0])  # primary key: distance, then -P_S


BY_PROBABILITY = RankKey("probability", lower_is_better=False)
BY_DISTANCE = RankKey("distance_m", lower_is_better=True)


@dataclass(frozen=True)
class GreedyConfig:
    """Configuration of the ``greedy`` ranked planner (:class:`GreedyPlanner`): highest P_S first.

    Attributes:
        hysteresis: keep the current target unless another frontier's P_S is higher by more than this
            (probability units; 0 switches on any strict improvement).
    """

    key: ClassVar[RankKey] = BY_PROBABILITY
    hysteresis: float = 0.05

    def __post_init__(self) -> None:
        if not 0.0 <= self.hysteresis <= 1.0:
            raise ValueError(f"hysteresis must lie in [0, 1], got {self.hysteresis}")

    @property
    def margin(self) -> float:
        """The hysteresis margin in the key's units."""
        return self.hysteresis


@dataclass(frozen=True)
class NearestConfig:
    """Configuration of the ``nearest`` ranked planner (:class:`NearestFrontierPlanner`): nearest first.

    Attributes:
        hysteresis_m: keep the current target unless another frontier is nearer by more than this
            many metres (0 switches on any strict improvement).
    """

    key: ClassVar[RankKey] = BY_DISTANCE
    hysteresis_m: float = 0.5

    def __post_init__(self) -> None:
        if self.hysteresis_m < 0:
            raise ValueError(f"hysteresis_m must be >= 0, got {self.hysteresis_m}")

    @property
    def margin(self) -> float:
        """The hysteresis margin in the key's units."""
        return self.hysteresis_m


RankedConfig = Union[GreedyConfig, NearestConfig]
"""A ranked planner's config: its key (a class attribute) and hysteresis margin."""


def _reason(key: RankKey, candidates: FrontierCandidates, index: int, best: int, kept: bool,
            current_target_id: int | None, margin: float) -> str:
    """The decision's one-line explanation."""
    prob = candidates.probabilities
    dist = candidates.distances.robot_to_frontier
    by_prob = key.value_name == "probability"
    if kept and index != best:
        if by_prob:
            return (f"kept current target {current_target_id}: P_S {prob[index]:.3f} within "
                    f"{margin:.3f} of the best {prob[best]:.3f}")
        return (f"kept current target {current_target_id}: {dist[index]:.2f} m, within "
                f"{margin:.2f} m of the nearest {dist[best]:.2f} m")
    if by_prob:
        return f"highest P_S {prob[index]:.3f} at {dist[index]:.2f} m"
    return f"nearest frontier at {dist[index]:.2f} m"


class RankedPlanner:
    """Go to the first frontier in the order of the config's key; keep the current one within the margin."""

    config_cls: ClassVar[type[Any]] = GreedyConfig

    @classmethod
    def from_config(cls, config: RankedConfig) -> RankedPlanner:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def __init__(self, config: RankedConfig | None = None) -> None:
        self.config: RankedConfig = config or self.config_cls()

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick a frontier; raises :class:`~semnav.errors.NoFrontiers` when there are none."""
        if candidates.n == 0:
            raise NoFrontiers(f"{type(self).__name__}: no frontier candidates")
        key = self.config.key
        values = key.values(candidates)
        best = key.best(candidates)
        current = current_index(candidates, current_target_id)
        margin = self.config.margin
        index, kept = hysteresis_choice(values, best, current, margin, lower_is_better=key.lower_is_better)
        return PlanDecision(
            index=index,
            frontier_id=int(candidates.ids[index]),
            values=values.copy(),
            value_name=key.value_name,
            lower_is_better=key.lower_is_better,
            reason=_reason(key, candidates, index, best, kept, current_target_id, margin),
            kept_current=kept,
            ordering=(index,),
        )


class GreedyPlanner(RankedPlanner):
    """The ranked planner registered as ``greedy``: highest P_S first, ties to the nearer."""

    config_cls: ClassVar[type[Any]] = GreedyConfig


class NearestFrontierPlanner(RankedPlanner):
    """The ranked planner registered as ``nearest``: smallest robot distance first, ties to the likelier."""

    config_cls: ClassVar[type[Any]] = NearestConfig


__all__ = ["BY_DISTANCE", "BY_PROBABILITY", "GreedyConfig", "GreedyPlanner", "NearestConfig",
           "NearestFrontierPlanner", "RankKey", "RankedConfig", "RankedPlanner"]
