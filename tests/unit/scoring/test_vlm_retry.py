"""The VLM client's retry policy and clock (semnav.vlm.retry): the waits it asks for, not the time they take."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply
from tests.unit.scoring.fake_clock import FakeClock

import semnav.vlm.http
import semnav.vlm.retry
from semnav.errors import ConfigError
from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.vlm.client import OpenAIVLMConfig
from semnav.vlm.retry import RetryPolicy, retry_after_s, status_retryable

RGB = np.zeros((8, 8, 3), np.uint8)


def test_doctests() -> None:
    for mod in (semnav.vlm.retry, semnav.vlm.http):
        result = doctest.testmod(mod)
        assert result.attempted > 0 and result.failed == 0, mod.__name__


def test_the_config_gives_one_attempt_more_than_its_retries_and_its_timeout() -> None:
    assert OpenAIVLMConfig(max_retries=2, timeout=3.5).retry_policy() == RetryPolicy(attempts=3, timeout=3.5)


@pytest.mark.parametrize("bad", [{"attempts": 0}, {"timeout": 0.0}, {"backoff": -1.0}, {"jitter": 1.0}])
def test_a_policy_out_of_range_is_refused(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        RetryPolicy(**bad)  # type: ignore[arg-type]


def test_backoff_doubles_up_to_its_cap_and_jitter_only_shortens() -> None:
    p = RetryPolicy(backoff=0.5, max_backoff=8.0, jitter=0.25)
    assert [p.backoff_s(n, rand=0.0) for n in range(6)] == [0.5, 1.0, 2.0, 4.0, 8.0, 8.0]
    assert p.backoff_s(1, rand=0.999999) == pytest.approx(0.75, abs=1e-5)


def test_the_server_names_the_wait_unless_it_is_too_long() -> None:
    p = RetryPolicy(max_retry_after=120.0)
    assert p.wait_s(0, {"retry-after": "2.5"}) == 2.5
    assert p.wait_s(0, {"retry-after-ms": "250", "retry-after": "9"}) == 0.25
    assert p.wait_s(0, {"retry-after": "121"}) is None
    assert p.wait_s(0, {"retry-after": "Wed, 21 Oct 2015 07:28:10 GMT"}, now=1445412480.0) == 10.0
    assert retry_after_s({"retry-after": "soon"}) is None
    assert not status_retryable(429, {"retry-after": "121"}, p)


def test_an_injected_policy_and_clock_decide_the_attempts_and_waits(chat_server: ChatServer) -> None:
    chat_server.default = Reply(status=503)
    clock = FakeClock()
    policy = RetryPolicy(attempts=3, backoff=0.2, jitter=0.0, timeout=2.0)
    scorer = OpenAIVLMScorer(model="m", base_url=chat_server.url, api_key=TEST_KEY, max_retries=9, clock=clock,
                             retry=policy)
    assert scorer.score(RGB, "bed") == 0.5
    assert clock.sleeps == [0.2, 0.4] and clock.monotonic() == pytest.approx(0.6)
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures, chat_server.count) == (3, 2, 1, 3)
    scorer.close()
