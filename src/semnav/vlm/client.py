"""The OpenAI-compatible chat-completions client that VLM scorers and verifiers share.

``base_url`` points it at Ollama (``http://localhost:11434/v1``), vLLM, LM Studio or an
Azure-compatible gateway. :meth:`VLMClient.ask` sends one user message with a prompt and an image as
a JPEG data URL, at temperature 0, and parses the answer with the caller's function.

Transient faults never reach the agent. At most ``attempts`` requests are sent
(:class:`~semnav.vlm.retry.RetryPolicy`, ``1 + max_retries`` from the config): timeouts, dropped
connections and HTTP 408, 409, 429 and 5xx are sent again after a wait (the server's ``Retry-After``
/ ``retry-after-ms`` when at most two minutes, else 0.5 s doubling, at most 8 s, less up to 25 %
jitter; see :mod:`semnav.vlm.retry`), through the client's :class:`~semnav.vlm.retry.Clock`. When
the attempts run out, or on an error that is not retried (another 4xx such as 400, a body that is
not a chat completion), the call returns ``fallback`` and counts a failure; an answer the parser
finds nothing in returns ``fallback`` and counts a parse failure.

Faults that no retry can cure stop the run instead of turning every answer into the fallback:

* HTTP 401 / 403 (the key), HTTP 404 (no such model, or a wrong ``base_url``) and a connection
  that cannot be opened (refused, unresolvable host) raise :class:`~semnav.errors.VLMEndpointError`
  at once, after one request (with the agent's background calls, ``agent.scoring.background``,
  the calls already in flight are sent too, at most ``max_in_flight``).
* When more than ``max_failure_rate`` of ``failure_window`` calls (default 20 % of 50) returned
  the fallback (failures and parse failures together, counted over the last ``failure_window``
  calls), the call raises :class:`~semnav.errors.VLMFailureRateExceeded`. The count is against
  the whole window from the first call on, so 11 fallbacks among the first 11 calls stop the run
  as surely as 11 among the last 50; ``max_failure_rate=1`` never stops.

Both derive from :class:`~semnav.errors.VLMFatalError` (``exit_code`` 3), their message is one line
naming the endpoint as ``scheme://host:port/path`` (never the key, never URL credentials), and once
raised the client raises the same error on every later call without sending a request; the calls
already out then end at their current request, without a retry or a warning (the run is stopping).

Requests are counted by an event hook of the HTTP client on every request it sends, retries by the
retry loop, and the concurrency limit is held per request, so no slot is held while the client waits
to retry (:mod:`semnav.vlm.http`).

The API key comes from the ``api_key`` argument or ``OPENAI_API_KEY``. It lives only inside the
``openai`` client: it is not part of :class:`OpenAIVLMConfig`, not shown by ``repr``, not logged
and not written to the cache (whose key is a SHA-256 of endpoint, model, prompt and JPEG bytes).
"""

from __future__ import annotations

import logging
import os
import sqlite3
import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Fallback
from semnav.errors import (
    ConfigError,
    DependencyNotInstalled,
    VLMEndpointError,
    VLMFailureRateExceeded,
    VLMFatalError,
)
from semnav.vlm.cache import AnswerCache, cache_key
from semnav.vlm.http import http_module, make_http_client, quiet_http_loggers, safe_url
from semnav.vlm.image import check_rgb, encode_jpeg, jpeg_data_url
from semnav.vlm.prompt import DEFAULT_PROMPT_TEMPLATE, check_template
from semnav.vlm.redact import redact_url
from semnav.vlm.retry import SYSTEM_CLOCK, Clock, RetryPolicy, status_retryable
from semnav.vlm.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)

OPENAI_ENDPOINT = "https://api.openai.com/v1"
"""Endpoint used when ``base_url`` is None (the ``OPENAI_BASE_URL`` variable is not consulted)."""

_NO_KEY_PLACEHOLDER = "EMPTY"

_FATAL_STATUS: dict[int, str] = {
    401: "rejected the API key (HTTP 401 Unauthorized); check OPENAI_API_KEY",
    403: "refused access (HTTP 403 Forbidden); check the API key and its permissions",
    404: "answered HTTP 404 Not Found: no model {model!r} there, or base_url is wrong",
}
"""HTTP statuses that stop the run at once, with what the error says about them."""



@dataclass(frozen=True)
class OpenAIVLMConfig:
    """Settings of :class:`OpenAIVLMScorer` (no API key here: configs are written to disk).

    Attributes:
        model: model name sent to the endpoint.
        base_url: OpenAI-compatible API root, e.g. ``"http://localhost:11434/v1"``; None is OpenAI.
        timeout: per-request timeout in seconds (connect, read and write each).
        max_retries: retries after the first request, so at most ``1 + max_retries`` requests
            (:meth:`retry_policy`; :mod:`semnav.vlm.retry` says what is retried and how long it waits).
        cache_dir: directory of the SQLite answer cache; None disables caching.
        prompt_template: prompt text with a ``{target}`` placeholder.
        max_image_side: the JPEG's longer side in pixels (frames are shrunk, never enlarged).
        jpeg_quality: JPEG quality 1..100.
        image_detail: OpenAI's ``detail`` for the image part (``"low"`` is cheapest); None omits it.
        max_tokens: answer length cap sent as ``max_tokens``; None omits it.
        max_concurrency: requests in flight at once from this scorer (all threads together).
        fallback: likelihood returned when no usable answer is obtained (the neutral prior).
        max_failure_rate: the largest share of ``failure_window`` calls that may return the
            fallback; one more raises :class:`~semnav.errors.VLMFailureRateExceeded`. In [0, 1];
            1 never raises.
        failure_window: how many of the latest calls ``max_failure_rate`` is counted over.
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
    max_failure_rate: float = 0.2
    failure_window: int = 50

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
        if not 0.0 <= self.max_failure_rate <= 1.0:
            raise ConfigError(f"max_failure_rate must be in [0, 1], got {self.max_failure_rate}")
        if self.failure_window < 1:
            raise ConfigError(f"failure_window must be >= 1, got {self.failure_window}")

    @property
    def endpoint(self) -> str:
        """The API root actually used, without a trailing ``/``."""
        return (self.base_url or OPENAI_ENDPOINT).rstrip("/")

    def retry_policy(self) -> RetryPolicy:
        """The :class:`~semnav.vlm.retry.RetryPolicy` of these settings (``1 + max_retries`` attempts, ``timeout``)."""
        return RetryPolicy(attempts=self.max_retries + 1, timeout=self.timeout)


@dataclass(frozen=True)
class _Answer:
    text: str
    prompt_tokens: int
    completion_tokens: int


def _extract(resp: object) -> _Answer | None:
    """Answer text and token counts from a chat completion, or None if it is not one.

    The SDK builds its response models without validating them: a field the server left out reads as
    None and a JSON value that is not an object stays as it came (a body that is not JSON at all comes
    back as its text), so each level is checked against the SDK's own type.
    """
    from openai.types.chat import ChatCompletion, ChatCompletionMessage
    from openai.types.chat.chat_completion import Choice
    from openai.types.completion_usage import CompletionUsage

    if not isinstance(resp, ChatCompletion):
        return None
    choices: object = resp.choices
    if not isinstance(choices, list) or not choices or not isinstance(choices[0], Choice):
        return None
    message: object = choices[0].message
    if message is None:
        return None
    content: object = message.content if isinstance(message, ChatCompletionMessage) else None
    if isinstance(content, list):  # some servers return content parts
        content = "".join(str(p.get("text", "")) if isinstance(p, dict) else str(p) for p in content)
    text = "" if content is None else str(content)  # None: a refusal; it parses as no number
    usage: object = resp.usage
    pt: object = usage.prompt_tokens if isinstance(usage, CompletionUsage) else None
    ct: object = usage.completion_tokens if isinstance(usage, CompletionUsage) else None
    return _Answer(text, int(pt) if isinstance(pt, int) else 0, int(ct) if isinstance(ct, int) else 0)


@dataclass(frozen=True)
class _Attempt:
    """One request's outcome: the answer text, or why it failed and the wait before a retry (None: none)."""

    answer: str | None
    why: str
    wait: float | None


class VLMClient:
    """One OpenAI-compatible endpoint: ask a question about an image, get a parsed answer or the fallback.

    Args:
        config: the endpoint, model, image, cache, concurrency and failure settings.
        api_key: the key; None reads ``OPENAI_API_KEY``. For a custom ``base_url`` with no key
            anywhere, the placeholder ``"EMPTY"`` is sent (local servers ignore it).
        clock: where retry waits go (:class:`~semnav.vlm.retry.SystemClock` unless a test fakes it).
        retry: the attempts, waits and per-request timeout; None: :meth:`OpenAIVLMConfig.retry_policy`.

    Raises:
        DependencyNotInstalled: if the ``openai`` package is missing (``pip install "semnav[vlm]"``).
        ConfigError: no API key for OpenAI's own endpoint.

    Thread-safe: calls from several threads share the concurrency limit, the counters and the window.
    """

    def __init__(self, config: OpenAIVLMConfig, api_key: str | None = None, *, clock: Clock = SYSTEM_CLOCK,
                 retry: RetryPolicy | None = None) -> None:
        self.config = config
        self.retry = retry if retry is not None else config.retry_policy()
        self.clock = clock
        try:
            import openai
        except ImportError:
            raise DependencyNotInstalled("OpenAIVLMScorer", "vlm", "openai") from None
        self._openai = openai
        key = api_key if api_key else os.environ.get("OPENAI_API_KEY", "")
        if not key:
            if config.base_url is None:
                raise ConfigError("OpenAIVLMScorer: no API key; pass api_key=... or set OPENAI_API_KEY")
            key = _NO_KEY_PLACEHOLDER
        self._slots = threading.BoundedSemaphore(config.max_concurrency)
        self._usage = UsageCounter()
        self._connect_error: type[BaseException] = http_module(openai).ConnectError
        self.url = safe_url(config.endpoint) + "/chat/completions"
        self._state_lock = threading.Lock()
        self._window: deque[bool] = deque(maxlen=config.failure_window)  # True: the call fell back
        self._fatal: VLMFatalError | None = None
        self._last_failure = ""
        quiet_http_loggers()
        http_client = make_http_client(openai, slots=self._slots, usage=self._usage,
                                       endpoint=safe_url(config.endpoint))
        try:
            self._client = openai.OpenAI(api_key=key, base_url=config.endpoint, timeout=self.retry.timeout,
                                         max_retries=0, http_client=http_client)
        except BaseException:
            http_client.close()
            raise
        del key
        self._cache = AnswerCache(config.cache_dir) if config.cache_dir is not None else None

    def __repr__(self) -> str:
        c = self.config
        return (f"VLMClient(model={c.model!r}, endpoint={safe_url(c.endpoint)!r}, cache_dir={c.cache_dir!r}, "
                f"max_concurrency={c.max_concurrency})")

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("a VLM client is not picklable; build one per process from its OpenAIVLMConfig")

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters."""
        return self._usage.snapshot()

    def close(self) -> None:
        """Close the HTTP client and the cache connections."""
        self._client.close()
        if self._cache is not None:
            self._cache.close()

    def __enter__(self) -> VLMClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def ask(self, rgb: NDArray[np.uint8], prompt: str, parse: Callable[[str], float | None],
            fallback: float, what: str = "a usable answer") -> float:
        """Ask the model ``prompt`` about an image and parse its answer (a likelihood, a yes/no, ...).

        The cache key includes the prompt, so answers to different questions never mix.

        Args:
            rgb: (H, W, 3) uint8 image (a frame, a crop).
            prompt: the full question text.
            parse: answer text -> value, or None when it holds no usable answer.
            fallback: returned after a failure or an unparsable answer, as a
                :class:`~semnav.datatypes.Fallback` (a float that says it is no answer).
            what: what a usable answer holds, for messages ("a yes or no").

        Raises:
            ValueError: only for a malformed ``rgb`` (a caller bug).
            VLMEndpointError: HTTP 401 / 403 / 404 or no connection (see the module docstring).
            VLMFailureRateExceeded: this call took the fallbacks over ``max_failure_rate``.
            Other model, network and parsing problems never raise.
        """
        check_rgb(rgb)
        self._raise_if_fatal()
        self._usage.add(calls=1)
        try:
            value, fell_back = self._answer(rgb, prompt, parse, fallback, what)
        except VLMEndpointError as e:
            self._usage.add(failures=1)
            self._set_fatal(e)
            raise
        except Exception as e:  # anything else: the fallback, never an exception into the agent
            self._usage.add(failures=1)
            self._last_failure = f"unexpected {type(e).__name__}"
            log.warning("VLM call failed unexpectedly (%s); returning fallback %.3f", type(e).__name__, fallback)
            value, fell_back = fallback, True
        self._count(fell_back)
        return Fallback(value) if fell_back else value

    # ---------------------------------------------------------------- internal
    def _raise_if_fatal(self) -> None:
        """Raise again the error that stopped this client, if one did (no request is sent)."""
        fatal = self._fatal
        if fatal is not None:
            raise type(fatal)(str(fatal))

    def _set_fatal(self, error: VLMFatalError) -> None:
        with self._state_lock:
            if self._fatal is None:
                self._fatal = error

    def _count(self, fell_back: bool) -> None:
        """Add one call to the failure window; raise when its fallbacks exceed ``max_failure_rate``."""
        c = self.config
        with self._state_lock:
            self._window.append(fell_back)
            bad = sum(self._window)
            if not fell_back or bad <= c.max_failure_rate * c.failure_window or self._fatal is not None:
                return
            err = VLMFailureRateExceeded(
                f"VLM scorer at {self.url}: {bad} of the last {c.failure_window} calls returned the fallback "
                f"score {c.fallback:g} ({bad / c.failure_window:.0%} > max_failure_rate {c.max_failure_rate:.0%}; "
                f"last failure: {self._last_failure or 'unknown'}); stopping the run, its scores would be "
                "meaningless (raise the scorer's max_failure_rate to go on regardless)"
            )
            self._fatal = err
        raise err

    def _answer(self, rgb: NDArray[np.uint8], prompt: str, parse: Callable[[str], float | None],
                fallback: float, what: str) -> tuple[float, bool]:
        """The parsed answer to ``prompt`` about ``rgb``, and whether it is the fallback."""
        c = self.config
        jpeg = encode_jpeg(rgb, c.max_image_side, c.jpeg_quality)
        key = cache_key(c.endpoint, c.model, prompt, jpeg)
        cached = self._cache_get(key)
        if cached is not None:
            self._usage.add(cache_hits=1)
            if cached.value is None:
                self._usage.add(parse_failures=1)
                self._last_failure = f"a cached answer without {what}"
                return fallback, True
            return cached.value, False
        answer = self._request(prompt, jpeg)
        if answer is None:
            self._usage.add(failures=1)
            return fallback, True
        value = parse(answer)
        self._cache_put(key, answer, value)
        if value is None:
            self._usage.add(parse_failures=1)
            self._last_failure = f"an answer without {what}"
            log.warning("VLM answer holds no %s: %r; returning fallback %.3f", what.split(" ", 1)[-1], answer[:80],
                        fallback)
            return fallback, True
        return value, False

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
        """Send the request, again after a wait while :mod:`~semnav.vlm.retry` says so; the answer, or None."""
        c = self.config
        kwargs: dict[str, Any] = {
            "model": c.model,
            "messages": self._messages(prompt, jpeg),
            "temperature": 0.0,
        }
        if c.max_tokens is not None:
            kwargs["max_tokens"] = c.max_tokens
        retry = 0
        while True:
            outcome = self._attempt(kwargs, retry)
            if outcome.answer is not None:
                return outcome.answer
            if self._fatal is not None:  # the run is stopping: no retry, and nothing logged after its last line
                log.debug("VLM request to %s failed (%s) after the scorer stopped the run", self.url, outcome.why)
                return None
            if outcome.wait is None or retry + 1 >= self.retry.attempts:
                break
            log.debug("VLM request to %s failed (%s); retrying in %.2f s", self.url, outcome.why, outcome.wait)
            self.clock.sleep(outcome.wait)
            retry += 1
            self._usage.add(retries=1)
        self._last_failure = outcome.why
        log.warning("VLM request to %s failed: %s; returning fallback %.3f", safe_url(c.endpoint), outcome.why,
                    c.fallback)
        return None

    def _attempt(self, kwargs: Mapping[str, Any], retry: int) -> _Attempt:
        """One request (number ``retry`` + 1): its answer, or why it failed and how long to wait before the next.

        Raises:
            VLMEndpointError: HTTP 401 / 403 / 404 or a connection that cannot be opened.
        """
        c, oa, policy = self.config, self._openai, self.retry
        try:
            resp = self._client.chat.completions.create(
                **kwargs, extra_headers={"x-stainless-retry-count": str(retry)})
        except oa.APITimeoutError:
            return _Attempt(None, "timed out", policy.wait_s(retry, None))
        except oa.APIConnectionError as e:
            if isinstance(e.__cause__, self._connect_error):
                reason = str(e.__cause__).splitlines()[0] if str(e.__cause__) else type(e.__cause__).__name__
                raise VLMEndpointError(
                    f"cannot connect to the VLM endpoint {self.url} ({redact_url(reason)[:120]}); "
                    "is the server running and base_url right? Not retried; stopping the run"
                ) from None
            return _Attempt(None, str(e) or "connection error", policy.wait_s(retry, None))
        except oa.APIStatusError as e:
            status = int(e.status_code)
            if status in _FATAL_STATUS:
                raise VLMEndpointError(
                    f"the VLM endpoint {self.url} {_FATAL_STATUS[status].format(model=c.model)}. "
                    "Not retried; stopping the run"
                ) from None
            headers = {str(k).lower(): str(v) for k, v in e.response.headers.items()}
            wait = policy.wait_s(retry, headers) if status_retryable(status, headers, policy) else None
            return _Attempt(None, f"HTTP {status}", wait)
        except Exception as e:  # a body that is not a chat completion, and the like
            return _Attempt(None, f"unusable response ({type(e).__name__})", None)
        answer = _extract(resp)
        if answer is None:
            return _Attempt(None, f"response is not a chat completion ({type(resp).__name__})", None)
        self._usage.add(prompt_tokens=answer.prompt_tokens, completion_tokens=answer.completion_tokens)
        return _Attempt(answer.text, "", None)


__all__ = ["OPENAI_ENDPOINT", "OpenAIVLMConfig", "VLMClient"]
