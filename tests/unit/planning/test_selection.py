"""VLFM's selection rule: value stickiness, the acyclic enforcer, the all-cyclic fallback."""

from __future__ import annotations

import numpy as np
import pytest

from semnav.planning.selection import FrontierSelector, SelectionConfig, ranking


def _select(sel: FrontierSelector, probs: list[float], wps: list[tuple[float, float]], robot=(0.0, 0.0),
            ids: list[int] | None = None, costs: list[float] | None = None):
    p = np.array(probs)
    ids_a = np.array(ids if ids is not None else list(range(len(probs))), dtype=np.int64)
    w = np.array(wps, dtype=np.float64)
    d = np.hypot(w[:, 0] - robot[0], w[:, 1] - robot[1])
    order = ranking(np.array(costs), True) if costs is not None else ranking(p, False)
    return sel.select(order, ids_a, p, w, d, robot)


def test_sticks_while_value_plus_margin_beats_its_value_when_chosen() -> None:
    sel = FrontierSelector(SelectionConfig(rule="vlfm"))
    wps = [(1.0, 0.0), (0.0, 3.0)]
    assert _select(sel, [0.6, 0.5], wps).frontier_id == 0
    s = _select(sel, [0.595, 0.9], wps)  # 0.595 + 0.01 > 0.6: kept although frontier 1 is far better
    assert (s.frontier_id, s.reason) == (0, "sticky")
    s = _select(sel, [0.58, 0.9], wps)  # 0.58 + 0.01 < 0.595 (its value when last chosen): switch
    assert (s.frontier_id, s.reason) == (1, "ranked")


def test_the_last_frontier_is_matched_by_position_when_its_id_changed() -> None:
    sel = FrontierSelector(SelectionConfig(rule="vlfm", match_radius_m=0.5))
    _select(sel, [0.6, 0.5], [(1.0, 0.0), (0.0, 3.0)], ids=[10, 11])
    s = _select(sel, [0.6, 0.9], [(1.3, 0.0), (0.0, 3.0)], ids=[20, 21])  # 0.3 m away: the same frontier
    assert (s.frontier_id, s.reason) == (20, "sticky")
    s = _select(sel, [0.9, 0.6], [(0.0, 3.0), (3.0, 0.0)], ids=[30, 31])  # 1.7 m away: a new one
    assert s.reason == "ranked" and s.frontier_id == 30


def test_acyclic_enforcer_skips_a_repeated_state_and_falls_back_to_the_farthest() -> None:
    cfg = SelectionConfig(rule="vlfm", value_margin=-1.0)  # never sticky: only the enforcer acts
    sel = FrontierSelector(cfg)
    wps = [(1.0, 0.0), (0.0, 3.0), (5.0, 0.0)]
    assert _select(sel, [0.9, 0.5, 0.1], wps).frontier_id == 0
    s = _select(sel, [0.9, 0.5, 0.1], wps)  # same position, frontier and top-two values: cyclic
    assert (s.frontier_id, s.skipped) == (1, 1)
    assert _select(sel, [0.9, 0.5, 0.1], wps).frontier_id == 2
    s = _select(sel, [0.9, 0.5, 0.1], wps)
    assert (s.frontier_id, s.reason) == (2, "all cyclic")  # VLFM's max over distances: the farthest
    assert _select(sel, [0.9, 0.5, 0.1], wps, robot=(0.5, 0.0)).frontier_id == 0  # another position: not cyclic
    off = FrontierSelector(SelectionConfig(rule="vlfm", value_margin=-1.0, acyclic=False))  # VLFM's effective rule
    assert [_select(off, [0.9, 0.5, 0.1], wps).frontier_id for _ in range(3)] == [0, 0, 0]


def test_lsp_ranking_is_followed_and_reset_forgets() -> None:
    sel = FrontierSelector(SelectionConfig(rule="vlfm"))
    s = _select(sel, [0.9, 0.2, 0.5], [(1, 0), (2, 0), (3, 0)], costs=[7.0, 3.0, float("nan")])
    assert s.frontier_id == 1  # the cheapest plan, not the highest P_S
    sel.reset()
    assert _select(sel, [0.2, 0.9], [(2, 0), (1, 0)]).reason == "ranked"
    with pytest.raises(ValueError):
        SelectionConfig(rule="sticky")
