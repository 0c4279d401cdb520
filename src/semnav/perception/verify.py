"""Detection verification: one yes/no question about the crop of a detection before the agent commits.

The agent asks its verifier when a goal is first confirmed and again before it STOPs there
(:class:`~semnav.agents.semnav.SemNavAgent`); a "no" rejects the goal, and a second "no" about the
same place bans it for the episode, so a persistent false positive (an armchair called a sofa from
every view) is not walked back to. A verifier that has no usable answer returns None and the goal
is kept: verification only removes goals.

Verifiers (registered in :data:`semnav.perception.VERIFIERS`, ``agent.verifier.name=...``):

* ``none``: never asks (the paper, ``semnav-paper``).
* ``sim``: the embedded simulator's stand-in for a VLM question. It answers from the crop's ground-truth
  labels: yes when the target's pixels fill at least ``min_fraction`` of the crop, with its own error
  rate (``error_rate``: the answer is flipped with that probability, drawn from a hash of the seed,
  the target and the crop's labels, so the same crop always gets the same answer, like a
  temperature-0 model behind a cache).
* ``openai``: the question ``"Is there a <target> in this image? Answer yes or no."`` about the crop,
  through the shared VLM client (:class:`~semnav.vlm.client.VLMClient`: the scorer's cache,
  retries, usage counters and failure rules; extra ``vlm``).

Crops are the detection's box grown by ``margin`` of its size on each side, clipped to the image.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID, lookup
from semnav.datatypes import LabelFrames
from semnav.interfaces import VerifierBase
from semnav.vlm.prompt import natural_name
from semnav.vlm.usage import UsageCounter, VLMUsage

if TYPE_CHECKING:
    from semnav.vlm.client import VLMClient

VERIFY_PROMPT = "Is there a {target} in this image? Answer yes or no."
"""The question asked about a crop (``{target}``: the category's natural name)."""


def crop_box(box: tuple[int, int, int, int], shape: tuple[int, int], margin: float) -> tuple[int, int, int, int]:
    """``box`` (x0, y0, x1, y1 pixels, exclusive end) grown by ``margin`` of its size per side, clipped to ``shape`` (H, W).

    >>> crop_box((10, 10, 20, 30), (40, 40), 0.5)
    (5, 0, 25, 40)
    """
    x0, y0, x1, y1 = box
    dx, dy = margin * (x1 - x0), margin * (y1 - y0)
    h, w = shape
    return (max(0, int(x0 - dx)), max(0, int(y0 - dy)), min(w, int(np.ceil(x1 + dx))), min(h, int(np.ceil(y1 + dy))))


@dataclass(frozen=True)
class NoVerifierConfig:
    """The ``none`` verifier has no settings."""


class NoVerifier(VerifierBase):
    """Never asks; every goal is kept."""

    config_cls = NoVerifierConfig
    asks = False

    @classmethod
    def from_config(cls, config: NoVerifierConfig) -> NoVerifier:
        """Build (nothing to configure)."""
        return cls()

    def verify(self, rgb: NDArray[np.uint8], box: tuple[int, int, int, int], target: str,
               labels: LabelFrames | None = None) -> bool | None:
        """Always None (no answer: keep the goal)."""
        return None

    def usage(self) -> VLMUsage:
        """No calls."""
        return VLMUsage()


@dataclass(frozen=True)
class SimVerifierConfig:
    """Settings of the simulator's stand-in (``agent.verifier.*`` with ``name=sim``).

    Attributes:
        min_fraction: "yes" when the target's pixels fill at least this share of the crop.
        error_rate: probability that an answer is flipped, in [0, 1].
        margin: the crop is the box grown by this share of its size on each side.
        seed: seed of the error draws.
    """

    min_fraction: float = 0.15
    error_rate: float = 0.1
    margin: float = 0.15
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 < self.min_fraction <= 1.0:
            raise ValueError(f"min_fraction must be in (0, 1], got {self.min_fraction}")
        if not 0.0 <= self.error_rate <= 1.0:
            raise ValueError(f"error_rate must be in [0, 1], got {self.error_rate}")
        if self.margin < 0.0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")


class SimVerifier(VerifierBase):
    """The stand-in: answers from the crop's labels, with its own error rate (module docstring)."""

    config_cls = SimVerifierConfig
    needs_labels = True
    asks = True

    def __init__(self, config: SimVerifierConfig | None = None) -> None:
        self.config = config if config is not None else SimVerifierConfig()
        self._usage = UsageCounter()

    @classmethod
    def from_config(cls, config: SimVerifierConfig) -> SimVerifier:
        """Build from a :class:`SimVerifierConfig`."""
        return cls(config)

    def usage(self) -> VLMUsage:
        """Questions answered (``calls``); failures are questions without labels."""
        return self._usage.snapshot()

    def verify(self, rgb: NDArray[np.uint8], box: tuple[int, int, int, int], target: str,
               labels: LabelFrames | None = None) -> bool | None:
        """Whether the crop of ``box`` shows ``target`` (a name as typed: the vocabulary gives its category);
        None without labels or for a name that is no category."""
        self._usage.add(calls=1)
        category = lookup(target)
        sid = None if category is None else SEMANTIC_ID[category]
        if labels is None or sid is None or category is None:
            self._usage.add(failures=1)
            return None
        c = self.config
        x0, y0, x1, y1 = crop_box(box, labels.semantic.shape[:2], c.margin)
        sem = labels.semantic[y0:y1, x0:x1]
        if sem.size == 0:
            return None
        truth = float(np.mean(sem == sid)) >= c.min_fraction
        h = hashlib.blake2b(digest_size=8)
        h.update(f"{c.seed}|{category}|".encode())
        h.update(np.ascontiguousarray(labels.instance[y0:y1, x0:x1]).tobytes())
        flip = int.from_bytes(h.digest(), "big") / 2.0**64 < c.error_rate
        return truth != flip


@dataclass(frozen=True)
class OpenAIVerifierConfig:
    """Settings of the ``openai`` verifier: the scorer's endpoint settings plus the crop margin.

    Attributes:
        scorer: :class:`~semnav.vlm.client.OpenAIVLMConfig` fields (model, base_url, cache_dir, ...).
        margin: the crop is the box grown by this share of its size on each side.
        prompt_template: the question, with a ``{target}`` placeholder.
    """

    scorer: dict[str, Any] = field(default_factory=dict)
    margin: float = 0.15
    prompt_template: str = VERIFY_PROMPT

    def __post_init__(self) -> None:
        if self.margin < 0.0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")
        if "{target}" not in self.prompt_template:
            raise ValueError("prompt_template needs a {target} placeholder")


class OpenAIVerifier(VerifierBase):
    """The yes/no question through an OpenAI-compatible endpoint (extra ``vlm``)."""

    config_cls = OpenAIVerifierConfig
    asks = True
    remote = True

    def __init__(self, config: OpenAIVerifierConfig | None = None, client: VLMClient | None = None) -> None:
        from semnav.config import from_mapping
        from semnav.vlm.client import OpenAIVLMConfig, VLMClient

        self.config = config if config is not None else OpenAIVerifierConfig()
        if client is None:
            cfg = from_mapping(OpenAIVLMConfig, dict(self.config.scorer), "agent.verifier.scorer")
            client = VLMClient(cfg)
        self.client = client

    @classmethod
    def from_config(cls, config: OpenAIVerifierConfig) -> OpenAIVerifier:
        """Build from an :class:`OpenAIVerifierConfig` (the key from ``OPENAI_API_KEY``)."""
        return cls(config)

    def usage(self) -> VLMUsage:
        """The client's usage counters (questions only: this client is not the frontier scorer's)."""
        return self.client.usage()

    def verify(self, rgb: NDArray[np.uint8], box: tuple[int, int, int, int], target: str,
               labels: LabelFrames | None = None) -> bool | None:
        """Ask about the crop; None when no yes/no came back."""
        from semnav.vlm.parse import parse_yes_no

        x0, y0, x1, y1 = crop_box(box, rgb.shape[:2], self.config.margin)
        crop = np.ascontiguousarray(rgb[y0:y1, x0:x1])
        if crop.size == 0:
            return None
        prompt = self.config.prompt_template.format(target=natural_name(target))
        v = self.client.ask(crop, prompt, parse_yes_no, fallback=-1.0, what="a yes or no")
        return None if v < 0.0 else v >= 0.5
