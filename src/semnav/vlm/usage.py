"""Usage accounting shared by every frontier scorer.

A scorer keeps a :class:`UsageCounter` (thread-safe, mutable) and hands out frozen
:class:`VLMUsage` snapshots from ``scorer.usage()`` so that the evaluation can log, difference and
sum them across workers without touching the scorer's state.
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass


@dataclass(frozen=True)
class VLMUsage:
    """A snapshot of what a scorer has done so far.

    Attributes:
        calls: ``score`` requests answered (one per image, cache hits and fallbacks included).
        requests: HTTP requests sent to the model endpoint (retries included; 0 for local scorers).
        prompt_tokens: prompt tokens the endpoint reported (0 when it reports none).
        completion_tokens: completion tokens the endpoint reported.
        failures: calls that got no usable answer (transport / HTTP / protocol errors after the
            last attempt, missing inputs such as ``labels=None`` for the simulator stand-in); each
            returned the fallback.
        parse_failures: calls whose answer held no single likelihood; each returned the fallback.
        retries: requests re-sent after a retryable error (429, 5xx, timeout, connection error).
        cache_hits: calls answered from the on-disk cache without a request.
    """

    calls: int = 0
    requests: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    failures: int = 0
    parse_failures: int = 0
    retries: int = 0
    cache_hits: int = 0

    @property
    def fallbacks(self) -> int:
        """Calls that returned the fallback value (``failures + parse_failures``)."""
        return self.failures + self.parse_failures

    def __add__(self, other: VLMUsage) -> VLMUsage:
        """Field-wise sum (e.g. of the snapshots of several evaluation workers)."""
        if not isinstance(other, VLMUsage):
            return NotImplemented
        return VLMUsage(*(a + b for a, b in zip(dataclasses.astuple(self), dataclasses.astuple(other))))

    def __sub__(self, other: VLMUsage) -> VLMUsage:
        """Field-wise difference (usage between two snapshots, e.g. of one episode)."""
        if not isinstance(other, VLMUsage):
            return NotImplemented
        return VLMUsage(*(a - b for a, b in zip(dataclasses.astuple(self), dataclasses.astuple(other))))

    def as_dict(self) -> dict[str, int]:
        """The counters as a plain dict (for JSONL records)."""
        return dataclasses.asdict(self)


_FIELDS = tuple(f.name for f in dataclasses.fields(VLMUsage))


class UsageCounter:
    """Thread-safe mutable counters behind :class:`VLMUsage` snapshots."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counts = dict.fromkeys(_FIELDS, 0)

    def add(self, **increments: int) -> None:
        """Add to one or more counters, e.g. ``add(calls=1, cache_hits=1)``.

        Raises:
            KeyError: for a name that is not a :class:`VLMUsage` field.
        """
        with self._lock:
            for name, n in increments.items():
                if name not in self._counts:
                    raise KeyError(f"unknown usage counter {name!r}; expected one of {_FIELDS}")
                self._counts[name] += int(n)

    def snapshot(self) -> VLMUsage:
        """The current counts as a frozen :class:`VLMUsage`."""
        with self._lock:
            return VLMUsage(**self._counts)
