"""On-disk answer cache for remote scorers: one SQLite file, safe with several processes.

The cache maps a request key, the SHA-256 of (endpoint, model, prompt, image bytes), to the raw
answer text and its parsed likelihood. It stores only those three columns: never the API key,
never the image, never the prompt text. Replaying a cached run without network therefore gives
identical scores (the same answers go through the same parser).

Concurrency: the database runs in WAL mode with a busy timeout, so several evaluation processes
(and threads: one connection per thread) may read and write the same ``cache_dir`` at once;
writes are single ``INSERT OR REPLACE`` statements. SQLite's WAL mode needs a local file system
(not NFS or SMB).
"""

from __future__ import annotations

import hashlib
import logging
import os
import sqlite3
import threading
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger(__name__)

CACHE_FILENAME = "vlm_cache.sqlite3"
"""Name of the SQLite file inside ``cache_dir``."""

_KEY_VERSION = b"semnav-vlm-cache-v1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS answers (
    key TEXT PRIMARY KEY,
    answer TEXT NOT NULL,
    value REAL
)
"""


def cache_key(endpoint: str, model: str, prompt: str, image: bytes) -> str:
    """Hex SHA-256 of one request's identity.

    Each field is length-prefixed, so no two different tuples share a key by concatenation.

    Args:
        endpoint: the API base URL (e.g. ``"https://api.openai.com/v1"``), trailing ``/`` ignored.
        model: model name as sent.
        prompt: the exact prompt text as sent.
        image: the exact encoded image bytes as sent (JPEG).

    >>> len(cache_key("http://x/v1", "m", "p", b"img"))
    64
    >>> cache_key("http://x/v1/", "m", "p", b"img") == cache_key("http://x/v1", "m", "p", b"img")
    True
    """
    h = hashlib.sha256(_KEY_VERSION)
    for part in (endpoint.rstrip("/").encode(), model.encode(), prompt.encode(), bytes(image)):
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()


@dataclass(frozen=True)
class CachedAnswer:
    """One cached answer.

    Attributes:
        answer: the raw answer text the model returned.
        value: its parsed likelihood in [0, 1], or None when it did not parse.
    """

    answer: str
    value: float | None


class _ThreadConnection(threading.local):
    """This thread's connection and the process that opened it (None until the thread connects)."""

    conn: sqlite3.Connection | None = None
    pid: int | None = None


class AnswerCache:
    """SQLite answer cache in ``cache_dir`` (created if missing).

    Args:
        cache_dir: directory holding :data:`CACHE_FILENAME` (and SQLite's ``-wal``/``-shm`` files).
        busy_timeout_s: how long a writer waits for another process's lock, seconds.
    """

    def __init__(self, cache_dir: str | os.PathLike[str], busy_timeout_s: float = 30.0) -> None:
        self.path = Path(cache_dir) / CACHE_FILENAME
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._busy_ms = max(0, int(busy_timeout_s * 1000))
        self._local = _ThreadConnection()
        self._lock = threading.Lock()
        self._connections: list[tuple[int, sqlite3.Connection]] = []
        self._connect()  # create the schema now, so errors show at construction

    def __repr__(self) -> str:
        return f"AnswerCache(path={str(self.path)!r})"

    def _connect(self) -> sqlite3.Connection:
        conn = self._local.conn
        if conn is not None and self._local.pid == os.getpid():
            return conn
        conn = sqlite3.connect(
            self.path, timeout=self._busy_ms / 1000.0, isolation_level=None, check_same_thread=False
        )
        conn.execute(f"PRAGMA busy_timeout = {self._busy_ms}")
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()
        if mode is None or str(mode[0]).lower() != "wal":
            log.warning(
                "answer cache %s: WAL mode unavailable (got %r); concurrent writers may wait", self.path, mode
            )
        conn.execute("PRAGMA synchronous = NORMAL")
        conn.execute(_SCHEMA)
        self._local.conn = conn
        self._local.pid = os.getpid()
        with self._lock:
            self._connections.append((os.getpid(), conn))
        return conn

    def get(self, key: str) -> CachedAnswer | None:
        """The cached answer for ``key`` (from :func:`cache_key`), or None if absent."""
        row = self._connect().execute("SELECT answer, value FROM answers WHERE key = ?", (key,)).fetchone()
        if row is None:
            return None
        return CachedAnswer(str(row[0]), None if row[1] is None else float(row[1]))

    def put(self, key: str, answer: str, value: float | None) -> None:
        """Store (or overwrite) the answer for ``key``; ``value`` None marks an unparsed answer."""
        self._connect().execute(
            "INSERT OR REPLACE INTO answers (key, answer, value) VALUES (?, ?, ?)",
            (key, answer, None if value is None else float(value)),
        )

    def __len__(self) -> int:
        """Number of cached answers."""
        return int(self._connect().execute("SELECT COUNT(*) FROM answers").fetchone()[0])

    def close(self) -> None:
        """Close every connection this object opened in this process.

        Connections inherited through ``fork`` are left alone (closing them in a child could
        disturb the parent's database state); they are dropped from the list.
        """
        pid = os.getpid()
        with self._lock:
            conns, self._connections = self._connections, []
        for owner, c in conns:
            if owner != pid:
                continue
            try:
                c.close()
            except sqlite3.Error:  # pragma: no cover - closing is best effort
                pass
        self._local = _ThreadConnection()
