"""SIGTERM keeps its exit status when a library turns our ``Terminated`` into a plain ``KeyboardInterrupt``.

``ray.get`` / ``ray.wait`` re-raise an interrupt that lands inside them as a plain ``KeyboardInterrupt``;
the CLI must still exit 143 (128 + SIGTERM), not 130 (SIGINT).
"""

from __future__ import annotations

import os
import signal

import pytest

from semnav.cli.common import Terminated, termination_as_interrupt, termination_signal

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")


def _library_call_that_swallows() -> None:
    """Stands in for ray.wait: the signal arrives inside; the library raises a plain KeyboardInterrupt."""
    try:
        os.kill(os.getpid(), signal.SIGTERM)
    except Terminated:
        raise KeyboardInterrupt from None


def test_a_plain_interrupt_after_sigterm_reports_sigterm() -> None:
    with pytest.raises(KeyboardInterrupt) as info, termination_as_interrupt():
        _library_call_that_swallows()
    assert type(info.value) is KeyboardInterrupt
    assert termination_signal(info.value) == signal.SIGTERM


def test_terminated_carries_its_signal_and_sigint_is_none() -> None:
    with pytest.raises(Terminated) as info, termination_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
    assert termination_signal(info.value) == signal.SIGTERM
    with termination_as_interrupt():  # a new block forgets the last one's signal
        assert termination_signal(KeyboardInterrupt()) is None


def test_an_inherited_ignored_sigint_interrupts_inside_and_is_ignored_again_after() -> None:
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a background job of a script starts
    try:
        with pytest.raises(KeyboardInterrupt) as info, termination_as_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
        assert termination_signal(info.value) is None  # Ctrl-C's own exit status, 130
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, old)
