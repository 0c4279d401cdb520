"""Pose correction for drifting odometry: a correlative scan matcher against the agent's own map.

``agent.localization=scan_match`` puts a :class:`ScanMatcher` in front of the map: each step, the
odometry pose (GPS and compass) is carried by the correction found so far (a rigid transform of the
odometry frame) to a predicted pose; the depth frame's obstacle points (the map's height band, in the
base frame) are then matched against the obstacle layer the map holds so far, and the pose that fits
best replaces the prediction. The search is correlative (Olson 2009, "Real-time correlative scan
matching"): every hypothesis of a grid around the prediction is scored at once with numpy, coarse
first (one map cell x ``coarse_deg`` steps within ``search_m`` / ``search_deg``), then fine around
the best (a quarter cell x ``fine_deg``, on the bilinearly upsampled field). A hypothesis' score is the mean over the
points of a Gaussian likelihood field of the map's obstacles (``exp(-d^2 / 2 sigma_m^2)``, d the distance
to the nearest obstacle cell, metres), times a Gaussian prior on its offset from the prediction
(``prior_m``, ``prior_deg``) so that a featureless direction (a corridor) keeps the odometry.

A match is used only when the map holds ``min_map_cells`` obstacle cells, the frame gives
``min_points`` points, the best score reaches ``min_score`` and it beats the prediction's; a frame
identical to the last one (a late frame delivered again) is not matched. ``localization=odometry``
(the default) uses the GPS and compass as they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Pose2D, wrap_angle
from semnav.mapping.grid import GridFrame


@dataclass(frozen=True)
class ScanMatchConfig:
    """The correlative scan matcher (``--set agent.scan_match.<key>=...``).

    Attributes:
        search_m: half-width of the translation search around the prediction, metres.
        search_deg: half-width of the heading search, degrees.
        coarse_deg: heading step of the coarse search, degrees (its translation step is the map's cell).
        fine_deg: heading step of the fine search around the coarse best (one coarse step each way; its
            translation step is a quarter cell, on the bilinearly upsampled likelihood field).
        sigma_m: width of the likelihood field, metres.
        prior_m, prior_deg: standard deviations of the Gaussian prior on the offset from the prediction.
        max_points: at most this many scan points are matched (a fixed subsample).
        min_points: fewer in-band points than this: no match (the prediction stands).
        min_map_cells: fewer obstacle cells in the map than this: no match.
        min_score: the best hypothesis' mean likelihood must reach this.
    """

    search_m: float = 0.3
    search_deg: float = 20.0
    coarse_deg: float = 2.0
    fine_deg: float = 0.5
    sigma_m: float = 0.05
    prior_m: float = 0.5
    prior_deg: float = 30.0
    max_points: int = 250
    min_points: int = 30
    min_map_cells: int = 40
    min_score: float = 0.3

    def __post_init__(self) -> None:
        for name in ("search_m", "search_deg", "coarse_deg", "fine_deg", "sigma_m",
                     "prior_m", "prior_deg"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a positive number, got {v}")
        if self.max_points < 1 or self.min_points < 1 or self.min_map_cells < 0:
            raise ValueError("max_points and min_points must be >= 1, min_map_cells >= 0")
        if not 0.0 <= self.min_score <= 1.0:
            raise ValueError(f"min_score must be in [0, 1], got {self.min_score}")


def likelihood_field(obstacles: NDArray[np.bool_], res: float, sigma_m: float) -> NDArray[np.float32]:
    """(rows, cols) float32 in [0, 1]: ``exp(-d^2 / 2 sigma^2)``, d the metres to the nearest obstacle cell."""
    free = np.ascontiguousarray(~obstacles).astype(np.uint8)
    d = cv2.distanceTransform(free, cv2.DIST_L2, 5) * np.float32(res)
    return np.exp(-(d * d) / np.float32(2.0 * sigma_m * sigma_m)).astype(np.float32)


def _offsets(half: float, step: float) -> NDArray[np.float64]:
    n = int(math.floor(half / step + 1e-9))
    return np.arange(-n, n + 1, dtype=np.float64) * step


class ScanMatcher:
    """The pose correction of one episode (see the module docstring).

    Args:
        config: the matcher's settings.
    """

    def __init__(self, config: ScanMatchConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """A new episode: no correction."""
        self._correction = Pose2D(0.0, 0.0, 0.0)  # corrected = correction o odometry
        self._last_depth: NDArray[Any] | None = None
        self.matches = 0
        self.tries = 0

    @property
    def correction(self) -> Pose2D:
        """The rigid transform from the odometry frame to the corrected frame (metres, radians)."""
        return self._correction

    def predict(self, odometry: Pose2D) -> Pose2D:
        """The odometry pose carried by the correction found so far."""
        return compose(self._correction, odometry)

    def correct(self, odometry: Pose2D, points_base: NDArray[np.float64], obstacles: NDArray[np.bool_],
                frame: GridFrame, depth: NDArray[Any] | None = None) -> Pose2D:
        """The corrected pose of this step (and the correction updated).

        Args:
            odometry: the odometry pose (episode frame of the GPS / compass).
            points_base: (N, 2) in-band obstacle points of this frame in the base frame (x forward,
                y left, metres).
            obstacles: (rows, cols) the map's obstacle layer on ``frame`` (before this frame).
            frame: the map's grid frame.
            depth: this frame's depth image, to skip a frame delivered twice (None: never skipped).
        """
        pred = self.predict(odometry)
        c = self.config
        repeated = depth is not None and self._last_depth is not None and np.array_equal(depth, self._last_depth)
        self._last_depth = None if depth is None else np.array(depth, copy=True)
        if repeated or points_base.shape[0] < c.min_points or int(obstacles.sum()) < c.min_map_cells:
            return pred
        self.tries += 1
        best = self.match(pred, points_base, obstacles, frame)
        if best is None:
            return pred
        self.matches += 1
        self._correction = compose(best, invert(odometry))
        return best

    def match(self, pred: Pose2D, points_base: NDArray[np.float64], obstacles: NDArray[np.bool_],
              frame: GridFrame) -> Pose2D | None:
        """The best pose near ``pred`` for the scan, or None when no hypothesis is good enough."""
        c = self.config
        pts = points_base
        if pts.shape[0] > c.max_points:
            pts = pts[np.linspace(0, pts.shape[0] - 1, c.max_points).astype(np.int64)]
        reach = float(np.sqrt((pts ** 2).sum(axis=1)).max()) + c.search_m + 4 * c.sigma_m
        win = _window(frame, pred, reach)
        if win is None:
            return None
        r0, c0, sub = win[0], win[1], obstacles[win[2]]
        if not sub.any():
            return None
        res = frame.res
        field = likelihood_field(sub, res, c.sigma_m)
        origin = ((frame.col0 + c0) * res, (frame.row0 + r0) * res)  # world xy of the window's corner
        n = max(1, int(math.ceil(c.search_m / res - 1e-9)))
        dth = np.radians(_offsets(c.search_deg, c.coarse_deg))
        s0 = _scores(field, origin, res, pts, pred, dth, n)
        k, i, j = self._best(s0, dth, n, res)
        fine = np.asarray(cv2.resize(field, (field.shape[1] * FINE, field.shape[0] * FINE),
                                     interpolation=cv2.INTER_LINEAR), dtype=np.float32)
        centre = Pose2D(pred.x + (j - n) * res, pred.y + (i - n) * res, pred.yaw)
        fth = dth[k] + np.radians(_offsets(c.coarse_deg, c.fine_deg))
        s1 = _scores(fine, origin, res / FINE, pts, centre, fth, FINE)
        k1, i1, j1 = self._best(s1, fth, FINE, res / FINE, ((j - n) * res, (i - n) * res))
        here = float(_scores(fine, origin, res / FINE, pts, pred, np.zeros(1), 0)[0, 0, 0])
        best = float(s1[k1, i1, j1])
        if best < c.min_score or best <= here:
            return None
        return Pose2D(centre.x + (j1 - FINE) * res / FINE, centre.y + (i1 - FINE) * res / FINE,
                      wrap_angle(pred.yaw + float(fth[k1])))

    def _best(self, s: NDArray[np.float64], dth: NDArray[np.float64], n: int, step: float,
              shift: tuple[float, float] = (0.0, 0.0)) -> tuple[int, int, int]:
        """(angle, row offset, column offset) indices of the best prior-weighted hypothesis of ``s``."""
        c = self.config
        off = np.arange(-n, n + 1) * step
        px = np.exp(-0.5 * ((off + shift[0]) / c.prior_m) ** 2)
        py = np.exp(-0.5 * ((off + shift[1]) / c.prior_m) ** 2)
        prior = np.exp(-0.5 * (np.degrees(dth) / c.prior_deg) ** 2)[:, None, None] * py[None, :, None] * px[None, None, :]
        k, i, j = np.unravel_index(int(np.argmax(s * prior)), s.shape)
        return int(k), int(i), int(j)


FINE = 4
"""The fine search works on the likelihood field upsampled this many times (bilinear): quarter cells."""


def _window(frame: GridFrame, pose: Pose2D, reach: float) -> tuple[int, int, tuple[slice, slice]] | None:
    """The map cells within ``reach`` metres of ``pose`` (row0, col0 and slices), None if outside."""
    r = int(math.floor(pose.y / frame.res)) - frame.row0
    cc = int(math.floor(pose.x / frame.res)) - frame.col0
    k = int(math.ceil(reach / frame.res)) + 1
    r0, r1 = max(0, r - k), min(frame.rows, r + k + 1)
    c0, c1 = max(0, cc - k), min(frame.cols, cc + k + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    return r0, c0, (slice(r0, r1), slice(c0, c1))


def _scores(field: NDArray[np.float32], origin: tuple[float, float], res: float, pts: NDArray[np.float64],
            pred: Pose2D, dth: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """(K, 2n+1, 2n+1) mean likelihood of the scan at ``pred`` turned by ``dth[k]`` and moved by
    (col - n, row - n) cells of ``field`` (cells of ``res`` metres whose corner is at ``origin``).

    One gather: the field is padded by 2n + 1 zero cells, a point outside it is sent to a padding cell
    whose whole (2n+1)^2 neighbourhood is padding (it scores 0 under every offset).
    """
    pad = 2 * n + 1
    f = np.pad(field, pad)
    rows, cols = f.shape
    yaw = pred.yaw + dth  # (K,)
    cy, sy = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    wx = cy * pts[None, :, 0] - sy * pts[None, :, 1] + (pred.x - origin[0])  # (K, N) metres from the corner
    wy = sy * pts[None, :, 0] + cy * pts[None, :, 1] + (pred.y - origin[1])
    col = np.floor(wx / res).astype(np.int64) + pad
    row = np.floor(wy / res).astype(np.int64) + pad
    ok = (col >= n) & (col < cols - n) & (row >= n) & (row < rows - n)
    base = np.where(ok, row * cols + col, n * cols + n)  # (K, N)
    r = np.arange(-n, n + 1)
    off = (r[:, None] * cols + r[None, :]).ravel()  # (rows offset, cols offset) -> flat
    vals = f.ravel()[base[:, None, :] + off[None, :, None]]  # (K, (2n+1)^2, N)
    out: NDArray[np.float64] = vals.mean(axis=-1, dtype=np.float64).reshape(len(dth), 2 * n + 1, 2 * n + 1)
    return out


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """The pose ``a o b``: ``b`` expressed in ``a``'s frame, carried to ``a``'s parent frame."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.yaw + b.yaw))


def invert(a: Pose2D) -> Pose2D:
    """The inverse transform of ``a`` (``compose(a, invert(a))`` is the identity)."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(-(c * a.x + s * a.y), -(-s * a.x + c * a.y), wrap_angle(-a.yaw))


__all__ = ["ScanMatchConfig", "ScanMatcher", "compose", "invert", "likelihood_field"]
