"""`semnav ros2 bench` stops on SIGINT even when started with it ignored (a background job of a script)."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from typing import Any

import pytest

import semnav.ros2.bench as bench


class Reached(Exception):
    """Raised where the bench would start ROS 2."""


def test_a_bench_started_with_sigint_ignored_takes_sigint(monkeypatch: pytest.MonkeyPatch) -> None:
    handlers: list[Any] = []

    @contextlib.contextmanager
    def no_ros(env: dict[str, str]) -> Iterator[Any]:
        handlers.append(signal.getsignal(signal.SIGINT))
        raise Reached
        yield

    monkeypatch.setattr(bench, "ros_context", no_ros)
    monkeypatch.setattr(bench, "node_settings", lambda plan: None)
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a script's background job inherits it
    try:
        with pytest.raises(Reached):
            bench.run_over_ros(None, None, {}, None, spawn=False)  # type: ignore[arg-type]
    finally:
        signal.signal(signal.SIGINT, before)
    assert handlers == [signal.default_int_handler]
