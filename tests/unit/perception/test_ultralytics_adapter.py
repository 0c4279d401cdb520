"""Tests of the ultralytics adapter: its numpy plumbing always, the real models when ultralytics is present."""

from __future__ import annotations

import importlib.util
import logging
import sys
import types
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from semnav.categories import NATURAL_NAMES
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.interfaces import Detector
from semnav.perception.ultralytics import (
    UltralyticsDetector,
    UltralyticsDetectorConfig,
    as_numpy,
    box_masks,
    boxes_from_result,
    coco_class_id,
    local_weights,
    masks_from_result,
    pixel_box,
    resize_masks,
    select_boxes,
    to_detections,
)

HAVE_ULTRALYTICS = importlib.util.find_spec("ultralytics") is not None
needs_ultralytics = pytest.mark.skipif(not HAVE_ULTRALYTICS, reason="ultralytics (extra 'detect') is not installed")

_COCO80_WORDS = (
    "person bicycle car motorcycle airplane bus train truck boat traffic_light fire_hydrant stop_sign parking_meter "
    "bench bird cat dog horse sheep cow elephant bear zebra giraffe backpack umbrella handbag tie suitcase frisbee "
    "skis snowboard sports_ball kite baseball_bat baseball_glove skateboard surfboard tennis_racket bottle "
    "wine_glass cup fork knife spoon bowl banana apple sandwich orange broccoli carrot hot_dog pizza donut cake "
    "chair couch potted_plant bed dining_table toilet tv laptop mouse remote keyboard cell_phone microwave oven "
    "toaster sink refrigerator book clock vase scissors teddy_bear hair_drier toothbrush"
).split()
COCO80 = [name.replace("_", " ") for name in _COCO80_WORDS]
assert len(COCO80) == 80
COCO80_NAMES = dict(enumerate(COCO80))


def _result(xyxy: Any, cls: Any, conf: Any, masks: Any = None) -> SimpleNamespace:
    """An object shaped like ultralytics' ``Results`` (boxes.xyxy/cls/conf, masks.data) holding numpy arrays."""
    boxes = SimpleNamespace(xyxy=np.asarray(xyxy, dtype=np.float32), cls=np.asarray(cls, dtype=np.float32),
                            conf=np.asarray(conf, dtype=np.float32))
    return SimpleNamespace(boxes=boxes, masks=None if masks is None else SimpleNamespace(data=np.asarray(masks)))


# ----------------------------------------------------------------------------- config


def test_config_defaults_and_per_target_threshold() -> None:
    cfg = UltralyticsDetectorConfig(yolo_weights="y.pt", target_confidence=[("chair", 0.8)])  # type: ignore[arg-type]
    assert cfg.confidence == 0.5 and cfg.device == "cpu" and cfg.sam_weights is None
    assert cfg.target_confidence == (("chair", 0.8),)  # normalised to a hashable tuple
    assert cfg.threshold("chair") == 0.8
    assert cfg.threshold("bed") == 0.5
    hash(cfg)


@pytest.mark.parametrize(
    "kwargs",
    [{"confidence": 1.5}, {"confidence": -0.1}, {"iou": 0.0}, {"imgsz": 0}, {"imgsz": 320.5}, {"device": ""},
     {"target_confidence": (("sink", 0.5),)}, {"target_confidence": (("bed", 2.0),)}],
)
def test_config_rejects_bad_values(kwargs: dict[str, Any]) -> None:
    with pytest.raises(ConfigError):
        UltralyticsDetectorConfig(**kwargs)


def test_local_weights_refuses_names_that_are_not_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="never downloads"):
        local_weights("yolov8x.pt", "yolo_weights")  # a name ultralytics would download
    with pytest.raises(ConfigError, match="required"):
        local_weights(None, "yolo_weights")
    with pytest.raises(ConfigError):
        local_weights(str(tmp_path), "yolo_weights")  # a directory is not a weights file
    f = tmp_path / "yolov8x.pt"
    f.write_bytes(b"\0")
    assert local_weights(str(f), "yolo_weights") == f
    assert local_weights("yolov8x.pt", "yolo_weights") == Path("yolov8x.pt")  # now it exists in the cwd


# ----------------------------------------------------------------------------- class mapping


def test_coco_class_id_maps_every_target_by_name() -> None:
    expected = {"chair": 56, "sofa": 57, "plant": 58, "bed": 59, "toilet": 61, "tv_monitor": 62}
    assert {t: coco_class_id(t, COCO80_NAMES) for t in NATURAL_NAMES} == expected
    assert {t: COCO80[expected[t]] for t in expected} == {
        "chair": "chair", "sofa": "couch", "plant": "potted plant", "bed": "bed", "toilet": "toilet", "tv_monitor": "tv"
    }
    # a custom model with other ids, given as a list of names
    assert coco_class_id("tv_monitor", ["tv", "couch"]) == 0
    assert coco_class_id("sofa", ["tv", "couch"]) == 1


def test_coco_class_id_placeholder_names_fall_back_to_coco80_order() -> None:
    placeholders = {i: str(i) for i in range(80)}  # what a model built from a YAML carries
    assert coco_class_id("plant", placeholders) == 58
    assert coco_class_id("toilet", None) == 61


def test_coco_class_id_errors() -> None:
    with pytest.raises(ConfigError, match="potted plant"):
        coco_class_id("plant", {0: "person", 1: "chair"})
    with pytest.raises(ConfigError):  # 80 classes with COCO names but the target missing: no guessing
        coco_class_id("bed", {**COCO80_NAMES, 59: "cot"})
    with pytest.raises(ValueError, match="unknown target"):
        coco_class_id("sink", COCO80_NAMES)


# ----------------------------------------------------------------------------- results -> arrays


def test_boxes_and_masks_from_result() -> None:
    r = _result([[1, 2, 3, 4], [5, 6, 7, 8]], [56, 3], [0.9, 0.4], masks=np.ones((2, 6, 8), dtype=np.float32))
    xyxy, cls, conf = boxes_from_result(r)
    assert xyxy.shape == (2, 4) and xyxy.dtype == np.float64
    np.testing.assert_array_equal(xyxy[1], [5, 6, 7, 8])
    assert cls.dtype == np.int64 and cls.tolist() == [56, 3]
    np.testing.assert_allclose(conf, [0.9, 0.4], rtol=1e-6)
    m = masks_from_result(r)
    assert m is not None and m.shape == (2, 6, 8)


def test_empty_and_missing_fields() -> None:
    xyxy, cls, conf = boxes_from_result(_result(np.zeros((0, 4)), [], []))
    assert xyxy.shape == (0, 4) and cls.shape == (0,) and conf.shape == (0,)
    xyxy, _, _ = boxes_from_result(SimpleNamespace(boxes=None, masks=None))
    assert xyxy.shape == (0, 4)
    assert masks_from_result(_result(np.zeros((0, 4)), [], [])) is None
    with pytest.raises(ValueError, match="inconsistent"):
        boxes_from_result(_result([[0, 0, 1, 1]], [1, 2], [0.5]))


def test_select_boxes_filters_class_and_threshold_best_first() -> None:
    cls = np.array([56, 3, 56, 56, 56])
    conf = np.array([0.55, 0.99, 0.49, 0.8, 0.5])
    assert select_boxes(cls, conf, 56, 0.5).tolist() == [3, 0, 4]  # 0.49 and the class-3 box dropped
    assert select_boxes(cls, conf, 56, 0.9).tolist() == []
    assert select_boxes(cls, conf, 3, 0.0).tolist() == [1]


# ----------------------------------------------------------------------------- geometry


def test_pixel_box_rounds_outwards_and_clips() -> None:
    assert pixel_box(np.array([10.2, 5.0, 20.5, 30.0]), (40, 40)) == (10, 5, 21, 30)
    assert pixel_box(np.array([-3.0, -0.5, 50.1, 12.0]), (10, 48)) == (0, 0, 48, 10)


def test_box_masks_fill_the_rounded_boxes() -> None:
    m = box_masks(np.array([[1.5, 0.0, 3.0, 2.0], [0.0, 3.0, 4.0, 9.0]]), (4, 5))
    assert m.shape == (2, 4, 5) and m.dtype == np.bool_
    expected0 = np.zeros((4, 5), dtype=bool)
    expected0[0:2, 1:3] = True
    np.testing.assert_array_equal(m[0], expected0)
    assert m[1].sum() == 4 and m[1, 3, :4].all()  # rows 3..3 (clipped at H=4), cols 0..3


def test_resize_masks_same_size_thresholds_floats() -> None:
    m = np.array([[[0.2, 0.6], [0.9, 0.5]]], dtype=np.float32)
    out = resize_masks(m, (2, 2))
    np.testing.assert_array_equal(out[0], [[False, True], [True, False]])


def test_resize_masks_plain_upsample() -> None:
    m = np.zeros((1, 2, 3), dtype=bool)
    m[0, 0, 1] = True
    out = resize_masks(m, (4, 6))
    expected = np.zeros((4, 6), dtype=bool)
    expected[0:2, 2:4] = True
    np.testing.assert_array_equal(out[0], expected)


def test_resize_masks_undoes_a_centred_letterbox() -> None:
    # A 4x4 image letterboxed into 8x4 (rows 2..5 are the image), masked where the image's top row is.
    m = np.zeros((1, 8, 4), dtype=bool)
    m[0, 2, :] = True
    m[0, 0:2, :] = True  # padding, must be cropped away
    out = resize_masks(m, (4, 4), padding="center")
    expected = np.zeros((4, 4), dtype=bool)
    expected[0, :] = True
    np.testing.assert_array_equal(out[0], expected)


def test_resize_masks_undoes_a_bottom_right_letterbox() -> None:
    # SAM pads bottom/right: a 2x4 image (H=2, W=4) scaled into an 8x8 square occupies rows 0..3.
    m = np.zeros((1, 8, 8), dtype=bool)
    m[0, 2:4, 0:4] = True  # bottom half, left half of the image
    m[0, 4:, :] = True  # padding
    out = resize_masks(m, (2, 4), padding="bottom_right")
    np.testing.assert_array_equal(out[0], [[False, False, False, False], [True, True, False, False]])


def test_resize_masks_rejects_bad_shape() -> None:
    with pytest.raises(ValueError):
        resize_masks(np.zeros((4, 4)), (4, 4))


def test_to_detections_drops_empty_and_keeps_order() -> None:
    masks = np.zeros((3, 10, 10), dtype=bool)
    masks[0, 2:4, 2:4] = True
    masks[2, 5:9, 1:3] = True
    xyxy = np.array([[2.0, 2.0, 4.0, 4.0], [0.0, 0.0, 5.0, 5.0], [1.0, 5.0, 2.6, 9.0]])
    dets = to_detections("bed", xyxy, np.array([0.9, 0.8, 0.7]), masks)
    assert [d.score for d in dets] == pytest.approx([0.9, 0.7])  # the empty-mask one is dropped
    assert dets[0].category == "bed" and dets[0].box == (2, 2, 4, 4)
    assert dets[1].box == (1, 5, 3, 9)
    np.testing.assert_array_equal(dets[1].mask, masks[2])
    with pytest.raises(ValueError, match="one mask"):
        to_detections("bed", xyxy, np.array([0.9]), masks)


# ----------------------------------------------------------------------------- the adapter


def test_missing_ultralytics_raises_with_the_pip_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ultralytics", None)  # makes `import ultralytics` fail, installed or not
    with pytest.raises(DependencyNotInstalled) as exc:
        UltralyticsDetector(UltralyticsDetectorConfig(yolo_weights="yolov8x.pt"))
    assert 'pip install "semnav[detect]"' in str(exc.value)
    assert "ultralytics" in str(exc.value)
    assert isinstance(exc.value, ImportError) and exc.value.extra == "detect"


class _RecordingYOLO:
    """Records what the adapter passes and answers with fixed Results-shaped arrays."""

    names = COCO80_NAMES

    def __init__(self, result: SimpleNamespace) -> None:
        self.result = result
        self.calls: list[tuple[np.ndarray, dict[str, Any]]] = []

    def predict(self, source: np.ndarray, **kwargs: Any) -> list[SimpleNamespace]:
        self.calls.append((source.copy(), kwargs))
        return [self.result]


class _RecordingSAM:
    def __init__(self, masks: np.ndarray | None) -> None:
        self.masks = masks
        self.calls: list[tuple[np.ndarray, dict[str, Any]]] = []

    def __call__(self, source: np.ndarray, **kwargs: Any) -> list[SimpleNamespace]:
        self.calls.append((source.copy(), kwargs))
        return [SimpleNamespace(masks=None if self.masks is None else SimpleNamespace(data=self.masks))]


@pytest.fixture
def fake_ultralytics(monkeypatch: pytest.MonkeyPatch) -> None:
    """An importable ``ultralytics`` module; models are injected, so it needs no contents."""
    monkeypatch.setitem(sys.modules, "ultralytics", types.ModuleType("ultralytics"))


def _frame() -> np.ndarray:
    rgb = np.zeros((12, 16, 3), dtype=np.uint8)
    rgb[..., 0] = 200  # red
    rgb[..., 2] = 10  # blue
    return rgb


def test_detect_flow_without_sam(fake_ultralytics: None) -> None:
    yolo = _RecordingYOLO(_result([[1.0, 2.0, 5.5, 6.0], [0.0, 0.0, 4.0, 4.0], [8.0, 1.0, 15.0, 11.0]],
                                  [56, 56, 56], [0.6, 0.3, 0.95]))
    det = UltralyticsDetector(UltralyticsDetectorConfig(confidence=0.5, imgsz=320), yolo_model=yolo)
    assert isinstance(det, Detector)
    dets = det.detect(_frame(), "chair")
    (src, kwargs), = yolo.calls
    assert src[0, 0].tolist() == [10, 0, 200]  # BGR, as ultralytics reads numpy sources
    assert kwargs == {"conf": 0.5, "iou": 0.7, "imgsz": 320, "device": "cpu", "classes": [56], "verbose": False}
    assert [d.score for d in dets] == pytest.approx([0.95, 0.6])  # best first, 0.3 dropped
    assert [d.box for d in dets] == [(8, 1, 15, 11), (1, 2, 6, 6)]
    assert dets[1].mask.shape == (12, 16) and dets[1].mask.sum() == 5 * 4  # the box filled
    assert all(d.category == "chair" for d in dets)


def test_detect_prompts_sam_with_kept_boxes(fake_ultralytics: None) -> None:
    yolo = _RecordingYOLO(_result([[1.0, 1.0, 4.0, 4.0], [6.0, 6.0, 9.0, 9.0]], [59, 59], [0.7, 0.9]))
    sam_masks = np.zeros((2, 12, 16), dtype=bool)
    sam_masks[0, 6:8, 6:9] = True  # for the best box (0.9)
    sam_masks[1, 2:3, 2:3] = True
    sam = _RecordingSAM(sam_masks)
    det = UltralyticsDetector(UltralyticsDetectorConfig(target_confidence=(("bed", 0.65),)), yolo_model=yolo,
                              sam_model=sam)
    dets = det.detect(_frame(), "bed")
    (src, kwargs), = sam.calls
    assert src[0, 0].tolist() == [10, 0, 200]
    assert kwargs["bboxes"] == [[6.0, 6.0, 9.0, 9.0], [1.0, 1.0, 4.0, 4.0]]  # in score order
    assert kwargs["conf"] == 0.0  # SAM must not drop masks, or masks and boxes fall out of step
    assert yolo.calls[0][1]["conf"] == 0.65 and yolo.calls[0][1]["classes"] == [59]
    assert [d.box for d in dets] == [(6, 6, 9, 9), (1, 1, 4, 4)]
    np.testing.assert_array_equal(dets[0].mask, sam_masks[0])
    np.testing.assert_array_equal(dets[1].mask, sam_masks[1])


def test_detect_falls_back_to_boxes_when_sam_loses_masks(fake_ultralytics: None, caplog: pytest.LogCaptureFixture) -> None:
    yolo = _RecordingYOLO(_result([[1.0, 1.0, 4.0, 4.0], [6.0, 6.0, 9.0, 9.0]], [62, 62], [0.7, 0.9]))
    sam = _RecordingSAM(np.ones((1, 12, 16), dtype=bool))  # one mask for two boxes
    det = UltralyticsDetector(UltralyticsDetectorConfig(), yolo_model=yolo, sam_model=sam)
    with caplog.at_level(logging.WARNING):
        dets = det.detect(_frame(), "tv_monitor")
    assert "1 masks for 2 boxes" in caplog.text
    assert [int(d.mask.sum()) for d in dets] == [9, 9]


def test_detect_nothing_skips_sam_and_validates_input(fake_ultralytics: None) -> None:
    yolo = _RecordingYOLO(_result(np.zeros((0, 4)), [], []))
    sam = _RecordingSAM(None)
    det = UltralyticsDetector(UltralyticsDetectorConfig(), yolo_model=yolo, sam_model=sam)
    assert det.detect(_frame(), "toilet") == []
    assert sam.calls == []
    with pytest.raises(ValueError, match="uint8"):
        det.detect(_frame().astype(np.float32), "toilet")
    calls = len(yolo.calls)
    assert det.detect(_frame(), "fireplace") == []  # no model class of that name: never detected, YOLO not run
    assert len(yolo.calls) == calls
    assert det.class_id("fireplace") is None
    assert det.class_id("sink") == 71  # a non-ObjectNav category by its COCO name (MP3D's sink)


def test_adapter_refuses_weight_names_that_are_not_files(fake_ultralytics: None, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="never downloads"):
        UltralyticsDetector(UltralyticsDetectorConfig(yolo_weights="yolov8x.pt"))
    with pytest.raises(ConfigError, match="sam_weights"):
        UltralyticsDetector(UltralyticsDetectorConfig(sam_weights="mobile_sam.pt"), yolo_model=_RecordingYOLO(
            _result(np.zeros((0, 4)), [], [])))


# ----------------------------------------------------------------------------- real ultralytics


@needs_ultralytics
def test_real_yolo_from_yaml_end_to_end() -> None:
    from ultralytics import YOLO

    model = YOLO("yolov8n.yaml")  # architecture only, random weights, nothing downloaded
    det = UltralyticsDetector(UltralyticsDetectorConfig(confidence=0.0, imgsz=160), yolo_model=model)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, size=(96, 128, 3), dtype=np.uint8)
    dets = det.detect(rgb, "chair")
    assert det.class_id("chair") == 56
    for d in dets:
        assert d.category == "chair" and 0.0 <= d.score <= 1.0
        assert d.mask.shape == (96, 128) and d.mask.dtype == np.bool_
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 < x1 <= 128 and 0 <= y0 < y1 <= 96
        assert d.mask.sum() == (x1 - x0) * (y1 - y0) and d.mask[y0:y1, x0:x1].all()  # no SAM: the box filled
    assert [d.score for d in dets] == sorted((d.score for d in dets), reverse=True)


@needs_ultralytics
def test_real_results_object_converts() -> None:
    import torch
    from ultralytics.engine.results import Results

    boxes = torch.tensor([[1.0, 2.0, 10.0, 12.0, 0.9, 56.0], [3.0, 3.0, 5.0, 5.0, 0.2, 56.0]])
    masks = torch.zeros((2, 16, 20), dtype=torch.bool)
    masks[0, 2:12, 1:10] = True
    r = Results(np.zeros((16, 20, 3), dtype=np.uint8), path="x.jpg", names=COCO80_NAMES, boxes=boxes, masks=masks)
    xyxy, cls, conf = boxes_from_result(r)
    np.testing.assert_allclose(xyxy[0], [1, 2, 10, 12])
    assert cls.tolist() == [56, 56]
    np.testing.assert_allclose(conf, [0.9, 0.2], rtol=1e-6)
    m = masks_from_result(r)
    assert m is not None and m.shape == (2, 16, 20) and m[0].sum() == 90


def test_as_numpy_reads_torch_tensors_and_array_likes(monkeypatch: pytest.MonkeyPatch) -> None:
    """A tensor of the loaded torch goes through detach/cpu/numpy; anything else through np.asarray."""
    calls: list[str] = []

    class Tensor:
        def __init__(self, a: np.ndarray) -> None:
            self.a = a

        def detach(self) -> Tensor:
            calls.append("detach")
            return self

        def cpu(self) -> Tensor:
            calls.append("cpu")
            return self

        def numpy(self) -> np.ndarray:
            calls.append("numpy")
            return self.a

    fake_torch = types.ModuleType("torch")
    fake_torch.Tensor = Tensor  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "torch", fake_torch)
    a = np.arange(6, dtype=np.float32).reshape(2, 3)
    out = as_numpy(Tensor(a))
    assert calls == ["detach", "cpu", "numpy"] and out is a
    assert as_numpy([[1, 2], [3, 4]]).tolist() == [[1, 2], [3, 4]]
    monkeypatch.delitem(sys.modules, "torch")
    assert as_numpy(a) is a  # no torch loaded: arrays pass through
