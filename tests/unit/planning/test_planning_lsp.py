"""The exact LSP dynamic programme against brute force and hand-computed cases."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from semnav.errors import NoFrontiers
from semnav.planning.lsp import MAX_EXACT_FRONTIERS, cap_frontiers, expected_cost, lsp_plan


def _brute_force(robot, between, prob, rs=3.0, re=6.0):
    """Minimum of E(sigma) over all orderings, and the minimum over orderings starting with each frontier."""
    n = len(robot)
    best_first = np.full(n, np.inf)
    for sigma in itertools.permutations(range(n)):
        e = expected_cost(sigma, robot, between, prob, rs, re)
        best_first[sigma[0]] = min(best_first[sigma[0]], e)
    return best_first.min(), best_first


def _random_instance(rng, n, asymmetric=False, ties=False):
    pts = rng.uniform(0.0, 20.0, size=(n + 1, 2))
    dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    if asymmetric:
        dist = dist * rng.uniform(0.5, 2.0, size=dist.shape)
    robot, between = dist[0, 1:], dist[1:, 1:].copy()
    prob = rng.uniform(0.0, 1.0, size=n)
    if ties:  # repeated probabilities and distances
        prob = np.round(prob * 2) / 2 * 0.8 + 0.1
        robot = np.round(robot / 5) * 5
        between = np.round(between / 5) * 5
    return robot, between, prob


@pytest.mark.parametrize("kind", ["symmetric", "asymmetric", "ties"])
def test_dp_equals_brute_force(kind):
    rng = np.random.default_rng({"symmetric": 1, "asymmetric": 2, "ties": 3}[kind])
    for trial in range(60):
        n = 1 + trial % 7
        robot, between, prob = _random_instance(rng, n, asymmetric=kind == "asymmetric", ties=kind == "ties")
        # Brute force on the clamped probabilities, which is what the DP optimises.
        clamped = np.clip(prob, 1e-3, 1 - 1e-3)
        want, want_first = _brute_force(robot, between, clamped)
        plan = lsp_plan(robot, between, prob)
        assert plan.expected_cost == pytest.approx(want, abs=1e-9)
        np.testing.assert_allclose(plan.first_costs, want_first, atol=1e-9)
        # The returned ordering is a permutation that attains the optimum.
        assert sorted(plan.ordering) == list(range(n))
        assert plan.first == plan.ordering[0]
        assert expected_cost(plan.ordering, robot, between, clamped) == pytest.approx(want, abs=1e-9)


def test_two_frontiers_by_hand():
    # c_0 = 0.5*3 + 0.5*6 = 4.5, c_1 = 0.2*3 + 0.8*6 = 5.4
    # (0, 1): (2 + 4.5) + (1 - 0.5) * (4 + 5.4) = 6.5 + 4.7 = 11.2
    # (1, 0): (5 + 5.4) + (1 - 0.2) * (4 + 4.5) = 10.4 + 6.8 = 17.2
    plan = lsp_plan([2.0, 5.0], [[0.0, 4.0], [4.0, 0.0]], [0.5, 0.2])
    assert plan.first == 0
    assert plan.ordering == (0, 1)
    assert plan.expected_cost == pytest.approx(11.2, abs=1e-12)
    np.testing.assert_allclose(plan.first_costs, [11.2, 17.2], atol=1e-12)


def test_three_frontiers_by_hand_skips_the_nearest():
    # robot distances 1, 3, 3.5; D01 = D02 = 4, D12 = 1; p = 0.1, 0.5, 0.5
    # c_0 = 0.1*3 + 0.9*6 = 5.7, c_1 = c_2 = 0.5*3 + 0.5*6 = 4.5
    # (0,1,2) = (1+5.7) + 0.9*(4+4.5) + 0.45*(1+4.5) = 6.7 + 7.65 + 2.475 = 16.825 = (0,2,1)
    # (1,0,2) = (3+4.5) + 0.5*(4+5.7) + 0.45*(4+4.5) = 7.5 + 4.85 + 3.825 = 16.175
    # (1,2,0) = 7.5 + 0.5*(1+4.5) + 0.25*(4+5.7) = 7.5 + 2.75 + 2.425 = 12.675   <- optimum
    # (2,0,1) = (3.5+4.5) + 4.85 + 3.825 = 16.675
    # (2,1,0) = 8 + 2.75 + 2.425 = 13.175
    robot = [1.0, 3.0, 3.5]
    between = [[0.0, 4.0, 4.0], [4.0, 0.0, 1.0], [4.0, 1.0, 0.0]]
    plan = lsp_plan(robot, between, [0.1, 0.5, 0.5])
    assert plan.ordering == (1, 2, 0)
    assert plan.expected_cost == pytest.approx(12.675, abs=1e-12)
    np.testing.assert_allclose(plan.first_costs, [16.825, 12.675, 13.175], atol=1e-12)


def test_custom_costs_change_the_choice():
    # One frontier at 1 m with p = 0.1 and one at 3 m with p = 0.9, 10 m apart.
    # Rs = Re = 0: (0,1) = 1 + 0.9*10 = 10, (1,0) = 3 + 0.1*10 = 4 -> go to 1.
    plan = lsp_plan(
        [1.0, 3.0], [[0.0, 10.0], [10.0, 0.0]], [0.1, 0.9], success_cost=0.0, exploration_cost=0.0
    )
    assert plan.first == 1
    assert plan.expected_cost == pytest.approx(4.0, abs=1e-12)


def test_single_frontier_is_trivial():
    plan = lsp_plan([7.0], [[0.0]], [0.25])
    # 7 + 0.25*3 + 0.75*6 = 7 + 0.75 + 4.5 = 12.25
    assert plan.first == 0 and plan.ordering == (0,)
    assert plan.expected_cost == pytest.approx(12.25)


def test_probabilities_are_clamped():
    # p = 1 clamps to 0.999 and p = 0 to 0.001: c_0 = 0.999*3 + 0.001*6 = 3.003
    plan = lsp_plan([1.0, 1.0], [[0.0, 2.0], [2.0, 0.0]], [1.0, 0.0])
    c0 = 0.999 * 3 + 0.001 * 6
    c1 = 0.001 * 3 + 0.999 * 6
    assert plan.first == 0
    assert plan.expected_cost == pytest.approx(1.0 + c0 + 0.001 * (2.0 + c1), abs=1e-12)


def test_zero_frontiers_raise_named_error():
    with pytest.raises(NoFrontiers):
        lsp_plan(np.zeros(0), np.zeros((0, 0)), np.zeros(0))


@pytest.mark.parametrize(
    ("robot", "between", "prob", "match"),
    [
        ([1.0, 2.0], [[0.0, 1.0]], [0.5, 0.5], "frontier_to_frontier must have shape"),
        ([1.0, 2.0], [[0.0, 1.0], [1.0, 0.0]], [0.5], "probability must have shape"),
        ([1.0, np.nan], [[0.0, 1.0], [1.0, 0.0]], [0.5, 0.5], "robot_to_frontier must be finite"),
        ([1.0, -2.0], [[0.0, 1.0], [1.0, 0.0]], [0.5, 0.5], "robot_to_frontier must be finite"),
        ([1.0, 2.0], [[0.0, np.nan], [1.0, 0.0]], [0.5, 0.5], r"bad entries at \[\[0, 1\]\]"),
        ([1.0, 2.0], [[0.0, 1.0], [-1.0, 0.0]], [0.5, 0.5], "frontier_to_frontier must be finite"),
        ([1.0, 2.0], [[0.0, 1.0], [1.0, 0.0]], [0.5, 1.5], r"probability must lie in \[0, 1\]"),
        ([1.0, 2.0], [[0.0, 1.0], [1.0, 0.0]], [np.nan, 0.5], r"probability must lie in \[0, 1\]"),
        ([[1.0, 2.0]], [[0.0, 1.0], [1.0, 0.0]], [0.5, 0.5], r"robot_to_frontier must have shape \(n,\)"),
    ],
)
def test_invalid_inputs_raise_value_error(robot, between, prob, match):
    with pytest.raises(ValueError, match=match):
        lsp_plan(robot, between, prob)


def test_diagonal_is_ignored():
    a = lsp_plan([2.0, 5.0], [[np.nan, 4.0], [4.0, -1.0]], [0.5, 0.2])
    assert a.expected_cost == pytest.approx(11.2)


def test_cap_returns_valid_original_indices():
    rng = np.random.default_rng(7)
    robot, between, prob = _random_instance(rng, 20)
    plan = lsp_plan(robot, between, prob, cap=8)
    assert len(plan.considered) == 8
    assert set(plan.ordering) == set(plan.considered)
    assert all(0 <= i < 20 for i in plan.ordering)
    assert np.isnan(plan.first_costs).sum() == 12
    # Solving the kept subset directly gives the same plan, mapped back to the original numbering.
    kept = np.array(plan.considered)
    sub = lsp_plan(robot[kept], between[np.ix_(kept, kept)], prob[kept], cap=None)
    assert tuple(int(kept[i]) for i in sub.ordering) == plan.ordering
    assert sub.expected_cost == pytest.approx(plan.expected_cost, abs=1e-12)
    # The default cap (14) also works on 20 frontiers.
    default = lsp_plan(robot, between, prob)
    assert len(default.considered) == 14 and 0 <= default.first < 20


def test_cap_at_or_above_n_equals_uncapped():
    rng = np.random.default_rng(8)
    robot, between, prob = _random_instance(rng, 9)
    free = lsp_plan(robot, between, prob, cap=None)
    for cap in (9, 10, 14):
        capped = lsp_plan(robot, between, prob, cap=cap)
        assert capped.ordering == free.ordering
        assert capped.expected_cost == free.expected_cost


def test_cap_rule_and_always_keep():
    # ratios (d + c) / p: 0 -> (1 + 4.5)/0.5 = 11, 1 -> (50 + 4.5)/0.5 = 109, 2 -> (2 + 5.97)/0.01 = 797
    robot = np.array([1.0, 50.0, 2.0])
    prob = np.array([0.5, 0.5, 0.01])
    assert cap_frontiers(robot, prob, cap=1).tolist() == [0]
    assert cap_frontiers(robot, prob, cap=2).tolist() == [0, 1]
    assert cap_frontiers(robot, prob, cap=2, always_keep=[2]).tolist() == [0, 2]
    between = np.full((3, 3), 10.0)
    plan = lsp_plan(robot, between, prob, cap=1, always_keep=[2])
    assert plan.considered == (2,) and plan.first == 2


def test_too_many_frontiers_without_cap_is_refused():
    n = MAX_EXACT_FRONTIERS + 1
    with pytest.raises(ValueError, match="set cap"):
        lsp_plan(np.ones(n), np.ones((n, n)), np.full(n, 0.5), cap=None)


# --- Brute force over every ordering, for several (R_S, R_E), distance families and the capped DP ---------

#: (R_S, R_E) pairs: the paper's 3 / 6, the authors' public code's 1 / 1, no costs at all, and R_S > R_E.
COST_PAIRS = [(3.0, 6.0), (1.0, 1.0), (0.0, 0.0), (10.0, 2.0)]
DISTANCE_KINDS = ["plane", "random_symmetric", "random_asymmetric"]


@functools.cache
def _perms(n):
    return np.array(list(itertools.permutations(range(n))), dtype=np.int64).reshape(-1, n)


def _ordering_costs(robot, between, prob, rs, re):
    """E(sigma) for every permutation sigma of range(n), vectorised; returns (perms, costs)."""
    robot, between, prob = (np.asarray(a, dtype=np.float64) for a in (robot, between, prob))
    perms = _perms(len(robot))
    travel = np.concatenate([robot[perms[:, :1]], between[perms[:, :-1], perms[:, 1:]]], axis=1)
    step = prob * rs + (1.0 - prob) * re
    fail = 1.0 - prob[perms]
    survive = np.concatenate([np.ones((len(perms), 1)), np.cumprod(fail[:, :-1], axis=1)], axis=1)
    return perms, (survive * (travel + step[perms])).sum(axis=1)


def _best_by_first(perms, costs, n):
    """The minimum expected cost over orderings that start with each frontier, (n,)."""
    best = np.full(n, np.inf)
    np.minimum.at(best, perms[:, 0], costs)
    return best


def _instance(rng, n, kind="plane", extremes=True):
    """Random frontiers: distances from points in a 20 m square (metric) or non-metric random numbers.

    With ``extremes`` about a third of the probabilities are exactly 0 or 1 (the clamp must act).
    """
    if kind == "plane":
        pts = rng.uniform(0.0, 20.0, size=(n + 1, 2))
        dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
        robot, between = dist[0, 1:], dist[1:, 1:].copy()
    else:  # heavy-tailed independent entries: the triangle inequality fails often
        robot = rng.exponential(10.0, size=n)
        between = rng.exponential(10.0, size=(n, n))
        if kind == "random_symmetric":
            between = np.triu(between, 1) + np.triu(between, 1).T
        np.fill_diagonal(between, rng.uniform(-5.0, 5.0, size=n))  # ignored by the planner
    prob = rng.uniform(0.0, 1.0, size=n)
    if extremes:
        u = rng.uniform(size=n)
        prob[u < 1 / 6] = 0.0
        prob[u > 5 / 6] = 1.0
    return robot, between, prob


def _check_against_brute_force(plan, robot, between, prob, rs, re, eps, kept):
    """The plan over ``kept`` (indices into the inputs) is optimal among the orderings of ``kept``."""
    kept = np.asarray(kept, dtype=np.int64)
    sub = np.ix_(kept, kept)
    clamped = np.clip(prob, eps, 1.0 - eps)  # what the DP optimises
    perms, costs = _ordering_costs(robot[kept], between[sub], clamped[kept], rs, re)
    want = costs.min()
    want_first = _best_by_first(perms, costs, len(kept))
    # The reported cost is the brute-force minimum, and the chosen first frontier attains it (by cost:
    # several firsts can tie).
    assert plan.expected_cost == pytest.approx(want, abs=1e-9)
    assert plan.first in set(kept.tolist())
    local_first = int(np.searchsorted(kept, plan.first))
    assert want_first[local_first] == pytest.approx(want, abs=1e-9)
    np.testing.assert_allclose(plan.first_costs[kept], want_first, rtol=0, atol=1e-9)
    left_out = np.setdiff1d(np.arange(len(robot)), kept)
    assert np.all(np.isnan(plan.first_costs[left_out]))
    # The ordering is a permutation of the kept frontiers that attains the optimum under the formula.
    assert sorted(plan.ordering) == kept.tolist() and plan.ordering[0] == plan.first
    got = expected_cost(plan.ordering, robot, between, clamped, rs, re)
    assert got == pytest.approx(want, abs=1e-9)


@pytest.mark.parametrize("kind", DISTANCE_KINDS)
@pytest.mark.parametrize(("rs", "re"), COST_PAIRS)
def test_dp_equals_brute_force_for_each_cost_pair(rs, re, kind):
    seed = 100 + 10 * COST_PAIRS.index((rs, re)) + DISTANCE_KINDS.index(kind)
    rng = np.random.default_rng(seed)
    for n in range(1, 8):
        for trial in range(10 if n < 7 else 3):
            eps = (1e-3, 0.05)[trial % 2]
            robot, between, prob = _instance(rng, n, kind)
            plan = lsp_plan(robot, between, prob, rs, re, eps, cap=None)
            _check_against_brute_force(plan, robot, between, prob, rs, re, eps, range(n))
            assert plan.considered == tuple(range(n))
            # Below the cap the default cap changes nothing.
            capped = lsp_plan(robot, between, prob, rs, re, eps)
            assert capped.ordering == plan.ordering and capped.expected_cost == plan.expected_cost


@pytest.mark.parametrize(("rs", "re"), COST_PAIRS)
def test_capped_dp_equals_brute_force_over_the_kept_frontiers(rs, re):
    rng = np.random.default_rng(200 + COST_PAIRS.index((rs, re)))
    for n in (8, 9, 10):
        for cap in (3, 5, 7):
            for trial in range(6):
                kind = DISTANCE_KINDS[trial % len(DISTANCE_KINDS)]
                robot, between, prob = _instance(rng, n, kind)
                plan = lsp_plan(robot, between, prob, rs, re, cap=cap)
                kept = plan.considered
                assert len(kept) == cap and list(kept) == sorted(set(kept))
                assert all(0 <= i < n for i in kept)
                _check_against_brute_force(plan, robot, between, prob, rs, re, 1e-3, kept)


def test_how_often_the_cap_changes_the_first_frontier():
    """Report (not a quality bar) how often the capped first frontier differs from the exact one.

    200 instances per (n, cap): points uniform in a 20 m square, p ~ U[0, 1], the paper's R_S = 3,
    R_E = 6, default eps; seed 300 + 10 n + cap. "Worse" counts capped firsts whose best exact plan is
    costlier than the exact optimum by more than 1e-9 m; regret is that excess (metres).
    """
    lines = []
    for n in (8, 9, 10):
        for cap in (3, 5, 7):
            rng = np.random.default_rng(300 + 10 * n + cap)
            differs = worse = 0
            regret = []
            for _ in range(200):
                robot, between, prob = _instance(rng, n, "plane", extremes=False)
                exact = lsp_plan(robot, between, prob, cap=None)
                capped = lsp_plan(robot, between, prob, cap=cap)
                assert capped.first in capped.considered and len(capped.considered) == cap
                # The capped choice can never beat the exact optimum.
                excess = exact.first_costs[capped.first] - exact.expected_cost
                assert excess >= -1e-9
                differs += capped.first != exact.first
                worse += excess > 1e-9
                regret.append(max(excess, 0.0) / exact.expected_cost)
            lines.append(
                f"n={n} cap={cap}: first differs {differs / 200:.3f}, worse {worse / 200:.3f}, "
                f"mean relative regret {np.mean(regret):.4f}, max {np.max(regret):.4f}"
            )
    print("\ncap vs exact first frontier (R_S=3, R_E=6, 200 instances each):\n" + "\n".join(lines))


def test_public_code_costs_choose_differently_from_the_papers():
    """R_S = R_E = 1 vs R_S = 3, R_E = 6 must change the first frontier on some, not all, instances.

    500 instances, n = 6, points uniform in a 20 m square, p ~ U[0, 1], seed 400.
    """
    rng = np.random.default_rng(400)
    total, differs, worse = 500, 0, 0
    for _ in range(total):
        robot, between, prob = _instance(rng, 6, "plane", extremes=False)
        paper = lsp_plan(robot, between, prob, 3.0, 6.0)
        public = lsp_plan(robot, between, prob, 1.0, 1.0)
        differs += public.first != paper.first
        # By cost, so that a tie under the paper's costs does not count as a different choice.
        worse += paper.first_costs[public.first] > paper.expected_cost + 1e-9
    print(
        f"\nR_S=R_E=1 vs R_S=3,R_E=6, n=6, {total} instances: first differs {differs / total:.3f}, "
        f"(1, 1) choice suboptimal under (3, 6) {worse / total:.3f}"
    )
    assert 0 < worse < total
    assert 0 < differs < total
