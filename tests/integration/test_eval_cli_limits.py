"""Bounded inputs and sizes at the command line (issue 26, items 2, 3 and the small ones of item 6).

Each case ends in one line and the documented exit status, before anything is written or sampled:

* a decompression bomb given to ``--houses`` or ``--semmap`` (before: 4.3 GB and about 30 s, then "no house
  loaded" or "channel 0 is empty");
* ``--episodes 99999999999999999999`` (before: sampled up front until the memory ran out, 12.5 GB);
* a sweep of two 1000-value grids, 10^6 labels (before: 2.1 GB and nothing written after 120 s); a sweep
  now says its size before it starts;
* ``--seed -5`` (before: numpy's traceback, exit 1); ``--workers`` beyond the cores (before: no word);
* an unreadable ``config.json`` (before: reported as missing); a write that fails for lack of space
  (before: the ``.tmp`` file stayed, and the error named no file).
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import json
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from tests.bombs import gzip_bomb, map_bomb

from semnav.cli import main
from semnav.eval.evaluate import LOCK_FILENAME
from semnav.outcomes.metrics import EpisodeRecord

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]
REPO = Path(__file__).resolve().parents[2]
MIB = 1 << 20
BOMB_MB = 17
"""MiB of blank space in the houses bomb: one past the default ``limits.line_mb`` (checked in the test)."""


def one_error_line(err: str, *needles: str) -> str:
    lines = [s for s in err.splitlines() if not s.startswith(("INFO ", "WARNING ", "sweep: "))]
    assert len(lines) == 1 and lines[0].startswith("semnav: error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def names_the_limit(line: str, key: str) -> None:
    assert f"limits.{key}=" in line and f"--set limits.{key}=N" in line, line


@pytest.fixture
def no_sampling(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if any episode is sampled (the refusals come first; before, they never came)."""
    import semnav.sim.episodes

    with contextlib.suppress(ImportError):  # the commands sample through it (a function-level import)
        importlib.import_module("semnav.datasets.ovon")

    def refuse(*a: Any, **kw: Any) -> Any:
        raise AssertionError("episodes were sampled")

    real = semnav.sim.episodes.sample_episodes
    for module in list(sys.modules.values()):  # the function wherever it was imported by name
        if getattr(module, "sample_episodes", None) is real:
            monkeypatch.setattr(module, "sample_episodes", refuse)


# ----------------------------------------------------------------------------- item 2: bombs
def test_a_houses_bomb_is_one_line_naming_the_limit(tmp_path: Path, procthor_dir: Path, capsys) -> None:
    bomb = gzip_bomb(tmp_path / "houses.jsonl.gz", BOMB_MB * MIB)
    out = tmp_path / "run"
    argv = ["eval", "--houses", str(bomb), "--asset-sizes", str(procthor_dir / "asset_sizes.json"), "--episodes", "1",
            "--out", str(out), "--quiet", *SMALL_SETS]
    assert main(argv) == 2
    line = one_error_line(capsys.readouterr().err, str(bomb), "line 1 is longer than")
    names_the_limit(line, "line_mb")
    assert not out.exists()
    assert main([*argv, "--set", f"limits.line_mb={BOMB_MB + 1}"]) == 2  # raised: read, and found empty
    one_error_line(capsys.readouterr().err, "no house loaded")
    from semnav.limits import LimitsConfig

    assert LimitsConfig().line_mb == BOMB_MB - 1


def test_a_semmap_bomb_is_one_line_naming_the_limit(tmp_path: Path, capsys) -> None:
    split = tmp_path / "val"
    split.mkdir()
    map_bomb(split / "val_info.pbz2", data_bytes=4096)  # declares 2 GiB
    out = tmp_path / "run"
    assert main(["eval", "--semmap", str(split), "--episodes", "1", "--out", str(out), "--quiet", *SMALL_SETS]) == 2
    line = one_error_line(capsys.readouterr().err, "val_info.pbz2", "declares an object of 2048 MiB")
    names_the_limit(line, "array_mb")
    assert not out.exists()


# ----------------------------------------------------------------------------- item 3: sizes
def test_an_absurd_episode_count_is_refused_before_sampling(tmp_path: Path, capsys, no_sampling: None) -> None:
    out = tmp_path / "run"
    assert main(["eval", "--episodes", "99999999999999999999", "--out", str(out), "--quiet", *SMALL_SETS]) == 2
    line = one_error_line(capsys.readouterr().err, "--episodes 99999999999999999999")
    names_the_limit(line, "episodes")
    assert main(["export-habitat-dataset", "--episodes", "99999999999999999999", "--out", str(out)]) == 2
    names_the_limit(one_error_line(capsys.readouterr().err), "episodes")
    assert not out.exists()


def _grid(key: str, n: int) -> str:
    return f"{key}=" + ",".join(str(i) for i in range(n))


def test_an_absurd_sweep_is_refused_before_its_labels_are_made(tmp_path: Path, capsys, monkeypatch,
                                                               no_sampling: None) -> None:
    import semnav.eval.sweep

    def expand(*a: Any, **kw: Any) -> Any:
        raise AssertionError("the labels were made")

    monkeypatch.setattr(semnav.eval.sweep, "expand", expand)
    out = tmp_path / "run"
    argv = ["sweep", "--grid", _grid("agent.scorer.noise_sigma", 1000), "--grid", _grid("agent.scorer.seed", 1000),
            "--out", str(out), "--quiet"]
    assert main(argv) == 2
    line = one_error_line(capsys.readouterr().err, "the sweep has 1000000 labels (1 agent x 1000 x 1000 settings)")
    names_the_limit(line, "sweep_labels")
    assert not out.exists()
    with pytest.raises(AssertionError, match="the labels were made"):  # raised, it goes on
        main([*argv, "--set", "limits.sweep_labels=1000000"])


def test_a_sweep_says_its_size_before_it_starts(tmp_path: Path, capsys, monkeypatch) -> None:
    """Once everything is checked (a bad grid or folder is refused with its one line alone), before the first
    episode: here the evaluation itself is replaced by a stop."""
    import semnav.eval.evaluate
    from semnav.errors import SemNavError

    def run_eval(*a: Any, **kw: Any) -> Any:
        raise SemNavError("stopped before the first episode")

    monkeypatch.setattr(semnav.eval.evaluate, "run_eval", run_eval)
    argv = ["sweep", "--agent", "semnav", "--agent", "semnav-greedy", "--grid", "agent.scorer.noise_sigma=0,0.1,0.2",
            "--episodes", "2", "--out", str(tmp_path / "run"), "--quiet", *SMALL_SETS]
    assert main(argv) == 2
    lines = [s for s in capsys.readouterr().err.splitlines() if not s.startswith(("INFO ", "WARNING "))]
    assert lines == ["sweep: 2 agents x 3 settings = 6 labels, 2 episodes each: 12 episode runs",
                     "semnav: error: stopped before the first episode"], lines


# ----------------------------------------------------------------------------- item 6: the small ones
@pytest.mark.parametrize("command", [["eval", "--out", "OUT"], ["demo", "--out", "OUT"],
                                     ["export-habitat-dataset", "--out", "OUT"]], ids=["eval", "demo", "export"])
def test_a_negative_seed_is_one_line_exit_2(tmp_path: Path, capsys, command: list[str]) -> None:
    argv = [str(tmp_path / "run") if a == "OUT" else a for a in command]
    assert main([*argv, "--seed", "-5"]) == 2
    one_error_line(capsys.readouterr().err, "argument --seed", ">= 0", "-5")
    assert not (tmp_path / "run").exists()


def test_workers_beyond_the_cores_warn_and_far_beyond_are_refused(tmp_path: Path, capsys, monkeypatch, caplog,
                                                                  no_sampling: None) -> None:
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)  # this process: 2 cores
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    out = tmp_path / "run"
    argv = ["eval", "--episodes", "1", "--out", str(out), "--quiet", *SMALL_SETS]
    assert main([*argv, "--workers", "9"]) == 2  # 4 a core at most, by default
    line = one_error_line(capsys.readouterr().err, "--workers 9", "2 CPU cores")
    names_the_limit(line, "workers_per_core")
    with caplog.at_level(logging.WARNING, logger="semnav"), pytest.raises(AssertionError, match="sampled"):
        main([*argv, "--workers", "3"])  # goes on (to the sampling this test stops), with a warning
    assert any("--workers 3 is more than the 2 CPU cores" in r.getMessage() for r in caplog.records), caplog.text
    with pytest.raises(AssertionError, match="sampled"):  # raised: not refused
        main([*argv, "--workers", "9", "--set", "limits.workers_per_core=8"])


def _write_run(out: Path) -> None:
    out.mkdir(parents=True)
    rows = [EpisodeRecord(f"e{i}", "h", "bed", "oracle", 4.0, 5.0, 0.0, True, True, 20, 1, {"wall_s": 0.5}).to_json()
            for i in range(2)]
    (out / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (out / "config.json").write_text(json.dumps({"command": "eval", "agents": ["oracle"]}))


def test_an_unreadable_config_is_reported_as_unreadable_not_missing(tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "run"
    _write_run(out)
    cfg = out / "config.json"
    real = Path.read_text

    def read_text(self: Path, *a: Any, **kw: Any) -> str:
        if self == cfg:  # tests may run as root, for whom chmod 000 stops no read: the kernel's answer is faked
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real(self, *a, **kw)

    monkeypatch.setattr(Path, "read_text", read_text)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["eval", "--agent", "oracle", "--episodes", "2", "--out", str(out), "--quiet", *SMALL_SETS]) == 2
    one_error_line(capsys.readouterr().err, str(cfg), "cannot be read", "Permission denied")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != LOCK_FILENAME} == before


def _small_file_limit() -> None:  # in the child, before it runs semnav: writes beyond 256 bytes fail (EFBIG)
    import resource

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (256, 256))


@pytest.mark.subprocess
def test_a_failed_write_leaves_no_temporary_and_names_the_file(tmp_path: Path) -> None:
    """``semnav report`` on a disk that refuses the write: a file-size limit (EFBIG) fails ``write()`` the way
    a full disk's ENOSPC does (no file named) and needs no mount."""
    out = tmp_path / "run"
    _write_run(out)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "src"), str(REPO)]))
    proc = subprocess.run([sys.executable, "-m", "semnav.cli", "report", str(out)], capture_output=True, text=True,
                          env=env, preexec_fn=_small_file_limit, timeout=120)
    assert proc.returncode == 2, proc.stderr
    one_error_line(proc.stderr, str(out / "summary.json"), "File too large")
    left = sorted(p.name for p in out.iterdir())
    assert not [n for n in left if n.endswith(".tmp")] and "summary.json" not in left, left
