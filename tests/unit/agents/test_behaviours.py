"""The SemNav agent as behaviours: one episode state made at reset, typed counters, declared part
capabilities, and the runner reading the agent only through :class:`semnav.interfaces.Agent`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.agents import make_agent
from semnav.agents.oracle import OracleAgent
from semnav.agents.semnav.state import Counters
from semnav.datatypes import Embodiment, Observation, Privileged, StepRecord
from semnav.eval.runner import run_episode
from semnav.interfaces import Agent, AgentBase, PartBase
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import SamplerConfig, sample_episodes
from semnav.sim.houses import HouseList

SMALL = replace(SimConfig(), width=64, height=48)
RECORD_KEYS = ["plans", "defers", "blacklists", "score_calls", "scores_late", "scores_fused", "scores_fallback",
               "scores_out", "score_skips_busy", "verify_calls", "verify_rejects", "verify_bans", "revisits"]
"""``agent_counters`` in today's records, in their order."""


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), SMALL)
    try:
        e.reset(seed=0)
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def test_counters_keep_the_record_keys_and_their_order() -> None:
    assert list(Counters().as_dict()) == RECORD_KEYS
    c = Counters(cyclic_skips=0)
    c.add_cyclic_skips(2)
    c.plans += 1
    assert list(c.as_dict()) == [*RECORD_KEYS, "cyclic_skips"]
    assert c.as_dict()["cyclic_skips"] == 2 and c.as_dict()["plans"] == 1


def test_variants_count_cyclic_skips_only_under_the_vlfm_rule() -> None:
    emb = Embodiment(camera=SMALL.camera)
    assert "cyclic_skips" not in make_agent("semnav", emb).planning_stats
    assert make_agent("vlfm", emb).planning_stats["cyclic_skips"] == 0


def test_reset_replaces_the_whole_episode_state(env) -> None:
    agent = make_agent("semnav", env.embodiment, {"detector": {"miss_rate": 1.0}})  # nothing to approach
    spec = sample_episodes(HouseList([two_room_house()]), 1, seed=3, config=SamplerConfig(episodes_per_house=1))[0]
    obs, info = env.reset(options={"episode": spec})
    agent.reset(spec.object_category)
    first = agent.episode
    for _ in range(3):
        action, rec = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
        obs, *_, info = env.step(action)
    assert first.steps == 3 and first.spin.left == env.embodiment.turns_per_circle - 3
    assert rec.extra["score_calls"] >= 1 and rec.mode.value == "spin"
    agent.reset("bed")
    assert agent.episode is not first and agent.episode.steps == 0 and agent.target == "bed"
    assert agent.planning_stats == dict.fromkeys(RECORD_KEYS, 0)
    assert agent.episode.spin.left == env.embodiment.turns_per_circle


def test_parts_declare_their_capabilities() -> None:
    agent = make_agent("semnav", Embodiment(camera=SMALL.camera))
    assert agent.verifier.asks and agent.verifier.needs_labels and not agent.scorer.remote
    assert agent.detector.reported_confusions == frozenset() and agent.scorer.vlm_model is None
    assert agent.privileged == frozenset({"labels"}) and agent.episode_facts() == {"scoring_min_answered": 0.5}
    blind = make_agent("semnav", Embodiment(camera=SMALL.camera), {"use_values": False})
    assert blind.episode_facts() == {}  # no scores fused: no share to hold its answers to
    usage = agent.usage()
    assert usage is not None and usage["calls"] == 0
    paper = make_agent("semnav-paper", Embodiment(camera=SMALL.camera))
    assert not paper.verifier.asks  # the paper asks no verifier
    assert PartBase().usage() is None and not PartBase().needs_labels and not PartBase().remote


def test_last_looks_are_limited_and_not_repeated_at_one_spot() -> None:
    agent = make_agent("semnav", Embodiment(camera=SMALL.camera), {"last_looks": 2})
    st = agent.episode.spin
    here = np.array([1.0, 1.0])
    look = agent.spin.last_look(st, here, "no frontier left")
    assert look is not None and look.reason == "no frontier left: a last look around"
    assert agent.spin.last_look(st, here + 0.3, "again") is None  # within 0.5 m of the last look
    assert agent.spin.last_look(st, here + 2.0, "elsewhere") is not None
    assert agent.spin.last_look(st, here + 5.0, "a third") is None  # at most last_looks an episode


class _Counting(OracleAgent):
    """The oracle with a fake cumulative VLM counter and a model name, through the declared API only."""

    def __init__(self) -> None:
        super().__init__(SMALL.embodiment)
        self.calls = 100  # counts from before the episode: the record keeps the difference
        self.seeded: int | None = None

    def seed(self, seed: int) -> None:
        self.seeded = seed

    def usage(self) -> Mapping[str, int] | None:
        return {"calls": self.calls}

    def episode_facts(self) -> dict[str, object]:
        return {"vlm_model": "test-vlm", "confusions_reported": [7, 3]}

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[object, StepRecord]:
        self.calls += 2
        return super().act(observation, privileged)


def test_the_runner_reads_the_agent_through_its_declared_api(env) -> None:
    spec = sample_episodes(HouseList([two_room_house()]), 1, seed=1, config=SamplerConfig(episodes_per_house=1))[0]
    agent = _Counting()
    assert isinstance(agent, Agent)
    rec = run_episode(env, agent, spec, "counting", seed=5)  # type: ignore[arg-type]
    extra = rec.extra or {}
    assert agent.seeded == 5 and extra["seed"] == 5
    assert extra["vlm_usage"] == {"calls": 2 * rec.steps}
    assert extra["vlm_model"] == "test-vlm" and extra["confusions_reported"] == [3, 7]
    plain = run_episode(env, OracleAgent(SMALL.embodiment), spec, "oracle").extra or {}
    assert "vlm_usage" not in plain and "vlm_model" not in plain and "confusions_reported" not in plain
    assert AgentBase().usage() is None and AgentBase().episode_facts() == {}
