"""Detection verification: crops, the simulator's stand-in, the tracker's ban, and the agent's use of them."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.agents import make_agent
from semnav.categories import SEMANTIC_ID
from semnav.datatypes import CameraSpec, LabelFrames, Pose2D
from semnav.errors import ConfigError
from semnav.eval.runner import run_episode
from semnav.perception.goal_point import GoalTracker, TrackerConfig
from semnav.perception.verify import SimVerifier, SimVerifierConfig, crop_box

H, W = 60, 80
RGB = np.zeros((H, W, 3), np.uint8)


def labels(fill: dict[str, tuple[slice, slice]], inst_seed: int = 0) -> LabelFrames:
    sem = np.full((H, W), SEMANTIC_ID["wall"], np.int32)
    inst = np.zeros((H, W), np.int32)
    for k, (cat, sl) in enumerate(fill.items(), start=1):
        sem[sl] = SEMANTIC_ID[cat]
        inst[sl] = k + 100 * inst_seed
    return LabelFrames(sem, inst, np.zeros_like(sem), ("bedroom",), np.full((H, W), 2.0, np.float32))


def test_crop_box_grows_and_clips() -> None:
    assert crop_box((10, 10, 20, 30), (40, 40), 0.0) == (10, 10, 20, 30)
    assert crop_box((0, 0, 80, 60), (60, 80), 0.5) == (0, 0, 80, 60)


def test_the_stand_in_answers_from_the_crop_labels() -> None:
    v = SimVerifier(SimVerifierConfig(error_rate=0.0))
    box = (20, 20, 40, 40)
    assert v.verify(RGB, box, "bed", labels({"bed": (slice(20, 40), slice(20, 40))})) is True
    # the detector called a chair a bed: the crop shows a chair
    assert v.verify(RGB, box, "bed", labels({"chair": (slice(20, 40), slice(20, 40))})) is False
    assert v.verify(RGB, box, "bed", None) is None  # no labels: no answer, the goal is kept
    assert v.usage().calls == 3 and v.usage().failures == 1


def test_the_stand_in_errs_at_its_rate_and_the_same_crop_gets_the_same_answer() -> None:
    v = SimVerifier(SimVerifierConfig(error_rate=0.2, seed=3))
    n, wrong = 600, 0
    for k in range(n):
        lab = labels({"bed": (slice(10, 50), slice(10 + k % 7, 60))}, inst_seed=k)
        a = v.verify(RGB, (10, 10, 60, 50), "bed", lab)
        assert a == v.verify(RGB, (10, 10, 60, 50), "bed", lab)
        wrong += a is False
    sd = math.sqrt(n * 0.2 * 0.8)
    assert abs(wrong - 0.2 * n) < 5 * sd


@pytest.mark.parametrize("bad", [{"error_rate": 1.5}, {"min_fraction": 0.0}, {"margin": -1.0}])
def test_bad_settings_are_refused(bad) -> None:
    from semnav.config import from_mapping

    with pytest.raises(ConfigError, match=next(iter(bad))):
        from_mapping(SimVerifierConfig, bad, "agent.verifier")


def test_a_banned_place_is_never_tracked_again() -> None:
    cam = CameraSpec()
    pose = Pose2D(0.0, 0.0, 0.0)
    t = GoalTracker(TrackerConfig(min_hits=1, revive_after=2))
    p = np.array([2.0, 0.0])
    t.update([p], pose, cam)
    assert t.confirmed
    t.ban()
    for _ in range(20):  # seen in every frame: a rejected point would come back after 2
        t.update([p + 0.1], pose, cam)
    assert not t.confirmed
    t.update([np.array([2.0, 3.0])], pose, cam)  # another place is tracked as usual
    assert t.confirmed


# ------------------------------------------------------------------ the agent
@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.episodes import EpisodeSpec
    from semnav.sim.houses import HouseList

    sim = replace(SimConfig(), width=160, height=120, max_steps=300)
    e = ObjectNavEnv(HouseList([two_room_house()]), sim)
    spec = EpisodeSpec("t", "two-room", (1.5, 2.0), math.pi, "bed", 0.0)
    try:
        e.reset(options={"episode": spec})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e, sim, replace(spec, geodesic_distance=e.task_for(spec).goal("bed").distance_at(np.array([1.5, 2.0])))
    e.close()


@pytest.mark.parametrize("verifier", ["none", "sim"])
def test_a_chair_called_a_bed_from_every_view_is_not_stopped_at_with_verification(env, verifier: str) -> None:
    e, sim, spec = env  # starts in the living room, beside the chair; the bed is next door
    over = {"map": {"depth_stride": 2},
            "detector": {"confusions": "bed:chair", "confusion_prob": 1.0},
            "verifier": {"name": verifier, **({"error_rate": 0.0} if verifier == "sim" else {})}}
    agent = make_agent("semnav", sim.embodiment, over)
    rec = run_episode(e, agent, spec, verifier)
    assert rec.extra["confusions_reported"] == [2]  # the chair (instance 2) was reported as a bed
    end = rec.extra["trajectory"][-1]
    if verifier == "none":
        assert not rec.success and end[0] < 4.0  # stopped at the chair, in the living room
    else:
        assert rec.success and end[0] > 4.0  # banned the chair, found the bed
        assert agent.planning_stats["verify_rejects"] >= 1


def test_a_dropped_goal_is_reinstated_as_a_last_resort() -> None:
    cam = CameraSpec()
    pose = Pose2D(0.0, 0.0, 0.0)
    t = GoalTracker(TrackerConfig(min_hits=2))
    assert t.reinstate(pose) is None  # no hypothesis at all
    a, b, c = np.array([2.0, 0.0]), np.array([2.0, 2.5]), np.array([-1.5, -1.5])
    for _ in range(3):  # a: confirmed after 3 detections, then banned (two "no"s)
        t.update([a], pose, cam)
    t.ban()
    for _ in range(2):  # b: confirmed after 2, then rejected
        t.update([b], pose, cam)
    t.reject()
    t.update([c], pose, cam)  # c: seen once, never confirmed
    for k in range(5):
        t.update([a + 0.02 * k], pose, cam)  # banned: never tracked however often it is seen
    assert not t.confirmed
    # the most detected place first, at its latest (ignored) detection; forgiven: it is tracked again
    p = t.reinstate(pose)
    assert p is not None and np.allclose(p, a + 0.08) and t.confirmed and t.hits == 2
    assert not t.ready_to_stop()  # a STOP there needs new close views
    assert t.reinstate(pose) is None  # a goal is active
    assert t.update([a + 0.1], pose, cam) and t.hits == 3
    t.reject()
    # the places not yet gone back to come next, most detected first: b, then c (one frame), then a again
    got = []
    for _ in range(3):
        q = t.reinstate(pose)
        assert q is not None
        got.append(q)
        t.reject()
    assert [np.allclose(q, x, atol=0.1) for q, x in zip(got, (b, c, a))] == [True] * 3


class _NoAtFirst:
    """A verifier that says no to its first ``n`` questions, then answers as ``inner`` does."""

    def __init__(self, inner, n: int) -> None:
        self.inner, self.n, self.asked = inner, n, 0

    def verify(self, rgb, box, target, labels=None):
        self.asked += 1
        return False if self.asked <= self.n else self.inner.verify(rgb, box, target, labels)

    def __getattr__(self, name):
        return getattr(self.inner, name)


@pytest.mark.parametrize("revisits", [0, 3])
def test_a_true_goal_banned_by_two_wrong_noes_is_gone_back_to_when_nothing_else_is_left(env, revisits: int) -> None:
    e, sim, spec = env  # the bed next door is the only bed: once banned, the house is explored in vain
    over = {"map": {"depth_stride": 2}, "verifier": {"name": "sim", "error_rate": 0.0}, "revisits": revisits}
    agent = make_agent("semnav", sim.embodiment, over)
    agent.verifier = agent.shared.verifier = _NoAtFirst(agent.shared.verifier, 2)
    rec = run_episode(e, agent, spec, f"revisits={revisits}")
    stats = agent.planning_stats
    assert stats["verify_bans"] == 1  # the two wrong "no"s banned the bed
    if revisits == 0:
        assert not rec.success and rec.extra["final_reason"] in ("no frontier left", "no reachable frontier")
    else:
        assert rec.success and stats["revisits"] >= 1
        assert stats["verify_calls"] >= 4  # asked again at the bed, and before STOP
