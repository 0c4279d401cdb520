"""Bootstrap intervals: contain the mean, narrow with n, cover the truth, are seeded; paired differences."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from semnav.eval import stats as semnav_stats
from semnav.eval.stats import CONFIDENCE, RESAMPLES, SEED, bootstrap_ci, bootstrap_means, paired_difference_ci


def test_interval_contains_the_mean_and_narrows_with_n() -> None:
    rng = np.random.default_rng(3)
    widths = []
    for n in (50, 200, 800):
        x = (rng.random(n) < 0.4).astype(float)
        iv = bootstrap_ci(x)
        assert iv.lo < iv.mean < iv.hi and iv.n == n
        assert iv.mean == pytest.approx(x.mean())
        widths.append(iv.hi - iv.lo)
    # the width shrinks like 1/sqrt(n): about halves for 4x the episodes
    assert widths[1] < 0.7 * widths[0] and widths[2] < 0.7 * widths[1]
    # and matches the normal approximation 2 * 1.96 * sqrt(p (1 - p) / n) within 25%
    assert widths[2] == pytest.approx(2 * 1.96 * math.sqrt(0.24 / 800), rel=0.25)


def test_interval_contains_the_mean_for_skewed_samples() -> None:
    rng = np.random.default_rng(8)
    for n in (2, 3, 5, 10, 40):
        for _ in range(20):
            x = rng.exponential(size=n) ** 3
            iv = bootstrap_ci(x, resamples=300, seed=int(rng.integers(1000)))
            assert iv.lo <= iv.mean <= iv.hi
            # resample means lie within the sample's range (up to the rounding of a mean)
            assert x.min() * (1 - 1e-12) <= iv.lo and iv.hi <= x.max() * (1 + 1e-12)


def test_is_scipy_percentile_bootstrap_at_the_configured_level() -> None:
    x = np.random.default_rng(4).random(40)
    ref = stats.bootstrap((x,), np.mean, n_resamples=999, confidence_level=0.9, method="percentile",
                          rng=np.random.default_rng(7))
    iv = bootstrap_ci(x, resamples=999, confidence=0.9, seed=7)
    assert (iv.lo, iv.hi) == pytest.approx((ref.confidence_interval.low, ref.confidence_interval.high), abs=1e-12)
    # the same draws as bootstrap_means, whose percentiles the interval is
    lo, hi = np.quantile(bootstrap_means(x, resamples=999, seed=7), [0.05, 0.95])
    assert (iv.lo, iv.hi) == pytest.approx((lo, hi), abs=1e-12)
    # a lower confidence level gives a strictly narrower interval
    half = bootstrap_ci(x, resamples=999, confidence=0.5, seed=7)
    assert iv.lo < half.lo < half.hi < iv.hi


def test_two_point_sample_has_the_hand_computed_interval() -> None:
    # resample means of [0, 1] are 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4: the 2.5% and 97.5%
    # quantiles are 0 and 1
    iv = bootstrap_ci([0.0, 1.0])
    assert (iv.mean, iv.lo, iv.hi) == (0.5, 0.0, 1.0)
    m = bootstrap_means(np.array([0.0, 1.0]), resamples=20000)
    assert np.mean(m == 0.5) == pytest.approx(0.5, abs=0.02)
    assert np.mean(m == 0.0) == pytest.approx(0.25, abs=0.02)


def test_coverage_of_the_true_mean() -> None:
    rng = np.random.default_rng(11)
    hits = 0
    trials = 200
    for _ in range(trials):
        x = (rng.random(100) < 0.3).astype(float)
        iv = bootstrap_ci(x, resamples=500)
        hits += iv.lo <= 0.3 <= iv.hi
    assert 0.88 <= hits / trials <= 0.99


def test_deterministic_by_seed_and_independent_of_chunking(monkeypatch: pytest.MonkeyPatch) -> None:
    x = np.random.default_rng(0).random(30)
    assert bootstrap_ci(x) == bootstrap_ci(x)
    assert bootstrap_ci(x, seed=1) != bootstrap_ci(x, seed=2)
    a = bootstrap_means(x, resamples=100, seed=3)
    assert np.array_equal(a, bootstrap_means(x, resamples=100, seed=3))
    assert not np.array_equal(a, bootstrap_means(x, resamples=100, seed=4))
    # resamples drawn in several chunks (7 resamples of 30 at a time) are the same resamples
    monkeypatch.setattr(semnav_stats, "CHUNK_ELEMENTS", 30 * 7)
    chunked = bootstrap_means(x, resamples=100, seed=3)
    assert chunked.shape == (100,) and np.array_equal(chunked, a)
    assert np.all((a >= x.min()) & (a <= x.max())) and np.ptp(a) > 0


def test_degenerate_samples_are_answered_without_scipy_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = bootstrap_ci([0.7] * 10)
        assert (c.mean, c.lo, c.hi, c.n) == (0.7, 0.7, 0.7, 10)
        one = bootstrap_ci([2.0])
        assert (one.mean, one.lo, one.hi, one.n) == (2.0, 2.0, 2.0, 1)
        assert np.array_equal(bootstrap_means([2.0], resamples=5), np.full(5, 2.0))
        # non-finite values are dropped: one finite value left
        assert bootstrap_ci([math.nan, 3.0, math.inf]) == bootstrap_ci([3.0])
        e = bootstrap_ci([math.inf, math.nan])
        assert e.n == 0 and math.isnan(e.mean) and e.as_dict() == {"mean": None, "lo": None, "hi": None, "n": 0}
        assert bootstrap_ci([]).n == 0
        d0 = paired_difference_ci([], [])
        assert d0.n == 0 and math.isnan(d0.lo) and math.isnan(d0.hi)
        d1 = paired_difference_ci([1.0], [3.5])
        assert (d1.mean, d1.lo, d1.hi, d1.n) == (2.5, 2.5, 2.5, 1)
    with pytest.raises(ValueError):
        bootstrap_means([])
    with pytest.raises(ValueError, match="resamples"):
        bootstrap_ci([0.0, 1.0], resamples=0)
    with pytest.raises(ValueError, match="confidence"):
        paired_difference_ci([0.0, 1.0], [1.0, 0.0], confidence=1.0)


def test_the_reports_constants() -> None:
    assert (RESAMPLES, CONFIDENCE, SEED) == (2000, 0.95, 0)
    x = np.random.default_rng(2).random(20)
    assert bootstrap_ci(x) == bootstrap_ci(x, resamples=2000, confidence=0.95, seed=0)


def _unpaired_difference_ci(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The interval of mean(b) - mean(a) when the two agents are resampled independently."""
    res = stats.bootstrap((a, b), lambda x, y, axis=-1: np.mean(y, axis=axis) - np.mean(x, axis=axis),
                          n_resamples=RESAMPLES, confidence_level=CONFIDENCE, method="percentile",
                          paired=False, rng=np.random.default_rng(SEED))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def test_paired_interval_is_narrower_than_unpaired_for_correlated_agents() -> None:
    rng = np.random.default_rng(5)
    difficulty = rng.random(200)  # shared per-episode difficulty: the agents' values are correlated
    a = difficulty + rng.normal(0.0, 0.05, 200)
    b = difficulty + 0.03 + rng.normal(0.0, 0.05, 200)
    paired = paired_difference_ci(a, b)
    assert paired.mean == pytest.approx(float(np.mean(b - a)))
    assert paired.lo < paired.mean < paired.hi
    assert paired.lo > 0.0  # the improvement is detected when pairs are kept
    lo, hi = _unpaired_difference_ci(a, b)
    assert lo < 0.0 < hi  # and lost when they are not
    assert (paired.hi - paired.lo) < 0.5 * (hi - lo)
    # breaking the pairing keeps the mean difference but widens the paired interval to about unpaired
    shuffled = paired_difference_ci(a, rng.permutation(b))
    assert shuffled.mean == pytest.approx(paired.mean)
    assert (shuffled.hi - shuffled.lo) == pytest.approx(hi - lo, rel=0.2)


def test_paired_equals_bootstrap_of_per_episode_differences() -> None:
    rng = np.random.default_rng(9)
    a, b = rng.random(50), rng.random(50)
    for seed in (0, 1):
        p, d = paired_difference_ci(a, b, resamples=500, seed=seed), bootstrap_ci(b - a, resamples=500, seed=seed)
        assert (p.mean, p.lo, p.hi, p.n) == pytest.approx((d.mean, d.lo, d.hi, d.n), abs=1e-12)
    assert paired_difference_ci(a, b) == paired_difference_ci(a, b)
    assert paired_difference_ci(a, b, seed=1) != paired_difference_ci(a, b, seed=2)


def test_paired_constant_difference_nan_pairs_and_lengths() -> None:
    a = np.random.default_rng(5).random(60)
    iv = paired_difference_ci(a, a + 0.1)
    # a constant per-episode difference has no spread at all when resampled in pairs
    assert iv.mean == pytest.approx(0.1) and iv.lo == pytest.approx(0.1) and iv.hi == pytest.approx(0.1)
    unpaired_width = bootstrap_ci(a + 0.1).hi - bootstrap_ci(a + 0.1).lo
    assert unpaired_width > 0.1
    b = np.array([1.0, 0.0, 1.0, math.nan])
    d = paired_difference_ci(np.array([0.0, 0.0, 1.0, 1.0]), b)
    assert d.n == 3 and d.mean == pytest.approx(1.0 / 3.0)
    with pytest.raises(ValueError):
        paired_difference_ci([1.0, 2.0], [1.0])
