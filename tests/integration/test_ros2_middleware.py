"""semnav over the real ROS 2 middleware (rclpy + Fast DDS on the shared-memory-only profile, a random domain and a
namespace of its own per test): QoS, the node's shutdown, and closed-loop episodes of `semnav ros2 bench` in the
three command modes (discrete equal to `semnav eval`), each checked to have opened no UDP socket."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from tests.ros2_env import children_of, require_ros, ros_env, ros_namespace, set_ros_env, udp_sockets
from tests.waiting import wait_for

require_ros()

from semnav.cli import main  # noqa: E402
from semnav.ros2 import qos  # noqa: E402
from semnav.ros2.kit import RclpyKit  # noqa: E402
from semnav.ros2.messages import twist, twist_msg  # noqa: E402

SMALL = ["--set", "sim.width=96", "--set", "sim.height=72"]


@pytest.fixture
def ros(monkeypatch: pytest.MonkeyPatch) -> Any:
    """rclpy in this process, in a context of its own, on the shared-memory profile; yields (rclpy, context)."""
    import rclpy

    domain = set_ros_env(monkeypatch)
    before = set(udp_sockets([os.getpid()]))
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain)
    yield rclpy, ctx
    opened = [s for s in udp_sockets([os.getpid()]) if s not in before]
    rclpy.shutdown(context=ctx)
    assert not opened, f"UDP sockets opened by this process's ROS 2 participant: {opened}"


def spin_until(rclpy: Any, ctx: Any, node: Any, cond: Any, what: str, hang_guard_s: float = 120.0) -> Any:
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        return wait_for(lambda: (ex.spin_once(timeout_sec=0.05), cond())[1], what, hang_guard_s=hang_guard_s)
    finally:
        ex.remove_node(node)
        ex.shutdown()


def test_udp_sockets_are_seen_where_there_are_some() -> None:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # the check itself can fail
        s.bind(("127.0.0.1", 0))
        assert any(str(os.getpid()) in x for x in udp_sockets([os.getpid()]))
    assert not udp_sockets([os.getpid()])


test_udp_sockets_are_seen_where_there_are_some = pytest.mark.network(test_udp_sockets_are_seen_where_there_are_some)


def test_sensor_qos_takes_reliable_and_best_effort_publishers(ros: Any) -> None:
    rclpy, ctx = ros
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    kit, ns = RclpyKit(), ros_namespace()
    node = rclpy.create_node("qos_test", namespace=ns, context=ctx)
    got: list[float] = []
    node.create_subscription(kit.cls("geometry_msgs/msg/Twist"), "sensor", lambda msg: got.append(twist(msg)[0]),
                             qos.sensor_qos())
    pubs = {v: node.create_publisher(kit.cls("geometry_msgs/msg/Twist"), "sensor", QoSProfile(depth=5, reliability=r))
            for v, r in ((1.0, ReliabilityPolicy.RELIABLE), (2.0, ReliabilityPolicy.BEST_EFFORT))}

    def both() -> bool:
        for v, p in pubs.items():
            p.publish(twist_msg(kit, v, 0.0))
        return {1.0, 2.0} <= set(got)

    spin_until(rclpy, ctx, node, both, "a message from each publisher")
    node.destroy_node()


@pytest.mark.subprocess
@pytest.mark.parametrize("mode", ["cmd_vel", "goal_pose"])
def test_the_node_stops_the_robot_when_it_is_stopped(ros: Any, mode: str) -> None:
    rclpy, ctx = ros
    from action_msgs.srv import CancelGoal

    kit, ns = RclpyKit(), ros_namespace()
    node = rclpy.create_node("robot", namespace=ns, context=ctx)
    twists: list[tuple[float, float]] = []
    cancels: list[int] = []
    node.create_subscription(kit.cls("geometry_msgs/msg/Twist"), "cmd_vel",
                                   lambda msg: twists.append(twist(msg)), qos.command_qos())

    def cancel(req: Any, resp: Any) -> Any:
        cancels.append(1)
        return resp

    node.create_service(CancelGoal, "navigate_to_pose/_action/cancel_goal", cancel)
    statuses: list[str] = []
    node.create_subscription(kit.cls("std_msgs/msg/String"), "semnav/status", lambda msg: statuses.append(msg.data),
                             qos.command_qos())
    # started with SIGINT ignored, as a background job of a script is: the node must still stop on it
    proc = subprocess.Popen([sys.executable, "-m", "semnav.cli", "ros2", "run", "--target", "chair", "--mode", mode,
                             "--namespace", ns], env=ros_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        def peers() -> dict[str, Any]:
            return json.loads(statuses[-1]).get("peers", {}) if statuses else {}

        spin_until(rclpy, ctx, node, lambda: peers().get("cmd_vel", 0) > 0 and
                   (mode != "goal_pose" or peers().get("cancel_goal")), "the node seeing this robot")
        assert not udp_sockets([proc.pid]), "the node opened UDP sockets"
        proc.send_signal(signal.SIGINT)
        spin_until(rclpy, ctx, node, lambda: proc.poll() is not None or ((0.0, 0.0) in twists and
                                                                        (mode != "goal_pose" or cancels)), "the node's exit")
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0, out.decode()
        spin_until(rclpy, ctx, node, lambda: (0.0, 0.0) in twists and (mode != "goal_pose" or cancels),
                   "zero velocity" + (" and the goal cancelled" if mode == "goal_pose" else "") + ": " + out.decode()[-3000:],
                   hang_guard_s=10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        node.destroy_node()


def bench(tmp_path: Path, mode: str, steps: int) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """One `semnav ros2 bench` episode in ``mode`` (a child process that starts the node as its own child), checking
    every ROS 2 process of it for UDP sockets while it runs; its records and ros2.json."""
    out = tmp_path / f"bench-{mode}"
    env = ros_env()
    cmd = [sys.executable, "-m", "semnav.cli", "ros2", "bench", "--episodes", "1", "--mode", mode, "--out", str(out),
           "--domain-id", env["ROS_DOMAIN_ID"], "--set", f"sim.max_steps={steps}", *SMALL]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    seen_pids: set[int] = set()
    udp: list[str] = []

    def finished() -> bool:
        pids = [proc.pid, *children_of(proc.pid)]
        seen_pids.update(pids)
        udp.extend(udp_sockets(pids))
        return proc.poll() is not None

    wait_for(finished, f"the {mode} bench to finish", poll_s=0.2)
    log = proc.stdout.read().decode() if proc.stdout else ""
    assert proc.returncode == 0, log[-3000:]
    assert len(seen_pids) >= 2, "the node's process was never seen"
    assert not udp, f"UDP sockets: {udp}"
    rows = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    return rows, json.loads((out / "ros2.json").read_text())


@pytest.mark.subprocess
@pytest.mark.egl
@pytest.mark.slow
def test_discrete_over_ros2_is_semnav_eval(tmp_path: Path) -> None:
    rows, figures = bench(tmp_path, "discrete", 30)
    assert main(["eval", "--episodes", "1", "--out", str(tmp_path / "eval"), "--quiet", "--set", "sim.max_steps=30",
                 *SMALL]) == 0
    ev = [json.loads(x) for x in (tmp_path / "eval" / "episodes.jsonl").read_text().splitlines()]
    assert rows[0]["extra"]["trajectory"] == ev[0]["extra"]["trajectory"]
    for key in ("success", "steps", "spl", "path_length", "distance_to_goal"):
        assert rows[0][key] == ev[0][key], key
    assert figures["decisions"] == rows[0]["steps"] and figures["latency_ms"]["n"] > 0


@pytest.mark.subprocess
@pytest.mark.egl
@pytest.mark.slow
@pytest.mark.parametrize("mode", ["goal_pose", "cmd_vel"])
def test_continuous_modes_drive_the_robot_over_ros2(tmp_path: Path, mode: str) -> None:
    rows, figures = bench(tmp_path, mode, 12)
    row = rows[0]
    assert "error" not in row and row["steps"] >= 1 and figures["decisions"] == row["steps"]
    assert row["path_length"] > 0.0 or row["extra"]["trajectory"][0] != row["extra"]["trajectory"][-1]
