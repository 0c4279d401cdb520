"""Noise of the embedded robot: actuation, odometry, depth, RGB and frame delivery (all off by default).

Every model is a ``sim.noise.*`` setting with a multiplier (0: off, 1: the published figures, 2: twice
them); two presets name the usual combinations (:data:`PRESETS`): ``--set sim.noise=robot`` (actuation,
depth, RGB and frame noise at 1, sliding on) and ``--set sim.noise=robot-drift`` (the same plus odometry
drift at 1). docs/noise.md gives the units, frames and sources.

* **Actuation** (:func:`actuate`): PyRobot's LoCoBot noise as habitat-sim's ``pyrobot_noisy_controls``
  defines it: per action, a Gaussian on the motion's forward and lateral translation (metres) and on its
  heading (radians), each axis truncated to +-3 standard deviations and the motion's own axis to at least
  5 % of the commanded amount; means and variances per controller (:data:`LOCOBOT`), times the
  multiplier. The noise of a motion keeps the sign of the command (a turn overshoots either way).
* **Sliding** (:func:`slide`): a blocked move goes to the contact point and then along the blocking
  surface (the remainder's axis-aligned components that stay free, longer first), as habitat-sim's
  navmesh ``try_step`` with ``allow_sliding`` does; it still counts as a collision.
* **Odometry** (:class:`Odometer`): the GPS and compass the agent gets integrate each step's
  *commanded* motion (nothing for a move the bumper reports blocked) or, with
  ``odometry_reference="actuated"``, the true motion, plus a random walk: per step a zero-mean Gaussian
  of ``odometry_drift`` x distance (metres, along and across the motion) and of ``odometry_turn_drift``
  x angle turned (radians per radian: 1 deg per 30 deg turn is 1/30). The truth follows the actuated
  motion.
* **Depth** (:func:`noisy_depth`): the axial noise of a Kinect-style structured-light camera,
  ``sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2`` metres (Nguyen, Izadi, Lovell 2012, 10-60 deg incidence),
  times the multiplier; and missing returns (read 0, "no reading"): pixels at depth edges (a neighbour
  differs by more than ``depth_edge_jump`` x z), on dark and on shiny (saturated) surfaces (from the RGB
  frame's luminance), each dropped with its probability x the multiplier, and every pixel beyond
  ``max_depth`` (no return instead of "far").
* **RGB** (:func:`noisy_rgb`): habitat-sim's ``GaussianNoiseModel``: additive N(0, 0.2) on the [0, 1]
  intensity of every channel, clipped, times the multiplier.
* **Frames** (:class:`FrameDelivery`): with probability ``frame_late`` x multiplier a step delivers the
  previous step's RGB-D frame again (late: the robot's pose has moved on), with ``frame_drop`` x
  multiplier none (RGB 0, depth 0: no reading). GPS and compass always arrive.

Randomness: one ``numpy.random.Generator`` per episode from ``(seed, crc32(episode id))``, so a run is
reproducible and episodes do not share draws. With every multiplier 0 nothing is drawn and the
simulator is bit-identical to the noise-free one.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Callable, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import LabelFrames, Pose2D, wrap_angle


@dataclass(frozen=True)
class MotionNoise:
    """Gaussian noise of one kind of motion (habitat-sim's ``MotionNoiseModel``).

    Attributes:
        xy_mean: (forward, lateral-right) translation noise mean, metres.
        xy_var: their variances, square metres.
        yaw_mean: heading noise mean, radians (in the command's turning sense).
        yaw_var: its variance, square radians.
    """

    xy_mean: tuple[float, float]
    xy_var: tuple[float, float]
    yaw_mean: float
    yaw_var: float


@dataclass(frozen=True)
class ControllerNoise:
    """The noise of a controller's linear (MOVE_FORWARD) and rotational (TURN_*) motions."""

    linear: MotionNoise
    rotational: MotionNoise


LOCOBOT: dict[str, ControllerNoise] = {
    "ILQR": ControllerNoise(MotionNoise((0.014, 0.009), (0.006, 0.005), 0.008, 0.004),
                            MotionNoise((0.003, 0.003), (0.002, 0.003), 0.023, 0.012)),
    "Proportional": ControllerNoise(MotionNoise((0.017, 0.042), (0.007, 0.023), 0.031, 0.026),
                                    MotionNoise((0.001, 0.005), (0.001, 0.004), 0.043, 0.017)),
    "Movebase": ControllerNoise(MotionNoise((0.074, 0.036), (0.019, 0.033), 0.189, 0.038),
                                MotionNoise((0.002, 0.003), (0.0, 0.002), 0.219, 0.019)),
}
"""PyRobot's LoCoBot figures as habitat-sim's ``pyrobot_noisy_controls.py`` lists them (means; the
second list is the diagonal covariance, i.e. variances). habitat-sim's default controller is ILQR."""

TRUNCATE_SIGMAS = 3.0
"""Every noise axis is truncated to +- this many standard deviations (habitat-sim's rule)."""
MIN_FRACTION = 0.05
"""The motion's own axis keeps at least this fraction of the command (habitat-sim: ``-0.95 |amount|``)."""

KINECT_A, KINECT_B, KINECT_Z0 = 0.0012, 0.0019, 0.4
"""Nguyen, Izadi, Lovell (2012): axial sigma_z(z) = A + B (z - z0)^2 metres."""
RGB_SIGMA = 0.2
"""habitat-sim GaussianNoiseModel: intensity_constant 0.2 times N(0, 1), on [0, 1] intensities."""


def kinect_sigma(z: NDArray[np.floating[Any]]) -> NDArray[np.float64]:
    """Axial standard deviation (metres) of a Kinect reading at z-depth ``z`` metres (multiplier 1)."""
    z = np.asarray(z, dtype=np.float64)
    return KINECT_A + KINECT_B * (z - KINECT_Z0) ** 2


@dataclass(frozen=True)
class NoiseConfig:
    """Noise of the embedded robot (``--set sim.noise.<key>=...``; ``sim.noise=robot`` picks a preset).

    Attributes:
        preset: the preset these settings started from (``off``, ``robot``, ``robot-drift``): informative;
            the fields below are what applies.
        seed: seed of every noise draw (with the episode id).
        actuation: multiplier on PyRobot's LoCoBot actuation noise (0: exact motion).
        controller: which LoCoBot controller's figures (:data:`LOCOBOT`).
        slide: a blocked move slides along the blocking surface (habitat-sim ``allow_sliding``).
        odometry: multiplier on the odometry drift (0: GPS and compass are the truth).
        odometry_reference: what the odometer integrates, ``commanded`` or ``actuated`` motion.
        odometry_drift: standard deviation of the position error per step, as a fraction of the
            distance moved (metres per metre), along and across the motion.
        odometry_turn_drift: standard deviation of the heading error per step, radians per radian turned.
        depth: multiplier on the depth noise (axial sigma and every dropout probability).
        depth_edge_jump: a pixel is at a depth edge when a 4-neighbour's depth differs by more than
            this fraction of its own.
        depth_edge_drop: probability that an edge pixel reads no return (times ``depth``).
        depth_dark: luminance in [0, 1] below which a surface is dark.
        depth_dark_drop: probability that a dark pixel reads no return (times ``depth``).
        depth_shiny: luminance in [0, 1] above which a surface is shiny (saturated, specular).
        depth_shiny_drop: probability that a shiny pixel reads no return (times ``depth``).
        depth_far_missing: pixels beyond ``max_depth`` read no return (0) rather than "far" (1) when
            ``depth`` > 0.
        rgb: multiplier on habitat's Gaussian RGB noise (sigma 0.2 of full scale at 1).
        frames: multiplier on the frame delivery faults.
        frame_late: probability that a step delivers the previous step's frame again.
        frame_drop: probability that a step delivers no frame.
    """

    preset: str = "off"
    seed: int = 0
    actuation: float = 0.0
    controller: Literal["ILQR", "Proportional", "Movebase"] = "ILQR"
    slide: bool = False
    odometry: float = 0.0
    odometry_reference: Literal["commanded", "actuated"] = "commanded"
    odometry_drift: float = 0.02
    odometry_turn_drift: float = 1.0 / 30.0
    depth: float = 0.0
    depth_edge_jump: float = 0.1
    depth_edge_drop: float = 0.5
    depth_dark: float = 0.05
    depth_dark_drop: float = 0.5
    depth_shiny: float = 0.98
    depth_shiny_drop: float = 0.5
    depth_far_missing: bool = True
    rgb: float = 0.0
    frames: float = 0.0
    frame_late: float = 0.02
    frame_drop: float = 0.02

    def __post_init__(self) -> None:
        if self.preset not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {self.preset!r}")
        for name in ("actuation", "odometry", "depth", "rgb", "frames", "odometry_drift", "odometry_turn_drift",
                     "depth_edge_jump"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 100.0):
                raise ValueError(f"{name} must be a number in [0, 100], got {v}")
        for name in ("depth_edge_drop", "depth_dark", "depth_dark_drop", "depth_shiny", "depth_shiny_drop",
                     "frame_late", "frame_drop"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        if self.controller not in LOCOBOT:
            raise ValueError(f"controller must be one of {sorted(LOCOBOT)}, got {self.controller!r}")

    @property
    def active(self) -> bool:
        """Whether anything differs from the noise-free simulator."""
        return bool(self.actuation or self.slide or self.odometry or self.depth or self.rgb or self.frames)

    @staticmethod
    def preset_named(name: str) -> NoiseConfig:
        """The settings of a preset (``off``, ``robot``, ``robot-drift``)."""
        if name not in PRESETS:
            raise ValueError(f"unknown noise preset {name!r}: one of {sorted(PRESETS)}")
        return NoiseConfig(preset=name, **PRESETS[name])


PRESETS: dict[str, dict[str, Any]] = {
    "off": {},
    "robot": {"actuation": 1.0, "slide": True, "depth": 1.0, "rgb": 1.0, "frames": 1.0},
    "robot-drift": {"actuation": 1.0, "slide": True, "depth": 1.0, "rgb": 1.0, "frames": 1.0, "odometry": 1.0},
}
"""The named presets: their settings over the defaults."""


def choose_noise(value: Any, where: str) -> NoiseConfig:
    """``sim.noise`` from a preset name (``robot``) or a mapping (an optional ``preset`` first, then its
    fields over that preset's): what :func:`semnav.config.from_mapping` calls for the field."""
    from semnav.config import ConfigError, from_mapping

    if isinstance(value, NoiseConfig):
        return value
    if isinstance(value, str):
        value = {"preset": value}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected a preset name ({', '.join(sorted(PRESETS))}) or a mapping, got {value!r}")
    name = str(value.get("preset", "off"))
    if name not in PRESETS:
        raise ConfigError(f"{where}.preset: unknown noise preset {name!r}: one of {sorted(PRESETS)}")
    return from_mapping(NoiseConfig, {**PRESETS[name], **dict(value)}, where)


def noise_field() -> Any:
    """The ``SimConfig.noise`` dataclass field (off by default, a preset name or a mapping in ``--set``)."""
    return dataclasses.field(default_factory=NoiseConfig, metadata={"choose": choose_noise})


def episode_rng(seed: int, key: str) -> np.random.Generator:
    """The noise generator of one episode: from the seed and the CRC-32 of the episode's id."""
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(key.encode())])


def truncated_normal(rng: np.random.Generator, mean: float, sd: float, low: float | None = None) -> float:
    """One draw of N(mean, sd^2) truncated to [mean - 3 sd, mean + 3 sd] and to >= ``low`` (rejection)."""
    if sd <= 0.0:
        return mean if low is None else max(mean, low)
    lo = mean - TRUNCATE_SIGMAS * sd
    if low is not None:
        lo = max(lo, low)
    hi = mean + TRUNCATE_SIGMAS * sd
    if lo >= hi:
        return lo
    for _ in range(1000):
        x = float(rng.normal(mean, sd))
        if lo <= x <= hi:
            return x
    return float(np.clip(mean, lo, hi))  # a truncation far in a tail (not reached with habitat's figures)


def actuate(rng: np.random.Generator, forward_m: float, turn_rad: float, multiplier: float,
            model: ControllerNoise) -> tuple[float, float, float]:
    """The executed motion of a command, in the robot frame before the motion.

    Args:
        rng: the episode's generator.
        forward_m: commanded forward translation, metres (0 for a turn).
        turn_rad: commanded turn, radians, left positive (0 for a move).
        multiplier: scales every noise draw (0: the command exactly).
        model: the controller's noise.

    Returns:
        (forward, left, turn): metres along the old heading, metres to its left, radians (left
        positive). The translation happens first, then the turn (habitat-sim's order).
    """
    if multiplier == 0.0:
        return forward_m, 0.0, turn_rad
    linear = turn_rad == 0.0
    m = model.linear if linear else model.rotational
    sd = [math.sqrt(v) for v in m.xy_var]
    low = -(1.0 - MIN_FRACTION) * abs(forward_m) / multiplier if linear else None  # after the multiplier
    nx = multiplier * truncated_normal(rng, m.xy_mean[0], sd[0], low)
    ny = multiplier * truncated_normal(rng, m.xy_mean[1], sd[1])
    sign_t = 1.0 if forward_m + 1e-8 >= 0 else -1.0
    low_r = None if linear else -(1.0 - MIN_FRACTION) * abs(turn_rad) / multiplier
    nr = multiplier * truncated_normal(rng, m.yaw_mean, math.sqrt(m.yaw_var), low_r)
    sign_r = 1.0 if turn_rad + 1e-8 >= 0 else -1.0
    return forward_m + sign_t * nx, -sign_t * ny, turn_rad + sign_r * nr


SegmentFree = Callable[[NDArray[np.float64], NDArray[np.float64]], bool]


def _furthest(free: SegmentFree, a: NDArray[np.float64], d: NDArray[np.float64], iters: int = 10) -> float:
    """The largest fraction t in [0, 1] (to 2^-iters) with the segment a -> a + t d free."""
    if free(a, a + d):
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if free(a, a + mid * d):
            lo = mid
        else:
            hi = mid
    return lo


def slide(free: SegmentFree, start: NDArray[np.float64], end: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where a move from ``start`` to ``end`` (world metres) ends when it slides along what blocks it.

    The robot goes to the contact point (the furthest free fraction of the segment), then moves the
    remainder's x or y component (the longer that has free room first, as far as it is free) along the
    surface: habitat-sim's navmesh sliding for axis-aligned walls, an approximation on slanted ones.
    """
    d = end - start
    t = _furthest(free, start, d)
    contact = start + t * d
    rest = (1.0 - t) * d
    best = contact
    for axis in sorted((0, 1), key=lambda k: -abs(rest[k])):
        comp = np.zeros(2)
        comp[axis] = rest[axis]
        if abs(comp[axis]) < 1e-6:
            continue
        s = _furthest(free, contact, comp)
        if s > 0.0:
            best = contact + s * comp
            break
    return best


class Odometer:
    """Dead-reckoned world pose the agent's GPS and compass report, drifting as a random walk.

    Args:
        start: the episode's start (world pose; the odometer starts exact).
        config: the noise settings (``odometry`` multiplier, drift sizes, reference).
        rng: the episode's generator.
    """

    def __init__(self, start: Pose2D, config: NoiseConfig, rng: np.random.Generator) -> None:
        self.pose = start
        self.config = config
        self._rng = rng

    def step(self, commanded: tuple[float, float, float], actuated: tuple[float, float, float]) -> Pose2D:
        """Add one step's motion (forward m, left m, turn rad in the robot frame before it) with its error.

        ``commanded`` or ``actuated`` is integrated, as ``odometry_reference`` says; the error is a
        zero-mean Gaussian of ``odometry_drift x distance`` on each axis and ``odometry_turn_drift x
        |turn|`` on the heading, times the multiplier.
        """
        c, m = self.config, self.config.odometry
        fwd, left, turn = commanded if c.odometry_reference == "commanded" else actuated
        if m > 0.0:
            dist = math.hypot(fwd, left)
            s_xy, s_t = m * c.odometry_drift * dist, m * c.odometry_turn_drift * abs(turn)
            if s_xy > 0.0:
                fwd += float(self._rng.normal(0.0, s_xy))
                left += float(self._rng.normal(0.0, s_xy))
            if s_t > 0.0:
                turn += float(self._rng.normal(0.0, s_t))
        p = self.pose
        cy, sy = math.cos(p.yaw), math.sin(p.yaw)
        self.pose = Pose2D(p.x + fwd * cy - left * sy, p.y + fwd * sy + left * cy, wrap_angle(p.yaw + turn))
        return self.pose


def noisy_depth(rng: np.random.Generator, z: NDArray[np.float32], rgb: NDArray[np.uint8], config: NoiseConfig,
                max_depth: float) -> NDArray[np.float32]:
    """A metric z-depth frame as the noisy camera reports it (metres; 0 where no return).

    Args:
        rng: the episode's generator.
        z: (H, W) float32 true z-depth, metres (inf where nothing was hit).
        rgb: (H, W, 3) uint8 colour frame of the same view (dark and shiny surfaces).
        config: the noise settings (``depth`` multiplier and the dropout figures).
        max_depth: the sensor's range, metres.
    """
    m = config.depth
    finite = np.isfinite(z)
    zf = np.where(finite, z, 0.0).astype(np.float64)
    out = zf + m * kinect_sigma(zf) * rng.standard_normal(z.shape)
    big = np.where(finite, zf, 1e6)
    jump = np.zeros(z.shape, dtype=np.bool_)
    rel = config.depth_edge_jump
    ev = np.abs(big[1:, :] - big[:-1, :]) > rel * np.minimum(big[1:, :], big[:-1, :])  # (H-1, W) vertical pairs
    eh = np.abs(big[:, 1:] - big[:, :-1]) > rel * np.minimum(big[:, 1:], big[:, :-1])  # (H, W-1) horizontal pairs
    jump[1:, :] |= ev
    jump[:-1, :] |= ev
    jump[:, 1:] |= eh
    jump[:, :-1] |= eh
    drop = np.zeros(z.shape, dtype=np.float64)
    drop = np.where(jump, config.depth_edge_drop, drop)
    lum = (rgb.astype(np.float32) @ np.array([0.299, 0.587, 0.114], dtype=np.float32)) / 255.0
    drop = np.maximum(drop, np.where(lum < config.depth_dark, config.depth_dark_drop, 0.0))
    drop = np.maximum(drop, np.where(lum > config.depth_shiny, config.depth_shiny_drop, 0.0))
    missing = rng.random(z.shape) < np.minimum(1.0, m * drop)
    far = ~finite | (zf > max_depth)
    if config.depth_far_missing:
        missing |= far
        out = np.where(missing, 0.0, out)
    else:
        out = np.where(far, np.inf, np.where(missing, 0.0, out))
    return np.maximum(out, 0.0).astype(np.float32)


def noisy_rgb(rng: np.random.Generator, rgb: NDArray[np.uint8], multiplier: float) -> NDArray[np.uint8]:
    """habitat-sim's Gaussian RGB noise: ``clip(rgb / 255 + 0.2 m N(0, 1), 0, 1) * 255`` truncated to uint8."""
    noise = (RGB_SIGMA * multiplier) * rng.standard_normal(rgb.shape, dtype=np.float32)
    return (np.clip(rgb.astype(np.float32) / 255.0 + noise, 0.0, 1.0) * 255.0).astype(np.uint8)


class FrameDelivery:
    """Frames that arrive late (the previous step's again) or not at all.

    Args:
        config: the noise settings (``frames`` multiplier, ``frame_late``, ``frame_drop``).
        rng: the episode's generator.

    Attributes:
        late, dropped: how many frames of the episode came late, and how many never came.
    """

    def __init__(self, config: NoiseConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._last: tuple[NDArray[np.uint8], NDArray[np.float32], LabelFrames] | None = None
        self.late = 0
        self.dropped = 0

    def deliver(self, rgb: NDArray[np.uint8], depth: NDArray[np.float32],
                labels: LabelFrames) -> tuple[NDArray[np.uint8], NDArray[np.float32], LabelFrames]:
        """The (rgb, normalised depth, label frames) the agent gets this step (a dropped frame: RGB 0,
        depth 0 = no reading, labels "nothing")."""
        c = self.config
        u = float(self._rng.random())
        p_late, p_drop = min(1.0, c.frames * c.frame_late), min(1.0, c.frames * c.frame_drop)
        previous = self._last
        self._last = (rgb, depth, labels)
        if previous is not None and u < p_late:
            self.late += 1
            return previous
        if p_late <= u < p_late + p_drop:
            self.dropped += 1
            nothing = LabelFrames(np.full_like(labels.semantic, -1), np.full_like(labels.instance, -1),
                                  np.full_like(labels.room, -1), labels.room_types,
                                  None if labels.depth_m is None else np.full_like(labels.depth_m, np.inf))
            return np.zeros_like(rgb), np.zeros_like(depth), nothing
        return rgb, depth, labels


__all__ = ["FrameDelivery", "LOCOBOT", "NoiseConfig", "Odometer", "PRESETS", "actuate", "choose_noise",
           "episode_rng", "kinect_sigma", "noise_field", "noisy_depth", "noisy_rgb", "slide", "truncated_normal"]
