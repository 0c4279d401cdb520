"""The ``openai`` verifier against a real chat-completions server on 127.0.0.1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply

from semnav.perception.verify import OpenAIVerifier, OpenAIVerifierConfig

pytest.importorskip("openai")


def _verifier(server: ChatServer, **scorer: object) -> OpenAIVerifier:
    cfg = OpenAIVerifierConfig(scorer={"model": "test-vlm", "base_url": server.url, "timeout": 2.0, **scorer})
    return OpenAIVerifier(cfg)


def test_yes_no_and_unparsable_answers(chat_server: ChatServer, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)
    v = _verifier(chat_server, max_failure_rate=1.0)
    rgb = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    chat_server.push(Reply(content="Yes."), Reply(content="No, it is a chair."), Reply(content="I cannot tell"))
    assert v.verify(rgb, (10, 10, 60, 60), "tv_monitor") is True
    assert v.verify(rgb, (20, 10, 70, 60), "tv_monitor") is False
    assert v.verify(rgb, (30, 10, 80, 60), "tv_monitor") is None  # no yes or no: the goal is kept
    text = chat_server.requests[0].body["messages"][0]["content"][0]["text"]
    assert text == "Is there a tv in this image? Answer yes or no."
    u = v.usage()
    assert (u.calls, u.requests, u.parse_failures) == (3, 3, 1)


def test_the_cache_answers_a_repeated_question(chat_server: ChatServer, monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)
    rgb = np.random.default_rng(1).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    chat_server.default = Reply(content="no")
    assert _verifier(chat_server, cache_dir=str(tmp_path)).verify(rgb, (0, 0, 50, 50), "bed") is False
    again = _verifier(chat_server, cache_dir=str(tmp_path))
    assert again.verify(rgb, (0, 0, 50, 50), "bed") is False
    assert chat_server.count == 1 and again.usage().cache_hits == 1
