"""``semnav.vlm.redact.redact_url``: credentials never survive, the endpoint does."""

from __future__ import annotations

import doctest

import pytest

import semnav.vlm.redact
from semnav.vlm.redact import redact_url


def test_doctests() -> None:
    result = doctest.testmod(semnav.vlm.redact)
    assert result.attempted > 0
    assert result.failed == 0


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("http://user:secret@host/v1", "http://host/v1"),
        ("http://secret@host:8000/v1", "http://host:8000/v1"),
        ("https://user:secret@api.example.com/v1?api-version=1#frag", "https://api.example.com/v1?api-version=1#frag"),
        ("http://user:se@cr@et@host/v1", "http://host/v1"),
        ("http://user:pw@[::1]:8000/v1", "http://[::1]:8000/v1"),
        ("//user:pw@host/v1", "//host/v1"),
        ("http://host/path@not-userinfo", "http://host/path@not-userinfo"),
        ("http://host/v1?q=a@b", "http://host/v1?q=a@b"),
        ("http://localhost:11434/v1", "http://localhost:11434/v1"),
        ("", ""),
        ("user:pw@host", "user:pw@host"),
    ],
)
def test_redact_url(url: str, expected: str) -> None:
    assert redact_url(url) == expected
    if "://" in url and "@" in url.split("://", 1)[1].split("/", 1)[0]:
        assert "pw" not in redact_url(url) and "secret" not in redact_url(url)
