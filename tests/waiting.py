"""Waiting for an event without letting the clock decide a test (import as ``tests.waiting``).

A test that needs something to happen in another thread or process (a record written, a worker started, an
answer arrived) polls for it with :func:`wait_for`. The deadline only bounds a hang: it is minutes long, and
when it passes the test fails saying which event never came; how long the event took is never asserted.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import pytest

HANG_GUARD_S = 300.0
"""Seconds after which an event that never came fails the test (a hang, not a slow machine)."""

T = TypeVar("T")


def wait_for(condition: Callable[[], T], what: str, *, until: Callable[[], bool] | None = None,
             hang_guard_s: float = HANG_GUARD_S, poll_s: float = 0.01) -> T:
    """Poll ``condition`` until it returns something true, and return that.

    Args:
        condition: checked every ``poll_s`` seconds.
        what: the event, for the failure message ("3 records in episodes.jsonl").
        until: polled too; once it is true (e.g. the process being watched has exited) the condition is
            checked one last time and its value returned, true or not (the caller says what that means).
        hang_guard_s: fail after this many seconds without the event (only a hang gets there).
        poll_s: seconds between checks.

    Returns:
        The first true value of ``condition`` (or its last value, once ``until`` is true).
    """
    deadline = time.monotonic() + hang_guard_s
    while True:
        value = condition()
        if value:
            return value
        if until is not None and until():
            return condition()
        if time.monotonic() > deadline:
            pytest.fail(f"{what}: never happened in {hang_guard_s:.0f} s (a hang)")
        time.sleep(poll_s)
