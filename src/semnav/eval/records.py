"""The run's record file, ``episodes.jsonl``: one JSON object per finished (agent, episode).

Write protocol (only one process writes; the parent of an evaluation):

* every record is one line, written with a single ``write`` of the whole line, then ``flush`` and
  ``fsync``, so a kill at any moment leaves every earlier line intact and at most a torn last line;
* before appending to an existing file, :meth:`RecordFile.load` checks the tail: a last line
  without its newline, or one that is not valid JSON, is what a kill leaves; it is reported with a
  warning and **truncated away** (that episode simply runs again); it is never kept;
* any other bad line (anywhere else, or a last line that is whole JSON but not a valid record)
  cannot come from a kill and is an error: the file was edited or corrupted; nothing is guessed,
  and the message names the line and how to repair it (fix it, or delete it: its episode then
  runs again on resume).

A line is either an episode record (:meth:`EpisodeRecord.to_json`) or an error record
(:class:`ErrorRecord`, with an ``"error"`` key). Both are checked field by field against their
dataclass (:func:`~semnav.outcomes.metrics.fields_from_json`: every field without a default present,
strings strings, booleans booleans, counts whole numbers >= 0, distances numbers of metres >= 0 or
null, ``extra`` an object or null): ``"success": "false"``, ``"agent": ["a"]``, ``"steps": -5`` or
``"distance_to_goal": "abc"`` are bad lines, not records. Blank lines are skipped. Records are keyed
by ``(agent, episode_id)``; a repeated key (possible only if the file was written by hand or by two
unlocked processes) keeps the first and warns.

Whether a valid record belongs to a run (its agent one of the run's, its episode one of the run's
episode set, with the same house and target) is :func:`split_members`; the run folder's readers
(:func:`semnav.eval.folder.run_records`) set the others aside with a warning (:func:`set_aside_lines`) and leave them out of every figure.

The only error :meth:`RecordFile.load` raises on bad content is :class:`~semnav.errors.SemNavError`
(plus the ``OSError`` of an unreadable file).
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from semnav.atomic import atomic_open
from semnav.errors import SemNavError
from semnav.outcomes.metrics import DISTANCE, EpisodeRecord, fields_from_json

log = logging.getLogger(__name__)

RECORDS_FILENAME = "episodes.jsonl"
"""Name of the record file inside a run folder."""

Key = tuple[str, str]
"""(agent name, episode id)."""

REQUIRED_FIELDS: frozenset[str] = frozenset(
    f.name for f in fields(EpisodeRecord) if f.default is MISSING and f.default_factory is MISSING)
"""Keys every episode record line must have (error records: the fields of :class:`ErrorRecord` without a default)."""


@dataclass(frozen=True)
class ErrorRecord:
    """The record of an (agent, episode) that crashed, as written to ``episodes.jsonl``.

    Attributes:
        episode_id: episode id.
        agent: agent name.
        error: the exception's first line (``"RuntimeError: ..."``).
        house_id: the episode's house.
        object_category: its target category.
        geodesic_distance: metres from the start to the nearest view point (inf: unknown; null in JSON).
        traceback: the whole traceback ("" when there is none: a worker process died).
    """

    episode_id: str
    agent: str
    error: str
    house_id: str = ""
    object_category: str = ""
    geodesic_distance: float = field(default=math.inf, metadata=DISTANCE)
    traceback: str = ""

    def to_json(self) -> dict[str, Any]:
        """A JSON-safe dict (an infinite distance becomes None)."""
        return to_jsonable(asdict(self))

    @staticmethod
    def from_json(d: Mapping[str, Any]) -> ErrorRecord:
        """Inverse of :meth:`to_json`, every field checked (:func:`~semnav.outcomes.metrics.fields_from_json`)."""
        return ErrorRecord(**fields_from_json(ErrorRecord, d))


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
        ErrorRecord.from_json(d)
    else:
        EpisodeRecord.from_json(d)


def _bad_line(path: Path, lineno: int, why: str) -> SemNavError:
    """The one-line refusal of a bad line that a kill cannot have left, with how to repair it."""
    return SemNavError(f"{path}: line {lineno} is not a valid record ({why}); fix that line, or delete it "
                       f"(sed -i '{lineno}d' {path}) and its episode runs again on resume")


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
            if nl < 0:
                raise ValueError("no newline at the end")
        except (ValueError, RecursionError) as e:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
            if last:  # what a kill leaves: a prefix of a line
                out.torn_line = raw.decode("utf-8", errors="replace")
                log.warning("%s: line %d is torn (%s); dropped, its episode will run again", path, lineno, e)
                return out, good_end
            raise _bad_line(path, lineno, str(e)) from None
        try:
            _check_record(d)
        except ValueError as e:  # whole JSON with its newline: written so, never torn
            raise _bad_line(path, lineno, str(e)) from None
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


class _EpisodeIdentity(Protocol):
    """What membership compares of a run's episode (:class:`~semnav.sim.episodes.EpisodeSpec` is one)."""

    @property
    def house_id(self) -> str: ...

    @property
    def object_category(self) -> str: ...


SET_ASIDE_WHY: dict[str, str] = {
    "agent": "of an agent this run does not have",
    "episode": "of an episode not in this run's episode set",
    "mismatch": "whose house or target is not that of this run's episode of the same id",
}
"""Why a valid record is not one of the run's (the ``"why"`` of a :func:`split_members` entry) -> how to say it."""

_SET_ASIDE_FIX: dict[str, str] = {
    "agent": "delete their lines, or run the agent into this folder ({flags}) to count them",
    "episode": "delete their lines, or rerun with the --episodes and --seed that drew those episodes",
    "mismatch": "delete their lines (an eval resume then runs those episodes again)",
}


def split_members(rows: Iterable[dict[str, Any]], agents: Collection[str] | None,
                  episodes: Mapping[str, _EpisodeIdentity] | None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The records that belong to a run, and the others, each with why it is set aside.

    Args:
        rows: valid records (:meth:`RecordFile.load`'s ``rows``), episode and error records.
        agents: the run's agent names (``config.json``'s ``agents``); None: any agent.
        episodes: the run's episodes by id (``episodes.json.gz``); None: any episode.

    Returns:
        (records of the run, in order; set aside: ``{"agent", "episode_id", "why", "detail"}`` each, ``why``
        a key of :data:`SET_ASIDE_WHY`).
    """
    members: list[dict[str, Any]] = []
    aside: list[dict[str, Any]] = []
    wanted = None if agents is None else set(agents)
    for d in rows:
        a, e = record_key(d)
        why, detail = "", ""
        if wanted is not None and a not in wanted:
            why, detail = "agent", f"agent {a!r}"
        elif episodes is not None and e not in episodes:
            why, detail = "episode", f"{a}/{e}"
        elif episodes is not None:
            spec = episodes[e]
            said = (d.get("house_id", spec.house_id), d.get("object_category", spec.object_category))
            if said != (spec.house_id, spec.object_category):
                why, detail = "mismatch", (f"{a}/{e} says {said[0]!r}/{said[1]!r}, the run's episode is "
                                           f"{spec.house_id!r}/{spec.object_category!r}")
        if why:
            aside.append({"agent": a, "episode_id": e, "why": why, "detail": detail})
        else:
            members.append(d)
    return members, aside


def set_aside_lines(aside: Sequence[Mapping[str, Any]]) -> list[str]:
    """One line per kind of set-aside record (:func:`split_members`): how many, which, and how to repair it."""
    lines = []
    for why, said in SET_ASIDE_WHY.items():
        group = [str(d["detail"]) for d in aside if d["why"] == why]
        if not group:
            continue
        shown = list(dict.fromkeys(group))
        more = f" and {len(shown) - 3} more" if len(shown) > 3 else ""
        flags = " ".join(f"--agent {a}" for a in dict.fromkeys(str(d["agent"]) for d in aside if d["why"] == why))
        lines.append(f"{len(group)} record(s) {said} left out of the summary ({', '.join(shown[:3])}{more}); "
                     + _SET_ASIDE_FIX[why].format(flags=flags))
    return lines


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
        """Replace the file's content atomically (temporary file, fsync, rename: :func:`semnav.atomic.atomic_open`)."""
        with atomic_open(self.path, "wb", fsync=True) as f:
            for r in rows:
                f.write(_line(r))


def append_record(path: Path, record: Mapping[str, Any]) -> None:
    """Append one record line to ``path`` (see :meth:`RecordFile.append`)."""
    RecordFile(path).append(record)


__all__ = ["RECORDS_FILENAME", "REQUIRED_FIELDS", "SET_ASIDE_WHY", "ErrorRecord", "Key", "LoadedRecords", "RecordFile",
           "append_record", "is_error", "record_key", "set_aside_lines", "split_members", "to_jsonable"]
