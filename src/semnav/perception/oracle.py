"""``GroundTruthDetector``: detections read from the simulator's semantic/instance frames.

A stand-in for YOLO + MobileSAM on the embedded simulator. It sees exactly what the camera sees:
each visible instance of the target whose mask covers at least ``min_area_frac`` of the image and
whose median depth is within ``max_range_m`` is detected. ``miss_rate`` drops true detections at
random; ``false_positive_rate`` reports, at random, the largest visible non-target object as the
target, so that stop logic meets wrong detections. Randomness is seeded per instance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Detection, LabelFrames

_NON_OBJECT = {SEMANTIC_ID[c] for c in ("wall", "floor", "ceiling", "door_frame", "window")}


@dataclass(frozen=True)
class GroundTruthDetectorConfig:
    """Knobs of the ground-truth detector.

    Attributes:
        min_area_frac: smallest mask, as a fraction of the image's pixels.
        max_range_m: farthest detection (median depth of the mask), metres.
        miss_rate: probability of dropping each true detection, per frame.
        false_positive_rate: probability, per frame, of reporting a non-target object as the target.
        seed: RNG seed for misses and false positives.
    """

    min_area_frac: float = 0.0015
    max_range_m: float = 5.0
    miss_rate: float = 0.0
    false_positive_rate: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("miss_rate", "false_positive_rate"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")


def _box(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


class GroundTruthDetector:
    """Detector from simulator labels (see module docstring)."""

    config_cls = GroundTruthDetectorConfig
    needs_labels = True  # reads Privileged.labels: simulator only

    def __init__(self, config: GroundTruthDetectorConfig = GroundTruthDetectorConfig()) -> None:
        self.config = config
        self._rng = np.random.default_rng(config.seed)

    @classmethod
    def from_config(cls, config: GroundTruthDetectorConfig) -> GroundTruthDetector:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def reset(self) -> None:
        """Restart the random stream (call at each episode start for reproducible episodes)."""
        self._rng = np.random.default_rng(self.config.seed)

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detections of ``target`` in this frame; ``labels`` are required (simulator only)."""
        if labels is None:
            raise ValueError("GroundTruthDetector needs the simulator's label frames (info['labels'])")
        if target not in SEMANTIC_ID:  # a category our worlds never hold: nothing to see
            return []
        cfg = self.config
        sem, inst = labels.semantic, labels.instance
        min_px = cfg.min_area_frac * sem.size
        out: list[Detection] = []
        tid = SEMANTIC_ID[target]
        ids = np.unique(inst[(sem == tid) & (inst > 0)])
        for i in ids:
            mask = (inst == i) & (sem == tid)
            if mask.sum() < min_px or not self._in_range(mask, labels):
                continue
            if cfg.miss_rate > 0 and self._rng.random() < cfg.miss_rate:
                continue
            out.append(Detection(target, 1.0, mask, _box(mask)))
        if cfg.false_positive_rate > 0 and self._rng.random() < cfg.false_positive_rate:
            others = (inst > 0) & (sem != tid) & ~np.isin(sem, list(_NON_OBJECT))
            if others.any():
                vals, counts = np.unique(inst[others], return_counts=True)
                j = int(vals[np.argmax(counts)])
                mask = (inst == j) & others
                if mask.sum() >= min_px and self._in_range(mask, labels):
                    out.append(Detection(target, 0.6, mask, _box(mask)))
        return out

    def _in_range(self, mask: NDArray[np.bool_], labels: LabelFrames) -> bool:
        if labels.depth_m is None:
            return True
        d = labels.depth_m[mask]
        d = d[np.isfinite(d)]
        return d.size > 0 and float(np.median(d)) <= self.config.max_range_m
