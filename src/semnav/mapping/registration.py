"""Depth registration: a depth camera's image seen from another camera on the same robot.

A detection's mask lives on the RGB image; its goal point needs a depth per mask pixel. When the RGB
and depth cameras are separate (their own resolution, intrinsics and mounting, e.g. VLFM on Spot maps
with the body's 212 x 240 depth and detects in the hand's RGB), :func:`register_depth` lifts every
depth pixel to 3-D in the base frame (both mounts are fixed on the base, :mod:`semnav.camera`),
projects it into the RGB camera and keeps the nearest point per pixel (a z-buffer). Pixels no depth
point falls on are filled from their nearest neighbours within the upsampling ratio (an RGB image
finer than the depth image would otherwise be a sieve); pixels with nothing near stay 0 (no reading).
This is what a RealSense's ``aligned_depth_to_color`` topic does on the device.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.camera import CameraSpec, rpy_matrix


def camera_to_base(camera: CameraSpec) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R, t): optical-frame points -> base frame (x forward, y left, z up; origin on the floor under
    the base centre): ``p_base = R @ p_optical + t``; R (3, 3), t (3,) metres."""
    r = rpy_matrix(0.0, 0.0, camera.yaw) @ camera.tilt_matrix()
    return r, np.array([camera.x_m, camera.y_m, camera.height_m])


def register_depth(depth_m: NDArray[np.floating[Any]], depth_camera: CameraSpec,
                   rgb_camera: CameraSpec) -> NDArray[np.float32]:
    """The depth image seen from the RGB camera.

    Args:
        depth_m: (H_d, W_d) float metric Z-depth of the depth camera, metres (0, NaN, inf: no reading).
        depth_camera: the depth camera.
        rgb_camera: the RGB camera.

    Returns:
        (H_rgb, W_rgb) float32 Z-depth along the RGB camera's optical axis, metres, 0 where no depth
        point lands (nor any within the upsampling ratio).

    Raises:
        ValueError: ``depth_m`` not of the depth camera's shape.
    """
    d = np.asarray(depth_m, dtype=np.float64)
    if d.shape != (depth_camera.height, depth_camera.width):
        raise ValueError(f"depth must be ({depth_camera.height}, {depth_camera.width}) metres, got {d.shape}")
    vs, us = np.nonzero(np.isfinite(d) & (d > 0.0))
    z = d[vs, us]
    pts = np.stack([(us + 0.5 - depth_camera.cx) / depth_camera.fx * z,
                    (vs + 0.5 - depth_camera.cy) / depth_camera.fy * z, z], axis=-1)
    r_d, t_d = camera_to_base(depth_camera)
    r_c, t_c = camera_to_base(rgb_camera)
    p = (pts @ r_d.T + t_d - t_c) @ r_c  # base -> RGB optical: R_c^T (p - t_c)
    out = np.full((rgb_camera.height, rgb_camera.width), np.inf, dtype=np.float32)
    front = p[:, 2] > 1e-6
    p = p[front]
    u = np.floor(p[:, 0] / p[:, 2] * rgb_camera.fx + rgb_camera.cx).astype(np.int64)
    v = np.floor(p[:, 1] / p[:, 2] * rgb_camera.fy + rgb_camera.cy).astype(np.int64)
    inside = (u >= 0) & (u < rgb_camera.width) & (v >= 0) & (v < rgb_camera.height)
    np.minimum.at(out.reshape(-1), v[inside] * rgb_camera.width + u[inside], p[inside, 2].astype(np.float32))
    ratio = max(rgb_camera.fx / max(depth_camera.fx, 1e-9), rgb_camera.fy / max(depth_camera.fy, 1e-9))
    k = int(math.ceil(ratio))
    if k > 1:  # fill the sieve of an upsampled image: nearest surface (minimum) within the ratio
        holes = ~np.isfinite(out)
        filled = cv2.erode(out, np.ones((2 * k - 1, 2 * k - 1), np.uint8))
        out[holes] = filled[holes]
    out[~np.isfinite(out)] = 0.0
    return out


__all__ = ["camera_to_base", "register_depth"]
