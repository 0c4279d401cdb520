"""The CLI: a SIGKILL mid-run then a re-run, `semnav report`, `semnav demo`, one-line errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, six_episodes
from tests.integration.proc_helpers import wait_records
from tests.waiting import HANG_GUARD_S

from semnav.cli import main
from semnav.sim.episodes import EpisodeSpec

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


@pytest.fixture(scope="module")
def eval_episodes() -> tuple[EpisodeSpec, ...]:
    return six_episodes()


def eval_cmd(out: Path, n: int, workers: int) -> list[str]:
    return [sys.executable, "-m", "semnav.cli", "eval", "--out", str(out), "--episodes", str(n), "--workers",
            str(workers), "--quiet", "--agent", "oracle", *SMALL_SETS]


@pytest.mark.egl
@pytest.mark.subprocess
@pytest.mark.slow
def test_sigkill_mid_run_then_rerun_gives_every_episode_once(tmp_path: Path, eval_episodes) -> None:
    out = tmp_path / "run"
    n = 16
    proc = subprocess.Popen(eval_cmd(out, n, workers=2), start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    rec = out / "episodes.jsonl"
    try:
        wait_records(rec, 3, proc)  # the event: three records written, thirteen episodes to go
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the parent and its workers, at once
        proc.wait()
    done = rec.read_bytes().count(b"\n")
    assert 3 <= done < n, "the kill should land mid-run"
    r = subprocess.run(eval_cmd(out, n, workers=2), capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert r.returncode == 0, r.stderr
    rows = lines(out)
    ids = [d["episode_id"] for d in rows]
    assert sorted(ids) == [f"s0-{i:05d}" for i in range(n)]  # every episode exactly once
    assert all("error" not in d and d["success"] for d in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agents"]["oracle"]["episodes"] == n
    assert "| oracle | 16 | 0 | 1.000 [1.000, 1.000]" in r.stdout

    # `semnav report` rebuilds the same summary from the JSONL alone
    before = (out / "summary.json").read_text(), (out / "summary.md").read_text()
    (out / "summary.json").unlink()
    (out / "summary.md").unlink()
    assert main(["report", str(out), "--topdown", "1"]) == 0
    assert ((out / "summary.json").read_text(), (out / "summary.md").read_text()) == before
    pngs = sorted(p.name for p in (out / "topdown" / "oracle").iterdir())
    assert pngs == ["s0-00000_success.png"]
    assert {p.name for p in (out / "plots").iterdir()} == {"metrics.png", "categories.png", "failure_modes.png"}


@pytest.mark.egl
@pytest.mark.subprocess
@pytest.mark.slow
def test_demo_writes_video_topdown_and_summary(tmp_path: Path, eval_episodes, capsys) -> None:
    import imageio.v2 as imageio

    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--agent", "oracle", *SMALL_SETS]) == 0
    printed = capsys.readouterr().out
    for name in ("episode.mp4", "topdown.png", "episode.json", "summary.json", "summary.md", "config.json"):
        assert (out / name).is_file(), name
        assert str((out / name).resolve()) in printed
    ep = json.loads((out / "episode.json").read_text())
    assert ep["agent"] == "oracle" and ep["success"] is True and ep["outcome"] == "success"
    frames = imageio.get_reader(out / "episode.mp4").count_frames()
    assert frames == ep["steps"] + 8  # one per action, then the final view held 1 s at 8 fps
    assert not (out / "videos").exists()
    # a second demo starts afresh
    assert main(["demo", "--out", str(out), "--seed", "1", "--agent", "oracle", *SMALL_SETS]) == 0
    assert [d["episode_id"] for d in lines(out)] == ["s1-00000"]


@pytest.mark.parametrize("argv, message", [
    (["eval", "--out", "{tmp}/x", "--agent", "orcale"], "unknown agent 'orcale'; did you mean 'oracle'?"),
    (["eval", "--out", "{tmp}/x", "--set", "sim.widht=3"], "unknown config key 'sim.widht'; did you mean 'width'?"),
    (["eval", "--out", "{tmp}/x", "--houses", "{tmp}/none.jsonl.gz"], "no such file"),
    (["eval", "--out", "{tmp}/x", "--workers", "0"], "--workers must be >= 1"),
    (["eval", "--out", "{tmp}/x", "--workers", "x"], "invalid int value: 'x'"),
    (["bench", "nope"], "invalid choice: 'nope'"),
    (["eval", "--out", "{tmp}/x", "--houses", "{tmp}", "--asset-sizes", "{tmp}"], "holds no .jsonl.gz"),
    (["eval", "--out", "{tmp}/x", "--set", "agent.stop_radius=1"], "unknown config key 'agent.stop_radius'; did you mean 'stop_radius_m'?"),
    (["eval", "--out", "{tmp}/x", "--episodes", "0"], "--episodes must be >= 1"),
    (["report", "{tmp}/missing"], "no such folder"),
    (["report", "{tmp}"], "no episodes.jsonl"),
    (["demo", "--out", "{tmp}/d", "--agent", "nope"], "unknown agent 'nope'"),
])
def test_cli_errors_are_one_line_with_status_2(tmp_path: Path, capsys, argv: list[str], message: str) -> None:
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("semnav: error: ") and err.count("\n") == 1 and message in err
    assert not (tmp_path / "x" / "episodes.jsonl").exists()
