"""The agent leaves a room through a door barely wider than itself, and stops at a high tv.

Issue 12's perfect-perception failures in miniature: a ProcTHOR start room whose door the
inflation and a collision mark shut ("no reachable frontier" after 20 steps), and a wall-mounted tv that
left the view as the robot came close (approached, lost, found again, for 300 steps).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import narrow_door_house

from semnav.agents import make_agent
from semnav.eval.runner import run_episode
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

SIM = replace(SimConfig(), width=160, height=120)
LOWRES = {"map": {"depth_stride": 2}}


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([narrow_door_house(0.6), replace(narrow_door_house(0.55), id="narrow-door-55"),
                                replace(narrow_door_house(0.46, door_lo=1.29), id="narrow-door-46")]), SIM)
    try:
        e.reset(options={"episode": EpisodeSpec("x", "narrow-door", (1.5, 1.5), 0.0, "bed", 4.0)})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def episode(env, xy: tuple[float, float], yaw: float, cat: str, house: str = "narrow-door") -> EpisodeSpec:
    s = EpisodeSpec("t", house, xy, yaw, cat, 0.0)
    return replace(s, geodesic_distance=env.task_for(s).goal(cat).distance_at(np.array(xy)))


def test_the_door_is_passable_in_the_simulator(env) -> None:
    spec = episode(env, (1.5, 1.5), 0.0, "bed")
    assert math.isfinite(spec.geodesic_distance)


def test_a_start_room_with_one_narrow_door_is_left(env) -> None:
    """A 0.6 m door: the simulator leaves the robot's centre a lane about 0.15 m wide."""
    spec = episode(env, (1.0, 2.2), math.pi, "bed")
    rec = run_episode(env, make_agent("semnav", SIM.embodiment, LOWRES), spec, "semnav")
    xs = [p[0] for p in rec.extra["trajectory"]]
    assert max(xs) > 3.2, "never went through the door"
    assert rec.success, rec.extra.get("final_mode")


def test_a_door_with_a_lane_of_10_cm_needs_the_margin_cost(env) -> None:
    """A 0.55 m door (a 0.1 m lane): with ``margin_cost=2`` the paths keep off the jambs and the robot
    gets through; the default plans hug a jamb there (a known limit, see SemNavConfig.margin_cost)."""
    spec = episode(env, (1.0, 2.2), math.pi, "bed", house="narrow-door-55")
    rec = run_episode(env, make_agent("semnav", SIM.embodiment, {**LOWRES, "margin_cost": 2.0}), spec, "semnav")
    assert max(p[0] for p in rec.extra["trajectory"]) > 3.2
    assert rec.success


@pytest.mark.parametrize("xy, yaw_deg", [((1.692, 2.438), 15.7), ((1.139, 2.254), -169.8)])
def test_a_door_0_1_m_wider_than_the_robot_is_passed(env, xy, yaw_deg) -> None:
    """A 0.46 m door (0.1 m wider than the 0.36 m robot), aligned so that the simulator's 5 cm grid leaves
    the robot's centre a one-cell lane, from starts whose headings are all about 15 degrees off its axis:
    the follower's lattice search threads it (without it, both starts were lost at the door)."""
    spec = episode(env, xy, math.radians(yaw_deg), "bed", house="narrow-door-46")
    assert math.isfinite(spec.geodesic_distance), "the simulator must pass the door in this alignment"
    rec = run_episode(env, make_agent("semnav", SIM.embodiment, LOWRES), spec, "semnav")
    assert max(p[0] for p in rec.extra["trajectory"]) > 3.2, "never went through the door"
    assert rec.success, rec.extra.get("final_reason")


def test_a_high_wall_mounted_tv_is_approached_and_stopped_at(env) -> None:
    spec = episode(env, (4.0, 1.0), 0.0, "tv_monitor")
    agent = make_agent("semnav", SIM.embodiment, LOWRES)
    reasons: list[str] = []
    rec = run_episode(env, agent, spec, "semnav", on_step=lambda o, i, a, r: r is not None and reasons.append(r.reason))
    assert rec.success, reasons[-5:]
    assert rec.steps < 80
    assert reasons[-1].startswith("goal within stop radius")


def test_a_goal_behind_a_wall_is_approached_from_its_own_side() -> None:
    """A tv (1.0-1.5 m) on the far face of a wall 0.5 m ahead: the approach cells within reach of the
    goal point on the near side are cut off by the wall's height column; only far-side cells see it."""
    from tests.synthetic import Box, BoxScene, render_depth

    from semnav.agents.semnav import SemNavAgent, SemNavConfig
    from semnav.datatypes import Pose2D

    agent = SemNavAgent(SIM.embodiment, SemNavConfig())
    agent.reset("tv_monitor")
    wall = BoxScene((Box(1.0, -3.0, 1.1, 3.0),))  # x in [1.0, 1.1], seen from x = 0
    for yaw in (0.0, 0.5, -0.5):
        p = Pose2D(0.0, 0.0, yaw)
        agent.map.integrate(render_depth(wall, agent.camera, p), p)
    fr = agent.map.frame
    goal = np.array([1.15, 0.0])  # on the wall's far face
    nav = np.ones(fr.shape, dtype=bool)  # every cell a candidate: only the sight test decides
    options = agent.approach.cells(goal, (1.0, 1.5), nav)
    first = options[0]
    xs = fr.cell_to_world(np.argwhere(first))[:, 0]
    assert xs.size > 0 and np.all(xs > 1.05), "cells on the near side of the wall cannot see the goal"
    # the fallbacks (no sight test) do include the near side: the sight test is what excluded it
    assert (fr.cell_to_world(np.argwhere(options[1]))[:, 0] < 1.0).any()
