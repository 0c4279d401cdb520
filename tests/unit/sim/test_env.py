"""Env contract: Habitat observation conventions, motion, collisions, limits, determinism."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.datatypes import Action
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

SMALL = replace(SimConfig(), width=80, height=60)


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), SMALL)
    try:
        e.reset(options={"episode": spec()})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def spec(x: float = 2.0, y: float = 2.0, yaw: float = 0.0, cat: str = "bed") -> EpisodeSpec:
    return EpisodeSpec("t", "two-room", (x, y), yaw, cat, 4.0)


def test_observation_keys_shapes_dtypes(env) -> None:
    obs, info = env.reset(options={"episode": spec()})
    assert set(obs) == {"rgb", "depth", "gps", "compass", "objectgoal"}
    assert obs["rgb"].shape == (60, 80, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (60, 80, 1) and obs["depth"].dtype == np.float32
    assert 0.0 <= obs["depth"].min() and obs["depth"].max() <= 1.0
    assert obs["gps"].shape == (2,) and obs["gps"].dtype == np.float32
    assert obs["compass"].shape == (1,) and obs["compass"].dtype == np.float32
    assert obs["objectgoal"].dtype == np.int64 and obs["objectgoal"][0] == 1  # bed
    assert np.allclose(obs["gps"], 0.0) and obs["compass"][0] == 0.0
    assert info["labels"].semantic.shape == (60, 80)


def test_gps_compass_follow_habitat_along_a_scripted_path(env) -> None:
    # Habitat: gps = [-z, x] of the start-frame position (forward, right); compass left-positive.
    obs, _ = env.reset(options={"episode": spec(2.0, 2.0, 0.0)})
    for _ in range(2):
        obs, *_ = env.step(Action.MOVE_FORWARD)
    assert obs["gps"] == pytest.approx([0.5, 0.0], abs=1e-5)
    for _ in range(3):
        obs, *_ = env.step(Action.TURN_LEFT)
    assert obs["compass"][0] == pytest.approx(math.pi / 2, abs=1e-5)
    for _ in range(2):
        obs, *_ = env.step(Action.MOVE_FORWARD)
    # walked forward 0.5 then left 0.5: habitat x (right) = -0.5, -z (forward) = 0.5
    assert obs["gps"] == pytest.approx([0.5, -0.5], abs=1e-5)
    obs, *_ = env.step(Action.TURN_RIGHT)
    assert obs["compass"][0] == pytest.approx(math.pi / 3, abs=1e-5)


def test_gps_is_relative_to_a_rotated_start(env) -> None:
    obs, info = env.reset(options={"episode": spec(2.0, 1.0, math.pi / 2)})  # facing world +y
    obs, _, _, _, info = env.step(Action.MOVE_FORWARD)
    assert info["pose"].y == pytest.approx(1.25)
    assert obs["gps"] == pytest.approx([0.25, 0.0], abs=1e-5)
    env.step(Action.TURN_RIGHT)
    env.step(Action.TURN_RIGHT)
    env.step(Action.TURN_RIGHT)  # now facing world +x, i.e. the start's right
    obs, *_ = env.step(Action.MOVE_FORWARD)
    assert obs["gps"] == pytest.approx([0.25, 0.25], abs=1e-5)
    assert obs["compass"][0] == pytest.approx(-math.pi / 2, abs=1e-5)


def test_move_into_wall_leaves_pose_and_counts_collision(env) -> None:
    _, info = env.reset(options={"episode": spec(0.35, 2.0, math.pi)})  # facing the west wall, 0.35 m away
    before = info["pose"]
    obs, _, term, trunc, info = env.step(Action.MOVE_FORWARD)
    assert info["pose"] == before
    assert info["collided"] and info["collisions"] == 1
    assert info["path_length"] == 0.0
    assert not term and not trunc


def test_twelve_left_turns_return_the_heading(env) -> None:
    obs, info = env.reset(options={"episode": spec(2.0, 2.0, 0.3)})
    yaw0 = info["pose"].yaw
    for _ in range(12):
        obs, _, _, _, info = env.step(Action.TURN_LEFT)
    assert math.isclose(math.remainder(info["pose"].yaw - yaw0, 2 * math.pi), 0.0, abs_tol=1e-9)
    assert abs(obs["compass"][0]) < 1e-5
    assert (info["pose"].x, info["pose"].y) == (2.0, 2.0)


def test_stop_ends_episode_and_step_limit_truncates() -> None:
    pytest.importorskip("moderngl")
    e = ObjectNavEnv(HouseList([two_room_house()]), replace(SMALL, max_steps=3))
    try:
        e.reset(options={"episode": spec()})
        _, _, term, trunc, info = e.step(Action.STOP)
        assert term and not trunc and info["stopped"] and not info["success"]
        with pytest.raises(RuntimeError):
            e.step(Action.TURN_LEFT)
        e.reset(options={"episode": spec()})
        for _ in range(2):
            assert e.step(Action.TURN_LEFT)[3] is False
        _, _, term, trunc, _ = e.step(Action.TURN_LEFT)
        assert trunc and not term
        # STOP inside the success region of the bed is a success
        e.reset(options={"episode": spec(6.0, 1.6, math.pi / 2)})
        _, _, term, _, info = e.step(Action.STOP)
        assert term and info["success"] and info["distance_to_goal"] == 0.0
    finally:
        e.close()


def test_same_episode_same_frames(env) -> None:
    a, _ = env.reset(options={"episode": spec()})
    a2, *_ = env.step(Action.MOVE_FORWARD)
    b, _ = env.reset(options={"episode": spec()})
    b2, *_ = env.step(Action.MOVE_FORWARD)
    assert np.array_equal(a["rgb"], b["rgb"]) and np.array_equal(a2["depth"], b2["depth"])
