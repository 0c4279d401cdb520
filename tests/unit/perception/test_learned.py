"""The learned detector and scorer from the shipped weights through onnxruntime (no torch), on fixed frames.

``tests/data/pixels_frames.npz`` holds six rendered frames at 160 x 120 of procedural training houses
(``tools/pixels_data.py``), one per ObjectNav target covering 4-40 % of the view, with their class frames.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("onnxruntime", reason="the extra 'learned' (onnxruntime) is not installed")

from semnav.categories import TARGET_CATEGORIES  # noqa: E402
from semnav.datatypes import Fallback  # noqa: E402
from semnav.errors import ConfigError  # noqa: E402
from semnav.perception.learned import LearnedDetector, LearnedDetectorConfig, components  # noqa: E402
from semnav.pixels import CLASSES, DEFAULT_MODEL, PixelsNet, classes_of_semantic, shared_net  # noqa: E402
from semnav.registry import build, choose  # noqa: E402
from semnav.scoring.learned import LearnedScorer, LearnedScorerConfig  # noqa: E402

FRAMES = Path(__file__).resolve().parents[2] / "data" / "pixels_frames.npz"


@pytest.fixture(scope="module")
def frames() -> dict[str, np.ndarray]:
    with np.load(FRAMES) as z:
        return {k: z[k] for k in z}


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.count_nonzero(a & b) / max(1, np.count_nonzero(a | b)))


def test_the_weights_ship_small_with_their_card() -> None:
    assert DEFAULT_MODEL.is_file() and DEFAULT_MODEL.stat().st_size <= 5 * 2**20
    card = shared_net().card
    assert card["training"]["train_command"].startswith("tools/pixels_train.py")
    assert card["training"]["data"] and all(d["seed"] is not None for d in card["training"]["data"])


def test_network_outputs_have_their_shapes_and_ranges(frames: dict[str, np.ndarray]) -> None:
    net = PixelsNet()
    logits, scores = net.run_batch(frames["rgb"][:2])
    assert logits.shape == (2, len(CLASSES), 120, 160) and scores.shape == (2, len(TARGET_CATEGORIES))
    assert np.all((scores >= 0) & (scores <= 1))
    out = net(frames["rgb"][0])
    np.testing.assert_allclose(out.probs.sum(axis=0), 1.0, atol=1e-4)


def test_detector_finds_each_target_on_the_fixed_frames(frames: dict[str, np.ndarray]) -> None:
    det = LearnedDetector()
    ious = []
    for rgb, cls, cat in zip(frames["rgb"], frames["cls"], frames["category"]):
        name = TARGET_CATEGORIES[int(cat)]
        dets = det.detect(rgb, name)
        pred = np.zeros(cls.shape, bool)
        for d in dets:
            assert d.category == name and det.config.min_score <= d.score <= 1.0
            x0, y0, x1, y1 = d.box
            assert d.mask[y0:y1, x0:x1].sum() == d.mask.sum()
            pred |= d.mask
        ious.append(_iou(pred, cls == int(cat) + 1))
    assert np.mean(ious) >= 0.6, ious
    assert all(i > 0.2 for i in ious), ious  # every target, the toilet included, is found on its frame


def test_masks_come_back_at_the_frames_size(frames: dict[str, np.ndarray]) -> None:
    rgb, cls, cat = frames["rgb"][1], frames["cls"][1], int(frames["category"][1])
    big = cv2.resize(rgb, (320, 240), interpolation=cv2.INTER_LINEAR)
    dets = LearnedDetector().detect(big, TARGET_CATEGORIES[cat])
    assert dets and all(d.mask.shape == (240, 320) for d in dets)
    truth = cv2.resize((cls == cat + 1).astype(np.uint8), (320, 240), interpolation=cv2.INTER_NEAREST).astype(bool)
    assert _iou(np.any([d.mask for d in dets], axis=0), truth) > 0.2


def test_detector_knows_only_its_classes_and_reads_names_through_the_vocabulary(frames: dict[str, np.ndarray]) -> None:
    det = LearnedDetector()
    assert det.knows("couch") and det.knows("tv_monitor") and not det.knows("sink") and not det.knows("zebra")
    assert det.detect(frames["rgb"][0], "sink") == []
    sofa = int(np.flatnonzero(frames["category"] == TARGET_CATEGORIES.index("sofa"))[0])
    assert len(det.detect(frames["rgb"][sofa], "couch")) == len(det.detect(frames["rgb"][sofa], "sofa"))


def test_components_split_instances_and_drop_small_or_unsure_ones() -> None:
    prob = np.zeros((120, 160), np.float32)
    prob[10:40, 10:40] = 0.9   # a confident instance
    prob[60:90, 100:140] = 0.55  # above the pixel threshold, below min_score
    prob[100:102, 5:7] = 0.99  # 4 px: too small
    strict = LearnedDetectorConfig(pixel_threshold=0.5, min_score=0.6)
    got = components(prob, strict)
    assert len(got) == 1 and got[0][0].sum() == 900 and got[0][1] == pytest.approx(0.9)
    assert len(components(prob, LearnedDetectorConfig(pixel_threshold=0.5, min_score=0.5))) == 2
    assert len(components(prob, LearnedDetectorConfig(pixel_threshold=0.95, min_score=0.5))) == 0
    with pytest.raises(ConfigError):
        LearnedDetectorConfig(pixel_threshold=1.0)


def test_scorer_scores_in_its_range_per_target_and_falls_back_for_others(frames: dict[str, np.ndarray]) -> None:
    scorer = LearnedScorer(LearnedScorerConfig(floor=0.1, ceiling=0.9))
    values = np.array([[scorer.score(rgb, t) for t in TARGET_CATEGORIES] for rgb in frames["rgb"]])
    assert np.all((values >= 0.1) & (values <= 0.9))
    assert np.ptp(values) > 0.05  # it tells views and targets apart
    assert scorer.score(frames["rgb"][0], "couch") == scorer.score(frames["rgb"][0], "sofa")
    fb = scorer.score(frames["rgb"][0], "sink")
    assert isinstance(fb, Fallback) and fb == 0.5
    assert scorer.usage().calls == 6 * len(frames["rgb"]) + 3 and scorer.usage().failures == 1


def test_detector_and_scorer_share_one_pass_per_frame(frames: dict[str, np.ndarray]) -> None:
    net = PixelsNet()
    calls = []
    run = net.run_batch
    net.run_batch = lambda x: (calls.append(1), run(x))[1]  # type: ignore[method-assign]
    det, scorer = LearnedDetector(net=net), LearnedScorer(net=net)
    for rgb in frames["rgb"][:3]:
        det.detect(rgb, "bed")
        scorer.score(rgb, "bed")
        scorer.score(rgb, "chair")
    assert len(calls) == 3


def test_registry_builds_both_and_the_pixels_preset_reads_no_labels() -> None:
    from semnav.agents import make_agent
    from semnav.datatypes import Embodiment

    assert isinstance(build("detector", choose("detector", {"name": "learned", "min_score": 0.7})), LearnedDetector)
    assert isinstance(build("scorer", choose("scorer", "learned")), LearnedScorer)
    for variant in ("semnav-pixels", "semnav-pixels-greedy"):
        agent = make_agent(variant, Embodiment())
        assert agent.privileged == frozenset(), variant


def test_class_frames_of_semantic_ids() -> None:
    from semnav.categories import SEMANTIC_ID

    sem = np.array([[SEMANTIC_ID["bed"], SEMANTIC_ID["wall"], -1, SEMANTIC_ID["sofa"]]], np.int32)
    assert classes_of_semantic(sem).tolist() == [[CLASSES.index("bed"), 0, 0, CLASSES.index("sofa")]]
