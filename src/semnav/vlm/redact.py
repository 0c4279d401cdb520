"""Stripping credentials from URLs before they are logged, shown or stored.

A model endpoint may be configured as ``http://user:secret@host:8000/v1``; the user info must
never reach a log line, an error message or a file written next to the results.
:func:`redact_url` removes it and leaves everything else (scheme, host, port, path, query,
fragment) as it was, so the redacted URL still names the endpoint.
"""

from __future__ import annotations

import re

__all__ = ["redact_url"]

# scheme "://" (or a bare "//"), then the authority up to the first "/", "?" or "#".
_AUTHORITY = re.compile(r"^(?P<head>(?:[A-Za-z][A-Za-z0-9+.\-]*:)?//)(?P<authority>[^/?#]*)")


def redact_url(url: str) -> str:
    """``url`` with any ``user:password@`` removed from its authority.

    Only the user info is removed; the scheme, host, port, path, query and fragment are kept
    unchanged. A string that is not a URL with an authority (``scheme://...`` or ``//...``) is
    returned unchanged. A password holding an unescaped ``@`` is removed whole: the host is what
    follows the last ``@`` of the authority, as in :func:`urllib.parse.urlsplit`.

    Args:
        url: any string, usually an endpoint such as ``http://localhost:11434/v1``.

    Returns:
        The URL without credentials.

    Examples:
        >>> redact_url("http://user:secret@example.com:8000/v1")
        'http://example.com:8000/v1'
        >>> redact_url("https://token@[::1]:443/v1?api-version=2024")
        'https://[::1]:443/v1?api-version=2024'
        >>> redact_url("http://u:p@ss@host/v1")
        'http://host/v1'
        >>> redact_url("http://localhost:11434/v1")
        'http://localhost:11434/v1'
        >>> redact_url("not a url")
        'not a url'
    """
    m = _AUTHORITY.match(url)
    if m is None or "@" not in m.group("authority"):
        return url
    host = m.group("authority").rpartition("@")[2]
    return f"{m.group('head')}{host}{url[m.end():]}"
