"""The Gymnasium environment (semnav.envs.gymnasium): API checks, seeding, spaces, registration, runner parity."""

from __future__ import annotations

import importlib
import json
import math
import subprocess
import sys
import warnings
from dataclasses import replace

import numpy as np
import pytest
from tests.conftest import PROCTHOR_DIR
from tests.houses import two_room_house
from tests.waiting import HANG_GUARD_S

from semnav.datatypes import Action, Mode, StepRecord
from semnav.errors import ConfigError, DependencyNotInstalled, SemNavError
from semnav.interfaces import AgentBase
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec, SamplerConfig, sample_episodes, save_episodes
from semnav.sim.houses import HouseList

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("moderngl")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from semnav.envs.gymnasium import (  # noqa: E402
    ENV_ID,
    INFO_KEYS,
    SLACK_REWARD,
    SUCCESS_REWARD,
    ObjectNavGymEnv,
    episode_from_info,
    register_envs,
)

MAKE_ID = f"semnav.envs.gymnasium:{ENV_ID}"
SIM = {"width": 40, "height": 30}
SMALL = replace(SimConfig(), **SIM)
ACTIONS = (Action.TURN_LEFT, Action.MOVE_FORWARD, Action.MOVE_FORWARD, Action.TURN_RIGHT, Action.MOVE_FORWARD,
           Action.TURN_RIGHT, Action.MOVE_FORWARD)


def houses() -> HouseList:
    return HouseList([two_room_house()])


def spec(x: float = 2.0, y: float = 2.0, yaw: float = 0.0, cat: str = "bed", eid: str = "t") -> EpisodeSpec:
    return EpisodeSpec(eid, "two-room", (x, y), yaw, cat, 4.0)


@pytest.fixture(scope="module")
def env():
    from semnav.errors import RendererUnavailable

    e = ObjectNavGymEnv(houses=houses(), sim=SIM)
    try:
        e.reset(seed=0)
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def rollout(e, seed: int, actions=ACTIONS) -> tuple[list[dict], list[dict]]:
    """Observations and infos of a reset with ``seed`` and the actions (stops early at the episode's end)."""
    obs, info = e.reset(seed=seed)
    out, infos = [obs], [info]
    for a in actions:
        obs, _, terminated, truncated, info = e.step(a)
        out.append(obs)
        infos.append(info)
        if terminated or truncated:
            break
    return out, infos


def assert_same(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for oa, ob in zip(a, b):
        assert set(oa) == set(ob)
        for k in oa:
            assert oa[k].dtype == ob[k].dtype and oa[k].shape == ob[k].shape, k
            assert oa[k].tobytes() == ob[k].tobytes(), k


# ------------------------------------------------------------------ import and registration
@pytest.mark.subprocess
def test_import_semnav_does_not_import_gymnasium() -> None:
    code = ("import sys, semnav, semnav.envs, semnav.sim.env, semnav.eval.runner\n"
            "print('gymnasium' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "False"


def test_missing_gymnasium_raises_dependency_not_installed(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # makes `import gymnasium` fail
    monkeypatch.delitem(sys.modules, "semnav.envs.gymnasium")
    with pytest.raises(DependencyNotInstalled, match=r'pip install "semnav\[gym\]"') as ei:
        importlib.import_module("semnav.envs.gymnasium")
    assert isinstance(ei.value, ImportError) and "gymnasium" in str(ei.value)


def test_register_envs_is_idempotent_and_sets_no_time_limit() -> None:
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        register_envs()
        register_envs()
    assert [str(x.message) for x in w] == []
    spec_ = gymnasium.spec(ENV_ID)
    assert spec_.entry_point == "semnav.envs.gymnasium:ObjectNavGymEnv"
    assert spec_.max_episode_steps is None


@pytest.mark.egl
def test_make_with_module_prefix_and_kwargs(env) -> None:
    e = gymnasium.make(MAKE_ID, houses=houses(), sim={**SIM, "max_steps": 3}, reward="progress", render_mode="rgb_array")
    try:
        assert isinstance(e.unwrapped, ObjectNavGymEnv)
        assert e.unwrapped.config.max_steps == 3 and e.unwrapped.reward_kind == "progress"
        chain = []
        w = e
        while w is not e.unwrapped:
            chain.append(type(w).__name__)
            w = w.env
        assert "TimeLimit" not in chain
        obs, info = e.reset(seed=5)
        assert obs["rgb"].shape == (30, 40, 3)
        frame = e.render()
        assert frame.dtype == np.uint8 and np.array_equal(frame, obs["rgb"])
        for k in range(3):  # the simulator truncates at its own max_steps
            obs, reward, terminated, truncated, info = e.step(Action.TURN_LEFT)
            assert terminated is False and truncated is (k == 2)
            assert reward == pytest.approx(SLACK_REWARD)
        assert info["steps"] == 3
        assert e.unwrapped.episode == episode_from_info(info)
    finally:
        e.close()


@pytest.mark.egl
def test_make_with_defaults_uses_procedural_houses() -> None:
    e = gymnasium.make(MAKE_ID, sim=SIM)
    try:
        assert e.unwrapped.config.width == 40 and e.unwrapped.config.max_steps == SimConfig().max_steps
        _, info = e.reset(seed=0)
        assert info["house_id"].startswith("proc-")
    finally:
        e.close()


# ------------------------------------------------------------------ gymnasium's own checker
@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.egl
def test_check_env_passes_without_warnings(env, render_mode) -> None:
    e = gymnasium.make(MAKE_ID, houses=houses(), sim=SIM, render_mode=render_mode)
    try:
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            check_env(e.unwrapped)
        assert [str(x.message) for x in w if "gymnasium" in x.filename or "WARN" in str(x.message)] == []
    finally:
        e.close()


# ------------------------------------------------------------------ spaces
def test_spaces_follow_habitat(env) -> None:
    sp = env.observation_space
    assert set(sp.spaces) == {"rgb", "depth", "gps", "compass", "objectgoal"}
    assert sp["rgb"].shape == (30, 40, 3) and sp["rgb"].dtype == np.uint8
    assert sp["rgb"].low.min() == 0 and sp["rgb"].high.max() == 255
    assert sp["depth"].shape == (30, 40, 1) and sp["depth"].dtype == np.float32
    assert sp["depth"].low.min() == 0.0 and sp["depth"].high.max() == 1.0
    assert sp["gps"].shape == (2,) and sp["gps"].dtype == np.float32 and np.all(np.isfinite(sp["gps"].low))
    assert sp["compass"].shape == (1,) and sp["compass"].dtype == np.float32
    assert sp["objectgoal"].shape == (1,) and sp["objectgoal"].dtype == np.int64
    assert sp["objectgoal"].low[0] == 0 and sp["objectgoal"].high[0] == 5
    assert env.action_space == gymnasium.spaces.Discrete(4)
    assert [a.value for a in Action] == [0, 1, 2, 3] and Action.STOP == 0


@pytest.mark.parametrize("heading", [-math.pi, math.pi, math.nextafter(math.pi, 0.0), -math.nextafter(math.pi, 0.0)])
@pytest.mark.egl
def test_compass_bounds_hold_after_the_float32_cast(env, heading) -> None:
    assert env.observation_space["compass"].contains(np.array([heading], dtype=np.float32))


def test_compass_stays_inside_its_box_through_full_turns(env) -> None:
    obs, _ = env.reset(options={"episode": spec(2.0, 2.0, math.pi - 1e-12)})
    box = env.observation_space["compass"]
    for _ in range(13):  # turn_deg 30: more than a full turn, crossing +-pi
        obs, *_ = env.step(Action.TURN_LEFT)
        # a heading just below pi rounds up to float32(pi), which is the box's bound (not float64 pi)
        assert box.contains(obs["compass"]) and abs(obs["compass"][0]) <= np.float32(math.pi)


# ------------------------------------------------------------------ seeding
def test_same_seed_gives_identical_observations_and_every_step_is_in_the_space(env) -> None:
    a, infos = rollout(env, 11)
    b, _ = rollout(env, 11)
    assert_same(a, b)
    assert len(a) == len(ACTIONS) + 1
    for obs in a:
        assert env.observation_space.contains(obs)
    for info in infos:
        assert tuple(info) == INFO_KEYS
        json.dumps(info)  # plain scalars only


def test_unseeded_resets_follow_the_last_seed(env) -> None:
    env.reset(seed=3)
    first = [env.reset()[1]["episode_id"] for _ in range(3)]
    env.reset(seed=3)
    again = [env.reset()[1]["episode_id"] for _ in range(3)]
    assert first == again and len(set(first)) == 3


def test_different_seeds_give_different_episodes(env) -> None:
    episodes = {episode_from_info(env.reset(seed=s)[1]) for s in range(6)}
    assert len(episodes) == 6
    assert len({(e.start_position, e.start_yaw) for e in episodes}) == 6
    o1, _ = env.reset(seed=1)
    o2, _ = env.reset(seed=2)
    assert o1["rgb"].tobytes() != o2["rgb"].tobytes()


@pytest.mark.egl
def test_seeded_reset_runs_the_episode_sample_episodes_draws(env) -> None:
    for s in (0, 7):
        _, info = env.reset(seed=s)
        first = sample_episodes(houses(), 3, s, SamplerConfig(), SMALL.occupancy, SMALL.camera_height)[0]
        assert env.unwrapped.episode == first == episode_from_info(info)
        assert info["episode_id"] == f"s{s}-00000"
        sim = ObjectNavEnv(houses(), SMALL)
        try:
            _, sim_info = sim.reset(seed=s)
        finally:
            sim.close()
        assert sim_info["episode"] == first


@pytest.mark.egl
def test_gymnasium_and_our_runner_see_identical_observations(env) -> None:
    from semnav.eval.runner import run_episode

    gym_obs, gym_infos = rollout(env, 21, (*ACTIONS, Action.STOP))
    episode = env.episode

    class Scripted(AgentBase):
        def __init__(self) -> None:
            self.todo = list(ACTIONS)

        def reset(self, target: str) -> None:
            assert target == episode.object_category

        def act(self, observation, privileged=None):
            return (self.todo.pop(0) if self.todo else Action.STOP), StepRecord(Mode.OTHER)

    seen: list[dict] = []
    sim = ObjectNavEnv(houses(), SMALL)
    try:
        rec = run_episode(sim, Scripted(), episode, "scripted", on_step=lambda obs, *_: seen.append(obs))
    finally:
        sim.close()
    assert_same(gym_obs, seen)
    last = gym_infos[-1]
    assert (rec.steps, rec.collisions, rec.success, rec.stopped) == (last["steps"], last["collisions"],
                                                                    last["success"], last["stopped"])
    assert rec.path_length == pytest.approx(last["path_length"])
    assert rec.distance_to_goal == pytest.approx(last["distance_to_goal"])


# ------------------------------------------------------------------ episodes, options, rewards
def test_options_episode_runs_the_given_episode(env) -> None:
    e = spec(2.0, 1.0, math.pi / 2, "chair", eid="given")
    obs, info = env.reset(options={"episode": e})
    assert env.episode == e and episode_from_info(info) == e
    assert obs["objectgoal"][0] == 0 and np.allclose(obs["gps"], 0.0)
    _, info = env.reset(options={"episode": e.to_json()})
    assert episode_from_info(info) == e
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"episodes": e})
    with pytest.raises(TypeError, match="EpisodeSpec"):
        env.reset(options={"episode": 3})


@pytest.mark.egl
def test_a_fixed_episode_list_is_cycled_and_seed_picks_the_start(tmp_path) -> None:
    eps = [spec(2.0, 2.0, 0.0, "bed", "a"), spec(2.0, 1.0, 0.5, "chair", "b"), spec(6.0, 1.0, 1.0, "bed", "c")]
    e = ObjectNavGymEnv(houses=houses(), sim=SIM, episodes=eps)
    try:
        assert [e.reset()[1]["episode_id"] for _ in range(4)] == ["a", "b", "c", "a"]
        assert e.reset(seed=4)[1]["episode_id"] == "b"
        assert [e.reset()[1]["episode_id"] for _ in range(2)] == ["c", "a"]
    finally:
        e.close()
    save_episodes(eps, tmp_path / "eps.json.gz")
    e = ObjectNavGymEnv(houses=houses(), sim=SIM, episodes=tmp_path / "eps.json.gz")
    try:
        assert e.reset(seed=2)[1]["episode_id"] == "c"
    finally:
        e.close()


def test_sparse_reward_is_one_only_on_a_successful_stop(env) -> None:
    env.reset(options={"episode": spec(5.5, 2.0, 0.0)})  # on a view point of the bed
    obs, reward, terminated, truncated, info = env.step(Action.TURN_LEFT)
    assert reward == 0.0 and not terminated
    obs, reward, terminated, truncated, info = env.step(Action.STOP)
    assert reward == 1.0 and terminated is True and truncated is False
    assert info["success"] is True and info["spl"] == pytest.approx(1.0)
    env.reset(options={"episode": spec(2.0, 2.0, 0.0)})  # far from the bed
    _, reward, terminated, _, info = env.step(Action.STOP)
    assert reward == 0.0 and terminated and info["success"] is False and info["spl"] == 0.0


@pytest.mark.egl
def test_progress_reward_is_habitats_shaped_reward() -> None:
    e = ObjectNavGymEnv(houses=houses(), sim=SIM, reward="progress")
    try:
        _, info = e.reset(options={"episode": spec(2.0, 2.0, 0.0)})
        d = info["distance_to_goal"]
        _, reward, *_, info = e.step(Action.MOVE_FORWARD)  # toward the door and the bed
        assert reward == pytest.approx(SLACK_REWARD + d - info["distance_to_goal"])
        assert reward > 0.2
        e.reset(options={"episode": spec(5.5, 2.0, 0.0)})
        _, reward, terminated, _, info = e.step(Action.STOP)
        assert terminated and info["success"] and reward == pytest.approx(SLACK_REWARD + SUCCESS_REWARD)
    finally:
        e.close()


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("action", [4, -1, 17])
def test_an_action_outside_the_space_is_refused(env, action) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside the action space Discrete\(4\).*0 STOP"):
        env.step(action)


@pytest.mark.parametrize("action", [1.0, "1", None, True, np.array([1, 2])])
def test_an_action_that_is_not_an_integer_is_refused(env, action) -> None:
    env.reset(seed=0)
    with pytest.raises(TypeError, match="integer"):
        env.step(action)


@pytest.mark.parametrize("action", [np.int64(1), np.array(1), np.array([1], dtype=np.int32), Action.MOVE_FORWARD, 1])
def test_integer_actions_of_any_kind_are_accepted(env, action) -> None:
    env.reset(options={"episode": spec()})
    _, _, _, _, info = env.step(action)
    assert info["path_length"] == pytest.approx(0.25)


def test_bad_settings_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="render_mode"):
        ObjectNavGymEnv(houses=houses(), render_mode="human")
    with pytest.raises(ConfigError, match="reward"):
        ObjectNavGymEnv(houses=houses(), reward="dense")
    with pytest.raises(ConfigError, match="sim.widht"):
        ObjectNavGymEnv(houses=houses(), sim={"widht": 40})
    with pytest.raises(ConfigError, match="sim.width"):
        ObjectNavGymEnv(houses=houses(), sim={"width": 2})
    with pytest.raises(ConfigError, match=r"sampler.success_distance is not a setting: .*sim.success_distance"):
        ObjectNavGymEnv(houses=houses(), sampler={"success_distance": 0.5})
    with pytest.raises(ConfigError, match="asset_sizes"):
        ObjectNavGymEnv(houses=houses(), asset_sizes="sizes.json")
    with pytest.raises(ConfigError, match="houses"):
        ObjectNavGymEnv(houses=3)  # type: ignore[arg-type]
    e = ObjectNavGymEnv(houses=houses(), sim={"success_distance": 0.8}, sampler={"min_geodesic": 2.0})
    assert e.sampler == SamplerConfig(min_geodesic=2.0)


@pytest.mark.egl
def test_close_twice_and_reset_after_close(env) -> None:
    e = ObjectNavGymEnv(houses=houses(), sim=SIM, render_mode="rgb_array")
    assert e.render() is None  # before the first reset
    obs, _ = e.reset(seed=2)
    e.close()
    e.close()
    obs2, _ = e.reset(seed=2)  # a new renderer
    assert obs["rgb"].tobytes() == obs2["rgb"].tobytes()
    e.close()


@pytest.mark.egl
def test_step_after_close_is_a_clear_error_and_reset_recovers(env) -> None:
    """Issue 26: ``step()`` after ``close()`` was an AttributeError (or AssertionError) from inside the renderer."""
    e = ObjectNavGymEnv(houses=houses(), sim=SIM)
    e.reset(seed=2)
    e.step(1)
    e.close()
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\): the env is closed; call reset\(\)"):
        e.step(1)
    e.reset(seed=2)  # as the message says
    assert e.step(1)[4]["steps"] == 1
    e.close()


# ------------------------------------------------------------------ ProcTHOR houses
@pytest.mark.parametrize("where", ["procthor-gen-hallway10.jsonl.gz", "."])
def test_procthor_houses_through_the_houses_path(env, where, monkeypatch: pytest.MonkeyPatch) -> None:
    import semnav.datasets.procthor.prior as packages

    monkeypatch.setattr(packages, "default_asset_sizes", lambda: None)  # as without semnav[procthor] installed
    if not PROCTHOR_DIR.is_dir():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR}")
    e = gymnasium.make(MAKE_ID, houses=str(PROCTHOR_DIR / where), asset_sizes=str(PROCTHOR_DIR / "asset_sizes.json"),
                       sim=SIM)
    try:
        obs, info = e.reset(seed=4)
        assert info["house_id"].startswith("procthor")
        assert e.observation_space.contains(obs)
        obs, *_ = e.step(Action.MOVE_FORWARD)
        assert e.observation_space.contains(obs)
        again, _ = e.reset(seed=4)
        assert e.unwrapped.episode == episode_from_info(info)
    finally:
        e.close()
    with pytest.raises(SemNavError, match="asset"):
        ObjectNavGymEnv(houses=str(PROCTHOR_DIR / where))


@pytest.mark.egl
def test_open_vocabulary_episodes_widen_the_objectgoal_space() -> None:
    """Episodes for a category outside the six carry its semantic id (above 5): the declared space holds it."""
    from semnav.categories import object_goal
    from semnav.errors import RendererUnavailable
    from semnav.sim.house import HouseObject

    base = two_room_house()
    house = replace(base, objects=base.objects + (HouseObject(3, "dresser", (1.0, 3.5, 0.4), (1.0, 0.5, 0.8),
                                                              yaw=0.0, room_id="west"),))
    e = ObjectNavGymEnv(houses=HouseList([house]), sim=SIM, episodes=[spec(cat="dresser")])
    try:
        assert e.observation_space["objectgoal"].high[0] == object_goal("dresser") > 5
        try:
            obs, _ = e.reset(seed=0)
        except RendererUnavailable as err:
            pytest.skip(str(err))
        assert obs["objectgoal"][0] == object_goal("dresser") and e.observation_space.contains(obs)
    finally:
        e.close()
    six = ObjectNavGymEnv(houses=houses(), sim=SIM, episodes=[spec()])
    assert six.observation_space["objectgoal"].high[0] == 5  # Habitat's space for the six
    six.close()
