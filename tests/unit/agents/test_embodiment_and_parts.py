"""The embodiment comes from the env; parts are chosen by name; the typed agent boundary."""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import numpy as np
import pytest

from semnav.agents import agent_keys, make_agent
from semnav.agents.semnav import SemNavAgent
from semnav.datatypes import Embodiment, Mode, Observation, Privileged, StepRecord
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.eval.runner import run_episode
from semnav.interfaces import AgentBase
from semnav.outcomes.metrics import spl
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import SamplerConfig, sample_episodes
from semnav.sim.houses import ProceduralHouses

FINE = replace(SimConfig(), width=96, height=72, turn_deg=15, forward_step=0.1)


@pytest.fixture(scope="module")
def fine_env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    houses = ProceduralHouses()
    e = ObjectNavEnv(houses, FINE)
    eps = sample_episodes(houses, 10, 3, SamplerConfig(), FINE.occupancy, FINE.camera_height)
    try:
        e.reset(options={"episode": eps[0]})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e, eps
    e.close()


def test_sim_config_gives_the_embodiment() -> None:
    emb = FINE.embodiment
    assert emb.turn_rad == pytest.approx(math.radians(15)) and emb.forward_step_m == 0.1
    assert emb.turns_per_circle == 24 and emb.agent_radius_m == FINE.agent_radius
    assert emb.camera == FINE.camera and emb.max_steps == FINE.max_steps
    with pytest.raises(ValueError, match="turn_rad"):
        Embodiment(turn_rad=0.0)


@pytest.mark.slow
def test_oracle_plans_on_the_envs_turns_and_steps(fine_env) -> None:
    env, eps = fine_env
    recs = [run_episode(env, make_agent("oracle", env.embodiment), e, "oracle") for e in eps]
    sr = float(np.mean([r.success for r in recs]))
    mean_spl = float(np.mean([spl(r) for r in recs]))
    assert sr >= 0.98 and mean_spl >= 0.90, (sr, mean_spl)


def test_semnav_spins_a_full_turn_at_15_degrees(fine_env) -> None:
    env, eps = fine_env
    agent = make_agent("semnav", env.embodiment, {"detector": {"miss_rate": 1.0}})  # nothing to stop for
    obs, info = env.reset(options={"episode": eps[1]})
    agent.reset(eps[1].object_category)
    modes = []
    for _ in range(30):
        action, rec = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
        modes.append(rec.mode)
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert modes[:24] == [Mode.SPIN] * 24 and Mode.SPIN not in modes[24:]
    assert env.trajectory[24][2] == pytest.approx(env.trajectory[0][2], abs=1e-6)  # back to the start heading


def test_parts_by_name_and_their_configs() -> None:
    emb = Embodiment(camera=SimConfig(width=64, height=48).camera)
    a = make_agent("semnav", emb, {"planner": {"name": "greedy", "hysteresis": 0.2}, "scorer": {"noise_sigma": 0.1}})
    assert type(a.planner).__name__ == "GreedyPlanner" and a.planner.config.hysteresis == 0.2
    assert type(a.scorer).__name__ == "SimSemanticScorer" and a.scorer.config.noise_sigma == 0.1
    assert a.privileged == frozenset({"labels"})  # ground-truth detector and simulator scorer
    c = make_agent("semnav", emb, {"scorer": {"name": "constant", "value": 0.3}})
    assert c.scorer.config.value == 0.3
    with pytest.raises(ConfigError, match="did you mean 'hysteresis'"):
        make_agent("vlfm", emb, {"planner": {"hysteresys": 0.1}})
    with pytest.raises(ConfigError, match="unknown planner 'lps'; did you mean 'lsp'"):
        make_agent("semnav", emb, {"planner": {"name": "lps"}})
    with pytest.raises(ConfigError, match="unknown detector"):
        make_agent("semnav", emb, {"detector": {"name": "yolo"}})


def test_optional_parts_name_their_extra() -> None:
    emb = Embodiment()
    try:
        import ultralytics  # noqa: F401
    except ImportError:
        with pytest.raises(DependencyNotInstalled, match=r'semnav\[detect\]'):
            make_agent("semnav", emb, {"detector": {"name": "ultralytics", "yolo_weights": "/nonexistent.pt"}})
    try:
        import transformers  # noqa: F401
    except ImportError:
        with pytest.raises(DependencyNotInstalled, match=r'semnav\[blip2\]'):
            make_agent("semnav", emb, {"scorer": {"name": "blip2", "device": "cuda"}})
    # config errors are caught before any model is loaded
    with pytest.raises(ConfigError, match="did you mean 'device'"):
        make_agent("semnav", emb, {"scorer": {"name": "blip2", "devise": "cuda"}})


def test_old_spellings_still_work_with_one_warning(caplog) -> None:
    emb = Embodiment(camera=SimConfig(width=64, height=48).camera)
    with caplog.at_level(logging.WARNING, logger="semnav.agents.legacy"):
        a = make_agent("semnav", emb, {"scorer": "constant", "constant": {"value": 0.2}, "lsp": {"success_cost": 2},
                                      "nav": {"stuck_window": 30}, "goal": {"min_hits": 3, "erode_px": 2}})
    assert a.config.scorer.name == "constant" and a.scorer.config.value == 0.2
    assert a.planner.config.success_cost == 2.0 and a.follower.config.stuck_window == 30
    assert a.config.tracker.min_hits == 3 and a.goal_points.config.erode_px == 2
    assert any("deprecated" in r.message for r in caplog.records)
    with pytest.raises(ConfigError, match="sim.turn_deg"):
        make_agent("semnav", emb, {"nav": {"turn_deg": 15}})
    with pytest.raises(ConfigError, match="sim.agent_radius"):
        make_agent("semnav", emb, {"map": {"obstacles": {"agent_radius_m": 0.3}}})
    # a greedy agent ignores an lsp section instead of switching planner
    assert make_agent("vlfm", emb, {"lsp": {"success_cost": 2}}).config.planner.name == "greedy"
    assert {"scorer", "planner", "openai", "nav"} <= agent_keys("semnav") and "scorer" not in agent_keys("oracle")


def test_step_record_is_typed_and_its_map_is_a_frozen_snapshot(fine_env) -> None:
    env, eps = fine_env
    agent = make_agent("semnav", env.embodiment)
    assert isinstance(agent, SemNavAgent)
    obs, info = env.reset(options={"episode": eps[2]})
    agent.reset(eps[2].object_category)
    _, rec = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
    assert isinstance(rec, StepRecord) and rec.mode == Mode.SPIN and rec.map is not None
    explored = rec.map.explored.copy()
    assert not rec.map.explored.flags.writeable
    for _ in range(3):
        obs, *_, info = env.step(agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))[0])
    assert np.array_equal(rec.map.explored, explored)  # later steps did not change the snapshot
    assert agent.map.explored.sum() > explored.sum()


def test_step_record_carries_this_frames_detections(fine_env) -> None:
    """Each record holds the detector's detections of that step's image (for the live view): every mask
    has that image's shape and lies on that image's target pixels; steps without the target have none."""
    from semnav.categories import SEMANTIC_ID

    env, eps = fine_env
    ep = eps[0]
    agent = make_agent("semnav", env.embodiment)
    obs, info = env.reset(options={"episode": ep})
    agent.reset(ep.object_category)
    with_dets = without = 0
    for _ in range(120):
        priv = Privileged.select(agent.privileged, info)
        action, rec = agent.act(Observation.from_dict(obs), priv)
        truth = np.asarray(info["labels"].semantic) == SEMANTIC_ID[ep.object_category]
        if rec.frame_detections:
            with_dets += 1
            for d in rec.frame_detections:
                assert d.category == ep.object_category and d.mask.shape == truth.shape
                assert d.mask.any() and not (d.mask & ~truth).any()
        else:
            without += 1
        obs, _, done, _, info = env.step(action)
        if done:
            break
    assert with_dets > 0 and without > 0


def test_runner_hands_only_declared_privileged_fields(fine_env) -> None:
    env, eps = fine_env
    seen: list[Privileged | None] = []

    class Spy(AgentBase):
        privileged = frozenset({"labels"})

        def reset(self, target: str) -> None:
            pass

        def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[object, StepRecord]:
            from semnav.datatypes import Action

            assert isinstance(observation, Observation)
            seen.append(privileged)
            return Action.STOP, StepRecord(Mode.STOP)

    run_episode(env, Spy(), eps[0], "spy")  # type: ignore[arg-type]
    p = seen[0]
    assert p is not None and p.labels is not None
    assert p.goal is None and p.pose is None and p.collided is None and p.episode_id is None
    with pytest.raises(ValueError, match="unknown privileged"):
        Privileged.select(frozenset({"house"}), {"house": 1})
