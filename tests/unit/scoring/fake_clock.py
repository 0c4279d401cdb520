"""Clocks for the VLM client's tests: retry waits are recorded, never slept on the wall clock."""

from __future__ import annotations

import threading


class FakeClock:
    """A :class:`~semnav.vlm.retry.Clock` whose ``sleep`` only advances its own time and records the wait.

    Attributes:
        now: the clock's time in seconds (starts at 0, advanced by :meth:`sleep`).
        sleeps: every wait asked for, in order (seconds).
    """

    def __init__(self) -> None:
        self.now = 0.0
        self.sleeps: list[float] = []
        self._lock = threading.Lock()

    def monotonic(self) -> float:
        with self._lock:
            return self.now

    def sleep(self, seconds: float) -> None:
        with self._lock:
            self.sleeps.append(seconds)
            self.now += seconds


class BlockingClock(FakeClock):
    """A :class:`FakeClock` whose ``sleep`` holds the calling thread until the test calls :meth:`release`.

    ``sleeping`` is set when a thread starts waiting, so a test can act while a call waits to retry.
    """

    def __init__(self) -> None:
        super().__init__()
        self.sleeping = threading.Event()
        self._released = threading.Event()

    def sleep(self, seconds: float) -> None:
        super().sleep(seconds)
        self.sleeping.set()
        if not self._released.wait(30.0):  # a safety net against a hung test, not a timing assertion
            raise RuntimeError("BlockingClock.sleep was never released")

    def release(self) -> None:
        """Let every waiting (and every later) ``sleep`` return."""
        self._released.set()
