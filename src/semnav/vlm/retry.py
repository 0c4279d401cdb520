"""When a VLM request is sent again, and how long the client waits first: a policy and a clock.

The client (:class:`~semnav.vlm.client.VLMClient`) sends each attempt with the ``openai`` client's own
retries switched off and decides here whether and when to try again, so that the waits go through an
injected :class:`Clock` (tests pass a fake one and never wait on the wall clock).

The rules are those of the ``openai`` client:

* retried: HTTP 408, 409, 429 and 5xx, unless the server sends ``x-should-retry: false`` (and any
  status with ``x-should-retry: true``); timeouts; dropped connections (not a connection that cannot
  be opened: the client stops the run on that);
* not retried: a ``Retry-After`` above :attr:`RetryPolicy.max_retry_after` (two minutes);
* the wait: the server's ``retry-after-ms`` or ``Retry-After`` (seconds, or an HTTP date) when it is
  positive and at most :attr:`RetryPolicy.max_retry_after`; else ``backoff * 2**retry`` seconds, at
  most ``max_backoff``, less up to ``jitter`` (25 %) at random.
"""

from __future__ import annotations

import email.utils
import math
import random
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

from semnav.errors import ConfigError

__all__ = ["SYSTEM_CLOCK", "Clock", "RetryPolicy", "SystemClock", "retry_after_s", "status_retryable"]


class Clock(Protocol):
    """Where the client reads the time and waits (seconds)."""

    def monotonic(self) -> float:
        """Seconds on a monotonic clock (only differences mean anything)."""
        ...

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` (>= 0)."""
        ...


class SystemClock:
    """The real clock: :func:`time.monotonic` and :func:`time.sleep`."""

    def monotonic(self) -> float:  # noqa: D102 - documented on the protocol
        return time.monotonic()

    def sleep(self, seconds: float) -> None:  # noqa: D102
        time.sleep(seconds)


SYSTEM_CLOCK = SystemClock()
"""The default clock of every client."""


@dataclass(frozen=True)
class RetryPolicy:
    """How many times a request is sent, how long each may take and how long to wait between.

    Attributes:
        attempts: requests at most (the first and its retries), >= 1.
        backoff: seconds of the first wait when the server names none; doubled after each retry.
        timeout: seconds each request may take (connect, read and write each).
        max_backoff: the longest wait of the doubling backoff, in seconds.
        jitter: the share of a backoff wait taken off at random, in [0, 1).
        max_retry_after: the longest wait the server may ask for (seconds); a longer one is not retried.

    Raises:
        ConfigError: a value out of range.
    """

    attempts: int = 4
    backoff: float = 0.5
    timeout: float = 20.0
    max_backoff: float = 8.0
    jitter: float = 0.25
    max_retry_after: float = 120.0

    def __post_init__(self) -> None:
        if self.attempts < 1:
            raise ConfigError(f"attempts must be >= 1, got {self.attempts}")
        if not self.timeout > 0.0:
            raise ConfigError(f"timeout must be > 0 seconds, got {self.timeout}")
        if self.backoff < 0.0 or self.max_backoff < 0.0 or self.max_retry_after < 0.0:
            raise ConfigError("backoff, max_backoff and max_retry_after must be >= 0 seconds")
        if not 0.0 <= self.jitter < 1.0:
            raise ConfigError(f"jitter must be in [0, 1), got {self.jitter}")

    def backoff_s(self, retry: int, rand: float | None = None) -> float:
        """The wait before retry number ``retry`` (0 for the first) when the server names none.

        Args:
            retry: how many retries were sent before this one.
            rand: a number in [0, 1) for the jitter; None draws one.

        >>> RetryPolicy().backoff_s(0, rand=0.0), RetryPolicy().backoff_s(2, rand=1.0 - 1e-12) > 1.5
        (0.5, True)
        >>> RetryPolicy().backoff_s(10, rand=0.0)
        8.0
        """
        u = random.random() if rand is None else rand
        return min(self.backoff * 2.0 ** min(retry, 1000), self.max_backoff) * (1.0 - self.jitter * u)

    def wait_s(self, retry: int, headers: Mapping[str, str] | None, now: float | None = None) -> float | None:
        """Seconds to wait before retry number ``retry``, or None when the server's wait is too long.

        Args:
            retry: how many retries were sent before this one.
            headers: the failed response's headers (lower-case names), None without a response.
            now: the wall time (seconds since the epoch) an HTTP-date ``Retry-After`` is counted from.
        """
        after = retry_after_s(headers, now)
        if after is not None and after > self.max_retry_after:
            return None
        if after is not None and after > 0.0:
            return after
        return self.backoff_s(retry)


def retry_after_s(headers: Mapping[str, str] | None, now: float | None = None) -> float | None:
    """The wait a response asks for: ``retry-after-ms``, else ``retry-after`` (seconds or an HTTP date).

    >>> retry_after_s({"retry-after-ms": "10"}), retry_after_s({"retry-after": "1"}), retry_after_s({})
    (0.01, 1.0, None)
    """
    if headers is None:
        return None
    for name, divisor in (("retry-after-ms", 1000.0), ("retry-after", 1.0)):
        value = headers.get(name)
        if value is None:
            continue
        try:
            seconds = float(value) / divisor
        except ValueError:
            if name == "retry-after-ms":
                continue
            try:
                date = email.utils.parsedate_to_datetime(value)
            except (TypeError, ValueError):
                continue
            seconds = date.timestamp() - (time.time() if now is None else now)
        if math.isfinite(seconds):
            return seconds
    return None


def status_retryable(status: int, headers: Mapping[str, str] | None, policy: RetryPolicy) -> bool:
    """Whether a response of HTTP ``status`` is worth another attempt (see the module docstring).

    >>> p = RetryPolicy()
    >>> [status_retryable(s, {}, p) for s in (400, 408, 409, 429, 500, 503)]
    [False, True, True, True, True, True]
    >>> status_retryable(503, {"x-should-retry": "false"}, p), status_retryable(400, {"x-should-retry": "true"}, p)
    (False, True)
    """
    h = headers or {}
    should = h.get("x-should-retry")
    if should == "false":
        return False
    after = retry_after_s(h)
    if after is not None and after > policy.max_retry_after:
        return False
    if should == "true":
        return True
    return status in (408, 409, 429) or status >= 500
