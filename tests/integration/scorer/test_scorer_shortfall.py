"""A slow or throttled VLM endpoint against a real server on 127.0.0.1 (issue 26, item 1).

The records count what the value map got (frames asked, skipped for want of a free slot, answers fused,
fallbacks, late, still out at the episode's end); the summary flags an agent whose answers cover less than
``agent.scoring.min_answered`` of the frames its rule wanted, above its tables and on stderr before the
final line, and no warning comes after that line. The server holds its answers at a gate that the test
opens on an event (the episode's end, a line on stderr), never after a sleep.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from tests.unit.scoring.chat_server import ChatServer, Reply
from tests.waiting import HANG_GUARD_S

from semnav.agents import make_agent
from semnav.eval.report import build_summary, summary_markdown
from semnav.eval.runner import run_episode
from semnav.sim.env import ObjectNavEnv
from semnav.sim.episodes import EpisodeSpec

pytest.importorskip("openai")


@pytest.fixture
def gate() -> Iterator[threading.Event]:
    g = threading.Event()
    yield g
    g.set()  # no request stays held after the test


@pytest.fixture
def server(gate: threading.Event) -> Iterator[ChatServer]:
    srv = ChatServer()
    yield srv
    gate.set()
    srv.stop()


def held(gate: threading.Event, reply: Reply) -> Callable[[dict[str, Any]], Reply]:
    """A slow endpoint: every request waits at ``gate``, then gets ``reply``."""

    def answer(_body: dict[str, Any]) -> Reply:
        assert gate.wait(HANG_GUARD_S), "the gate never opened"
        return reply

    return answer


def throttled(gate: threading.Event, wait_ms: int = 200) -> Callable[[dict[str, Any]], Reply]:
    """A throttled endpoint: HTTP 429 with ``retry-after-ms`` until ``gate`` opens, then an answer."""

    def answer(_body: dict[str, Any]) -> Reply:
        if gate.is_set():
            return Reply(content="0.6")
        return Reply(status=429, headers={"retry-after-ms": str(wait_ms)})

    return answer


def run(env: ObjectNavEnv, episode: EpisodeSpec, url: str, scoring: dict[str, Any] | None = None,
        **scorer: Any) -> tuple[dict[str, Any], Any]:
    agent = make_agent("semnav", env.embodiment, {"scorer": {"name": "openai", "base_url": url, **scorer},
                                                  "scoring": scoring or {}})
    try:
        return run_episode(env, agent, episode, "semnav").to_json(), agent
    finally:
        agent.close()


def test_a_slow_endpoint_is_counted_in_the_record_and_flagged_in_the_summary(env, episode, server, gate) -> None:
    server.default = held(gate, Reply(content="0.7"))  # no answer before the episode ends
    rec, agent = run(env, episode, server.url)
    c = rec["extra"]["agent_counters"]
    slots = agent.config.scoring.max_in_flight
    assert c["score_calls"] == c["scores_out"] == slots  # sent, and still out at the end
    assert c["scores_fused"] == c["scores_late"] == c["scores_fallback"] == 0
    assert c["score_calls"] + c["score_skips_busy"] == rec["steps"]  # rule every: every frame wanted
    assert rec["extra"]["scoring_min_answered"] == 0.5
    s = build_summary([rec])
    assert s["scoring_shortfall"] == ["semnav"]
    assert s["agents"]["semnav"]["scoring"]["answered_share"] == 0.0
    head = summary_markdown(s).split("| agent |")[0]
    assert "**Warning: few scorer answers.**" in head
    assert f"{slots} still out when an episode ended" in head


def test_a_foreground_scorer_answers_every_frame_and_is_not_flagged(env, episode, server) -> None:
    server.default = Reply(content="0.7")
    rec, _ = run(env, episode, server.url, {"background": "off"})
    c = rec["extra"]["agent_counters"]
    assert c["score_calls"] == c["scores_fused"] == rec["steps"]
    assert c["scores_out"] == c["score_skips_busy"] == c["scores_fallback"] == 0
    assert build_summary([rec])["scoring_shortfall"] == []


def test_a_throttled_endpoint_is_counted_in_the_record_and_flagged(env, episode, server, gate) -> None:
    server.default = throttled(gate)  # retried while the episode runs: never answered in it
    rec, agent = run(env, episode, server.url, max_retries=10_000)
    c = rec["extra"]["agent_counters"]
    assert c["scores_fused"] == 0 and c["scores_out"] == c["score_calls"] >= 1
    assert c["score_skips_busy"] >= 1
    assert rec["extra"]["vlm_usage"]["retries"] >= 1  # the 429s were retried
    assert build_summary([rec])["scoring_shortfall"] == ["semnav"]


def test_throttled_calls_that_give_up_are_fallbacks_not_answers(env, episode, server) -> None:
    server.default = Reply(status=429, headers={"retry-after-ms": "1"})
    rec, _ = run(env, episode, server.url, {"background": "off"}, max_retries=0, max_failure_rate=1.0)
    c = rec["extra"]["agent_counters"]
    assert c["scores_fused"] == c["scores_fallback"] == c["score_calls"] == rec["steps"]
    s = build_summary([rec])
    assert s["scoring_shortfall"] == ["semnav"] and s["scorer_failures"] == ["semnav"]
    assert s["agents"]["semnav"]["scoring"]["answered"] == 0


@pytest.mark.egl
@pytest.mark.subprocess
def test_the_cli_warns_before_its_final_line_and_nothing_comes_after(tmp_path: Path, episode, server, gate) -> None:
    server.default = held(gate, Reply(status=500))  # held through the episode, then each call fails and warns
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "semnav.cli", "eval", "--out", str(out), "--episodes", "1", "--quiet",
           "--agent", "semnav", "--set", "sim.width=64", "--set", "sim.height=48", "--set", "sim.max_steps=60",
           "--set", "agent.scorer.name=openai", "--set", f"agent.scorer.base_url={server.url}",
           "--set", "agent.scorer.max_retries=0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    err: list[str] = []

    def read() -> None:
        assert proc.stderr is not None
        for line in proc.stderr:
            err.append(line.rstrip("\n"))
            if "results in" in line or "scorer call(s) still out" in line:
                gate.set()  # the run ended (or waits for its calls): now the held calls fail

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert proc.wait(HANG_GUARD_S) == 0, "\n".join(err)
    finally:
        gate.set()
        proc.kill()
    reader.join(HANG_GUARD_S)
    lines = [s for s in err if s.strip()]
    assert lines[-1] == f"results in {out.resolve()}", "\n".join(lines)  # the final line, nothing after it
    assert any(s.startswith("WARNING semnav.vlm.client:") for s in lines)  # the held calls' failures: before it
    assert any(s.startswith("semnav: warning: agent semnav: the value map got answers for 0 of the") for s in lines)
    head = (out / "summary.md").read_text().split("| agent |")[0]
    assert "**Warning: few scorer answers.**" in head
