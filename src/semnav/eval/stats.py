"""Bootstrap confidence intervals (percentile method) with :func:`scipy.stats.bootstrap`, seeded.

Every call draws its resamples from ``numpy.random.default_rng(seed)`` (:data:`SEED` unless given), so the same values
always give the same interval. A paired comparison uses ``paired=True``: scipy then resamples one
array of episode *indices* and applies it to both agents, so each resample keeps whole episodes
(resampling the two agents independently, ``paired=False``, is the unpaired interval). For the mean
difference this is the same as bootstrapping the per-episode differences.

scipy needs at least two values and says nothing useful for a sample without spread, so those
cases are answered here without it: no values give nan, one value or all-equal values give the
point interval ``[mean, mean]``.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


@functools.lru_cache(maxsize=1)
def _bootstrap() -> tuple[Callable[..., Any], str]:
    """:func:`scipy.stats.bootstrap` and the keyword that seeds it, imported on first use (``scipy.stats`` is slow
    to import, and every command imports this module). scipy >= 1.15 seeds through ``rng``; older releases
    (the floor is 1.10) through ``random_state``."""
    from scipy.stats import bootstrap

    return bootstrap, "rng" if "rng" in inspect.signature(bootstrap).parameters else "random_state"


RESAMPLES = 2000
"""Bootstrap resamples of every interval the reports give."""

CONFIDENCE = 0.95
"""Two-sided confidence level of the reports' intervals, in (0, 1)."""

SEED = 0
"""Seed of the resampling generator (the same values always give the same interval)."""

CHUNK_ELEMENTS = 4_000_000
"""Resample indices drawn at most this many at a time (bounds memory; the resamples do not depend on it)."""


def _check(resamples: int, confidence: float) -> None:
    if resamples < 1:
        raise ValueError(f"resamples must be >= 1, got {resamples}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")


@dataclass(frozen=True)
class Interval:
    """A sample mean and its bootstrap interval.

    Attributes:
        mean: the sample mean (nan when n == 0).
        lo: lower bound of the interval (nan when n == 0).
        hi: upper bound (nan when n == 0).
        n: number of values used (non-finite values are dropped).
    """

    mean: float
    lo: float
    hi: float
    n: int

    def as_dict(self, digits: int = 4) -> dict[str, float | int | None]:
        """JSON form, rounded; nan becomes None."""

        def r(x: float) -> float | None:
            return round(x, digits) if math.isfinite(x) else None

        return {"mean": r(self.mean), "lo": r(self.lo), "hi": r(self.hi), "n": self.n}


def _mean(x: NDArray[np.float64], axis: int = -1) -> NDArray[np.float64]:
    return np.mean(x, axis=axis)


def _mean_difference(a: NDArray[np.float64], b: NDArray[np.float64], axis: int = -1) -> NDArray[np.float64]:
    return np.mean(b - a, axis=axis)


def _scipy_bootstrap(samples: tuple[NDArray[np.float64], ...], statistic: Callable[..., Any], paired: bool,
                     resamples: int, confidence: float, seed: int) -> Any:
    """:func:`scipy.stats.bootstrap` (percentile method) of ``samples`` (each 1-D, n >= 2)."""
    n = samples[0].size
    bootstrap, keyword = _bootstrap()
    kwargs: dict[str, Any] = {keyword: np.random.default_rng(seed)}
    return bootstrap(samples, statistic, n_resamples=resamples, batch=max(1, CHUNK_ELEMENTS // n),
                     vectorized=True, paired=paired, axis=-1, confidence_level=confidence,
                     alternative="two-sided", method="percentile", **kwargs)


def bootstrap_means(values: ArrayLike, resamples: int = RESAMPLES, seed: int = SEED) -> NDArray[np.float64]:
    """Means of ``resamples`` resamples (with replacement) of the 1-D ``values``, drawn from ``seed``.

    The bootstrap distribution :func:`bootstrap_ci` takes its percentiles of (same seed, same draws).

    Returns:
        (resamples,) float64.

    Raises:
        ValueError: no values, or ``resamples`` < 1.
    """
    _check(resamples, CONFIDENCE)
    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size == 0:
        raise ValueError("no values to resample")
    if v.size == 1:  # every resample is the value itself (scipy refuses a single value)
        return np.full(resamples, v[0], dtype=np.float64)
    res = _scipy_bootstrap((v,), _mean, False, resamples, CONFIDENCE, seed)
    return np.asarray(res.bootstrap_distribution, dtype=np.float64)


def _interval(mean: float, lo: float, hi: float, n: int) -> Interval:
    """An interval whose bounds bracket ``mean`` when they miss it only by float rounding."""
    tol = 1e-12 * max(1.0, abs(mean))
    if mean < lo <= mean + tol:
        lo = mean
    if mean - tol <= hi < mean:
        hi = mean
    return Interval(mean, float(lo), float(hi), n)


def _degenerate(v: NDArray[np.float64]) -> Interval | None:
    """The interval of a sample scipy cannot or need not resample: empty, one value, no spread."""
    if v.size == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    if v.size == 1 or np.all(v == v[0]):
        m = float(v[0])
        return Interval(m, m, m, int(v.size))
    return None


def bootstrap_ci(values: ArrayLike, resamples: int = RESAMPLES, confidence: float = CONFIDENCE,
                 seed: int = SEED) -> Interval:
    """Mean of ``values`` with its percentile bootstrap interval; non-finite values are dropped.

    ``resamples`` resamples drawn from ``seed``, two-sided at ``confidence``; the reports use the
    defaults (:data:`RESAMPLES`, :data:`CONFIDENCE`, :data:`SEED`).

    >>> iv = bootstrap_ci([0.0, 1.0, 1.0, 1.0])
    >>> iv.mean, iv.lo <= 0.75 <= iv.hi, iv.n
    (0.75, True, 4)
    """
    _check(resamples, confidence)
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    special = _degenerate(v)
    if special is not None:
        return special
    ci = _scipy_bootstrap((v,), _mean, False, resamples, confidence, seed).confidence_interval
    return _interval(float(v.mean()), float(ci.low), float(ci.high), int(v.size))


def paired_difference_ci(a: ArrayLike, b: ArrayLike, resamples: int = RESAMPLES, confidence: float = CONFIDENCE,
                         seed: int = SEED) -> Interval:
    """Mean of the per-episode difference ``b - a`` with a paired percentile bootstrap interval.

    Args:
        a: (n,) per-episode values of the reference agent.
        b: (n,) values of the other agent on the same episodes, same order.
        resamples: bootstrap resamples (>= 1).
        confidence: two-sided confidence level, in (0, 1).
        seed: seed of the resampling generator.

    Pairs where either value is non-finite are dropped.

    Raises:
        ValueError: ``a`` and ``b`` differ in length, or a setting out of its range.
    """
    _check(resamples, confidence)
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"paired values need the same length, got {x.size} and {y.size}")
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    d = y - x
    special = _degenerate(d)
    if special is not None:
        return special
    ci = _scipy_bootstrap((x, y), _mean_difference, True, resamples, confidence, seed).confidence_interval
    return _interval(float(d.mean()), float(ci.low), float(ci.high), int(d.size))


__all__ = ["CHUNK_ELEMENTS", "CONFIDENCE", "RESAMPLES", "SEED", "Interval", "bootstrap_ci", "bootstrap_means", "paired_difference_ci"]
