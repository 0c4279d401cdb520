"""The planner's values: geodesic distances over frontier waypoints, the candidates a planner chooses
among and the decision it returns (the :class:`~semnav.interfaces.Planner` contract's types).

Distances are metres on the agent's navigable map (:mod:`semnav.planning.geodesic` computes them);
ids are :attr:`semnav.datatypes.Frontier.id`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True, eq=False)
class DistanceMatrix:
    """Geodesic distances (metres) over the m reachable of n given waypoints.

    Attributes:
        robot_to_frontier: (m,) float64 metres.
        frontier_to_frontier: (m, m) float64 metres, zero diagonal; [i, j] is from waypoint i to j.
        reachable: (n,) bool, per given waypoint.
        kept: (m,) int64 indices of the reachable waypoints among the n given, ascending.
        dropped: indices of the unreachable waypoints.
    """

    robot_to_frontier: NDArray[np.float64]
    frontier_to_frontier: NDArray[np.float64]
    reachable: NDArray[np.bool_] = field(repr=False)
    kept: NDArray[np.int64] = field(repr=False)
    dropped: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        m = self.robot_to_frontier.shape[0]
        if self.robot_to_frontier.shape != (m,) or self.frontier_to_frontier.shape != (m, m):
            raise ValueError(
                f"need (m,) and (m, m) distances, got {self.robot_to_frontier.shape}, {self.frontier_to_frontier.shape}"
            )
        if self.kept.shape != (m,) or int(self.reachable.sum()) != m:
            raise ValueError("kept / reachable disagree with the number of distances")

    @staticmethod
    def from_arrays(robot_to_frontier: ArrayLike, frontier_to_frontier: ArrayLike) -> DistanceMatrix:
        """All-reachable distances from given (m,) and (m, m) arrays in metres (e.g. Euclidean, tests).

        >>> DistanceMatrix.from_arrays([1.0, 2.0], [[0.0, 3.0], [3.0, 0.0]]).kept.tolist()
        [0, 1]
        """
        r = np.asarray(robot_to_frontier, dtype=np.float64).reshape(-1)
        d = np.asarray(frontier_to_frontier, dtype=np.float64)
        m = r.shape[0]
        return DistanceMatrix(r, d, np.ones(m, dtype=bool), np.arange(m, dtype=np.int64), ())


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


__all__ = ["DistanceMatrix", "FrontierCandidates", "PlanDecision"]
