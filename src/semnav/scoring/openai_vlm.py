"""Frontier scoring with GPT-4o or any OpenAI-compatible chat-completions VLM.

``base_url`` points the same class at Ollama (``http://localhost:11434/v1``), vLLM, LM Studio or
an Azure-compatible gateway. Each :meth:`OpenAIVLMScorer.score` sends one user message with the
paper's prompt (:data:`~semnav.scoring.prompt.DEFAULT_PROMPT_TEMPLATE`) and the frame as a JPEG
data URL, at temperature 0, and parses the answer with
:func:`~semnav.scoring.parse.parse_likelihood`.

Faults never reach the agent. Retries are the ``openai`` client's own, at most ``max_retries``
after the first request: it retries 408, 409, 429, 5xx (unless the server sends
``x-should-retry: false``), timeouts and dropped connections, with exponential backoff (0.5 s
doubling, at most 8 s, minus up to 25 % jitter) or the server's ``Retry-After`` /
``retry-after-ms`` when that is at most two minutes. Two faults fail fast instead: any other 4xx
(401 and 403 included) is not retried by the client, and a connection that cannot be opened
(refused, unresolvable host) is not retried either, because this module's HTTP client turns
that into an error the ``openai`` client passes through unretried. When the attempts run out,
or on any error that is not retried (a body that is not a chat completion included), the call
returns ``fallback`` (default 0.5, the neutral prior) and counts a failure; an answer without a
single likelihood returns ``fallback`` and counts a parse failure.

Requests and retries are counted by an event hook of that HTTP client on every request it sends
(a retry is a request whose ``x-stainless-retry-count`` header is above 0), and the concurrency
limit is held per request, so no slot is held while the client waits to retry.

The API key comes from the ``api_key`` argument or ``OPENAI_API_KEY``. It lives only inside the
``openai`` client: it is not part of :class:`OpenAIVLMConfig`, not shown by ``repr``, not logged
and not written to the cache (whose key is a SHA-256 of endpoint, model, prompt and JPEG bytes).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import sqlite3
import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Literal
from urllib.parse import urlsplit, urlunsplit

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import LabelFrames
from semnav.errors import ConfigError, DependencyNotInstalled
from semnav.scoring.cache import AnswerCache, cache_key
from semnav.scoring.image import check_rgb, encode_jpeg, jpeg_data_url
from semnav.scoring.parse import parse_likelihood
from semnav.scoring.prompt import DEFAULT_PROMPT_TEMPLATE, check_template, format_prompt
from semnav.scoring.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)

OPENAI_ENDPOINT = "https://api.openai.com/v1"
"""Endpoint used when ``base_url`` is None (the ``OPENAI_BASE_URL`` variable is not consulted)."""

_NO_KEY_PLACEHOLDER = "EMPTY"


@dataclass(frozen=True)
class OpenAIVLMConfig:
    """Settings of :class:`OpenAIVLMScorer` (no API key here: configs are written to disk).

    Attributes:
        model: model name sent to the endpoint.
        base_url: OpenAI-compatible API root, e.g. ``"http://localhost:11434/v1"``; None is OpenAI.
        timeout: per-request timeout in seconds (connect, read and write each).
        max_retries: retries after the first request, so at most ``1 + max_retries`` requests
            (the ``openai`` client's own retries; see the module docstring for what is retried).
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


def _http_module(openai: ModuleType) -> ModuleType:
    """The httpx-compatible package the installed ``openai`` client is built on.

    ``openai`` 3.x sends through ``httpx2``; older releases through ``httpx``. Either way its
    :class:`openai.DefaultHttpxClient` subclasses that package's ``Client``.
    """
    try:
        import httpx2

        if issubclass(openai.DefaultHttpxClient, httpx2.Client):
            return httpx2
    except ImportError:
        pass
    import httpx

    return httpx


def _make_http_client(openai: ModuleType, *, slots: threading.BoundedSemaphore, usage: UsageCounter,
                      endpoint: str) -> Any:
    """The HTTP client the ``openai`` client sends through (one per scorer).

    It is ``openai``'s own :class:`openai.DefaultHttpxClient` (its timeouts, connection limits and
    proxy settings) with three additions:

    * a request event hook counts each request sent, and each retry: ``openai`` numbers its
      attempts in the ``x-stainless-retry-count`` header (0 for the first);
    * every request holds one of ``slots`` until its response has been read, which bounds the
      requests in flight without holding a slot during a retry's backoff;
    * a connection that cannot be opened (``ConnectError``: refused, unreachable, unresolvable)
      is raised as :class:`openai.APIConnectionError`. ``openai`` retries the HTTP library's own
      errors but passes its own exceptions through unretried, so such a call fails at once
      instead of backing off ``max_retries`` times against a port where nothing listens.

    Args:
        openai: the imported ``openai`` module.
        slots: the scorer's concurrency limit.
        usage: the scorer's counters (``requests`` and ``retries`` are added here).
        endpoint: the API root, for log messages (already stripped of credentials).
    """
    hx = _http_module(openai)
    connect_error = hx.ConnectError
    base: type = openai.DefaultHttpxClient

    def count_request(request: Any) -> None:
        try:
            retry = int(request.headers.get("x-stainless-retry-count", "0")) > 0
        except ValueError:
            retry = False
        usage.add(requests=1, retries=int(retry))

    def log_response(response: Any) -> None:
        if response.status_code >= 400:
            log.info("VLM request to %s answered HTTP %d", endpoint, response.status_code)

    class _ScorerHttpClient(base):
        def send(self, request: Any, **kwargs: Any) -> Any:
            with slots:
                try:
                    return super().send(request, **kwargs)
                except connect_error as e:
                    log.info("cannot connect to %s (%s); not retried", endpoint, type(e).__name__)
                    raise openai.APIConnectionError(message=f"cannot connect to {endpoint}",
                                                    request=request) from e

    return _ScorerHttpClient(event_hooks={"request": [count_request], "response": [log_response]})


class OpenAIVLMScorer:
    """A :class:`~semnav.interfaces.FrontierScorer` backed by an OpenAI-compatible VLM.

    Args:
        model .. fallback: the fields of :class:`OpenAIVLMConfig` (see there).
        api_key: the key; None reads ``OPENAI_API_KEY``. For a custom ``base_url`` with no key
            anywhere, the placeholder ``"EMPTY"`` is sent (local servers ignore it).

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
        jpeg_quality: int = 90,
        image_detail: Literal["auto", "low", "high"] | None = None,
        max_tokens: int | None = 32,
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
        self._slots = threading.BoundedSemaphore(self.config.max_concurrency)
        self._usage = UsageCounter()
        http_client = _make_http_client(
            openai, slots=self._slots, usage=self._usage, endpoint=_safe_url(self.config.endpoint)
        )
        try:
            self._client = openai.OpenAI(
                api_key=key,
                base_url=self.config.endpoint,
                timeout=self.config.timeout,
                max_retries=self.config.max_retries,
                http_client=http_client,
            )
        except BaseException:
            http_client.close()
            raise
        del key
        self._cache = AnswerCache(self.config.cache_dir) if self.config.cache_dir is not None else None

    @classmethod
    def from_config(
        cls,
        config: OpenAIVLMConfig,
        *,
        api_key: str | None = None,
    ) -> OpenAIVLMScorer:
        """Build from an :class:`OpenAIVLMConfig` (the key from ``api_key`` or ``OPENAI_API_KEY``)."""
        return cls(**dataclasses.asdict(config), api_key=api_key)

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
        """Send the request (the ``openai`` client retries it); the answer text, or None after a failure."""
        c, oa = self.config, self._openai
        kwargs: dict[str, Any] = {
            "model": c.model,
            "messages": self._messages(prompt, jpeg),
            "temperature": 0.0,
        }
        if c.max_tokens is not None:
            kwargs["max_tokens"] = c.max_tokens
        try:
            resp = self._client.chat.completions.create(**kwargs)
        except oa.APITimeoutError:
            why = "timed out"
        except oa.APIConnectionError as e:
            why = str(e) or "connection error"
        except oa.APIStatusError as e:
            why = f"HTTP {int(e.status_code)}"
        except Exception as e:  # a body that is not a chat completion, and the like
            why = f"unusable response ({type(e).__name__})"
        else:
            answer = _extract(resp)
            if answer is not None:
                self._usage.add(prompt_tokens=answer.prompt_tokens, completion_tokens=answer.completion_tokens)
                return answer.text
            why = f"response is not a chat completion ({type(resp).__name__})"
        log.warning("VLM request to %s failed: %s; returning fallback %.3f", _safe_url(c.endpoint), why, c.fallback)
        return None
