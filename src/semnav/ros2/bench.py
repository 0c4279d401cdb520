"""``semnav ros2 sim``, ``bench`` and ``record``: episodes of the embedded simulator driven by the node.

* ``sim``: this process is the robot (:mod:`semnav.ros2.simnode`); a node started elsewhere (``semnav ros2
  run --sim-time``, or any ROS 2 stack on the same topics) drives it.
* ``bench``: the same, and this process starts the node as a second process on the same topics, in a
  namespace of its own, with the shared-memory Fast DDS profile and a random domain unless told otherwise;
  it writes the usual run folder (:mod:`semnav.ros2.runs`).
* ``record``: the sim and the node in this process (no middleware), every message of both into a bag.

The node's settings come from the run's: the camera (height, range) and the robot (step, turn, radius,
step limit) of ``sim.*``, the agent of ``--agent`` / ``--set agent.*``, the command mode of ``--mode``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import random
import signal
import subprocess
import sys
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from semnav.errors import SemNavError
from semnav.eval.run_config import RunConfig
from semnav.outcomes.metrics import EpisodeRecord, record_of, spl
from semnav.robot.runner import RobotConfig
from semnav.robot.sensors import DepthRange, Mount
from semnav.ros2 import SHM_PROFILE
from semnav.ros2.runs import RunFolder
from semnav.ros2.settings import NodeConfig, NodeSettings
from semnav.ros2.simcore import EpisodeDriver, NodeLost, SimBridgeConfig, SimCore, TickLog
from semnav.sim.continuous import ContinuousSim, KinematicsConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseSource

log = logging.getLogger("semnav.ros2")

NODE_START_S = 120.0
"""Wall seconds the bench waits for the node to come up (imports, discovery)."""


@dataclass(frozen=True)
class Ros2Plan:
    """Episodes for the node: what ``sim``, ``bench`` and ``record`` share.

    Attributes:
        cfg: the run config (``--set``; its ``agents`` section holds the label).
        label: the agent label of the records.
        variant: the agent variant; overrides: its ``agent.*`` overrides.
        houses, source, episodes: the episodes and where their houses come from.
        mode: the command mode.
        kinematics: the continuous robot's settings.
        bridge: the sim's side of the lock-step.
    """

    cfg: RunConfig
    label: str
    variant: str
    overrides: dict[str, Any]
    houses: HouseSource
    source: dict[str, Any]
    episodes: tuple[EpisodeSpec, ...]
    mode: str
    kinematics: KinematicsConfig = dataclasses.field(default_factory=KinematicsConfig)
    bridge: SimBridgeConfig = dataclasses.field(default_factory=SimBridgeConfig)


def node_settings(plan: Ros2Plan, node: NodeConfig | None = None) -> NodeSettings:
    """The node's settings for the plan's robot: its camera mount and range, steps, radius, mode."""
    sim = plan.cfg.sim
    mount = Mount(z=sim.camera_height)
    base = node if node is not None else NodeConfig()
    ncfg = dataclasses.replace(base, rgb_mount=mount, depth_mount=mount,
                               depth_range=DepthRange(sim.min_depth, sim.max_depth))
    k = plan.kinematics
    robot = RobotConfig(mode=plan.mode, discrete_via="action", forward_step_m=sim.forward_step, turn_deg=sim.turn_deg,
                        agent_radius_m=sim.agent_radius, max_steps=sim.max_steps,
                        max_linear_mps=k.max_linear_mps, max_angular_rps=k.max_angular_rps)
    return NodeSettings("", plan.variant, dict(plan.overrides), ncfg, robot)


def episode_record(sim: ContinuousSim, spec: EpisodeSpec, label: str, tick_log: TickLog | None) -> EpisodeRecord:
    """The episode's record as ``semnav eval`` writes it (the sim's task measures), with the ROS figures."""
    extra: dict[str, Any] = {"trajectory": [[round(x, 3), round(y, 3), round(t, 4)] for x, y, t in sim.trajectory],
                             "sim_time_s": round(float(sim.time), 3)}
    if tick_log is not None:
        extra["ros2"] = {"decisions": len(tick_log.decisions), "latency_ms": [round(1000 * x, 3) for x in tick_log.latency_s],
                         "frame_cpu_ms": tick_log.frame_cpu_ms, "step_cpu_ms": tick_log.step_cpu_ms,
                         "resends": tick_log.resends,
                         "idle_frames": tick_log.idle_frames}
    return record_of(spec, label, sim.info, extra)


def run_episodes(plan: Ros2Plan, driver: EpisodeDriver, sim: ContinuousSim, folder: RunFolder | None) -> list[EpisodeRecord]:
    """Every episode of the plan through ``driver``; records into ``folder`` (an error record for a lost node)."""
    out = []
    done = folder.done if folder is not None else set()
    for i, spec in enumerate(plan.episodes):
        if spec.episode_id in done:
            continue
        try:
            tick_log = driver.run(spec)
        except NodeLost as e:
            log.error("episode %s: %s", spec.episode_id, e)
            if folder is not None:
                folder.add_error(spec, f"NodeLost: {e}")
            raise SemNavError(f"episode {spec.episode_id}: {e}") from None
        rec = episode_record(sim, spec, plan.label, tick_log)
        out.append(rec)
        if folder is not None:
            folder.add(rec, tick_log)
        log.info("episode %d/%d %s: %s, %d steps, SPL %.3f", i + 1, len(plan.episodes), spec.episode_id,
                 "success" if rec.success else "failure", rec.steps, spl(rec))
    return out


# --------------------------------------------------------------------------- the middleware
def dds_env(profile: Path | None, domain: int | None) -> dict[str, str]:
    """The environment of the bench's ROS 2 processes: the Fast DDS profile and the domain."""
    env = {"ROS_DOMAIN_ID": str(random.SystemRandom().randrange(0, 102) if domain is None else domain),
           "RMW_IMPLEMENTATION": os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")}
    if profile is not None:
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


@contextlib.contextmanager
def ros_context(env: dict[str, str]) -> Iterator[Any]:
    """rclpy initialised (in a context of its own) with ``env`` in this process's environment."""
    from semnav.ros2._require import require_rclpy

    rclpy = require_rclpy()
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    try:
        yield ctx
    finally:
        with contextlib.suppress(Exception):
            rclpy.shutdown(context=ctx)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def start_node(settings: NodeSettings, params: Path, namespace: str, env: dict[str, str], logfile: Path) -> subprocess.Popen[bytes]:
    """``semnav ros2 run --params PARAMS --sim-time --namespace NS`` as a child process (its log in ``logfile``)."""
    params.write_text(yaml.safe_dump(settings.to_tree(), sort_keys=False), encoding="utf-8")
    cmd = [sys.executable, "-m", "semnav.cli", "ros2", "run", "--params", str(params), "--sim-time",
           "--namespace", namespace]
    with open(logfile, "wb") as f:
        return subprocess.Popen(cmd, env={**os.environ, **env}, stdout=f, stderr=subprocess.STDOUT)


def stop_node(proc: subprocess.Popen[bytes], timeout_s: float = 20.0) -> int:
    """SIGINT (the node publishes zero velocity / cancels its goal), then SIGKILL after ``timeout_s``."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return int(proc.returncode)


def run_over_ros(plan: Ros2Plan, folder: RunFolder | None, env: dict[str, str], namespace: str | None,
                 spawn: bool, out_dir: Path | None = None) -> list[EpisodeRecord]:
    """Run the plan's episodes with this process as the ROS 2 robot; with ``spawn`` the node is started too."""
    from semnav.ros2.node import interruptible
    from semnav.ros2.simnode import RosTransport

    interruptible()  # a bench started from a script stops on SIGINT too (its node does), keeping its records
    settings = node_settings(plan)
    proc = None
    with ros_context(env) as ctx:
        transport = RosTransport(settings.node.topics, namespace=namespace, context=ctx)
        sim = ContinuousSim(plan.houses, plan.cfg.sim, plan.kinematics)
        try:
            if spawn:
                where = out_dir if out_dir is not None else Path.cwd()
                proc = start_node(settings, where / "node_params.yaml", namespace or "/", env, where / "node.log")
            from semnav.ros2.core import agent_needs_labels

            labels = agent_needs_labels(plan.variant, plan.overrides)
            core = SimCore(sim, transport.kit, labels=labels)
            driver = EpisodeDriver(core, transport, plan.bridge, node_exit=proc.poll if proc is not None else None)
            transport.attach(driver)
            log.info("waiting for the node on %s", namespace or "/")
            if not transport.wait_for_node(NODE_START_S, labels):
                dead = proc is not None and proc.poll() is not None
                raise SemNavError("the node never came up" + (f" (it exited; see {where / 'node.log'})" if dead else
                                                               ": is `semnav ros2 run --sim-time` running on these topics?"))
            try:
                return run_episodes(plan, driver, sim, folder)
            except SemNavError as e:
                if proc is not None and proc.poll() is not None:
                    raise SemNavError(f"{e} (the node's log: {where / 'node.log'})") from None
                raise
        finally:
            if proc is not None:
                code = stop_node(proc)
                log.info("node stopped (exit %d)", code)
            sim.close()
            transport.close()


def bench_namespace() -> str:
    """A namespace of its own for one bench (two benches on one machine never share topics)."""
    return f"/semnav_bench_{uuid.uuid4().hex[:8]}"


def default_profile(profile: str | None) -> Path | None:
    """``--dds-profile``: None (default) -> the shared-memory profile; ``""`` -> the environment's own."""
    if profile is None:
        return SHM_PROFILE
    return Path(profile) if profile else None


def labels_of(records: Sequence[EpisodeRecord]) -> list[str]:
    """The agent labels of ``records`` (in order)."""
    return list(dict.fromkeys(r.agent for r in records))


__all__ = ["NODE_START_S", "Ros2Plan", "bench_namespace", "default_profile", "dds_env", "episode_record",
           "node_settings", "ros_context", "run_episodes", "run_over_ros", "start_node", "stop_node"]
