from __future__ import annotations

import math

import pytest

from semnav.outcomes.metrics import EpisodeRecord, soft_spl, spl, summarize


def rec(success: bool, geo: float, p: float, d: float) -> EpisodeRecord:
    return EpisodeRecord("e", "h", "bed", "a", geo, p, d, success, True, 10, 0)


def test_spl_cases() -> None:
    assert spl(rec(True, 4.0, 5.0, 0.0)) == pytest.approx(0.8)
    assert spl(rec(True, 4.0, 3.0, 0.0)) == pytest.approx(1.0)  # shorter than l (discretisation) caps at 1
    assert spl(rec(False, 4.0, 4.0, 0.0)) == 0.0


def test_soft_spl_cases() -> None:
    # progress 1 - 1/4 = 0.75, efficiency 4/8
    assert soft_spl(rec(False, 4.0, 8.0, 1.0)) == pytest.approx(0.375)
    assert soft_spl(rec(False, 4.0, 2.0, 6.0)) == 0.0  # moved away
    assert soft_spl(rec(False, 4.0, 2.0, math.inf)) == 0.0


def test_summary_means_and_json_round_trip() -> None:
    rs = [rec(True, 4.0, 5.0, 0.0), rec(False, 2.0, 2.0, 1.0)]
    s = summarize(rs)
    assert s["episodes"] == 2
    assert s["success_rate"] == pytest.approx(0.5)
    assert s["spl"] == pytest.approx(0.4)
    assert s["soft_spl"] == pytest.approx((1.0 * 0.8 + 0.5 * 1.0) / 2)
    j = rs[1].to_json()
    assert j["spl"] == 0.0 and j["soft_spl"] == pytest.approx(0.5)
    assert EpisodeRecord.from_json(j) == rs[1]
    inf = rec(False, 4.0, 1.0, math.inf).to_json()
    assert inf["distance_to_goal"] is None
    assert EpisodeRecord.from_json(inf).distance_to_goal == math.inf
