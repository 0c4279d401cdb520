"""LSP, greedy and nearest planners behind the Planner protocol; hysteresis; the registry."""

from __future__ import annotations

import numpy as np
import pytest

from semnav.errors import ConfigError, NoFrontiers
from semnav.interfaces import Planner
from semnav.planning import (
    GreedyConfig,
    GreedyPlanner,
    LSPConfig,
    LSPPlanner,
    NearestConfig,
    NearestFrontierPlanner,
    RankedPlanner,
)
from semnav.plans import DistanceMatrix, FrontierCandidates
from semnav.registry import PLANNERS, make


def _candidates(ids, prob, robot, between):
    return FrontierCandidates(
        np.asarray(ids), np.asarray(prob, dtype=float), DistanceMatrix.from_arrays(robot, between)
    )


def _near_far():
    # near: 2 m, P_S 0.40; far: 15 m, P_S 0.45; 14 m apart.
    # c_near = 0.4*3 + 0.6*6 = 4.8, c_far = 0.45*3 + 0.55*6 = 4.65
    # LSP (near, far) = (2 + 4.8) + 0.6 * (14 + 4.65) = 6.8 + 11.19 = 17.99
    # LSP (far, near) = (15 + 4.65) + 0.55 * (14 + 4.8) = 19.65 + 10.34 = 29.99
    return _candidates([10, 20], [0.40, 0.45], [2.0, 15.0], [[0.0, 14.0], [14.0, 0.0]])


def test_lsp_prefers_near_moderate_greedy_prefers_far_likely():
    cands = _near_far()
    lsp = LSPPlanner(LSPConfig(hysteresis_m=0.0)).choose(cands)
    greedy = GreedyPlanner(GreedyConfig(hysteresis=0.0)).choose(cands)
    assert lsp.frontier_id == 10 and lsp.index == 0
    np.testing.assert_allclose(lsp.values, [17.99, 29.99], atol=1e-12)
    assert lsp.value_name == "expected_cost_m" and lsp.lower_is_better
    assert lsp.ordering == (0, 1)
    assert greedy.frontier_id == 20
    np.testing.assert_allclose(greedy.values, [0.40, 0.45])
    assert NearestFrontierPlanner().choose(cands).frontier_id == 10


def test_planners_satisfy_protocol_and_raise_on_empty():
    empty = _candidates(np.zeros(0, dtype=np.int64), [], np.zeros(0), np.zeros((0, 0)))
    for planner in (LSPPlanner(), GreedyPlanner(), NearestFrontierPlanner()):
        assert isinstance(planner, Planner)
        with pytest.raises(NoFrontiers):
            planner.choose(empty)


def test_greedy_ties_go_to_the_nearer():
    cands = _candidates([1, 2, 3], [0.6, 0.6, 0.3], [9.0, 4.0, 1.0], np.full((3, 3), 5.0))
    assert GreedyPlanner().choose(cands).frontier_id == 2


def test_nearest_ties_go_to_the_likelier():
    cands = _candidates([1, 2, 3], [0.2, 0.7, 0.9], [3.0, 3.0, 8.0], np.full((3, 3), 5.0))
    assert NearestFrontierPlanner().choose(cands).frontier_id == 2


def _jittered_pair(step):
    """Two frontiers whose LSP costs differ by +-0.1 m, alternating with the step."""
    jitter = 0.1 if step % 2 == 0 else -0.1
    return _candidates([5, 6], [0.5, 0.5], [4.0 + jitter, 4.0 - jitter], [[0.0, 6.0], [6.0, 0.0]])


@pytest.mark.parametrize(
    "make",
    [
        lambda h: LSPPlanner(LSPConfig(hysteresis_m=0.5 if h else 0.0)),
        lambda h: NearestFrontierPlanner(NearestConfig(hysteresis_m=0.5 if h else 0.0)),
    ],
    ids=["lsp", "nearest"],
)
def test_hysteresis_stops_flipping_between_near_equal_frontiers(make):
    plain, sticky = make(False), make(True)
    plain_choices, sticky_choices = [], []
    plain_cur = sticky_cur = None
    for step in range(6):
        cands = _jittered_pair(step)
        plain_cur = plain.choose(cands, plain_cur).frontier_id
        sticky_cur = sticky.choose(cands, sticky_cur).frontier_id
        plain_choices.append(plain_cur)
        sticky_choices.append(sticky_cur)
    assert plain_choices == [6, 5, 6, 5, 6, 5]  # follows the jitter
    assert sticky_choices == [6] * 6  # sticks with its first choice
    # A clearly better frontier (2 m nearer) still wins over the current target.
    better = _candidates([5, 6], [0.5, 0.5], [2.0, 4.0], [[0.0, 6.0], [6.0, 0.0]])
    decision = sticky.choose(better, 6)
    assert decision.frontier_id == 5 and not decision.kept_current


def test_lsp_hysteresis_reports_the_followed_plan():
    cands = _candidates([5, 6, 7], [0.5, 0.5, 0.1], [4.1, 3.9, 30.0], np.full((3, 3), 6.0))
    decision = LSPPlanner(LSPConfig(hysteresis_m=0.5)).choose(cands, current_target_id=5)
    assert decision.frontier_id == 5 and decision.kept_current
    assert decision.ordering[0] == 0 and sorted(decision.ordering) == [0, 1, 2]
    assert "kept current target 5" in decision.reason


def test_greedy_hysteresis():
    sticky = GreedyPlanner(GreedyConfig(hysteresis=0.05))
    close = _candidates([1, 2], [0.50, 0.53], [3.0, 3.0], np.full((2, 2), 2.0))
    assert sticky.choose(close, 1).frontier_id == 1  # 0.03 <= 0.05: keep
    assert sticky.choose(close, None).frontier_id == 2
    clear = _candidates([1, 2], [0.50, 0.60], [3.0, 3.0], np.full((2, 2), 2.0))
    assert sticky.choose(clear, 1).frontier_id == 2  # 0.10 > 0.05: switch
    # A vanished current target is not kept.
    assert sticky.choose(close, 99).frontier_id == 2


def test_candidates_from_reachable_drop_unreachable():
    dm = DistanceMatrix(
        robot_to_frontier=np.array([1.0, 2.0]),
        frontier_to_frontier=np.array([[0.0, 3.0], [3.0, 0.0]]),
        reachable=np.array([True, False, True]),
        kept=np.array([0, 2]),
        dropped=(1,),
    )
    cands = FrontierCandidates.from_reachable([11, 12, 13], [0.1, 0.9, 0.3], dm)
    assert cands.ids.tolist() == [11, 13]
    np.testing.assert_allclose(cands.probabilities, [0.1, 0.3])
    with pytest.raises(ValueError, match="must match"):
        FrontierCandidates(np.array([1, 2, 3]), np.array([0.1, 0.2, 0.3]), dm)
    with pytest.raises(ValueError, match="unique"):
        FrontierCandidates(np.array([4, 4]), np.array([0.1, 0.2]), dm)


def test_registry_builds_each_planner_with_its_config():
    assert set(PLANNERS) == {"lsp", "greedy", "nearest"}
    lsp = make("planner", "lsp", {"success_cost": "2.5", "cap": 10})
    assert isinstance(lsp, LSPPlanner) and lsp.config == LSPConfig(success_cost=2.5, cap=10)
    assert isinstance(make("planner", "greedy"), GreedyPlanner)
    assert make("planner", "nearest", {"hysteresis_m": 1}).config == NearestConfig(hysteresis_m=1.0)
    with pytest.raises(ConfigError, match="did you mean 'lsp'"):
        make("planner", "lps")
    with pytest.raises(ConfigError, match="did you mean 'hysteresis_m'"):
        make("planner", "lsp", {"hysteresis": 1.0})
    with pytest.raises(ConfigError):
        make("planner", "lsp", {"eps": 0.7})


def test_greedy_and_nearest_are_one_ranked_planner_keyed_by_config():
    """Both registry names build the one ranked planner; the config alone sets the key and its margin."""
    greedy, nearest = make("planner", "greedy", {"hysteresis": 0.0}), make("planner", "nearest", {"hysteresis_m": 0.0})
    assert isinstance(greedy, RankedPlanner) and isinstance(nearest, RankedPlanner)
    assert type(greedy).choose is type(nearest).choose is RankedPlanner.choose
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 7))
        prob = rng.choice([0.1, 0.4, 0.7], size=m)  # few values: ties are common
        dist = rng.choice([1.0, 2.5, 4.0], size=m)
        cands = _candidates(np.arange(m) + 100, prob, dist, np.full((m, m), 1.0))
        # the rules written out: first index of the best (P_S, -distance) / (-distance, P_S)
        by_p = max(range(m), key=lambda i: (prob[i], -dist[i], -i))
        by_d = max(range(m), key=lambda i: (-dist[i], prob[i], -i))
        g, n = greedy.choose(cands), nearest.choose(cands)
        assert (g.index, g.value_name, g.lower_is_better) == (by_p, "probability", False)
        assert (n.index, n.value_name, n.lower_is_better) == (by_d, "distance_m", True)
        np.testing.assert_array_equal(g.values, prob)
        np.testing.assert_array_equal(n.values, dist)
    assert RankedPlanner(NearestConfig()).choose(_candidates([1, 2], [0.9, 0.1], [5.0, 1.0], np.ones((2, 2)))).frontier_id == 2


def test_ranked_reasons_name_the_key():
    cands = _candidates([1, 2], [0.50, 0.53], [3.0, 2.7], np.full((2, 2), 2.0))
    assert GreedyPlanner().choose(cands).reason == "highest P_S 0.530 at 2.70 m"
    assert GreedyPlanner().choose(cands, 1).reason == "kept current target 1: P_S 0.500 within 0.050 of the best 0.530"
    assert NearestFrontierPlanner().choose(cands).reason == "nearest frontier at 2.70 m"
    assert (NearestFrontierPlanner().choose(cands, 1).reason
            == "kept current target 1: 3.00 m, within 0.50 m of the nearest 2.70 m")
