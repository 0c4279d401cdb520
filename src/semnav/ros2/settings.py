"""The node's settings: ``--params FILE.yaml``, ``--set KEY=VALUE``, ``--target``, ``--agent``.

One tree, the same keys in a file and on the command line::

    target: chair                      # the first search (also: /semnav/target, std_msgs/String)
    agent: {name: semnav, planner: {name: greedy}}   # the agent: a variant and its agent.* overrides
    node:                              # NodeConfig: topics, frames, publishing
      topics: {rgb: camera/color/image_raw, ...}
      rgb_mount: {x: 0.1, z: 1.2, pitch: 0.2}       # base_footprint -> camera body frame (REP 103)
    robot: {mode: goal_pose, ...}      # semnav.robot.runner.RobotConfig: command mode, sync, limits

A ROS 2 parameter file works too: the mapping under ``<node name>: ros__parameters:`` (or ``/**:``) is read
the same way, and dotted keys (``node.topics.rgb: ...``) are nested.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semnav.config import from_mapping, merge, parse_overrides, read_config_file
from semnav.errors import ConfigError
from semnav.robot.runner import RobotConfig
from semnav.robot.sensors import DepthRange, Mount


@dataclass(frozen=True)
class TopicsConfig:
    """Topic and service names (relative names resolve in the node's namespace; ``""`` turns one off).

    Inputs (sensor-data QoS, best effort: reliable publishers are accepted too): ``rgb``, ``rgb_info``,
    ``depth``, ``depth_info`` (``sensor_msgs/Image``, ``CameraInfo``), ``odom`` (``nav_msgs/Odometry``),
    ``target`` (``std_msgs/String``; reliable), and from ``semnav ros2 sim`` only ``labels`` (a ``32SC3``
    Image) and ``room_types`` (``std_msgs/String``, JSON), read when the agent uses ground-truth perception.

    Outputs: ``goal_pose`` (``geometry_msgs/PoseStamped``), ``cmd_vel`` (``geometry_msgs/Twist``),
    ``action`` (``std_msgs/String``: the discrete action's name), ``status`` (``std_msgs/String``, JSON),
    ``map`` and ``value_map`` (``nav_msgs/OccupancyGrid``), ``frontiers`` (``visualization_msgs/MarkerArray``),
    ``object_pose`` (``geometry_msgs/PoseStamped``); ``cancel_goal``: the navigation action's cancel service
    (``action_msgs/srv/CancelGoal``), called when a goal is given up.
    """

    rgb: str = "camera/color/image_raw"
    rgb_info: str = "camera/color/camera_info"
    depth: str = "camera/aligned_depth_to_color/image_raw"
    depth_info: str = "camera/aligned_depth_to_color/camera_info"
    odom: str = "odom"
    target: str = "semnav/target"
    labels: str = "semnav/sim/labels"
    room_types: str = "semnav/sim/room_types"
    goal_pose: str = "goal_pose"
    cmd_vel: str = "cmd_vel"
    action: str = "semnav/action"
    status: str = "semnav/status"
    map: str = "semnav/map"
    value_map: str = "semnav/value_map"
    frontiers: str = "semnav/frontiers"
    object_pose: str = "semnav/object_pose"
    cancel_goal: str = "navigate_to_pose/_action/cancel_goal"


@dataclass(frozen=True)
class NodeConfig:
    """The node's own settings (``node.*``).

    Attributes:
        topics: topic and service names.
        rgb_mount: base_footprint -> RGB camera body frame (x, y, z metres; roll, pitch, yaw radians; pitch
            > 0 looks down). With ``use_tf`` and tf2 installed, the transform from tf replaces it.
        depth_mount: the same for the depth camera (an aligned depth image: equal to ``rgb_mount``).
        depth_range: readings outside [min_m, max_m] metres are no reading / the far limit.
        rectified: the images are rectified (a CameraInfo with distortion is refused otherwise).
        map_every: publish the maps and frontiers every this many agent steps (>= 1).
        odom_frame: the frame outputs are published in; "" = the odometry's ``header.frame_id``.
        use_tf: look the mounts up in tf2 when ``tf2_ros`` is importable (base frame: the odometry's
            ``child_frame_id``; camera frames: the images' ``frame_id``).
        warn_period_s: the same warning is logged at most once per this many seconds.
    """

    topics: TopicsConfig = field(default_factory=TopicsConfig)
    rgb_mount: Mount = field(default_factory=Mount)
    depth_mount: Mount = field(default_factory=Mount)
    depth_range: DepthRange = field(default_factory=DepthRange)
    rectified: bool = False
    map_every: int = 1
    odom_frame: str = ""
    use_tf: bool = True
    warn_period_s: float = 5.0

    def __post_init__(self) -> None:
        if self.map_every < 1:
            raise ValueError(f"map_every must be >= 1, got {self.map_every}")
        if not self.warn_period_s >= 0.0:
            raise ValueError(f"warn_period_s must be >= 0 seconds, got {self.warn_period_s}")


@dataclass(frozen=True)
class NodeSettings:
    """Everything ``semnav ros2 run`` is given.

    Attributes:
        target: the first search's category ("" = wait for ``/semnav/target``).
        agent: the agent variant (``--agent`` / ``agent.name``).
        agent_overrides: its ``agent.*`` overrides (checked when the agent is built).
        node: the node's settings.
        robot: the robot interface's settings (command mode, time sync, speed limits).
    """

    target: str = ""
    agent: str = "semnav"
    agent_overrides: Mapping[str, Any] = field(default_factory=dict)
    node: NodeConfig = field(default_factory=NodeConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)

    def to_tree(self) -> dict[str, Any]:
        """The settings as the params-file tree (what ``semnav ros2 bench`` hands the node)."""
        from semnav.config import to_dict

        return {"target": self.target, "agent": {"name": self.agent, **dict(self.agent_overrides)},
                "node": to_dict(self.node), "robot": to_dict(self.robot)}


ROOT_KEYS = ("target", "agent", "node", "robot")


def _unwrap_ros(tree: Any, where: str) -> dict[str, Any]:
    """The mapping of a params file: a ROS 2 file's ``<node>: ros__parameters:`` unwrapped, dotted keys nested."""
    if not isinstance(tree, Mapping):
        raise ConfigError(f"{where}: expected a mapping of settings, got {type(tree).__name__}")
    if len(tree) == 1:
        (only,) = tree.values()
        if isinstance(only, Mapping) and "ros__parameters" in only:
            tree = only["ros__parameters"]
    nested: dict[str, Any] = {}
    for key, value in dict(tree).items():
        parts = str(key).split(".")
        nested = merge(nested, _nest(parts, value))
    return nested


def _nest(parts: list[str], value: Any) -> dict[str, Any]:
    out: Any = value
    for p in reversed(parts):
        out = {p: out}
    return dict(out)


def load_settings(params: str | Path | None = None, sets: list[str] | tuple[str, ...] = (), target: str | None = None,
                  agent: str | None = None) -> NodeSettings:
    """The node's settings: the params file, then ``--set`` items, then ``--target`` and ``--agent``.

    Raises:
        ConfigError: an unknown key (naming the nearest), a bad value, an unreadable file.
    """
    tree: dict[str, Any] = {}
    if params is not None:
        tree = _unwrap_ros(read_config_file(params, "--params"), f"--params {params}")
    tree = merge(tree, parse_overrides(list(sets)))
    unknown = sorted(set(tree) - set(ROOT_KEYS))
    if unknown:
        raise ConfigError(f"unknown setting {unknown[0]!r}: the node's settings are {', '.join(ROOT_KEYS)}")
    agent_tree = dict(tree.get("agent") or {})
    if not isinstance(tree.get("agent", {}), Mapping):
        raise ConfigError("agent must be a mapping: {name: VARIANT, <agent.* overrides>}")
    name = str(agent if agent is not None else agent_tree.pop("name", "semnav"))
    agent_tree.pop("name", None)
    node = from_mapping(NodeConfig, tree.get("node") or {}, "node")
    robot = from_mapping(RobotConfig, tree.get("robot") or {}, "robot")
    tgt = target if target is not None else str(tree.get("target") or "")
    settings = NodeSettings(tgt.strip(), name, agent_tree, node, robot)
    from semnav.agents import agent_config

    agent_config(settings.agent, settings.agent_overrides)  # an unknown agent or key: refused before ROS starts
    return settings


def with_robot(settings: NodeSettings, **changes: Any) -> NodeSettings:
    """``settings`` with ``robot`` fields replaced."""
    return dataclasses.replace(settings, robot=dataclasses.replace(settings.robot, **changes))


__all__ = ["NodeConfig", "NodeSettings", "TopicsConfig", "load_settings", "with_robot"]
