"""Message fields <-> numpy values (semnav.ros2.messages), through both kits: rosbags' dataclasses and rclpy's
messages (where ROS 2 is installed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="semnav[ros2] not installed (rosbags)")

from semnav.ros2 import messages as m  # noqa: E402
from semnav.ros2.kit import RclpyKit, RosbagsKit  # noqa: E402


def kits() -> list[object]:
    out: list[object] = [RosbagsKit()]
    try:
        import sensor_msgs.msg  # noqa: F401

        out.append(RclpyKit())
    except ImportError:
        pass
    return out


KITS = kits()
RNG = np.random.default_rng(7)


@pytest.mark.parametrize("kit", KITS, ids=lambda k: type(k).__name__)
def test_colour_images_round_trip_in_rgb_order(kit) -> None:
    rgb = RNG.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    for enc in (None, "bgr8"):
        msg = m.image_msg(kit, rgb, 3.25, "cam", enc)
        assert msg.encoding == (enc or "rgb8")
        assert np.array_equal(m.image_rgb(msg), rgb)
    assert m.stamp_s(msg.header.stamp) == 3.25 and msg.header.frame_id == "cam"


@pytest.mark.parametrize("kit", KITS, ids=lambda k: type(k).__name__)
def test_depth_images_keep_their_units_and_values(kit) -> None:
    metres = RNG.random((4, 6)).astype(np.float32) * 5
    metres[0, 0], metres[1, 1] = np.nan, np.inf  # REP 118: no reading / beyond range
    got = m.image_depth(m.image_msg(kit, metres, 0.0, "d"))
    assert got.dtype == np.float32 and np.array_equal(got, metres, equal_nan=True)
    mm = RNG.integers(0, 9000, (4, 6)).astype(np.uint16)
    got = m.image_depth(m.image_msg(kit, mm, 0.0, "d"))
    assert got.dtype == np.uint16 and np.array_equal(got, mm)


def test_row_padding_and_big_endian_are_read() -> None:
    kit = RosbagsKit()
    mm = np.array([[1, 2, 3], [400, 500, 60000]], dtype=np.uint16)
    rows = [np.concatenate([r.astype(">u2").view(np.uint8), np.zeros(4, np.uint8)]) for r in mm]  # step 10, not 6
    msg = kit.msg("sensor_msgs/msg/Image", height=2, width=3, encoding="16UC1", is_bigendian=1, step=10,
                  data=np.concatenate(rows))
    assert np.array_equal(m.image_depth(msg), mm)


def test_unknown_encodings_and_short_data_are_one_line_errors() -> None:
    kit = RosbagsKit()
    msg = kit.msg("sensor_msgs/msg/Image", height=2, width=2, encoding="yuv422", step=4, data=np.zeros(8, np.uint8))
    with pytest.raises(m.BadMessage, match=r"image on /cam: encoding 'yuv422' is not a colour encoding") as e:
        m.image_rgb(msg, "/cam")
    assert "\n" not in str(e.value)
    with pytest.raises(m.BadMessage, match="not a depth encoding"):
        m.image_depth(m.image_msg(kit, np.zeros((2, 2, 3), np.uint8), 0, "c"), "/depth")
    short = kit.msg("sensor_msgs/msg/Image", height=4, width=4, encoding="rgb8", step=12, data=np.zeros(10, np.uint8))
    with pytest.raises(m.BadMessage, match="do not hold 4x4 rgb8"):
        m.image_rgb(short)


@pytest.mark.parametrize("kit", KITS, ids=lambda k: type(k).__name__)
def test_camera_info_odometry_twist_pose(kit) -> None:
    info = m.camera_info(m.camera_info_msg(kit, 640, 480, 600.0, 610.0, 330.5, 241.0, 1.0, "cam_optical"))
    assert (info.width, info.height, info.fx, info.fy, info.cx, info.cy) == (640, 480, 600.0, 610.0, 330.5, 241.0)
    assert not info.distorted and info.frame_id == "cam_optical"
    for yaw in (0.0, 1.0, -2.5, math.pi - 1e-9):
        o = m.odometry(m.odometry_msg(kit, 12.5, 1.5, -2.0, yaw, 0.3, -0.1))
        assert (o.t, o.x, o.y, o.frame_id) == (12.5, 1.5, -2.0, "odom")
        assert abs(math.remainder(o.yaw - yaw, 2 * math.pi)) < 1e-12
    assert m.twist(m.twist_msg(kit, 0.25, -0.5)) == (0.25, -0.5)
    p = m.pose_stamped(m.pose_stamped_msg(kit, 4.0, "odom", 1.0, 2.0, 0.5))
    assert (p.t, p.x, p.y, round(p.yaw, 12), p.frame_id) == (4.0, 1.0, 2.0, 0.5, "odom")


def test_camera_info_without_focal_length_is_refused() -> None:
    kit = RosbagsKit()
    msg = kit.msg("sensor_msgs/msg/CameraInfo", width=640, height=480)  # K all zero: an uncalibrated camera
    with pytest.raises(m.BadMessage, match="no positive focal lengths"):
        m.camera_info(msg, "/camera/info")


@pytest.mark.parametrize("kit", KITS, ids=lambda k: type(k).__name__)
def test_occupancy_grid_and_markers(kit) -> None:
    cells = np.array([[-1, 0, 100], [50, -1, 0]], dtype=np.int8)
    got, res, origin = m.grid_values(m.grid_msg(kit, cells, 0.05, (1.0, -2.0, 0.3), 2.0, "odom"))
    assert np.array_equal(got, cells) and res == pytest.approx(0.05)
    assert origin[:2] == (1.0, -2.0) and origin[2] == pytest.approx(0.3)
    marker = m.marker_msg(kit, 2.0, "odom", "frontiers", 3, m.MARKER_SPHERE, 0.25, m.p_colour(kit, 1.0), 1.0, 2.0)
    arr = m.marker_array_msg(kit, [marker])
    assert len(arr.markers) == 1 and arr.markers[0].color.g == 1.0 and arr.markers[0].color.r == 0.0
    assert m.p_colour(kit, 0.0).r == 1.0 and m.p_colour(kit, 0.0).g == 0.0


def test_rosbags_messages_serialise() -> None:
    kit = RosbagsKit()
    msg = m.image_msg(kit, np.zeros((2, 3, 3), np.uint8), 1.0, "c")
    raw = kit.typestore.serialize_cdr(msg, msg.__msgtype__)
    back = kit.typestore.deserialize_cdr(raw, msg.__msgtype__)
    assert np.array_equal(m.image_rgb(back), np.zeros((2, 3, 3), np.uint8))
    with pytest.raises(TypeError, match="no fields"):
        kit.msg("std_msgs/msg/String", data="x", colour=1)
