"""The embedded ObjectNav simulator as a Gymnasium environment: ``semnav/ObjectNav-v0``.

Needs the ``gym`` extra (``pip install "semnav[gym]"``); importing this module without gymnasium
raises :class:`~semnav.errors.DependencyNotInstalled`. ``import semnav`` never imports gymnasium:
the environment is registered when this module is imported, which
``gymnasium.make("semnav.envs.gymnasium:semnav/ObjectNav-v0")`` does by itself.

:class:`ObjectNavGymEnv` wraps :class:`~semnav.sim.env.ObjectNavEnv` and changes nothing of what it
shows: the observations are the simulator's own arrays (Habitat's ObjectNav conventions, see
:mod:`semnav.sim.env`), so an episode run here and the same :class:`~semnav.sim.episodes.EpisodeSpec`
run by ``semnav.eval.runner`` see byte-identical frames for the same actions.

* **Spaces**: ``Dict(rgb, depth, gps, compass, objectgoal)`` (see :func:`observation_space`) and
  ``Discrete(4)`` with habitat-lab's numbering (:class:`~semnav.datatypes.Action`: 0 STOP,
  1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT).
* **Seeding**: ``reset(seed=s)`` runs ``sample_episodes(houses, 1, s, sampler, ...)[0]``, the first
  episode ``semnav eval --seed s`` samples with the same settings (and, with the default sampler,
  the one ``ObjectNavEnv.reset(seed=s)`` runs).
  ``reset()`` without a seed samples from an episode seed drawn from ``self.np_random`` (so a seeded
  reset followed by unseeded ones is a deterministic sequence). With a fixed ``episodes`` list,
  ``reset(seed=s)`` runs ``episodes[s % len(episodes)]`` and ``reset()`` the next one, cycling.
  ``reset(options={"episode": spec})`` runs ``spec``.
* **Reward** (``reward=``): ``"sparse"`` (default) is 1.0 on the STOP that succeeds and 0.0 on
  every other step; ``"progress"`` is habitat-baselines' ObjectNav reward: the decrease of the
  geodesic distance to the nearest view point (metres) plus :data:`SLACK_REWARD` each step, plus
  :data:`SUCCESS_REWARD` on the STOP that succeeds.
* **Time limit**: the simulator truncates at ``sim.max_steps`` (STOP counts as a step); the
  registration sets no ``max_episode_steps``, so gymnasium adds no ``TimeLimit`` on top.
* **info**: plain Python scalars only (:data:`INFO_KEYS`); the simulator's own info of the last
  reset or step (labels, world pose, goal field, house) is :attr:`ObjectNavGymEnv.sim_info`.
"""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import object_goal
from semnav.datatypes import Action, Embodiment
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec, SamplerConfig, load_episodes, sample_episodes
from semnav.sim.houses import HouseSource
from semnav.spaces import ACTION_SPACE, BoxSpace, objectnav_observation_space

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:
    raise DependencyNotInstalled("semnav.envs.gymnasium (the Gymnasium ObjectNav environment)", "gym",
                                 "gymnasium") from e

ENV_ID = "semnav/ObjectNav-v0"
"""The registered id (``gymnasium.make("semnav.envs.gymnasium:semnav/ObjectNav-v0", ...)``)."""

ENTRY_POINT = "semnav.envs.gymnasium:ObjectNavGymEnv"

REWARDS: tuple[str, ...] = ("sparse", "progress")
"""The ``reward=`` choices (see the module docstring)."""

SUCCESS_REWARD = 2.5
"""``"progress"`` reward on the STOP that succeeds (habitat-baselines' ``success_reward``)."""

SLACK_REWARD = -0.01
"""``"progress"`` reward added on every step (habitat-baselines' ``slack_reward``)."""

INFO_KEYS: tuple[str, ...] = (
    "episode_id", "house_id", "object_category", "geodesic_distance", "start_position", "start_yaw",
    "steps", "collisions", "collided", "path_length", "distance_to_goal", "stopped", "success", "spl", "soft_spl",
)
"""Keys of every ``info`` (reset and step):

* ``episode_id``, ``house_id``, ``object_category`` (str), ``geodesic_distance`` (metres, start to
  the nearest view point), ``start_position`` ((x, y) metres, world frame), ``start_yaw`` (radians):
  the episode; :func:`episode_from_info` rebuilds its :class:`EpisodeSpec`;
* ``steps`` (actions so far, STOP included), ``collisions`` (blocked moves so far), ``collided``
  (this step's move was blocked), ``path_length`` (metres walked), ``distance_to_goal`` (geodesic
  metres to the nearest view point; ``inf`` where unreachable);
* ``stopped`` (the agent called STOP), ``success`` (it did so on a view point), ``spl`` and
  ``soft_spl`` (the runner's metrics of the episode so far: the simulator task's measures,
  :mod:`semnav.measures.navigation`).
"""

_EPISODE_KEYS = ("episode_id", "house_id", "start_position", "start_yaw", "object_category", "geodesic_distance")
_OPTION_KEYS = frozenset({"episode"})
_RENDER_FPS = 8  # semnav.viz.video's default frame rate


def box(space: BoxSpace) -> spaces.Box:
    """The ``gymnasium.spaces.Box`` of a plain :class:`~semnav.spaces.BoxSpace` (bounds in its dtype)."""
    dtype = np.dtype(space.dtype)
    return spaces.Box(dtype.type(space.low), dtype.type(space.high), space.shape, dtype)


def observation_space(config: SimConfig, max_goal: int | None = None) -> spaces.Dict:
    """The observation space of a simulator with these settings
    (:func:`~semnav.spaces.objectnav_observation_space`):

    * ``rgb``: Box(0, 255, (H, W, 3), uint8);
    * ``depth``: Box(0, 1, (H, W, 1), float32), normalised over [min_depth, max_depth];
    * ``gps``: Box over all finite float32, (2,), [forward, right] metres from the start (habitat's
      EpisodicGPSSensor bounds, finite so that no check warns of infinite bounds);
    * ``compass``: Box(-pi, pi, (1,), float32), radians, left positive (the bounds are pi rounded
      to float32, so a heading wrapped to [-pi, pi) stays inside once cast);
    * ``objectgoal``: Box(0, 5, (1,), int64), the goal id (index in ``TARGET_CATEGORIES``); up to
      ``max_goal`` for open-vocabulary episodes (their categories' semantic ids,
      :func:`semnav.categories.object_goal`).
    """
    return spaces.Dict({k: box(v) for k, v in objectnav_observation_space(config.camera, max_goal).items()})


def episode_from_info(info: Mapping[str, Any]) -> EpisodeSpec:
    """The :class:`EpisodeSpec` an ``info`` of :class:`ObjectNavGymEnv` belongs to."""
    x, y = info["start_position"]
    return EpisodeSpec(str(info["episode_id"]), str(info["house_id"]), (float(x), float(y)), float(info["start_yaw"]),
                       str(info["object_category"]), float(info["geodesic_distance"]))


def _sim_config(sim: SimConfig | Mapping[str, Any] | None) -> SimConfig:
    from semnav.config import from_mapping

    if sim is None:
        return SimConfig()
    if isinstance(sim, SimConfig):
        return sim
    if isinstance(sim, Mapping):
        return from_mapping(SimConfig, sim, "sim")
    raise ConfigError(f"sim must be a SimConfig or a mapping of its settings, got {type(sim).__name__}")


def _sampler_config(sampler: SamplerConfig | Mapping[str, Any] | None) -> SamplerConfig:
    from semnav.config import from_mapping

    if sampler is None:
        return SamplerConfig()
    if isinstance(sampler, Mapping):
        return from_mapping(SamplerConfig, sampler, "sampler")
    if isinstance(sampler, SamplerConfig):
        return sampler
    raise ConfigError(f"sampler must be a SamplerConfig or a mapping of its settings, got {type(sampler).__name__}")


def _house_source(houses: HouseSource | str | os.PathLike[str], asset_sizes: str | os.PathLike[str] | None) -> HouseSource:
    if isinstance(houses, (str, os.PathLike)):
        from semnav.datasets.sources import house_source

        return house_source(os.fspath(houses), None if asset_sizes is None else os.fspath(asset_sizes))[0]
    if asset_sizes is not None:
        raise ConfigError("asset_sizes only applies when houses is a ProcTHOR file or folder path")
    if not isinstance(houses, HouseSource):
        raise ConfigError(f"houses must be 'procedural', a ProcTHOR file or folder path, or a HouseSource; "
                          f"got {type(houses).__name__}")
    return houses


def _episode_list(episodes: Sequence[EpisodeSpec] | str | os.PathLike[str] | None) -> tuple[EpisodeSpec, ...] | None:
    if episodes is None:
        return None
    eps = tuple(load_episodes(os.fspath(episodes))) if isinstance(episodes, (str, os.PathLike)) else tuple(episodes)
    if not eps:
        raise ConfigError("episodes must hold at least one EpisodeSpec")
    bad = [type(e).__name__ for e in eps if not isinstance(e, EpisodeSpec)]
    if bad:
        raise ConfigError(f"episodes must be EpisodeSpec objects, got {bad[0]}")
    return eps


def _action(action: Any) -> Action:
    """The :class:`Action` an integer in Discrete(4) names (a 0-d or one-element integer array too)."""
    a = action
    if isinstance(a, np.ndarray) and a.size == 1 and np.issubdtype(a.dtype, np.integer):
        a = a.reshape(()).item()
    if isinstance(a, (bool, np.bool_)):
        a = None
    try:
        i = operator.index(a)
    except TypeError:
        raise TypeError(f"action must be an integer of the action space Discrete(4), got {action!r}") from None
    if not 0 <= i < len(Action):
        names = ", ".join(f"{m.value} {m.name}" for m in Action)
        raise ValueError(f"action {i} is outside the action space Discrete(4) ({names})")
    return Action(i)


class ObjectNavGymEnv(gymnasium.Env[dict[str, Any], np.int64]):
    """ObjectNav on semnav's embedded houses, as a :class:`gymnasium.Env`.

    Args:
        houses: ``"procedural"`` (default), the path of a ProcTHOR ``.jsonl.gz`` / ``.jsonl`` /
            ``.json`` file or of a folder of them (as ``semnav eval --houses``; needs
            ``asset_sizes``), or a :class:`~semnav.sim.houses.HouseSource`.
        asset_sizes: the ProcTHOR asset-sizes JSON (``--asset-sizes``), with a path ``houses`` only.
        sim: simulator settings, a :class:`~semnav.sim.env.SimConfig` or a mapping of its fields
            (e.g. ``{"width": 160, "height": 120}``); default ``SimConfig()``.
        sampler: episode sampling, a :class:`~semnav.sim.episodes.SamplerConfig` or a mapping of its
            fields (episodes are drawn for ``sim``'s ``success_distance``, the radius they are scored against).
        episodes: a fixed list of episodes to cycle through (or the path of an episode set written
            by :func:`~semnav.sim.episodes.save_episodes`) instead of sampling one per reset.
        reward: ``"sparse"`` or ``"progress"`` (see the module docstring).
        render_mode: None or ``"rgb_array"`` (:meth:`render` returns the last RGB observation).

    Attributes:
        sim: the wrapped :class:`~semnav.sim.env.ObjectNavEnv`.
        config: its :class:`SimConfig`; ``sampler``: the :class:`SamplerConfig`.
        embodiment: the robot (camera, steps, radius, max steps) agents are built with.
        episode: the current :class:`EpisodeSpec` (None before the first reset).
        sim_info: the simulator's full info of the last reset or step (None before the first
            reset): ``pose``, ``labels``, ``goal``, ``house`` and the rest, simulator truth that
            is not copied into the step's ``info``.

    Raises:
        ConfigError: a setting out of range, an unknown key, or a value of the wrong kind.
        SemNavError: a ProcTHOR path that cannot be loaded.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": _RENDER_FPS}

    def __init__(self, houses: HouseSource | str | os.PathLike[str] = "procedural",
                 asset_sizes: str | os.PathLike[str] | None = None,
                 sim: SimConfig | Mapping[str, Any] | None = None,
                 sampler: SamplerConfig | Mapping[str, Any] | None = None,
                 episodes: Sequence[EpisodeSpec] | str | os.PathLike[str] | None = None,
                 reward: str = "sparse",
                 render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if reward not in REWARDS:
            raise ConfigError(f"reward must be one of {list(REWARDS)}, got {reward!r}")
        self.config: SimConfig = _sim_config(sim)
        self.sampler: SamplerConfig = _sampler_config(sampler)
        self.houses: HouseSource = _house_source(houses, asset_sizes)
        self._episodes = _episode_list(episodes)
        self._cursor = -1
        self.reward_kind = reward
        self.render_mode = render_mode
        self.sim = ObjectNavEnv(self.houses, self.config)
        self.embodiment: Embodiment = self.config.embodiment
        goals = None if self._episodes is None else max(object_goal(e.object_category) for e in self._episodes)
        self.observation_space = observation_space(self.config, goals)
        self.action_space = spaces.Discrete(ACTION_SPACE.n)
        self.episode: EpisodeSpec | None = None
        self.sim_info: dict[str, Any] | None = None
        self._last_rgb: NDArray[np.uint8] | None = None
        self._last_distance = math.inf

    # ------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode (see the module docstring for which one).

        Args:
            seed: seeds ``self.np_random`` and picks the episode.
            options: ``{"episode": spec}`` runs ``spec`` (an :class:`EpisodeSpec`, or its
                :meth:`~EpisodeSpec.to_json` dict); other keys are refused.

        Raises:
            ValueError: an unknown option.
            TypeError: an ``episode`` option of the wrong type.
            EpisodeSamplingError: no episode could be sampled, or the given one's target has no view point.
            KeyError: the episode's house is not in the house source.
        """
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - _OPTION_KEYS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; the only option is 'episode' (an EpisodeSpec)")
        spec = opts.get("episode")
        if isinstance(spec, Mapping):
            spec = EpisodeSpec.from_json(dict(spec))
        if spec is None:
            spec = self._next_episode(seed)
        if not isinstance(spec, EpisodeSpec):
            raise TypeError(f"options['episode'] must be an EpisodeSpec, got {type(spec).__name__}")
        obs, info = self.sim.reset(options={"episode": spec})
        self.episode = spec
        self._last_distance = float(info["distance_to_goal"])
        return self._wrap(obs, info)

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one action: (observation, reward, terminated, truncated, info).

        ``terminated`` is true after STOP; ``truncated`` when ``sim.max_steps`` actions were taken
        without STOP.

        Raises:
            ValueError: an action outside Discrete(4).
            TypeError: an action that is not an integer.
            RuntimeError: ``step`` before ``reset``, after the episode ended, or after ``close`` (one line).
        """
        a = _action(action)
        obs, _, terminated, truncated, info = self.sim.step(a)
        reward = self._reward(info)
        self._last_distance = float(info["distance_to_goal"])
        out_obs, out_info = self._wrap(obs, info)
        return out_obs, reward, bool(terminated), bool(truncated), out_info

    def render(self) -> NDArray[np.uint8] | None:
        """A copy of the last RGB observation with ``render_mode="rgb_array"`` (None before the
        first reset, and always None without a render mode)."""
        if self.render_mode != "rgb_array" or self._last_rgb is None:
            return None
        return self._last_rgb.copy()

    def close(self) -> None:
        """Release the renderer's GL context (safe to call twice; a later reset makes a new one)."""
        self.sim.close()
        self._last_rgb = None
        super().close()

    # ------------------------------------------------------------ helpers
    def _next_episode(self, seed: int | None) -> EpisodeSpec:
        if self._episodes is not None:
            n = len(self._episodes)
            self._cursor = seed % n if seed is not None else (self._cursor + 1) % n
            return self._episodes[self._cursor]
        episode_seed = seed if seed is not None else int(self.np_random.integers(2**31))
        return sample_episodes(self.houses, 1, episode_seed, self.sampler, self.config.occupancy,
                               self.config.camera_height, self.config.success_distance, self.config.visibility)[0]

    def _reward(self, info: Mapping[str, Any]) -> float:
        success = bool(info["success"])
        if self.reward_kind == "sparse":
            return 1.0 if success else 0.0
        d0, d1 = self._last_distance, float(info["distance_to_goal"])
        progress = d0 - d1 if math.isfinite(d0) and math.isfinite(d1) else 0.0
        return float(SLACK_REWARD + progress + (SUCCESS_REWARD if success else 0.0))

    def _wrap(self, obs: dict[str, Any], info: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
        spec: EpisodeSpec = info["episode"]
        self.sim_info = info
        if self.render_mode == "rgb_array":
            self._last_rgb = obs["rgb"].copy()
        task = self.sim.task
        out = {
            "episode_id": spec.episode_id,
            "house_id": spec.house_id,
            "object_category": spec.object_category,
            "geodesic_distance": float(spec.geodesic_distance),
            "start_position": (float(spec.start_position[0]), float(spec.start_position[1])),
            "start_yaw": float(spec.start_yaw),
            "steps": int(info["steps"]),
            "collisions": int(task.collisions.value),
            "collided": bool(info["collided"]),
            "path_length": float(task.path_length.value),
            "distance_to_goal": float(task.distance.value),
            "stopped": bool(info["stopped"]),
            "success": bool(task.success.value),
            "spl": task.spl.value,
            "soft_spl": task.soft_spl.value,
        }
        return dict(obs), out


def register_envs() -> None:
    """Register ``semnav/ObjectNav-v0`` with gymnasium (a no-op when it is already registered).

    No ``max_episode_steps``: the simulator truncates at ``sim.max_steps`` itself, so a
    ``TimeLimit`` wrapper could only disagree with it (pass ``sim={"max_steps": n}`` instead).
    """
    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=None, nondeterministic=False)


register_envs()

__all__ = [
    "ENV_ID", "INFO_KEYS", "REWARDS", "SLACK_REWARD", "SUCCESS_REWARD", "ObjectNavGymEnv", "episode_from_info",
    "observation_space", "register_envs",
]
