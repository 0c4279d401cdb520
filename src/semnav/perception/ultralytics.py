"""``UltralyticsDetector``: YOLO boxes for COCO classes, masks from SAM / MobileSAM (optional extra).

The real-image counterpart of :class:`semnav.perception.oracle.GroundTruthDetector`, as in VLFM
(YOLO for COCO classes, MobileSAM prompted with each box for its mask). Needs the ``detect`` extra
(``pip install "semnav[detect]"``); ``ultralytics`` is imported only when a detector is built, so
``import semnav`` works without it.

Pipeline for one (H, W, 3) uint8 RGB frame and a target category:

1. The frame is flipped to BGR: ultralytics treats an ``np.ndarray`` source as OpenCV's HWC BGR
   uint8 (docs "Inference sources": "numpy ... HWC format with BGR channels uint8 (0-255)"; both
   the YOLO and the SAM predictors reverse the channels to RGB in ``preprocess``). Passing RGB
   unflipped silently swaps red and blue.
2. YOLO runs restricted to the target's COCO class (``classes=[id]``) at the configured
   confidence, NMS IoU, input size and device. Its ``boxes.xyxy`` are in pixels of the original
   frame (ultralytics undoes its letterbox).
3. Boxes of the target's class at or above the target's threshold are kept, best first.
4. With SAM weights, SAM / MobileSAM is prompted with all kept boxes at once
   (``sam(image, bboxes=...)``); its ``masks.data`` (N, H, W) come back at the frame's size, one
   per box in prompt order. Without SAM, each mask is its box filled.
5. Each kept box becomes a :class:`~semnav.datatypes.Detection` (score = YOLO confidence, box rounded
   outwards to whole pixels, mask (H, W) bool); detections whose mask is empty are dropped.

Weights are never downloaded: ultralytics fetches any *name* it does not find on disk (e.g.
``"yolov8x.pt"``), so weights must be given as paths to existing local files (a ``.yaml`` model
file builds an untrained model), or model objects injected. A SAM file must keep ultralytics'
file name (``mobile_sam.pt``, ``sam_b.pt``, ``sam2_t.pt``, ...): ultralytics picks the
architecture from it.

Open vocabulary (``open_vocabulary=True``): with a YOLO-World file (``yolov8s-world.pt``,
``yolov8s-worldv2.pt``, ... ; ultralytics builds a YOLO-World model from a file name containing
``-world``), the vocabulary is set to the target's natural name with ``model.set_classes([name])``
whenever the target changes (class 0 is then the target), so any category can be looked for: MP3D's
21, a robot's own. ``set_classes`` encodes the name with YOLO-World's CLIP text encoder, which
ultralytics fetches on first use unless it is cached.

The plumbing (class mapping, reading the ``Results`` fields, filtering, mask resizing, conversion
to detections) lives in the module-level functions below, which take numpy arrays shaped like the
``Results`` fields and run without ultralytics.
"""

from __future__ import annotations

import importlib
import logging
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.categories import COCO_CLASSES, NATURAL_NAMES, TARGET_CATEGORIES, lookup, names_of, natural_name
from semnav.datatypes import Detection, LabelFrames
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.interfaces import DetectorBase

log = logging.getLogger(__name__)

COCO80_CLASS_ID: dict[str, int] = {NATURAL_NAMES[t]: COCO_CLASSES.index(NATURAL_NAMES[t]) for t in TARGET_CATEGORIES}
"""Index of the COCO names of :data:`~semnav.categories.NATURAL_NAMES` in the standard 80-class COCO
order (used when a model has no names)."""


@dataclass(frozen=True)
class UltralyticsDetectorConfig:
    """Settings of :class:`UltralyticsDetector`.

    Attributes:
        yolo_weights: path to an existing local YOLO file (``.pt``, or a model ``.yaml`` for an
            untrained model); required unless a YOLO model object is injected. Never a bare name
            to download.
        sam_weights: path to an existing local SAM / MobileSAM ``.pt`` (ultralytics' file name,
            e.g. ``mobile_sam.pt``); None: each mask is its box filled.
        confidence: minimum YOLO confidence in [0, 1] of a kept box. VLFM keeps COCO-class
            detections only above 0.8 (its ``coco_threshold``; 0.4 for its open-vocabulary
            detector); 0.5 trades a few more false positives, which the goal tracker sheds, for
            earlier sightings. Per-target values go in ``target_confidence``.
        target_confidence: ``((target, threshold), ...)`` overriding ``confidence`` per target,
            e.g. ``(("chair", 0.8),)``.
        iou: IoU threshold of YOLO's non-maximum suppression, in (0, 1].
        device: torch device string for both models ("cpu", "cuda:0", ...).
        imgsz: YOLO inference size in pixels (long side; ultralytics rounds it to its stride).
        open_vocabulary: the YOLO model is a YOLO-World (open-vocabulary) model: its vocabulary is
            set to the target's natural name (``model.set_classes``) instead of looking the target up
            among fixed COCO classes. VLFM keeps open-vocabulary detections above 0.4.
    """

    yolo_weights: str | None = None
    sam_weights: str | None = None
    confidence: float = 0.5
    target_confidence: tuple[tuple[str, float], ...] = ()
    iou: float = 0.7
    device: str = "cpu"
    imgsz: int = 640
    open_vocabulary: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.confidence <= 1.0:
            raise ConfigError(f"confidence must be in [0, 1], got {self.confidence}")
        pairs = tuple((str(t), float(v)) for t, v in self.target_confidence)
        for target, value in pairs:
            if target not in TARGET_CATEGORIES:
                raise ConfigError(f"target_confidence: unknown target {target!r}; expected one of {TARGET_CATEGORIES}")
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"target_confidence[{target!r}] must be in [0, 1], got {value}")
        object.__setattr__(self, "target_confidence", pairs)
        if not 0.0 < self.iou <= 1.0:
            raise ConfigError(f"iou must be in (0, 1], got {self.iou}")
        if int(self.imgsz) != self.imgsz or self.imgsz <= 0:
            raise ConfigError(f"imgsz must be a positive integer, got {self.imgsz}")
        if not self.device:
            raise ConfigError("device must be a non-empty torch device string, e.g. 'cpu'")

    def threshold(self, target: str) -> float:
        """Confidence threshold for ``target`` (its override, else ``confidence``)."""
        return dict(self.target_confidence).get(target, self.confidence)


# --------------------------------------------------------------------------------------------
# Plumbing: pure numpy, testable without ultralytics.
# --------------------------------------------------------------------------------------------


def local_weights(path: str | None, what: str) -> Path:
    """Check that ``path`` names an existing local file (so ultralytics will not download it).

    Args:
        path: the configured weights path.
        what: the config field, for the message.

    Returns:
        The path.

    Raises:
        ConfigError: ``path`` is None, or no such file exists.
    """
    if not path:
        raise ConfigError(f"{what} is required (a local weights file) unless a model object is passed")
    p = Path(path).expanduser()
    if not p.is_file():
        raise ConfigError(
            f"{what}={path!r} is not an existing file; give the path of a local weights file "
            "(semnav never downloads weights)"
        )
    return p


def class_table(names: Mapping[int, str] | Sequence[str] | None) -> dict[int, str]:
    """A model's class names (``model.names``: id -> name, or a list) as ``{id: name}``; ``{}`` for None.

    >>> class_table(["person", "bicycle"])
    {0: 'person', 1: 'bicycle'}
    """
    if names is None:
        return {}
    if isinstance(names, Mapping):
        return {int(k): str(v) for k, v in names.items()}
    return dict(enumerate(map(str, names)))


def coco_class_id(target: str, names: Mapping[int, str] | Sequence[str] | None) -> int:
    """The model class id that detects ``target``.

    Args:
        target: an ObjectNav target category.
        names: the model's class names (``model.names``: id -> name, or a list). When None, or
            when the model has 80 classes none of which carries a COCO name (a model built from
            a YAML has placeholder names "0", "1", ...), the standard COCO-80 order is assumed.

    Returns:
        The class id.

    Raises:
        ValueError: ``target`` is not a target category.
        ConfigError: the model's classes do not include the target's COCO name.

    >>> coco_class_id("plant", {0: "person", 58: "potted plant"})
    58
    >>> coco_class_id("sofa", None)
    57
    """
    if target not in NATURAL_NAMES:
        raise ValueError(f"unknown target {target!r}; expected one of {TARGET_CATEGORIES}")
    coco = NATURAL_NAMES[target]
    table = class_table(names)
    for cid in sorted(table):
        if table[cid] == coco:
            return cid
    if names is None or (len(table) == 80 and not set(table.values()) & set(COCO80_CLASS_ID)):
        log.warning("model has no COCO class names; assuming the standard COCO-80 class order")
        return COCO80_CLASS_ID[coco]
    raise ConfigError(f"the YOLO model has no class {coco!r} (for target {target!r})")


def as_numpy(x: Any) -> NDArray[Any]:
    """A torch tensor (any device) or array-like as a numpy array.

    A tensor can only exist once torch is imported, so torch is looked up among the loaded modules and
    never imported here (stand-in models answer with numpy arrays).
    """
    torch = sys.modules.get("torch")
    if torch is not None and isinstance(x, torch.Tensor):
        return np.asarray(x.detach().cpu().numpy())
    return np.asarray(x)


def boxes_from_result(result: Any) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Read the boxes of one ultralytics ``Results`` (or any object with the same fields).

    Args:
        result: has ``boxes`` (None, or with ``xyxy`` (N, 4), ``cls`` (N,), ``conf`` (N,)); an ultralytics
            ``Results`` always has the attribute (None for a model without boxes).

    Returns:
        ``(xyxy, cls, conf)``: (N, 4) float64 pixel corners (x0, y0, x1, y1) in the original
        image, (N,) int64 class ids, (N,) float64 confidences. N may be 0.
    """
    boxes = result.boxes
    if boxes is None:
        return np.zeros((0, 4)), np.zeros(0, dtype=np.int64), np.zeros(0)
    xyxy = as_numpy(boxes.xyxy).astype(np.float64).reshape(-1, 4)
    cls = as_numpy(boxes.cls).astype(np.int64).reshape(-1)
    conf = as_numpy(boxes.conf).astype(np.float64).reshape(-1)
    if not len(xyxy) == len(cls) == len(conf):
        raise ValueError(f"inconsistent boxes: {len(xyxy)} xyxy, {len(cls)} cls, {len(conf)} conf")
    return xyxy, cls, conf


def masks_from_result(result: Any) -> NDArray[np.float32] | None:
    """Read the masks of one ultralytics ``Results``: (N, h, w) float32 from ``masks.data``, or None.

    ``Results.masks`` is None for a model without masks (and for SAM given no prompt).
    """
    masks = result.masks
    if masks is None:
        return None
    data = as_numpy(masks.data).astype(np.float32)
    return data.reshape((-1, *data.shape[-2:]))


def select_boxes(
    cls: NDArray[np.integer[Any]], conf: NDArray[np.floating[Any]], class_id: int, threshold: float
) -> NDArray[np.int64]:
    """Indices of the boxes of ``class_id`` with confidence >= ``threshold``, best first.

    Args:
        cls: (N,) class ids.
        conf: (N,) confidences.
        class_id: the wanted class.
        threshold: minimum confidence.

    Returns:
        (K,) int64 indices into the N boxes, by decreasing confidence (ties: original order).

    >>> select_boxes(np.array([3, 56, 56]), np.array([0.9, 0.6, 0.7]), 56, 0.5).tolist()
    [2, 1]
    """
    idx = np.flatnonzero((np.asarray(cls) == class_id) & (np.asarray(conf) >= threshold))
    order = np.argsort(-np.asarray(conf)[idx], kind="stable")
    return idx[order].astype(np.int64)


def resize_masks(
    masks: NDArray[Any], shape: tuple[int, int], padding: Literal["none", "center", "bottom_right"] = "none"
) -> NDArray[np.bool_]:
    """Bring (N, h, w) masks to the image size (H, W), undoing a letterbox if there was one.

    Args:
        masks: (N, h, w) bool, or float (values > 0.5 are inside).
        shape: (H, W) image size in pixels.
        padding: where a letterbox padded the image the masks were computed on: "center" (YOLO's
            letterbox), "bottom_right" (SAM's), or "none" (plain stretch). The padded strip,
            found from the aspect ratios, is cropped before resizing.

    Returns:
        (N, H, W) bool, nearest-neighbour resized.
    """
    m = np.asarray(masks)
    if m.ndim != 3:
        raise ValueError(f"masks must be (N, h, w), got shape {m.shape}")
    H, W = int(shape[0]), int(shape[1])
    binary = (m > 0.5) if m.dtype != np.bool_ else m
    n, mh, mw = binary.shape
    if (mh, mw) == (H, W):
        return binary.copy()
    if padding != "none":
        gain = min(mh / H, mw / W)
        pad_w, pad_h = mw - W * gain, mh - H * gain
        if padding == "center":
            top, left = int(pad_h / 2), int(pad_w / 2)
            bottom, right = int(mh - pad_h / 2), int(mw - pad_w / 2)
        else:
            top, left, bottom, right = 0, 0, int(mh - pad_h), int(mw - pad_w)
        binary = binary[:, top:bottom, left:right]
    out = np.zeros((n, H, W), dtype=np.bool_)
    for i in range(n):
        out[i] = cv2.resize(binary[i].astype(np.uint8), (W, H), interpolation=cv2.INTER_NEAREST) > 0
    return out


def pixel_box(xyxy: NDArray[np.floating[Any]], shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """Round a float (x0, y0, x1, y1) box outwards to whole pixels, inclusive-exclusive, clipped to (H, W).

    >>> pixel_box(np.array([10.2, 5.0, 20.5, 30.9]), (24, 640))
    (10, 5, 21, 24)
    """
    H, W = int(shape[0]), int(shape[1])
    x0, y0, x1, y1 = (float(v) for v in np.asarray(xyxy).reshape(4))
    return (
        min(max(math.floor(x0), 0), W),
        min(max(math.floor(y0), 0), H),
        min(max(math.ceil(x1), 0), W),
        min(max(math.ceil(y1), 0), H),
    )


def box_masks(xyxy: NDArray[np.floating[Any]], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """Each box filled: (N, 4) pixel boxes -> (N, H, W) bool masks (boxes rounded as :func:`pixel_box`)."""
    boxes = np.asarray(xyxy, dtype=np.float64).reshape(-1, 4)
    out = np.zeros((len(boxes), int(shape[0]), int(shape[1])), dtype=np.bool_)
    for i, b in enumerate(boxes):
        x0, y0, x1, y1 = pixel_box(b, shape)
        out[i, y0:y1, x0:x1] = True
    return out


def to_detections(
    target: str, xyxy: NDArray[np.floating[Any]], conf: NDArray[np.floating[Any]], masks: NDArray[np.bool_]
) -> list[Detection]:
    """Kept boxes and their masks -> detections, dropping those with an empty mask or box.

    Args:
        target: the target category the boxes are of.
        xyxy: (K, 4) pixel boxes in the image.
        conf: (K,) confidences in [0, 1].
        masks: (K, H, W) bool masks, one per box.

    Returns:
        Detections in the input order.
    """
    boxes = np.asarray(xyxy, dtype=np.float64).reshape(-1, 4)
    if not len(boxes) == len(conf) == len(masks):
        raise ValueError(f"need one mask and score per box, got {len(boxes)} boxes, {len(conf)} scores, {len(masks)} masks")
    shape = (int(masks.shape[1]), int(masks.shape[2])) if len(masks) else (0, 0)
    out: list[Detection] = []
    for b, s, m in zip(boxes, conf, masks):
        box = pixel_box(b, shape)
        if box[2] <= box[0] or box[3] <= box[1] or not m.any():
            log.debug("dropping %s detection with an empty box or mask: %s", target, box)
            continue
        out.append(Detection(target, float(s), m, box))
    return out


# --------------------------------------------------------------------------------------------
# The adapter.
# --------------------------------------------------------------------------------------------


def _import_ultralytics() -> ModuleType:
    try:
        return importlib.import_module("ultralytics")
    except ImportError as e:
        raise DependencyNotInstalled("UltralyticsDetector", "detect", "ultralytics") from e


class UltralyticsDetector(DetectorBase):
    """YOLO + SAM / MobileSAM detector through ultralytics (see module docstring).

    Args:
        config: weights, thresholds and device.
        yolo_model: an ultralytics ``YOLO`` (or compatible: ``names``, ``predict``, and
            ``set_classes`` for ``open_vocabulary``) object to use instead of loading ``config.yolo_weights``.
        sam_model: an ultralytics ``SAM`` object to use instead of loading ``config.sam_weights``.

    Raises:
        DependencyNotInstalled: ultralytics is not installed.
        ConfigError: a weights path is missing or not an existing file.
    """

    config_cls = UltralyticsDetectorConfig
    needs_labels = False

    @classmethod
    def from_config(cls, config: UltralyticsDetectorConfig) -> UltralyticsDetector:
        """Build from its config (the registry's constructor; loads the weights)."""
        return cls(config)

    def __init__(self, config: UltralyticsDetectorConfig, yolo_model: Any = None, sam_model: Any = None) -> None:
        ul = _import_ultralytics()
        self.config = config
        if yolo_model is None:
            yolo_path = local_weights(config.yolo_weights, "yolo_weights")
            yolo_model = ul.YOLO(str(yolo_path))
        if sam_model is None and config.sam_weights:
            sam_path = local_weights(config.sam_weights, "sam_weights")
            sam_model = ul.SAM(str(sam_path))
        self.yolo = yolo_model
        self.sam = sam_model
        self._class_ids: dict[str, int | None] = {}
        self._vocabulary: str | None = None

    def knows(self, target: str) -> bool:
        """Whether the model has a class for ``target`` (:meth:`class_id`)."""
        return self.class_id(target) is not None

    def class_id(self, target: str) -> int | None:
        """The YOLO class id of ``target``, cached; None when the model cannot detect it.

        ``target`` is a name as typed ("couch", "Trash can"): the vocabulary gives its category
        (:func:`semnav.categories.lookup`). The six ObjectNav targets go through :func:`coco_class_id`.
        Any other category (MP3D's ``sink``, ProcTHOR's ``garbage_can``, ...) is looked up by each of its
        names (:func:`semnav.categories.names_of`: natural name first, then synonyms) among the model's
        class names (COCO-80's when the model has none); a name that is no category, by itself. A target
        the model has no class for is never detected (the agent finds it by the VLM's scores alone).

        With ``open_vocabulary``, the model's vocabulary becomes the target's natural name alone
        (``set_classes``, when the target changes) and the id is 0.

        Raises:
            ConfigError: ``open_vocabulary`` with a model that has no ``set_classes`` (not YOLO-World).
        """
        if self.config.open_vocabulary:
            return self._vocabulary_id(target)
        if target not in self._class_ids:
            category = lookup(target)
            if category in NATURAL_NAMES:
                self._class_ids[target] = coco_class_id(category, self.yolo.names)
            else:
                table = class_table(self.yolo.names) or dict(enumerate(COCO_CLASSES))
                want = names_of(category) if category is not None else (target, target.replace("_", " "))
                found = [cid for name in want for cid in sorted(table) if table[cid] == name]
                self._class_ids[target] = found[0] if found else None
                if not found:
                    log.warning("the YOLO model has no class for %r: it will not be detected", target)
        return self._class_ids[target]

    def _vocabulary_id(self, target: str) -> int:
        name = natural_name(target)
        if self._vocabulary != name:
            set_classes = getattr(self.yolo, "set_classes", None)
            if not callable(set_classes):
                raise ConfigError("open_vocabulary needs a YOLO-World model (e.g. yolov8s-world.pt): "
                                  f"{type(self.yolo).__name__} has no set_classes")
            set_classes([name])
            self._vocabulary = name
            log.info("YOLO-World vocabulary set to [%r]", name)
        return 0

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detect ``target`` in an (H, W, 3) uint8 RGB image; ``labels`` are ignored.

        Returns:
            Detections, best score first, each with an (H, W) bool mask and a pixel box.

        Raises:
            ValueError: ``rgb`` is not (H, W, 3) uint8.
            ConfigError: the YOLO model has no class for one of the six ObjectNav targets.
        """
        img = np.asarray(rgb)
        if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            raise ValueError(f"rgb must be (H, W, 3) uint8, got {img.shape} {img.dtype}")
        cid = self.class_id(target)
        if cid is None:
            return []
        thr = self.config.threshold(target)
        shape = (img.shape[0], img.shape[1])
        bgr = np.ascontiguousarray(img[..., ::-1])  # ultralytics reads numpy sources as BGR
        cfg = self.config
        results = self.yolo.predict(
            bgr, conf=thr, iou=cfg.iou, imgsz=cfg.imgsz, device=cfg.device, classes=[cid], verbose=False
        )
        xyxy, cls, conf = boxes_from_result(results[0])
        keep = select_boxes(cls, conf, cid, thr)
        if len(keep) == 0:
            return []
        boxes, scores = xyxy[keep], conf[keep]
        masks = self._masks(bgr, boxes, shape)
        return to_detections(target, boxes, scores, masks)

    def _masks(self, bgr: NDArray[np.uint8], boxes: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.bool_]:
        """(K, H, W) masks for the (K, 4) boxes: SAM prompted with the boxes, else the boxes filled."""
        if self.sam is None:
            return box_masks(boxes, shape)
        # conf=0.0: SAM's postprocess drops masks whose predicted quality is below ``conf`` (0.25 by
        # default), which would break the one-mask-per-box order.
        res = self.sam(bgr, bboxes=boxes.tolist(), device=self.config.device, conf=0.0, verbose=False)
        data = masks_from_result(res[0]) if res else None
        if data is None or len(data) != len(boxes):
            got = 0 if data is None else len(data)
            log.warning("SAM returned %d masks for %d boxes; using the boxes as masks", got, len(boxes))
            return box_masks(boxes, shape)
        return resize_masks(data, shape, padding="bottom_right")
