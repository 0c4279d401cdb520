"""Run folders are never clobbered (issue 13, items 1 and 8).

Before: ``semnav demo --out DIR`` deleted a finished eval's ``episodes.jsonl``, ``config.json`` and summaries
before taking the folder's lock; with an eval running there it deleted its records, then reported the lock
(and the eval crashed later on the missing ``config.json``). A resume refused for a corrupted
``episodes.jsonl`` had already rewritten ``config.json`` and ``episodes.json.gz``.
Now every command that writes a folder takes its lock first and checks everything before writing anything.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from tests.integration.eval_helpers import six_episodes

from semnav.cli import main

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


def eval_argv(out: Path, n: int = 2, *extra: str) -> list[str]:
    return ["eval", "--out", str(out), "--episodes", str(n), "--agent", "oracle", "--quiet", *SMALL_SETS, *extra]


def demo_argv(out: Path, *extra: str) -> list[str]:
    return ["demo", "--out", str(out), "--agent", "oracle", *SMALL_SETS, *extra]


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (the lock file aside) -> its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != ".lock"}


@contextmanager
def held_lock(folder: Path) -> Iterator[None]:
    """Hold the folder's lock the way another semnav process would (its own open file description)."""
    fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield
    finally:
        os.close(fd)


def one_error_line(err: str, *needles: str) -> None:
    lines = [s for s in err.splitlines() if not s.startswith("INFO ")]
    assert len(lines) == 1 and lines[0].startswith("semnav: error: "), err
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.fixture(scope="module")
def finished_eval(tmp_path_factory) -> Path:
    """A finished 2-episode oracle eval folder (copy it before changing it)."""
    six_episodes()  # skips without headless GL
    out = tmp_path_factory.mktemp("finished") / "run"
    assert main(eval_argv(out)) == 0
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 2
    return out


def copy_of(run: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "run"
    shutil.copytree(run, dst)
    return dst


@pytest.mark.egl
@pytest.mark.subprocess
def test_demo_refuses_a_finished_eval_folder_and_deletes_nothing(finished_eval: Path, tmp_path: Path, capsys) -> None:
    out = copy_of(finished_eval, tmp_path)
    before = snapshot(out)
    capsys.readouterr()
    assert main(demo_argv(out)) == 2
    one_error_line(capsys.readouterr().err, "holds the records of a `semnav eval` run", "--force")
    assert snapshot(out) == before
    # --force replaces them with the demo's own outputs
    assert main(demo_argv(out, "--force")) == 0
    rows = [json.loads(s) for s in (out / "episodes.jsonl").read_text().splitlines()]
    assert [d["episode_id"] for d in rows] == ["s0-00000"]
    assert json.loads((out / "config.json").read_text())["command"] == "demo"
    assert (out / "episode.mp4").is_file()


def test_demo_into_a_folder_being_written_touches_nothing(finished_eval: Path, tmp_path: Path, capsys) -> None:
    out = copy_of(finished_eval, tmp_path)
    before = snapshot(out)
    capsys.readouterr()
    with held_lock(out):  # an eval running there
        assert main(demo_argv(out)) == 2
        one_error_line(capsys.readouterr().err, "another semnav run")
        assert snapshot(out) == before
        assert main(demo_argv(out, "--force")) == 2  # not even --force goes past a held lock
        one_error_line(capsys.readouterr().err, "another semnav run")
        assert main(eval_argv(out)) == 2
        one_error_line(capsys.readouterr().err, "another semnav run")
    assert snapshot(out) == before  # its records, config.json and summaries are all still there


@pytest.mark.egl
@pytest.mark.subprocess
@pytest.mark.slow
def test_a_demo_folder_is_replaced_by_a_demo_but_refused_by_an_eval(tmp_path: Path, capsys) -> None:
    six_episodes()
    out = tmp_path / "demo"
    assert main(demo_argv(out)) == 0
    assert main(demo_argv(out, "--seed", "1")) == 0  # a demo folder: replaced without --force
    before = snapshot(out)
    capsys.readouterr()
    assert main(eval_argv(out)) == 2
    one_error_line(capsys.readouterr().err, "holds the records of a `semnav demo` run")
    assert snapshot(out) == before


def test_records_without_a_config_are_refused_unless_forced(finished_eval: Path, tmp_path: Path, capsys) -> None:
    out = copy_of(finished_eval, tmp_path)
    (out / "config.json").unlink()  # what the old demo bug left behind, or a foreign folder
    before = snapshot(out)
    capsys.readouterr()
    assert main(eval_argv(out)) == 2
    one_error_line(capsys.readouterr().err, "records without a config.json")
    assert snapshot(out) == before
    assert main(eval_argv(out, 2, "--force")) == 0
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 2  # resumed: nothing ran twice


def test_a_resume_refused_for_corrupted_records_writes_nothing(finished_eval: Path, tmp_path: Path, capsys) -> None:
    out = copy_of(finished_eval, tmp_path)
    p = out / "episodes.jsonl"
    p.write_bytes(b"garbage\n" + p.read_bytes())
    before = snapshot(out)
    capsys.readouterr()
    assert main(eval_argv(out, 3)) == 2  # 3 episodes: a config.json / episodes.json.gz rewrite would show
    one_error_line(capsys.readouterr().err, "line 1 is not a valid record")
    assert snapshot(out) == before


def test_report_takes_the_lock_and_prints_without_writing_while_a_run_holds_it(finished_eval: Path, tmp_path: Path,
                                                                              capsys) -> None:
    out = copy_of(finished_eval, tmp_path)
    (out / "summary.md").unlink()
    before = snapshot(out)
    capsys.readouterr()
    with held_lock(out):
        assert main(["report", str(out)]) == 0
        got = capsys.readouterr()
        assert "| oracle | 2 |" in got.out and "nothing was written" in got.err
        assert main(["report", str(out), "--topdown", "1"]) == 2
        one_error_line(capsys.readouterr().err, "--topdown when it has finished")
    assert snapshot(out) == before
    assert main(["report", str(out)]) == 0
    assert (out / "summary.md").is_file()
