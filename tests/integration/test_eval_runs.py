"""Evaluations through the python API: resume, error records, config checks, torn lines, outcomes."""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path

import pytest
from tests.integration.eval_helpers import SMALL, lines, plan, six_episodes

from semnav.errors import SemNavError
from semnav.eval.evaluate import run_eval
from semnav.eval.records import RecordFile, record_key
from semnav.eval.run_config import RunConfig
from semnav.sim.episodes import EpisodeSpec


@pytest.fixture(scope="module")
def eval_episodes() -> tuple[EpisodeSpec, ...]:
    return six_episodes()


@pytest.mark.egl
def test_resume_skips_finished_and_errors_are_records(tmp_path: Path, eval_episodes) -> None:
    out = tmp_path / "run"
    eps = eval_episodes[:5]  # the raising agent fails in s0-00001 and s0-00004
    s = run_eval(plan(out, eps[:3], agents=("raising", "oracle")))
    first = (out / "episodes.jsonl").read_bytes()
    assert s["agents"]["raising"]["errors"] == 1 and s["agents"]["raising"]["episodes"] == 2
    s = run_eval(plan(out, eps, agents=("raising", "oracle")))
    assert (out / "episodes.jsonl").read_bytes().startswith(first)  # nothing rewritten, 4 pairs added
    rows = lines(out)
    keys = [record_key(d) for d in rows]
    assert len(keys) == len(set(keys)) == 10
    errs = [d for d in rows if "error" in d]
    assert sorted(d["episode_id"] for d in errs) == ["s0-00001", "s0-00004"] and {d["agent"] for d in errs} == {"raising"}
    assert errs[0]["error"].startswith("RuntimeError: planned failure")
    assert "Traceback" in errs[0]["traceback"] and "at step 3" in errs[0]["traceback"]
    assert s["agents"]["raising"]["error_episodes"] == ["s0-00001", "s0-00004"]
    assert s["agents"]["raising"]["failure_modes"]["error"]["count"] == 2
    assert s["agents"]["oracle"]["episodes"] == 5
    # errors are final: a plain re-run changes nothing ...
    before = (out / "episodes.jsonl").read_bytes()
    run_eval(plan(out, eps, agents=("raising", "oracle")))
    assert (out / "episodes.jsonl").read_bytes() == before
    # ... --retry-errors runs them again (they fail again, deterministically) and keeps one line each
    run_eval(plan(out, eps, agents=("raising", "oracle"), retry_errors=True))
    rows = lines(out)
    assert sorted(record_key(d) for d in rows) == sorted(keys)
    assert [record_key(d) for d in rows[-2:]] == [("raising", "s0-00001"), ("raising", "s0-00004")]


@pytest.mark.egl
def test_a_different_config_is_refused_unless_forced(tmp_path: Path, eval_episodes) -> None:
    out = tmp_path / "run"
    run_eval(plan(out, eval_episodes[:1]))
    other = RunConfig(sim=replace(SMALL.sim, max_steps=400))
    with pytest.raises(SemNavError, match=r"different config \(run\.sim\.max_steps: 500 -> 400\)"):
        run_eval(plan(out, eval_episodes[:2], cfg=other))
    assert len(lines(out)) == 1
    run_eval(plan(out, eval_episodes[:2], cfg=other, force=True))
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["run"]["sim"]["max_steps"] == 400 and cfg["previous"][0]["run"]["sim"]["max_steps"] == 500
    assert len(lines(out)) == 2


@pytest.mark.egl
def test_torn_last_line_is_dropped_and_its_episode_runs_again(tmp_path: Path, eval_episodes, caplog) -> None:
    out = tmp_path / "run"
    run_eval(plan(out, eval_episodes[:3]))
    p = out / "episodes.jsonl"
    data = p.read_bytes()
    p.write_bytes(data[:-40])  # the last record cut mid-line, as by a kill during its write
    with caplog.at_level(logging.WARNING):
        s = run_eval(plan(out, eval_episodes[:3]))
    assert "torn" in caplog.text
    rows = lines(out)
    assert [d["episode_id"] for d in rows] == ["s0-00000", "s0-00001", "s0-00002"]
    assert s["agents"]["oracle"]["episodes"] == 3
    assert RecordFile(p).load().torn_line is None


@pytest.mark.egl
@pytest.mark.subprocess
def test_outcomes_usage_and_videos_end_to_end(tmp_path: Path, eval_episodes) -> None:
    out = tmp_path / "run"
    cfg = RunConfig(sim=replace(SMALL.sim, max_steps=60))
    s = run_eval(plan(out, eval_episodes[:2], agents=("spinner", "mapping"), cfg=cfg, save_videos=1))
    sp = {d["episode_id"]: d for d in lines(out) if d["agent"] == "spinner"}
    assert all(not d["stopped"] and d["steps"] == 60 for d in sp.values())
    assert all(d["extra"]["saw_target_step"] is None and d["extra"]["modes"] == {"spin": 60} for d in sp.values())
    assert s["agents"]["spinner"]["failure_modes"]["stuck"]["count"] == 2
    mp = [d for d in lines(out) if d["agent"] == "mapping"]
    assert all(d["success"] for d in mp)
    assert all(isinstance(d["extra"]["saw_target_step"], int) for d in mp)
    assert all(d["extra"]["target_in_view_step"] <= d["extra"]["saw_target_step"] for d in mp)
    u = s["agents"]["mapping"]["vlm_usage"]
    assert u["episodes_with_usage"] == 2 and u["totals"]["calls"] == sum(d["steps"] for d in mp)
    for agent in ("spinner", "mapping"):
        media = sorted(p.name for p in (out / "videos" / agent).iterdir())
        assert media == ["s0-00000.mp4", "s0-00000.png"]
    first = next(d for d in mp if d["episode_id"] == "s0-00000")
    assert first["extra"]["media"] == ["s0-00000.mp4", "s0-00000.png"]
    assert "## VLM usage" in (out / "summary.md").read_text()
