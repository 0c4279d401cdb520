"""The node's settings (semnav.ros2.settings): a params file (plain or ROS 2's), --set, --target, --agent."""

from __future__ import annotations

from pathlib import Path

import pytest

from semnav.errors import ConfigError
from semnav.ros2.settings import load_settings


def test_defaults() -> None:
    s = load_settings()
    assert (s.target, s.agent, s.robot.mode) == ("", "semnav", "cmd_vel")
    assert s.node.topics.goal_pose == "goal_pose" and s.node.topics.status == "semnav/status"


def test_a_ros2_params_file_with_dotted_keys(tmp_path: Path) -> None:
    p = tmp_path / "robot.yaml"
    p.write_text("semnav:\n  ros__parameters:\n    target: bed\n    robot.mode: goal_pose\n"
                 "    node.topics.rgb: /cam/color/image_raw\n    node:\n      rgb_mount: {x: 0.1, z: 1.2, pitch: 0.3}\n"
                 "    agent: {name: semnav-greedy}\n", encoding="utf-8")
    s = load_settings(p)
    assert (s.target, s.agent, s.robot.mode) == ("bed", "semnav-greedy", "goal_pose")
    assert s.node.topics.rgb == "/cam/color/image_raw" and s.node.rgb_mount.pitch == 0.3
    assert s.node.rgb_mount.z == 1.2


def test_set_and_options_win_over_the_file(tmp_path: Path) -> None:
    p = tmp_path / "p.yaml"
    p.write_text("target: bed\nrobot: {mode: goal_pose}\nagent: {planner: {name: greedy}}\n", encoding="utf-8")
    s = load_settings(p, ["robot.mode=discrete", "agent.planner.name=nearest"], target="chair", agent="semnav")
    assert (s.target, s.robot.mode, s.agent) == ("chair", "discrete", "semnav")
    assert s.agent_overrides == {"planner": {"name": "nearest"}}
    assert load_settings(None, [], None).to_tree()["agent"] == {"name": "semnav"}


@pytest.mark.parametrize(("sets", "match"), [
    (["robot.mdoe=goal_pose"], "mode"),
    (["node.topics.rbg=/x"], "rgb"),
    (["colour=1"], "unknown setting 'colour'"),
    (["robot.mode=fly"], "mode must be one of"),
    (["agent.planner.name=nope"], "nope"),
    (["node.map_every=0"], "map_every"),
])
def test_bad_settings_are_one_line_errors(sets: list[str], match: str) -> None:
    with pytest.raises(ConfigError, match=match) as e:
        load_settings(None, sets)
    assert "\n" not in str(e.value)


def test_every_node_setting_has_a_key() -> None:
    import dataclasses

    from semnav.ros2.settings import NodeConfig, TopicsConfig

    for f in dataclasses.fields(TopicsConfig):
        assert getattr(load_settings(None, [f"node.topics.{f.name}=/x/{f.name}"]).node.topics, f.name) == f"/x/{f.name}"
    values = {"rgb_mount": "node.rgb_mount.pitch=0.2", "depth_mount": "node.depth_mount.z=1.5",
              "depth_range": "node.depth_range.max_m=3.5", "rectified": "node.rectified=true", "map_every": "node.map_every=3",
              "odom_frame": "node.odom_frame=odom2", "use_tf": "node.use_tf=false", "warn_period_s": "node.warn_period_s=1"}
    for f in dataclasses.fields(NodeConfig):
        if f.name == "topics":
            continue
        got = load_settings(None, [values[f.name]]).node
        assert getattr(got, f.name) != getattr(NodeConfig(), f.name), f.name


def test_the_examples_of_docs_robot_md_load(tmp_path: Path) -> None:
    import re

    doc = (Path(__file__).resolve().parents[3] / "docs" / "robot.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```yaml\n(.*?)```", doc, re.S)
    assert len(blocks) >= 2, "the Nav2 + RealSense and the cmd_vel examples"
    modes = []
    for i, block in enumerate(blocks):
        p = tmp_path / f"example{i}.yaml"
        p.write_text(block, encoding="utf-8")
        s = load_settings(p)
        assert s.target and s.node.topics.odom.startswith("/")
        modes.append(s.robot.mode)
    assert {"goal_pose", "cmd_vel"} <= set(modes)
