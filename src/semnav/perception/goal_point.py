"""Goal point from a detection mask and depth, and its tracking across frames.

:func:`goal_point` lifts the mask's pixels to the episode frame (x forward, y left, metres) with
the pinhole camera, after eroding the mask's edge (edge pixels often see the background) and
dropping depth outliers (beyond ``outlier_m`` of the mask's median depth), and returns the object
point nearest to the agent in the floor plane. :class:`GoalTracker` steadies it across frames: a
detection within ``associate_m`` of the tracked point confirms and refines it; the goal is
*confirmed* after ``min_hits`` detections, and dropped after ``max_misses`` frames in which the
point was in view at close range but not detected, or when fewer than half of the last
``window`` close in-view frames detected it (how intermittent false positives are shed). Stopping
needs :meth:`GoalTracker.ready_to_stop`: a detection in this frame and in at least 80% of the last
4 to 6 close in-view frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, Pose2D, wrap_angle


@dataclass(frozen=True)
class GoalPointConfig:
    """Goal-point extraction settings (``agent.goal_point.*`` of the ``closest`` extractor).

    Attributes:
        erode_px: pixels eroded from the mask edge (scaled for images narrower than 640 px).
        outlier_m: drop mask pixels whose depth is farther than this from the median, metres.
        nearest_quantile: the goal is the point at this quantile of horizontal range (robust minimum).
    """

    erode_px: int = 3
    outlier_m: float = 0.6
    nearest_quantile: float = 0.05

    def __post_init__(self) -> None:
        if self.erode_px < 0 or not self.outlier_m > 0 or not 0.0 <= self.nearest_quantile <= 1.0:
            raise ValueError("need erode_px >= 0, outlier_m > 0 and nearest_quantile in [0, 1]")


@dataclass(frozen=True)
class TrackerConfig:
    """Goal tracking settings (``agent.tracker.*``).

    Attributes:
        associate_m: detections within this distance of the tracked point refine it, metres.
        min_hits: detections needed before the goal is confirmed.
        max_misses: in-view frames without a matching detection before the goal is dropped.
        miss_range_m: a frame counts as a miss only if the tracked point is closer than this.
        window: close in-view frames over which the detection rate is judged.
        revive_after: consecutive frames with a detection at a rejected point that bring it back.
    """

    associate_m: float = 1.0
    min_hits: int = 2
    max_misses: int = 6
    miss_range_m: float = 3.0
    window: int = 8
    revive_after: int = 4

    def __post_init__(self) -> None:
        if self.min_hits < 1 or self.max_misses < 1 or self.window < 1 or self.revive_after < 1:
            raise ValueError("min_hits, max_misses, window and revive_after must be >= 1")
        if not (self.associate_m > 0 and self.miss_range_m > 0):
            raise ValueError("associate_m and miss_range_m must be > 0 metres")


class ClosestPointExtractor:
    """The goal-point extractor ``closest`` (the paper's rule): the object point nearest the agent.

    Registered in :data:`semnav.perception.GOAL_POINTS`; see :func:`goal_point`.
    """

    config_cls = GoalPointConfig

    def __init__(self, config: GoalPointConfig = GoalPointConfig()) -> None:
        self.config = config

    @classmethod
    def from_config(cls, config: GoalPointConfig) -> ClosestPointExtractor:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def extract(self, mask: NDArray[np.bool_], depth_m: NDArray[np.floating], camera: CameraSpec,
                pose: Pose2D) -> NDArray[np.float64] | None:
        """(2,) episode-frame (x, y) metres of the object point nearest the agent, or None."""
        return goal_point(mask, depth_m, camera, pose, self.config)


def goal_point(mask: NDArray[np.bool_], depth_m: NDArray[np.floating], camera: CameraSpec, pose: Pose2D,
               config: GoalPointConfig = GoalPointConfig()) -> NDArray[np.float64] | None:
    """The object's point nearest the agent, episode frame metres, from an (H, W) mask.

    Args:
        mask: (H, W) bool pixels of the object.
        depth_m: (H, W) float metric z-depth in metres (0 or >= max range: invalid).
        camera: the camera.
        pose: agent pose in the episode frame.
        config: settings.

    Returns:
        (2,) float64 (x, y) or None when no valid pixel survives.
    """
    m = mask.astype(np.uint8)
    k = max(1, int(round(config.erode_px * camera.width / 640)))
    eroded = cv2.erode(m, np.ones((2 * k + 1, 2 * k + 1), np.uint8)).astype(bool)
    if eroded.sum() >= 4:
        m = eroded
    else:
        m = mask.astype(bool)
    vs, us = np.nonzero(m)
    z = np.asarray(depth_m, dtype=np.float64)[vs, us]
    ok = np.isfinite(z) & (z > camera.min_depth * 0.5) & (z < camera.max_depth - 1e-3)
    if not ok.any():
        return None
    vs, us, z = vs[ok], us[ok], z[ok]
    med = float(np.median(z))
    keep = np.abs(z - med) <= config.outlier_m
    us, z = us[keep], z[keep]
    xr = (us + 0.5 - camera.cx) / camera.fx * z  # camera right, metres
    fwd, left = z, -xr
    rng = np.hypot(fwd, left)
    i = int(np.argsort(rng)[int(config.nearest_quantile * (len(rng) - 1))])
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.array([pose.x + c * fwd[i] - s * left[i], pose.y + s * fwd[i] + c * left[i]])


def in_view(point: NDArray[np.floating], pose: Pose2D, camera: CameraSpec, margin: float = 0.1) -> bool:
    """Whether an episode-frame point lies inside the horizontal field of view (with a margin, radians)."""
    bearing = wrap_angle(math.atan2(point[1] - pose.y, point[0] - pose.x) - pose.yaw)
    return abs(bearing) <= camera.hfov / 2.0 - margin


@dataclass
class _Track:
    point: NDArray[np.float64]
    id: int = 0
    hits: int = 1
    misses: int = 0
    age: int = 0
    recent: list[bool] = field(default_factory=list)


class GoalTracker:
    """Tracks goal-point hypotheses across frames and elects one to approach (see module docstring).

    Several hypotheses live at once (a real target and a false positive can both be in view); the
    *active* goal is a confirmed hypothesis, kept until it is rejected, then the nearest other
    confirmed one.
    """

    def __init__(self, config: TrackerConfig = TrackerConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """Forget every hypothesis."""
        self._tracks: list[_Track] = []
        self._active: _Track | None = None
        self._next_id = 1
        self.rejected: list[NDArray[np.float64]] = []
        self._revival: list[int] = []  # per rejected point: consecutive frames with a detection there

    @property
    def point(self) -> NDArray[np.float64] | None:
        """The active goal point (episode frame, metres), or None."""
        return None if self._active is None else self._active.point

    @property
    def goal_id(self) -> int | None:
        """A stable id of the active goal (changes only when another hypothesis is elected)."""
        return None if self._active is None else self._active.id

    @property
    def hits(self) -> int:
        """Detections of the active goal."""
        return 0 if self._active is None else self._active.hits

    @property
    def recent(self) -> list[bool]:
        """Detected-or-not over the active goal's last close in-view frames."""
        return [] if self._active is None else list(self._active.recent)

    @property
    def confirmed(self) -> bool:
        """Whether there is a goal to approach."""
        return self._active is not None

    def ready_to_stop(self) -> bool:
        """Seen in this frame, and in >= 80% of the last (at least 4, at most 6) close in-view frames."""
        last = self.recent[-6:]
        return len(last) >= 4 and last[-1] and sum(last) >= 0.8 * len(last)

    def update(self, points: list[NDArray[np.float64]], pose: Pose2D, camera: CameraSpec) -> bool:
        """Feed this frame's goal points; return whether the active goal was seen in this frame."""
        cfg = self.config
        points = self._filter_rejected(points)
        matched: set[int] = set()
        for p in sorted(points, key=lambda q: float(np.hypot(q[0] - pose.x, q[1] - pose.y))):
            near = [(float(np.linalg.norm(p - t.point)), i) for i, t in enumerate(self._tracks)
                    if i not in matched and np.linalg.norm(p - t.point) <= cfg.associate_m]
            if near:
                i = min(near)[1]
                t = self._tracks[i]
                # the nearest surface point moves as the agent moves: follow the newest estimate
                t.point = 0.5 * t.point + 0.5 * p
                t.hits += 1
                t.misses = 0
                t.age = 0
                matched.add(i)
            else:
                self._tracks.append(_Track(point=p.copy(), id=self._next_id))
                self._next_id += 1
                matched.add(len(self._tracks) - 1)
        for i, t in enumerate(list(self._tracks)):
            seen = i in matched
            t.age = 0 if seen else t.age + 1
            dist = float(np.hypot(t.point[0] - pose.x, t.point[1] - pose.y))
            if in_view(t.point, pose, camera) and dist < cfg.miss_range_m:
                t.recent = (t.recent + [seen])[-cfg.window :]
                if not seen:
                    t.misses += 1
        seen_active = self._active is not None and any(self._tracks[i] is self._active for i in matched)
        for t in list(self._tracks):
            rate = sum(t.recent) / len(t.recent) if t.recent else 1.0
            if t.misses >= cfg.max_misses or (len(t.recent) >= cfg.window and rate < 0.5):
                self._drop(t, reject=True)
            elif t.hits < cfg.min_hits and t.age > 30:
                self._drop(t, reject=False)  # a one-off detection long gone: forget it quietly
        if self._active is None:
            ok = [t for t in self._tracks if t.hits >= cfg.min_hits]
            if ok:
                self._active = min(ok, key=lambda t: float(np.hypot(t.point[0] - pose.x, t.point[1] - pose.y)))
                seen_active = self._active.age == 0
        return bool(seen_active)

    def _filter_rejected(self, points: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
        """Drop detections at rejected points, unless one is seen ``revive_after`` frames in a row
        (a real target that was only intermittently visible earlier): then it is tracked again."""
        cfg = self.config
        keep, seen = [], set()
        for p in points:
            near = [i for i, r in enumerate(self.rejected) if np.linalg.norm(p - r) < cfg.associate_m]
            if near:
                seen.update(near)
            else:
                keep.append(p)
        revived = []
        for i in range(len(self.rejected)):
            self._revival[i] = self._revival[i] + 1 if i in seen else 0
            if self._revival[i] >= cfg.revive_after:
                revived.append(i)
        for i in reversed(revived):
            r = self.rejected.pop(i)
            self._revival.pop(i)
            keep += [p for p in points if np.linalg.norm(p - r) < cfg.associate_m]
        return keep

    def _drop(self, t: _Track, reject: bool) -> None:
        if reject:
            self.rejected.append(t.point.copy())
            self._revival.append(0)
        self._tracks = [x for x in self._tracks if x is not t]
        if self._active is t:
            self._active = None

    def reject(self) -> None:
        """Drop the active goal and ignore detections near it from now on."""
        if self._active is not None:
            self._drop(self._active, reject=True)
