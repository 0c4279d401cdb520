"""The live view: ``--view-save FILE.rrd`` writes a recording Rerun loads, with every documented entity, and
viewing changes no record. No viewer is ever started; Rerun's CLI runs with its analytics off (CI set)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from semnav.cli import main
from semnav.errors import DependencyNotInstalled
from semnav.eval.runner import TIMING_KEYS
from semnav.viz.view_rows import BATCH_STEPS

rr = pytest.importorskip("rerun", reason="rerun-sdk is not installed (semnav[view])")
pytestmark = [pytest.mark.slow, pytest.mark.egl, pytest.mark.subprocess]  # renders; ffmpeg, rerun's CLI

SMALL = ["--set", "sim.width=64", "--set", "sim.height=48", "--set", "sim.max_steps=40"]
ENTITIES = ("camera/rgb", "camera/depth", "camera/target", "camera/detections", "camera/detections/mask",
            "map/layers", "map/value", "map/confidence", "map/frontiers", "map/chosen", "map/path", "map/agent",
            "map/trajectory", "status", "vlm", "outcome")
"""Documented in semnav.viz.live_view and docs/viewing.md; map/goal appears only once the agent tracks a goal."""


def no_timing(rows: list[dict]) -> list[dict]:
    return [{**d, "extra": {k: v for k, v in (d.get("extra") or {}).items() if k not in TIMING_KEYS}} for d in rows]


def records(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A demo run with --view-save; (its folder, its recording)."""
    base = tmp_path_factory.mktemp("view")
    rrd = base / "demo.rrd"
    assert main(["demo", "--out", str(base / "demo"), "--agent", "semnav", "--view-save", str(rrd), *SMALL]) == 0
    return base / "demo", rrd


def test_recording_loads_and_holds_the_entities(demo: tuple[Path, Path]) -> None:
    from rerun.chunk import RrdReader

    out, rrd = demo
    row = records(out)[0]
    root = f"/{row['agent']}/{row['episode_id']}"
    timeline = f"{row['agent']}/{row['episode_id']}"
    timelines: dict[str, set[str]] = {}
    steps: dict[str, list[int]] = {}  # component -> the steps of its rows
    for chunk in RrdReader(rrd).stream():
        timelines.setdefault(chunk.entity_path, set()).update(chunk.timeline_names)
        if timeline in chunk.timeline_names:
            rb = chunk.to_record_batch()
            for name in ("Image:buffer", "TextLog:text"):
                if name in rb.schema.names:
                    steps.setdefault(f"{chunk.entity_path}:{name}", []).extend(
                        t for t, v in zip(rb.column(timeline).to_pylist(), rb.column(name).to_pylist()) if v is not None)
    missing = [e for e in ENTITIES if f"{root}/{e}" not in timelines]
    assert not missing
    assert all(timeline in timelines[f"{root}/{e}"] for e in ENTITIES if e != "camera/target")
    # steps go out in batches (--view-batch): every observation is there, the last partial batch too
    assert row["steps"] % BATCH_STEPS != BATCH_STEPS - 1  # the episode's observations do not fill the last batch
    assert sorted(steps[f"{root}/camera/rgb:Image:buffer"]) == list(range(row["steps"] + 1))
    assert steps[f"{root}/outcome:TextLog:text"] == [row["steps"]]


def test_rerun_cli_verifies_the_recording(demo: tuple[Path, Path]) -> None:
    cli = shutil.which("rerun", path=os.path.dirname(sys.executable)) or shutil.which("rerun")
    if cli is None:
        pytest.skip("no rerun CLI next to the interpreter")
    env = {**os.environ, "CI": "1"}  # Rerun sends no analytics on CI
    r = subprocess.run([cli, "rrd", "verify", str(demo[1])], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    assert "verified without error" in r.stdout + r.stderr


def test_viewing_changes_no_record(tmp_path: Path) -> None:
    run = ["eval", "--episodes", "1", "--agent", "semnav", "--quiet", *SMALL]
    assert main([*run, "--out", str(tmp_path / "plain")]) == 0
    assert main([*run, "--out", str(tmp_path / "viewed"), "--view-save", str(tmp_path / "run.rrd")]) == 0
    plain, viewed = records(tmp_path / "plain"), records(tmp_path / "viewed")
    assert len(plain) == 1 and "error" not in plain[0]
    assert no_timing(viewed) == no_timing(plain)
    assert (tmp_path / "run.rrd").stat().st_size > 0


def test_view_without_a_display_says_so_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["demo", "--out", str(tmp_path / "d"), "--view", *SMALL]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs a display" in err and "--view-save" in err
    assert not (tmp_path / "d").exists()  # refused before anything ran


def test_view_refuses_several_workers_two_targets_and_bad_batches(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rrd = str(tmp_path / "x.rrd")
    assert main(["eval", "--out", str(tmp_path / "e"), "--workers", "2", "--view-save", rrd, *SMALL]) == 2
    assert "--workers 1" in capsys.readouterr().err
    assert main(["demo", "--out", str(tmp_path / "d"), "--view", "--view-save", rrd, *SMALL]) == 2
    assert "choose one" in capsys.readouterr().err
    assert main(["demo", "--out", str(tmp_path / "d"), "--view-save", rrd, "--view-batch", "0", *SMALL]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--view-batch 0" in err
    assert main(["demo", "--out", str(tmp_path / "d"), "--view-batch", "4", *SMALL]) == 2
    assert "--view-batch goes with --view or --view-save" in capsys.readouterr().err
    assert not (tmp_path / "d").exists()


def test_without_rerun_the_extra_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    from semnav.viz.live_view import require_rerun

    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun -> ImportError
    with pytest.raises(DependencyNotInstalled, match=r'pip install "semnav\[view\]"'):
        require_rerun()
