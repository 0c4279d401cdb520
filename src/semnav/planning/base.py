"""The planner contract and its value objects: frontier candidates in, a decision out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from semnav.planning.geodesic import DistanceMatrix


@dataclass(frozen=True, eq=False)
class FrontierCandidates:
    """The reachable frontiers a planner chooses among, aligned index by index.

    Attributes:
        ids: (m,) int64 stable frontier ids (:attr:`semnav.datatypes.Frontier.id`), unique.
        probabilities: (m,) float64 in [0, 1], P_S: the likelihood of finding the target beyond each.
        distances: geodesic distances in metres over the same m frontiers, same order.
    """

    ids: NDArray[np.int64]
    probabilities: NDArray[np.float64]
    distances: DistanceMatrix = field(repr=False)

    def __post_init__(self) -> None:
        ids = np.asarray(self.ids, dtype=np.int64).reshape(-1)
        prob = np.asarray(self.probabilities, dtype=np.float64).reshape(-1)
        m = self.distances.robot_to_frontier.shape[0]
        if ids.shape != (m,) or prob.shape != (m,):
            raise ValueError(f"ids {ids.shape} and probabilities {prob.shape} must match the {m} distances")
        if np.unique(ids).shape[0] != m:
            raise ValueError(f"frontier ids must be unique, got {ids.tolist()}")
        if np.any(np.isnan(prob)) or np.any(prob < 0.0) or np.any(prob > 1.0):
            raise ValueError(f"probabilities must lie in [0, 1], got {prob.tolist()}")
        object.__setattr__(self, "ids", ids)
        object.__setattr__(self, "probabilities", prob)

    @property
    def n(self) -> int:
        """How many candidates."""
        return int(self.ids.shape[0])

    @staticmethod
    def from_reachable(
        ids: ArrayLike, probabilities: ArrayLike, distances: DistanceMatrix
    ) -> FrontierCandidates:
        """Candidates from per-waypoint ids/probabilities (the n given to the distance computation).

        Args:
            ids: (n,) ids of all waypoints passed to :func:`~semnav.planning.geodesic.geodesic_distances`.
            probabilities: (n,) their P_S.
            distances: its result; the unreachable waypoints it dropped are dropped here too.
        """
        ids_a = np.asarray(ids, dtype=np.int64).reshape(-1)
        prob_a = np.asarray(probabilities, dtype=np.float64).reshape(-1)
        n = distances.reachable.shape[0]
        if ids_a.shape != (n,) or prob_a.shape != (n,):
            raise ValueError(
                f"need {n} ids and probabilities (one per waypoint), got {ids_a.shape}, {prob_a.shape}"
            )
        return FrontierCandidates(ids_a[distances.kept], prob_a[distances.kept], distances)


@dataclass(frozen=True, eq=False)
class PlanDecision:
    """What a planner chose and why.

    Attributes:
        index: chosen position in the candidates.
        frontier_id: the chosen frontier's id.
        values: (m,) float64 per-candidate figure the rule ranked by (for plots); see ``value_name``.
        value_name: what ``values`` are: ``"expected_cost_m"``, ``"probability"`` or ``"distance_m"``.
        lower_is_better: whether the rule prefers small ``values``.
        reason: a one-line human-readable explanation.
        kept_current: the current target was kept (it was best, or within the hysteresis margin).
        ordering: LSP's planned visiting order (candidate positions, starting with ``index``);
            ``(index,)`` for the myopic planners.
    """

    index: int
    frontier_id: int
    values: NDArray[np.float64] = field(repr=False)
    value_name: str
    lower_is_better: bool
    reason: str
    kept_current: bool = False
    ordering: tuple[int, ...] = ()


@runtime_checkable
class Planner(Protocol):
    """Chooses the frontier to explore next."""

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick one of ``candidates``; ``current_target_id`` is the frontier currently pursued, if any.

        Raises:
            NoFrontiers: there are no candidates.
        """
        ...


def current_index(candidates: FrontierCandidates, current_target_id: int | None) -> int | None:
    """Position of the current target among the candidates; None if there is none or it vanished."""
    if current_target_id is None:
        return None
    hits = np.flatnonzero(candidates.ids == int(current_target_id))
    return int(hits[0]) if hits.shape[0] else None


def hysteresis_choice(
    values: NDArray[np.float64],
    best: int,
    current: int | None,
    margin: float,
    *,
    lower_is_better: bool,
) -> tuple[int, bool]:
    """Keep ``current`` unless ``best`` beats it by more than ``margin`` (in the units of ``values``).

    Returns:
        (chosen index, whether the current target was kept).

    >>> hysteresis_choice(np.array([10.0, 10.4]), best=0, current=1, margin=0.5, lower_is_better=True)
    (1, True)
    >>> hysteresis_choice(np.array([10.0, 10.6]), best=0, current=1, margin=0.5, lower_is_better=True)
    (0, False)
    """
    if current is None or not np.isfinite(values[current]):
        return best, False
    gain = values[current] - values[best] if lower_is_better else values[best] - values[current]
    if gain > margin:
        return best, False
    return current, True
