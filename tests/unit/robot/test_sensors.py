"""Sensor conventions of semnav.robot: CameraInfo intrinsics, mounts, REP 118 depth, refusals in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.datatypes import Pose2D
from semnav.mapping import EpisodeMap, MapConfig
from semnav.mapping.projection import DepthProjector, camera_points, normalize_depth
from semnav.robot.sensors import (
    CameraInfo,
    DepthRange,
    Mount,
    RobotInputError,
    camera_spec,
    decode_depth,
    decode_rgb,
    image_from_buffer,
    normalize_depth_m,
)

K = (400.0, 0.0, 150.0, 0.0, 300.0, 70.0, 0.0, 0.0, 1.0)  # fx 400, fy 300, cx 150 (of 320), cy 70 (of 240)


def test_a_non_square_k_with_an_off_centre_principal_point_lifts_a_known_point() -> None:
    cam = camera_spec(CameraInfo(320, 240, K), Mount(z=1.0), DepthRange(0.1, 10.0))
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (400.0, 300.0, 150.0, 70.0)
    # a point 3 m ahead, 0.5 m to the left, 0.2 m above the camera: optical (X, Y, Z) = (-0.5, -0.2, 3)
    u = 400.0 * -0.5 / 3.0 + 150.0 - 0.5
    v = 300.0 * -0.2 / 3.0 + 70.0 - 0.5
    fwd, left, up = camera_points(cam, np.array([u]), np.array([v]), np.array([3.0]))
    assert np.allclose([fwd[0], left[0], up[0]], [3.0, 0.5, 0.2])
    # the same pixel through the depth projector (stride 1), from a pose turned 90 degrees left
    depth = np.zeros((240, 320), dtype=np.float32)
    ui, vi = int(round(u)), int(round(v))
    depth[vi, ui] = 3.0
    proj = DepthProjector(cam, stride=1).project(normalize_depth(depth, cam), Pose2D(1.0, 2.0, math.pi / 2))
    x0 = (ui + 0.5 - 150.0) / 400.0 * 3.0
    y0 = (vi + 0.5 - 70.0) / 300.0 * 3.0
    assert proj.valid[vi, ui] and proj.valid.sum() == 1
    assert np.allclose([proj.x[vi, ui], proj.y[vi, ui], proj.height[vi, ui]], [1.0 + x0, 2.0 + 3.0, 1.0 - y0], atol=1e-5)


def test_a_distorted_camera_is_refused_in_one_line_unless_rectified() -> None:
    info = CameraInfo(320, 240, K, d=(0.1, -0.05, 0.0, 0.0, 0.0), distortion_model="plumb_bob",
                      p=(410.0, 0.0, 160.0, 0.0, 0.0, 310.0, 120.0, 0.0, 0.0, 0.0, 1.0, 0.0))
    with pytest.raises(RobotInputError) as e:
        camera_spec(info, Mount(), name="rgb")
    msg = str(e.value)
    assert "\n" not in msg and "rgb camera_info has plumb_bob distortion" in msg and "rectified" in msg
    cam = camera_spec(info, Mount(), rectified=True)  # the rectified image's intrinsics are P's
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (410.0, 310.0, 160.0, 120.0)
    assert camera_spec(CameraInfo(320, 240, K, d=(0.0,) * 5), Mount()).fx == 400.0  # zero D: not distorted
    with pytest.raises(RobotInputError, match="no focal length"):
        camera_spec(CameraInfo(320, 240, (0.0,) * 9), Mount())


def test_uint16_millimetres_and_float_metres_give_the_same_map() -> None:
    cam = camera_spec(CameraInfo(64, 48, (50.0, 0.0, 32.0, 0.0, 50.0, 24.0, 0.0, 0.0, 1.0)), Mount(z=0.88))
    rng = np.random.default_rng(0)
    mm = rng.integers(300, 6000, size=(48, 64)).astype(np.uint16)
    mm[rng.random((48, 64)) < 0.1] = 0  # no return
    metres = mm.astype(np.float32) / np.float32(1000.0)
    metres[mm == 0] = np.nan  # a float driver's "no return"
    a, b = decode_depth(mm, "16UC1"), decode_depth(metres, "32FC1")
    assert np.array_equal(a, b) and a.dtype == np.float32 and (a[mm == 0] == 0).all()
    maps = []
    for d in (a, b):
        m = EpisodeMap(cam, MapConfig(depth_stride=2))
        m.integrate(normalize_depth_m(d, cam), Pose2D(0.0, 0.0, 0.3))
        maps.append(m)
    assert np.array_equal(maps[0].obstacles, maps[1].obstacles) and np.array_equal(maps[0].explored, maps[1].explored)
    assert maps[0].obstacles.any() and maps[0].explored.any()


def test_depth_range_and_rep118_values() -> None:
    d = np.array([[0.0, np.nan, -np.inf, np.inf, 0.3, 2.0]], dtype=np.float32)
    m = decode_depth(d, "32FC1", DepthRange(0.5, 5.0))
    assert m[0, :3].tolist() == [0.0, 0.0, 0.0] and m[0, 3] == np.inf and m[0, 4] == 0.0 and m[0, 5] == 2.0
    cam = camera_spec(CameraInfo(6, 1, (3.0, 0.0, 3.0, 0.0, 3.0, 0.5, 0.0, 0.0, 1.0)), Mount(), DepthRange(0.5, 5.0))
    n = normalize_depth_m(m, cam)[0, :, 0]
    assert n[:3].tolist() == [0.0, 0.0, 0.0] and n[3] == 1.0 and n[4] == 0.0  # beyond range reads max range
    assert n[5] == np.float32((2.0 - 0.5) / 4.5)


@pytest.mark.parametrize(("array", "encoding", "fragment"), [
    (np.zeros((4, 4, 3), np.uint8), "bgr8", "is not REP 118 depth"),
    (np.zeros((4, 4), np.float32), "16UC1", "holds float32"),
])
def test_bad_depth_is_one_clear_line(array: np.ndarray, encoding: str, fragment: str) -> None:
    with pytest.raises(RobotInputError, match=fragment) as e:
        decode_depth(array, encoding)
    assert "\n" not in str(e.value)


def test_rgb_encodings_and_buffers() -> None:
    bgr = np.zeros((2, 3, 3), np.uint8)
    bgr[..., 0] = 200  # blue
    assert decode_rgb(bgr, "bgr8")[0, 0].tolist() == [0, 0, 200]
    with pytest.raises(RobotInputError, match="yuv422"):
        decode_rgb(bgr, "yuv422")
    depth = np.arange(6, dtype=np.uint16).reshape(2, 3)
    padded = np.zeros((2, 4), np.uint16)
    padded[:, :3] = depth
    assert np.array_equal(image_from_buffer(padded.tobytes(), 2, 3, 8, "16UC1"), depth)
    big = depth.astype(">u2").tobytes()
    assert np.array_equal(image_from_buffer(big, 2, 3, 6, "16UC1", is_bigendian=True), depth)


def test_mount_from_an_optical_frame_transform() -> None:
    # base -> optical frame of a camera pitched 20 degrees down and turned 10 degrees left
    from semnav.camera import OPTICAL_TO_BODY, rpy_matrix

    r = rpy_matrix(0.0, math.radians(20.0), math.radians(10.0)) @ OPTICAL_TO_BODY
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    q = ((r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w), w)
    m = Mount.from_optical(0.2, 0.0, 1.1, *q)
    assert math.isclose(m.pitch, math.radians(20.0), abs_tol=1e-9) and math.isclose(m.yaw, math.radians(10.0), abs_tol=1e-9)
    assert abs(m.roll) < 1e-9 and (m.x, m.z) == (0.2, 1.1)
