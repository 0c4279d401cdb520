"""The embedded world: houses, occupancy, kinematics and rendering (no goals, no success).

:class:`World` is the physics half of :class:`~semnav.sim.env.ObjectNavEnv` (as dm_control's
``Physics`` is to its ``Task``): it places the agent in a house, moves it (blocked moves do not slide
unless ``sim.noise.slide``) and renders what its camera sees, with the noise of ``sim.noise``
(:mod:`semnav.sim.noise`; off by default: then nothing is drawn and every step is exact). What the episode is for (the target, its success region, the
measures, when it ends) is :class:`~semnav.sim.task.ObjectNavTask`'s.

Frames: world poses are (x, y) metres and a yaw in radians, CCW from +x; GPS and compass are
habitat's (``[forward, right]`` metres from the start, heading left positive, wrapped to [-pi, pi)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, CameraSpec, Embodiment, LabelFrames, Pose2D, wrap_angle
from semnav.sim.episodes import HouseTask
from semnav.sim.house import House
from semnav.sim.houses import HouseSource, ProceduralHouses
from semnav.sim.noise import (
    LOCOBOT,
    FrameDelivery,
    Odometer,
    actuate,
    episode_rng,
    noisy_depth,
    noisy_rgb,
    slide,
)

if TYPE_CHECKING:
    from semnav.sim.env import SimConfig
    from semnav.sim.render import RenderedFrame

HOUSES_KEPT = 4
"""Houses whose ground truth (occupancy, goal fields) the world keeps cached."""


class HouseRenderer(Protocol):
    """What renders a house (:class:`~semnav.sim.render.Renderer` is one)."""

    def load_house(self, house: House) -> None:
        """Replace the house drawn."""
        ...

    def render(self, pose: Pose2D) -> RenderedFrame:
        """The view from a world pose (camera at the configured height, level)."""
        ...

    def close(self) -> None:
        """Release the GL context."""
        ...


@dataclass(frozen=True)
class Motion:
    """What one action did to the agent.

    Attributes:
        pose: the world pose after the action.
        collided: a MOVE_FORWARD was blocked (the agent did not move).
        moved_m: metres moved.
    """

    pose: Pose2D
    collided: bool = False
    moved_m: float = 0.0


class World:
    """Houses, the agent's pose and its camera.

    Args:
        houses: where houses come from (default: procedural houses made for ``config.agent_radius``).
        config: the simulator settings (a :class:`~semnav.sim.env.SimConfig`).
        renderer: a :class:`HouseRenderer`; by default a :class:`~semnav.sim.render.Renderer` created
            on first use.
    """

    def __init__(self, houses: HouseSource | None, config: SimConfig, renderer: HouseRenderer | None = None) -> None:
        self.houses: HouseSource = houses if houses is not None else ProceduralHouses.for_agent(config.agent_radius)
        self.config = config
        self.camera: CameraSpec = config.camera
        self.embodiment: Embodiment = config.embodiment
        self._renderer = renderer
        self._rendered_house: str | None = None
        self._truth: dict[str, HouseTask] = {}
        self._house: HouseTask | None = None
        self._pose = Pose2D(0.0, 0.0, 0.0)
        self._start = self._pose
        self._trajectory: list[tuple[float, float, float]] = []
        self._rng: np.random.Generator | None = None
        self._odometer: Odometer | None = None
        self._frames: FrameDelivery | None = None

    def house_task(self, house_id: str) -> HouseTask:
        """Ground truth (occupancy, goals) of a house of this world's source (the last few cached)."""
        if house_id not in self._truth:
            if len(self._truth) >= HOUSES_KEPT:
                self._truth.pop(next(iter(self._truth)))
            c = self.config
            self._truth[house_id] = HouseTask(self.houses.get(house_id), c.occupancy, c.camera_height,
                                              c.success_distance, c.visibility)
        return self._truth[house_id]

    def place(self, house: HouseTask, start: Pose2D, episode_id: str = "") -> None:
        """Put the agent at ``start`` (world pose) in ``house``; the trajectory restarts there.

        ``episode_id`` seeds the episode's noise draws (with ``sim.noise.seed``), when noise is on.
        """
        self._house = house
        self._pose = self._start = start
        self._trajectory = [(start.x, start.y, start.yaw)]
        noise = self.config.noise
        if noise.active:
            self._rng = episode_rng(noise.seed, episode_id)
            self._odometer = Odometer(start, noise, self._rng)
            self._frames = FrameDelivery(noise, self._rng)
        self._ensure_renderer(house.house)

    @property
    def house(self) -> HouseTask:
        """The ground truth of the house the agent is in."""
        if self._house is None:
            raise RuntimeError("no house yet: place the agent first")
        return self._house

    @property
    def pose(self) -> Pose2D:
        """The agent's world pose."""
        return self._pose

    @property
    def odometry_pose(self) -> Pose2D:
        """The world pose the robot's odometry reports (the truth unless ``sim.noise.odometry`` > 0)."""
        n = self.config.noise
        if n.active and n.odometry > 0.0 and self._odometer is not None:
            return self._odometer.pose
        return self._pose

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        """World poses (x, y, yaw) since :meth:`place`, the start included."""
        return list(self._trajectory)

    def move(self, action: Action) -> Motion:
        """Apply one action: MOVE_FORWARD (blocked if the segment is not free), a turn, or STOP (nothing).

        With ``sim.noise`` on, :meth:`_noisy_move` does it instead.
        """
        if self.config.noise.active:
            return self._noisy_move(action)
        p, c = self._pose, self.config
        motion = Motion(p)
        if action == Action.MOVE_FORWARD:
            nxt = np.array([p.x + c.forward_step * math.cos(p.yaw), p.y + c.forward_step * math.sin(p.yaw)])
            if self.house.grid.segment_free(p.xy, nxt):
                motion = Motion(Pose2D(float(nxt[0]), float(nxt[1]), p.yaw), moved_m=c.forward_step)
            else:
                motion = Motion(p, collided=True)
        elif action in (Action.TURN_LEFT, Action.TURN_RIGHT):
            turn = math.radians(c.turn_deg) * (1.0 if action == Action.TURN_LEFT else -1.0)
            motion = Motion(Pose2D(p.x, p.y, wrap_angle(p.yaw + turn)))
        self._pose = motion.pose
        self._trajectory.append((motion.pose.x, motion.pose.y, motion.pose.yaw))
        return motion

    def _noisy_move(self, action: Action) -> Motion:
        """One action with actuation noise, sliding and the odometer (:mod:`semnav.sim.noise`).

        The executed motion (translation then turn, robot frame) is the command with PyRobot's noise;
        a translation that is not free stops (or slides along the obstacle with ``slide``) and counts
        as a collision, for any action (habitat-sim's rule); the turn always happens.
        """
        p, c, n = self._pose, self.config, self.config.noise
        assert self._rng is not None and self._odometer is not None
        if action == Action.STOP:
            return Motion(p)
        fwd = c.forward_step if action == Action.MOVE_FORWARD else 0.0
        turn = 0.0 if action == Action.MOVE_FORWARD else math.radians(c.turn_deg) * (
            1.0 if action == Action.TURN_LEFT else -1.0)
        f, left, t = actuate(self._rng, fwd, turn, n.actuation, LOCOBOT[n.controller])
        cy, sy = math.cos(p.yaw), math.sin(p.yaw)
        target = np.array([p.x + f * cy - left * sy, p.y + f * sy + left * cy])
        collided = False
        nxt = target
        if (f != 0.0 or left != 0.0) and not self.house.grid.segment_free(p.xy, target):
            collided = True
            nxt = slide(self.house.grid.segment_free, p.xy, target) if n.slide else p.xy
        d = nxt - p.xy
        moved = float(math.hypot(d[0], d[1]))
        actuated = (float(d[0] * cy + d[1] * sy), float(-d[0] * sy + d[1] * cy), t)
        # The bumper tells the odometer of a collision: it then counts what the wheels did (the truth).
        self._odometer.step(actuated if collided else (fwd, 0.0, turn), actuated)
        motion = Motion(Pose2D(float(nxt[0]), float(nxt[1]), wrap_angle(p.yaw + t)), collided, moved)
        self._pose = motion.pose
        self._trajectory.append((motion.pose.x, motion.pose.y, motion.pose.yaw))
        return motion

    def drive(self, forward_m: float, turn_rad: float) -> Motion:
        """One short continuous move (a kinematic sub-step): turn half of ``turn_rad``, go ``forward_m``
        metres along that heading, turn the other half (a unicycle's arc, to second order).

        A translation onto a cell that is not navigable is blocked (the agent stays, no sliding) and the
        turn still happens; ``collided`` says so.
        """
        p = self._pose
        mid = p.yaw + turn_rad / 2.0
        nxt = np.array([p.x + forward_m * math.cos(mid), p.y + forward_m * math.sin(mid)])
        collided = forward_m != 0.0 and not self.house.grid.segment_free(p.xy, nxt)
        if collided or forward_m == 0.0:
            nxt = p.xy
        motion = Motion(Pose2D(float(nxt[0]), float(nxt[1]), wrap_angle(p.yaw + turn_rad)), collided,
                        0.0 if collided else abs(forward_m))
        if self._odometer is not None and self.config.noise.active:  # the wheels count what happened
            step = (0.0 if collided else forward_m, 0.0, turn_rad)
            self._odometer.step(step, step)
        self._pose = motion.pose
        self._trajectory.append((motion.pose.x, motion.pose.y, motion.pose.yaw))
        return motion

    def gps_compass(self, pose: Pose2D) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Habitat GPS ``[forward, right]`` (metres) and compass (radians, left positive) of a world pose."""
        s = self._start
        dx, dy = pose.x - s.x, pose.y - s.y
        fwd = dx * math.cos(s.yaw) + dy * math.sin(s.yaw)
        right = dx * math.sin(s.yaw) - dy * math.cos(s.yaw)
        return (np.array([fwd, right], dtype=np.float32),
                np.array([wrap_angle(pose.yaw - s.yaw)], dtype=np.float32))

    def sense(self) -> tuple[dict[str, NDArray[np.generic]], LabelFrames]:
        """The camera's view from the current pose.

        Returns:
            ``rgb`` (H, W, 3) uint8, ``depth`` (H, W, 1) float32 normalised over [min_depth,
            max_depth], ``gps`` (2,) and ``compass`` (1,) float32; and the simulator's label frames.

        With ``sim.noise`` on, depth and RGB carry their noise, the frame may be the previous step's
        or none (its label frames with it), and GPS and compass are the odometer's.
        """
        assert self._renderer is not None
        frame = self._renderer.render(self._pose)
        cam = self.camera
        noise = self.config.noise
        z, rgb = frame.depth, frame.rgb
        if noise.active and noise.depth > 0.0:
            assert self._rng is not None
            z = noisy_depth(self._rng, z, rgb, noise, cam.max_depth)
        if noise.active and noise.rgb > 0.0:
            assert self._rng is not None
            rgb = noisy_rgb(self._rng, rgb, noise.rgb)
        depth = np.clip(z, cam.min_depth, cam.max_depth)
        depth = ((depth - cam.min_depth) / (cam.max_depth - cam.min_depth)).astype(np.float32)[..., None]
        labels = LabelFrames(frame.semantic, frame.instance, frame.room,
                             tuple(r.room_type for r in self.house.house.rooms), frame.depth)
        if noise.active and noise.frames > 0.0:
            assert self._frames is not None
            rgb, depth, labels = self._frames.deliver(rgb, depth, labels)
        gps, compass = self.gps_compass(self.odometry_pose)
        return {"rgb": rgb, "depth": depth, "gps": gps, "compass": compass}, labels

    def noise_extra(self) -> dict[str, Any]:
        """The episode's noise facts for its record (empty when noise is off)."""
        if not self.config.noise.active:
            return {}
        out: dict[str, Any] = {}
        if self._frames is not None and self.config.noise.frames > 0.0:
            out.update(late_frames=self._frames.late, dropped_frames=self._frames.dropped)
        if self._odometer is not None and self.config.noise.odometry > 0.0:
            o, p = self._odometer.pose, self._pose
            out.update(odometry_error_m=round(o.distance_to(p), 4),
                       odometry_error_deg=round(math.degrees(abs(wrap_angle(o.yaw - p.yaw))), 3))
        return {"noise": out}

    def close(self) -> None:
        """Release the renderer's GL context (a later :meth:`place` makes a new one)."""
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = None
        self._rendered_house = None

    def _ensure_renderer(self, house: House) -> None:
        if self._renderer is None:
            from semnav.sim.render import Renderer

            self._renderer = Renderer(house, self.camera, self.config.render)
            self._rendered_house = house.id
        elif self._rendered_house != house.id:
            self._renderer.load_house(house)
            self._rendered_house = house.id


__all__ = ["HOUSES_KEPT", "HouseRenderer", "Motion", "World"]
