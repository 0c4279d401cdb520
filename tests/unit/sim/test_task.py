"""The world / task split of ObjectNavEnv, its Env protocol and the PrivilegedInfo wrapper, with a renderer
stand-in (no GL): kinematics and blocked moves, the task's measures and termination, the declared spaces."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.datatypes import Action, Pose2D
from semnav.interfaces import Env
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.house import House
from semnav.sim.houses import HouseList
from semnav.sim.render import RenderedFrame
from semnav.sim.task import ObjectNavTask
from semnav.sim.wrappers import PrivilegedInfo

SMALL = replace(SimConfig(), width=16, height=12, max_steps=20)


class BlankRenderer:
    """Renders nothing: every pixel 2 m away, no labels; counts what it is asked."""

    def __init__(self) -> None:
        self.loads: list[str] = []
        self.closed = 0

    def load_house(self, house: House) -> None:
        self.loads.append(house.id)

    def render(self, pose: Pose2D) -> RenderedFrame:
        h, w = SMALL.height, SMALL.width
        z = np.full((h, w), -1, np.int32)
        return RenderedFrame(np.zeros((h, w, 3), np.uint8), np.full((h, w), 2.0, np.float32), z, z, z)

    def close(self) -> None:
        self.closed += 1


def make_env() -> tuple[ObjectNavEnv, BlankRenderer]:
    r = BlankRenderer()
    return ObjectNavEnv(HouseList([two_room_house()]), SMALL, renderer=r), r


def spec(x: float = 2.0, y: float = 2.0, yaw: float = 0.0, cat: str = "bed") -> EpisodeSpec:
    return EpisodeSpec("t", "two-room", (x, y), yaw, cat, 4.0)


def test_the_env_is_a_typed_env_with_declared_spaces() -> None:
    env, _ = make_env()
    assert isinstance(env, Env) and isinstance(PrivilegedInfo(env, frozenset()), Env)
    sp = env.observation_space
    assert list(sp) == ["rgb", "depth", "gps", "compass", "objectgoal"]
    assert sp["rgb"].shape == (12, 16, 3) and sp["rgb"].dtype == "uint8" and sp["rgb"].high == 255
    assert sp["depth"].shape == (12, 16, 1) and (sp["depth"].low, sp["depth"].high) == (0.0, 1.0)
    assert sp["compass"].high == float(np.float32(math.pi)) and sp["objectgoal"].high == 5
    assert env.action_space.n == 4 and env.action_space.names == ("STOP", "MOVE_FORWARD", "TURN_LEFT", "TURN_RIGHT")
    obs, _ = env.reset(options={"episode": spec()})
    for k, box in sp.items():
        assert obs[k].shape == box.shape and obs[k].dtype == np.dtype(box.dtype)
        assert np.all(obs[k] >= box.low) and np.all(obs[k] <= box.high)


def test_a_blocked_move_counts_a_collision_and_moves_nothing() -> None:
    env, _ = make_env()
    env.reset(options={"episode": spec(3.7, 1.0, 0.0)})  # facing the middle wall (x = 4), 0.3 m away
    _, _, _, _, info = env.step(Action.MOVE_FORWARD)
    assert info["collided"] and info["collisions"] == 1 and info["path_length"] == 0.0
    assert info["pose"].x == pytest.approx(3.7)
    for _ in range(3):  # 3 x 30 degrees
        _, _, _, _, info = env.step(Action.TURN_LEFT)
        assert not info["collided"] and info["collisions"] == 1
    _, _, _, _, info = env.step(Action.MOVE_FORWARD)  # now facing +y: free
    assert info["path_length"] == pytest.approx(0.25) and info["pose"].y == pytest.approx(1.25)
    assert env.task.collisions.value == 1 and env.task.path_length.value == info["path_length"]
    assert env.trajectory[0] == (3.7, 1.0, 0.0) and len(env.trajectory) == 6


def test_the_task_ends_on_stop_with_success_only_in_the_region() -> None:
    env, _ = make_env()
    _, info = env.reset(options={"episode": spec(2.0, 2.0)})
    d0 = info["distance_to_goal"]
    assert 0.0 < d0 < math.inf and not info["success"] and not info["stopped"]
    _, _, terminated, truncated, info = env.step(Action.STOP)
    assert terminated and not truncated and info["stopped"] and info["done"] and not info["success"]
    assert env.task.spl.value == 0.0 and info["distance_to_goal"] == d0
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(Action.TURN_LEFT)
    # in the east room, next to the bed: STOP succeeds and SPL is l / max(p, l) = 1 for p = 0
    truth = env.house_task("two-room")
    x, y = truth.grid.to_world(np.argwhere(truth.goal("bed").success)[0])
    near = spec(float(x), float(y))
    _, info = env.reset(options={"episode": near})
    assert env.task.goal is not None and env.task.goal.is_success(np.array(near.start_position))
    assert info["distance_to_goal"] == 0.0
    _, _, terminated, _, info = env.step(Action.STOP)
    assert terminated and info["success"] and env.task.spl.value == 1.0


def test_running_out_of_steps_truncates_without_terminating() -> None:
    env, _ = make_env()
    env.reset(options={"episode": spec()})
    for _ in range(SMALL.max_steps - 1):
        _, _, terminated, truncated, _ = env.step(Action.TURN_LEFT)
        assert not (terminated or truncated)
    _, _, terminated, truncated, info = env.step(Action.TURN_LEFT)
    assert truncated and not terminated and info["steps"] == SMALL.max_steps and not info["stopped"]


def test_the_task_adds_the_goal_sensor_and_the_world_knows_no_goal() -> None:
    env, r = make_env()
    obs, info = env.reset(options={"episode": spec(cat="chair")})
    assert obs["objectgoal"].tolist() == [0] and obs["objectgoal"].dtype == np.int64
    assert info["goal"] is env.task.goal and info["house"].id == "two-room"
    assert not hasattr(env.world, "goal") and not hasattr(env.world, "success")
    env.reset(options={"episode": spec()})
    assert r.loads == ["two-room"] and env.world.house.house.id == "two-room"  # loaded once, kept for the next


def test_the_world_moves_and_turns_without_a_task() -> None:
    env, _ = make_env()
    world = env.world
    world.place(env.house_task("two-room"), Pose2D(2.0, 3.0, 0.0))  # the chair is at (1, 1)
    m = world.move(Action.MOVE_FORWARD)
    assert (m.pose.x, m.collided, m.moved_m) == (2.25, False, SMALL.forward_step)
    m = world.move(Action.TURN_RIGHT)
    assert m.pose.yaw == pytest.approx(-math.radians(SMALL.turn_deg)) and m.moved_m == 0.0
    assert world.move(Action.STOP).pose == m.pose


def test_extra_task_measures_are_updated_with_the_task() -> None:
    from semnav.measures.steps import CollisionSteps

    streaks = CollisionSteps()
    env = ObjectNavEnv(HouseList([two_room_house()]), SMALL, renderer=BlankRenderer(), task=ObjectNavTask([streaks]))
    env.reset(options={"episode": spec(3.7, 1.0, 0.0)})
    for _ in range(3):
        env.step(Action.MOVE_FORWARD)
    assert streaks.result() == {"collision_steps": [1, 2, 3], "max_collision_streak": 3}
    assert env.task.measures.result()["collisions"] == 3


def test_privileged_info_hands_out_only_the_declared_fields() -> None:
    env, _ = make_env()
    p = PrivilegedInfo(env, frozenset({"pose", "episode_id"}))
    _, info = p.reset(options={"episode": spec(2.0, 1.0, math.pi / 2)})
    assert p.privileged is not None and p.privileged.pose == info["pose"] and p.privileged.episode_id == "t"
    assert p.privileged.labels is None and p.privileged.goal is None
    p.step(Action.MOVE_FORWARD)
    assert p.privileged.pose is not None and p.privileged.pose.y == pytest.approx(1.25)
    none = PrivilegedInfo(env, frozenset())
    none.reset(options={"episode": spec()})
    assert none.privileged is None
    with pytest.raises(ValueError, match="unknown privileged"):
        PrivilegedInfo(env, frozenset({"house"}))


def test_step_recorder_hands_each_step_and_the_end_to_its_hook() -> None:
    from semnav.datatypes import Mode, Observation, Privileged, StepRecord
    from semnav.eval.runner import run_episode
    from semnav.interfaces import AgentBase

    class Turner(AgentBase):
        privileged = frozenset({"pose"})

        def reset(self, target: str) -> None:
            self.n = 0

        def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
            self.n += 1
            assert privileged is not None and privileged.pose is not None  # declared fields pass the recorder
            return (Action.STOP if self.n == 3 else Action.TURN_LEFT), StepRecord(Mode.SPIN, f"turn {self.n}")

    env, _ = make_env()
    seen: list[tuple[int, object, object]] = []
    rec = run_episode(env, Turner(), spec(), "turner",
                      on_step=lambda o, i, a, r: seen.append((i["steps"], a, None if r is None else r.reason)))
    assert seen == [(0, Action.TURN_LEFT, "turn 1"), (1, Action.TURN_LEFT, "turn 2"), (2, Action.STOP, "turn 3"),
                    (3, None, None)]
    assert rec.steps == 3 and rec.stopped and rec.extra is not None and rec.extra["modes"] == {"spin": 3}


def test_close_releases_the_renderer_once() -> None:
    env, r = make_env()
    env.reset(options={"episode": spec()})
    env.close()
    env.close()
    assert r.closed == 1
