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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from semnav.config import from_mapping
from semnav.datatypes import Action
from semnav.eval.records import to_jsonable
from semnav.eval.runner import seed_episode
from semnav.measures.base import EpisodeStart, MeasureSet, StepFacts
from semnav.measures.steps import RecordedUsage, step_measures
from semnav.outcomes.metrics import EpisodeRecord, record_of
from semnav.robot.commands import Command
from semnav.robot.runner import RobotConfig, RobotRunner
from semnav.robot.timing import Odometry
from semnav.sim.continuous import ContinuousSim, KinematicsConfig
from semnav.sim.episodes import EpisodeSpec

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


__all__ = ["RobotBenchConfig", "run_robot_episode"]
