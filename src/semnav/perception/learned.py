"""``LearnedDetector``: detections from pixels alone, by the shipped segmentation network (extra ``learned``).

The RGB frame goes through :class:`semnav.pixels.PixelsNet` (one ONNX pass at 160 x 120, shared with
the learned scorer); for the target's class the pixels whose probability is at least
``pixel_threshold`` are split into instances by 8-connected components. A component of at least
``min_area_frac`` of the image whose mean probability is at least ``min_score`` becomes a
:class:`~semnav.datatypes.Detection` (score: that mean probability; mask: the component resized to the
frame's size, nearest neighbour; box: the mask's). It reads no label frame. Depth reaches a detection
only through the goal-point extractor, like every detector's (a component that spans two objects at
different depths gets the goal point of the nearer, which the extractor picks).

Targets: the six ObjectNav categories (:data:`semnav.pixels.CLASSES`); :meth:`LearnedDetector.knows`
is False for any other name (the agent then finds it by its scores alone).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.categories import GOAL_ID, lookup
from semnav.datatypes import Detection, LabelFrames
from semnav.errors import ConfigError
from semnav.interfaces import DetectorBase
from semnav.pixels import PixelsNet, shared_net


@dataclass(frozen=True)
class LearnedDetectorConfig:
    """Knobs of the learned detector.

    The defaults were chosen on the check split of the training side (16 procedural houses of data seed 2 and
    three ProcTHOR train houses kept out of training; ``tools/pixels_eval.py``), as the best mean frame-level F1
    of the six targets over (0.3, 0.3), (0.4, 0.4), (0.5, 0.5), (0.4, 0.55), (0.5, 0.65), (0.5, 0.75), (0.6, 0.8):
    lower settings find more chairs but take other things for toilets, TVs and beds.

    Attributes:
        model: path of an ``.onnx`` model ("" : the shipped weights, ``semnav/data/pixels/pixels.onnx``).
        pixel_threshold: class probability from which a pixel is the target's, in (0, 1).
        min_score: smallest mean probability of a component to be reported, in [0, 1].
        min_area_frac: smallest component, as a fraction of the image's pixels, in [0, 1).
    """

    model: str = ""
    pixel_threshold: float = 0.6
    min_score: float = 0.8
    min_area_frac: float = 0.0015

    def __post_init__(self) -> None:
        if not 0.0 < self.pixel_threshold < 1.0:
            raise ConfigError(f"pixel_threshold must be in (0, 1), got {self.pixel_threshold}")
        if not 0.0 <= self.min_score <= 1.0:
            raise ConfigError(f"min_score must be in [0, 1], got {self.min_score}")
        if not 0.0 <= self.min_area_frac < 1.0:
            raise ConfigError(f"min_area_frac must be in [0, 1), got {self.min_area_frac}")


def components(prob: NDArray[np.float32], config: LearnedDetectorConfig) -> list[tuple[NDArray[np.bool_], float]]:
    """The instances of one class's probability map (h, w): (mask (h, w), mean probability), best first."""
    on = (prob >= config.pixel_threshold).astype(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(on, connectivity=8)
    min_px = max(1.0, config.min_area_frac * prob.size)
    out: list[tuple[NDArray[np.bool_], float]] = []
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < min_px:
            continue
        mask = lab == i
        score = float(prob[mask].mean())
        if score >= config.min_score:
            out.append((mask, score))
    out.sort(key=lambda t: -t[1])
    return out


def _box(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


class LearnedDetector(DetectorBase):
    """Detector from pixels (see the module docstring).

    Args:
        config: its knobs.
        net: the network (default: the process's shared one of ``config.model``).
    """

    config_cls = LearnedDetectorConfig

    def __init__(self, config: LearnedDetectorConfig = LearnedDetectorConfig(), net: PixelsNet | None = None) -> None:
        self.config = config
        self._net = net if net is not None else shared_net(config.model or None)

    @classmethod
    def from_config(cls, config: LearnedDetectorConfig) -> LearnedDetector:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def knows(self, target: str) -> bool:
        """Whether ``target`` names one of the network's classes (the six ObjectNav targets)."""
        category = lookup(target)
        return category is not None and category in GOAL_ID

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detections of ``target`` in an (H, W, 3) uint8 frame (``labels`` are ignored), best first."""
        category = lookup(target)
        if category is None or category not in GOAL_ID:
            return []
        out = self._net(rgb)
        prob = out.probs[1 + GOAL_ID[category]]
        h, w = rgb.shape[:2]
        dets = []
        for small, score in components(prob, self.config):
            mask = small if small.shape == (h, w) else \
                cv2.resize(small.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST).astype(bool)
            if mask.any():
                dets.append(Detection(target, score, mask, _box(mask)))
        return dets


__all__ = ["LearnedDetector", "LearnedDetectorConfig", "components"]
