"""episodes.jsonl: atomic appends, torn last lines dropped and truncated, corruption refused."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from semnav.errors import SemNavError
from semnav.eval.records import RecordFile, is_error, record_key, to_jsonable
from semnav.outcomes.metrics import EpisodeRecord


def row(i: int, agent: str = "a") -> dict:
    return EpisodeRecord(f"e{i}", "h", "bed", agent, 4.0, 5.0, 0.0, True, True, 10 + i, 0, {"k": i}).to_json()


def test_append_then_load_round_trips_in_order(tmp_path: Path) -> None:
    rf = RecordFile(tmp_path / "episodes.jsonl")
    for i in range(3):
        rf.append(row(i))
    rf.append({"episode_id": "e9", "agent": "a", "error": "RuntimeError: x", "traceback": "tb"})
    text = (tmp_path / "episodes.jsonl").read_text()
    assert text.count("\n") == 4 and text.endswith("\n")
    got = rf.load()
    assert [record_key(d) for d in got.rows] == [("a", "e0"), ("a", "e1"), ("a", "e2"), ("a", "e9")]
    assert [r.steps for r in got.episodes] == [10, 11, 12]
    assert [is_error(d) for d in got.rows] == [False, False, False, True]
    assert got.errors[0]["traceback"] == "tb"
    assert got.torn_line is None and got.keys(include_errors=False) == {("a", "e0"), ("a", "e1"), ("a", "e2")}


@pytest.mark.parametrize("tail", ['{"episode_id": "e3", "agent": "a", "succ', '{"episode_id":"e3","agent":"a"}', "\x00\x00"])
def test_torn_last_line_is_reported_dropped_and_truncated(tmp_path: Path, tail: str, caplog) -> None:
    p = tmp_path / "episodes.jsonl"
    rf = RecordFile(p)
    rf.append(row(0))
    rf.append(row(1))
    good = p.read_bytes()
    with open(p, "ab") as f:
        f.write(tail.encode())  # no newline: a write cut short (even a complete-looking object)
    with caplog.at_level(logging.WARNING):
        got = rf.load(repair=False)
    assert got.torn_line is not None and "torn" in caplog.text
    assert [d["episode_id"] for d in got.rows] == ["e0", "e1"]
    assert p.read_bytes() == good + tail.encode()  # without repair the file is untouched
    got = rf.load(repair=True)
    assert p.read_bytes() == good  # truncated to the last complete line
    rf.append(row(2))
    assert [d["episode_id"] for d in rf.load().rows] == ["e0", "e1", "e2"]


def test_bad_line_in_the_middle_is_an_error(tmp_path: Path) -> None:
    p = tmp_path / "episodes.jsonl"
    p.write_text(json.dumps(row(0)) + "\n" + "{not json\n" + json.dumps(row(1)) + "\n")
    with pytest.raises(SemNavError, match="line 2"):
        RecordFile(p).load()


def test_duplicate_keys_keep_the_first(tmp_path: Path, caplog) -> None:
    p = tmp_path / "episodes.jsonl"
    rf = RecordFile(p)
    rf.append(row(0))
    dup = row(0)
    dup["steps"] = 99
    rf.append(dup)
    rf.append(row(0, agent="b"))  # same episode, other agent: a different key
    with caplog.at_level(logging.WARNING):
        got = rf.load()
    assert got.duplicates == [("a", "e0")]
    assert [(d["agent"], d["steps"]) for d in got.rows] == [("a", 10), ("b", 10)]


def test_rewrite_replaces_content_and_missing_file_is_empty(tmp_path: Path) -> None:
    p = tmp_path / "episodes.jsonl"
    assert RecordFile(p).load().rows == []
    rf = RecordFile(p)
    for i in range(3):
        rf.append(row(i))
    rf.rewrite([row(1)])
    assert [d["episode_id"] for d in rf.load().rows] == ["e1"]
    assert not list(tmp_path.glob("*.tmp"))


def test_to_jsonable_makes_strict_json() -> None:
    d = to_jsonable({"a": np.float32(1.5), "b": [np.int64(2), math.nan], "c": np.arange(2), "d": (math.inf,)})
    assert d == {"a": 1.5, "b": [2, None], "c": [0, 1], "d": [None]}
    json.dumps(d, allow_nan=False)


# ----------------------------------------------------------------------------- issue 26, item 4: meaning, not presence
BAD_VALUES = [
    ("success", "false", "'success' is \"false\" (a string): want true or false"),
    ("agent", ["oracle"], "'agent' is [\"oracle\"] (a list): want a string"),
    ("steps", -5, "'steps' is -5 (a number): want a whole number >= 0"),
    ("distance_to_goal", "abc", "'distance_to_goal' is \"abc\" (a string): want a number of metres >= 0, or null"),
    ("collisions", 1.5, "'collisions' is 1.5"),
    ("path_length", -0.5, "'path_length' is -0.5"),
    ("stopped", 1, "'stopped' is 1 (a number): want true or false"),
    ("extra", [1], "'extra' is [1] (a list): want an object or null"),
]


@pytest.mark.parametrize(("name", "value", "said"), BAD_VALUES)
@pytest.mark.parametrize("where", ["middle", "last"])
def test_a_field_of_the_wrong_type_or_range_is_refused_naming_the_line_and_the_repair(
        tmp_path: Path, name: str, value: object, said: str, where: str) -> None:
    p = tmp_path / "episodes.jsonl"
    bad = dict(row(1), **{name: value})
    good = [row(0), bad, row(2)] if where == "middle" else [row(0), row(2), bad]
    p.write_text("".join(json.dumps(d) + "\n" for d in good))  # a whole line, newline and all: never torn
    before = p.read_bytes()
    with pytest.raises(SemNavError) as e:
        RecordFile(p).load(repair=True)
    msg = str(e.value)
    lineno = 2 if where == "middle" else 3
    assert f"line {lineno} is not a valid record" in msg and said in msg, msg
    assert f"sed -i '{lineno}d' {p}" in msg and "fix that line, or delete it" in msg  # how to repair it
    assert "\n" not in msg
    assert p.read_bytes() == before  # refused, never truncated away


def test_a_corrupted_middle_line_says_how_to_repair_it(tmp_path: Path) -> None:
    p = tmp_path / "episodes.jsonl"
    p.write_text(json.dumps(row(0)) + "\n" + "{not json\n" + json.dumps(row(1)) + "\n")
    with pytest.raises(SemNavError) as e:
        RecordFile(p).load()
    assert f"sed -i '2d' {p}" in str(e.value) and "its episode runs again on resume" in str(e.value)


def test_values_read_back_are_of_their_field_types() -> None:
    d = dict(row(0), geodesic_distance=None, spl="anything")  # derived keys are recomputed, never read
    rec = EpisodeRecord.from_json(d)
    assert rec.geodesic_distance == math.inf and rec.success is True and type(rec.steps) is int
    assert type(EpisodeRecord.from_json(dict(row(0), path_length=5)).path_length) is float
    with pytest.raises(ValueError, match="a record without steps"):
        EpisodeRecord.from_json({k: v for k, v in row(0).items() if k != "steps"})


def test_error_records_are_checked_like_episode_records(tmp_path: Path) -> None:
    from semnav.eval.records import ErrorRecord

    ok = ErrorRecord("e9", "a", "RuntimeError: x", "h", "bed", math.inf, "tb").to_json()
    assert ok["geodesic_distance"] is None and ErrorRecord.from_json(ok).geodesic_distance == math.inf
    p = tmp_path / "episodes.jsonl"
    p.write_text(json.dumps(dict(ok, error=["x"])) + "\n" + json.dumps(row(0)) + "\n")
    with pytest.raises(SemNavError, match=r"line 1 .*'error' is \[\"x\"\] \(a list\): want a string"):
        RecordFile(p).load()
