"""AnswerCache and cache_key: round trips, key identity, schema, WAL mode, threads."""

from __future__ import annotations

import hashlib
import os
import sqlite3
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from tests.waiting import HANG_GUARD_S

from semnav.vlm.cache import CACHE_FILENAME, AnswerCache, CachedAnswer, cache_key


def test_put_get_round_trip_and_overwrite(tmp_path: Path) -> None:
    cache = AnswerCache(tmp_path / "c")
    k = cache_key("http://127.0.0.1:1/v1", "m", "p", b"jpeg")
    assert cache.get(k) is None and len(cache) == 0
    cache.put(k, "Likelihood: 0.7", 0.7)
    assert cache.get(k) == CachedAnswer("Likelihood: 0.7", 0.7)
    cache.put(k, "no idea", None)
    assert cache.get(k) == CachedAnswer("no idea", None)
    assert len(cache) == 1
    cache.close()
    reopened = AnswerCache(tmp_path / "c")
    assert reopened.get(k) == CachedAnswer("no idea", None)


FIELDS = ("http://h/v1", "gpt-4o", "prompt", b"\x00\x01")


def test_key_is_equal_for_equal_requests_and_differs_in_every_field() -> None:
    base = cache_key(*FIELDS)
    assert len(base) == 64 and set(base) <= set("0123456789abcdef")  # lowercase hex SHA-256
    # equal requests, however built, give the same key (trailing "/" of the endpoint ignored)
    assert base == cache_key(*FIELDS)
    assert base == cache_key("http://h/v1/", "gpt-4o", "prompt", b"\x00\x01")
    assert base == cache_key("http://h/v1", "gpt-" + "4o", "".join(["pro", "mpt"]), bytearray(b"\x00\x01"))
    # a change in any one field gives another key
    changed = [
        cache_key("http://h2/v1", "gpt-4o", "prompt", b"\x00\x01"),  # endpoint
        cache_key("http://h/v1", "gpt-4o-mini", "prompt", b"\x00\x01"),  # model
        cache_key("http://h/v1", "gpt-4o", "prompt!", b"\x00\x01"),  # prompt
        cache_key("http://h/v1", "gpt-4o", "Prompt", b"\x00\x01"),  # prompt, case only
        cache_key("http://h/v1", "gpt-4o", "prompt", b"\x00\x02"),  # image, one byte
        cache_key("http://h/v1", "gpt-4o", "prompt", b"\x00\x01\x00"),  # image, one byte more
    ]
    assert base not in changed and len(set(changed)) == len(changed)
    # no ambiguity by concatenation: moving bytes between fields changes the key
    assert cache_key("e", "ab", "c", b"") != cache_key("e", "a", "bc", b"")
    assert cache_key("e", "m", "p", b"i") != cache_key("e", "m", "pi", b"")
    # by hand: version tag, then each field as 8-byte little-endian length + bytes
    h = hashlib.sha256(b"semnav-vlm-cache-v1")
    for part in (b"e", b"m", b"p", b"i"):
        h.update(len(part).to_bytes(8, "little") + part)
    assert cache_key("e", "m", "p", b"i") == h.hexdigest()


@pytest.mark.subprocess
def test_key_is_stable_across_processes() -> None:
    """Another interpreter (another hash seed) computes the same keys: caches are shareable."""
    code = (
        "from semnav.vlm.cache import cache_key\n"
        f"print(cache_key(*{FIELDS!r}))\n"
        "print(cache_key('e', 'm', 'p', b'i'))\n"
    )
    keys = set()
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_GUARD_S, env=env,
                             check=True).stdout.split()
        keys.add(tuple(out))
    assert keys == {(cache_key(*FIELDS), cache_key("e", "m", "p", b"i"))}


def test_schema_holds_only_hash_answer_value_and_uses_wal(tmp_path: Path) -> None:
    cache = AnswerCache(tmp_path)
    cache.put(cache_key("e", "m", "p", b"i"), "0.5", 0.5)
    con = sqlite3.connect(tmp_path / CACHE_FILENAME)
    cols = [row[1] for row in con.execute("PRAGMA table_info(answers)")]
    assert cols == ["key", "answer", "value"]
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    (key,) = con.execute("SELECT key FROM answers").fetchone()
    assert len(key) == 64
    con.close()


def test_many_threads_write_concurrently(tmp_path: Path) -> None:
    cache = AnswerCache(tmp_path)
    errors: list[BaseException] = []

    def work(t: int) -> None:
        try:
            for i in range(40):
                k = cache_key("e", "m", f"{t}-{i}", b"")
                cache.put(k, f"{i / 40}", i / 40)
                assert cache.get(k) == CachedAnswer(f"{i / 40}", i / 40)
        except BaseException as e:  # collected for the main thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(6)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    assert len(cache) == 240
