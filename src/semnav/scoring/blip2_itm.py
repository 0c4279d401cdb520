"""BLIP-2 image-text matching as a frontier scorer (VLFM's choice), an optional extra.

Needs ``pip install "semnav[blip2]"`` (transformers and torch). Weights are loaded only from a
local directory or the Hugging Face cache (``local_files_only=True``); nothing is downloaded. To
fetch them once, on a machine with network::

    huggingface-cli download Salesforce/blip2-itm-vit-g

The text is VLFM's ``"Seems like there is a {target} ahead."``. With ``head="itm"`` the score is
the ITM head's match probability (softmax over {no match, match}); with ``head="itc"`` it is
the image-text cosine similarity (the quantity VLFM maps), clipped to [0, 1].
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Fallback, LabelFrames
from semnav.errors import ConfigError, DependencyNotInstalled, VLMError
from semnav.interfaces import ScorerBase
from semnav.vlm.image import check_rgb
from semnav.vlm.prompt import check_template, format_prompt
from semnav.vlm.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)

VLFM_PROMPT_TEMPLATE = "Seems like there is a {target} ahead."


@dataclass(frozen=True)
class Blip2ITMConfig:
    """Settings of :class:`Blip2ITMScorer`.

    Attributes:
        model_path: a local directory, or a Hugging Face repo id already in the local cache.
        device: torch device string (``"cpu"``, ``"cuda"``, ``"cuda:1"``).
        dtype: ``"float32"`` or ``"float16"`` (GPU only).
        head: ``"itm"`` (match probability) or ``"itc"`` (cosine similarity, clipped to [0, 1]).
        prompt_template: text with a ``{target}`` placeholder.
        fallback: likelihood returned if inference fails (the neutral prior).
    """

    model_path: str = "Salesforce/blip2-itm-vit-g"
    device: str = "cpu"
    dtype: Literal["float32", "float16"] = "float32"
    head: Literal["itm", "itc"] = "itm"
    prompt_template: str = VLFM_PROMPT_TEMPLATE
    fallback: float = 0.5

    def __post_init__(self) -> None:
        check_template(self.prompt_template)
        if not 0.0 <= self.fallback <= 1.0:
            raise ConfigError(f"fallback must be in [0, 1], got {self.fallback}")


def _import_backend() -> tuple[Any, Any]:
    try:
        import torch
    except ImportError:
        raise DependencyNotInstalled("Blip2ITMScorer", "blip2", "torch") from None
    try:
        import transformers
    except ImportError:
        raise DependencyNotInstalled("Blip2ITMScorer", "blip2", "transformers") from None
    return torch, transformers


def blip2_weights_available(model_path: str = Blip2ITMConfig.model_path) -> bool:
    """Whether BLIP-2 weights are present locally (a directory with config.json, or the HF cache).

    Never touches the network. Returns False when transformers / huggingface_hub are missing.
    """
    if os.path.isdir(model_path):
        return os.path.isfile(os.path.join(model_path, "config.json"))
    try:
        from huggingface_hub import try_to_load_from_cache
    except ImportError:
        return False
    found = try_to_load_from_cache(model_path, "config.json")
    return isinstance(found, str) and os.path.isfile(found)


class Blip2ITMScorer(ScorerBase):
    """:class:`~semnav.interfaces.FrontierScorer` from BLIP-2 image-text matching.

    Args:
        config: settings; None uses the defaults.

    Raises:
        DependencyNotInstalled: if transformers or torch are missing.
        VLMError: if the weights are not available locally.
    """

    config_cls = Blip2ITMConfig

    def __init__(self, config: Blip2ITMConfig | None = None) -> None:
        self.config = config if config is not None else Blip2ITMConfig()
        torch, transformers = _import_backend()
        self._torch = torch
        dtype = torch.float16 if self.config.dtype == "float16" else torch.float32
        try:
            self._processor = transformers.AutoProcessor.from_pretrained(
                self.config.model_path, local_files_only=True
            )
            model = transformers.Blip2ForImageTextRetrieval.from_pretrained(
                self.config.model_path, torch_dtype=dtype, local_files_only=True
            )
        except (OSError, ValueError) as e:
            raise VLMError(
                f"BLIP-2 weights not found locally at {self.config.model_path!r} ({type(e).__name__}); "
                f"download them once with: huggingface-cli download {self.config.model_path}"
            ) from e
        self._model = model.to(self.config.device).eval()
        self._dtype = dtype
        self._usage = UsageCounter()

    @classmethod
    def from_config(cls, config: Blip2ITMConfig) -> Blip2ITMScorer:
        """Build from a :class:`Blip2ITMConfig`."""
        return cls(config)

    def __repr__(self) -> str:
        return f"Blip2ITMScorer(model_path={self.config.model_path!r}, head={self.config.head!r})"

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters (``calls`` and ``failures``)."""
        return self._usage.snapshot()

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Likelihood in [0, 1] for an (H, W, 3) uint8 RGB view; ``fallback`` (a
        :class:`~semnav.datatypes.Fallback`) if inference fails."""
        check_rgb(rgb)
        self._usage.add(calls=1)
        try:
            return self._infer(rgb, format_prompt(target, self.config.prompt_template))
        except Exception as e:  # never raise into the agent
            self._usage.add(failures=1)
            log.warning(
                "BLIP-2 scoring failed (%s); returning fallback %.3f", type(e).__name__, self.config.fallback
            )
            return Fallback(self.config.fallback)

    def _infer(self, rgb: NDArray[np.uint8], text: str) -> float:
        torch = self._torch
        inputs = self._processor(images=np.ascontiguousarray(rgb), text=text, return_tensors="pt")
        inputs = {k: v.to(self.config.device) for k, v in inputs.items()}
        if "pixel_values" in inputs:
            inputs["pixel_values"] = inputs["pixel_values"].to(self._dtype)
        with torch.no_grad():
            if self.config.head == "itm":
                out = self._model(**inputs, use_image_text_matching_head=True)
                value = torch.softmax(out.logits_per_image.float(), dim=1)[0, 1].item()
            else:
                out = self._model(**inputs, use_image_text_matching_head=False)
                value = out.logits_per_image.float().reshape(-1)[0].item()
        return float(min(1.0, max(0.0, value)))
