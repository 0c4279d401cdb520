"""The closed loop in-process, no ROS: the continuous simulator, the robot interface and an agent.

:func:`run_robot_episode` runs one episode as a robot would: the simulator
(:class:`~semnav.sim.continuous.ContinuousSim`) publishes odometry every control tick and renders a
frame when the interface wants one (:meth:`~semnav.robot.runner.RobotRunner.frame_wanted`: a camera
running all the time would only give frames the interface drops); the interface
(:class:`~semnav.robot.runner.RobotRunner`) turns them into the agent's observations and the agent's
decisions into the commands of its mode, which the simulator executes with continuous kinematics. Time
is simulated (lock-step: results do not depend on the machine's load).

The record is :func:`~semnav.eval.runner.run_episode`'s: the simulator's task measures (success where
the robot stands when the agent says STOP, SPL on the distance driven) and the step measures of
:mod:`semnav.measures.steps`, plus ``robot_mode``, ``sim_time_s`` and the trajectory at each decision.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from semnav.config import from_mapping
from semnav.datatypes import Action
from semnav.eval.records import to_jsonable
from semnav.eval.run_config import RunConfig
from semnav.eval.runner import episode_seed, run_episode, seed_episode
from semnav.measures.base import EpisodeStart, MeasureSet, StepFacts
from semnav.measures.steps import RecordedUsage, step_measures
from semnav.outcomes.metrics import EpisodeRecord, record_of, spl
from semnav.robot.commands import Command
from semnav.robot.runner import RobotConfig, RobotRunner
from semnav.robot.timing import Odometry
from semnav.sim.continuous import ContinuousSim, KinematicsConfig
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseSource

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RobotBenchConfig:
    """The settings of ``semnav bench robot`` beyond eval's: ``--set robot.<key>`` and ``--set kinematics.<key>``.

    Attributes:
        robot: the robot interface (its ``mode`` is also ``--mode``).
        kinematics: the simulated robot's continuous kinematics.
        max_time_s: simulated seconds an episode may last (0: ``max_steps`` times ``robot.decision_timeout_s``).
    """

    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    kinematics: KinematicsConfig = dataclasses.field(default_factory=KinematicsConfig)
    max_time_s: float = 0.0

    @classmethod
    def from_overrides(cls, overrides: Mapping[str, Any]) -> RobotBenchConfig:
        """From nested overrides (``{"robot": {"mode": "cmd_vel"}}``); ConfigError names a bad key."""
        return from_mapping(cls, overrides)


def _send(sim: ContinuousSim, command: Command) -> None:
    """Execute one command on the simulated robot."""
    if command.cancel:
        sim.cancel_goal()
    if command.goal is not None and command.new:
        sim.set_goal(command.goal.x, command.goal.y, command.goal.yaw)
    if command.twist is not None:
        sim.set_twist(command.twist.linear_x, command.twist.angular_z)
    elif command.action is not None and command.new and command.twist is None and command.goal is None:
        sim.apply_discrete(command.action)  # discrete_via=action: the robot executes it


def run_robot_episode(sim: ContinuousSim, runner: RobotRunner, spec: EpisodeSpec, agent_name: str,
                      max_time_s: float = 0.0, seed: int | None = None) -> EpisodeRecord:
    """Run one episode through the robot interface (see the module docstring) and return its record.

    Args:
        sim: the continuous simulator (its camera is the interface's, aligned RGB-D).
        runner: the interface with its agent (cameras set here from the simulator's).
        spec: the episode.
        agent_name: written into the record.
        max_time_s: the simulated seconds it may last (0: ``max_steps`` times the decision timeout).
        seed: seeds the global generators and the agent as :func:`~semnav.eval.runner.run_episode` does
            (``episode_seed(run_seed, agent_name, episode_id)`` gives eval's).
    """
    t_start = time.perf_counter()
    cpu0 = time.process_time()
    sim.reset(spec)
    runner.set_cameras(sim.camera)
    if seed is not None and runner.agent is not None:
        seed_episode(runner.agent, seed)
    runner.set_target(spec.object_category)
    dt = 1.0 / sim.kinematics.control_hz
    limit = max_time_s or sim.config.max_steps * runner.config.decision_timeout_s
    measures = MeasureSet([*step_measures(sim.camera.max_depth), RecordedUsage()])
    measures.reset(EpisodeStart(spec))
    first = sim.sense()
    measures.update(StepFacts(0, sim.pose, labels=first.labels))
    now, last = 0.0, None
    decisions: list[list[float]] = []
    frame = first
    while now <= limit:
        p = sim.pose
        v, w = sim.velocity
        runner.add_odometry(Odometry(now, p.x, p.y, p.yaw, v, w))
        if runner.frame_wanted(now):
            frame = frame if frame.stamp == now else sim.sense()
            runner.add_rgb(now, frame.rgb, frame.labels)
            runner.add_depth(now, frame.depth_m)
        st = runner.step(now)
        if st.acted:
            assert st.action is not None and st.record is not None
            if last is not None:
                measures.update(sim.end_step(*last))
            last = (st.action, st.record)
            decisions.append([round(p.x, 3), round(p.y, 3), round(p.yaw, 4)])
            if st.action == Action.STOP or runner.status.stopped:
                sim.stop()
                measures.update(sim.end_step(*last))
                break
        _send(sim, st.command)
        sim.advance(dt)
        now = round(now + dt, 9)
    extra = measures.result()
    facts = runner.agent.episode_facts() if runner.agent is not None else {}
    if facts.get("confusions_reported"):
        extra["confusions_reported"] = sorted(int(i) for i in facts["confusions_reported"])
    if seed is not None:
        extra["seed"] = seed
    extra["trajectory"] = decisions
    extra["robot_mode"] = runner.config.mode
    extra["sim_time_s"] = round(now, 3)
    extra["cpu_s"] = round(time.process_time() - cpu0, 3)
    extra["wall_s"] = round(time.perf_counter() - t_start, 3)
    if not math.isfinite(now) or now > limit:
        log.info("episode %s: simulated time limit %.0f s reached", spec.episode_id, limit)
    return record_of(spec, agent_name, sim.info, to_jsonable(extra))


def robot_config_for(sim_config: SimConfig, robot: RobotConfig, mode: str) -> RobotConfig:
    """``robot`` in ``mode`` with the simulator's robot (step, turn, radius, max steps: one owner, the sim)."""
    return dataclasses.replace(robot, mode=mode, forward_step_m=sim_config.forward_step, turn_deg=sim_config.turn_deg,
                               agent_radius_m=sim_config.agent_radius, max_steps=sim_config.max_steps)


BENCH_MODES = ("eval", "discrete", "cmd_vel", "goal_pose")
"""What :func:`bench_robot` runs: ``eval`` (the discrete env, :func:`~semnav.eval.runner.run_episode`) and the
robot interface's three modes in-process."""


def _episode_runner(mode: str, houses: HouseSource, run_config: RunConfig, bench: RobotBenchConfig,
                    agent: str) -> tuple[Callable[[EpisodeSpec, int], EpisodeRecord], Callable[[], None]]:
    """(run one episode with a seed, release) for one mode of :func:`bench_robot`."""
    from semnav.agents import make_agent
    from semnav.sim.env import ObjectNavEnv

    sim_cfg = run_config.sim
    if mode == "eval":
        env = ObjectNavEnv(houses, sim_cfg)
        a = make_agent(agent, run_config.embodiment, run_config.agent)
        return (lambda spec, seed: run_episode(env, a, spec, agent, seed=seed)), env.close
    sim = ContinuousSim(houses, sim_cfg, bench.kinematics)
    runner = RobotRunner.for_agent(agent, run_config.agent, robot_config_for(sim_cfg, bench.robot, mode))
    return (lambda spec, seed: run_robot_episode(sim, runner, spec, agent, bench.max_time_s, seed)), sim.close


def bench_robot(houses: HouseSource, specs: Sequence[EpisodeSpec], run_config: RunConfig, bench: RobotBenchConfig,
                agent: str = "semnav", modes: Sequence[str] = BENCH_MODES, run_seed: int = 0) -> Iterator[dict[str, Any]]:
    """Run ``specs`` in each of ``modes`` and yield one row per episode, then one summary row per mode.

    Every mode runs the same episodes with eval's per-episode seeds (``episode_seed(run_seed, agent, id)``);
    ``eval`` is :func:`~semnav.eval.runner.run_episode` on :class:`~semnav.sim.env.ObjectNavEnv`, the
    others :func:`run_robot_episode` on :class:`~semnav.sim.continuous.ContinuousSim`. CPU time is this
    process's (``time.process_time``), rendering included.
    """
    for mode in modes:
        if mode not in BENCH_MODES:
            raise ValueError(f"mode must be one of {', '.join(BENCH_MODES)}, got {mode!r}")
        recs, cpu = [], []
        run, close = _episode_runner(mode, houses, run_config, bench, agent)
        try:
            for spec in specs:
                t0 = time.process_time()
                rec = run(spec, episode_seed(run_seed, agent, spec.episode_id))
                cpu.append(time.process_time() - t0)
                recs.append(rec)
                yield {"mode": mode, "episode_id": spec.episode_id, "house_id": spec.house_id,
                       "target": spec.object_category, "success": rec.success, "spl": round(spl(rec), 4),
                       "steps": rec.steps, "path_length_m": round(rec.path_length, 3), "collisions": rec.collisions,
                       "sim_time_s": (rec.extra or {}).get("sim_time_s"), "cpu_s": round(cpu[-1], 3)}
        finally:
            close()
        n = max(1, len(recs))
        yield {"mode": mode, "summary": True, "episodes": len(recs), "sr": round(sum(r.success for r in recs) / n, 4),
               "spl": round(sum(spl(r) for r in recs) / n, 4), "collisions_mean": round(sum(r.collisions for r in recs) / n, 2),
               "cpu_s_per_episode": round(sum(cpu) / n, 3)}


__all__ = ["BENCH_MODES", "RobotBenchConfig", "bench_robot", "robot_config_for", "run_robot_episode"]
