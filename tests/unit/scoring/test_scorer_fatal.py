"""Scorer faults that must stop a run (issue 13, item 2) and quiet, credential-free logs (item 7).

Every test talks to a real HTTP server on 127.0.0.1 started inside the test (see conftest.py) or to
a closed port there; no other address is contacted.
"""

from __future__ import annotations

import logging
import pickle
import socket
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply
from tests.unit.scoring.fake_clock import FakeClock
from tests.waiting import HANG_GUARD_S, wait_for

from semnav.datatypes import Fallback
from semnav.errors import ConfigError, SemNavError, VLMEndpointError, VLMFailureRateExceeded, VLMFatalError
from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.vlm.client import OpenAIVLMConfig
from semnav.vlm.http import QUIETED_LOGGERS

SECRET = "pa55-Secret-in-url"


def rgb(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, size=(16, 16, 3), dtype=np.uint8)


def with_credentials(url: str) -> str:
    """``url`` with ``user:SECRET@`` in front of the host."""
    scheme, rest = url.split("://", 1)
    return f"{scheme}://user:{SECRET}@{rest}"


def make(url: str, **kw: Any) -> OpenAIVLMScorer:
    """A scorer on ``url`` whose retry waits go to a :class:`FakeClock` (``scorer.client.clock``)."""
    args: dict[str, Any] = {"model": "test-vlm", "base_url": url, "api_key": TEST_KEY, "timeout": 2.0,
                            "clock": FakeClock()}
    args.update(kw)
    return OpenAIVLMScorer(**args)


def waits(scorer: OpenAIVLMScorer) -> list[float]:
    """The retry waits the scorer's client asked its fake clock for, in seconds."""
    clock = scorer.client.clock
    assert isinstance(clock, FakeClock)
    return clock.sleeps


def assert_one_clean_line(err: BaseException, url: str) -> None:
    """One line, names ``scheme://host:port/path`` of the endpoint, holds neither key nor credentials."""
    msg = str(err)
    assert "\n" not in msg
    assert f"{url}/chat/completions" in msg
    assert TEST_KEY not in msg and TEST_KEY[8:24] not in msg
    assert SECRET not in msg and "user:" not in msg


def _closed_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def every_nth_fails(fails: Callable[[int], bool], status: int = 500) -> Callable[[dict[str, Any]], Reply]:
    """A server reply function: request ``i`` (from 0) gets ``status`` when ``fails(i)``, else "0.7"."""
    lock = threading.Lock()
    n = [0]

    def reply(_body: dict[str, Any]) -> Reply:
        with lock:
            i = n[0]
            n[0] += 1
        return Reply(status=status) if fails(i) else Reply(content="0.7")

    return reply


@pytest.fixture(autouse=True)
def _restore_logger_levels() -> Iterator[None]:
    """Building a scorer sets levels on the HTTP loggers: put them back after each test."""
    saved = {name: logging.getLogger(name).level for name in QUIETED_LOGGERS}
    yield
    for name, level in saved.items():
        logging.getLogger(name).setLevel(level)


# ----------------------------------------------------------------------------- fail fast
@pytest.mark.parametrize(("status", "what"), [(401, "rejected the API key"), (403, "refused access")])
def test_auth_error_aborts_at_once_with_one_line(chat_server: ChatServer, status: int, what: str) -> None:
    chat_server.default = Reply(status=status)
    scorer = make(with_credentials(chat_server.url))  # default max_retries=3: nothing may wait for them
    with pytest.raises(VLMEndpointError, match=what) as exc:
        scorer.score(rgb(0), "bed")
    # the default 3 retries would wait 0.5 s doubling (less 25 % jitter): no wait at all here
    assert waits(scorer) == []
    assert chat_server.count == 1 and scorer.usage().retries == 0
    assert_one_clean_line(exc.value, chat_server.url)
    assert exc.value.exit_code == 3 and isinstance(exc.value, SemNavError)
    # later calls raise the same at once and send nothing
    with pytest.raises(VLMEndpointError, match=what):
        scorer.score(rgb(1), "bed")
    assert chat_server.count == 1
    scorer.close()


def test_auth_error_after_successes_still_aborts(chat_server: ChatServer) -> None:
    chat_server.push(Reply(content="0.2"), Reply(content="0.3"), Reply(status=401))
    scorer = make(chat_server.url)
    assert scorer.score(rgb(0), "bed") == pytest.approx(0.2)
    assert scorer.score(rgb(1), "bed") == pytest.approx(0.3)
    with pytest.raises(VLMEndpointError, match="HTTP 401"):
        scorer.score(rgb(2), "bed")


def test_unknown_model_aborts_at_once(chat_server: ChatServer) -> None:
    chat_server.default = Reply(status=404, body=b'{"error": {"message": "model \'no-such-vlm\' not found"}}')
    scorer = make(chat_server.url, model="no-such-vlm")
    with pytest.raises(VLMEndpointError, match=r"HTTP 404 Not Found: no model 'no-such-vlm' there") as exc:
        scorer.score(rgb(0), "tv_monitor")
    assert chat_server.count == 1 and waits(scorer) == []
    assert_one_clean_line(exc.value, chat_server.url)


def test_wrong_base_url_path_aborts(chat_server: ChatServer) -> None:
    url = chat_server.url.replace("/v1", "/wrong")  # the test server answers 404 off /v1/chat/completions
    with pytest.raises(VLMEndpointError, match="base_url is wrong") as exc:
        make(url).score(rgb(0), "bed")
    assert_one_clean_line(exc.value, url)


@pytest.mark.network
def test_closed_port_aborts_at_once_with_one_line() -> None:
    url = f"http://127.0.0.1:{_closed_port()}/v1"
    scorer = make(with_credentials(url), max_retries=3, timeout=20.0)
    with pytest.raises(VLMEndpointError, match="cannot connect to the VLM endpoint") as exc:
        scorer.score(rgb(0), "bed")
    assert waits(scorer) == []  # retrying would wait 0.5 + 1 + 2 s less up to 25 % jitter
    assert scorer.usage().requests == 1 and scorer.usage().retries == 0
    assert_one_clean_line(exc.value, url)


def test_score_batch_raises_the_fatal_error(chat_server: ChatServer) -> None:
    chat_server.default = Reply(status=401)
    scorer = make(chat_server.url, max_concurrency=3)
    with pytest.raises(VLMEndpointError):
        scorer.score_batch([rgb(i) for i in range(6)], "bed")
    assert chat_server.count <= 3  # only the requests already in flight when the first 401 came back


@pytest.mark.parametrize("status", [400, 422])
def test_other_client_errors_still_fall_back(chat_server: ChatServer, status: int) -> None:
    chat_server.default = Reply(status=status)
    scorer = make(chat_server.url)
    assert scorer.score(rgb(0), "bed") == 0.5
    assert scorer.usage().failures == 1


# ----------------------------------------------------------------------------- failure-rate threshold
def test_30_percent_500s_over_50_calls_raise_the_threshold_error(chat_server: ChatServer) -> None:
    chat_server.default = every_nth_fails(lambda i: i % 10 < 3)  # 3 of every 10 requests: HTTP 500
    scorer = make(chat_server.url, max_retries=0)
    results: list[float] = []
    with pytest.raises(VLMFailureRateExceeded) as exc:
        for i in range(50):
            results.append(scorer.score(rgb(i), "bed"))
    # failures at calls 1-3, 11-13, 21-23, 31-32: the 11th (> 20 % of 50) is call 32
    assert len(results) == 31
    assert scorer.usage().failures == 11 and scorer.usage().calls == 32
    msg = str(exc.value)
    assert_one_clean_line(exc.value, chat_server.url)
    assert "11 of the last 50 calls returned the fallback score 0.5" in msg
    assert "22% > max_failure_rate 20%" in msg and "last failure: HTTP 500" in msg and "stopping the run" in msg
    assert exc.value.exit_code == 3
    sent = chat_server.count
    with pytest.raises(VLMFailureRateExceeded):  # sticky, without a request
        scorer.score(rgb(99), "bed")
    assert chat_server.count == sent


def test_below_threshold_the_run_goes_on(chat_server: ChatServer) -> None:
    # exactly 20 %: every window of 50 consecutive calls holds 10 failures, which is not above 20 %
    chat_server.default = every_nth_fails(lambda i: i % 10 < 2)
    scorer = make(chat_server.url, max_retries=0)
    values = [scorer.score(rgb(i), "bed") for i in range(120)]
    assert values.count(0.5) == 24 and values.count(0.7) == 96
    assert scorer.usage().failures == 24


def test_failures_spread_out_never_accumulate(chat_server: ChatServer) -> None:
    # 15 failures in total, but never more than 10 within 50 consecutive calls
    chat_server.default = every_nth_fails(lambda i: i % 10 == 0)
    scorer = make(chat_server.url, max_retries=0)
    for i in range(150):
        scorer.score(rgb(i), "bed")
    assert scorer.usage().failures == 15


def test_threshold_is_configurable(chat_server: ChatServer) -> None:
    chat_server.default = every_nth_fails(lambda i: i % 10 < 3)
    lenient = make(chat_server.url, max_retries=0, max_failure_rate=0.4)
    for i in range(60):
        lenient.score(rgb(i), "bed")
    strict = make(chat_server.url, max_retries=0, max_failure_rate=0.1, failure_window=10)
    with pytest.raises(VLMFailureRateExceeded, match=r"2 of the last 10 calls"):
        for i in range(10):
            strict.score(rgb(i), "bed")
    never = make(chat_server.url, max_retries=0, max_failure_rate=1.0)
    chat_server.default = Reply(status=500)
    assert [never.score(rgb(i), "bed") for i in range(60)] == [0.5] * 60


def test_unparsable_answers_count_towards_the_threshold(chat_server: ChatServer) -> None:
    chat_server.default = Reply(content="I cannot tell from this image.")
    scorer = make(chat_server.url)
    with pytest.raises(VLMFailureRateExceeded, match="an answer without a single likelihood"):
        for i in range(50):
            scorer.score(rgb(i), "bed")
    assert scorer.usage().parse_failures == 11


def test_threshold_settings_are_config_fields_and_checked() -> None:
    cfg = OpenAIVLMConfig()
    assert (cfg.max_failure_rate, cfg.failure_window) == (0.2, 50)
    for bad in ({"max_failure_rate": -0.1}, {"max_failure_rate": 1.5}, {"failure_window": 0}):
        with pytest.raises(ConfigError):
            OpenAIVLMConfig(**bad)  # type: ignore[arg-type]


def test_make_scorer_takes_the_threshold_settings(chat_server: ChatServer) -> None:
    from semnav.registry import make

    scorer = make("scorer", "openai", {"base_url": chat_server.url, "max_failure_rate": 0.5, "failure_window": 20})
    assert isinstance(scorer, OpenAIVLMScorer)
    assert (scorer.config.max_failure_rate, scorer.config.failure_window) == (0.5, 20)


@pytest.mark.parametrize("cls", [VLMEndpointError, VLMFailureRateExceeded])
def test_fatal_errors_pickle_with_their_class_and_exit_code(cls: type[VLMFatalError]) -> None:
    e = pickle.loads(pickle.dumps(cls("the VLM endpoint http://127.0.0.1:1/v1/chat/completions said no")))
    assert type(e) is cls and e.exit_code == 3 and "127.0.0.1:1" in str(e)


# ----------------------------------------------------------------------------- logging (item 7)
def test_http_loggers_are_quiet_by_default(chat_server: ChatServer, caplog: pytest.LogCaptureFixture) -> None:
    for name in QUIETED_LOGGERS:
        logging.getLogger(name).setLevel(logging.NOTSET)
    caplog.set_level(logging.INFO)  # the CLI's root level
    scorer = make(with_credentials(chat_server.url))
    for name in QUIETED_LOGGERS:
        assert logging.getLogger(name).level == logging.WARNING, name
    for i in range(20):
        scorer.score(rgb(i), "bed")
    assert chat_server.count == 20
    assert [r for r in caplog.records if not r.name.startswith("semnav")] == []
    assert SECRET not in caplog.text


def test_an_explicit_level_is_kept_and_urls_are_redacted(
    chat_server: ChatServer, caplog: pytest.LogCaptureFixture
) -> None:
    logging.getLogger("httpx2").setLevel(logging.INFO)  # someone wants the request lines
    caplog.set_level(logging.INFO)
    scorer = make(with_credentials(chat_server.url))
    assert logging.getLogger("httpx2").level == logging.INFO
    scorer.score(rgb(0), "bed")
    lines = [r.getMessage() for r in caplog.records if r.name == "httpx2"]
    assert lines and all(f"{chat_server.url}/chat/completions" in m for m in lines), lines
    assert SECRET not in caplog.text and "user:" not in caplog.text


def test_warnings_name_the_endpoint_without_credentials(
    chat_server: ChatServer, caplog: pytest.LogCaptureFixture
) -> None:
    chat_server.default = Reply(status=500)
    caplog.set_level(logging.DEBUG, logger="semnav")
    scorer = make(with_credentials(chat_server.url), max_retries=0)
    assert scorer.score(rgb(0), "bed") == 0.5
    assert "failed: HTTP 500" in caplog.text and chat_server.url in caplog.text
    assert SECRET not in caplog.text and SECRET not in repr(scorer)


def test_a_call_out_when_the_run_stops_ends_at_its_request_without_retry_or_warning(
    chat_server: ChatServer, caplog: pytest.LogCaptureFixture
) -> None:
    """Issue 26: after a fatal error, a call still out neither retries nor warns (after the run's last line)."""
    gate = threading.Event()

    def reply(body: dict[str, Any]) -> Reply:
        if chat_server.count == 1:  # the first request: held, then a retryable failure
            assert gate.wait(HANG_GUARD_S), "the gate never opened"
            return Reply(status=500)
        return Reply(status=401)

    chat_server.default = reply
    scorer = make(chat_server.url, max_retries=3)
    out: list[float] = []
    caplog.set_level(logging.DEBUG, logger="semnav")
    worker = threading.Thread(target=lambda: out.append(scorer.score(rgb(1), "bed")))
    worker.start()
    try:
        wait_for(lambda: chat_server.count == 1, "the first call reached the server")
        with pytest.raises(VLMEndpointError):
            scorer.score(rgb(2), "bed")  # the run stops here
    finally:
        gate.set()
        worker.join(HANG_GUARD_S)
    assert out == [0.5] and isinstance(out[0], Fallback)
    assert chat_server.count == 2 and scorer.usage().retries == 0 and waits(scorer) == []
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []
