"""A late frame (the last step's image again, with the moved pose) is left out of the map (``skip_stale_frames``)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.agents import make_agent
from semnav.datatypes import Action, Observation, Privileged
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList
from semnav.sim.noise import NoiseConfig

SIM = replace(SimConfig(), width=160, height=120)
LOWRES = {"map": {"depth_stride": 2}}
SPEC = EpisodeSpec("t", "two-room", (1.0, 3.0), 0.3, "bed", 0.0)


def _env(sim: SimConfig) -> ObjectNavEnv:
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), sim)
    try:
        e.reset(options={"episode": SPEC})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    return e


@pytest.fixture(scope="module")
def env():
    e = _env(SIM)
    yield e
    e.close()


def _turn_with_old_image(env, skip: bool) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """Act on the first frame, turn, then act on the turned pose with the first frame's image: the
    obstacle layer after the first frame, after the stale one, and the counters."""
    agent = make_agent("semnav", SIM.embodiment, {**LOWRES, "skip_stale_frames": skip})
    obs, info = env.reset(options={"episode": SPEC})
    agent.reset("bed")
    first = Observation.from_dict(obs)
    agent.act(first, Privileged.select(agent.privileged, info))
    before = agent.map.obstacles.copy()
    obs, _, _, _, info = env.step(Action.TURN_LEFT)
    turned = Observation.from_dict(obs)
    assert abs(turned.pose.yaw - first.pose.yaw) > math.radians(20)
    stale = Observation(first.rgb, first.depth, turned.gps, turned.compass, turned.objectgoal)
    agent.act(stale, Privileged.select(agent.privileged, info))
    return before, agent.map.obstacles, agent.planning_stats


def test_a_late_frame_at_a_moved_pose_leaves_the_map_as_it_was(env) -> None:
    before, after, counters = _turn_with_old_image(env, skip=True)
    assert before.any()
    assert after.shape == before.shape and np.array_equal(after, before)
    assert counters["stale_frames"] == 1


def test_without_the_rule_the_late_frame_draws_walls_where_there_are_none(env) -> None:
    before, after, counters = _turn_with_old_image(env, skip=False)
    assert "stale_frames" not in counters
    assert after.shape == before.shape and int((after & ~before).sum()) > 20  # the old view, turned 30 degrees


def test_a_blocked_move_with_the_same_image_is_not_stale(env) -> None:
    agent = make_agent("semnav", SIM.embodiment, LOWRES)
    obs, info = env.reset(options={"episode": SPEC})
    agent.reset("bed")
    o = Observation.from_dict(obs)
    for _ in range(3):  # the same frame and the same pose: a robot against a wall
        agent.act(o, Privileged.select(agent.privileged, info))
    assert "stale_frames" not in agent.planning_stats


def _run(env, agent, steps: int) -> dict[str, int]:
    obs, info = env.reset(options={"episode": SPEC})
    agent.reset("bed")
    for _ in range(steps):
        action, _ = agent.act(Observation.from_dict(obs), Privileged.select(agent.privileged, info))
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    return agent.planning_stats


def test_noise_free_steps_are_never_stale(env) -> None:
    assert "stale_frames" not in _run(env, make_agent("semnav", SIM.embodiment, LOWRES), 40)


def test_the_simulators_late_frames_are_caught() -> None:
    sim = replace(SIM, noise=NoiseConfig(preset="robot", frames=1.0, frame_late=0.3, frame_drop=0.0))
    e = _env(sim)
    try:
        counters = _run(e, make_agent("semnav", sim.embodiment, LOWRES), 40)
        late = e.world.noise_extra()["noise"]["late_frames"]
    finally:
        e.close()
    assert late >= 5
    assert 1 <= counters.get("stale_frames", 0) <= late  # a late frame after a blocked move did not move the pose
