"""Bounded reading of input files: every reader of a (possibly compressed) input goes through here.

A file is decompressed as its first bytes say (gzip ``1f 8b``, bz2 ``BZh``; anything else is read as it
is) and its bytes are counted as they are read, against the caps of :class:`~semnav.limits.LimitsConfig`:

* the whole file, once decompressed: ``limits.input_mb``;
* one line of a JSON-lines file: ``limits.line_mb`` (:func:`json_lines` never holds more than one line);
* a JSON file read whole: ``limits.document_mb`` (:func:`read_json`; a plain file's size is checked
  before anything is read);
* one object a pickle declares (``limits.array_mb``): the unpickler asks for the declared number of bytes
  before it reads them, and :class:`BoundedReader` refuses a request above the cap, so a 2 KiB file that
  declares a 2 GiB array is refused at once, with nothing allocated.

A refusal is a :class:`~semnav.errors.LimitExceeded`: one line naming the file, the limit and the
``--set limits.<key>=N`` that raises it. Corrupt compressed data raises what :mod:`gzip` and :mod:`bz2`
raise (``OSError``, ``EOFError``); callers turn those into their own format errors.
"""

from __future__ import annotations

import bz2
import gzip
import io
import json
import os
import re
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

from semnav.limits import MIB, LimitsConfig

CHUNK = MIB
"""Bytes read at a time by :func:`read_document`, :func:`json_lines` and :func:`check_size`."""

MAGIC: tuple[tuple[bytes, str], ...] = ((b"\x1f\x8b", "gzip"), (b"BZh", "bz2"))
"""The first bytes of each compression that inputs may use, and its name."""


def compression(path: str | os.PathLike[str]) -> str | None:
    """``"gzip"``, ``"bz2"`` or None (not compressed), from the file's first bytes.

    Raises:
        OSError: the file cannot be opened.
    """
    with open(path, "rb") as f:
        head = f.read(4)
    return next((name for magic, name in MAGIC if head.startswith(magic)), None)


def _open_raw(path: Path) -> io.BufferedIOBase:
    kind = compression(path)
    if kind == "gzip":
        return gzip.GzipFile(path, "rb")
    if kind == "bz2":
        return bz2.BZ2File(path, "rb")
    return open(path, "rb")


class BoundedReader:
    """A binary stream of one input's bytes (decompressed) that refuses to go beyond its caps.

    Every byte read counts against ``limits.input_mb``; one :meth:`read` or :meth:`readinto` of more
    than ``limits.<piece>`` bytes (a pickle's declared object) is refused before anything is read, and a
    :meth:`readline` longer than ``limits.<line>`` is refused once that much has been read. It has what
    :class:`pickle.Unpickler` and a line loop need (``read``, ``readinto``, ``readline``) and is a context
    manager.

    Args:
        path: the file.
        limits: the caps.
        piece: the ``*_mb`` key that caps one read (None: only the whole file is capped).
        piece_what: what one such read is, in messages (``"one array of a semantic map"``).
        line: the ``*_mb`` key that caps one line.
        source: what to call the file in messages (default: the path as given).
    """

    def __init__(self, path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig(), piece: str | None = None,
                 piece_what: str = "one object", line: str = "line_mb", source: str | None = None) -> None:
        self.source = source if source is not None else str(path)
        self.piece_what = piece_what
        self.limits = limits
        self._total = limits.bytes_of("input_mb")
        self._piece = limits.bytes_of(piece) if piece else None
        self._piece_key = piece
        self._line_key = line
        self._line = limits.bytes_of(line)
        self.count = 0
        self.lines = 0
        self._raw = _open_raw(Path(path))

    # ---------------------------------------------------------------------------------- the caps
    def _ask(self, n: int) -> int:
        """How many bytes to read for a request of ``n``: refused above the piece cap; at most one byte
        beyond what the whole-file cap leaves (so that going beyond it is seen)."""
        if self._piece is not None and self._piece_key and n > self._piece:
            raise self.limits.refusal(self._piece_key, f"{self.source}: declares an object of {n / MIB:.0f} MiB, more "
                                                        f"than {self.piece_what} may hold")
        return min(n, self._total - self.count + 1)

    def _took(self, n: int) -> None:
        self.count += n
        if self.count > self._total:
            raise self.limits.refusal("input_mb", f"{self.source}: holds more than {self.limits.input_mb} MiB "
                                                  "once decompressed")

    # ---------------------------------------------------------------------------------- the stream
    def read(self, n: int = -1) -> bytes:
        """Up to ``n`` bytes (all that is left when ``n`` < 0, within the whole-file cap)."""
        want = self._total - self.count + 1 if n is None or n < 0 else self._ask(n)
        data = self._raw.read(want)
        self._took(len(data))
        return data

    def readinto(self, buffer: Any) -> int:
        """Fill ``buffer`` (a writable bytes-like object) as far as the file goes; the bytes read."""
        view = memoryview(buffer).cast("B")
        want = self._ask(len(view))
        got = self._raw.readinto(view[:want])
        self._took(got)
        return int(got)

    def readline(self, n: int = -1) -> bytes:
        """One line, its newline included (refused when it is longer than the line cap)."""
        cap = self._line if n is None or n < 0 else min(n, self._line)
        data = self._raw.readline(min(cap + 1, self._total - self.count + 1))
        self._took(len(data))
        if len(data) > self._line:
            raise self.limits.refusal(self._line_key, f"{self.source}: line {self.lines + 1} is longer than "
                                                       f"{getattr(self.limits, self._line_key)} MiB")
        if data:
            self.lines += 1
        return data

    def close(self) -> None:
        self._raw.close()

    def __enter__(self) -> BoundedReader:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


def read_document(path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig()) -> bytearray:
    """A file's bytes (decompressed), read whole: at most ``limits.document_mb``.

    Read :data:`CHUNK` bytes at a time (a plain file at once, from its size), so what is held is what the
    file holds, never the limit.

    Raises:
        LimitExceeded: the file holds more (a plain file: checked from its size before it is read).
        OSError, EOFError: it cannot be read, or its compressed data is corrupt or cut short.
    """
    p = Path(path)
    cap = min(limits.bytes_of("document_mb"), limits.bytes_of("input_mb"))
    key = "document_mb" if limits.document_mb <= limits.input_mb else "input_mb"
    what = f"{p}: holds more than {getattr(limits, key)} MiB"
    plain = compression(p) is None
    size = p.stat().st_size if plain else 0
    if size > cap:
        raise limits.refusal(key, f"{what} (a JSON file is read whole)")
    buf = bytearray()
    with BoundedReader(p, limits) as f:
        while len(buf) <= cap:
            chunk = f.read(size + 1 if plain and not buf else min(CHUNK, cap + 1 - len(buf)))
            if not chunk:
                break
            buf += chunk
    if len(buf) > cap:
        raise limits.refusal(key, f"{what} once decompressed (a JSON file is read whole)")
    return buf


def read_json(path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig()) -> Any:
    """The JSON value of a UTF-8 file (gzip, bz2 or plain), read with :func:`read_document`.

    Raises:
        LimitExceeded: see :func:`read_document`.
        OSError, EOFError: see :func:`read_document`.
        UnicodeDecodeError: not UTF-8.
        json.JSONDecodeError: not JSON.
    """
    return json.loads(read_document(path, limits).decode("utf-8"))


_BLANK = re.compile(rb"[ \t\r\n\f\v]*")
"""A run of blank space (skipped at C speed: a file of nothing but newlines costs no Python loop a line)."""


def json_lines(path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig()) -> Iterator[tuple[int, str]]:
    """(1-based line number, text) of each non-blank line of a UTF-8 JSON-lines file (gzip, bz2 or plain).

    The file is read :data:`CHUNK` bytes at a time and at most one line is held: each line at most
    ``limits.line_mb`` (blank space counts: a "line" of 2 GiB of spaces is refused once it passes the
    limit), the whole file at most ``limits.input_mb``. Runs of blank lines are skipped without a
    Python loop a line.

    Raises:
        LimitExceeded: a line or the whole file is beyond its cap (the message names the line).
        OSError, EOFError, UnicodeDecodeError: see :func:`read_json`.
    """
    cap = limits.bytes_of("line_mb")
    buf = bytearray()
    lineno, start, scan, text, eof = 1, 0, 0, -1, False
    # buf[start:] is the line numbered lineno; buf[start:scan] has been scanned: blank space without a
    # newline while text < 0, else the line's text starts at buf[text] and buf[text:scan] holds no newline.
    with BoundedReader(path, limits) as f:
        while True:
            if text < 0:
                blank = _BLANK.match(buf, scan).end()  # type: ignore[union-attr]  # always matches (``*``)
                last = buf.rfind(b"\n", scan, blank)
                if last >= 0:  # blank lines: skipped whole
                    lineno += buf.count(b"\n", scan, last + 1)
                    start = last + 1
                scan = blank
                if blank < len(buf):
                    text = blank
            nl = buf.find(b"\n", scan) if text >= 0 else -1
            stop = len(buf) if nl < 0 else nl
            if stop - start > cap:
                raise limits.refusal("line_mb", f"{f.source}: line {lineno} is longer than {limits.line_mb} MiB")
            if nl < 0 and not eof:
                scan = len(buf) - start
                text = text - start if text >= 0 else -1
                del buf[:start]  # the partial line stays (a bytearray drops its front without copying)
                start = 0
                chunk = f.read(CHUNK)
                buf += chunk
                eof = not chunk
                continue
            if text >= 0:
                yield lineno, bytes(buf[start:stop]).decode("utf-8")
            if nl < 0:
                return
            lineno, start, scan, text = lineno + 1, nl + 1, nl + 1, -1


def check_size(path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig(), key: str = "document_mb") -> int:
    """Stream a file through (decompressed) and refuse it beyond ``limits.<key>``; its size in bytes.

    For inputs another library reads whole (habitat-lab's dataset reader): nothing is kept.

    Raises:
        LimitExceeded: it holds more.
        OSError, EOFError: see :func:`read_document`.
    """
    cap = limits.bytes_of(key)
    p = Path(path)
    if compression(p) is None:
        size = p.stat().st_size
    else:
        size = 0
        with BoundedReader(p, limits) as f:
            while size <= cap:
                chunk = f.read(CHUNK)
                if not chunk:
                    break
                size += len(chunk)
    if size > cap:
        raise limits.refusal(key, f"{p}: holds more than {getattr(limits, key)} MiB once decompressed (it is read whole)")
    return size


__all__ = ["CHUNK", "MAGIC", "BoundedReader", "check_size", "compression", "json_lines", "read_document", "read_json"]
