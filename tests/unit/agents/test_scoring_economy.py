"""The agent asks its scorer only about new views, within a budget, and fuses late answers where they belong."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.agents import make_agent
from semnav.eval.runner import run_episode
from semnav.mapping.value import view_confidence
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

SIM = replace(SimConfig(), width=160, height=120)
LOWRES = {"map": {"depth_stride": 2}}
NEW = {"scoring": {"rule": "new_view"}}


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), SIM)
    try:
        e.reset(options={"episode": EpisodeSpec("x", "two-room", (2.0, 2.0), 0.0, "bed", 4.0)})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


def _spec(env, xy=(2.0, 0.8), yaw=math.pi, cat="bed") -> EpisodeSpec:
    s = EpisodeSpec("t", "two-room", xy, yaw, cat, 0.0)
    return replace(s, geodesic_distance=env.task_for(s).goal(cat).distance_at(np.array(xy)))


def test_the_new_view_rule_asks_far_less_than_every_step_and_still_finds_the_bed(env) -> None:
    every = run_episode(env, make_agent("semnav", SIM.embodiment, {**LOWRES, "scoring": {"rule": "every"}}),
                        _spec(env), "every")
    new = run_episode(env, make_agent("semnav", SIM.embodiment, {**LOWRES, **NEW}), _spec(env), "new")
    assert every.extra["vlm_usage"]["calls"] == every.steps
    assert new.success and every.success
    assert new.extra["vlm_usage"]["calls"] <= 0.5 * new.steps


@pytest.mark.parametrize("rule", ["new_view", "every"])
def test_the_budget_is_never_exceeded_in_an_episode(env, rule: str) -> None:
    agent = make_agent("semnav", SIM.embodiment, {**LOWRES, "scoring": {"rule": rule, "budget": 4}})
    rec = run_episode(env, agent, _spec(env), "budget")
    assert rec.extra["vlm_usage"]["calls"] == 4 < rec.steps
    assert agent.planning_stats["score_calls"] == 4


def _steps(env, agent, n: int):
    """(calls sent at the step, its StepRecord) for the first ``n`` steps (``max_steps`` cut short)."""
    out: list = []
    calls = [0]

    def on_step(obs, info, action, rec) -> None:
        if rec is not None and len(out) < n:
            now = agent.scorer.usage().calls
            out.append((now - calls[0], rec))
            calls[0] = now

    run_episode(env, agent, _spec(env), "steps", on_step=on_step)
    return out


def test_a_skipped_frame_still_updates_the_obstacle_map_and_the_frontiers(env) -> None:
    agent = make_agent("semnav", SIM.embodiment, {**LOWRES, **NEW})
    steps = _steps(env, agent, 40)
    skipped = [k for k, (called, _) in enumerate(steps) if not called and k > 0]
    assert skipped, "every frame was scored"
    changed = 0
    for k in skipped:
        prev, cur = steps[k - 1][1].map, steps[k][1].map
        grew = cur.explored.sum() > prev.explored.sum() or cur.obstacles.sum() != prev.obstacles.sum()
        conf_same = prev.frame == cur.frame and np.array_equal(prev.confidence, cur.confidence)
        changed += int(grew and conf_same)
    assert changed > 0  # the map moved on while the value map stayed as it was


def test_a_late_answer_is_fused_into_the_view_it_was_asked_about(env) -> None:
    agent = make_agent("semnav", SIM.embodiment, {**LOWRES, "scoring": {"delay_steps": 3, "rule": "every"}})
    views, confs = [], []

    def on_step(obs, info, action, rec) -> None:
        if rec is not None and len(views) < 5:
            views.append(agent.map.last_view)
            confs.append(rec.map.confidence)
            if len(views) == 5:
                late.append(agent.planning_stats["scores_late"])
                frame.append(agent.map.frame)

    late: list[int] = []
    frame: list = []
    run_episode(env, agent, _spec(env), "late", on_step=on_step)
    assert all((c == 0).all() for c in confs[:3])  # nothing fused before the first answer is due
    assert late == [2]  # steps 3 and 4 fused the answers about steps 0 and 1
    # step 3 fused the answer about step 0's view: exactly that view's confident cells
    v0 = views[0].on(views[3].frame)
    expected = np.zeros(views[3].frame.shape, bool)
    expected[v0.window.slices] = view_confidence(v0, SIM.embodiment.camera.hfov) > 0
    assert np.array_equal(confs[3] > 0, expected)


def test_the_default_asks_about_every_frame_and_fuses_each_answer_in_its_own_step(env) -> None:
    agent = make_agent("semnav", SIM.embodiment, LOWRES)
    steps = _steps(env, agent, 15)
    assert all(called == 1 for called, _ in steps)
    assert all(rec.score is not None for _, rec in steps)
    assert agent.planning_stats["scores_late"] == 0
