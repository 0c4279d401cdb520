"""Greedy frontier choice: the highest P_S (SemNav-Greedy's and VLFM's rule), ties to the nearer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from semnav.errors import NoFrontiers
from semnav.planning.base import FrontierCandidates, PlanDecision, current_index, hysteresis_choice


@dataclass(frozen=True)
class GreedyConfig:
    """Configuration of :class:`GreedyPlanner`.

    Attributes:
        hysteresis: keep the current target unless another frontier's P_S is higher by more than this
            (probability units; 0 switches on any strict improvement).
    """

    hysteresis: float = 0.05

    def __post_init__(self) -> None:
        if not 0.0 <= self.hysteresis <= 1.0:
            raise ValueError(f"hysteresis must lie in [0, 1], got {self.hysteresis}")


class GreedyPlanner:
    """Go to the frontier with the highest P_S; equal P_S goes to the one nearer the robot.

    ``PlanDecision.values`` are the probabilities.
    """

    config_cls: ClassVar[type[Any]] = GreedyConfig

    @classmethod
    def from_config(cls, config: GreedyConfig) -> GreedyPlanner:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def __init__(self, config: GreedyConfig | None = None) -> None:
        self.config = config or GreedyConfig()

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick a frontier; raises :class:`~semnav.errors.NoFrontiers` when there are none."""
        if candidates.n == 0:
            raise NoFrontiers("GreedyPlanner: no frontier candidates")
        prob = candidates.probabilities
        dist = candidates.distances.robot_to_frontier
        best = int(np.lexsort((dist, -prob))[0])  # primary key: -P_S, then distance
        current = current_index(candidates, current_target_id)
        index, kept = hysteresis_choice(prob, best, current, self.config.hysteresis, lower_is_better=False)
        if kept and index != best:
            reason = (
                f"kept current target {current_target_id}: P_S {prob[index]:.3f} within "
                f"{self.config.hysteresis:.3f} of the best {prob[best]:.3f}"
            )
        else:
            reason = f"highest P_S {prob[index]:.3f} at {dist[index]:.2f} m"
        return PlanDecision(
            index=index,
            frontier_id=int(candidates.ids[index]),
            values=prob.copy(),
            value_name="probability",
            lower_is_better=False,
            reason=reason,
            kept_current=kept,
            ordering=(index,),
        )
