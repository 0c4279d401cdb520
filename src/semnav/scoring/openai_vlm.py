"""Frontier scoring with GPT-4o or any OpenAI-compatible chat-completions VLM.

``base_url`` points the same class at Ollama (``http://localhost:11434/v1``), vLLM, LM Studio or
an Azure-compatible gateway. Each :meth:`OpenAIVLMScorer.score` sends one user message with the
paper's prompt (:data:`~semnav.scoring.prompt.DEFAULT_PROMPT_TEMPLATE`) and the frame as a JPEG
data URL, at temperature 0, and parses the answer with
:func:`~semnav.scoring.parse.parse_likelihood`.

Faults never reach the agent. The ``openai`` client's own retries are switched off; this module
retries 408, 409, 429, 5xx, timeouts and connection errors itself, at most ``max_retries`` times,
with exponential backoff and equal jitter (``Retry-After`` honoured up to ``backoff_max``). When
the attempts run out, or on any other error (4xx, a body that is not a chat completion), the
call returns ``fallback`` (default 0.5, the neutral prior) and counts a failure; an answer
without a single likelihood returns ``fallback`` and counts a parse failure.

The API key comes from the ``api_key`` argument or ``OPENAI_API_KEY``. It lives only inside the
``openai`` client: it is not part of :class:`OpenAIVLMConfig`, not shown by ``repr``, not logged
and not written to the cache (whose key is a SHA-256 of endpoint, model, prompt and JPEG bytes).
"""

from __future__ import annotations

import dataclasses
import email.utils
import logging
import os
import random
import sqlite3
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Literal
from urllib.parse import urlsplit, urlunsplit

import numpy as np
from numpy.typing import NDArray

from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.scoring.cache import AnswerCache, cache_key
from semnav.scoring.image import check_rgb, encode_jpeg, jpeg_data_url
from semnav.scoring.parse import parse_likelihood
from semnav.scoring.prompt import DEFAULT_PROMPT_TEMPLATE, check_template, format_prompt
from semnav.scoring.usage import UsageCounter, VLMUsage
from semnav.datatypes import LabelFrames

log = logging.getLogger(__name__)

OPENAI_ENDPOINT = "https://api.openai.com/v1"
"""Endpoint used when ``base_url`` is None (the ``OPENAI_BASE_URL`` variable is not consulted)."""

RETRYABLE_STATUS = frozenset({408, 409, 429})
"""HTTP statuses retried besides every 5xx."""

_NO_KEY_PLACEHOLDER = "EMPTY"


@dataclass(frozen=True)
class OpenAIVLMConfig:
    """Settings of :class:`OpenAIVLMScorer` (no API key here: configs are written to disk).

    Attributes:
        model: model name sent to the endpoint.
        base_url: OpenAI-compatible API root, e.g. ``"http://localhost:11434/v1"``; None is OpenAI.
        timeout: per-request timeout in seconds (connect, read and write each).
        max_retries: retries after the first request, so at most ``1 + max_retries`` requests.
        backoff_initial: delay scale before the first retry, seconds; doubles per retry.
        backoff_max: cap on one delay (and on a server's ``Retry-After``), seconds.
        cache_dir: directory of the SQLite answer cache; None disables caching.
        prompt_template: prompt text with a ``{target}`` placeholder.
        max_image_side: the JPEG's longer side in pixels (frames are shrunk, never enlarged).
        jpeg_quality: JPEG quality 1..100.
        image_detail: OpenAI's ``detail`` for the image part (``"low"`` is cheapest); None omits it.
        max_tokens: answer length cap sent as ``max_tokens``; None omits it.
        max_concurrency: requests in flight at once from this scorer (all threads together).
        fallback: likelihood returned when no usable answer is obtained (the neutral prior).
    """

    model: str = "gpt-4o"
    base_url: str | None = None
    timeout: float = 20.0
    max_retries: int = 3
    backoff_initial: float = 0.5
    backoff_max: float = 8.0
    cache_dir: str | None = None
    prompt_template: str = DEFAULT_PROMPT_TEMPLATE
    max_image_side: int = 512
    jpeg_quality: int = 90
    image_detail: Literal["auto", "low", "high"] | None = None
    max_tokens: int | None = 32
    max_concurrency: int = 4
    fallback: float = 0.5

    def __post_init__(self) -> None:
        if not self.model:
            raise ConfigError("model must be a non-empty string")
        if not self.timeout > 0.0:
            raise ConfigError(f"timeout must be > 0 seconds, got {self.timeout}")
        if self.max_retries < 0:
            raise ConfigError(f"max_retries must be >= 0, got {self.max_retries}")
        if self.backoff_initial < 0.0 or self.backoff_max < 0.0:
            raise ConfigError("backoff_initial and backoff_max must be >= 0 seconds")
        check_template(self.prompt_template)
        if self.max_image_side < 1:
            raise ConfigError(f"max_image_side must be >= 1 pixel, got {self.max_image_side}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")
        if self.max_tokens is not None and self.max_tokens < 1:
            raise ConfigError(f"max_tokens must be >= 1 or None, got {self.max_tokens}")
        if self.max_concurrency < 1:
            raise ConfigError(f"max_concurrency must be >= 1, got {self.max_concurrency}")
        if not 0.0 <= self.fallback <= 1.0:
            raise ConfigError(f"fallback must be in [0, 1], got {self.fallback}")

    @property
    def endpoint(self) -> str:
        """The API root actually used, without a trailing ``/``."""
        return (self.base_url or OPENAI_ENDPOINT).rstrip("/")


def _safe_url(url: str) -> str:
    """``url`` without user info, query or fragment (for logs and repr)."""
    parts = urlsplit(url)
    host = parts.hostname or ""
    if parts.port is not None:
        host = f"{host}:{parts.port}"
    return urlunsplit((parts.scheme, host, parts.path, "", ""))


def _retry_after_s(headers: Any) -> float | None:
    """Seconds from ``retry-after-ms`` / ``retry-after`` (number or HTTP date), or None."""
    if headers is None:
        return None
    try:
        ms = headers.get("retry-after-ms")
        if ms is not None:
            return max(0.0, float(ms) / 1000.0)
        ra = headers.get("retry-after")
        if ra is None:
            return None
        try:
            return max(0.0, float(ra))
        except ValueError:
            when = email.utils.parsedate_to_datetime(ra)
            return max(0.0, when.timestamp() - time.time())
    except (TypeError, ValueError, OverflowError):
        return None


@dataclass(frozen=True)
class _Answer:
    text: str
    prompt_tokens: int
    completion_tokens: int


def _extract(resp: Any) -> _Answer | None:
    """Answer text and token counts from a chat completion, or None if it is not one."""
    choices = getattr(resp, "choices", None)
    if not isinstance(choices, list) or not choices:
        return None
    message = getattr(choices[0], "message", None)
    if message is None:
        return None
    content = getattr(message, "content", None)
    if isinstance(content, list):  # some servers return content parts
        content = "".join(str(p.get("text", "")) if isinstance(p, dict) else str(p) for p in content)
    text = "" if content is None else str(content)  # None: a refusal; it parses as no number
    usage = getattr(resp, "usage", None)
    pt = getattr(usage, "prompt_tokens", None) if usage is not None else None
    ct = getattr(usage, "completion_tokens", None) if usage is not None else None
    return _Answer(text, int(pt) if isinstance(pt, int) else 0, int(ct) if isinstance(ct, int) else 0)


class OpenAIVLMScorer:
    """A :class:`~semnav.interfaces.FrontierScorer` backed by an OpenAI-compatible VLM.

    Args:
        model .. fallback: the fields of :class:`OpenAIVLMConfig` (see there).
        api_key: the key; None reads ``OPENAI_API_KEY``. For a custom ``base_url`` with no key
            anywhere, the placeholder ``"EMPTY"`` is sent (local servers ignore it).
        sleep: ``sleep(seconds)`` used for backoff (tests inject a recorder).
        rng: random source of the backoff jitter.

    Raises:
        DependencyNotInstalled: if the ``openai`` package is missing (``pip install "semnav[vlm]"``).
        ConfigError: for invalid settings, or no API key for OpenAI's own endpoint.

    Usage counters are read with :meth:`usage`. The scorer is thread-safe; :meth:`score_batch`
    scores several views in parallel under the ``max_concurrency`` limit.
    """

    config_cls = OpenAIVLMConfig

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
        backoff_initial: float = 0.5,
        backoff_max: float = 8.0,
        jpeg_quality: int = 90,
        image_detail: Literal["auto", "low", "high"] | None = None,
        max_tokens: int | None = 32,
        sleep: Callable[[float], None] = time.sleep,
        rng: random.Random | None = None,
    ) -> None:
        self.config = OpenAIVLMConfig(
            model=model,
            base_url=base_url,
            timeout=float(timeout),
            max_retries=int(max_retries),
            backoff_initial=float(backoff_initial),
            backoff_max=float(backoff_max),
            cache_dir=None if cache_dir is None else os.fspath(cache_dir),
            prompt_template=prompt_template,
            max_image_side=int(max_image_side),
            jpeg_quality=int(jpeg_quality),
            image_detail=image_detail,
            max_tokens=max_tokens,
            max_concurrency=int(max_concurrency),
            fallback=float(fallback),
        )
        try:
            import openai
        except ImportError:
            raise DependencyNotInstalled("OpenAIVLMScorer", "vlm", "openai") from None
        self._openai = openai
        key = api_key if api_key else os.environ.get("OPENAI_API_KEY", "")
        if not key:
            if base_url is None:
                raise ConfigError("OpenAIVLMScorer: no API key; pass api_key=... or set OPENAI_API_KEY")
            key = _NO_KEY_PLACEHOLDER
        self._client = openai.OpenAI(
            api_key=key, base_url=self.config.endpoint, timeout=self.config.timeout, max_retries=0
        )
        del key
        self._cache = AnswerCache(self.config.cache_dir) if self.config.cache_dir is not None else None
        self._sleep = sleep
        self._rng = rng if rng is not None else random.Random()
        self._rng_lock = threading.Lock()
        self._slots = threading.BoundedSemaphore(self.config.max_concurrency)
        self._usage = UsageCounter()

    @classmethod
    def from_config(
        cls,
        config: OpenAIVLMConfig,
        *,
        api_key: str | None = None,
        sleep: Callable[[float], None] = time.sleep,
        rng: random.Random | None = None,
    ) -> OpenAIVLMScorer:
        """Build from an :class:`OpenAIVLMConfig` (the key from ``api_key`` or ``OPENAI_API_KEY``)."""
        return cls(**dataclasses.asdict(config), api_key=api_key, sleep=sleep, rng=rng)

    def __repr__(self) -> str:
        c = self.config
        return (
            f"OpenAIVLMScorer(model={c.model!r}, endpoint={_safe_url(c.endpoint)!r}, "
            f"cache_dir={c.cache_dir!r}, max_concurrency={c.max_concurrency})"
        )

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("OpenAIVLMScorer is not picklable; build one per process from its OpenAIVLMConfig")

    # ------------------------------------------------------------------ public
    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters."""
        return self._usage.snapshot()

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Likelihood in [0, 1] of finding ``target`` by moving in the direction of this view.

        Args:
            rgb: (H, W, 3) uint8 RGB frame.
            target: category name (``"tv_monitor"`` is asked about as ``"tv"``).
            labels: ignored (a VLM sees only the image).

        Returns:
            The parsed likelihood, or ``config.fallback`` after a failure or an unparsable answer.

        Raises:
            ValueError: only for a malformed ``rgb`` (a caller bug); model, network and parsing
                problems never raise.
        """
        check_rgb(rgb)
        self._usage.add(calls=1)
        try:
            return self._score(rgb, target)
        except Exception as e:  # never raise into the agent
            self._usage.add(failures=1)
            log.warning(
                "VLM scoring failed unexpectedly (%s); returning fallback %.3f",
                type(e).__name__,
                self.config.fallback,
            )
            return self.config.fallback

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
        """Close the HTTP client and the cache connections."""
        self._client.close()
        if self._cache is not None:
            self._cache.close()

    def __enter__(self) -> OpenAIVLMScorer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internal
    def _score(self, rgb: NDArray[np.uint8], target: str) -> float:
        c = self.config
        prompt = format_prompt(target, c.prompt_template)
        jpeg = encode_jpeg(rgb, c.max_image_side, c.jpeg_quality)
        key = cache_key(c.endpoint, c.model, prompt, jpeg)
        cached = self._cache_get(key)
        if cached is not None:
            self._usage.add(cache_hits=1)
            if cached.value is None:
                self._usage.add(parse_failures=1)
                return c.fallback
            return cached.value
        answer = self._request(prompt, jpeg)
        if answer is None:
            self._usage.add(failures=1)
            return c.fallback
        value = parse_likelihood(answer)
        self._cache_put(key, answer, value)
        if value is None:
            self._usage.add(parse_failures=1)
            log.warning(
                "VLM answer holds no single likelihood: %r; returning fallback %.3f", answer[:80], c.fallback
            )
            return c.fallback
        return value

    def _cache_get(self, key: str) -> Any:
        if self._cache is None:
            return None
        try:
            return self._cache.get(key)
        except sqlite3.Error as e:
            log.warning("answer cache read failed (%s); treating as a miss", type(e).__name__)
            return None

    def _cache_put(self, key: str, answer: str, value: float | None) -> None:
        if self._cache is None:
            return
        try:
            self._cache.put(key, answer, value)
        except sqlite3.Error as e:
            log.warning("answer cache write failed (%s); the answer is not cached", type(e).__name__)

    def _backoff_s(self, retry: int, retry_after: float | None) -> float:
        """Delay before retry number ``retry`` (1-based): equal jitter on a doubling, capped scale."""
        c = self.config
        scale = min(c.backoff_max, c.backoff_initial * 2.0 ** (retry - 1))
        with self._rng_lock:
            delay = scale / 2.0 + self._rng.uniform(0.0, scale / 2.0)
        if retry_after is not None:
            delay = max(delay, min(retry_after, c.backoff_max))
        return delay

    def _messages(self, prompt: str, jpeg: bytes) -> list[dict[str, Any]]:
        image_url: dict[str, Any] = {"url": jpeg_data_url(jpeg)}
        if self.config.image_detail is not None:
            image_url["detail"] = self.config.image_detail
        return [
            {
                "role": "user",
                "content": [{"type": "text", "text": prompt}, {"type": "image_url", "image_url": image_url}],
            }
        ]

    def _request(self, prompt: str, jpeg: bytes) -> str | None:
        """Send the request with bounded retries; the answer text, or None after a failure."""
        c, oa = self.config, self._openai
        kwargs: dict[str, Any] = {
            "model": c.model,
            "messages": self._messages(prompt, jpeg),
            "temperature": 0.0,
        }
        if c.max_tokens is not None:
            kwargs["max_tokens"] = c.max_tokens
        attempts = 1 + c.max_retries
        retry_after: float | None = None
        for attempt in range(attempts):
            if attempt > 0:
                self._usage.add(retries=1)
                self._sleep(self._backoff_s(attempt, retry_after))
            retry_after = None
            with self._slots:
                self._usage.add(requests=1)
                try:
                    resp = self._client.chat.completions.create(**kwargs, timeout=c.timeout)
                except oa.APIConnectionError as e:  # includes APITimeoutError
                    why = "timeout" if isinstance(e, oa.APITimeoutError) else "connection error"
                except oa.APIStatusError as e:
                    status = int(e.status_code)
                    if status not in RETRYABLE_STATUS and status < 500:
                        log.warning("VLM request rejected with HTTP %d (not retried)", status)
                        return None
                    why = f"HTTP {status}"
                    retry_after = _retry_after_s(getattr(e.response, "headers", None))
                except Exception as e:  # a body that is not a chat completion, and the like
                    log.warning("VLM response unusable (%s); not retried", type(e).__name__)
                    return None
                else:
                    answer = _extract(resp)
                    if answer is None:
                        log.warning(
                            "VLM response is not a chat completion (%s); not retried", type(resp).__name__
                        )
                        return None
                    self._usage.add(
                        prompt_tokens=answer.prompt_tokens, completion_tokens=answer.completion_tokens
                    )
                    return answer.text
            log.info("VLM request %d/%d to %s failed: %s", attempt + 1, attempts, _safe_url(c.endpoint), why)
        log.warning("VLM request failed %d times; returning fallback %.3f", attempts, c.fallback)
        return None
