"""``LearnedScorer``: the frontier score of a view from its pixels, by the shipped network (extra ``learned``).

The score head of :class:`semnav.pixels.PixelsNet` (one ONNX pass shared with the learned detector)
predicts, per ObjectNav target, how good the view's direction is for finding the target: the training
target (``tools/pixels_data.py``) is ``exp(-(D(q) - min_q' D(q')) / 1.5 m)``, D the simulator's
geodesic distance to the target's nearest view point from the point q reached by walking up to 3 m
along the view (q' the same over 12 directions from the camera). 1: the best way from here. The
scorer reads no label frame; a target outside the six has no head and gets ``neutral`` as a
:class:`~semnav.datatypes.Fallback`.

``floor`` and ``ceiling`` squeeze the head's output affinely into [floor, ceiling] (defaults 0.02
and 0.98, the stand-in scorer's blank-wall base and target-in-view value): the value map and LSP
read a likelihood, never a certain 0 or 1.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.categories import GOAL_ID, lookup
from semnav.datatypes import Fallback, LabelFrames
from semnav.errors import ConfigError
from semnav.interfaces import ScorerBase
from semnav.pixels import PixelsNet, shared_net
from semnav.vlm.image import check_rgb
from semnav.vlm.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LearnedScorerConfig:
    """Settings of :class:`LearnedScorer`.

    Attributes:
        model: path of an ``.onnx`` model ("" : the shipped weights).
        neutral: the fallback for a target the network has no head for, in [0, 1].
        floor: the score of a head output 0, in [0, ceiling).
        ceiling: the score of a head output 1, in (floor, 1].
    """

    model: str = ""
    neutral: float = 0.5
    floor: float = 0.02
    ceiling: float = 0.98

    def __post_init__(self) -> None:
        if not 0.0 <= self.neutral <= 1.0:
            raise ConfigError(f"neutral must be in [0, 1], got {self.neutral}")
        if not 0.0 <= self.floor < self.ceiling <= 1.0:
            raise ConfigError(f"need 0 <= floor < ceiling <= 1, got floor={self.floor}, ceiling={self.ceiling}")


class LearnedScorer(ScorerBase):
    """:class:`~semnav.interfaces.FrontierScorer` from pixels (see the module docstring)."""

    config_cls = LearnedScorerConfig

    def __init__(self, config: LearnedScorerConfig | None = None, net: PixelsNet | None = None) -> None:
        self.config = config if config is not None else LearnedScorerConfig()
        self._net = net if net is not None else shared_net(self.config.model or None)
        self._usage = UsageCounter()
        self._warned: set[str] = set()

    @classmethod
    def from_config(cls, config: LearnedScorerConfig) -> LearnedScorer:
        """Build from a :class:`LearnedScorerConfig`."""
        return cls(config)

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters (``calls`` and ``failures`` only)."""
        return self._usage.snapshot()

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Likelihood in [floor, ceiling] of finding ``target`` by moving in this (H, W, 3) uint8 view's direction."""
        check_rgb(rgb)
        self._usage.add(calls=1)
        c = self.config
        category = lookup(target)
        if category is None or category not in GOAL_ID:
            self._usage.add(failures=1)
            if target not in self._warned:
                self._warned.add(target)
                log.warning("LearnedScorer has no head for %r; returning neutral %.3f", target, c.neutral)
            return Fallback(c.neutral)
        raw = float(self._net(rgb).scores[GOAL_ID[category]])
        return c.floor + (c.ceiling - c.floor) * min(1.0, max(0.0, raw))


__all__ = ["LearnedScorer", "LearnedScorerConfig"]
