"""Frontier scoring with GPT-4o or any OpenAI-compatible chat-completions VLM.

``base_url`` points the same class at Ollama (``http://localhost:11434/v1``), vLLM, LM Studio or
an Azure-compatible gateway. Each :meth:`OpenAIVLMScorer.score` sends one user message with the
paper's prompt (:data:`~semnav.scoring.prompt.DEFAULT_PROMPT_TEMPLATE`) and the frame as a JPEG
data URL, at temperature 0, and parses the answer with
:func:`~semnav.scoring.parse.parse_likelihood`.

Transient faults never reach the agent. Retries are the ``openai`` client's own, at most
``max_retries`` after the first request: it retries 408, 409, 429, 5xx (unless the server sends
``x-should-retry: false``), timeouts and dropped connections, with exponential backoff (0.5 s
doubling, at most 8 s, minus up to 25 % jitter) or the server's ``Retry-After`` /
``retry-after-ms`` when that is at most two minutes. When the attempts run out, or on an error
that is not retried (another 4xx such as 400, a body that is not a chat completion), the call
returns ``fallback`` (default 0.5, the neutral prior) and counts a failure; an answer without a
single likelihood returns ``fallback`` and counts a parse failure.

Faults that no retry can cure stop the run instead of turning every score into the fallback:

* HTTP 401 / 403 (the key), HTTP 404 (no such model, or a wrong ``base_url``) and a connection
  that cannot be opened (refused, unresolvable host) raise :class:`~semnav.errors.VLMEndpointError`
  at once, after one request (with the agent's background calls, ``agent.scoring.background``,
  the calls already in flight are sent too, at most ``max_in_flight``): the ``openai`` client
  does not retry 4xx, and this module's HTTP client turns a connect error into one the
  ``openai`` client passes through unretried.
* When more than ``max_failure_rate`` of ``failure_window`` calls (default 20 % of 50) returned
  the fallback (failures and parse failures together, counted over the last ``failure_window``
  calls), the call raises :class:`~semnav.errors.VLMFailureRateExceeded`. The count is against
  the whole window from the first call on, so 11 fallbacks among the first 11 calls stop the run
  as surely as 11 among the last 50; ``max_failure_rate=1`` never stops.

Both derive from :class:`~semnav.errors.VLMFatalError` (``exit_code`` 3), their message is one line
naming the endpoint as ``scheme://host:port/path`` (never the key, never URL credentials), and once
raised the scorer raises the same error on every later call without sending a request.

Logging: the ``httpx``, ``httpx2``, ``httpcore``, ``httpcore2`` and ``openai`` loggers are set to
WARNING when a scorer is built, unless a level was already set on them (their INFO lines are one
per request); the ``httpx`` / ``httpx2`` loggers also get a filter that strips credentials from
URLs (:func:`semnav.redact.redact_url`) should their level be lowered. Every endpoint this module
logs or puts in an error message goes through the same function.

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
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import LabelFrames
from semnav.errors import (
    ConfigError,
    DependencyNotInstalled,
    VLMEndpointError,
    VLMFailureRateExceeded,
    VLMFatalError,
)
from semnav.redact import redact_url
from semnav.scoring.cache import AnswerCache, cache_key
from semnav.scoring.image import check_rgb, encode_jpeg, jpeg_data_url
from semnav.scoring.parse import parse_likelihood
from semnav.scoring.prompt import DEFAULT_PROMPT_TEMPLATE, check_template, format_prompt
from semnav.scoring.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)

OPENAI_ENDPOINT = "https://api.openai.com/v1"
"""Endpoint used when ``base_url`` is None (the ``OPENAI_BASE_URL`` variable is not consulted)."""

_NO_KEY_PLACEHOLDER = "EMPTY"

QUIETED_LOGGERS: tuple[str, ...] = ("httpx", "httpx2", "httpcore", "httpcore2", "openai")
"""Loggers set to WARNING when a scorer is built (if no level was set on them before)."""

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
            (the ``openai`` client's own retries; see the module docstring for what is retried).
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


def _safe_url(url: str) -> str:
    """``url`` as ``scheme://host:port/path`` for logs, errors and repr.

    Credentials go through :func:`~semnav.redact.redact_url`; the query and fragment are dropped
    too (a gateway may carry a key there).

    >>> _safe_url("http://user:secret@localhost:8000/v1?key=abc")
    'http://localhost:8000/v1'
    """
    return redact_url(url).split("#", 1)[0].split("?", 1)[0]


class _RedactURLs(logging.Filter):
    """Rewrites URL arguments of log records through :func:`~semnav.redact.redact_url`."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple) and record.args:
            record.args = tuple(
                redact_url(str(a)) if not isinstance(a, (int, float)) and "@" in str(a) else a for a in record.args
            )
        if isinstance(record.msg, str) and "@" in record.msg:
            record.msg = " ".join(redact_url(w) for w in record.msg.split(" "))
        return True


_REDACT_FILTER = _RedactURLs()


def quiet_http_loggers() -> None:
    """Set :data:`QUIETED_LOGGERS` to WARNING where no level was set, and redact URLs in httpx's lines.

    Idempotent. A level set on one of them before (e.g. to debug a server) is left as it is.
    """
    for name in QUIETED_LOGGERS:
        logger = logging.getLogger(name)
        if logger.level == logging.NOTSET:
            logger.setLevel(logging.WARNING)
        if name.startswith("httpx") and _REDACT_FILTER not in logger.filters:
            logger.addFilter(_REDACT_FILTER)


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
      is raised as a subclass of :class:`openai.APIConnectionError` whose ``__cause__`` is the
      ``ConnectError``. ``openai`` retries the HTTP library's own errors but passes its own
      exceptions through unretried, so such a call fails at once instead of backing off
      ``max_retries`` times against a port where nothing listens.

    Args:
        openai: the imported ``openai`` module.
        slots: the scorer's concurrency limit.
        usage: the scorer's counters (``requests`` and ``retries`` are added here).
        endpoint: the API root, for log messages (already stripped of credentials).
    """
    hx = _http_module(openai)
    connect_error = hx.ConnectError
    base: type = openai.DefaultHttpxClient
    connection_error: type = openai.APIConnectionError

    class _ConnectFailed(connection_error):
        """A connection could not be opened (``openai`` passes its own errors through unretried)."""

    def count_request(request: Any) -> None:
        try:
            retry = int(request.headers.get("x-stainless-retry-count", "0")) > 0
        except ValueError:
            retry = False
        usage.add(requests=1, retries=int(retry))

    def log_response(response: Any) -> None:
        if response.status_code >= 400:
            log.debug("VLM request to %s answered HTTP %d", endpoint, response.status_code)

    class _ScorerHttpClient(base):
        def send(self, request: Any, **kwargs: Any) -> Any:
            with slots:
                try:
                    return super().send(request, **kwargs)
                except connect_error as e:
                    log.debug("cannot connect to %s (%s); not retried", endpoint, type(e).__name__)
                    raise _ConnectFailed(message=f"cannot connect to {endpoint}", request=request) from e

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
    remote = True
    """Calls wait on the network: the agent sends them in the background by default
    (``agent.scoring.background=auto``, :mod:`semnav.scoring.schedule`)."""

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
        self._connect_error: type[BaseException] = _http_module(openai).ConnectError
        self._url = _safe_url(self.config.endpoint) + "/chat/completions"
        self._state_lock = threading.Lock()
        self._window: deque[bool] = deque(maxlen=self.config.failure_window)  # True: the call fell back
        self._fatal: VLMFatalError | None = None
        self._last_failure = ""
        quiet_http_loggers()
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
            ValueError: only for a malformed ``rgb`` (a caller bug).
            VLMEndpointError: HTTP 401 / 403 / 404 or no connection (see the module docstring).
            VLMFailureRateExceeded: this call took the fallbacks over ``max_failure_rate``.
            Other model, network and parsing problems never raise.
        """
        c = self.config
        return self.ask(rgb, format_prompt(target, c.prompt_template), parse_likelihood, c.fallback,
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
        """Close the HTTP client and the cache connections."""
        self._client.close()
        if self._cache is not None:
            self._cache.close()

    def __enter__(self) -> OpenAIVLMScorer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internal
    def _raise_if_fatal(self) -> None:
        """Raise again the error that stopped this scorer, if one did (no request is sent)."""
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
                f"VLM scorer at {self._url}: {bad} of the last {c.failure_window} calls returned the fallback "
                f"score {c.fallback:g} ({bad / c.failure_window:.0%} > max_failure_rate {c.max_failure_rate:.0%}; "
                f"last failure: {self._last_failure or 'unknown'}); stopping the run, its scores would be "
                "meaningless (raise the scorer's max_failure_rate to go on regardless)"
            )
            self._fatal = err
        raise err

    def ask(self, rgb: NDArray[np.uint8], prompt: str, parse: Callable[[str], float | None],
            fallback: float, what: str = "a usable answer") -> float:
        """Ask the model ``prompt`` about an image and parse its answer (e.g. a yes/no question).

        The same client, cache, retries, usage counters and failure window as :meth:`score`; the
        cache key includes the prompt, so answers to different questions never mix.

        Args:
            rgb: (H, W, 3) uint8 image (e.g. a crop).
            prompt: the full question text.
            parse: answer text -> value, or None when it holds no usable answer.
            fallback: returned after a failure or an unparsable answer.
            what: what a usable answer holds, for messages ("a yes or no").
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
        return value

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
            if isinstance(e.__cause__, self._connect_error):
                reason = str(e.__cause__).splitlines()[0] if str(e.__cause__) else type(e.__cause__).__name__
                raise VLMEndpointError(
                    f"cannot connect to the VLM endpoint {self._url} ({redact_url(reason)[:120]}); "
                    "is the server running and base_url right? Not retried; stopping the run"
                ) from None
            why = str(e) or "connection error"
        except oa.APIStatusError as e:
            status = int(e.status_code)
            if status in _FATAL_STATUS:
                raise VLMEndpointError(
                    f"the VLM endpoint {self._url} {_FATAL_STATUS[status].format(model=c.model)}. "
                    "Not retried; stopping the run"
                ) from None
            why = f"HTTP {status}"
        except Exception as e:  # a body that is not a chat completion, and the like
            why = f"unusable response ({type(e).__name__})"
        else:
            answer = _extract(resp)
            if answer is not None:
                self._usage.add(prompt_tokens=answer.prompt_tokens, completion_tokens=answer.completion_tokens)
                return answer.text
            why = f"response is not a chat completion ({type(resp).__name__})"
        self._last_failure = why
        log.warning("VLM request to %s failed: %s; returning fallback %.3f", _safe_url(c.endpoint), why, c.fallback)
        return None
