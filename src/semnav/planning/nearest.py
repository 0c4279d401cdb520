"""Classical frontier exploration: go to the nearest frontier (geodesically), ties to the likelier."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from semnav.errors import NoFrontiers
from semnav.planning.base import FrontierCandidates, PlanDecision, current_index, hysteresis_choice


@dataclass(frozen=True)
class NearestConfig:
    """Configuration of :class:`NearestFrontierPlanner`.

    Attributes:
        hysteresis_m: keep the current target unless another frontier is nearer by more than this
            many metres (0 switches on any strict improvement).
    """

    hysteresis_m: float = 0.5

    def __post_init__(self) -> None:
        if self.hysteresis_m < 0:
            raise ValueError(f"hysteresis_m must be >= 0, got {self.hysteresis_m}")


class NearestFrontierPlanner:
    """Go to the frontier with the smallest robot distance; equal distances go to the higher P_S.

    ``PlanDecision.values`` are the robot distances in metres.
    """

    config_cls: ClassVar[type[Any]] = NearestConfig

    @classmethod
    def from_config(cls, config: NearestConfig) -> NearestFrontierPlanner:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def __init__(self, config: NearestConfig | None = None) -> None:
        self.config = config or NearestConfig()

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick a frontier; raises :class:`~semnav.errors.NoFrontiers` when there are none."""
        if candidates.n == 0:
            raise NoFrontiers("NearestFrontierPlanner: no frontier candidates")
        prob = candidates.probabilities
        dist = candidates.distances.robot_to_frontier
        best = int(np.lexsort((-prob, dist))[0])  # primary key: distance, then -P_S
        current = current_index(candidates, current_target_id)
        index, kept = hysteresis_choice(dist, best, current, self.config.hysteresis_m, lower_is_better=True)
        if kept and index != best:
            reason = (
                f"kept current target {current_target_id}: {dist[index]:.2f} m, within "
                f"{self.config.hysteresis_m:.2f} m of the nearest {dist[best]:.2f} m"
            )
        else:
            reason = f"nearest frontier at {dist[index]:.2f} m"
        return PlanDecision(
            index=index,
            frontier_id=int(candidates.ids[index]),
            values=dist.copy(),
            value_name="distance_m",
            lower_is_better=True,
            reason=reason,
            kept_current=kept,
            ordering=(index,),
        )
