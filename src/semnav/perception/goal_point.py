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
4 to 6 close in-view frames. When nothing else is left to look for, :meth:`GoalTracker.reinstate`
brings back a goal dropped after it was confirmed (once per place).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, Pose2D, wrap_angle
from semnav.interfaces import GoalPointBase
from semnav.mapping.projection import camera_points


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


class ClosestPointExtractor(GoalPointBase):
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

    def height_range(self, mask: NDArray[np.bool_], depth_m: NDArray[np.floating],
                     camera: CameraSpec) -> tuple[float, float] | None:
        """(lowest, highest) metres above the floor of the object (see :func:`height_range`)."""
        return height_range(mask, depth_m, camera, self.config)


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
    lifted = _lift(mask, depth_m, camera, config)
    if lifted is None:
        return None
    us, vs, z = lifted
    if camera.is_level:
        xr = (us + 0.5 - camera.cx) / camera.fx * z  # camera right, metres
        fwd, left = z, -xr
    else:
        fwd, left, _ = camera_points(camera, us, vs, z)
    rng = np.hypot(fwd, left)
    i = int(np.argsort(rng)[int(config.nearest_quantile * (len(rng) - 1))])
    view = camera.view_pose(pose)
    c, s = math.cos(view.yaw), math.sin(view.yaw)
    return np.array([view.x + c * fwd[i] - s * left[i], view.y + s * fwd[i] + c * left[i]])


def height_range(mask: NDArray[np.bool_], depth_m: NDArray[np.floating], camera: CameraSpec,
                 config: GoalPointConfig = GoalPointConfig()) -> tuple[float, float] | None:
    """(lowest, highest) metres above the floor of the object's pixels (the same pixels as
    :func:`goal_point`; a camera at ``camera.height_m``, tilted or not), or None when none survives."""
    lifted = _lift(mask, depth_m, camera, config)
    if lifted is None:
        return None
    us, vs, z = lifted
    if camera.is_level:
        h = camera.height_m + (camera.cy - (vs + 0.5)) / camera.fy * z
    else:
        h = camera.height_m + camera_points(camera, us, vs, z)[2]
    return float(h.min()), float(h.max())


def _lift(mask: NDArray[np.bool_], depth_m: NDArray[np.floating], camera: CameraSpec,
          config: GoalPointConfig) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]] | None:
    """(u, v, z) of the mask's pixels after erosion and depth-outlier removal (z in metres)."""
    m = mask.astype(np.uint8)
    k = max(1, int(round(config.erode_px * camera.width / 640)))
    eroded = cv2.erode(m, np.ones((2 * k + 1, 2 * k + 1), np.uint8)).astype(bool)
    m = eroded if eroded.sum() >= 4 else mask.astype(bool)
    vs, us = np.nonzero(m)
    z = np.asarray(depth_m, dtype=np.float64)[vs, us]
    ok = np.isfinite(z) & (z > camera.min_depth * 0.5) & (z < camera.max_depth - 1e-3)
    if not ok.any():
        return None
    vs, us, z = vs[ok], us[ok], z[ok]
    keep = np.abs(z - float(np.median(z))) <= config.outlier_m
    return us[keep], vs[keep], z[keep]


def in_view(point: NDArray[np.floating], pose: Pose2D, camera: CameraSpec, margin: float = 0.1,
            heights: tuple[float, float] | None = None) -> bool:
    """Whether an episode-frame point lies inside the field of view (with a margin, radians).

    Horizontal field of view only, unless ``heights`` (the object's lowest and highest metres
    above the floor) is given: then part of that height range must also lie inside the vertical
    field of view at the point's horizontal distance (a wall-mounted tv seen from below is not).
    """
    view = camera.view_pose(pose)
    bearing = wrap_angle(math.atan2(point[1] - view.y, point[0] - view.x) - view.yaw)
    if camera.has_intrinsics:
        if not -(camera.fov_right - margin) <= bearing <= camera.fov_left - margin:
            return False
    elif abs(bearing) > camera.hfov / 2.0 - margin:
        return False
    return heights is None or vertically_in_view(heights, float(np.hypot(point[0] - view.x, point[1] - view.y)), camera)


def vertically_in_view(heights: tuple[float, float], distance_m: float, camera: CameraSpec) -> bool:
    """Whether part of a height range (metres above the floor) at ``distance_m`` (horizontal, along
    the optical axis) lies inside the camera's vertical field of view (a pitched camera's too)."""
    if not (camera.is_level and not camera.has_intrinsics):
        d = max(distance_m, 1e-9)
        lo, hi = camera.pitch + camera.fov_down, camera.fov_up - camera.pitch  # below / above the horizon
        return (math.atan2(heights[1] - camera.height_m, d) >= -lo
                and math.atan2(heights[0] - camera.height_m, d) <= hi)
    half = math.tan(camera.vfov / 2.0) * max(distance_m, 0.0)
    return heights[1] >= camera.height_m - half and heights[0] <= camera.height_m + half


def min_view_distance(heights: tuple[float, float], camera: CameraSpec) -> float:
    """The smallest horizontal distance, metres, at which part of ``heights`` enters the vertical view
    (``max_depth`` when it never does within range, for a camera pitched away from it)."""
    if not (camera.is_level and not camera.has_intrinsics):
        above, below = heights[0] - camera.height_m, camera.height_m - heights[1]
        if above > 0.0:
            limit = camera.fov_up - camera.pitch
        elif below > 0.0:
            limit = camera.fov_down + camera.pitch
        else:
            return 0.0
        gap = max(above, below)
        if limit <= 0.0:
            return camera.max_depth
        return 0.0 if limit >= math.pi / 2 else min(gap / math.tan(limit), camera.max_depth)
    gap = max(heights[0] - camera.height_m, camera.height_m - heights[1], 0.0)
    return gap / math.tan(camera.vfov / 2.0)


_Obs = tuple[NDArray[np.float64], "tuple[float, float] | None"]  # a detection: point, height range


def _union(a: tuple[float, float] | None, b: tuple[float, float] | None) -> tuple[float, float] | None:
    if a is None or b is None:
        return a if b is None else b
    return min(a[0], b[0]), max(a[1], b[1])


@dataclass
class _Track:
    point: NDArray[np.float64]
    heights: tuple[float, float] | None = None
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
        self.banned: list[NDArray[np.float64]] = []
        self.dropped: list[_Track] = []  # tracks rejected, banned or forgotten so far, for reinstate()
        self._reinstated: list[NDArray[np.float64]] = []
        self._unheeded: list[_Obs] = []  # the latest detection ignored near each rejected or banned place

    @property
    def point(self) -> NDArray[np.float64] | None:
        """The active goal point (episode frame, metres), or None."""
        return None if self._active is None else self._active.point

    @property
    def goal_id(self) -> int | None:
        """A stable id of the active goal (changes only when another hypothesis is elected)."""
        return None if self._active is None else self._active.id

    @property
    def heights(self) -> tuple[float, float] | None:
        """The active goal's (lowest, highest) metres above the floor seen so far, or None."""
        return None if self._active is None else self._active.heights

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
        """Seen in the last close in-view frame, and in >= 80% of the last (at least 4, at most 6).

        The last close in-view frame is this one whenever the goal is in view; when it is not (a
        wall-mounted tv above the view once the robot stands under it) it is the last frame that
        could see it.
        """
        last = self.recent[-6:]
        return len(last) >= 4 and last[-1] and sum(last) >= 0.8 * len(last)

    def update(self, points: list[NDArray[np.float64]], pose: Pose2D, camera: CameraSpec,
               heights: list[tuple[float, float] | None] | None = None,
               occluded: Callable[[NDArray[np.float64], tuple[float, float] | None], bool] | None = None) -> bool:
        """Feed this frame's goal points; return whether the active goal was seen in this frame.

        Args:
            points: (2,) episode-frame metres per detection.
            pose: the agent's pose.
            camera: the camera (field of view: only frames that could see a goal count as misses).
            heights: optional, per point, the object's (lowest, highest) metres above the floor;
                tracks keep the union, and a goal outside the vertical view is not missed.
            occluded: optional ``(point, heights) -> bool``, True when something on the agent's map
                stands between the agent and the point: such frames are not misses either (a plant
                behind a sofa's back as the robot walks round it).
        """
        cfg = self.config
        hs = list(heights) if heights is not None else [None] * len(points)
        if len(hs) != len(points):
            raise ValueError(f"{len(points)} points but {len(hs)} height ranges")
        pairs = self._filter_rejected(list(zip(points, hs)))
        matched: set[int] = set()
        for p, hr in sorted(pairs, key=lambda q: float(np.hypot(q[0][0] - pose.x, q[0][1] - pose.y))):
            near = [(float(np.linalg.norm(p - t.point)), i) for i, t in enumerate(self._tracks)
                    if i not in matched and np.linalg.norm(p - t.point) <= cfg.associate_m]
            if near:
                i = min(near)[1]
                t = self._tracks[i]
                # the nearest surface point moves as the agent moves: follow the newest estimate
                t.point = 0.5 * t.point + 0.5 * p
                t.heights = _union(t.heights, hr)
                t.hits += 1
                t.misses = 0
                t.age = 0
                matched.add(i)
            else:
                self._tracks.append(_Track(point=p.copy(), heights=hr, id=self._next_id))
                self._next_id += 1
                matched.add(len(self._tracks) - 1)
        for i, t in enumerate(list(self._tracks)):
            seen = i in matched
            t.age = 0 if seen else t.age + 1
            dist = float(np.hypot(t.point[0] - pose.x, t.point[1] - pose.y))
            if (in_view(t.point, pose, camera, heights=t.heights) and dist < cfg.miss_range_m
                    and not (occluded is not None and occluded(t.point, t.heights))):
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

    def _filter_rejected(self, points: list[_Obs]) -> list[_Obs]:
        """Drop detections at rejected points, unless one is seen ``revive_after`` frames in a row
        (a real target that was only intermittently visible earlier): then it is tracked again."""
        cfg = self.config
        for p in points:
            if any(np.linalg.norm(p[0] - b) < cfg.associate_m for b in [*self.banned, *self.rejected]):
                self._unheeded = [q for q in self._unheeded if np.linalg.norm(q[0] - p[0]) >= cfg.associate_m]
                self._unheeded.append((p[0].copy(), p[1]))
        points = [p for p in points if all(np.linalg.norm(p[0] - b) >= cfg.associate_m for b in self.banned)]
        keep: list[_Obs] = []
        seen: set[int] = set()
        for p in points:
            near = [i for i, r in enumerate(self.rejected) if np.linalg.norm(p[0] - r) < cfg.associate_m]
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
            keep += [p for p in points if np.linalg.norm(p[0] - r) < cfg.associate_m]
        return keep

    def _drop(self, t: _Track, reject: bool) -> None:
        if reject:
            self.rejected.append(t.point.copy())
            self._revival.append(0)
        self.dropped.append(t)
        self._tracks = [x for x in self._tracks if x is not t]
        if self._active is t:
            self._active = None

    def reject(self) -> None:
        """Drop the active goal and ignore detections near it from now on (unless seen
        ``revive_after`` frames in a row)."""
        if self._active is not None:
            self._drop(self._active, reject=True)

    def reinstate(self, pose: Pose2D) -> NDArray[np.float64] | None:
        """Make a goal hypothesis the active goal: one dropped earlier (rejected, banned, or a
        detection too rare to confirm and forgotten) or not confirmed yet; one whose place
        (``associate_m``) was reinstated least often, then the one detected most often, then the
        nearest (the caller bounds how often this is done).

        A last resort, for when nothing else is left to look for (the house explored): a true
        target the verifier said no to, whose approach failed once, or that was in view for one
        frame only, is the best hypothesis left. Its point is the latest detection there that was
        ignored since (the place was rejected or banned), else the dropped track's. The place is
        forgiven (no longer rejected or banned); the new track starts with ``min_hits`` detections
        and no close views, so a STOP there needs new detections. Returns its (2,) episode-frame point, or None (a goal is
        active, or there is no hypothesis).
        """
        candidates = self.dropped + self._tracks
        if self._active is not None or not candidates:
            return None
        r = self.config.associate_m

        def key(t: _Track) -> tuple[int, int, float]:
            times = sum(1 for q in self._reinstated if np.linalg.norm(t.point - q) < r)
            return -times, t.hits, -float(np.hypot(t.point[0] - pose.x, t.point[1] - pose.y))

        best = max(candidates, key=key)
        p, heights = best.point.copy(), best.heights
        later = [q for q in self._unheeded if np.linalg.norm(q[0] - p) < r]
        if later:  # seen there again since it was dropped (from elsewhere, often nearer): that point
            p, heights = later[-1][0].copy(), _union(heights, later[-1][1])
        self._unheeded = [q for q in self._unheeded if np.linalg.norm(q[0] - p) >= r]
        self._reinstated.append(p)
        self.dropped = [t for t in self.dropped if np.linalg.norm(t.point - p) >= r]
        keep = [i for i, q in enumerate(self.rejected) if np.linalg.norm(q - p) >= r]
        self.rejected = [self.rejected[i] for i in keep]
        self._revival = [self._revival[i] for i in keep]
        self.banned = [q for q in self.banned if np.linalg.norm(q - p) >= r]
        self._tracks = [t for t in self._tracks if np.linalg.norm(t.point - p) >= r]
        self._active = _Track(point=p.copy(), heights=heights, id=self._next_id, hits=self.config.min_hits)
        self._next_id += 1
        self._tracks.append(self._active)
        return p

    def ban(self) -> None:
        """Drop the active goal and ignore detections within ``associate_m`` of it for the rest of
        the episode, however often they come (a verified false positive)."""
        if self._active is not None:
            self.banned.append(self._active.point.copy())
            self._drop(self._active, reject=False)
