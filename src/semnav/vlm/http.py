"""The HTTP side of the VLM client: the instrumented HTTP client, quiet HTTP loggers, endpoints fit to show.

Logging: the ``httpx``, ``httpx2``, ``httpcore``, ``httpcore2`` and ``openai`` loggers are set to
WARNING when a client is built, unless a level was already set on them (their INFO lines are one
per request); the ``httpx`` / ``httpx2`` loggers also get a filter that strips credentials from
URLs (:func:`semnav.vlm.redact.redact_url`) should their level be lowered. Every endpoint the client
logs or puts in an error message goes through :func:`safe_url`.
"""

from __future__ import annotations

import logging
import threading
from types import ModuleType
from typing import Any

from semnav.vlm.redact import redact_url
from semnav.vlm.usage import UsageCounter

log = logging.getLogger(__name__)

QUIETED_LOGGERS: tuple[str, ...] = ("httpx", "httpx2", "httpcore", "httpcore2", "openai")
"""Loggers set to WARNING when a client is built (if no level was set on them before)."""


def safe_url(url: str) -> str:
    """``url`` as ``scheme://host:port/path`` for logs, errors and repr.

    Credentials go through :func:`~semnav.vlm.redact.redact_url`; the query and fragment are dropped
    too (a gateway may carry a key there).

    >>> safe_url("http://user:secret@localhost:8000/v1?key=abc")
    'http://localhost:8000/v1'
    """
    return redact_url(url).split("#", 1)[0].split("?", 1)[0]


class _RedactURLs(logging.Filter):
    """Rewrites URL arguments of log records through :func:`~semnav.vlm.redact.redact_url`."""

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


def http_module(openai: ModuleType) -> ModuleType:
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


def make_http_client(openai: ModuleType, *, slots: threading.BoundedSemaphore, usage: UsageCounter,
                     endpoint: str) -> Any:
    """The HTTP client the ``openai`` client sends through (one per VLM client).

    It is ``openai``'s own :class:`openai.DefaultHttpxClient` (its timeouts, connection limits and
    proxy settings) with three additions:

    * a request event hook counts each request sent (retries included);
    * every request holds one of ``slots`` until its response has been read, which bounds the
      requests in flight without holding a slot during a retry's wait;
    * a connection that cannot be opened (``ConnectError``: refused, unreachable, unresolvable)
      is raised as a subclass of :class:`openai.APIConnectionError` whose ``__cause__`` is the
      ``ConnectError``, so that the client can tell it from a dropped connection and stop at once
      instead of retrying against a port where nothing listens.

    Args:
        openai: the imported ``openai`` module.
        slots: the client's concurrency limit.
        usage: the client's counters (``requests`` is added here).
        endpoint: the API root, for log messages (already stripped of credentials).
    """
    hx = http_module(openai)
    connect_error = hx.ConnectError
    base: type = openai.DefaultHttpxClient
    connection_error: type = openai.APIConnectionError

    class _ConnectFailed(connection_error):
        """A connection could not be opened (never retried)."""

    def count_request(request: Any) -> None:
        usage.add(requests=1)

    def log_response(response: Any) -> None:
        if response.status_code >= 400:
            log.debug("VLM request to %s answered HTTP %d", endpoint, response.status_code)

    class _VLMHttpClient(base):
        def send(self, request: Any, **kwargs: Any) -> Any:
            with slots:
                try:
                    return super().send(request, **kwargs)
                except connect_error as e:
                    log.debug("cannot connect to %s (%s); not retried", endpoint, type(e).__name__)
                    raise _ConnectFailed(message=f"cannot connect to {endpoint}", request=request) from e

    return _VLMHttpClient(event_hooks={"request": [count_request], "response": [log_response]})

