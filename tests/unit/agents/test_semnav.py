"""SemNav agent behaviour on small hand-made houses (embedded simulator, low resolution)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import dead_end_house, two_room_house

from semnav.agents import make_agent
from semnav.agents.semnav import SemNavAgent, SemNavConfig
from semnav.datatypes import Action, Mode, Observation, Privileged
from semnav.eval.runner import run_episode
from semnav.navigation.controller import ControllerBase, NavStatus
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

SIM = replace(SimConfig(), width=160, height=120)
LOWRES = {"map": {"depth_stride": 2}}


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house(), dead_end_house()]), SIM)
    try:
        e.reset(options={"episode": EpisodeSpec("x", "two-room", (2.0, 2.0), 0.0, "bed", 4.0)})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def episode(env, house: str, xy: tuple[float, float], yaw: float, cat: str) -> EpisodeSpec:
    s = EpisodeSpec("t", house, xy, yaw, cat, 0.0)
    return replace(s, geodesic_distance=env.task_for(s).goal(cat).distance_at(np.array(xy)))


def test_finds_the_bed_through_the_door(env) -> None:
    spec = episode(env, "two-room", (2.0, 0.8), math.pi, "bed")
    rec = run_episode(env, make_agent("semnav", SIM.embodiment, LOWRES), spec, "semnav")
    assert rec.success and rec.steps < 200


def test_same_episode_same_trajectory(env) -> None:
    over = {**LOWRES, "scorer": {"noise_sigma": 0.1, "seed": 3}, "detector": {"miss_rate": 0.2, "seed": 5}}
    spec = episode(env, "two-room", (1.0, 3.0), 0.3, "bed")
    a = run_episode(env, make_agent("semnav", SIM.embodiment, over), spec, "semnav")
    b = run_episode(env, make_agent("semnav", SIM.embodiment, over), spec, "semnav")
    assert a.extra["trajectory"] == b.extra["trajectory"]
    assert a.steps == b.steps and a.success == b.success


def test_escapes_a_dead_end(env) -> None:
    # start at the closed end of the hallway, facing its end wall
    spec = episode(env, "dead-end", (0.6, 6.6), math.pi / 2, "sofa")
    rec = run_episode(env, make_agent("semnav", SIM.embodiment, LOWRES), spec, "semnav")
    assert rec.success, rec
    ys = [p[1] for p in rec.extra["trajectory"]]
    assert min(ys) < 4.0  # it left the hallway


def test_does_not_stop_at_an_intermittent_false_positive(env) -> None:
    # every third frame or so the detector calls the largest visible non-bed object a bed
    over = {**LOWRES, "detector": {"false_positive_rate": 0.3, "seed": 1}}
    for yaw in (0.0, math.pi / 2, math.pi):
        spec = episode(env, "two-room", (1.5, 2.0), yaw, "bed")
        rec = run_episode(env, make_agent("semnav", SIM.embodiment, over), spec, "semnav")
        end = rec.extra["trajectory"][-1]
        assert rec.success, (yaw, rec)
        assert end[0] > 4.0  # stopped in the bedroom, not by the chair in the living room


def test_no_detection_and_no_frontier_left_means_stop(env) -> None:
    over = {**LOWRES, "detector": {"miss_rate": 1.0}}
    spec = episode(env, "two-room", (2.0, 2.0), 0.0, "bed")
    agent = make_agent("semnav", SIM.embodiment, over)
    obs, info = env.reset(options={"episode": spec})
    agent.reset("bed")
    last = None
    for _ in range(500):
        action, last = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert action == Action.STOP and info["steps"] < 500
    assert last is not None and last.mode == Mode.STOP
    assert last.reason in ("no frontier left", "no reachable frontier")
    assert not info["success"]


class _AlwaysStuck(ControllerBase):
    """A path follower that never gets anywhere (to exercise the blacklist); records every goal handed to it."""

    path = np.zeros((0, 2))

    def __init__(self) -> None:
        self.goals: list[object] = []

    def reset(self) -> None:
        pass

    def invalidate(self) -> None:
        pass

    def wants_field(self, goal_key: object) -> bool:
        return True

    def set_field(self, field: object, goal_key: object) -> None:
        self.goals.append(goal_key)

    def step(self, frame, navigable, pose):
        return None, NavStatus.STUCK


def _run_stuck(env, cfg: SemNavConfig, max_steps: int) -> tuple[SemNavAgent, _AlwaysStuck, Action, list[str]]:
    """Run the agent with a follower that is always stuck, in the two-room house, until STOP or
    ``max_steps``; returns (agent, follower, last action, the reasons of every step)."""
    agent = SemNavAgent(SIM.embodiment, cfg)
    spec = episode(env, "two-room", (2.0, 2.0), 0.0, "bed")
    obs, info = env.reset(options={"episode": spec})
    agent.reset("bed")
    stuck = _AlwaysStuck()
    agent.follower = stuck  # type: ignore[assignment]
    reasons: list[str] = []
    for _ in range(max_steps):
        action, rec = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
        reasons.append(rec.reason)
        if action == Action.STOP:
            break
        obs, _, term, trunc, info = env.step(action)
    return agent, stuck, action, reasons


def test_unreachable_frontiers_are_blacklisted_not_looped_on(env) -> None:
    cfg = replace(SemNavConfig(), initial_spin=False, last_looks=0, revisits=0, frontier_failures=1)
    agent, stuck, action, _ = _run_stuck(env, cfg, 6)
    ids = [k[1] for k in stuck.goals]  # every field handed over, in order, duplicates kept
    assert len(ids) >= 2, "the agent should have tried several frontiers"
    assert len(ids) == len(set(ids)), ids  # each frontier tried once, then blacklisted
    assert set(ids) <= agent.episode.explore.blacklist_ids
    assert action == Action.STOP


def test_variants_are_registered_and_differ() -> None:
    cam = SIM.embodiment
    assert make_agent("semnav", cam).config.planner.name == "lsp"
    g = make_agent("semnav-greedy", cam).config.planner
    assert g.name == "greedy" and g.config.hysteresis == 0.0
    v = make_agent("vlfm", cam).config
    assert v.planner.config.hysteresis == 0.0 and v.selection.rule == "vlfm" and v.selection.acyclic
    assert v.stop_rule == "distance" and v.map.value.confidence_floor == 0.25 and v.plan_every == 1
    p = make_agent("semnav-paper", cam).config
    assert (p.planner.name, p.planner.config.success_cost, p.planner.config.exploration_cost) == ("lsp", 3.0, 6.0)
    assert p.planner.config.hysteresis_m == 0.0 and p.plan_every == 1 and p.selection.rule == "planner"
    assert p.stop_rule == "distance" and p.map.value.read_radius_m == 0.0
    a = make_agent("semnav-authors", cam).config
    assert (a.planner.config.success_cost, a.planner.config.exploration_cost) == (1.0, 1.0)
    assert a.map.value.read == "median_nonzero" and a.map.value.decision_threshold == 0.35 and a.selection.rule == "vlfm"
    ours = make_agent("semnav", cam).config
    assert ours.stop_rule == "confirmed" and ours.plan_every == 4 and ours.planner.config.cap == 14
    assert ours.revisits > 0 and p.revisits == a.revisits == v.revisits == 0  # the paper's presets stop at once
    fr = make_agent("frontier", cam)
    assert fr.config.planner.name == "nearest" and not fr.config.use_values and fr.config.scorer.name == "constant"
    from semnav.errors import ConfigError

    with pytest.raises(ConfigError, match="did you mean 'semnav'"):
        make_agent("semnv", cam)
    with pytest.raises(ConfigError, match="stop_radius_m"):
        make_agent("semnav", cam, {"stop_radius": 1.0})


def test_before_giving_up_it_looks_around_once(env) -> None:
    cfg = replace(SemNavConfig(), initial_spin=False, last_looks=1)
    _, _, action, reasons = _run_stuck(env, cfg, 40)
    looks = [r for r in reasons if r.endswith("a last look around")]
    assert len(looks) == SIM.embodiment.turns_per_circle  # one full turn, once
    assert action == Action.STOP and reasons[-1] in ("no frontier left", "no reachable frontier")


def test_a_stuck_frontier_is_set_aside_first_and_blacklisted_on_the_second_failure(env) -> None:
    cfg = replace(SemNavConfig(), initial_spin=False, last_looks=0, revisits=0, frontier_failures=2,
                  unreachable_retry_steps=0)
    agent, stuck, action, _ = _run_stuck(env, cfg, 10)
    ids = [k[1] for k in stuck.goals]
    counts = {i: ids.count(i) for i in set(ids)}
    assert counts and all(c == 2 for c in counts.values()), counts  # each tried twice, then never again
    assert set(ids) <= agent.episode.explore.blacklist_ids
    assert action == Action.STOP
