"""The agent with the OpenAI-compatible scorer against a real server on 127.0.0.1: background calls,
late answers, and a rerun answered from the cache without a request."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from tests.houses import two_room_house
from tests.unit.scoring.chat_server import TEST_KEY, ChatServer, Reply, hashed_reply
from tests.waiting import HANG_GUARD_S

from semnav.agents import make_agent
from semnav.eval.runner import run_episode
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

pytest.importorskip("openai")
pytestmark = pytest.mark.egl  # every test steps the module's rendered env

SIM = replace(SimConfig(), width=160, height=120, max_steps=120)


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), SIM)
    spec = EpisodeSpec("t", "two-room", (2.0, 0.8), math.pi, "bed", 0.0)
    try:
        e.reset(options={"episode": spec})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e, replace(spec, geodesic_distance=e.task_for(spec).goal("bed").distance_at(np.array([2.0, 0.8])))
    e.close()


def _agent(server: ChatServer, monkeypatch: pytest.MonkeyPatch, **scoring: object):
    monkeypatch.setenv("OPENAI_API_KEY", TEST_KEY)
    return make_agent("semnav", SIM.embodiment, {
        "map": {"depth_stride": 2},
        "scorer": {"name": "openai", "model": "test-vlm", "base_url": server.url, "timeout": HANG_GUARD_S,
                   **({"cache_dir": str(scoring.pop("cache_dir"))} if "cache_dir" in scoring else {})},
        "scoring": scoring,
    })


@pytest.mark.parametrize("scoring", [{"background": "off"}, {"delay_steps": 2, "deliver": "exact"}],
                         ids=["foreground", "background-exact"])
def test_a_rerun_sends_no_request_when_the_cache_has_every_answer(env, chat_server: ChatServer, tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch, scoring) -> None:
    e, spec = env
    chat_server.default = hashed_reply
    agent = _agent(chat_server, monkeypatch, cache_dir=tmp_path, **scoring)
    first = run_episode(e, agent, spec, "a")
    agent.close(wait=True)  # a call still out at the end of the episode lands in the cache too
    sent = chat_server.count
    assert sent == agent.scorer.usage().requests > 0
    second = _agent(chat_server, monkeypatch, cache_dir=tmp_path, **scoring)
    again = run_episode(e, second, spec, "a")
    second.close(wait=True)
    assert chat_server.count == sent  # not one request
    u = second.scorer.usage()
    assert u.requests == 0 and u.cache_hits == u.calls == agent.scorer.usage().calls
    assert again.extra["trajectory"] == first.extra["trajectory"]


def _held(gate: threading.Event, reply: Callable[[dict], Reply]) -> Callable[[dict], Reply]:
    """``reply``, given only once ``gate`` is open: a server as slow as the test wants, no clock involved."""

    def answer(body: dict) -> Reply:
        assert gate.wait(HANG_GUARD_S), "the gate never opened"
        return reply(body)

    return answer


def test_background_calls_let_the_agent_walk_on_while_the_server_is_slow(env, chat_server: ChatServer,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    e, spec = env
    gate = threading.Event()  # every answer is held until the agent's step 10
    chat_server.default = _held(gate, hashed_reply)
    agent = _agent(chat_server, monkeypatch)  # openai is remote: background calls by default
    assert agent.background_scoring
    steps, held_steps = [0], [0]

    def on_step(o, info, action, r) -> None:  # type: ignore[no-untyped-def]
        steps[0] += 1
        if not gate.is_set() and chat_server.in_flight >= 1:
            held_steps[0] += 1  # a step taken while a call waited at the server
        if steps[0] >= 10:
            gate.set()

    try:
        rec = run_episode(e, agent, spec, "bg", on_step=on_step)
    finally:
        gate.set()
        agent.close()
    calls = rec.extra["vlm_usage"]["calls"]
    assert calls > 0
    # a foreground agent waits for each answer; this one walked on while its calls were held
    assert held_steps[0] >= 2
    assert chat_server.max_in_flight >= 1


def test_answers_that_never_come_leave_the_prior_and_the_episode_goes_on(env, chat_server: ChatServer,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    e, spec = env
    gate = threading.Event()  # closed for the whole episode: no answer comes before its end
    chat_server.default = _held(gate, lambda body: Reply(content="0.9"))
    agent = _agent(chat_server, monkeypatch, rule="new_view", max_in_flight=2)
    steps: list = []
    try:
        run_episode(e, agent, spec, "never", on_step=lambda o, i, a, r: steps.append(r) if r is not None else None)
    finally:
        gate.set()
        agent.close()
    assert steps and all(r.score is None for r in steps)  # nothing fused
    assert all(float(np.abs(r.map.confidence).max(initial=0.0)) == 0.0 for r in steps)
    assert agent.planning_stats["score_calls"] == 2  # max_in_flight held every later ask back
