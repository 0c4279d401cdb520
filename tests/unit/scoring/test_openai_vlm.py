"""OpenAIVLMScorer against a real chat-completions server on 127.0.0.1 (see conftest.py)."""

from __future__ import annotations

import dataclasses
import logging
import pickle
import socket
import sys
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply, hashed_reply, hashed_value
from tests.unit.scoring.fake_clock import BlockingClock, FakeClock

from semnav.errors import ConfigError, DependencyNotInstalled, VLMEndpointError
from semnav.interfaces import FrontierScorer
from semnav.scoring.openai_vlm import OpenAIVLMScorer
from semnav.vlm.client import OpenAIVLMConfig
from semnav.vlm.image import encode_jpeg, jpeg_data_url
from semnav.vlm.usage import VLMUsage

PROMPT_TV = (
    "Output only a floating point value denoting the likelihood of finding a tv if I move in this direction."
)


def small_rgb(seed: int, h: int = 24, w: int = 32) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, size=(h, w, 3), dtype=np.uint8)


FAST_RETRY = {"retry-after-ms": "10"}
"""Headers that ask the client to wait 10 ms before a retry instead of its 0.5 s doubling backoff."""


def make(server: ChatServer, **kw: object) -> OpenAIVLMScorer:
    """A scorer on ``server`` whose retry waits go to a :class:`FakeClock` (``scorer.client.clock``)."""
    args: dict[str, object] = {
        "model": "test-vlm",
        "base_url": server.url,
        "api_key": TEST_KEY,
        "timeout": 2.0,
        "clock": FakeClock(),
    }
    args.update(kw)
    return OpenAIVLMScorer(**args)  # type: ignore[arg-type]


def waits(scorer: OpenAIVLMScorer) -> list[float]:
    """The retry waits the scorer's client asked its fake clock for, in seconds."""
    clock = scorer.client.clock
    assert isinstance(clock, FakeClock)
    return clock.sleeps


# ----------------------------------------------------------------------------- the request itself
def test_request_carries_model_exact_prompt_and_jpeg_image(chat_server: ChatServer) -> None:
    chat_server.push(Reply(content="0.7", prompt_tokens=120, completion_tokens=2))
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[:, :320] = (255, 0, 0)  # left half red, right half blue (RGB)
    rgb[:, 320:] = (0, 0, 255)
    scorer = make(chat_server, max_image_side=320)
    assert scorer.score(rgb, "tv_monitor") == pytest.approx(0.7)

    assert chat_server.count == 1
    req = chat_server.requests[0]
    assert req.path == "/v1/chat/completions"
    assert req.headers["authorization"] == f"Bearer {TEST_KEY}"
    assert req.body["model"] == "test-vlm"
    assert req.body["temperature"] == 0
    msg = req.body["messages"]
    assert len(msg) == 1 and msg[0]["role"] == "user"
    text_part, image_part = msg[0]["content"]
    assert text_part == {"type": "text", "text": PROMPT_TV}
    assert image_part["type"] == "image_url"
    assert image_part["image_url"]["url"].startswith("data:image/jpeg;base64,")
    decoded = cv2.imdecode(np.frombuffer(req.image_bytes(), np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (240, 320, 3)  # max side 320, aspect kept
    b, g, r = decoded[120, 40].astype(int)  # OpenCV decodes BGR: left is red
    assert r > 200 and b < 50 and g < 50
    b, g, r = decoded[120, 280].astype(int)
    assert b > 200 and r < 50 and g < 50

    assert scorer.usage() == VLMUsage(calls=1, requests=1, prompt_tokens=120, completion_tokens=2)


@pytest.mark.parametrize(
    ("target", "name"), [("sofa", "couch"), ("plant", "potted plant"), ("toilet", "toilet")]
)
def test_prompt_uses_natural_names(chat_server: ChatServer, target: str, name: str) -> None:
    scorer = make(chat_server)
    scorer.score(small_rgb(0), target)
    text = chat_server.requests[0].body["messages"][0]["content"][0]["text"]
    assert (
        text
        == f"Output only a floating point value denoting the likelihood of finding a {name} if I move in this direction."
    )


def test_custom_template_detail_and_token_cap(chat_server: ChatServer) -> None:
    scorer = make(
        chat_server, prompt_template="How likely is a {target} here?", image_detail="low", max_tokens=5
    )
    scorer.score(small_rgb(0), "bed")
    body = chat_server.requests[0].body
    assert body["messages"][0]["content"][0]["text"] == "How likely is a bed here?"
    assert body["messages"][0]["content"][1]["image_url"]["detail"] == "low"
    assert body["max_tokens"] == 5


def test_small_images_are_not_enlarged(chat_server: ChatServer) -> None:
    scorer = make(chat_server, max_image_side=512)
    scorer.score(small_rgb(1, 30, 50), "bed")
    decoded = cv2.imdecode(np.frombuffer(chat_server.requests[0].image_bytes(), np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (30, 50, 3)


@pytest.mark.parametrize(
    ("answer", "expected"),
    [
        ("0.7", 0.7),
        ("0.70", 0.7),
        ("Likelihood: 0.7", 0.7),
        ("70%", 0.7),
        ("7/10", 0.7),
        (".7", 0.7),
        ("0.7.", 0.7),
        ("The likelihood is 0.65 (moderate)", 0.65),
        ("7 out of 10", 0.7),
        ("120%", 1.0),
        ("-0.2", 0.0),
    ],
)
def test_answers_parse_through_the_wire(chat_server: ChatServer, answer: str, expected: float) -> None:
    chat_server.default = Reply(content=answer)
    scorer = make(chat_server)
    assert scorer.score(small_rgb(0), "chair") == pytest.approx(expected)
    assert scorer.usage().parse_failures == 0


@pytest.mark.parametrize("answer", ["I cannot tell.", "", "7", "between 0.6 and 0.8", None])
def test_unparsable_answer_returns_fallback_and_counts(chat_server: ChatServer, answer: str | None) -> None:
    chat_server.default = Reply(content=answer)
    scorer = make(chat_server, fallback=0.4)
    assert scorer.score(small_rgb(0), "chair") == 0.4
    u = scorer.usage()
    assert (u.calls, u.requests, u.parse_failures, u.failures, u.retries) == (1, 1, 1, 0, 0)


# ----------------------------------------------------------------------------- faults
# Retry waits go to the scorer's fake clock (make()): the tests assert the waits asked for, never
# the wall time a call took.
def test_response_slower_than_timeout_is_retried_then_falls_back(chat_server: ChatServer) -> None:
    chat_server.default = Reply(content="0.9", delay_s=1.0)
    scorer = make(chat_server, timeout=0.3, max_retries=1)
    assert scorer.score(small_rgb(0), "bed") == 0.5
    u = scorer.usage()
    assert (u.calls, u.requests, u.retries, u.failures, u.parse_failures) == (1, 2, 1, 1, 0)
    assert chat_server.count == 2
    # one wait between the two timed-out requests: the first backoff, 0.5 s less up to 25 % jitter
    assert len(waits(scorer)) == 1 and 0.375 <= waits(scorer)[0] <= 0.5


def test_slow_first_response_then_fast_success(chat_server: ChatServer) -> None:
    chat_server.push(Reply(content="0.9", delay_s=1.2), Reply(content="0.25"))
    scorer = make(chat_server, timeout=0.5, max_retries=2)
    assert scorer.score(small_rgb(0), "bed") == pytest.approx(0.25)
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures) == (2, 1, 0)


def test_429_with_retry_after_then_success_is_retried_and_counted(chat_server: ChatServer) -> None:
    chat_server.push(Reply(status=429, headers={"Retry-After": "1"}), Reply(content="0.8"))
    scorer = make(chat_server, max_retries=3)
    assert scorer.score(small_rgb(0), "sofa") == pytest.approx(0.8)
    u = scorer.usage()
    assert (u.calls, u.requests, u.retries, u.failures) == (1, 2, 1, 0)
    assert chat_server.count == 2
    # the client numbers its attempts; the retry is what the loop counted as one
    assert [r.headers.get("x-stainless-retry-count") for r in chat_server.requests] == ["0", "1"]
    # waited the server's 1 s, not the client's own first backoff (at most 0.5 s)
    assert waits(scorer) == [1.0]


def test_retry_after_ms_is_preferred_and_a_too_long_retry_after_is_not_waited_for(chat_server: ChatServer) -> None:
    chat_server.push(Reply(status=503, headers={"retry-after-ms": "10", "Retry-After": "3"}))
    chat_server.push(Reply(status=503, headers={"Retry-After": "121"}))
    scorer = make(chat_server, max_retries=3)
    assert scorer.score(small_rgb(0), "sofa") == 0.5
    assert waits(scorer) == [0.01]  # then 121 s > two minutes: no retry
    assert (scorer.usage().requests, scorer.usage().retries, chat_server.count) == (2, 1, 2)


@pytest.mark.parametrize("max_retries", [0, 1, 3])
def test_500_until_attempts_run_out_gives_the_fallback(chat_server: ChatServer, max_retries: int) -> None:
    chat_server.default = Reply(status=500, headers=FAST_RETRY)
    scorer = make(chat_server, max_retries=max_retries, fallback=0.35)
    assert scorer.score(small_rgb(0), "chair") == 0.35
    u = scorer.usage()
    assert (u.calls, u.requests, u.retries, u.failures, u.parse_failures) == (1, max_retries + 1, max_retries, 1, 0)
    assert chat_server.count == max_retries + 1


def test_500_without_retry_after_waits_the_client_backoff(chat_server: ChatServer) -> None:
    chat_server.default = Reply(status=500)
    scorer = make(chat_server, max_retries=3)
    assert scorer.score(small_rgb(0), "chair") == 0.5
    assert (scorer.usage().requests, chat_server.count) == (4, 4)
    # 0.5 s doubling, each less up to 25 % jitter
    for wait, full in zip(waits(scorer), (0.5, 1.0, 2.0)):
        assert 0.75 * full <= wait <= full
    assert len(waits(scorer)) == 3


@pytest.mark.parametrize("status", [408, 409, 502, 503])
def test_other_retryable_statuses_are_retried(chat_server: ChatServer, status: int) -> None:
    chat_server.push(Reply(status=status, headers=FAST_RETRY))
    chat_server.default = Reply(content="0.3")
    scorer = make(chat_server, max_retries=1)
    assert scorer.score(small_rgb(0), "chair") == pytest.approx(0.3)
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures) == (2, 1, 0)


@pytest.mark.parametrize("status", [400, 422])
def test_client_errors_are_sent_once(chat_server: ChatServer, status: int) -> None:
    chat_server.default = Reply(status=status, headers=FAST_RETRY)
    scorer = make(chat_server, max_retries=5)
    assert scorer.score(small_rgb(0), "chair") == 0.5
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures) == (1, 0, 1)
    assert chat_server.count == 1


@pytest.mark.parametrize("status", [401, 403, 404])
def test_auth_and_unknown_model_errors_are_sent_once_and_raise(chat_server: ChatServer, status: int) -> None:
    chat_server.default = Reply(status=status, headers=FAST_RETRY)
    scorer = make(chat_server, max_retries=5)
    with pytest.raises(VLMEndpointError, match=f"HTTP {status}"):
        scorer.score(small_rgb(0), "chair")
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures) == (1, 0, 1)
    assert chat_server.count == 1


def test_server_can_forbid_a_retry(chat_server: ChatServer) -> None:
    chat_server.default = Reply(status=503, headers={"x-should-retry": "false"})
    scorer = make(chat_server, max_retries=3)
    assert scorer.score(small_rgb(0), "chair") == 0.5
    assert (scorer.usage().requests, chat_server.count) == (1, 1)


@pytest.mark.parametrize(
    "reply",
    [
        Reply(body=b"<html>bad gateway</html>", content_type="text/html"),
        Reply(body=b"<html>not json</html>", content_type="application/json"),
        Reply(body=b'{"id": "x", "object": "chat.completion"}'),
        Reply(body=b'{"choices": []}'),
    ],
    ids=["html", "broken-json", "no-choices", "empty-choices"],
)
def test_garbage_body_falls_back_without_retry(chat_server: ChatServer, reply: Reply) -> None:
    chat_server.default = reply
    scorer = make(chat_server, max_retries=3)
    assert scorer.score(small_rgb(0), "plant") == 0.5
    u = scorer.usage()
    assert (u.requests, u.retries, u.failures, u.parse_failures) == (1, 0, 1, 0)


def _closed_port() -> int:
    """A port on 127.0.0.1 that was just bound and closed: nothing listens there."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.network
def test_refused_connection_fails_fast_without_retries() -> None:
    url = f"http://127.0.0.1:{_closed_port()}/v1"
    # default retries (3) and backoff: retrying would wait 0.5 + 1 + 2 s less jitter
    clock = FakeClock()
    scorer = OpenAIVLMScorer(base_url=url, api_key=TEST_KEY, fallback=0.45, clock=clock)
    with pytest.raises(VLMEndpointError, match="cannot connect"):
        scorer.score(small_rgb(0), "bed")
    u = scorer.usage()
    assert (u.calls, u.requests, u.retries, u.failures) == (1, 1, 0, 1)
    assert clock.sleeps == []  # no wait for a retry
    # and again: the same error at once, without another request
    with pytest.raises(VLMEndpointError, match="cannot connect"):
        scorer.score(small_rgb(1), "bed")
    assert scorer.usage().requests == 1


def test_no_concurrency_slot_is_held_while_waiting_to_retry(chat_server: ChatServer) -> None:
    chat_server.push(Reply(status=429, headers={"Retry-After": "1"}))  # the first request only
    chat_server.default = Reply(content="0.6")
    clock = BlockingClock()
    scorer = make(chat_server, max_concurrency=1, clock=clock)
    results: dict[str, float] = {}
    first = threading.Thread(target=lambda: results.setdefault("first", scorer.score(small_rgb(0), "bed")))
    first.start()
    try:
        assert clock.sleeping.wait(10)  # the first call got its 429 and waits to retry
        # the only slot is free while it waits: a second call goes through now
        assert scorer.score(small_rgb(1), "bed") == pytest.approx(0.6)
        assert first.is_alive() and "first" not in results
    finally:
        clock.release()
        first.join(10)
    assert results["first"] == pytest.approx(0.6)
    assert clock.sleeps == [1.0] and scorer.usage().requests == 3


# ----------------------------------------------------------------------------- cache
def test_cache_hit_sends_no_request(chat_server: ChatServer, tmp_path: Path) -> None:
    chat_server.default = hashed_reply
    a = make(chat_server, cache_dir=tmp_path)
    img = small_rgb(3)
    first = a.score(img, "bed")
    assert chat_server.count == 1
    b = make(chat_server, cache_dir=tmp_path)  # a fresh scorer, same cache directory
    assert b.score(img, "bed") == first
    assert chat_server.count == 1
    assert b.usage() == VLMUsage(calls=1, cache_hits=1)
    b.score(img, "chair")  # another prompt: a new key
    b.score(small_rgb(4), "bed")  # another image: a new key
    assert chat_server.count == 3
    expected = hashed_value(jpeg_data_url(encode_jpeg(img, 512, 90)))
    assert first == pytest.approx(expected)


def test_model_and_endpoint_are_part_of_the_key(chat_server_factory, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    s1, s2 = chat_server_factory(), chat_server_factory()
    img = small_rgb(5)
    make(s1, cache_dir=tmp_path).score(img, "bed")
    make(s1, cache_dir=tmp_path, model="other-model").score(img, "bed")
    make(s2, cache_dir=tmp_path).score(img, "bed")
    assert (s1.count, s2.count) == (2, 1)


def test_replay_without_network_gives_identical_scores(chat_server_factory, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    srv = chat_server_factory()
    srv.default = hashed_reply
    srv.push(Reply(content="no idea"))  # the first image gets an unparsable answer: cached too
    images = [small_rgb(i) for i in range(5)]
    live = make(srv, cache_dir=tmp_path)
    scores = [live.score(im, "tv_monitor") for im in images]
    assert scores[0] == 0.5 and live.usage().parse_failures == 1
    url = srv.url
    srv.stop()
    replay = OpenAIVLMScorer(
        model="test-vlm", base_url=url, api_key=TEST_KEY, cache_dir=tmp_path, timeout=0.3
    )
    assert [replay.score(im, "tv_monitor") for im in images] == scores
    u = replay.usage()
    assert (u.calls, u.cache_hits, u.requests, u.failures, u.parse_failures) == (5, 5, 0, 0, 1)


def test_failures_are_not_cached(chat_server: ChatServer, tmp_path: Path) -> None:
    chat_server.push(Reply(status=500))
    chat_server.default = Reply(content="0.6")
    scorer = make(chat_server, cache_dir=tmp_path, max_retries=0)
    img = small_rgb(0)
    assert scorer.score(img, "bed") == 0.5
    assert scorer.score(img, "bed") == pytest.approx(0.6)  # asked again, not served the failure
    assert scorer.score(img, "bed") == pytest.approx(0.6)
    u = scorer.usage()
    assert (u.requests, u.failures, u.cache_hits) == (2, 1, 1)


# ----------------------------------------------------------------------------- the key stays secret
def test_key_never_in_logs_repr_config_or_cache_files(
    chat_server: ChatServer, tmp_path: Path, caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    caplog.set_level(logging.DEBUG)
    for name in ("openai", "httpx", "httpx2", "httpcore", "httpcore2", "semnav"):
        caplog.set_level(logging.DEBUG, logger=name)
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)  # the key from the environment this time
    cache_dir = tmp_path / "cache"
    chat_server.push(
        Reply(content="0.4"),
        Reply(content="garbage answer"),
        Reply(status=429, headers=FAST_RETRY),
        Reply(status=500, headers=FAST_RETRY),
        Reply(content="0.2"),
        Reply(status=400),
        Reply(body=b"<html/>", content_type="text/html"),
        Reply(delay_s=1.2),
        Reply(content="0.3"),
    )
    scorer = OpenAIVLMScorer(
        model="test-vlm",
        base_url=chat_server.url,
        cache_dir=cache_dir,
        timeout=0.5,
        max_retries=3,
    )
    for i in range(6):
        scorer.score(small_rgb(i), "toilet")
    scorer.score(small_rgb(0), "toilet")  # a cache hit
    assert chat_server.requests[0].headers["authorization"] == f"Bearer {TEST_KEY}"  # it was used...
    u = scorer.usage()
    assert u.requests == 9 and u.cache_hits == 1 and u.failures == 2 and u.parse_failures == 1
    assert len(caplog.records) > 10  # debug logging of openai/httpx/semnav was on
    assert TEST_KEY not in caplog.text  # ...but never logged
    for rec in caplog.records:
        assert TEST_KEY not in rec.getMessage()
    assert TEST_KEY not in repr(scorer) and TEST_KEY not in str(scorer.config)
    assert "api_key" not in {f.name for f in dataclasses.fields(OpenAIVLMConfig)}
    scorer.close()
    files = [p for p in cache_dir.rglob("*") if p.is_file()]
    assert files and sum(p.stat().st_size for p in files) > 0
    secret = TEST_KEY.encode()
    for p in files:
        data = p.read_bytes()
        assert secret not in data and secret[8:24] not in data, p


def test_no_key_for_openai_endpoint_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="OPENAI_API_KEY"):
        OpenAIVLMScorer()  # builds no connection: fails before any request


def test_local_endpoint_without_key_sends_placeholder(chat_server: ChatServer) -> None:
    scorer = OpenAIVLMScorer(base_url=chat_server.url)
    scorer.score(small_rgb(0), "bed")
    assert chat_server.requests[0].headers["authorization"] == "Bearer EMPTY"


# ----------------------------------------------------------------------------- batch, concurrency, contract
def test_score_batch_keeps_order_and_respects_concurrency(chat_server: ChatServer) -> None:
    def slow_hashed(body):  # type: ignore[no-untyped-def]
        r = hashed_reply(body)
        r.delay_s = 0.15
        return r

    chat_server.default = slow_hashed
    images = [small_rgb(i) for i in range(8)]
    scorer = make(chat_server, max_concurrency=2)
    scores = scorer.score_batch(images, "bed")
    expected = [round(hashed_value(jpeg_data_url(encode_jpeg(im, 512, 90))), 2) for im in images]
    assert scores == pytest.approx(expected)
    assert 1 <= chat_server.max_in_flight <= 2
    assert scorer.usage().calls == 8 and scorer.usage().requests == 8
    assert scorer.score_batch([], "bed") == []


def test_semaphore_bounds_threads_sharing_one_scorer(chat_server: ChatServer) -> None:
    from concurrent.futures import ThreadPoolExecutor

    chat_server.default = Reply(content="0.5", delay_s=0.1)
    scorer = make(chat_server, max_concurrency=3)
    with ThreadPoolExecutor(8) as pool:
        list(pool.map(lambda i: scorer.score(small_rgb(i), "bed"), range(12)))
    assert chat_server.max_in_flight <= 3
    assert scorer.usage().requests == 12


def test_contract_and_malformed_input(chat_server: ChatServer) -> None:
    scorer = make(chat_server)
    assert isinstance(scorer, FrontierScorer)
    with pytest.raises(ValueError, match="uint8"):
        scorer.score(np.zeros((4, 4, 3), np.float32), "bed")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        scorer.score(np.zeros((4, 4), np.uint8), "bed")  # type: ignore[arg-type]
    assert chat_server.count == 0
    with pytest.raises(TypeError, match="picklable"):
        pickle.dumps(scorer)


def test_from_config_round_trip(chat_server: ChatServer) -> None:
    cfg = OpenAIVLMConfig(model="m2", base_url=chat_server.url, max_retries=0, fallback=0.3)
    scorer = OpenAIVLMScorer.from_config(cfg, api_key=TEST_KEY)
    assert scorer.config == cfg
    chat_server.default = Reply(status=500)
    assert scorer.score(small_rgb(0), "bed") == 0.3


@pytest.mark.parametrize(
    "bad",
    [
        {"timeout": 0},
        {"max_retries": -1},
        {"prompt_template": "no placeholder"},
        {"fallback": 1.5},
        {"max_concurrency": 0},
    ],
)
def test_invalid_config_rejected(bad: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        OpenAIVLMConfig(**bad)  # type: ignore[arg-type]


def test_missing_openai_package_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "openai", None)  # makes `import openai` fail
    with pytest.raises(DependencyNotInstalled, match=r"semnav\[vlm\]") as info:
        OpenAIVLMScorer(base_url="http://127.0.0.1:9/v1", api_key=TEST_KEY)
    assert info.value.extra == "vlm" and "openai" in str(info.value)
