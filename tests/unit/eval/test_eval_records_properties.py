"""Property-based tests (hypothesis) of ``episodes.jsonl``: torn tails, duplicates, garbage, interleaved appends.

The properties are those of :mod:`semnav.eval.records`' documented protocol:

* loading raises nothing but :class:`~semnav.errors.SemNavError`, and only for a bad line that a kill
  cannot leave: one that is not the last, or a last line that is whole JSON with its newline but not a record;
* every complete valid record is read exactly once (the first line of a repeated key), in file order;
* a torn last line (no newline, or not JSON) is dropped with a warning and ``repair`` truncates the file
  to the good prefix, after which appends load normally.
"""

from __future__ import annotations

import contextlib
import json
import logging
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semnav.errors import SemNavError
from semnav.eval.records import REQUIRED_FIELDS, RecordFile, record_key
from semnav.outcomes.metrics import EpisodeRecord

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

AGENTS = ("a", "b")


def episode_row(agent: str, ep: int, steps: int) -> dict:
    """A complete episode record dict."""
    return EpisodeRecord(f"e{ep}", "h", "bed", agent, 4.0, 5.0, 0.5, steps % 2 == 0, True, steps, 0,
                         {"n": steps, "s": "x\ny"}).to_json()


def error_row(agent: str, ep: int, steps: int) -> dict:
    """A complete error record dict."""
    return {"episode_id": f"e{ep}", "agent": agent, "house_id": "h", "object_category": "bed",
            "error": f"RuntimeError: {steps}", "traceback": "Traceback\n  ..."}


def line_of(d: dict) -> bytes:
    """The bytes :meth:`RecordFile.append` writes for ``d``."""
    return (json.dumps(d, separators=(",", ":")) + "\n").encode()


@st.composite
def records(draw: st.DrawFn) -> dict:
    """An episode or error record for a key drawn from a small set (so keys repeat)."""
    agent = draw(st.sampled_from(AGENTS))
    ep = draw(st.integers(0, 5))
    steps = draw(st.integers(0, 10_000))
    return (error_row if draw(st.booleans()) else episode_row)(agent, ep, steps)


def _missing_field(draw: st.DrawFn) -> bytes:
    d = episode_row("a", 0, 1)
    del d[draw(st.sampled_from(sorted(REQUIRED_FIELDS - {"agent", "episode_id"})))]
    return json.dumps(d).encode()


def _prefix(draw: st.DrawFn) -> bytes:
    whole = line_of(draw(records()))[:-1]
    return whole[: draw(st.integers(1, len(whole) - 1))]


BAD_VALUES = (("success", "false"), ("stopped", 1), ("agent", ["a"]), ("episode_id", 3), ("steps", -5), ("steps", 2.5),
              ("collisions", True), ("distance_to_goal", "abc"), ("path_length", -1.0), ("geodesic_distance", [4.0]))
"""A field and a value it cannot hold (each of the record's types and ranges)."""

GARBAGE_KINDS = ("text", "json_value", "no_key", "missing_field", "bad_extra", "bad_value", "utf8", "deep", "prefix")


@st.composite
def garbage(draw: st.DrawFn) -> bytes:
    """A non-blank line (without its newline) that is not a valid record."""
    kind = draw(st.sampled_from(GARBAGE_KINDS))
    if kind == "text":
        text = draw(st.text(alphabet=st.characters(blacklist_characters="\n", blacklist_categories=("Cs",)), max_size=30))
        return ("x" + text).encode()
    if kind == "json_value":
        v = draw(st.one_of(st.integers(), st.lists(st.integers(), max_size=3), st.text(max_size=5), st.none()))
        return json.dumps(v).encode()
    if kind == "no_key":
        return json.dumps({"agent": "a"} if draw(st.booleans()) else {"episode_id": "e0", "error": "x"}).encode()
    if kind == "missing_field":
        return _missing_field(draw)
    if kind == "bad_extra":
        return json.dumps(dict(episode_row("a", 1, 2), extra=[1, 2])).encode()
    if kind == "bad_value":
        name, value = draw(st.sampled_from(BAD_VALUES))
        base = episode_row("a", 1, 2) if name not in ("agent", "episode_id") or draw(st.booleans()) else error_row("a", 1, 2)
        return json.dumps(dict(base, **{name: value})).encode()
    if kind == "utf8":
        return b'{"agent":"a","episode_id":"\xff\xfe"}'
    if kind == "deep":
        return b"[" * 200_000  # deeper than the JSON decoder's recursion limit
    return _prefix(draw)


@dataclass
class Part:
    """One line of a generated file: a record, a blank line or garbage."""

    kind: str  # "record" | "blank" | "garbage"
    data: bytes
    row: dict | None = None


@st.composite
def parts(draw: st.DrawFn) -> list[Part]:
    out = []
    for _ in range(draw(st.integers(0, 12))):
        k = draw(st.sampled_from(("record", "record", "record", "record", "blank", "garbage")))
        if k == "record":
            r = draw(records())
            out.append(Part("record", line_of(r), r))
        elif k == "blank":
            out.append(Part("blank", draw(st.sampled_from([b"\n", b"  \n", b"\t\n"]))))
        else:
            out.append(Part("garbage", draw(garbage()) + b"\n"))
    return out


@st.composite
def tails(draw: st.DrawFn) -> bytes:
    """What a kill can leave after the last newline: nothing, a prefix of a line, a whole line without its newline."""
    k = draw(st.sampled_from(("none", "prefix", "whole", "garbage")))
    if k == "none":
        return b""
    if k == "prefix":
        return _prefix(draw)
    if k == "whole":
        return line_of(draw(records()))[:-1]
    return draw(garbage())


@contextlib.contextmanager
def warnings_of_records() -> Iterator[list[str]]:
    """Collect the messages :mod:`semnav.eval.records` logs at WARNING or above."""
    got: list[str] = []

    class _H(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            got.append(record.getMessage())

    logger = logging.getLogger("semnav.eval.records")
    h = _H(level=logging.WARNING)
    old = logger.level
    logger.addHandler(h)
    logger.setLevel(logging.WARNING)
    try:
        yield got
    finally:
        logger.removeHandler(h)
        logger.setLevel(old)


def expected(ps: list[Part]) -> tuple[list[dict], list[tuple[str, str]]]:
    """(first record of each key in order, repeated keys in order) of the complete record lines."""
    seen: set[tuple[str, str]] = set()
    rows, dups = [], []
    for p in ps:
        if p.kind != "record":
            continue
        assert p.row is not None
        k = record_key(p.row)
        if k in seen:
            dups.append(k)
        else:
            seen.add(k)
            rows.append(p.row)
    return rows, dups


def is_json(line: bytes) -> bool:
    """Whether a line (its newline included or not) parses as JSON: then it was written whole, not torn."""
    try:
        json.loads(line.decode("utf-8"))
    except (ValueError, RecursionError):
        return False
    return True


def canon(rows: list[dict]) -> list[str]:
    return [json.dumps(r, sort_keys=True) for r in rows]


@SETTINGS
@given(ps=parts(), tail=tails())
def test_loading_reads_every_complete_record_once_and_drops_only_a_torn_tail(ps: list[Part], tail: bytes) -> None:
    body = b"".join(p.data for p in ps)
    data = body + tail
    # The last line (the one ending at EOF, or at the file's final newline) may be torn; a bad line elsewhere
    # is corruption.
    last_is_bad_line = not tail and bool(ps) and ps[-1].kind == "garbage" and not is_json(ps[-1].data)
    bad_inside = [p for p in (ps[:-1] if last_is_bad_line else ps) if p.kind == "garbage"]
    good = ps[:-1] if last_is_bad_line else ps
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "episodes.jsonl"
        path.write_bytes(data)
        rf = RecordFile(path)
        with warnings_of_records() as warned:
            try:
                got = rf.load(repair=True)
            except SemNavError as e:
                assert bad_inside, f"refused a file whose only bad line is the last: {e}"
                assert path.read_bytes() == data  # a refused file is never touched
                return
        assert not bad_inside, "a bad line before the last was accepted"
        rows, dups = expected(good)
        assert canon(got.rows) == canon(rows)  # each complete record exactly once, the first of a key, in order
        assert got.duplicates == dups
        assert [r.episode_id for r in got.episodes] == [r["episode_id"] for r in rows if "error" not in r]
        torn = bool(tail.strip()) or last_is_bad_line
        assert (got.torn_line is not None) == torn
        assert torn == any("torn" in w for w in warned)
        assert len([w for w in warned if "repeats" in w]) == len(dups)
        # repair left exactly the good prefix; appends after it load normally
        assert path.read_bytes() == b"".join(p.data for p in good)
        extra = episode_row("z", 99, 7)
        rf.append(extra)
        again = rf.load()
        assert canon(again.rows) == canon([*rows, extra]) and again.torn_line is None


@SETTINGS
@given(ps=parts(), tail=tails())
def test_load_without_repair_never_touches_the_file(ps: list[Part], tail: bytes) -> None:
    data = b"".join(p.data for p in ps) + tail
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "episodes.jsonl"
        path.write_bytes(data)
        with contextlib.suppress(SemNavError), warnings_of_records():
            RecordFile(path).load(repair=False)
        assert path.read_bytes() == data


@SETTINGS
@given(steps=st.lists(st.tuples(st.integers(0, 1), records(), st.integers(0, 4)), max_size=20))
def test_interleaved_appends_and_torn_writes_resume_to_each_record_once(steps: list[tuple[int, dict, int]]) -> None:
    """Two writers append in any order; some writes are torn (a kill) and then repaired (a resume).

    Whatever the interleaving, the file loads to the first complete record of each key, in the order the
    complete appends happened; torn writes leave nothing behind.
    """
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "episodes.jsonl"
        writers = (RecordFile(path), RecordFile(path))
        done: list[dict] = []
        with warnings_of_records() as warned:
            for who, rec, torn_at in steps:
                if torn_at == 0:  # a kill mid-write: a proper prefix of the line, then the resume's repair
                    line = line_of(rec)
                    with open(path, "ab") as f:
                        f.write(line[: max(1, len(line) // 2)])
                    got = writers[1 - who].load(repair=True)
                    assert got.torn_line is not None
                else:
                    writers[who].append(rec)
                    done.append(rec)
            got = writers[0].load(repair=True)
        rows, dups = expected([Part("record", line_of(r), r) for r in done])
        assert canon(got.rows) == canon(rows) and got.duplicates == dups and got.torn_line is None
        assert sum("torn" in w for w in warned) == sum(t == 0 for _, _, t in steps)
