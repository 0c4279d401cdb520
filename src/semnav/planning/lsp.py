"""Learned-subgoal-planning (LSP) frontier choice: exact expected cost by dynamic programming.

For frontiers visited in the order sigma, the expected cost of finding the target is

    E(sigma) = sum_k [prod_{j<k} (1 - p_sigma_j)] * (d(sigma_{k-1}, sigma_k) + p_sigma_k R_S + (1 - p_sigma_k) R_E)

with d(sigma_0, .) the robot's distance (metres), p the probability that the target is found by
exploring beyond a frontier, R_S the success cost and R_E the exploration cost (metres; the paper's
3 m and 6 m; the authors' public code leaves both at 1, see ``docs/fidelity.md``). Its minimum over
orderings is the paper's recursion (its Equation 1 writes "max" over the remaining frontiers; the
quantity is a cost and is minimised, as in the LSP papers and the authors' code)

    V(cur, R) = min_{j in R} d(cur, j) + c_j + (1 - p_j) V(j, R \\ {j}),   V(cur, {}) = 0,
    c_j = p_j R_S + (1 - p_j) R_E,

which we solve exactly over subsets R (O(2^n n^2) time, O(2^n n) memory), one popcount layer at a
time, vectorised over all subsets of a layer. The backward form gives, for free, the expected cost of
the best plan that *starts* with each frontier (:attr:`LSPPlan.first_costs`), which the planner's
hysteresis needs.

Above ``cap`` frontiers we keep ``cap`` of them and solve exactly on those. The rule: rank by the
cost-to-probability ratio ``(d_robot_i + c_i) / p_i`` and keep the smallest. This is the exact
optimal sequencing index (Smith's rule) when travel between frontiers costs as much as travel from
the robot, so it keeps the frontiers an optimal plan is likely to visit first (near *or* likely ones).
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from semnav.errors import NoFrontiers
from semnav.planning.base import current_index, hysteresis_choice
from semnav.plans import FrontierCandidates, PlanDecision

logger = logging.getLogger(__name__)

#: The exact DP stores a (n, 2^n) float64 table; beyond this many frontiers that is too large.
MAX_EXACT_FRONTIERS = 18


@dataclass(frozen=True, eq=False)
class LSPPlan:
    """The optimal visiting plan over a set of frontiers.

    Attributes:
        first: index (into the inputs) of the frontier to go to now.
        ordering: the optimal visiting order, indices into the inputs; starts with ``first``. When the
            input was capped it holds only the frontiers that were solved.
        expected_cost: E(ordering) in metres, the minimum over all orderings (of the solved frontiers).
        first_costs: (n,) float64, metres: the expected cost of the best plan that starts with each
            frontier; NaN for frontiers left out by the cap.
        considered: indices (into the inputs) of the frontiers the exact DP solved over, ascending.
    """

    first: int
    ordering: tuple[int, ...]
    expected_cost: float
    first_costs: NDArray[np.float64] = dataclasses.field(repr=False)
    considered: tuple[int, ...] = ()


@functools.cache
def _layers(n: int) -> tuple[NDArray[np.int64], ...]:
    """Subsets of {0..n-1} as bit masks, grouped by popcount: element k holds all masks with k bits."""
    masks = np.arange(1 << n, dtype=np.int64)
    popcount = np.zeros(1 << n, dtype=np.int64)
    for i in range(n):
        popcount += (masks >> i) & 1
    order = np.argsort(popcount, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(popcount, minlength=n + 1))])
    return tuple(order[bounds[k] : bounds[k + 1]] for k in range(n + 1))


@dataclass(frozen=True, eq=False)
class _Tables:
    """The solved DP: V[cur, R] (n, 2^n) metres (inf where cur is in R), plus the per-frontier terms."""

    value: NDArray[np.float64]
    distances: NDArray[np.float64]
    step_cost: NDArray[np.float64]
    fail: NDArray[np.float64]
    first_costs: NDArray[np.float64]


def _solve(
    robot: NDArray[np.float64],
    between: NDArray[np.float64],
    prob: NDArray[np.float64],
    success_cost: float,
    exploration_cost: float,
) -> _Tables:
    """Fill the backward DP table for validated, clamped inputs of size n >= 1."""
    n = robot.shape[0]
    size = 1 << n
    step = prob * success_cost + (1.0 - prob) * exploration_cost  # c_j, (n,)
    fail = 1.0 - prob  # (n,), > 0 after clamping
    value = np.full((n, size), np.inf)
    value[:, 0] = 0.0
    flat = value.reshape(-1)
    bits = np.left_shift(1, np.arange(n, dtype=np.int64))
    rows = np.arange(n, dtype=np.int64)
    layers = _layers(n)
    for k in range(1, n):  # |R| = k; R = the full set has no cur outside it
        masks = layers[k]
        # W[j, R] = c_j + q_j V[j, R \ {j}]; for j not in R, R ^ bit_j contains j, so V is inf there.
        w = step[:, None] + fail[:, None] * flat[rows[:, None] * size + (masks[None, :] ^ bits[:, None])]
        best = np.full((n, masks.shape[0]), np.inf)
        tmp = np.empty_like(best)
        for j in range(n):  # min-plus product: V[cur, R] = min_j D[cur, j] + W[j, R]
            np.add(w[j][None, :], between[:, j, None], out=tmp)
            np.minimum(best, tmp, out=best)
        best[((masks[None, :] >> rows[:, None]) & 1).astype(bool)] = np.inf  # cur in R: undefined
        value[:, masks] = best
    full = size - 1
    first_costs = robot + step + fail * value[rows, full ^ bits]
    return _Tables(value, between, step, fail, first_costs)


def _reconstruct(tables: _Tables, first: int) -> tuple[int, ...]:
    """The optimal order that starts with ``first``, recomputing each argmin from the table (O(n^2))."""
    n = tables.first_costs.shape[0]
    order = [first]
    remaining = ((1 << n) - 1) ^ (1 << first)
    cur = first
    while remaining:
        members = np.array([j for j in range(n) if (remaining >> j) & 1], dtype=np.int64)
        rest = remaining ^ np.left_shift(1, members)
        cand = (
            tables.distances[cur, members]
            + tables.step_cost[members]
            + tables.fail[members] * tables.value[members, rest]
        )
        cur = int(members[int(np.argmin(cand))])
        order.append(cur)
        remaining ^= 1 << cur
    return tuple(order)


def _validate(
    robot_to_frontier: ArrayLike,
    frontier_to_frontier: ArrayLike,
    probability: ArrayLike,
    success_cost: float,
    exploration_cost: float,
    eps: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    robot = np.asarray(robot_to_frontier, dtype=np.float64)
    between = np.asarray(frontier_to_frontier, dtype=np.float64)
    prob = np.asarray(probability, dtype=np.float64)
    if robot.ndim != 1:
        raise ValueError(f"robot_to_frontier must have shape (n,), got {robot.shape}")
    n = robot.shape[0]
    if n == 0:
        raise NoFrontiers("lsp_plan was given zero frontiers")
    if between.shape != (n, n):
        raise ValueError(f"frontier_to_frontier must have shape ({n}, {n}), got {between.shape}")
    if prob.shape != (n,):
        raise ValueError(f"probability must have shape ({n},), got {prob.shape}")
    if not (np.all(np.isfinite(robot)) and np.all(robot >= 0.0)):
        raise ValueError(f"robot_to_frontier must be finite and >= 0 metres, got {robot}")
    off = ~np.eye(n, dtype=bool)
    if not (np.all(np.isfinite(between[off])) and np.all(between[off] >= 0.0)):
        bad = np.argwhere(off & ~(np.isfinite(between) & (between >= 0.0)))
        raise ValueError(
            f"frontier_to_frontier must be finite and >= 0 metres off the diagonal; bad entries at {bad[:5].tolist()}"
        )
    if np.any(np.isnan(prob)) or np.any(prob < 0.0) or np.any(prob > 1.0):
        raise ValueError(f"probability must lie in [0, 1], got {prob}")
    if not (np.isfinite(success_cost) and success_cost >= 0.0):
        raise ValueError(f"success_cost must be finite and >= 0 metres, got {success_cost}")
    if not (np.isfinite(exploration_cost) and exploration_cost >= 0.0):
        raise ValueError(f"exploration_cost must be finite and >= 0 metres, got {exploration_cost}")
    if not 0.0 < eps < 0.5:
        raise ValueError(f"eps must lie in (0, 0.5), got {eps}")
    between = between.copy()
    np.fill_diagonal(between, 0.0)
    return robot, between, np.clip(prob, eps, 1.0 - eps)


def cap_frontiers(
    robot_to_frontier: NDArray[np.float64],
    probability: NDArray[np.float64],
    cap: int,
    success_cost: float = 3.0,
    exploration_cost: float = 6.0,
    always_keep: Sequence[int] = (),
) -> NDArray[np.int64]:
    """The indices (ascending) of the ``cap`` frontiers to solve over, by Smith's ratio rule.

    Frontiers are ranked by ``(d_i + p_i R_S + (1 - p_i) R_E) / p_i`` (metres per unit probability;
    smaller first, ties by index) and the ``cap`` smallest kept; indices in ``always_keep`` are kept
    regardless, displacing the worst-ranked others.

    Args:
        robot_to_frontier: (n,) metres.
        probability: (n,) in (0, 1] (already clamped).
        cap: how many to keep, >= 1.
        success_cost: R_S, metres.
        exploration_cost: R_E, metres.
        always_keep: indices that must survive (at most ``cap`` of them).

    >>> cap_frontiers(np.array([1.0, 50.0, 2.0]), np.array([0.5, 0.5, 0.01]), cap=2).tolist()
    [0, 1]
    """
    n = robot_to_frontier.shape[0]
    if cap < 1:
        raise ValueError(f"cap must be >= 1, got {cap}")
    forced = sorted({int(i) for i in always_keep})
    if any(not 0 <= i < n for i in forced):
        raise ValueError(f"always_keep indices {forced} out of range for {n} frontiers")
    if len(forced) > cap:
        raise ValueError(f"always_keep has {len(forced)} indices, more than cap={cap}")
    if n <= cap:
        return np.arange(n, dtype=np.int64)
    ratio = (
        robot_to_frontier + probability * success_cost + (1.0 - probability) * exploration_cost
    ) / probability
    ranked = [int(i) for i in np.argsort(ratio, kind="stable") if int(i) not in forced]
    keep = forced + ranked[: cap - len(forced)]
    return np.array(sorted(keep), dtype=np.int64)


def _plan(
    robot_to_frontier: ArrayLike,
    frontier_to_frontier: ArrayLike,
    probability: ArrayLike,
    success_cost: float,
    exploration_cost: float,
    eps: float,
    cap: int | None,
    always_keep: Sequence[int],
    force_first: int | None,
) -> LSPPlan:
    robot, between, prob = _validate(
        robot_to_frontier, frontier_to_frontier, probability, success_cost, exploration_cost, eps
    )
    n = robot.shape[0]
    keep_list = list(always_keep) + ([force_first] if force_first is not None else [])
    if cap is not None and n > cap:
        kept = cap_frontiers(robot, prob, cap, success_cost, exploration_cost, keep_list)
        logger.debug("lsp_plan: %d frontiers above cap %d; solving over %s", n, cap, kept.tolist())
    else:
        kept = np.arange(n, dtype=np.int64)
    if kept.shape[0] > MAX_EXACT_FRONTIERS:
        raise ValueError(
            f"exact LSP over {kept.shape[0]} frontiers needs a 2^{kept.shape[0]} table; "
            f"set cap <= {MAX_EXACT_FRONTIERS}"
        )
    tables = _solve(robot[kept], between[np.ix_(kept, kept)], prob[kept], success_cost, exploration_cost)
    if force_first is None:
        local_first = int(np.argmin(tables.first_costs))
    else:
        if not 0 <= force_first < n:
            raise ValueError(f"force_first={force_first} out of range for {n} frontiers")
        local_first = int(np.searchsorted(kept, force_first))
    ordering = tuple(int(kept[i]) for i in _reconstruct(tables, local_first))
    first_costs = np.full(n, np.nan)
    first_costs[kept] = tables.first_costs
    return LSPPlan(
        first=ordering[0],
        ordering=ordering,
        expected_cost=float(tables.first_costs[local_first]),
        first_costs=first_costs,
        considered=tuple(int(i) for i in kept),
    )


def lsp_plan(
    robot_to_frontier: ArrayLike,
    frontier_to_frontier: ArrayLike,
    probability: ArrayLike,
    success_cost: float = 3.0,
    exploration_cost: float = 6.0,
    eps: float = 1e-3,
    *,
    cap: int | None = 14,
    always_keep: Sequence[int] = (),
) -> LSPPlan:
    """Choose the frontier that minimises the expected cost of finding the target, exactly.

    Args:
        robot_to_frontier: (n,) geodesic distances in metres from the robot to each frontier waypoint.
        frontier_to_frontier: (n, n) metres, entry [i, j] is the distance from waypoint i to j (may be
            asymmetric; the diagonal is ignored).
        probability: (n,) in [0, 1], the probability of finding the target beyond each frontier;
            clamped to [eps, 1 - eps].
        success_cost: R_S, metres (paper: 3).
        exploration_cost: R_E, metres (paper: 6).
        eps: probability clamp, in (0, 0.5).
        cap: solve over at most this many frontiers (chosen by :func:`cap_frontiers`); None disables
            the cap (at most :data:`MAX_EXACT_FRONTIERS`).
        always_keep: indices that survive the cap.

    Returns:
        The plan; all indices are into the inputs.

    Raises:
        NoFrontiers: n == 0.
        ValueError: wrong shapes, NaN / negative / infinite distances, probabilities outside [0, 1].

    >>> plan = lsp_plan([2.0, 5.0], [[0.0, 4.0], [4.0, 0.0]], [0.5, 0.2])
    >>> plan.first, plan.ordering, round(plan.expected_cost, 6)
    (0, (0, 1), 11.2)
    """
    return _plan(
        robot_to_frontier,
        frontier_to_frontier,
        probability,
        success_cost,
        exploration_cost,
        eps,
        cap,
        always_keep,
        None,
    )


def expected_cost(
    ordering: Sequence[int],
    robot_to_frontier: ArrayLike,
    frontier_to_frontier: ArrayLike,
    probability: ArrayLike,
    success_cost: float = 3.0,
    exploration_cost: float = 6.0,
) -> float:
    """E(ordering) in metres straight from the formula (no clamping); for checks and plots.

    >>> round(expected_cost([1, 0], [2.0, 5.0], [[0.0, 4.0], [4.0, 0.0]], [0.5, 0.2]), 9)
    17.2
    """
    robot = np.asarray(robot_to_frontier, dtype=np.float64)
    between = np.asarray(frontier_to_frontier, dtype=np.float64)
    prob = np.asarray(probability, dtype=np.float64)
    total, survive, prev = 0.0, 1.0, None
    for k in ordering:
        d = robot[k] if prev is None else between[prev, k]
        total += survive * (d + prob[k] * success_cost + (1.0 - prob[k]) * exploration_cost)
        survive *= 1.0 - prob[k]
        prev = k
    return float(total)


@dataclass(frozen=True)
class LSPConfig:
    """Configuration of :class:`LSPPlanner`.

    Attributes:
        success_cost: R_S in metres (finite, >= 0).
        exploration_cost: R_E in metres (finite, >= 0).
        eps: probability clamp.
        cap: the most frontiers solved exactly (None: no cap, at most 18).
        hysteresis_m: keep the current target unless the best plan is cheaper than the best plan that
            starts with it by more than this many metres (0 switches on any strict improvement).
    """

    success_cost: float = 3.0
    exploration_cost: float = 6.0
    eps: float = 1e-3
    cap: int | None = 14
    hysteresis_m: float = 0.5

    def __post_init__(self) -> None:
        for name, v in (("success_cost", self.success_cost), ("exploration_cost", self.exploration_cost)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0 metres, got {v}")
        if not 0.0 < self.eps < 0.5:
            raise ValueError(f"eps must lie in (0, 0.5), got {self.eps}")
        if self.cap is not None and not 1 <= self.cap <= MAX_EXACT_FRONTIERS:
            raise ValueError(f"cap must lie in [1, {MAX_EXACT_FRONTIERS}] or be null, got {self.cap}")
        if not (math.isfinite(self.hysteresis_m) and self.hysteresis_m >= 0):
            raise ValueError(f"hysteresis_m must be a finite number >= 0, got {self.hysteresis_m}")


class LSPPlanner:
    """SemNav's planner: go to the first frontier of the minimum-expected-cost visiting order.

    ``PlanDecision.values`` are the expected costs (metres) of the best plan starting with each
    frontier (NaN where the cap left a frontier out); ``ordering`` is the plan actually followed.
    """

    config_cls: ClassVar[type[Any]] = LSPConfig

    @classmethod
    def from_config(cls, config: LSPConfig) -> LSPPlanner:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def __init__(self, config: LSPConfig | None = None) -> None:
        self.config = config or LSPConfig()

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick a frontier; raises :class:`~semnav.errors.NoFrontiers` when there are none."""
        cfg = self.config
        current = current_index(candidates, current_target_id)
        dist = candidates.distances
        args = (
            dist.robot_to_frontier,
            dist.frontier_to_frontier,
            candidates.probabilities,
            cfg.success_cost,
            cfg.exploration_cost,
            cfg.eps,
            cfg.cap,
            () if current is None else (current,),
        )
        plan = _plan(*args, None)
        index, kept = hysteresis_choice(
            plan.first_costs, plan.first, current, cfg.hysteresis_m, lower_is_better=True
        )
        if kept and index != plan.first:
            followed = _plan(*args, index)
            reason = (
                f"kept current target {current_target_id}: its plan costs {followed.expected_cost:.2f} m, "
                f"within {cfg.hysteresis_m:.2f} m of the best {plan.expected_cost:.2f} m"
            )
        else:
            followed = plan
            reason = f"minimum expected cost {plan.expected_cost:.2f} m over {len(plan.considered)} frontiers"
        return PlanDecision(
            index=index,
            frontier_id=int(candidates.ids[index]),
            values=plan.first_costs,
            value_name="expected_cost_m",
            lower_is_better=True,
            reason=reason,
            kept_current=kept,
            ordering=followed.ordering,
        )
