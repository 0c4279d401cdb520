"""Persistent confusions of the ground-truth detector: drawn per instance and episode, reported in every view."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.categories import SEMANTIC_ID
from semnav.config import from_mapping, parse_overrides
from semnav.datatypes import LabelFrames
from semnav.errors import ConfigError
from semnav.perception.oracle import (
    DEFAULT_CONFUSIONS,
    GroundTruthDetector,
    GroundTruthDetectorConfig,
    confusion_draw,
    parse_confusions,
)

H, W = 48, 64
RGB = np.zeros((H, W, 3), np.uint8)


def frame(objects: list[tuple[str, int, tuple[slice, slice]]], depth_m: float = 2.0) -> LabelFrames:
    """A hand-made view: floor everywhere, each ``(category, instance id, (rows, cols))`` painted on it."""
    sem = np.full((H, W), SEMANTIC_ID["floor"], np.int32)
    inst = np.zeros((H, W), np.int32)
    for cat, iid, (rows, cols) in objects:
        sem[rows, cols], inst[rows, cols] = SEMANTIC_ID[cat], iid
    return LabelFrames(sem, inst, np.zeros_like(sem), ("living_room",), np.full((H, W), depth_m, np.float32))


def detector(prob: float, seed: int = 0, confusions: str = "sofa:chair", **kw: float) -> GroundTruthDetector:
    return GroundTruthDetector(GroundTruthDetectorConfig(confusions=confusions, confusion_prob=prob, seed=seed, **kw))


def confused_ids(seed: int, episode: str, ids: range, prob: float) -> set[int]:
    return {i for i in ids if confusion_draw(seed, episode, i) < prob}


CHAIR_A = ("chair", 11, (slice(5, 20), slice(5, 20)))
CHAIR_B = ("chair", 12, (slice(5, 20), slice(30, 45)))


def test_a_confused_instance_is_reported_in_every_frame_it_is_visible() -> None:
    det = detector(1.0)
    det.reset(episode="ep")
    views = [frame([CHAIR_A]), frame([CHAIR_A, CHAIR_B]), frame([]), frame([CHAIR_A], depth_m=6.0), frame([CHAIR_A])]
    counts = [len(det.detect(RGB, "sofa", v)) for v in views]
    assert counts == [1, 2, 0, 0, 1]  # not beyond max_range_m (6 m > 5 m), nothing when out of view
    d = det.detect(RGB, "sofa", views[0])[0]
    assert d.category == "sofa" and d.score == pytest.approx(0.7)
    assert d.mask.sum() == 225 and d.box == (5, 5, 20, 20)  # its own mask and box
    assert det.confused_instances == {11, 12} and det.reported_confusions == {11, 12}
    assert det.detect(RGB, "bed", views[1]) == []  # only for the targets the table names
    tiny = frame([("chair", 13, (slice(0, 1), slice(0, 2)))])  # 2 px < min_area_frac
    assert det.detect(RGB, "sofa", tiny) == [] and 13 in det.confused_instances
    assert 13 not in det.reported_confusions


def test_a_non_confused_instance_is_never_reported() -> None:
    ids = range(1, 200)
    det = detector(0.5)
    det.reset(episode="ep")
    confused = confused_ids(0, "e:ep", ids, 0.5)
    calm = next(i for i in ids if i not in confused)
    view = frame([("chair", calm, (slice(5, 20), slice(5, 20)))])
    for _ in range(30):
        assert det.detect(RGB, "sofa", view) == []
    assert det.confusion_draws == {calm: False} and det.confused_instances == frozenset()
    with pytest.raises(TypeError):
        det.confusion_draws[calm] = True  # type: ignore[index]


def test_the_true_target_is_still_detected_beside_a_confusion() -> None:
    det = detector(1.0, miss_rate=1.0)  # misses drop true detections only
    view = frame([CHAIR_A, ("sofa", 3, (slice(25, 45), slice(5, 40)))])
    dets = det.detect(RGB, "sofa", view)
    assert [d.score for d in dets] == [pytest.approx(0.7)]
    dets = detector(1.0).detect(RGB, "sofa", view)
    assert sorted(d.score for d in dets) == [pytest.approx(0.7), 1.0]
    fp = detector(1.0, false_positive_rate=1.0).detect(RGB, "sofa", frame([CHAIR_A, CHAIR_B]))
    assert len(fp) == 2  # the false positive does not repeat a confused instance (nothing else to pick)


def test_the_draw_is_per_instance_and_deterministic() -> None:
    ids = range(1, 41)
    view = frame([("chair", i, (slice(i % 6 * 8, i % 6 * 8 + 6), slice(i // 6 * 9, i // 6 * 9 + 7))) for i in ids])
    assert set(np.unique(view.instance)) == {0, *ids}  # every instance in view

    def run(seed: int, episode: str | None) -> frozenset[int]:
        det = detector(0.5, seed=seed)
        det.reset(episode=episode)
        det.detect(RGB, "sofa", view)
        return det.reported_confusions

    a = run(0, "ep1")
    assert a == run(0, "ep1") == frozenset(confused_ids(0, "e:ep1", ids, 0.5))
    assert 0 < len(a) < len(ids)  # some instances of one category confused, others not
    assert run(0, "ep2") != a and run(1, "ep1") != a  # another episode, another seed: another draw
    # without an episode key, the key is the episode's first view: the same view gives the same draw
    assert run(0, None) == run(0, None)
    det = detector(0.5)
    det.detect(RGB, "sofa", view)
    first = det.confused_instances
    det.detect(RGB, "sofa", frame([]))  # later frames do not redraw
    det.detect(RGB, "sofa", view)
    assert det.confused_instances == first
    det.reset()
    det.detect(RGB, "sofa", frame([CHAIR_A]))  # a new episode, another first view
    assert set(det.confusion_draws) == {11}
    # coupled across probabilities: confused at 0.3 implies confused at 0.5
    assert confused_ids(0, "e:ep1", ids, 0.3) <= confused_ids(0, "e:ep1", ids, 0.5)


def test_the_rate_over_many_instances_is_near_confusion_prob() -> None:
    n, p = 4000, 0.3
    hits = sum(confusion_draw(7, f"e:{k // 100}", k) < p for k in range(n))
    sd = math.sqrt(n * p * (1 - p))
    assert abs(hits - n * p) < 5 * sd  # 5 sigma: a binomial bound, fails about once in 10^6
    det = detector(p, seed=7)
    det.reset(episode=3)
    objects = [("chair", i + 1, (slice(i // 8 * 6, i // 8 * 6 + 5), slice(i % 8 * 8, i % 8 * 8 + 7))) for i in range(64)]
    det.detect(RGB, "sofa", frame(objects))
    k = len(det.confused_instances)
    assert len(det.confusion_draws) == 64 and abs(k - 64 * p) < 5 * math.sqrt(64 * p * (1 - p))


def test_off_by_default_and_identical_to_the_plain_detector() -> None:
    cfg = GroundTruthDetectorConfig()
    assert cfg.confusion_prob == 0.0 and cfg.confusions == DEFAULT_CONFUSIONS
    view = frame([CHAIR_A, CHAIR_B, ("sofa", 3, (slice(25, 45), slice(5, 40)))])
    plain = GroundTruthDetector(GroundTruthDetectorConfig(miss_rate=0.5, false_positive_rate=0.5, seed=4))
    table = GroundTruthDetector(GroundTruthDetectorConfig(miss_rate=0.5, false_positive_rate=0.5, seed=4,
                                                          confusions="sofa:chair"))
    for _ in range(50):
        a, b = plain.detect(RGB, "sofa", view), table.detect(RGB, "sofa", view)
        assert [(d.score, d.box) for d in a] == [(d.score, d.box) for d in b]
    assert table.confusion_draws == {} and table.confused_instances == frozenset()


def test_the_confusion_table_parses_strings_and_mappings() -> None:
    assert parse_confusions("sofa:chair, sofa:ottoman;tv_monitor:cabinet") == (
        ("sofa", ("chair", "ottoman")), ("tv_monitor", ("cabinet",)))
    m = {"sofa": ["chair"], "chair": ["stool"], "tv_monitor": "cabinet"}
    cfg = from_mapping(GroundTruthDetectorConfig, {"confusions": m, "confusion_prob": 0.5}, "agent.detector")
    assert cfg.confusions == "sofa:chair,chair:stool,tv_monitor:cabinet"
    assert cfg.confusion_table == {"sofa": ("chair",), "chair": ("stool",), "tv_monitor": ("cabinet",)}
    over = parse_overrides(["confusions=sofa:chair", "confusion_prob=0.5"])
    assert from_mapping(GroundTruthDetectorConfig, over) == GroundTruthDetectorConfig(confusions="sofa:chair",
                                                                                     confusion_prob=0.5)
    assert parse_confusions("") == () and parse_confusions(None) == ()
    assert all(t in SEMANTIC_ID and all(d in SEMANTIC_ID for d in ds) for t, ds in parse_confusions(DEFAULT_CONFUSIONS))
    hash(cfg)  # still a hashable frozen config


@pytest.mark.parametrize(("value", "words"), [
    ("sofa:armchair", ["confusions", "'armchair'", "did you mean 'chair'"]),
    ({"chair": ["bench"]}, ["confusions", "'bench'", "did you mean"]),
    ("couch:chair", ["confusions", "'couch'", "did you mean 'sofa'"]),
    ("tv:cabinet", ["confusions", "'tv'", "did you mean 'tv_monitor'"]),
    ("sofa:wall", ["confusions", "'wall'", "structure"]),
    ("sofa:sofa", ["confusions", "its own distractor"]),
    ("sofa", ["confusions", "TARGET:DISTRACTOR"]),
])
def test_bad_names_are_refused_naming_the_key_and_the_nearest_name(value: object, words: list[str]) -> None:
    with pytest.raises(ValueError) as err:
        GroundTruthDetectorConfig(confusions=value, confusion_prob=0.5)  # type: ignore[arg-type]
    for w in words:
        assert w in str(err.value)
    with pytest.raises(ConfigError, match=r"^agent\.detector\.confusions: "):
        from_mapping(GroundTruthDetectorConfig, {"confusions": value}, "agent.detector")


def test_through_the_agent_settings() -> None:
    from semnav.agents.semnav import SemNavConfig

    cfg = from_mapping(SemNavConfig, parse_overrides(["detector.confusions=sofa:chair", "detector.confusion_prob=0.5"]))
    assert cfg.detector.config.confusion_prob == 0.5 and cfg.detector.config.confusions == "sofa:chair"
    with pytest.raises(ConfigError, match=r"detector\.confusions: unknown distractor category 'armchair'; "
                                          r"did you mean 'chair'"):
        from_mapping(SemNavConfig, parse_overrides(["detector.confusions=sofa:armchair"]), "agent")
