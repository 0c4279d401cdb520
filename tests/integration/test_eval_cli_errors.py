"""One line, exit 2, nothing written, for every user-facing error; a non-zero exit when every episode errored.

Issue 13, items 4 and 5. Before: a read-only or full ``--out`` (PermissionError, ENOSPC, EFBIG) and an
``--out`` that is a file ended in a traceback with exit 1; an eval whose every episode was an error record
(``--set sim.width=100000 --set sim.height=100000``: framebuffer incomplete) exited 0.
"""

from __future__ import annotations

import errno
import logging
import math
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from tests.integration.eval_helpers import SMALL, plan, six_episodes

import semnav.eval.agents
from semnav.agents.oracle import OracleAgent
from semnav.cli import main
from semnav.cli.common import EXIT_ALL_ERRORED, error_status
from semnav.datatypes import Action, Embodiment, Observation, Privileged, StepRecord
from semnav.errors import SemNavError, VLMFailureRateExceeded
from semnav.eval.evaluate import run_eval
from semnav.sim.episodes import sample_episodes
from semnav.sim.houses import ProceduralHouses

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


def eval_argv(out: Path, n: int = 2, *extra: str) -> list[str]:
    return ["eval", "--out", str(out), "--episodes", str(n), "--agent", "oracle", "--quiet", *SMALL_SETS, *extra]


def error_lines(err: str) -> list[str]:
    return [s for s in err.splitlines() if not s.startswith(("INFO ", "WARNING "))]


def assert_one_error_line(err: str, *needles: str) -> None:
    lines = error_lines(err)
    assert len(lines) == 1 and lines[0].startswith("semnav: error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


# ----------------------------------------------------------------------------- item 4: the output folder
def test_out_that_is_a_file_is_one_line_and_untouched(tmp_path: Path, capsys) -> None:
    f = tmp_path / "results"
    f.write_text("mine")
    assert main(eval_argv(f)) == 2
    assert_one_error_line(capsys.readouterr().err, "is a file, not a folder")
    assert f.read_text() == "mine"
    assert main(["demo", "--out", str(f), *SMALL_SETS]) == 2
    assert_one_error_line(capsys.readouterr().err, "is a file, not a folder")
    assert main(eval_argv(f / "sub")) == 2  # a file in the way higher up
    assert_one_error_line(capsys.readouterr().err, "cannot write into", "Not a directory")


def test_read_only_out_is_one_line_and_nothing_is_created(tmp_path: Path, capsys, monkeypatch) -> None:
    # Tests may run as root, for whom chmod does not stop writes: the kernel's answer is faked.
    real_mkdir = Path.mkdir

    def mkdir(self: Path, *a: Any, **kw: Any) -> None:
        if self.is_relative_to(tmp_path):
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        real_mkdir(self, *a, **kw)

    monkeypatch.setattr(Path, "mkdir", mkdir)
    assert main(eval_argv(tmp_path / "ro" / "run")) == 2
    assert_one_error_line(capsys.readouterr().err, "cannot write into", "Permission denied")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EFBIG])
def test_a_full_disk_while_preparing_the_folder_is_one_line(tmp_path: Path, capsys, monkeypatch, code: int) -> None:
    import semnav.eval.evaluate as evaluate

    def full(*a: Any, **kw: Any) -> None:
        raise OSError(code, os.strerror(code), "config.json")

    monkeypatch.setattr(evaluate, "save_episodes", full)
    assert main(eval_argv(tmp_path / "run")) == 2
    assert_one_error_line(capsys.readouterr().err, "cannot write into", os.strerror(code))
    assert not (tmp_path / "run" / "episodes.jsonl").exists()


@pytest.mark.egl
def test_a_full_disk_mid_run_is_one_line_and_the_run_resumes(tmp_path: Path, capsys, monkeypatch) -> None:
    six_episodes()  # skips without headless GL
    from semnav.eval.records import RecordFile

    real_append = RecordFile.append
    calls = {"n": 0}

    def append(self: RecordFile, record: Any) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(errno.ENOSPC, "No space left on device", str(self.path))
        real_append(self, record)

    monkeypatch.setattr(RecordFile, "append", append)
    out = tmp_path / "run"
    assert main(eval_argv(out, 3)) == 2
    assert_one_error_line(capsys.readouterr().err, "No space left on device")
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 1
    monkeypatch.setattr(RecordFile, "append", real_append)  # space again: the same command resumes
    assert main(eval_argv(out, 3)) == 0
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 3


# ----------------------------------------------------------------------------- item 4: settings
def test_a_value_error_of_the_config_layer_is_one_line_and_creates_nothing(tmp_path: Path, capsys,
                                                                          monkeypatch) -> None:
    from semnav.eval.run_config import RunConfig

    def bad(*a: Any, **kw: Any) -> Any:
        raise ValueError("sim.hfov_deg must be in (0, 180) degrees, got -10.0\n(second line)")

    monkeypatch.setattr(RunConfig, "from_overrides", bad)
    assert main(eval_argv(tmp_path / "run")) == 2
    assert_one_error_line(capsys.readouterr().err, "sim.hfov_deg must be in (0, 180)")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("setting", ["sim.hfov_deg=.nan", "sim.hfov_deg=-10", "sim.width=abc",
                                     "agent.planner.success_cost=.nan", "sim.grid_resolution=0"])
def test_bad_settings_are_one_line_and_create_no_folder(tmp_path: Path, capsys, setting: str) -> None:
    out = tmp_path / "run"
    assert main(["eval", "--out", str(out), "--episodes", "1", "--agent", "semnav", "--quiet", "--set", setting]) == 2
    assert_one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_a_non_finite_setting_that_reaches_the_folder_is_refused_before_any_write(tmp_path: Path) -> None:
    eps = sample_episodes(ProceduralHouses(), 1, 0, SMALL.sampler, SMALL.sim.occupancy, SMALL.sim.camera_height)
    cfg = replace(SMALL, agent={"some_cost": math.nan})  # not strict JSON: config.json could not be written
    out = tmp_path / "run"
    with pytest.raises(SemNavError, match="cannot be saved as JSON"):
        run_eval(plan(out, eps, cfg=cfg))
    assert [p.name for p in out.iterdir()] == [".lock"]  # no episodes.json.gz, no half-written config.json


def test_verbose_adds_the_traceback(tmp_path: Path, capsys, caplog) -> None:
    f = tmp_path / "file"
    f.write_text("")
    with caplog.at_level(logging.DEBUG, logger="semnav"):
        assert main(["--verbose", *eval_argv(f)]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("semnav: error: ")
    assert any(r.exc_info and "is a file" in str(r.exc_info[1]) for r in caplog.records)  # the traceback, logged
    caplog.clear()
    assert main(eval_argv(f)) == 2
    assert not any(r.exc_info for r in caplog.records if r.levelno >= logging.INFO)


# ----------------------------------------------------------------------------- item 5: every episode errored
class FailingAgent(OracleAgent):
    """The oracle, but its first act raises on every episode whose id ends in a digit of ``digits``."""

    privileged = frozenset({"goal", "pose", "collided", "episode_id"})
    digits = "0123456789"

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        assert privileged is not None and privileged.episode_id is not None
        if privileged.episode_id[-1] in self.digits:
            raise RuntimeError(f"injected failure in {privileged.episode_id}")
        return super().act(observation, privileged)


class MostlyFailingAgent(FailingAgent):
    digits = "01"


def patch_factory(monkeypatch, cls: type) -> None:
    real = semnav.eval.agents.build_agent

    def factory(label: str, run_config: Any = None) -> Any:
        if label == "oracle":
            emb = getattr(getattr(run_config, "sim", None), "embodiment", None) or Embodiment()
            return cls(emb)
        return real(label, run_config)

    monkeypatch.setattr(semnav.eval.agents, "build_agent", factory)


@pytest.mark.egl
def test_every_episode_errored_exits_non_zero_with_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    six_episodes()
    patch_factory(monkeypatch, FailingAgent)
    assert main(eval_argv(tmp_path / "run", 2)) == EXIT_ALL_ERRORED
    got = capsys.readouterr()
    assert "crashed" in got.out  # the summary is still printed
    lines = [s for s in error_lines(got.err) if s.startswith("semnav: ")]
    assert lines == ["semnav: error: every episode (2 of 2) ended in an error; nothing was measured "
                     "(errors in summary.md, tracebacks in episodes.jsonl)"]


@pytest.mark.egl
def test_most_episodes_errored_prints_a_warning_line_and_exits_0(tmp_path: Path, capsys, monkeypatch) -> None:
    six_episodes()
    patch_factory(monkeypatch, MostlyFailingAgent)
    assert main(eval_argv(tmp_path / "run", 3)) == 0  # s0-00000 and s0-00001 fail, s0-00002 runs
    lines = [s for s in error_lines(capsys.readouterr().err) if s.startswith("semnav: ")]
    assert len(lines) == 1 and lines[0].startswith("semnav: warning: 2 of 3 episodes (67%) ended in an error")


def test_error_status_per_agent() -> None:
    summary = {"agents": {"a": {"episodes": 0, "errors": 4}, "b": {"episodes": 1, "errors": 3},
                          "c": {"episodes": 3, "errors": 3}, "d": {"episodes": 5, "errors": 0}}}
    status, lines = error_status(summary, ["a", "b", "c", "d"])
    assert status == EXIT_ALL_ERRORED
    # warnings first, errors last (the final line of a failed run is its error)
    assert [line.split(":")[1:3] for line in lines] == [[" warning", " agent b"], [" error", " agent a"]]
    assert error_status(summary, ["c", "d"]) == (0, [])  # exactly half is not "most"
    assert error_status({"agents": {}}, ["x"]) == (0, [])


# ----------------------------------------------------------------------------- item 2's exit status, end to end
@pytest.mark.egl
@pytest.mark.subprocess
def test_a_scorer_that_gives_up_stops_the_run_with_its_class_across_workers(tmp_path: Path) -> None:
    eps = six_episodes()[:3]
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        with pytest.raises(VLMFailureRateExceeded, match="30 of the last 50 calls failed"):
            run_eval(plan(out, eps, agents=("vlm_fatal",), workers=workers))
        assert not (out / "episodes.jsonl").exists()  # not an error record per episode


@pytest.mark.egl
def test_a_scorer_that_gives_up_exits_3_with_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    six_episodes()
    from tests.integration.eval_agents import VLMFatalOracle

    patch_factory(monkeypatch, VLMFatalOracle)
    assert main(eval_argv(tmp_path / "run", 2)) == 3
    assert_one_error_line(capsys.readouterr().err, "30 of the last 50 calls failed")


# ----------------------------------------------------------------------------- item 8: bench options pass through
class _FakeBench:
    """Stands in for ``benchmarks/bench_mapping.py``: an argparse ``main(argv)`` that records what it got."""

    def __init__(self) -> None:
        self.got: list[list[str]] = []

    def main(self, argv: list[str] | None = None) -> int:
        import argparse

        ap = argparse.ArgumentParser()
        ap.add_argument("--source", choices=["sim", "synthetic"], default="sim")
        ap.add_argument("--seed", type=int, default=0)
        args = ap.parse_args(argv)
        self.got.append([args.source, str(args.seed)])
        return 0


def test_bench_options_pass_through_to_the_script(capsys, monkeypatch) -> None:
    import semnav.cli.report as cli_report

    fake = _FakeBench()
    monkeypatch.setattr(cli_report, "_benchmark_module", lambda what: fake)
    assert main(["bench", "mapping", "--source", "synthetic", "--seed", "3"]) == 0
    assert fake.got == [["synthetic", "3"]]
    assert main(["bench", "mapping", "--source", "nope"]) == 2  # the script's own error, as one line
    assert_one_error_line(capsys.readouterr().err, "invalid choice: 'nope'", "semnav bench mapping --help")
    assert main(["bench", "mapping", "--help"]) == 0
    assert "usage: semnav bench mapping" in capsys.readouterr().out


def test_bench_sim_keeps_its_frames_option(capsys, monkeypatch) -> None:
    import semnav.sim.bench

    got: list[int] = []

    def bench_sim(frames: int) -> list[dict[str, int]]:
        got.append(frames)
        return [{"frames": frames}]

    monkeypatch.setattr(semnav.sim.bench, "bench_sim", bench_sim)
    assert main(["bench", "sim", "--frames", "7"]) == 0
    assert main(["bench", "--frames", "9", "sim"]) == 0
    assert got == [7, 9]
    assert main(["bench", "sim", "--source", "x"]) == 2
    assert_one_error_line(capsys.readouterr().err, "unrecognized arguments: --source x")
