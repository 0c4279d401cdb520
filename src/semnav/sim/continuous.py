"""The embedded simulator as a continuous robot: velocities, goal poses, relative motions, odometry, time.

:class:`ContinuousSim` is :class:`~semnav.sim.world.World` (houses, rendering, collision checks) and
:class:`~semnav.sim.task.ObjectNavTask` (goal, success, measures) with continuous kinematics instead of
one discrete move per step:

* ``set_twist(v, w)``: a velocity command (``cmd_vel``), held until the next one or for
  ``cmd_timeout_s`` (a base's safety stop);
* ``set_goal(x, y, yaw)``: a goal pose for the stand-in navigation stack
  (:class:`~semnav.sim.goal_follower.GoalFollower`, Nav2 on ``/goal_pose``);
* ``apply_discrete(action)``: Habitat's action as an exact relative motion (:meth:`World.move`, what
  ``semnav eval`` does; for a robot whose SDK executes relative motions);
* ``advance(dt)``: time passes in ``1 / control_hz`` sub-steps: the commanded velocity is approached
  within the acceleration limits (the robot does **not** move exactly as commanded), optionally scaled
  by seeded noise, and integrated as a unicycle; a sub-step onto a cell that is not navigable is
  blocked (no sliding: the translation is lost, the turn happens).

Odometry is the true pose (the ``odom`` frame is the world frame) with its stamp, the simulated time in
seconds since the reset. The task counts the agent's decisions as steps (:meth:`end_step`): path
length is the distance driven, collisions are the decisions during which a sub-step was blocked,
success is judged where the robot is when the agent says STOP.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, CameraSpec, Embodiment, LabelFrames, Pose2D, StepRecord, wrap_angle
from semnav.measures.base import StepFacts
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.goal_follower import GoalFollower, GoalFollowerConfig
from semnav.sim.houses import HouseSource
from semnav.sim.task import ObjectNavTask
from semnav.sim.world import HouseRenderer, World


@dataclass(frozen=True)
class KinematicsConfig:
    """The continuous robot's settings (``--set kinematics.<key>`` of ``semnav bench robot``).

    Attributes:
        control_hz: integration sub-steps per simulated second.
        max_linear_mps: the base's top speed, m/s (commands beyond it are clipped; never backwards
            beyond it either).
        max_angular_rps: the base's top yaw rate, rad/s.
        linear_accel_mps2: how fast the speed follows the command, m/s^2.
        angular_accel_rps2: how fast the yaw rate follows the command, rad/s^2.
        velocity_noise: standard deviation of a multiplicative noise on the executed velocities, drawn
            per sub-step from ``seed`` and the episode (0: none).
        seed: the noise's seed.
        cmd_timeout_s: a velocity command older than this is dropped (the base stops), seconds.
        goal: the navigation stack stand-in.
    """

    control_hz: float = 20.0
    max_linear_mps: float = 0.5
    max_angular_rps: float = 1.0
    linear_accel_mps2: float = 1.0
    angular_accel_rps2: float = 3.0
    velocity_noise: float = 0.0
    seed: int = 0
    cmd_timeout_s: float = 0.5
    goal: GoalFollowerConfig = field(default_factory=GoalFollowerConfig)

    def __post_init__(self) -> None:
        for name in ("control_hz", "max_linear_mps", "max_angular_rps", "linear_accel_mps2", "angular_accel_rps2",
                     "cmd_timeout_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not (math.isfinite(self.velocity_noise) and 0.0 <= self.velocity_noise < 1.0):
            raise ValueError(f"velocity_noise must be in [0, 1), got {self.velocity_noise}")


@dataclass(frozen=True, eq=False)
class SimFrame:
    """What the sim's sensors give at one instant.

    Attributes:
        stamp: simulated seconds since the reset.
        rgb: (H, W, 3) uint8.
        depth_m: (H, W) float32 metric Z-depth, metres (inf where nothing was hit: beyond range).
        labels: the simulator's label frames aligned with ``rgb``.
        pose: the odometry pose (world frame = odom frame).
    """

    stamp: float
    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    labels: LabelFrames
    pose: Pose2D


class ContinuousSim:
    """ObjectNav on embedded houses with a continuously moving robot (see the module docstring).

    Args:
        houses: where houses come from (default: procedural houses).
        config: simulator settings (cameras, step and turn sizes of ``apply_discrete``, radius, max steps).
        kinematics: the continuous robot's settings.
        renderer: a renderer to use instead of making one.
    """

    def __init__(self, houses: HouseSource | None = None, config: SimConfig = SimConfig(),
                 kinematics: KinematicsConfig = KinematicsConfig(), renderer: HouseRenderer | None = None) -> None:
        self.world = World(houses, config, renderer)
        self.task = ObjectNavTask()
        self.config = config
        self.kinematics = kinematics
        self.camera: CameraSpec = config.camera
        self.embodiment: Embodiment = config.embodiment
        self.follower = GoalFollower(kinematics.goal)
        self.time = 0.0
        self._started = False

    def reset(self, spec: EpisodeSpec) -> None:
        """Start ``spec``: the robot at rest at its start, no command, time 0."""
        truth = self.world.house_task(spec.house_id)
        goal = truth.goal(spec.object_category)
        start = Pose2D(spec.start_position[0], spec.start_position[1], wrap_angle(spec.start_yaw))
        self.world.place(truth, start, spec.episode_id)
        self.time = 0.0
        self._v = self._w = 0.0
        self._cmd: tuple[float, float, float] | None = None  # (v, w, time)
        self.follower.cancel()
        self._steps = 0
        self._moved = 0.0
        self._collided = False
        self._stopped = False
        self._labels: LabelFrames | None = None
        self._rng = np.random.default_rng([self.kinematics.seed, zlib.crc32(spec.episode_id.encode())])
        self.task.reset(spec, goal, StepFacts(0, start))
        self._started = True

    # ------------------------------------------------------------------ sensors
    @property
    def pose(self) -> Pose2D:
        """The robot's true (and odometry) pose, world frame."""
        return self.world.pose

    @property
    def odometry_pose(self) -> Pose2D:
        """The pose the robot's odometry reports, world frame: the truth unless ``sim.noise.odometry``
        drifts it (:mod:`semnav.sim.noise`)."""
        return self.world.odometry_pose

    @property
    def velocity(self) -> tuple[float, float]:
        """The executed (forward m/s, yaw rate rad/s) now."""
        return self._v, self._w

    def sense(self) -> SimFrame:
        """Render the cameras' view now."""
        obs, labels = self.world.sense()
        self._labels = labels
        assert labels.depth_m is not None
        rgb = np.asarray(obs["rgb"], dtype=np.uint8)  # World.sense gives (H, W, 3) uint8 (no copy)
        depth_m = labels.depth_m
        noise = self.config.noise
        if noise.active and (noise.depth > 0.0 or noise.frames > 0.0):  # the camera's noisy reading
            depth_m = self.camera.denormalize_depth(np.asarray(obs["depth"])[..., 0])
        return SimFrame(self.time, rgb, depth_m, labels, self.world.pose)

    # ------------------------------------------------------------------ commands
    def set_twist(self, v: float, w: float) -> None:
        """A velocity command (base frame: m/s forward, rad/s CCW), held until replaced or timed out."""
        k = self.kinematics
        self._cmd = (max(-k.max_linear_mps, min(k.max_linear_mps, float(v))),
                     max(-k.max_angular_rps, min(k.max_angular_rps, float(w))), self.time)
        self.follower.cancel()

    def set_goal(self, x: float, y: float, yaw: float) -> None:
        """A goal pose (odom = world frame) for the navigation stack stand-in; velocity commands stop."""
        self._cmd = None
        self.follower.set_goal(self.world.house.grid, Pose2D(float(x), float(y), float(yaw)))

    def cancel_goal(self) -> None:
        """Drop the goal and any velocity command: the robot brakes to a stop."""
        self.follower.cancel()
        self._cmd = None

    @property
    def goal_state(self) -> str:
        """The stand-in navigation stack's state: idle, active, succeeded or failed."""
        return self.follower.state

    def apply_discrete(self, action: Action) -> None:
        """Execute an action as the exact relative motion of ``semnav eval`` (instantly, the robot at rest)."""
        a = Action(int(action))
        if a == Action.STOP:
            return
        m = self.world.move(a)
        self._moved += m.moved_m
        self._collided |= m.collided
        self._v = self._w = 0.0

    def advance(self, dt: float) -> None:
        """Let ``dt`` seconds pass (sub-steps of ``1 / control_hz``)."""
        k = self.kinematics
        n = max(1, int(round(dt * k.control_hz)))
        h = dt / n
        for _ in range(n):
            v, w = self._target_velocity(h)
            self._v += max(-k.linear_accel_mps2 * h, min(k.linear_accel_mps2 * h, v - self._v))
            self._w += max(-k.angular_accel_rps2 * h, min(k.angular_accel_rps2 * h, w - self._w))
            ev, ew = self._v, self._w
            if k.velocity_noise > 0.0:
                ev *= 1.0 + k.velocity_noise * float(self._rng.standard_normal())
                ew *= 1.0 + k.velocity_noise * float(self._rng.standard_normal())
            if ev != 0.0 or ew != 0.0:
                m = self.world.drive(ev * h, ew * h)
                self._moved += m.moved_m
                if m.collided:
                    self._collided = True
                    self._v = 0.0  # a blocked base stops
                self.follower.moved(self.world.pose, m.moved_m, m.collided, h)
            self.time += h

    def _target_velocity(self, h: float) -> tuple[float, float]:
        k = self.kinematics
        if self.follower.state == "active":
            return self.follower.twist(self.world.pose, k.max_linear_mps, k.max_angular_rps, k.linear_accel_mps2,
                                       k.angular_accel_rps2, h)
        if self._cmd is None or self.time - self._cmd[2] > k.cmd_timeout_s:
            return 0.0, 0.0
        return self._cmd[0], self._cmd[1]

    # ------------------------------------------------------------------ the task
    def end_step(self, action: Action, record: StepRecord | None = None) -> StepFacts:
        """One decision of the agent ended (``action`` was executed, or is STOP): the measures' step.
        Returns the step's facts (for the runner's step measures)."""
        a = Action(int(action))
        self._steps += 1
        self._stopped = a == Action.STOP
        facts = StepFacts(self._steps, self.world.pose, a, self._collided, self._moved, self._stopped, self._labels,
                          record)
        self._moved, self._collided = 0.0, False
        self.task.update(facts)
        return facts

    def stop(self) -> None:
        """The agent's STOP: the robot halts and the task judges success where it stands."""
        self.cancel_goal()
        self._v = self._w = 0.0

    @property
    def done(self) -> bool:
        """STOP was said, or the decisions reached ``max_steps``."""
        return self._stopped or self._steps >= self.config.max_steps

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        """World poses (x, y, yaw) of every sub-step since the reset, the start included."""
        return self.world.trajectory

    @property
    def info(self) -> dict[str, Any]:
        """:class:`~semnav.sim.env.ObjectNavEnv`'s info keys for the episode so far."""
        t = self.task
        return {"pose": self.world.pose, "labels": self._labels, "steps": self._steps,
                "collisions": t.collisions.value, "collided": False, "path_length": t.path_length.value,
                "distance_to_goal": t.distance.value, "success": t.success.value, "stopped": self._stopped,
                "done": self.done, "episode": t.episode, "goal": t.goal, "house": self.world.house.house,
                "spl": t.spl.value, "soft_spl": t.soft_spl.value, "time_s": self.time}

    def close(self) -> None:
        """Release the renderer."""
        self.world.close()


__all__ = ["ContinuousSim", "KinematicsConfig", "SimFrame"]
