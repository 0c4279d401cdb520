"""The node's logic without ROS (semnav.ros2.core.NodeCore): bad input is a throttled warning, never a crash;
an odometry gap pauses; shutdown stops the robot. Messages are rosbags dataclasses (no middleware)."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="semnav[ros2] not installed (rosbags)")

from semnav.ros2 import messages as m  # noqa: E402
from semnav.ros2.core import NodeCore, status_of  # noqa: E402
from semnav.ros2.kit import RosbagsKit  # noqa: E402
from semnav.ros2.settings import load_settings  # noqa: E402

W, H = 64, 48
KIT = RosbagsKit()


def node(*sets: str) -> NodeCore:
    return NodeCore(load_settings(None, ["node.warn_period_s=0", *sets], target="chair"), KIT)


def feed_frame(core: NodeCore, t: float, x: float = 0.0, rgb_encoding: str | None = None) -> list:
    """One synchronised frame (camera infos, rgb, 2 m of depth everywhere, labels, odometry at its stamp)."""
    outs = []
    info = m.camera_info_msg(KIT, W, H, 40.0, 40.0, W / 2, H / 2, t, "cam")
    core.on_camera_info("rgb", info)
    core.on_camera_info("depth", info)
    core.on_room_types(m.string_msg(KIT, json.dumps({"house": "h", "room_types": ["kitchen"]})))
    core.on_rgb(m.image_msg(KIT, np.full((H, W, 3), 128, np.uint8), t, "cam", rgb_encoding))
    core.on_depth(m.image_msg(KIT, np.full((H, W), 2.0, np.float32), t, "cam"))
    labels = np.stack([np.full((H, W), -1), np.zeros((H, W)), np.zeros((H, W))], axis=-1).astype(np.int32)
    core.on_labels(m.image_msg(KIT, labels, t, "cam"))
    outs += core.step(t, "labels")
    core.on_odometry(m.odometry_msg(KIT, t, x, 0.0, 0.0))
    outs += core.step(t, "odom")
    return outs


def last_status(outs: list) -> dict:
    return status_of([o for o in outs if o.key == "status"][-1].msg)


def test_no_camera_info_waits_naming_the_topics(caplog: pytest.LogCaptureFixture) -> None:
    core = node()
    core.on_odometry(m.odometry_msg(KIT, 1.0, 0.0, 0.0, 0.0))
    with caplog.at_level(logging.WARNING, "semnav.ros2"):
        outs = core.step(1.0, "odom")
        assert "camera_info" not in caplog.text  # a moment's wait is normal
        core._waiting_since = {k: v - 2.0 for k, v in core._waiting_since.items()}  # ... a lasting one is warned
        outs = core.step(1.0, "odom")
    assert [o.key for o in outs] == ["status"] and last_status(outs)["cameras"] is False
    assert "waiting for camera_info on camera/color/camera_info and camera/aligned_depth_to_color/camera_info" in caplog.text


def test_a_frame_gives_a_decision_and_the_maps() -> None:
    core = node("robot.mode=goal_pose")
    outs = feed_frame(core, 1.0)
    keys = [o.key for o in outs]
    st = last_status(outs)
    assert st["decision"]["image_stamp"] == 1.0 and st["decision"]["action"] in ("TURN_LEFT", "TURN_RIGHT")
    assert {"map", "value_map", "frontiers", "goal_pose"} <= set(keys), keys
    cells, res, _ = m.grid_values([o for o in outs if o.key == "map"][0].msg)
    assert res > 0 and (cells == 0).any() and (cells == -1).any()  # free space seen in front, unknown elsewhere


def test_an_unknown_encoding_is_a_warning_not_a_crash(caplog: pytest.LogCaptureFixture) -> None:
    core = node()
    with caplog.at_level(logging.WARNING, "semnav.ros2"):
        outs = feed_frame(core, 1.0, rgb_encoding=None)
        bad = KIT.msg("sensor_msgs/msg/Image", header=m.header(KIT, 1.2, "cam"), height=H, width=W, encoding="yuv422",
                      step=2 * W, data=np.zeros(2 * W * H, np.uint8))
        core.on_rgb(bad)
    assert "encoding 'yuv422' is not a colour encoding" in caplog.text
    assert last_status(outs)["decision"]["image_stamp"] == 1.0  # the good frame was used


def test_a_distorted_camera_is_refused_until_rectified(caplog: pytest.LogCaptureFixture) -> None:
    core = node()
    info = m.camera_info_msg(KIT, W, H, 40.0, 40.0, W / 2, H / 2, 1.0, "cam")
    info.d[:] = [0.1, -0.05, 0.0, 0.0, 0.0]
    with caplog.at_level(logging.WARNING, "semnav.ros2"):
        core.on_camera_info("rgb", info)
        core.on_camera_info("depth", info)
    assert core.runner.agent is None and "distort" in caplog.text.lower()
    rect = node("node.rectified=true")
    rect.on_camera_info("rgb", info)
    rect.on_camera_info("depth", info)
    assert rect.runner.agent is not None


def test_an_odometry_gap_pauses_with_zero_velocity_and_no_new_command(caplog: pytest.LogCaptureFixture) -> None:
    core = node("robot.mode=cmd_vel")
    feed_frame(core, 1.0)
    with caplog.at_level(logging.WARNING, "semnav.ros2"):
        outs = core.step(3.0, "timer")  # 2 s without odometry (robot.odom_timeout_s is 0.5 s)
    st = last_status(outs)
    assert st["paused"] and "odometry gap" in st["paused"]
    twists = [m.twist(o.msg) for o in outs if o.key == "cmd_vel"]
    assert all(t == (0.0, 0.0) for t in twists)
    assert not [o for o in outs if o.key in ("goal_pose", "action")]


def test_shutdown_stops_the_base_and_cancels_the_goal() -> None:
    goal = node("robot.mode=goal_pose").shutdown(5.0)
    assert [o.key for o in goal] == ["cmd_vel", "cancel_goal"] and m.twist(goal[0].msg) == (0.0, 0.0)
    vel = node("robot.mode=cmd_vel").shutdown(5.0)
    assert [o.key for o in vel] == ["cmd_vel"] and m.twist(vel[0].msg) == (0.0, 0.0)


def test_an_empty_target_cancels_the_search() -> None:
    core = node("robot.mode=goal_pose")
    feed_frame(core, 1.0)
    core.on_target(m.string_msg(KIT, ""))
    outs = feed_frame(core, 1.5, x=0.1)
    st = last_status(outs)
    assert st["target"] == "" and st["search"] == 2 and st["decision"] == {}  # no decision in the new (cancelled) search


def test_mounts_come_from_tf_when_it_has_them() -> None:
    from semnav.robot.sensors import Mount

    core = node()
    asked: list[tuple[str, str]] = []
    core.mount_lookup = lambda base, cam: (asked.append((base, cam)), Mount(0.2, 0.0, 1.1, 0.0, 0.3, 0.0))[1]
    info = m.camera_info_msg(KIT, W, H, 40.0, 40.0, W / 2, H / 2, 1.0, "cam_optical")
    core.on_camera_info("rgb", info)
    core.on_camera_info("depth", info)
    assert core.runner.agent is None  # the base frame is not known before odometry names it
    core.on_odometry(m.odometry_msg(KIT, 1.0, 0.0, 0.0, 0.0, child_frame_id="base_footprint"))
    assert asked and asked[0] == ("base_footprint", "cam_optical")
    cam = core.runner.embodiment.camera
    assert (cam.pitch, cam.height_m) == pytest.approx((0.3, 1.1))
