"""A pitched (and offset, yawed) camera: the mapping handles it instead of refusing it."""

from __future__ import annotations

import math

import numpy as np

from semnav.camera import CameraSpec
from semnav.datatypes import Pose2D
from semnav.mapping import EpisodeMap, MapConfig
from semnav.mapping.projection import DepthProjector, normalize_depth
from semnav.mapping.registration import register_depth


def floor_depth(cam: CameraSpec, wall_x: float | None = None) -> np.ndarray:
    """(H, W) Z-depth of a flat floor (and a wall at base-frame x = ``wall_x``) seen by ``cam`` at pose 0."""
    u, v = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
    rays = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u)], axis=-1)
    lv = rays @ cam.tilt_matrix().T  # level frame: forward, left, up per metre of Z
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(lv[..., 2] < 0, -cam.height_m / lv[..., 2], np.inf)  # floor at up = -height_m
        if wall_x is not None:
            zw = np.where(lv[..., 0] > 0, (wall_x - cam.x_m) / lv[..., 0], np.inf)
            z = np.minimum(z, zw)
    return z.astype(np.float32)


def test_a_pitched_cameras_floor_points_land_on_the_floor() -> None:
    cam = CameraSpec(width=80, height=60, hfov=math.radians(80.0), height_m=1.2, max_depth=8.0,
                     pitch=math.radians(30.0), x_m=0.2)
    assert not cam.is_level
    depth = floor_depth(cam)
    pose = Pose2D(1.0, -2.0, 0.7)
    proj = DepthProjector(cam, stride=2).project(normalize_depth(depth, cam), pose)
    v = proj.valid
    assert v.mean() > 0.7  # the camera looks down: most pixels see floor within range (the top rows: beyond)
    assert np.abs(proj.height[v]).max() < 0.01
    # the floor seen is ahead of the camera, which sits 0.2 m in front of the base
    cx, cy = pose.x + 0.2 * math.cos(pose.yaw), pose.y + 0.2 * math.sin(pose.yaw)
    ahead = (proj.x[v] - cx) * math.cos(pose.yaw) + (proj.y[v] - cy) * math.sin(pose.yaw)
    assert ahead.min() > 1.2 / math.tan(math.radians(30.0) + cam.vfov / 2.0) - 0.05
    # a floor makes no obstacle and explores a wedge in front
    m = EpisodeMap(cam, MapConfig(depth_stride=2))
    m.integrate(normalize_depth(depth, cam), pose)
    assert not m.obstacles.any() and m.explored.sum() > 200


def test_a_pitched_camera_maps_a_wall_at_its_distance() -> None:
    cam = CameraSpec(width=80, height=60, hfov=math.radians(80.0), height_m=1.0, max_depth=6.0,
                     pitch=math.radians(15.0))
    m = EpisodeMap(cam, MapConfig(depth_stride=2))
    m.integrate(normalize_depth(floor_depth(cam, wall_x=2.5), cam), Pose2D(0.0, 0.0, 0.0))
    rc = np.argwhere(m.obstacles)
    xy = m.frame.cell_to_world(rc)
    assert len(xy) > 0
    ahead = xy[np.abs(xy[:, 1]) < 0.5, 0]  # the wall straight ahead
    assert abs(float(np.median(ahead)) - 2.5) < 0.1


def test_the_tilted_path_agrees_with_the_level_path_for_a_level_camera() -> None:
    level = CameraSpec(width=64, height=48)
    almost = CameraSpec(width=64, height=48, pitch=1e-12)  # takes the general path
    depth = np.random.default_rng(1).uniform(0.05, 0.95, size=(48, 64, 1)).astype(np.float32)
    pose = Pose2D(0.3, 0.1, 1.0)
    a = DepthProjector(level, 2).project(depth, pose)
    b = DepthProjector(almost, 2).project(depth, pose)
    assert np.allclose(a.x, b.x, atol=1e-5) and np.allclose(a.y, b.y, atol=1e-5)
    assert np.allclose(a.height, b.height, atol=1e-5) and np.array_equal(a.valid, b.valid)
    assert np.allclose(a.bearing, b.bearing, atol=0.02)


def test_registration_of_a_separate_depth_camera_into_the_rgb_image() -> None:
    depth_cam = CameraSpec(width=40, height=30, hfov=math.radians(90.0), height_m=0.5, max_depth=8.0,
                           pitch=math.radians(10.0))
    rgb_cam = CameraSpec.from_intrinsics(120, 90, 70.0, 75.0, 62.0, 40.0, height_m=0.6, x_m=0.05, max_depth=8.0)
    d = floor_depth(depth_cam, wall_x=3.0)
    reg = register_depth(d, depth_cam, rgb_cam)
    assert reg.shape == (90, 120)
    truth = floor_depth(rgb_cam, wall_x=3.0)
    ok = (reg > 0) & np.isfinite(truth)
    assert ok.mean() > 0.5
    assert np.median(np.abs(reg[ok] - truth[ok])) < 0.05
