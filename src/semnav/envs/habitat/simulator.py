"""``Semnav-v0``: our worlds behind habitat-lab's ``Simulator`` API (imports habitat; see ``_require``).

Registered in habitat-lab's registry when this module is imported (``import semnav.envs.habitat.simulator``,
or any use of :mod:`semnav.envs.habitat`): a config with ``habitat.simulator.type: Semnav-v0`` then runs
habitat's own ObjectNav task, sensors (GPS, compass, object goal) and measures (distance to goal,
success, SPL, SoftSPL) on procedural and ProcTHOR houses. Scenes are the ``*.semnav.json`` files of
:func:`semnav.datasets.habitat.objectnav.export_dataset`.

What it serves, in habitat's conventions (y up, the agent looks along -z; :mod:`semnav.datasets.habitat.frames`):

* sensors from ``simulator.agents.main_agent.sim_sensors``: RGB ``(H, W, 3)`` uint8, depth ``(H, W, 1)``
  float32 normalised over ``[min_depth, max_depth]`` (habitat's ``normalize_depth``), semantic
  ``(H, W, 1)`` int32 instance ids (0 structure, -1 nothing);
* actions by ``HabitatSimActions`` id: ``move_forward`` (blocked moves do not slide: ``previous_step_collided``),
  ``turn_left``, ``turn_right``; ``None`` (what habitat sends after ``stop``) renders nothing new;
* ``get_agent_state`` (position on the floor, rotation an ``np.quaternion`` about +y), ``geodesic_distance``
  (fast marching over our ground-truth grid to the cells of the given points), ``is_navigable``,
  ``sample_navigable_point``.

The camera is level: ``look_up`` / ``look_down`` are refused with a clear error. The episode's image, pose
and simulator truth are those of :class:`~semnav.sim.env.ObjectNavEnv` (this class drives one), so an
episode renders exactly as in our own runner; ``semnav_info`` holds the env's last ``info``
(labels, world pose, goal field) for the agents that need privileged truth.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
from typing import Any

import numpy as np

from semnav.envs.habitat._require import require_habitat

habitat = require_habitat()

import quaternion  # noqa: E402  (numpy-quaternion, a habitat-lab dependency)
from gym import spaces  # noqa: E402  (habitat-lab's spaces are gym's)
from habitat.core.registry import registry  # noqa: E402
from habitat.core.simulator import (  # noqa: E402
    AgentState,
    DepthSensor,
    Observations,
    RGBSensor,
    SemanticSensor,
    Sensor,
    SensorSuite,
    Simulator,
)
from habitat.sims.habitat_simulator.actions import HabitatSimActions  # noqa: E402

from semnav.categories import lookup  # noqa: E402
from semnav.datasets.habitat.frames import habitat_position, habitat_rotation, world_xy, world_yaw  # noqa: E402
from semnav.datasets.habitat.objectnav import SceneFile  # noqa: E402
from semnav.datatypes import Action, Pose2D  # noqa: E402
from semnav.envs.habitat import ovon  # noqa: E402,F401  (registers OVON-v1 beside Semnav-v0)
from semnav.envs.habitat.embodiment import main_agent, sim_config_from_habitat  # noqa: E402
from semnav.errors import SemNavError  # noqa: E402
from semnav.sim.env import ObjectNavEnv, SimConfig  # noqa: E402
from semnav.sim.episodes import EpisodeSpec  # noqa: E402
from semnav.sim.geodesic import distance_field, sample_field  # noqa: E402

log = logging.getLogger(__name__)

SIM_NAME = "Semnav-v0"
UNLIMITED_STEPS = 10**9
"""The wrapped env's own step limit: habitat's ``environment.max_episode_steps`` ends episodes."""


def _quat(yaw: float) -> Any:
    x, y, z, w = habitat_rotation(yaw)
    return quaternion.quaternion(w, x, y, z)


class _SemnavSensor:
    def __init__(self, config: Any, space: Any) -> None:
        self._space = space
        super().__init__(config=config)  # type: ignore[call-arg]

    def _get_observation_space(self, *args: Any, **kwargs: Any) -> Any:
        return self._space

    def get_observation(self, sim_obs: dict[str, Any], *args: Any, **kwargs: Any) -> Any:
        return sim_obs[self.kind]  # type: ignore[attr-defined]


class SemnavRGBSensor(_SemnavSensor, RGBSensor):
    """RGB camera: (H, W, 3) uint8."""

    kind = "rgb"


class SemnavDepthSensor(_SemnavSensor, DepthSensor):
    """Depth camera: (H, W, 1) float32, normalised to [0, 1] over [min_depth, max_depth] metres."""

    kind = "depth"


class SemnavSemanticSensor(_SemnavSensor, SemanticSensor):
    """Instance ids: (H, W, 1) int32, 0 for structure, -1 where nothing was hit."""

    kind = "semantic"


def _make_sensors(agent: Any, cfg: SimConfig) -> list[Sensor]:
    out: list[Sensor] = []
    h, w = cfg.height, cfg.width
    for key, s in agent.sim_sensors.items():
        kind = str(s.type).lower()
        if "rgb" in kind:
            out.append(SemnavRGBSensor(s, spaces.Box(0, 255, (h, w, 3), dtype=np.uint8)))
        elif "depth" in kind:
            out.append(SemnavDepthSensor(s, spaces.Box(0.0, 1.0, (h, w, 1), dtype=np.float32)))
        elif "semantic" in kind:
            out.append(SemnavSemanticSensor(s, spaces.Box(-1, np.iinfo(np.int32).max, (h, w, 1), dtype=np.int32)))
        else:
            raise SemNavError(f"{SIM_NAME} has no sensor like habitat.simulator.agents.main_agent.sim_sensors.{key} "
                              f"(type {s.type}); it serves RGB, depth and semantic cameras")
    return out


@registry.register_simulator(name=SIM_NAME)
class SemnavSim(Simulator):
    """habitat-lab ``Simulator`` over semnav's embedded worlds (see the module docstring).

    Args:
        config: habitat's ``habitat.simulator`` config node.
    """

    def __init__(self, config: Any) -> None:
        self.habitat_config = config
        agent = main_agent(config)
        self._camera_cfg = sim_config_from_habitat({"simulator": config, "environment": {"max_episode_steps": 1}})
        self._sensor_suite = SensorSuite(_make_sensors(agent, self._camera_cfg))
        self._env: ObjectNavEnv | None = None
        self._source_key: tuple[Any, ...] | None = None
        self._spec: EpisodeSpec | None = None
        self._scene: SceneFile | None = None
        self._obs: dict[str, Any] | None = None
        self._info: dict[str, Any] = {}
        self._fields: dict[bytes, Any] = {}
        self._last_targets: tuple[Any, bytes] | None = None
        self._seed = 0
        self.category_hint: str | None = None
        """The next episode's target when habitat does not pass the episode to ``reconfigure`` (habitat-lab
        0.2.x): :class:`~semnav.envs.habitat.env.HabitatObjectNavEnv` sets it before each reset."""
        self.reconfigure(config)

    # ---------------------------------------------------------------- habitat API
    @property
    def sensor_suite(self) -> SensorSuite:
        return self._sensor_suite

    @property
    def action_space(self) -> Any:
        return spaces.Discrete(4)

    @property
    def agents(self) -> Any:
        raise SemNavError(f"{SIM_NAME} renders a level camera only: look_up / look_down (and other uses of "
                          "habitat-sim's agent nodes) are not supported")

    def reconfigure(self, config: Any, ep_info: Any = None, should_close_on_new_scene: bool = True) -> None:
        """Load the episode's scene and start state (habitat calls this before every reset)."""
        self.habitat_config = config
        scene_path = str(config.scene)
        if scene_path in ("", "none", "None") or not scene_path.endswith(".semnav.json"):
            if self._spec is None and ep_info is None:
                return  # habitat builds the simulator before it knows an episode; reset() needs one
        scene = SceneFile.read(scene_path)
        self._check_scene(scene, scene_path)
        task = self._env_for(scene).house_task(scene.house_id)
        agent = main_agent(config)
        if bool(agent.is_set_start_state):  # habitat's AgentConfig declares it (False by default)
            xy = world_xy(agent.start_position)
            yaw = world_yaw(agent.start_rotation)
        else:
            start = task.house.agent_start
            if start is None:  # habitat sets the episode's start at reset; until then any navigable cell
                p0 = task.grid.to_world(np.argwhere(task.grid.navigable)[0])
                start = Pose2D(float(p0[0]), float(p0[1]), 0.0)
            xy, yaw = (start.x, start.y), start.yaw
        category = getattr(ep_info, "object_category", None) if ep_info is not None else self.category_hint
        info = (getattr(ep_info, "info", None) or {}) if ep_info is not None else {}
        if category:  # our world category: an export's own, else the one the string names ("couch": sofa)
            category = info.get("semnav_category") or lookup(str(category)) or category
        if not category:
            cats = [c for c in task.house.target_categories() if task.regions(c).instance_ids]
            if not cats:
                raise SemNavError(f"scene {scene_path}: the house has no target with a view point")
            category = cats[0]
        ep_id = str(ep_info.episode_id) if ep_info is not None else ""
        self._spec = EpisodeSpec(ep_id, scene.house_id, xy, yaw, str(category), math.nan)
        self._scene = scene

    def reset(self) -> Observations:
        if self._spec is None or self._env is None:
            raise SemNavError(f"{SIM_NAME}: reset() before any scene was configured (give an episode dataset)")
        obs, info = self._env.reset(options={"episode": self._spec})
        self._fields.clear()
        self._last_targets = None
        return self._observe(obs, info)

    def step(self, action: Any, *args: Any, **kwargs: Any) -> Observations:
        if self._env is None or self._obs is None:
            raise SemNavError(f"{SIM_NAME}: step() before reset()")
        if action is None:  # habitat's stop: nothing moves
            self._info = dict(self._info, collided=False)
            return self._sensor_suite.get_observations(self._obs)
        a = int(action)
        if a == HabitatSimActions.move_forward:
            ours = Action.MOVE_FORWARD
        elif a == HabitatSimActions.turn_left:
            ours = Action.TURN_LEFT
        elif a == HabitatSimActions.turn_right:
            ours = Action.TURN_RIGHT
        else:
            raise SemNavError(f"{SIM_NAME}: action {action!r} is not move_forward, turn_left or turn_right")
        obs, _, _, _, info = self._env.step(ours)
        return self._observe(obs, info)

    def step_physics(self, dt: float) -> None:
        """No physics: a no-op."""

    def seed(self, seed: int) -> None:
        self._seed = int(seed)

    def get_agent_state(self, agent_id: int = 0) -> AgentState:
        pose = self._pose()
        return AgentState(position=habitat_position(pose.xy), rotation=_quat(pose.yaw))

    @property
    def previous_step_collided(self) -> bool:
        """Whether the last MOVE_FORWARD was blocked (a property, as habitat-sim's: habitat's ``Collisions``
        measure and :class:`~semnav.envs.habitat.env.HabitatObjectNavEnv` read it without calling it)."""
        return bool(self._info.get("collided", False))

    def geodesic_distance(self, position_a: Any, position_b: Any, episode: Any = None) -> float:
        """Geodesic metres from ``position_a`` to the nearest of ``position_b`` (one point or a list), inf if none
        is reachable: fast marching over the ground-truth grid from the cells the points fall in."""
        grid = self._grid()
        if self._last_targets is not None and self._last_targets[0] is position_b:
            key = self._last_targets[1]
        else:
            pts = np.asarray(position_b, dtype=np.float64).reshape(-1, 3)
            key = hashlib.sha1(np.ascontiguousarray(pts).tobytes()).digest()
            self._last_targets = (position_b, key)
            if key not in self._fields:
                if len(self._fields) >= 8:
                    self._fields.pop(next(iter(self._fields)))
                xy = np.stack([pts[:, 0], -pts[:, 2]], axis=1)
                cells = grid.to_cell(xy)
                ok = grid.inside(cells)
                src = np.zeros(grid.shape, dtype=bool)
                src[cells[ok, 0], cells[ok, 1]] = True
                self._fields[key] = distance_field(grid, src)
        return float(sample_field(grid, self._fields[key], np.array(world_xy(position_a))))

    def is_navigable(self, point: Any) -> bool:
        grid = self._grid()
        cell = grid.to_cell(np.array(world_xy(point)))
        return bool(grid.inside(cell)) and bool(grid.navigable[cell[0], cell[1]])

    def sample_navigable_point(self) -> list[float]:
        grid = self._grid()
        cells = np.argwhere(grid.navigable)
        rng = np.random.default_rng(self._seed)
        self._seed += 1
        return habitat_position(grid.to_world(cells[int(rng.integers(len(cells)))])).tolist()

    def get_observations_at(self, position: Any = None, rotation: Any = None,
                            keep_agent_at_new_pose: bool = False) -> Observations | None:
        if position is None and rotation is None:
            return self._sensor_suite.get_observations(self._obs) if self._obs is not None else None
        raise SemNavError(f"{SIM_NAME}: get_observations_at another pose is not supported")

    @property
    def up_vector(self) -> np.ndarray:
        return np.array([0.0, 1.0, 0.0])

    @property
    def forward_vector(self) -> np.ndarray:
        return np.array([0.0, 0.0, -1.0])

    def render(self, mode: str = "rgb") -> Any:
        if self._obs is None:
            return None
        return self._obs["rgb"] if mode == "rgb" else self._obs.get(mode)

    def close(self, destroy: bool = True) -> None:
        if self._env is not None:
            self._env.close()
        self._env = None
        self._source_key = None

    # ---------------------------------------------------------------- semnav extras
    @property
    def semnav_env(self) -> ObjectNavEnv:
        """The :class:`~semnav.sim.env.ObjectNavEnv` that simulates the current episode."""
        if self._env is None:
            raise SemNavError(f"{SIM_NAME}: no scene loaded yet")
        return self._env

    @property
    def semnav_spec(self) -> EpisodeSpec | None:
        """Our :class:`~semnav.sim.episodes.EpisodeSpec` of the current episode (its geodesic distance NaN)."""
        return self._spec

    @property
    def semnav_info(self) -> dict[str, Any]:
        """The wrapped env's last ``info`` (world pose, labels, goal field, collisions; see ObjectNavEnv)."""
        return self._info

    # ---------------------------------------------------------------- helpers
    def _check_scene(self, scene: SceneFile, path: str) -> None:
        cfg = self._camera_cfg
        for name, ours, theirs in (("agent radius", scene.agent_radius, cfg.agent_radius),
                                   ("camera height", scene.camera_height, cfg.camera_height)):
            if abs(ours - theirs) > 1e-9:
                raise SemNavError(f"scene {path} was exported for {name} {ours} m but the habitat config says "
                                  f"{theirs} m: its view points would be wrong; export it again with these settings")

    def _env_for(self, scene: SceneFile) -> ObjectNavEnv:
        cfg = dataclasses.replace(self._camera_cfg, max_steps=UNLIMITED_STEPS, grid_resolution=scene.grid_resolution,
                                  success_distance=scene.success_distance)
        key = (scene.houses, scene.asset_sizes, cfg)
        if self._env is None or self._source_key != key:
            from semnav.datasets.sources import house_source

            if self._env is not None:
                self._env.close()
            houses, _ = house_source(scene.houses, scene.asset_sizes)
            self._env = ObjectNavEnv(houses, cfg)
            self._source_key = key
        return self._env

    def _observe(self, obs: dict[str, Any], info: dict[str, Any]) -> Observations:
        labels = info.get("labels")
        sim_obs = {"rgb": obs["rgb"], "depth": obs["depth"]}
        if labels is not None:
            sim_obs["semantic"] = np.asarray(labels.instance, dtype=np.int32)[..., None]
        self._obs, self._info = sim_obs, info
        return self._sensor_suite.get_observations(sim_obs)

    def _pose(self) -> Pose2D:
        pose = self._info.get("pose")
        if pose is None:
            if self._spec is None:
                raise SemNavError(f"{SIM_NAME}: no episode yet")
            return Pose2D(self._spec.start_position[0], self._spec.start_position[1], self._spec.start_yaw)
        return pose

    def _grid(self) -> Any:
        if self._env is None or self._spec is None:
            raise SemNavError(f"{SIM_NAME}: no scene loaded yet")
        return self._env.house_task(self._spec.house_id).grid


__all__ = ["SIM_NAME", "SemnavDepthSensor", "SemnavRGBSensor", "SemnavSemanticSensor", "SemnavSim"]
