"""The run's record file, ``episodes.jsonl``: one JSON object per finished (agent, episode).

Write protocol (only one process writes; the parent of an evaluation):

* every record is one line, written with a single ``write`` of the whole line, then ``flush`` and
  ``fsync``, so a kill at any moment leaves every earlier line intact and at most a torn last line;
* before appending to an existing file, :meth:`RecordFile.load` checks the tail: a last line
  without its newline, or one that is not valid JSON, is reported with a warning and **truncated
  away** (that episode simply runs again); it is never kept;
* a bad line anywhere else cannot come from a kill and is an error (the file was edited or
  corrupted; nothing is guessed).

A line is either an episode record (:meth:`EpisodeRecord.to_json`: a JSON object with every field
of :class:`EpisodeRecord` that has no default, ``extra`` an object or null) or an error record, which
has an ``"error"`` key (``episode_id``, ``agent``, ``house_id``, ``object_category``, ``error``: one
line, ``traceback``). A JSON object that is neither (a field missing) is not a valid record and is
treated like any other bad line. Blank lines are skipped. Records are keyed by ``(agent,
episode_id)``; a repeated key (possible only if the file was written by hand or by two unlocked
processes) keeps the first and warns.

The only error :meth:`RecordFile.load` raises on bad content is :class:`~semnav.errors.SemNavError`
(plus the ``OSError`` of an unreadable file).
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from semnav.errors import SemNavError
from semnav.outcomes.metrics import EpisodeRecord

log = logging.getLogger(__name__)

RECORDS_FILENAME = "episodes.jsonl"
"""Name of the record file inside a run folder."""

Key = tuple[str, str]
"""(agent name, episode id)."""

REQUIRED_FIELDS: frozenset[str] = frozenset(
    f.name for f in fields(EpisodeRecord) if f.default is MISSING and f.default_factory is MISSING)
"""Keys every episode record line must have (error records need ``agent``, ``episode_id``, ``error``)."""


def record_key(d: Mapping[str, Any]) -> Key:
    """The (agent, episode_id) key of a record dict."""
    return (str(d["agent"]), str(d["episode_id"]))


def is_error(d: Mapping[str, Any]) -> bool:
    """Whether a record dict is an error record."""
    return "error" in d


@dataclass
class LoadedRecords:
    """What a record file holds, in file order.

    Attributes:
        rows: every valid line as a dict (episode and error records), duplicates removed.
        torn_line: the text of a torn last line that was dropped, or None.
        duplicates: keys that appeared more than once (the first line was kept).
        good_bytes: byte length of the file's good prefix (what :meth:`RecordFile.repair` keeps).
        size: byte length of the file when it was read.
    """

    rows: list[dict[str, Any]] = field(default_factory=list)
    torn_line: str | None = None
    duplicates: list[Key] = field(default_factory=list)
    good_bytes: int = 0
    size: int = 0

    @property
    def episodes(self) -> list[EpisodeRecord]:
        """The episode records (errors excluded)."""
        return [EpisodeRecord.from_json(d) for d in self.rows if not is_error(d)]

    @property
    def errors(self) -> list[dict[str, Any]]:
        """The error records."""
        return [d for d in self.rows if is_error(d)]

    def keys(self, include_errors: bool = True) -> set[Key]:
        """Keys present (optionally only those of episode records)."""
        return {record_key(d) for d in self.rows if include_errors or not is_error(d)}


def _check_record(d: Any) -> None:
    """Raise ``ValueError`` unless ``d`` is an episode record or an error record (see the module docstring)."""
    if not isinstance(d, dict) or "agent" not in d or "episode_id" not in d:
        raise ValueError("not a record object (needs 'agent' and 'episode_id')")
    if is_error(d):
        return
    missing = sorted(REQUIRED_FIELDS - d.keys())
    if missing:
        raise ValueError(f"an episode record without {', '.join(missing)}")
    if d.get("extra") is not None and not isinstance(d["extra"], dict):
        raise ValueError("'extra' is not an object")


def _parse(path: Path, data: bytes) -> tuple[LoadedRecords, int]:
    """Parse the file bytes; return the records and the byte length of the good prefix."""
    out = LoadedRecords()
    seen: set[Key] = set()
    pos = 0
    lineno = 0
    good_end = 0
    n = len(data)
    while pos < n:
        nl = data.find(b"\n", pos)
        end = n if nl < 0 else nl
        raw = data[pos:end]
        lineno += 1
        last = nl < 0 or nl == n - 1
        if not raw.strip():
            if nl < 0:
                break
            pos = nl + 1
            good_end = pos
            continue
        try:
            d = json.loads(raw.decode("utf-8"))
            _check_record(d)
            if nl < 0:
                raise ValueError("no newline at the end")
        except (ValueError, RecursionError) as e:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
            if last:
                out.torn_line = raw.decode("utf-8", errors="replace")
                log.warning("%s: line %d is torn (%s); dropped, its episode will run again", path, lineno, e)
                return out, good_end
            raise SemNavError(f"{path}: line {lineno} is not a valid record ({e}); the file is corrupted "
                              "(only a torn last line is repaired automatically)") from None
        key = record_key(d)
        if key in seen:
            out.duplicates.append(key)
            log.warning("%s: line %d repeats %s; the first one is kept", path, lineno, key)
        else:
            seen.add(key)
            out.rows.append(d)
        pos = nl + 1
        good_end = pos
    return out, good_end


def to_jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars/arrays made plain and non-finite floats made None (for strict JSON)."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _line(record: Mapping[str, Any]) -> bytes:
    return (json.dumps(to_jsonable(record), separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


class RecordFile:
    """Append-only JSONL record file (see the module docstring for the protocol).

    Args:
        path: the ``episodes.jsonl`` path (need not exist).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def load(self, repair: bool = False) -> LoadedRecords:
        """Read every record; with ``repair``, truncate a torn last line away on disk.

        Raises:
            SemNavError: a line other than the last is not a valid record.
        """
        if not self.path.exists():
            return LoadedRecords()
        data = self.path.read_bytes()
        recs, good_end = _parse(self.path, data)
        recs.good_bytes, recs.size = good_end, len(data)
        if repair:
            self.repair(recs)
        return recs

    def repair(self, loaded: LoadedRecords) -> None:
        """Truncate the file to the good prefix that :meth:`load` found (drop a torn last line) on disk.

        Call it with what :meth:`load` returned for this file, with no append in between.
        """
        if loaded.good_bytes >= loaded.size:
            return
        with open(self.path, "r+b") as f:
            f.truncate(loaded.good_bytes)
            f.flush()
            os.fsync(f.fileno())
        log.warning("%s: truncated %d trailing bytes", self.path, loaded.size - loaded.good_bytes)
        loaded.size = loaded.good_bytes

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as one line: a single write, flush and fsync."""
        line = _line(record)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "ab") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def rewrite(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Replace the file's content atomically (temporary file, fsync, rename)."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "wb") as f:
            for r in rows:
                f.write(_line(r))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)


def append_record(path: Path, record: Mapping[str, Any]) -> None:
    """Append one record line to ``path`` (see :meth:`RecordFile.append`)."""
    RecordFile(path).append(record)


__all__ = ["RECORDS_FILENAME", "REQUIRED_FIELDS", "Key", "LoadedRecords", "RecordFile", "append_record", "is_error", "record_key", "to_jsonable"]
