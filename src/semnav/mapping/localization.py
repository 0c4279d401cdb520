"""Pose correction for drifting odometry: a correlative scan matcher against the agent's own map.

``agent.localization=scan_match`` puts a :class:`ScanMatcher` in front of the map: each step, the
odometry pose (GPS and compass) is carried by the correction found so far (a rigid transform of the
odometry frame) to a predicted pose; the depth frame's obstacle points (the map's height band, in the
base frame) are then matched against the obstacle layer the map holds so far, and the pose that fits
best replaces the prediction. The search is correlative (Olson 2009, "Real-time correlative scan
matching"): every hypothesis of a grid around the prediction is scored at once with numpy, coarse
first (``coarse_m`` x ``coarse_deg`` steps within ``search_m`` / ``search_deg``, nearest cell), then
fine around the best (``fine_m`` x ``fine_deg``, bilinear). A hypothesis' score is the mean over the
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
        coarse_m, coarse_deg: steps of the coarse search (metres, degrees).
        fine_m, fine_deg: steps of the fine search around the coarse best (one coarse step each way).
        sigma_m: width of the likelihood field, metres.
        prior_m, prior_deg: standard deviations of the Gaussian prior on the offset from the prediction.
        max_points: at most this many scan points are matched (a fixed subsample).
        min_points: fewer in-band points than this: no match (the prediction stands).
        min_map_cells: fewer obstacle cells in the map than this: no match.
        min_score: the best hypothesis' mean likelihood must reach this.
    """

    search_m: float = 0.3
    search_deg: float = 20.0
    coarse_m: float = 0.05
    coarse_deg: float = 2.0
    fine_m: float = 0.0125
    fine_deg: float = 0.5
    sigma_m: float = 0.05
    prior_m: float = 0.5
    prior_deg: float = 30.0
    max_points: int = 250
    min_points: int = 30
    min_map_cells: int = 40
    min_score: float = 0.3

    def __post_init__(self) -> None:
        for name in ("search_m", "search_deg", "coarse_m", "coarse_deg", "fine_m", "fine_deg", "sigma_m",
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
        field = likelihood_field(sub, frame.res, c.sigma_m)
        origin = ((frame.col0 + c0) * frame.res, (frame.row0 + r0) * frame.res)  # world xy of the window corner
        dth = np.radians(_offsets(c.search_deg, c.coarse_deg))
        dxy = _offsets(c.search_m, c.coarse_m)
        b0, s0 = self._best(field, origin, frame.res, pts, pred, dth, dxy, dxy, bilinear=False)
        fth = b0[2] + np.radians(_offsets(c.coarse_deg, c.fine_deg))
        fx, fy = b0[0] + _offsets(c.coarse_m, c.fine_m), b0[1] + _offsets(c.coarse_m, c.fine_m)
        b1, s1 = self._best(field, origin, frame.res, pts, pred, fth, fx, fy, bilinear=True)
        here = float(_scores(field, origin, frame.res, pts, pred, np.zeros(1), np.zeros(1), np.zeros(1), True).max())
        if s1 < c.min_score or s1 <= here:
            return None
        return Pose2D(pred.x + b1[0], pred.y + b1[1], wrap_angle(pred.yaw + b1[2]))

    def _best(self, field: NDArray[np.float32], origin: tuple[float, float], res: float, pts: NDArray[np.float64],
              pred: Pose2D, dth: NDArray[np.float64], dx: NDArray[np.float64], dy: NDArray[np.float64],
              bilinear: bool) -> tuple[tuple[float, float, float], float]:
        """The (dx, dy, dtheta) of the best prior-weighted hypothesis and its mean likelihood."""
        c = self.config
        s = _scores(field, origin, res, pts, pred, dth, dx, dy, bilinear)  # (K, X, Y)
        prior = (np.exp(-0.5 * (np.degrees(dth) / c.prior_deg) ** 2)[:, None, None]
                 * np.exp(-0.5 * (dx / c.prior_m) ** 2)[None, :, None] * np.exp(-0.5 * (dy / c.prior_m) ** 2)[None, None, :])
        k, i, j = np.unravel_index(int(np.argmax(s * prior)), s.shape)
        return (float(dx[i]), float(dy[j]), float(dth[k])), float(s[k, i, j])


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
            pred: Pose2D, dth: NDArray[np.float64], dx: NDArray[np.float64], dy: NDArray[np.float64],
            bilinear: bool) -> NDArray[np.float64]:
    """(K, X, Y) mean likelihood of the scan at pred + (dx, dy, dtheta) for every combination.

    ``field`` is padded with one zero cell all round here; points beyond it score 0. Nearest cell
    (``bilinear`` False) or bilinear interpolation between the four cell centres around a point.
    """
    rows, cols = field.shape[0] + 2, field.shape[1] + 2
    flat = np.pad(field, 1).ravel()
    yaw = pred.yaw + dth  # (K,)
    cy, sy = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    # (K, N) cell-centre units of the padded field, before the translation offsets
    u = (cy * pts[None, :, 0] - sy * pts[None, :, 1] + (pred.x - origin[0])) / res + 0.5
    v = (sy * pts[None, :, 0] + cy * pts[None, :, 1] + (pred.y - origin[1])) / res + 0.5
    uu = u[:, None, None, :] + (dx / res)[None, :, None, None]  # (K, X, 1, N)
    vv = v[:, None, None, :] + (dy / res)[None, None, :, None]  # (K, 1, Y, N)
    if not bilinear:
        ci = np.clip(np.rint(uu), 0, cols - 1).astype(np.int32)
        ri = np.clip(np.rint(vv), 0, rows - 1).astype(np.int32)
        out: NDArray[np.float64] = flat[ri * cols + ci].mean(axis=-1, dtype=np.float64)
        return out
    uu = np.clip(uu, 0.0, cols - 1.001)
    vv = np.clip(vv, 0.0, rows - 1.001)
    u0, v0 = np.floor(uu), np.floor(vv)
    fu, fv = (uu - u0).astype(np.float32), (vv - v0).astype(np.float32)
    i00 = v0.astype(np.int32) * cols + u0.astype(np.int32)  # (K, X, Y, N)
    total = ((1 - fu) * (1 - fv) * flat[i00] + fu * (1 - fv) * flat[i00 + 1]
             + (1 - fu) * fv * flat[i00 + cols] + fu * fv * flat[i00 + cols + 1])
    res_: NDArray[np.float64] = total.mean(axis=-1, dtype=np.float64)
    return res_


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """The pose ``a o b``: ``b`` expressed in ``a``'s frame, carried to ``a``'s parent frame."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.yaw + b.yaw))


def invert(a: Pose2D) -> Pose2D:
    """The inverse transform of ``a`` (``compose(a, invert(a))`` is the identity)."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(-(c * a.x + s * a.y), -(-s * a.x + c * a.y), wrap_angle(-a.yaw))


__all__ = ["ScanMatchConfig", "ScanMatcher", "compose", "invert", "likelihood_field"]
