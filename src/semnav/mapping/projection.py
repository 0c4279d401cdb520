"""Depth image -> 3D points in the episode frame (subsampled, vectorised).

The camera is a pinhole (intrinsics from :class:`~semnav.datatypes.CameraSpec`: by default ``fx = fy =
(W/2) / tan(hfov/2)`` and the principal point at the image centre, or a CameraInfo's K) mounted on the
agent (see :mod:`semnav.camera`: ``height_m`` above the floor, an offset and yaw on the base, a pitch and
roll). Depth is metric **Z-depth** (along the optical axis). Pixel ``(v, u)`` (row, column; row 0 at the
top) has its centre at ``(u + 0.5, v + 0.5)`` in continuous image coordinates, so a point at Z-depth
``Z`` is, in the camera's optical frame (OpenCV: x right, y down, z forward)::

    X = (u + 0.5 - cx) / fx * Z        Y = (v + 0.5 - cy) / fy * Z

A **level** camera (pitch 0, roll 0; :attr:`CameraSpec.is_level`) at the camera's planar pose
``(px, py, yaw)`` (:meth:`CameraSpec.view_pose` of the agent's pose; the agent's pose itself for a camera
at the base centre facing forward) puts it, in the episode frame (x forward, y left, z up), at::

    forward = Z,  left = -X,  height above floor = height_m - Y
    x = px + forward cos(yaw) - left sin(yaw),   y = py + forward sin(yaw) + left cos(yaw)

and every sampled image column looks along one bearing. A **tilted** camera turns ``(X, Y, Z)`` by
:meth:`CameraSpec.tilt_matrix` into (forward, left, up) first; its columns no longer have one bearing, so
its points are binned by bearing into as many bearing columns as the image has sampled columns
(:attr:`ProjectedDepth.column`), and visibility (:mod:`semnav.mapping.explored`) works per bin.

Validity: a Habitat-normalised depth value ``d`` is valid only when ``0 < d < 1`` and finite; 0
means "no reading" (or nearer than ``min_depth``) and 1 means "at or beyond ``max_depth``"; NaN,
infinities and negative values are "no reading" too.

Input checks (:func:`check_depth`): depth must be a float array with no finite value above 1 (to
within :data:`DEPTH_TOLERANCE`). Anything else is refused with a ValueError that says how to
convert, instead of turning every pixel invalid without a word:

* an integer array (a sensor's uint16 millimetres, ROS ``16UC1``) is refused rather than
  converted: the unit of integer depth is the sensor's convention (millimetres for most, 0.1 mm
  or 0.25 mm for others), and a wrong guess would build a wrong map silently. Convert once where
  the sensor is read: ``normalize_depth(depth_mm / 1000.0, camera)``
  (:func:`normalize_depth`, Habitat's rule);
* finite values above 1: metres (or millimetres as floats) where normalised depth is expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, Pose2D

#: Normalised depth at or above this is treated as "at max range" (invalid).
MAX_RANGE_THRESHOLD = 1.0 - 1e-6

#: Finite normalised depth may exceed 1 by this much (rounding) before it is refused.
DEPTH_TOLERANCE = 1e-3

_CONVERT = ("the map takes depth normalised to [0, 1] over [min_depth, max_depth] = [{lo:g}, {hi:g}] m "
            "(Habitat's convention); convert metres with semnav.mapping.projection.normalize_depth(depth_m, camera)")


def check_depth(depth: NDArray[Any], camera: CameraSpec) -> None:
    """Refuse depth that is not Habitat-normalised (see the module docstring).

    Args:
        depth: the depth pixels the map reads (any shape).
        camera: the camera (its depth range, for the message).

    Raises:
        ValueError: an integer, boolean or non-numeric array, or finite values above 1 (by more
            than :data:`DEPTH_TOLERANCE`); the message says how to convert. Negative values, NaN
            and infinities are accepted (no reading).
    """
    d = np.asarray(depth)
    hint = _CONVERT.format(lo=camera.min_depth, hi=camera.max_depth)
    if d.dtype.kind in "ui":
        raise ValueError(f"depth has integer dtype {d.dtype} (a sensor's millimetres?): {hint}, "
                         "e.g. normalize_depth(depth_mm / 1000.0, camera) for millimetres")
    if d.dtype.kind != "f":
        raise ValueError(f"depth must be a float array, got dtype {d.dtype}: {hint}")
    with np.errstate(invalid="ignore"):
        above = d > 1.0 + DEPTH_TOLERANCE  # NaN compares False; +inf is True but not finite
    if not above.any():
        return
    finite = d[np.isfinite(d)]
    if finite.size and float(finite.max()) > 1.0 + DEPTH_TOLERANCE:
        raise ValueError(f"depth values reach {float(finite.max()):.4g}, above 1 (metres where normalised depth "
                         f"is expected?): {hint}")


def normalize_depth(metric: NDArray[np.floating[Any]], camera: CameraSpec) -> NDArray[np.float32]:
    """Metric Z-depth (H, W) -> Habitat-normalised (H, W, 1) float32.

    Like Habitat's depth sensor: clipped to [min_depth, max_depth] then scaled to [0, 1]; readings
    nearer than ``min_depth`` become 0 (invalid), at or beyond ``max_depth`` (or inf) become 1.
    """
    z = np.asarray(metric, dtype=np.float64)
    d = (np.clip(z, camera.min_depth, camera.max_depth) - camera.min_depth) / (camera.max_depth - camera.min_depth)
    d = np.where(z < camera.min_depth, 0.0, d)
    return d.astype(np.float32)[:, :, None]


@dataclass(frozen=True, eq=False)
class ProjectedDepth:
    """Subsampled depth pixels lifted to the episode frame.

    ``h`` sampled rows ``v = s//2, s//2 + s, ...`` and ``w`` sampled columns ``u = s//2, ...``
    (``s`` the stride); 120 x 160 for a 480 x 640 image at stride 4.

    Attributes:
        x: (h, w) float32 metres, episode frame.
        y: (h, w) float32 metres, episode frame.
        height: (h, w) float32 metres above the floor.
        range_m: (h, w) float32 horizontal distance in metres from the camera to the point,
            measured in the floor plane along the column's bearing (0 where invalid).
        valid: (h, w) bool, True where the depth reading is valid (see module docstring).
        bearing: (w,) float64 radians, each sampled column's bearing relative to the heading,
            positive to the left (so it decreases from the image's left edge to its right edge); for
            a tilted camera, the centre bearing of each bearing bin.
        pose: the camera's planar pose the points were lifted from (the agent's pose for a camera at
            the base centre facing forward; :meth:`~semnav.datatypes.CameraSpec.view_pose`).
        column: None for a level camera (point ``[i, j]`` belongs to bearing column ``j``), else
            (h, w) int64 the bearing bin of every point.
    """

    x: NDArray[np.float32]
    y: NDArray[np.float32]
    height: NDArray[np.float32]
    range_m: NDArray[np.float32]
    valid: NDArray[np.bool_]
    bearing: NDArray[np.float64]
    pose: Pose2D
    column: NDArray[np.int64] | None = None


class DepthProjector:
    """Lifts every ``stride``-th depth pixel (rows and columns) to the episode frame.

    Per-camera ray tables are computed once in ``__init__``; :meth:`project` is pure numpy on
    the subsampled image.

    Args:
        camera: the depth camera.
        stride: keep one pixel in ``stride`` along rows and along columns (the centre one of each
            block). 4 at 640x480 gives 160x120 points, about one per 5 cm cell at 5 m.
    """

    def __init__(self, camera: CameraSpec, stride: int = 4) -> None:
        if stride < 1:
            raise ValueError(f"depth stride must be >= 1, got {stride}")
        self.camera = camera
        self.stride = stride
        self._u0 = min(stride // 2, camera.width - 1)
        self._v0 = min(stride // 2, camera.height - 1)
        u = np.arange(self._u0, camera.width, stride, dtype=np.float64)
        v = np.arange(self._v0, camera.height, stride, dtype=np.float64)
        a = (u + 0.5 - camera.cx) / camera.fx  # X / Z per sampled column
        b = (v + 0.5 - camera.cy) / camera.fy  # Y / Z per sampled row
        self._a = a
        self._b = b.astype(np.float32)[:, None]
        self._scale = np.float32(camera.max_depth - camera.min_depth)
        self._offset = np.float32(camera.min_depth)
        self._tilted: _TiltedRays | None = None
        if camera.is_level:
            self._range_scale = np.sqrt(1.0 + a * a).astype(np.float32)[None, :]
            self.bearing: NDArray[np.float64] = -np.arctan(a)
        else:
            self._tilted = _TiltedRays.of(camera, a, b)
            self._range_scale = self._tilted.range_scale
            self.bearing = self._tilted.bearing
        self.max_range_m = camera.max_depth * float(self._range_scale.max())

    def sample(self, depth: NDArray[np.floating[Any]]) -> NDArray[np.floating[Any]]:
        """The (h, w) subsampled normalised depth of an (H, W) or (H, W, 1) image (a view)."""
        d = np.asarray(depth)
        cam = self.camera
        if d.ndim == 3 and d.shape[2] == 1:
            d = d[:, :, 0]
        if d.shape != (cam.height, cam.width):
            raise ValueError(f"depth must be ({cam.height}, {cam.width}[, 1]), got {np.shape(depth)}")
        return d[self._v0 :: self.stride, self._u0 :: self.stride]

    def project(self, depth: NDArray[np.floating[Any]], pose: Pose2D) -> ProjectedDepth:
        """Lift a Habitat-normalised depth image to episode-frame points.

        Args:
            depth: (H, W, 1) or (H, W) float, normalised to [0, 1] over [min_depth, max_depth].
            pose: agent (base) pose in the episode frame (metres, radians); the camera's pose is
                :meth:`~semnav.datatypes.CameraSpec.view_pose` of it.

        Returns:
            The subsampled points; invalid pixels have ``valid == False`` and zero range.

        Raises:
            ValueError: depth of the wrong shape, or not normalised (see :func:`check_depth`; only
                the sampled pixels are checked).
        """
        raw = self.sample(depth)
        check_depth(raw, self.camera)
        d = raw.astype(np.float32, copy=False)
        with np.errstate(invalid="ignore"):
            valid = (d > 0.0) & (d < MAX_RANGE_THRESHOLD)
        view = self.camera.view_pose(pose)
        if self._tilted is not None:
            return self._tilted.project(d, valid, self._scale, self._offset, view, self.camera.height_m)
        z = np.where(valid, d * self._scale + self._offset, np.float32(0.0))
        c, s = math.cos(view.yaw), math.sin(view.yaw)
        ex = (c + self._a * s).astype(np.float32)[None, :]
        ey = (s - self._a * c).astype(np.float32)[None, :]
        x = z * ex + np.float32(view.x)
        y = z * ey + np.float32(view.y)
        height = np.float32(self.camera.height_m) - self._b * z
        range_m = z * self._range_scale
        return ProjectedDepth(x=x, y=y, height=height, range_m=range_m, valid=valid, bearing=self.bearing, pose=view)


@dataclass(frozen=True, eq=False)
class _TiltedRays:
    """Ray tables of a tilted camera's sampled pixels (see the module docstring).

    Attributes:
        fwd, left, up: (h, w) float32 level-frame components of each pixel's ray per metre of Z-depth.
        usable: (h, w) bool rays that look forward (a ray pointing behind the camera is never valid).
        range_scale: (h, w) float32 horizontal metres per metre of Z-depth.
        column: (h, w) int64 bearing bin of each ray.
        bearing: (w,) float64 centre bearing of each bin, radians, left positive, decreasing.
    """

    fwd: NDArray[np.float32]
    left: NDArray[np.float32]
    up: NDArray[np.float32]
    usable: NDArray[np.bool_]
    range_scale: NDArray[np.float32]
    column: NDArray[np.int64]
    bearing: NDArray[np.float64]

    @staticmethod
    def of(camera: CameraSpec, a: NDArray[np.float64], b: NDArray[np.float64]) -> _TiltedRays:
        """The tables of the sampled columns' ``a = X/Z`` (w,) and rows' ``b = Y/Z`` (h,)."""
        rays = np.stack(np.broadcast_arrays(a[None, :], b[:, None], np.ones((b.size, a.size))), axis=-1)
        lv = rays @ camera.tilt_matrix().T  # (h, w, 3): forward, left, up
        fwd, left, up = lv[..., 0], lv[..., 1], lv[..., 2]
        usable = fwd > 1e-3
        tan = np.where(usable, left / np.where(usable, fwd, 1.0), 0.0)  # bins even in tan, as image columns are
        lo, hi = float(tan[usable].min()), float(tan[usable].max())
        n = a.size
        width = max(hi - lo, 1e-9) / n
        column = np.clip(np.floor((hi - tan) / width), 0, n - 1).astype(np.int64)
        bearing = np.arctan(hi - (np.arange(n, dtype=np.float64) + 0.5) * width)
        return _TiltedRays(fwd.astype(np.float32), left.astype(np.float32), up.astype(np.float32), usable,
                           np.hypot(fwd, left).astype(np.float32), column, bearing)

    def project(self, d: NDArray[np.float32], valid: NDArray[np.bool_], scale: np.float32, offset: np.float32,
                view: Pose2D, height_m: float) -> ProjectedDepth:
        """Lift the (h, w) normalised depth ``d`` (``valid`` readings) from the camera's planar pose ``view``."""
        valid = valid & self.usable
        z = np.where(valid, d * scale + offset, np.float32(0.0))
        fwd, left = z * self.fwd, z * self.left
        c, s = np.float32(math.cos(view.yaw)), np.float32(math.sin(view.yaw))
        x = fwd * c - left * s + np.float32(view.x)
        y = fwd * s + left * c + np.float32(view.y)
        height = np.float32(height_m) + z * self.up
        return ProjectedDepth(x=x, y=y, height=height, range_m=z * self.range_scale, valid=valid,
                              bearing=self.bearing, pose=view, column=self.column)


def camera_points(camera: CameraSpec, us: NDArray[np.integer[Any]], vs: NDArray[np.integer[Any]],
                  z: NDArray[np.floating[Any]]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(forward, left, up) metres of pixels ``(vs, us)`` at Z-depths ``z`` (each (N,)), in the camera's
    level frame (origin at the camera, x along its planar heading; add ``height_m`` to ``up`` for the
    height above the floor). Any camera, tilted or not."""
    x = (np.asarray(us, dtype=np.float64) + 0.5 - camera.cx) / camera.fx * z
    y = (np.asarray(vs, dtype=np.float64) + 0.5 - camera.cy) / camera.fy * z
    p = np.stack([x, y, np.asarray(z, dtype=np.float64)], axis=-1) @ camera.tilt_matrix().T
    return p[..., 0], p[..., 1], p[..., 2]
