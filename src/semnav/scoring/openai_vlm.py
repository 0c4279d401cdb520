"""Frontier scoring with GPT-4o or any OpenAI-compatible chat-completions VLM.

Each :meth:`OpenAIVLMScorer.score` asks the shared client (:class:`~semnav.vlm.client.VLMClient`:
endpoint, retries, cache, usage, failure window, fatal errors) the paper's prompt
(:data:`~semnav.vlm.prompt.DEFAULT_PROMPT_TEMPLATE`) about the frame and parses the answer with
:func:`~semnav.vlm.parse.parse_likelihood`; a failure or an answer without a single likelihood gives
``fallback`` (default 0.5, the neutral prior). See :mod:`semnav.vlm.client` for what is retried and
what stops the run.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import LabelFrames
from semnav.interfaces import ScorerBase
from semnav.vlm.client import OpenAIVLMConfig, VLMClient
from semnav.vlm.http import safe_url
from semnav.vlm.image import check_rgb
from semnav.vlm.parse import parse_likelihood
from semnav.vlm.prompt import DEFAULT_PROMPT_TEMPLATE, format_prompt
from semnav.vlm.retry import SYSTEM_CLOCK, Clock, RetryPolicy
from semnav.vlm.usage import VLMUsage


class OpenAIVLMScorer(ScorerBase):
    """A :class:`~semnav.interfaces.FrontierScorer` backed by an OpenAI-compatible VLM.

    Args:
        model .. fallback: the fields of :class:`~semnav.vlm.client.OpenAIVLMConfig` (see there).
        api_key: the key; None reads ``OPENAI_API_KEY``. For a custom ``base_url`` with no key
            anywhere, the placeholder ``"EMPTY"`` is sent (local servers ignore it).
        clock: where retry waits go (the real clock by default; tests pass a fake one).
        retry: attempts, waits and per-request timeout; None derives them from ``max_retries`` and ``timeout``.

    Raises:
        DependencyNotInstalled: if the ``openai`` package is missing (``pip install "semnav[vlm]"``).
        ConfigError: for invalid settings, or no API key for OpenAI's own endpoint.

    Usage counters are read with :meth:`usage`. The scorer is thread-safe; :meth:`score_batch`
    scores several views in parallel under the ``max_concurrency`` limit.
    """

    config_cls = OpenAIVLMConfig
    remote = True
    """Calls wait on the network: the agent sends them in the background by default
    (``agent.scoring.background=auto``, :mod:`semnav.scoring.schedule`)."""

    @property
    def vlm_model(self) -> str | None:
        """The model name sent to the endpoint (``config.model``): its usage is priced by it."""
        return self.config.model

    def __init__(
        self,
        model: str = "gpt-4o",
        base_url: str | None = None,
        api_key: str | None = None,
        timeout: float = 20.0,
        max_retries: int = 3,
        cache_dir: str | os.PathLike[str] | None = None,
        prompt_template: str = DEFAULT_PROMPT_TEMPLATE,
        max_image_side: int = 512,
        max_concurrency: int = 4,
        fallback: float = 0.5,
        *,
        jpeg_quality: int = 90,
        image_detail: Literal["auto", "low", "high"] | None = None,
        max_tokens: int | None = 32,
        max_failure_rate: float = 0.2,
        failure_window: int = 50,
        clock: Clock = SYSTEM_CLOCK,
        retry: RetryPolicy | None = None,
    ) -> None:
        self.config = OpenAIVLMConfig(
            model=model,
            base_url=base_url,
            timeout=float(timeout),
            max_retries=int(max_retries),
            cache_dir=None if cache_dir is None else os.fspath(cache_dir),
            prompt_template=prompt_template,
            max_image_side=int(max_image_side),
            jpeg_quality=int(jpeg_quality),
            image_detail=image_detail,
            max_tokens=max_tokens,
            max_concurrency=int(max_concurrency),
            fallback=float(fallback),
            max_failure_rate=float(max_failure_rate),
            failure_window=int(failure_window),
        )
        self.client = VLMClient(self.config, api_key, clock=clock, retry=retry)

    @classmethod
    def from_config(
        cls,
        config: OpenAIVLMConfig,
        *,
        api_key: str | None = None,
        clock: Clock = SYSTEM_CLOCK,
        retry: RetryPolicy | None = None,
    ) -> OpenAIVLMScorer:
        """Build from an :class:`~semnav.vlm.client.OpenAIVLMConfig` (the key from ``api_key`` or ``OPENAI_API_KEY``)."""
        return cls(**dataclasses.asdict(config), api_key=api_key, clock=clock, retry=retry)

    def __repr__(self) -> str:
        c = self.config
        return (
            f"OpenAIVLMScorer(model={c.model!r}, endpoint={safe_url(c.endpoint)!r}, "
            f"cache_dir={c.cache_dir!r}, max_concurrency={c.max_concurrency})"
        )

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("OpenAIVLMScorer is not picklable; build one per process from its OpenAIVLMConfig")

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the client's usage counters."""
        return self.client.usage()

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Likelihood in [0, 1] of finding ``target`` by moving in the direction of this view.

        Args:
            rgb: (H, W, 3) uint8 RGB frame.
            target: category name (``"tv_monitor"`` is asked about as ``"tv"``).
            labels: ignored (a VLM sees only the image).

        Returns:
            The parsed likelihood, or ``config.fallback`` after a failure or an unparsable answer.

        Raises:
            ValueError: only for a malformed ``rgb`` (a caller bug).
            VLMEndpointError: HTTP 401 / 403 / 404 or no connection (see :mod:`semnav.vlm.client`).
            VLMFailureRateExceeded: this call took the fallbacks over ``max_failure_rate``.
            Other model, network and parsing problems never raise.
        """
        c = self.config
        return self.client.ask(rgb, format_prompt(target, c.prompt_template), parse_likelihood, c.fallback,
                               "a single likelihood")

    def score_batch(
        self,
        rgbs: Sequence[NDArray[np.uint8]],
        target: str,
        labels: Sequence[LabelFrames | None] | None = None,
    ) -> list[float]:
        """Score several views in parallel (at most ``max_concurrency`` requests in flight).

        Args:
            rgbs: a sequence of (H, W, 3) uint8 frames.
            target: category name.
            labels: ignored; accepted for interface symmetry.

        Returns:
            One likelihood per frame, in input order.
        """
        for rgb in rgbs:
            check_rgb(rgb)
        if not rgbs:
            return []
        workers = min(self.config.max_concurrency, len(rgbs))
        with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="semnav-vlm") as pool:
            return list(pool.map(lambda im: self.score(im, target), rgbs))

    def close(self) -> None:
        """Close the client (its HTTP client and cache connections)."""
        self.client.close()

    def __enter__(self) -> OpenAIVLMScorer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
