"""Bags without ROS (the pure-Python ``rosbags`` package): ``semnav ros2 record`` and ``semnav ros2 replay``.

* :class:`BagWriter` writes messages of a :class:`~semnav.ros2.kit.RosbagsKit` to a rosbag2 folder
  (sqlite3, CDR), stamped with sim time.
* :class:`DirectTransport` runs the sim and the node in this process, lock-step, with no middleware: every
  message of either side is written to the bag as it passes. ``record`` uses it: the bag holds the sim's
  topics *and* the node's live decisions (its commands, status, maps).
* :func:`replay` feeds a bag's sensor topics (any robot's, by topic name) to the node open-loop, in stamp
  order, and returns what the node decided; the record's settings travel in the bag folder
  (:data:`PARAMS_FILE`), so a replay of a recorded episode makes the same map and the same decisions.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semnav.errors import SemNavError
from semnav.ros2._require import require_rosbags
from semnav.ros2.core import NodeCore, Out
from semnav.ros2.kit import RosbagsKit
from semnav.ros2.settings import TopicsConfig
from semnav.ros2.simcore import EpisodeDriver

log = logging.getLogger("semnav.ros2")

PARAMS_FILE = "semnav_params.yaml"
"""The node's settings of a recorded bag, beside its ``metadata.yaml`` (read by ``replay`` unless ``--params``)."""

NODE_INPUTS = ("rgb", "depth", "rgb_info", "depth_info", "odom", "target", "labels", "room_types")
"""The node's input keys (:class:`~semnav.ros2.settings.TopicsConfig` fields) a bag is read for."""


def absolute(topic: str) -> str:
    """A topic name as a bag stores it (``camera/color/image_raw`` -> ``/camera/color/image_raw``)."""
    return topic if topic.startswith("/") else "/" + topic


class BagWriter:
    """A rosbag2 bag being written (a folder that must not exist yet).

    Args:
        path: the bag folder.
        kit: the kit the messages were built with (its typestore serialises them).
    """

    def __init__(self, path: Path, kit: RosbagsKit) -> None:
        rosbag2 = require_rosbags()
        self.path = Path(path)
        if self.path.exists():
            raise SemNavError(f"{self.path} exists: a bag is written into a new folder (remove it or choose another --out)")
        self.kit = kit
        self.writer = rosbag2.Writer(self.path, version=9)
        self.writer.open()
        self.connections: dict[str, Any] = {}

    def write(self, topic: str, msg: Any, t_ns: int) -> None:
        """Write ``msg`` on ``topic`` at ``t_ns`` nanoseconds."""
        name = absolute(topic)
        typename = msg.__msgtype__
        conn = self.connections.get(name)
        if conn is None:
            conn = self.writer.add_connection(name, typename, typestore=self.kit.typestore)
            self.connections[name] = conn
        self.writer.write(conn, t_ns, self.kit.typestore.serialize_cdr(msg, typename))

    def close(self) -> None:
        """Finish the bag (writes ``metadata.yaml``)."""
        self.writer.close()


class DirectTransport:
    """The sim's :class:`~semnav.ros2.simcore.Transport` to a :class:`NodeCore` in this process (see the module
    docstring); every message goes into ``bag`` when one is given."""

    def __init__(self, node: NodeCore, topics: TopicsConfig, bag: BagWriter | None = None) -> None:
        self.node = node
        self.topics = topics
        self.bag = bag
        self.driver: EpisodeDriver | None = None
        self.now = 0.0
        core = node
        self.handlers: dict[str, Callable[[Any], None]] = {
            "rgb": core.on_rgb, "depth": core.on_depth, "odom": core.on_odometry, "target": core.on_target,
            "rgb_info": lambda msg: core.on_camera_info("rgb", msg),
            "depth_info": lambda msg: core.on_camera_info("depth", msg),
            "labels": core.on_labels, "room_types": core.on_room_types,
        }

    def attach(self, driver: EpisodeDriver) -> None:
        """The driver the node's outputs go to."""
        self.driver = driver

    def _record(self, key: str, msg: Any) -> None:
        if self.bag is not None and msg is not None:
            topic = "/clock" if key == "clock" else getattr(self.topics, key)
            self.bag.write(topic, msg, int(round(self.now * 1e9)))

    def send(self, outs: list[Out]) -> None:
        for o in outs:
            if o.key == "clock":
                self.now = float(o.msg.clock.sec) + 1e-9 * float(o.msg.clock.nanosec)
            self._record(o.key, o.msg)
            handler = self.handlers.get(o.key)
            if handler is None or (o.key in ("labels", "room_types") and not self.node.needs_labels):
                continue
            handler(o.msg)
            self.deliver(self.node.step(max(self.now, self.node.latest_stamp), o.key))

    def deliver(self, outs: list[Out]) -> None:
        """The node's outputs: into the bag, and to the driver."""
        assert self.driver is not None
        for o in outs:
            self._record(o.key, o.msg)
            if o.key == "status":
                self.driver.on_status(o.msg)
            elif o.key in ("cmd_vel", "goal_pose", "action"):
                self.driver.on_command(o.key, o.msg)
            elif o.key == "cancel_goal":
                self.driver.on_cancel()

    def wait(self, done: Callable[[], bool], timeout_s: float) -> bool:
        if not done():  # everything was delivered synchronously: only the node's periodic status can still come
            self.deliver(self.node.heartbeat(max(self.now, self.node.latest_stamp)))
        return done()


# --------------------------------------------------------------------------- replay
@dataclass
class ReplayResult:
    """What the node decided on a bag, open loop.

    Attributes:
        decisions: one ``{"t", "action", "mode", "reason"}`` per agent decision (stamp of its image).
        commands: one ``{"t", "topic", ...}`` per command published (goal poses x, y, yaw; twists v, w;
            actions).
        maps: the last map published (``(cells, resolution, origin)``), or None.
        frames: the map-view frames drawn (for the video), when asked for.
        messages: messages read per topic.
    """

    decisions: list[dict[str, Any]] = field(default_factory=list)
    commands: list[dict[str, Any]] = field(default_factory=list)
    maps: Any = None
    frames: list[Any] = field(default_factory=list)
    messages: dict[str, int] = field(default_factory=dict)


def bag_messages(path: Path, topics: Mapping[str, str]) -> Iterator[tuple[str, int, Any]]:
    """``(key, t_ns, message)`` of the bag's messages on ``topics`` (key -> topic name), in time order.

    Raises:
        SemNavError: not a bag, or a bag with none of the sensor topics (naming the topics it has).
    """
    require_rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        reader = AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_KILTED))
        reader.open()
    except Exception as e:  # rosbags raises its own errors for a folder that is not a bag
        raise SemNavError(f"{path}: not a readable rosbag2 / ROS 1 bag ({type(e).__name__}: {e})") from None
    try:
        by_topic = {absolute(t): key for key, t in topics.items() if t}
        have = {c.topic for c in reader.connections}
        needed = [absolute(topics[k]) for k in ("rgb", "depth", "odom") if topics.get(k)]
        missing = [t for t in needed if t not in have]
        if missing:
            raise SemNavError(f"{path}: no messages on {', '.join(missing)}; the bag has {', '.join(sorted(have))} "
                              "(name the topics with --rgb / --depth / --rgb-info / --depth-info / --odom)")
        conns = [c for c in reader.connections if c.topic in by_topic]
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield by_topic[conn.topic], int(t_ns), reader.deserialize(raw, conn.msgtype)
    finally:
        reader.close()


def replay(path: Path, node: NodeCore, topics: Mapping[str, str], on_view: Callable[[NodeCore, float], Any] | None = None,
           use_bag_target: bool = True) -> ReplayResult:
    """Run ``node`` open-loop on the bag's messages (see the module docstring).

    Args:
        path: the bag.
        node: the node (its settings: the agent, the command mode).
        topics: input key -> topic name in the bag.
        on_view: called after each decision (a video frame of the maps), its results kept in ``frames``.
        use_bag_target: take searches from the bag's target topic (a recorded sim episode's) as well.
    """
    from semnav.ros2 import messages as m
    from semnav.ros2.core import status_of

    res = ReplayResult()
    handlers: dict[str, Callable[[Any], None]] = {
        "rgb": node.on_rgb, "depth": node.on_depth, "odom": node.on_odometry,
        "rgb_info": lambda msg: node.on_camera_info("rgb", msg), "depth_info": lambda msg: node.on_camera_info("depth", msg),
        "labels": node.on_labels, "room_types": node.on_room_types,
    }
    if use_bag_target:
        handlers["target"] = node.on_target
    for key, t_ns, msg in bag_messages(path, topics):
        res.messages[key] = res.messages.get(key, 0) + 1
        handler = handlers.get(key)
        if handler is None:
            continue
        handler(msg)
        t = t_ns * 1e-9
        for o in node.step(max(t, node.latest_stamp), key):
            if o.key == "status":
                st = status_of(o.msg)
                d = st.get("decision") or {}
                if d and (not res.decisions or res.decisions[-1]["t"] != d.get("image_stamp")):
                    res.decisions.append({"t": d.get("image_stamp"), "action": d.get("action"),
                                          "mode": st.get("agent_mode"), "reason": st.get("reason")})
                    if on_view is not None:
                        res.frames.append(on_view(node, t))
            elif o.key == "goal_pose":
                p = m.pose_stamped(o.msg)
                res.commands.append({"t": p.t, "topic": "goal_pose", "x": p.x, "y": p.y, "yaw": p.yaw})
            elif o.key == "action":
                res.commands.append({"t": t, "topic": "action", "action": str(o.msg.data)})
            elif o.key == "cmd_vel":
                v, w = m.twist(o.msg)
                res.commands.append({"t": t, "topic": "cmd_vel", "v": v, "w": w})
            elif o.key == "map":
                res.maps = m.grid_values(o.msg)
    return res


def recorded(path: Path, topic: str) -> list[tuple[int, Any]]:
    """Every ``(t_ns, message)`` of one topic of a bag (e.g. the live run's ``/semnav/action``)."""
    return [(t, msg) for _, t, msg in _all(path, topic)]


def _all(path: Path, topic: str) -> Iterator[tuple[str, int, Any]]:
    require_rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections if c.topic == absolute(topic)]
        for conn, t_ns, raw in reader.messages(connections=conns):
            yield topic, int(t_ns), reader.deserialize(raw, conn.msgtype)



# --------------------------------------------------------------------------- record
def record_episodes(plan: Any, path: Path) -> list[Any]:
    """``semnav ros2 record``: the plan's episodes with the sim and the node in this process (lock-step, no
    middleware), every message of both written to the bag at ``path``; the node's settings beside it
    (:data:`PARAMS_FILE`). Returns the episodes' records."""
    import yaml

    from semnav.ros2.bench import node_settings, run_episodes
    from semnav.ros2.simcore import SimCore
    from semnav.sim.continuous import ContinuousSim

    kit = RosbagsKit()
    settings = node_settings(plan)
    node = NodeCore(settings, kit)
    bag = BagWriter(Path(path), kit)
    sim = ContinuousSim(plan.houses, plan.cfg.sim, plan.kinematics)
    try:
        transport = DirectTransport(node, settings.node.topics, bag)
        driver = EpisodeDriver(SimCore(sim, kit, labels=node.needs_labels), transport, plan.bridge)
        transport.attach(driver)
        records = run_episodes(plan, driver, sim, None)
    finally:
        sim.close()
        node.close()
        bag.close()
    (Path(path) / PARAMS_FILE).write_text(yaml.safe_dump(settings.to_tree(), sort_keys=False), encoding="utf-8")
    return records


__all__ = ["NODE_INPUTS", "PARAMS_FILE", "BagWriter", "DirectTransport", "ReplayResult", "absolute", "bag_messages",
           "record_episodes", "recorded", "replay"]
