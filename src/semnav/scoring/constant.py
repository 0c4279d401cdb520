"""A scorer that answers the same likelihood for every view (a no-semantics baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import LabelFrames
from semnav.errors import ConfigError
from semnav.interfaces import ScorerBase
from semnav.vlm.image import check_rgb
from semnav.vlm.usage import UsageCounter, VLMUsage


@dataclass(frozen=True)
class ConstantConfig:
    """Settings of :class:`ConstantScorer`.

    Attributes:
        value: the likelihood in [0, 1] returned for every view.
    """

    value: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 <= self.value <= 1.0:
            raise ConfigError(f"value must be in [0, 1], got {self.value}")


class ConstantScorer(ScorerBase):
    """:class:`~semnav.interfaces.FrontierScorer` returning ``config.value`` (frontier choice then
    rests on distances alone: an ablation without semantics).

    >>> ConstantScorer(ConstantConfig(0.3)).score(np.zeros((2, 2, 3), np.uint8), "bed")
    0.3
    """

    config_cls = ConstantConfig

    def __init__(self, config: ConstantConfig | None = None) -> None:
        self.config = config if config is not None else ConstantConfig()
        self._usage = UsageCounter()

    @classmethod
    def from_config(cls, config: ConstantConfig) -> ConstantScorer:
        """Build from a :class:`ConstantConfig`."""
        return cls(config)

    def __repr__(self) -> str:
        return f"ConstantScorer(value={self.config.value})"

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters (``calls`` only)."""
        return self._usage.snapshot()

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Return ``config.value`` for an (H, W, 3) uint8 view (ValueError if malformed)."""
        check_rgb(rgb)
        self._usage.add(calls=1)
        return self.config.value
