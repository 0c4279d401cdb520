"""The embedded ObjectNav environment, Gymnasium-style, with Habitat's observation conventions.

:class:`ObjectNavEnv` composes a :class:`~semnav.sim.world.World` (house, occupancy, kinematics,
rendering) and an :class:`~semnav.sim.task.ObjectNavTask` (goal, success region, measures,
termination); the env itself counts steps and truncates at ``max_steps``.

Observations (habitat-lab ObjectNav HM3D):

* ``rgb``: (H, W, 3) uint8.
* ``depth``: (H, W, 1) float32, metric z-depth clipped to [min_depth, max_depth] and normalised
  to [0, 1]; pixels that hit nothing read 1.0 (beyond range).
* ``gps``: (2,) float32, [forward, right] metres in the episode-start frame (EpisodicGPSSensor:
  ``[-z, x]`` of the start-frame position in habitat's -z-forward, x-right agent frame).
* ``compass``: (1,) float32, heading relative to the start in radians, positive to the left,
  wrapped to [-pi, pi).
* ``objectgoal``: (1,) int64 HM3D goal id of the target category.

``env.embodiment`` (:class:`~semnav.datatypes.Embodiment`) is what agents are built with.

``info`` carries simulator truth for metrics, plots and, through the runner's
:class:`~semnav.datatypes.Privileged` view, for the agents that declare a need for it:
``pose`` (world :class:`Pose2D`), ``labels`` (:class:`LabelFrames`), ``steps``, ``collisions``,
``collided``, ``path_length``, ``distance_to_goal``, ``success``, ``episode``, ``goal``
(:class:`GoalField`), ``house``.
"""

from __future__ import annotations

import logging
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import (
    AGENT_RADIUS_M,
    SUCCESS_DISTANCE_M,
    Action,
    CameraSpec,
    Embodiment,
    Pose2D,
    wrap_angle,
)
from semnav.measures.base import StepFacts
from semnav.sim.episodes import EpisodeSpec, HouseTask, SamplerConfig, sample_episodes
from semnav.sim.houses import HouseSource
from semnav.sim.noise import NoiseConfig, noise_field
from semnav.sim.occupancy import OccupancyConfig
from semnav.sim.render import RenderConfig
from semnav.sim.task import ObjectNavTask
from semnav.sim.visibility import VisibilityConfig
from semnav.sim.world import HouseRenderer, World
from semnav.spaces import ACTION_SPACE, BoxSpace, DiscreteSpace, objectnav_observation_space

log = logging.getLogger(__name__)

MIN_IMAGE_SIDE = 8
"""Smallest image side (pixels) the simulator renders."""
MAX_IMAGE_SIDE = 4096
"""Largest image side (pixels) the simulator renders: beyond it an offscreen framebuffer is refused
by most GL drivers or takes gigabytes (a 4096 x 4096 frame is 64 MiB per RGBA layer)."""
MIN_GRID_RESOLUTION = 0.01
"""Finest ground-truth occupancy cell (metres): finer grids of a 30 m house take gigabytes."""
MAX_GRID_RESOLUTION = 1.0
"""Coarsest ground-truth occupancy cell (metres)."""


@dataclass(frozen=True)
class SimConfig:
    """Embedded simulator settings (``--set sim.<key>=...``).

    Attributes:
        width: image width in pixels, in [8, 4096].
        height: image height in pixels, in [8, 4096].
        hfov_deg: horizontal field of view in degrees, in (0, 180).
        camera_height: metres above the floor (> 0).
        min_depth: metres, depth normalisation lower bound (>= 0).
        max_depth: metres, depth normalisation upper bound (finite, > min_depth).
        forward_step: metres per MOVE_FORWARD (> 0).
        turn_deg: degrees per TURN_LEFT / TURN_RIGHT, in (0, 180].
        agent_radius: metres (>= 0): the one robot radius, of the embodiment, the occupancy grid and
            generated houses (:meth:`ProceduralHouses.for_agent <semnav.sim.houses.ProceduralHouses.for_agent>`).
        max_steps: episode step limit (STOP counts as a step; >= 1).
        success_distance: metres from the object's footprint for view points (> 0): the one radius episodes
            are sampled for (:func:`~semnav.sim.episodes.sample_episodes`) and scored against.
        grid_resolution: metres per cell of the ground-truth occupancy grid, in [0.01, 1].
        render: the renderer's lighting, background and clip planes (``sim.render.ambient=...``).
        visibility: the view-point test of success regions (``sim.visibility.max_samples=...``), the
            one episodes are sampled and scored with; its camera is at ``camera_height``.
        noise: actuation, odometry, depth, RGB and frame noise (:mod:`semnav.sim.noise`, docs/noise.md;
            off by default): ``sim.noise=robot`` or ``sim.noise.preset=robot`` picks a preset,
            ``sim.noise.depth=2`` one multiplier.

    Raises:
        ValueError: a setting out of its range (the message starts with the setting's name;
            :func:`semnav.config.from_mapping` turns it into a ConfigError naming ``sim.<key>``).
    """

    width: int = 640
    height: int = 480
    hfov_deg: float = 79.0
    camera_height: float = 0.88
    min_depth: float = 0.5
    max_depth: float = 5.0
    forward_step: float = 0.25
    turn_deg: float = 30.0
    agent_radius: float = AGENT_RADIUS_M
    max_steps: int = 500
    success_distance: float = SUCCESS_DISTANCE_M
    grid_resolution: float = 0.05
    render: RenderConfig = field(default_factory=RenderConfig)
    visibility: VisibilityConfig = field(default_factory=VisibilityConfig)
    noise: NoiseConfig = noise_field()

    def __post_init__(self) -> None:
        for name, v in (("width", self.width), ("height", self.height), ("max_steps", self.max_steps)):
            if isinstance(v, bool) or not isinstance(v, numbers.Integral):
                raise ValueError(f"{name} must be an integer, got {v!r}")
        for name, v in (("width", self.width), ("height", self.height)):
            if not MIN_IMAGE_SIDE <= v <= MAX_IMAGE_SIDE:
                raise ValueError(f"{name} must be in [{MIN_IMAGE_SIDE}, {MAX_IMAGE_SIDE}] pixels, got {v}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")
        for name, x in (("forward_step", self.forward_step), ("turn_deg", self.turn_deg),
                        ("camera_height", self.camera_height), ("success_distance", self.success_distance)):
            if not (math.isfinite(x) and x > 0):
                raise ValueError(f"{name} must be a positive number, got {x}")
        if not (math.isfinite(self.hfov_deg) and 0.0 < self.hfov_deg < 180.0):
            raise ValueError(f"hfov_deg must be in (0, 180) degrees, got {self.hfov_deg}")
        if not (math.isfinite(self.min_depth) and self.min_depth >= 0.0):
            raise ValueError(f"min_depth must be >= 0 metres, got {self.min_depth}")
        if not math.isfinite(self.max_depth):
            raise ValueError(f"max_depth must be a finite number of metres, got {self.max_depth}")
        if not self.min_depth < self.max_depth:
            raise ValueError(f"min_depth must be less than max_depth, got min_depth={self.min_depth}, "
                             f"max_depth={self.max_depth} metres")
        if not (math.isfinite(self.grid_resolution) and MIN_GRID_RESOLUTION <= self.grid_resolution <= MAX_GRID_RESOLUTION):
            raise ValueError(f"grid_resolution must be in [{MIN_GRID_RESOLUTION}, {MAX_GRID_RESOLUTION}] metres, "
                             f"got {self.grid_resolution}")
        if not (math.isfinite(self.agent_radius) and self.agent_radius >= 0):
            raise ValueError(f"agent_radius must be >= 0 metres, got {self.agent_radius}")
        if self.turn_deg > 180.0:
            raise ValueError(f"turn_deg must be at most 180, got {self.turn_deg}")
        self.camera  # noqa: B018 - CameraSpec's own checks (none should fire after the above)
        self.embodiment  # noqa: B018 - Embodiment's own checks

    @property
    def camera(self) -> CameraSpec:
        """The camera these settings describe."""
        return CameraSpec(self.width, self.height, math.radians(self.hfov_deg), self.camera_height,
                          self.min_depth, self.max_depth)

    @property
    def embodiment(self) -> Embodiment:
        """The robot these settings describe (handed to agents)."""
        return Embodiment(camera=self.camera, forward_step_m=self.forward_step, turn_rad=math.radians(self.turn_deg),
                          agent_radius_m=self.agent_radius, max_steps=self.max_steps)

    @property
    def occupancy(self) -> OccupancyConfig:
        """Occupancy-grid settings for the simulator's truth."""
        return OccupancyConfig(resolution=self.grid_resolution, agent_radius=self.agent_radius,
                               agent_height=self.camera_height)


class ObjectNavEnv:
    """ObjectNav on embedded houses.

    Args:
        houses: where houses come from (default: procedural houses).
        config: simulator settings.
        renderer: a :class:`~semnav.sim.world.HouseRenderer`; by default a
            :class:`~semnav.sim.render.Renderer` created on first use.
        task: the task (default: an :class:`~semnav.sim.task.ObjectNavTask` with its own measures).

    Attributes:
        world: the :class:`~semnav.sim.world.World` (house, pose, camera).
        task: the :class:`~semnav.sim.task.ObjectNavTask` (goal, measures, termination).
        camera, embodiment: the robot agents are built with.
        observation_space, action_space: what :meth:`reset` / :meth:`step` return and accept
            (:mod:`semnav.spaces`).

    ``reset(seed=s)`` samples an episode from ``s``; ``reset(options={"episode": spec})`` runs a given one.
    """

    def __init__(self, houses: HouseSource | None = None, config: SimConfig = SimConfig(),
                 renderer: HouseRenderer | None = None, task: ObjectNavTask | None = None) -> None:
        self.world = World(houses, config, renderer)
        self.task = task if task is not None else ObjectNavTask()
        self.houses: HouseSource = self.world.houses
        self.config = config
        self.camera: CameraSpec = config.camera
        self.embodiment: Embodiment = config.embodiment
        self.observation_space: dict[str, BoxSpace] = objectnav_observation_space(self.camera)
        self.action_space: DiscreteSpace = ACTION_SPACE
        self._steps = 0
        self._stopped = False
        self._done = False
        self._started = False
        self._closed = False

    # ------------------------------------------------------------------ setup
    def house_task(self, house_id: str) -> HouseTask:
        """Ground truth (occupancy, goals) of a house of this env's source (the last few cached)."""
        return self.world.house_task(house_id)

    def task_for(self, spec: EpisodeSpec) -> HouseTask:
        """Ground truth (occupancy, goals) for the episode's house."""
        return self.house_task(spec.house_id)

    # ------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: ``options["episode"]`` if given, else one sampled from ``seed``."""
        spec = (options or {}).get("episode")
        if spec is None:
            spec = sample_episodes(self.houses, 1, seed if seed is not None else 0,
                                   SamplerConfig(episodes_per_house=1), self.config.occupancy, self.config.camera_height,
                                   self.config.success_distance, self.config.visibility)[0]
        if not isinstance(spec, EpisodeSpec):
            raise TypeError(f"options['episode'] must be an EpisodeSpec, got {type(spec).__name__}")
        truth = self.house_task(spec.house_id)
        goal = truth.goal(spec.object_category)  # fail early if the target has no view point
        start = Pose2D(spec.start_position[0], spec.start_position[1], wrap_angle(spec.start_yaw))
        self._steps, self._stopped, self._done, self._started, self._closed = 0, False, False, True, False
        self.world.place(truth, start, spec.episode_id)
        obs, facts = self._sense(None, False, 0.0)
        self.task.reset(spec, goal, facts)
        obs.update(self.task.observation())
        return obs, self._info(facts)

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one action. Returns (observation, reward, terminated, truncated, info).

        Raises:
            RuntimeError: before :meth:`reset`, after the episode ended, or after :meth:`close`.
        """
        if self._closed:
            raise RuntimeError("step() after close(): the env is closed; call reset() to start a new episode "
                               "(it makes a new renderer)")
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("episode is over; call reset()")
        a = Action(int(action))
        self._steps += 1
        motion = self.world.move(a)
        self._stopped = self.task.terminated(a)
        truncated = not self._stopped and self._steps >= self.config.max_steps
        self._done = self._stopped or truncated
        obs, facts = self._sense(a, motion.collided, motion.moved_m)
        self.task.update(facts)
        obs.update(self.task.observation())
        return obs, 0.0, self._stopped, truncated, self._info(facts)

    def close(self) -> None:
        """Release the renderer's GL context (a later :meth:`reset` makes a new one; :meth:`step` before it is refused)."""
        self.world.close()
        self._closed = True

    def __enter__(self) -> ObjectNavEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ helpers
    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        """World poses (x, y, yaw) visited so far in this episode, the start included."""
        return self.world.trajectory if self._started else []

    def record_extra(self) -> dict[str, Any]:
        """What this env adds to an episode record's ``extra`` at the end: nothing without noise; with
        ``sim.noise`` on, ``noise``: frames late and dropped, and the odometer's final error (metres,
        degrees) when odometry drifts."""
        return self.world.noise_extra()

    def gps_compass(self, pose: Pose2D) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Habitat GPS ``[forward, right]`` and compass (left positive) of a world pose."""
        return self.world.gps_compass(pose)

    def _sense(self, action: Action | None, collided: bool, moved_m: float) -> tuple[dict[str, Any], StepFacts]:
        obs, labels = self.world.sense()
        return obs, StepFacts(self._steps, self.world.pose, action, collided, moved_m, self._stopped, labels)

    def _info(self, facts: StepFacts) -> dict[str, Any]:
        task = self.task
        return {
            "pose": facts.pose,
            "labels": facts.labels,
            "steps": self._steps,
            "collisions": task.collisions.value,
            "collided": facts.collided,
            "path_length": task.path_length.value,
            "distance_to_goal": task.distance.value,
            "success": task.success.value,
            "stopped": self._stopped,
            "done": self._done,
            "episode": task.episode,
            "goal": task.goal,
            "house": self.world.house.house,
        }
