"""SimSemanticScorer on hand-made label frames: rankings, hand-computed values, knobs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.categories import ROOM_TYPES, SEMANTIC_ID, TARGET_CATEGORIES
from semnav.datatypes import LabelFrames
from semnav.errors import ConfigError
from semnav.interfaces import FrontierScorer
from semnav.scoring.priors import OBJECT_PRIOR, ROOM_PRIOR, generic_room_prior, normalize_room_type
from semnav.scoring.sim_semantic import SimSemanticConfig, SimSemanticScorer, estimate, miscalibrate

H, W = 60, 80
WALL, FLOOR, DOOR = SEMANTIC_ID["wall"], SEMANTIC_ID["floor"], SEMANTIC_ID["door_frame"]
RGB = np.zeros((H, W, 3), np.uint8)


def single_room(room_type: str, depth: float | None = None, semantic: int = FLOOR) -> LabelFrames:
    """Every pixel one category, in one room of ``room_type``; depth constant if given."""
    sem = np.full((H, W), semantic, np.int32)
    room = np.zeros((H, W), np.int32)
    d = None if depth is None else np.full((H, W), depth, np.float32)
    return LabelFrames(sem, np.zeros((H, W), np.int32), room, (room_type,), d)


def doorway_view(beyond: str) -> LabelFrames:
    """Standing in a hallway, looking through a door into a room of type ``beyond``.

    Columns 30..49 are the opening (door frame 2 px each side); through it, at 4.5 m, the far
    room's wall (top) and floor (bottom); elsewhere the hallway's wall and floor at 1.5 m.
    """
    sem = np.full((H, W), WALL, np.int32)
    sem[H // 2 :] = FLOOR
    room = np.zeros((H, W), np.int32)  # 0 = hallway
    depth = np.full((H, W), 1.5, np.float32)
    room[5:, 30:50] = 1
    depth[5:, 30:50] = 4.5
    sem[5:, 28:30] = DOOR
    sem[5:, 50:52] = DOOR
    sem[:5, 28:52] = DOOR  # lintel
    room[:5, 28:52] = 0
    return LabelFrames(sem, np.zeros((H, W), np.int32), room, ("hallway", beyond), depth)


def g(f: float, s: float) -> float:
    return 1.0 - math.exp(-f / s)


# ----------------------------------------------------------------------------- rankings
def test_view_into_bathroom_beats_view_into_kitchen_for_toilet() -> None:
    scorer = SimSemanticScorer()
    bath = scorer.score(RGB, "toilet", doorway_view("bathroom"))
    kitchen = scorer.score(RGB, "toilet", doorway_view("kitchen"))
    assert bath > kitchen + 0.4
    assert bath > 0.6 and kitchen < 0.25
    # and the other way round for a kitchen-ish target
    assert scorer.score(RGB, "chair", doorway_view("kitchen")) > scorer.score(
        RGB, "chair", doorway_view("bathroom")
    )


@pytest.mark.parametrize(
    ("target", "best"),
    [
        ("toilet", "bathroom"),
        ("bed", "bedroom"),
        ("sofa", "living_room"),
        ("chair", "dining_room"),
        ("tv_monitor", "living_room"),
    ],
)
def test_each_target_prefers_its_room(target: str, best: str) -> None:
    scorer = SimSemanticScorer()
    scores = {r: scorer.score(RGB, target, single_room(r)) for r in ROOM_TYPES}
    assert max(scores, key=scores.__getitem__) == best


def test_doorway_into_bathroom_beats_the_bare_hallway() -> None:
    scorer = SimSemanticScorer()
    hall_only = single_room("hallway", depth=1.5, semantic=WALL)
    assert (
        scorer.score(RGB, "toilet", doorway_view("bathroom")) > scorer.score(RGB, "toilet", hall_only) + 0.4
    )


# ----------------------------------------------------------------------------- hand-computed values
def test_single_room_value_by_hand() -> None:
    ev = estimate(single_room("bedroom"), "toilet", SimSemanticConfig())
    e_room = 0.05 * g(1.0, 0.05)
    assert ev.raw == pytest.approx(1 - (1 - 0.02) * (1 - e_room), abs=1e-12)
    assert ev.rooms == (("bedroom", 1.0, 0.05),)
    assert ev.openness == 0.0 and ev.target_fraction == 0.0 and ev.objects == ()


def test_visible_target_by_hand() -> None:
    lab = single_room("kitchen")
    sem = lab.semantic.copy()
    sem[:6, :8] = SEMANTIC_ID["toilet"]  # 48 px = 1 % of the view
    lab = LabelFrames(sem, lab.instance, lab.room, lab.room_types)
    ev = estimate(lab, "toilet", SimSemanticConfig())
    assert ev.target_fraction == pytest.approx(0.01)
    e_t = 0.98 * g(0.01, 0.002)
    e_room = 0.02 * g(1.0, 0.05)
    assert ev.raw == pytest.approx(1 - 0.98 * (1 - e_t) * (1 - e_room), abs=1e-12)
    assert ev.raw > 0.97


def test_object_cue_by_hand() -> None:
    lab = single_room("kitchen")
    sem = lab.semantic.copy()
    sem[:, :8] = SEMANTIC_ID["nightstand"]  # 10 % of the view
    lab = LabelFrames(sem, lab.instance, lab.room, lab.room_types)
    ev = estimate(lab, "bed", SimSemanticConfig())
    e_room = 0.02 * g(1.0, 0.05)
    e_obj = 0.85 * g(0.1, 0.02)
    assert ev.raw == pytest.approx(1 - 0.98 * (1 - e_room) * (1 - e_obj), abs=1e-12)
    assert ev.objects == (("nightstand", pytest.approx(0.1), 0.85),)
    assert ev.raw > estimate(single_room("kitchen"), "bed", SimSemanticConfig()).raw + 0.5


def test_far_depth_leads_on_by_hand() -> None:
    cfg = SimSemanticConfig()
    near = estimate(single_room("bedroom", depth=1.0, semantic=WALL), "toilet", cfg)
    far = estimate(single_room("bedroom", depth=4.5, semantic=WALL), "toilet", cfg)
    assert near.openness == 0.0
    assert far.openness == pytest.approx(g(1.0, 0.1))
    e_open = 0.5 * generic_room_prior("toilet") * g(1.0, 0.1)
    assert far.raw == pytest.approx(1 - (1 - near.raw) * (1 - e_open), abs=1e-12)
    inf_depth = estimate(single_room("bedroom", depth=np.inf, semantic=WALL), "toilet", cfg)
    assert inf_depth.openness == 0.0  # nothing hit is not a line of sight


def test_door_frame_and_hallway_pixels_lead_on() -> None:
    ev = estimate(doorway_view("kitchen"), "toilet", SimSemanticConfig())
    f_door = (55 * 2 * 2 + 5 * 24) / (H * W)
    f_hall = 1.0 - 55 * 20 / (H * W)
    f_far = 55 * 20 / (H * W)
    expected = 1 - (1 - g(f_door, 0.01)) * (1 - g(f_hall, 0.1)) * (1 - g(f_far, 0.1))
    assert ev.openness == pytest.approx(expected, abs=1e-12)


def test_room_type_spellings_and_unknown_types() -> None:
    cfg = SimSemanticConfig()
    assert (
        estimate(single_room("Bathroom"), "toilet", cfg).raw
        == estimate(single_room("bathroom"), "toilet", cfg).raw
    )
    assert normalize_room_type("LivingRoom") == "living_room"
    garage = estimate(single_room("garage"), "toilet", cfg)
    assert garage.rooms[0][2] == pytest.approx(generic_room_prior("toilet")) == pytest.approx(1.08 / 6)


def test_empty_view_is_the_base_rate() -> None:
    lab = LabelFrames(
        np.full((H, W), -1, np.int32), np.full((H, W), -1, np.int32), np.full((H, W), -1, np.int32), ()
    )
    assert estimate(lab, "bed", SimSemanticConfig(base=0.03)).raw == pytest.approx(0.03)


# ----------------------------------------------------------------------------- only what the camera sees
def test_score_depends_on_labels_only_not_on_pixels() -> None:
    scorer = SimSemanticScorer()
    lab = doorway_view("bathroom")
    noise = np.random.default_rng(0).integers(0, 256, (H, W, 3), dtype=np.uint8)
    assert scorer.score(RGB, "toilet", lab) == scorer.score(noise, "toilet", lab)


def test_without_labels_neutral_and_counted() -> None:
    scorer = SimSemanticScorer(SimSemanticConfig(neutral=0.4))
    assert isinstance(scorer, FrontierScorer)
    assert scorer.score(RGB, "toilet") == 0.4
    assert scorer.score(RGB, "fireplace", single_room("kitchen")) == 0.4  # no category of that name: no prior
    scorer.score(RGB, "bed", single_room("bedroom"))
    u = scorer.usage()
    assert (u.calls, u.failures, u.requests, u.cache_hits) == (3, 2, 0, 0)


def test_malformed_inputs_raise() -> None:
    scorer = SimSemanticScorer()
    with pytest.raises(ValueError, match="align"):
        scorer.score(np.zeros((10, 10, 3), np.uint8), "bed", single_room("bedroom"))
    bad = single_room("bedroom")
    bad = LabelFrames(bad.semantic, bad.instance, bad.room + 3, bad.room_types)
    with pytest.raises(ValueError, match="room index"):
        scorer.score(RGB, "bed", bad)


# ----------------------------------------------------------------------------- imperfect-VLM knobs
def test_miscalibration_knobs() -> None:
    lab = doorway_view("bathroom")
    p = SimSemanticScorer().score(RGB, "toilet", lab)
    assert SimSemanticScorer(SimSemanticConfig(invert=True)).score(RGB, "toilet", lab) == pytest.approx(1 - p)
    assert SimSemanticScorer(SimSemanticConfig(flip_prob=1.0)).score(RGB, "toilet", lab) == pytest.approx(
        1 - p
    )
    flat = SimSemanticScorer(SimSemanticConfig(temperature=1e6)).score(RGB, "toilet", lab)
    assert flat == pytest.approx(0.5, abs=1e-5)
    biased = SimSemanticScorer(SimSemanticConfig(bias=1.0)).score(RGB, "toilet", lab)
    assert biased == pytest.approx(1 / (1 + math.exp(-(math.log(p / (1 - p)) + 1.0))))
    sharp = SimSemanticScorer(SimSemanticConfig(temperature=0.5)).score(RGB, "toilet", lab)
    assert sharp > p  # p > 0.5 moves towards 1
    assert miscalibrate(0.3, SimSemanticConfig()) == 0.3


def test_per_view_noise_is_reproducible_and_order_free() -> None:
    cfg = SimSemanticConfig(noise_sigma=0.1, seed=7)
    views = [doorway_view("bathroom"), doorway_view("kitchen"), single_room("bedroom")]
    a = SimSemanticScorer(cfg)
    b = SimSemanticScorer(cfg)
    fwd = [a.score(RGB, "toilet", v) for v in views]
    rev = [b.score(RGB, "toilet", v) for v in reversed(views)][::-1]
    assert fwd == rev
    assert a.score(RGB, "toilet", views[0]) == fwd[0]  # the same view, the same answer
    clean = [SimSemanticScorer().score(RGB, "toilet", v) for v in views]
    assert fwd != clean
    other = [
        SimSemanticScorer(SimSemanticConfig(noise_sigma=0.1, seed=8)).score(RGB, "toilet", v) for v in views
    ]
    assert other != fwd


def test_stream_noise_statistics_and_seeding() -> None:
    empty = LabelFrames(
        np.full((H, W), -1, np.int32), np.full((H, W), -1, np.int32), np.full((H, W), -1, np.int32), ()
    )
    cfg = SimSemanticConfig(base=0.5, noise_sigma=0.1, noise_per_view=False, seed=3)
    s1, s2 = SimSemanticScorer(cfg), SimSemanticScorer(cfg)
    xs = np.array([s1.score(RGB, "plant", empty) for _ in range(400)])
    ys = np.array([s2.score(RGB, "plant", empty) for _ in range(400)])
    assert np.array_equal(xs, ys)  # same seed, same stream
    assert len(np.unique(xs)) > 390  # a fresh draw per call
    assert abs(xs.mean() - 0.5) < 0.02 and 0.085 < xs.std() < 0.115
    assert xs.min() >= 0.0 and xs.max() <= 1.0


@pytest.mark.parametrize(
    "bad",
    [{"temperature": 0.0}, {"flip_prob": 1.5}, {"noise_sigma": -0.1}, {"room_scale": 0.0}, {"neutral": 2.0}],
)
def test_invalid_config(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        SimSemanticConfig(**bad)  # type: ignore[arg-type]


def test_prior_tables_are_complete_and_valid() -> None:
    for t in TARGET_CATEGORIES:
        assert set(ROOM_PRIOR[t]) == set(ROOM_TYPES)
        assert all(c in SEMANTIC_ID and c != t for c in OBJECT_PRIOR[t])
        assert all(0.0 <= p <= 1.0 for p in (*ROOM_PRIOR[t].values(), *OBJECT_PRIOR[t].values()))
    assert ROOM_PRIOR["toilet"]["bathroom"] == 0.95 and ROOM_PRIOR["toilet"]["bedroom"] == 0.05
