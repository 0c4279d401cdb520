"""A SemNav episode with the OpenAI-compatible scorer against a real server on 127.0.0.1 (issue 13, item 2).

A scorer that cannot give meaningful scores stops the episode with a :class:`~semnav.errors.VLMFatalError`
(401, a closed port, too many fallbacks) instead of finishing it on neutral scores; scattered failures
below the threshold let the episode finish, and its summary marks the agent.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from tests.unit.scoring.chat_server import ChatServer, Reply

from semnav.agents import make_agent
from semnav.errors import VLMEndpointError, VLMFailureRateExceeded
from semnav.eval.report import build_summary, summary_markdown
from semnav.eval.runner import run_episode
from semnav.sim.env import ObjectNavEnv


@pytest.fixture
def server() -> Iterator[ChatServer]:
    srv = ChatServer()
    yield srv
    srv.stop()


def agent_for(env: ObjectNavEnv, url: str, background: str = "auto", **scorer: Any) -> Any:
    return make_agent("semnav", env.embodiment, {"scorer": {"name": "openai", "base_url": url, **scorer},
                                                 "scoring": {"background": background}})


def failing(fails: Callable[[int], bool]) -> Callable[[dict[str, Any]], Reply]:
    lock, n = threading.Lock(), [0]

    def reply(_body: dict[str, Any]) -> Reply:
        with lock:
            i = n[0]
            n[0] += 1
        return Reply(status=500) if fails(i) else Reply(content="0.6")

    return reply


@pytest.mark.parametrize("background", ["off", "on"])
def test_wrong_key_stops_the_episode_at_the_first_score(env, episode, server: ChatServer, background: str) -> None:
    server.default = Reply(status=401)
    agent = agent_for(env, server.url, background=background)
    with pytest.raises(VLMEndpointError, match=r"rejected the API key \(HTTP 401"):
        run_episode(env, agent, episode, "semnav")
    agent.close()
    assert agent.scorer.usage().retries == 0  # stopped at once: nothing waited to be sent again
    if background == "off":
        assert server.count == 1
    else:  # the calls already in flight when the first answer came back, at most max_in_flight
        assert 1 <= server.count <= agent.config.scoring.max_in_flight


@pytest.mark.network
@pytest.mark.parametrize("background", ["off", "on"])
def test_closed_port_stops_the_episode_at_once(env, episode, background: str) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    agent = agent_for(env, f"http://127.0.0.1:{port}/v1", background=background)
    with pytest.raises(VLMEndpointError, match=f"cannot connect to the VLM endpoint http://127.0.0.1:{port}/v1"):
        run_episode(env, agent, episode, "semnav")
    agent.close()
    requests = agent.scorer.usage().requests
    if background == "off":
        assert requests == 1
    else:  # the frames asked in the steps before the first refusal came back: at most max_in_flight at once
        assert 1 <= requests <= agent.config.scoring.max_in_flight


def test_30_percent_failures_stop_the_episode(env, episode, server: ChatServer) -> None:
    server.default = failing(lambda i: i % 10 < 3)
    agent = agent_for(env, server.url, max_retries=0)
    with pytest.raises(VLMFailureRateExceeded, match="11 of the last 50 calls"):
        run_episode(env, agent, episode, "semnav")
    assert agent.scorer.usage().calls == 32


def test_scattered_failures_finish_the_episode_and_mark_the_summary(env, episode, server: ChatServer) -> None:
    server.default = failing(lambda i: i % 10 == 0)  # 10 %
    agent = agent_for(env, server.url, max_retries=0)
    rec = run_episode(env, agent, episode, "semnav").to_json()
    usage = rec["extra"]["vlm_usage"]
    assert usage["calls"] == rec["steps"] and usage["failures"] == (rec["steps"] + 9) // 10
    s = build_summary([rec])
    assert s["scorer_failures"] == ["semnav"]
    assert "**Warning: scorer failures.**" in summary_markdown(s)
