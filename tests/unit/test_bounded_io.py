"""The one bounded reader (:mod:`semnav.bounded`), the atomic writer (:mod:`semnav.atomic`) and the limits'
refusal lines (:mod:`semnav.limits`), issue 26, items 2, 3 and 6.

Before: every compressed input was decompressed whole (a 2 MB ``.jsonl.gz`` of 2 GiB of spaces took 4.3 GB and
31 s before "no house loaded"); a write that failed for lack of space left its ``.tmp`` file behind and the
error named no file. Bombs here are made on the fly by streaming filler through the compressor
(:mod:`tests.bombs`), so each test stays small and fast.
"""

from __future__ import annotations

import bz2
import errno
import gzip
import io
import json
import pickle
import time
from pathlib import Path
from typing import Any

import pytest
from tests.bombs import bz2_bomb, gzip_bomb

from semnav.atomic import atomic_open, temporary_path, write_atomic
from semnav.bounded import BoundedReader, check_size, compression, json_lines, read_document, read_json
from semnav.errors import LimitExceeded
from semnav.limits import MIB, LimitsConfig

SMALL = LimitsConfig(input_mb=4, document_mb=2, line_mb=1, array_mb=1)


def assert_names_the_limit(e: LimitExceeded, key: str, path: Path | None = None) -> None:
    """The refusal is one line naming the input, the limit and the ``--set`` that raises it."""
    msg = str(e)
    assert "\n" not in msg
    assert f"limits.{key}=" in msg and f"--set limits.{key}=N" in msg, msg
    assert e.key == f"limits.{key}"
    if path is not None:
        assert str(path) in msg


# ----------------------------------------------------------------------------- reading
def test_compression_is_told_by_the_first_bytes(tmp_path: Path) -> None:
    (tmp_path / "a").write_bytes(gzip.compress(b"{}"))
    (tmp_path / "b").write_bytes(bz2.compress(b"{}"))
    (tmp_path / "c.gz").write_bytes(b"{}")  # a plain file, whatever its name says
    assert [compression(tmp_path / n) for n in ("a", "b", "c.gz")] == ["gzip", "bz2", None]
    assert read_json(tmp_path / "a") == read_json(tmp_path / "b") == read_json(tmp_path / "c.gz") == {}


@pytest.mark.parametrize("bomb", [gzip_bomb, bz2_bomb], ids=["gzip", "bz2"])
def test_a_line_longer_than_the_limit_is_refused_once_it_passes_it(tmp_path: Path, bomb: Any) -> None:
    """8 MiB of blank space and then a house: blank space without a newline is still one line."""
    p = bomb(tmp_path / "houses.jsonl.gz", 8 * MIB, suffix=b'{"a": 1}\n')
    with pytest.raises(LimitExceeded) as e:
        list(json_lines(p, SMALL))
    assert_names_the_limit(e.value, "line_mb", p)
    assert "line 1 is longer than 1 MiB" in str(e.value)


def test_lines_are_numbered_and_blank_lines_skipped(tmp_path: Path) -> None:
    p = tmp_path / "h.jsonl.gz"
    p.write_bytes(gzip.compress(b'{"a": 1}\n\n   \n  {"b": 2}  \n\t\n{"c": 3}'))
    assert list(json_lines(p)) == [(1, '{"a": 1}'), (4, '  {"b": 2}  '), (6, '{"c": 3}')]
    long = tmp_path / "long.jsonl"
    long.write_bytes(b"{}\n" + b"x" * MIB + b"\n{}\n")  # exactly the limit: kept
    assert [n for n, _ in json_lines(long, SMALL)] == [1, 2, 3]
    long.write_bytes(b"{}\n" + b"x" * (MIB + 1) + b"\n{}\n")
    with pytest.raises(LimitExceeded, match="line 2 is longer than 1 MiB"):
        list(json_lines(long, SMALL))


def test_a_file_of_blank_lines_is_read_without_a_python_loop_a_line(tmp_path: Path) -> None:
    """16 M newlines (the spaces bomb's cousin): counted at C speed, and the line numbers stay right."""
    p = gzip_bomb(tmp_path / "nl.jsonl.gz", 16 * MIB, fill=b"\n", suffix=b'{"last": true}\n')
    t = time.process_time()
    assert list(json_lines(p)) == [(16 * MIB + 1, '{"last": true}')]
    assert time.process_time() - t < 5.0  # a line-by-line loop takes about 7 s of CPU here; this about 0.1 s


def test_the_whole_file_is_capped_even_when_each_line_fits(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "many.jsonl.gz", 6 * MIB, fill=b'{"a": "' + b"x" * 1000 + b'"}\n')
    with pytest.raises(LimitExceeded) as e:
        for _ in json_lines(p, SMALL):
            pass
    assert_names_the_limit(e.value, "input_mb", p)
    assert "holds more than 4 MiB once decompressed" in str(e.value)


def test_a_document_is_read_whole_within_its_limit(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "doc.json.gz", 8 * MIB, prefix=b'{"a": "', suffix=b'"}')
    with pytest.raises(LimitExceeded) as e:
        read_json(p, SMALL)
    assert_names_the_limit(e.value, "document_mb", p)
    ok = gzip_bomb(tmp_path / "ok.json.gz", MIB, prefix=b'{"a": "', suffix=b'"}')
    assert len(read_json(ok, SMALL)["a"]) == MIB


def test_a_plain_document_beyond_the_limit_is_refused_from_its_size(tmp_path: Path, monkeypatch) -> None:
    p = tmp_path / "big.json"
    with open(p, "wb") as f:
        f.truncate(3 * MIB)  # sparse: nothing to read
    monkeypatch.setattr(BoundedReader, "read", lambda *a: pytest.fail("the file was read"))
    with pytest.raises(LimitExceeded) as e:
        read_document(p, SMALL)
    assert_names_the_limit(e.value, "document_mb", p)


def test_a_declared_object_beyond_the_piece_limit_is_refused_before_it_is_read(tmp_path: Path) -> None:
    p = tmp_path / "x.bz2"
    p.write_bytes(bz2.compress(b"tiny"))
    with BoundedReader(p, SMALL, piece="array_mb", piece_what="one array") as f:
        with pytest.raises(LimitExceeded) as e:
            f.read(2 << 30)  # 2 GiB asked of a 4-byte file: refused from the request alone
        assert_names_the_limit(e.value, "array_mb", p)
        assert "declares an object of 2048 MiB, more than one array may hold" in str(e.value)
        with pytest.raises(LimitExceeded):
            f.readinto(memoryview(bytearray(2 * MIB)))
        assert f.read(2) == b"ti" and f.count == 2


def test_check_size_streams_without_keeping(tmp_path: Path) -> None:
    p = gzip_bomb(tmp_path / "big.json.gz", 3 * MIB)
    assert check_size(p, LimitsConfig(document_mb=4)) == 3 * MIB
    with pytest.raises(LimitExceeded) as e:
        check_size(p, SMALL)
    assert_names_the_limit(e.value, "document_mb", p)


def test_corrupt_compressed_data_raises_what_gzip_raises(tmp_path: Path) -> None:
    p = tmp_path / "cut.json.gz"
    p.write_bytes(gzip.compress(json.dumps({"a": list(range(1000))}).encode())[:-30])
    with pytest.raises((EOFError, OSError)):
        read_json(p)


# ----------------------------------------------------------------------------- limits
def test_limits_are_positive_integers_and_refusals_name_them() -> None:
    with pytest.raises(ValueError, match="line_mb must be an integer >= 1"):
        LimitsConfig(line_mb=0)
    limits = LimitsConfig(episodes=10, sweep_labels=4, workers_per_core=2)
    limits.check_episodes(10)
    with pytest.raises(LimitExceeded) as e:
        limits.check_episodes(99999999999999999999)
    assert_names_the_limit(e.value, "episodes")
    with pytest.raises(LimitExceeded) as e:
        limits.check_sweep(6, "2 agents x 3 settings")
    assert_names_the_limit(e.value, "sweep_labels")
    assert "the sweep has 6 labels (2 agents x 3 settings)" in str(e.value)
    assert limits.check_workers(2, 2) is False and limits.check_workers(3, 2) is True
    with pytest.raises(LimitExceeded) as e:
        limits.check_workers(5, 2)
    assert_names_the_limit(e.value, "workers_per_core")


def test_a_refusal_pickles_back_from_a_worker() -> None:
    with pytest.raises(LimitExceeded) as e:
        LimitsConfig(episodes=1).check_episodes(2)
    back = pickle.loads(pickle.dumps(e.value))
    assert (str(back), back.key, back.limit) == (str(e.value), "limits.episodes", 1)


# ----------------------------------------------------------------------------- writing
def test_an_atomic_write_replaces_the_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    p = tmp_path / "summary.json"
    p.write_text("old")
    write_atomic(p, "new")
    assert p.read_text() == "new" and sorted(x.name for x in tmp_path.iterdir()) == ["summary.json"]


class _Full(io.RawIOBase):
    """A file whose writes fail as a full disk's do: ENOSPC, naming no file."""

    def writable(self) -> bool:
        return True

    def write(self, b: Any) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_leaves_no_temporary_and_the_error_names_the_file(tmp_path: Path, monkeypatch) -> None:
    p = tmp_path / "summary.json"
    p.write_text("old")
    real_open = open

    def full_open(path: Any, mode: str = "r", **kw: Any) -> Any:
        if Path(path) == temporary_path(p):
            real_open(path, mode, **kw).close()  # the temporary file is created (empty), as on a full disk
            return _Full()
        return real_open(path, mode, **kw)

    monkeypatch.setattr("builtins.open", full_open)
    with pytest.raises(OSError) as e:
        write_atomic(p, "new")
    monkeypatch.undo()
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(p)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["summary.json"] and p.read_text() == "old"


def test_any_failure_inside_the_block_removes_the_temporary(tmp_path: Path) -> None:
    p = tmp_path / "plot.png"
    with pytest.raises(RuntimeError):
        with atomic_open(p, "wb") as f:
            f.write(b"half")
            raise RuntimeError("the plot failed")
    assert list(tmp_path.iterdir()) == []
