"""The closed loop in-process, no ROS: the continuous sim + the robot interface + a semnav agent with
ground-truth perception reach the goal in each of the three modes on a small procedural house."""

from __future__ import annotations

import dataclasses

import pytest

from semnav.config import parse_overrides
from semnav.eval.robot_loop import RobotBenchConfig, robot_config_for, run_robot_episode
from semnav.eval.runner import episode_seed, run_episode
from semnav.outcomes.metrics import spl
from semnav.robot.runner import RobotRunner
from semnav.sim.continuous import ContinuousSim, KinematicsConfig
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import sample_episodes
from semnav.sim.houses import ProceduralHouses

pytestmark = pytest.mark.egl

SIM = SimConfig(width=160, height=120)


@pytest.fixture(scope="module")
def episode() -> tuple[ProceduralHouses, object]:
    houses = ProceduralHouses.for_agent(SIM.agent_radius)
    return houses, sample_episodes(houses, 3, 0)[2]  # a bed 3.9 m away in the first procedural house


@pytest.mark.parametrize(("mode", "via"), [("discrete", "cmd_vel"), ("cmd_vel", "cmd_vel"), ("goal_pose", "cmd_vel")])
def test_each_mode_reaches_the_goal(episode: tuple[ProceduralHouses, object], mode: str, via: str) -> None:
    houses, spec = episode
    kin = KinematicsConfig(velocity_noise=0.05, seed=1)  # the robot does not move exactly as commanded
    cfg = dataclasses.replace(robot_config_for(SIM, RobotBenchConfig().robot, mode), discrete_via=via)
    sim = ContinuousSim(houses, SIM, kin)
    try:
        rec = run_robot_episode(sim, RobotRunner.for_agent("semnav", config=cfg), spec, "semnav",
                                seed=episode_seed(0, "semnav", spec.episode_id))  # type: ignore[arg-type]
    finally:
        sim.close()
    assert rec.success and rec.stopped and spl(rec) > 0.5, (mode, rec.steps, rec.extra and rec.extra.get("final_reason"))
    assert rec.extra is not None and rec.extra["robot_mode"] == mode and rec.extra["sim_time_s"] > 5.0


@pytest.mark.slow
def test_discrete_actions_executed_by_the_robot_give_evals_trajectory(episode: tuple[ProceduralHouses, object]) -> None:
    houses, spec = episode
    seed = episode_seed(0, "semnav", spec.episode_id)  # type: ignore[attr-defined]
    from semnav.agents import make_agent

    with ObjectNavEnv(houses, SIM) as env:
        ref = run_episode(env, make_agent("semnav", SIM.embodiment), spec, "semnav", seed=seed)  # type: ignore[arg-type]
    cfg = dataclasses.replace(robot_config_for(SIM, RobotBenchConfig().robot, "discrete"), discrete_via="action")
    sim = ContinuousSim(houses, SIM)
    try:
        rec = run_robot_episode(sim, RobotRunner.for_agent("semnav", config=cfg), spec, "semnav", seed=seed)  # type: ignore[arg-type]
    finally:
        sim.close()
    assert (rec.success, rec.steps, rec.collisions) == (ref.success, ref.steps, ref.collisions)
    assert rec.path_length == pytest.approx(ref.path_length) and spl(rec) == pytest.approx(spl(ref))
    assert rec.extra is not None and ref.extra is not None
    assert rec.extra["trajectory"] == ref.extra["trajectory"][: len(rec.extra["trajectory"])]


def test_every_bench_setting_has_a_key() -> None:
    keys = ["robot.mode=goal_pose", "robot.lookahead_m=0.4", "kinematics.velocity_noise=0.1",
            "kinematics.goal.snap_m=0.3", "max_time_s=100"]
    cfg = RobotBenchConfig.from_overrides(parse_overrides(keys))
    assert (cfg.robot.mode, cfg.robot.lookahead_m, cfg.kinematics.velocity_noise, cfg.kinematics.goal.snap_m,
            cfg.max_time_s) == ("goal_pose", 0.4, 0.1, 0.3, 100.0)
    for section, cls in (("robot", type(cfg.robot)), ("kinematics", type(cfg.kinematics))):
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(f.type) or f.name == "goal":
                continue
            value = getattr(getattr(cfg, section), f.name)
            again = RobotBenchConfig.from_overrides({section: {f.name: value}})
            assert getattr(getattr(again, section), f.name) == value
