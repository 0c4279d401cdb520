"""Time: odometry interpolated at an image's stamp, RGB and depth paired by stamp, stale frames dropped.

Stamps are float seconds on one clock (the driver's ``header.stamp``; the sim's simulated time).
An image is used only if odometry has a sample at its stamp, or brackets it (samples before and
after, each within the tolerance): the pose is then linearly interpolated (the heading along the
shorter arc). A stamp past the newest odometry waits for the next sample; a gap in odometry longer
than the tolerance on either side means no pose, and the frame is not used.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass
from typing import Any

from numpy.typing import NDArray

from semnav.datatypes import LabelFrames, Pose2D, wrap_angle


@dataclass(frozen=True)
class Odometry:
    """One odometry sample: the base's pose in the ``odom`` frame (REP 105) at ``stamp``.

    Attributes:
        stamp: seconds.
        x, y: metres; yaw: radians CCW (REP 103).
        vx: forward velocity, m/s; wz: yaw rate, rad/s (base frame; for the record, not used for poses).
    """

    stamp: float
    x: float
    y: float
    yaw: float
    vx: float = 0.0
    wz: float = 0.0

    @property
    def pose(self) -> Pose2D:
        """The pose as a :class:`Pose2D` (odom frame)."""
        return Pose2D(self.x, self.y, self.yaw)


class OdometryBuffer:
    """The recent odometry samples, in stamp order (older than ``horizon_s`` behind the newest are dropped).

    Args:
        tolerance_s: the largest gap, seconds, between an image stamp and the odometry used for it.
        horizon_s: seconds of samples kept.
        jump_s: a sample this many seconds older than the newest means the clock jumped back.
    """

    def __init__(self, tolerance_s: float = 0.1, horizon_s: float = 10.0, jump_s: float = 1.0) -> None:
        if not (tolerance_s > 0 and horizon_s > 0 and jump_s > 0):
            raise ValueError(f"tolerance_s, horizon_s and jump_s must be > 0 seconds, got {tolerance_s}, "
                             f"{horizon_s}, {jump_s}")
        self.tolerance_s = tolerance_s
        self.horizon_s = horizon_s
        self.jump_s = jump_s
        self._stamps: deque[float] = deque()
        self._samples: deque[Odometry] = deque()

    def clear(self) -> None:
        """Forget every sample."""
        self._stamps.clear()
        self._samples.clear()

    def add(self, odom: Odometry) -> bool:
        """Keep a sample; False (ignored) when not finite or older than the newest (out of order).

        A stamp more than ``jump_s`` before the newest is a clock that jumped back (a simulator's
        reset, a bag played again): every sample is forgotten and this one kept.
        """
        if not all(math.isfinite(v) for v in (odom.stamp, odom.x, odom.y, odom.yaw)):
            return False
        if self.jumped_back(odom.stamp):
            self.clear()
        if self._stamps and odom.stamp < self._stamps[-1]:
            return False
        if self._stamps and odom.stamp == self._stamps[-1]:
            self._samples[-1] = odom
            return True
        self._stamps.append(odom.stamp)
        self._samples.append(odom)
        while self._stamps and self._stamps[0] < odom.stamp - self.horizon_s:
            self._stamps.popleft()
            self._samples.popleft()
        return True

    def jumped_back(self, stamp: float) -> bool:
        """Whether ``stamp`` is more than ``jump_s`` before the newest sample (the clock jumped back)."""
        return bool(self._stamps) and stamp < self._stamps[-1] - self.jump_s

    @property
    def latest(self) -> Odometry | None:
        """The newest sample (None: none yet)."""
        return self._samples[-1] if self._samples else None

    def pose_at(self, stamp: float) -> Pose2D | None:
        """The interpolated odom pose at ``stamp``, or None (no sample near enough; see module docstring).

        A sample at exactly ``stamp`` is returned as it is (no arithmetic).
        """
        st = self._stamps
        if not st:
            return None
        i = bisect.bisect_left(st, stamp)
        if i < len(st) and st[i] == stamp:
            return self._samples[i].pose
        tol = self.tolerance_s
        before = self._samples[i - 1] if i > 0 else None
        after = self._samples[i] if i < len(st) else None
        if before is not None and after is not None:
            if stamp - before.stamp > tol or after.stamp - stamp > tol:
                return None
            t = (stamp - before.stamp) / (after.stamp - before.stamp)
            return Pose2D(before.x + t * (after.x - before.x), before.y + t * (after.y - before.y),
                          wrap_angle(before.yaw + t * wrap_angle(after.yaw - before.yaw)))
        return None  # past the newest sample (wait for the next) or before the oldest kept

    def gap(self, now: float) -> float:
        """Seconds since the newest sample (inf: none)."""
        return now - self._stamps[-1] if self._stamps else math.inf


@dataclass(frozen=True, eq=False)
class StampedImage:
    """An image with its stamp (seconds).

    Attributes:
        stamp: seconds.
        data: the image (RGB (H, W, 3) uint8, or depth (H, W) float32 metres).
        labels: simulator label frames aligned with an RGB image (ground-truth perception), or None.
    """

    stamp: float
    data: NDArray[Any]
    labels: LabelFrames | None = None


class FramePairer:
    """Pairs the newest RGB and depth images whose stamps agree within ``tolerance_s``.

    Args:
        tolerance_s: the largest stamp difference, seconds, of a pair.
        keep: images of each stream kept while waiting for a partner.
    """

    def __init__(self, tolerance_s: float = 0.05, keep: int = 8) -> None:
        self.tolerance_s = tolerance_s
        self._rgb: deque[StampedImage] = deque(maxlen=keep)
        self._depth: deque[StampedImage] = deque(maxlen=keep)

    def clear(self) -> None:
        """Forget every image."""
        self._rgb.clear()
        self._depth.clear()

    def add_rgb(self, image: StampedImage) -> None:
        """Keep an RGB image."""
        self._rgb.append(image)

    def add_depth(self, image: StampedImage) -> None:
        """Keep a depth image."""
        self._depth.append(image)

    def newest_pair(self, not_before: float = -math.inf) -> tuple[StampedImage, StampedImage] | None:
        """The newest (rgb, depth) pair within the tolerance whose depth stamp is at least ``not_before``
        (older images are dropped); None: no such pair yet."""
        best: tuple[StampedImage, StampedImage] | None = None
        for d in self._depth:
            if d.stamp < not_before:
                continue
            for r in self._rgb:
                if abs(r.stamp - d.stamp) <= self.tolerance_s and (best is None or d.stamp > best[1].stamp):
                    best = (r, d)
        return best

    def drop_until(self, stamp: float) -> None:
        """Drop the images stamped at or before ``stamp`` (used or stale)."""
        while self._rgb and self._rgb[0].stamp <= stamp:
            self._rgb.popleft()
        while self._depth and self._depth[0].stamp <= stamp:
            self._depth.popleft()


__all__ = ["FramePairer", "Odometry", "OdometryBuffer", "StampedImage"]
