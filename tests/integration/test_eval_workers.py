"""Results do not depend on the number of worker processes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, plan, six_episodes, without_timing

from semnav.errors import SemNavError
from semnav.eval.evaluate import run_eval
from semnav.eval.report import strip_timing
from semnav.sim.episodes import EpisodeSpec


@pytest.fixture(scope="module")
def eval_episodes() -> tuple[EpisodeSpec, ...]:
    return six_episodes()


@pytest.mark.subprocess
@pytest.mark.slow
def test_two_workers_give_the_same_results_as_one(tmp_path: Path, eval_episodes) -> None:
    s1 = run_eval(plan(tmp_path / "w1", eval_episodes, agents=("oracle", "mapping"), workers=1))
    s2 = run_eval(plan(tmp_path / "w2", eval_episodes, agents=("oracle", "mapping"), workers=2))
    assert strip_timing(s1) == strip_timing(s2)
    assert without_timing(lines(tmp_path / "w1")) == without_timing(lines(tmp_path / "w2"))
    assert s1["agents"]["oracle"]["episodes"] == s1["agents"]["mapping"]["episodes"] == 6
    assert s1["agents"]["oracle"]["success_rate"]["mean"] == 1.0
    assert [c["other"] for c in s1["comparisons"]] == ["mapping"]
    # same actions: the paired SPL difference is exactly 0
    assert s1["comparisons"][0]["spl_diff"] == {"mean": 0.0, "lo": 0.0, "hi": 0.0, "n": 6}
    assert (tmp_path / "w2" / "summary.md").read_text().split("## Timing")[0] == \
        (tmp_path / "w1" / "summary.md").read_text().split("## Timing")[0]
    cfg = json.loads((tmp_path / "w2" / "config.json").read_text())
    assert cfg["run"]["sim"]["width"] == 64 and cfg["agents"] == ["oracle", "mapping"]
    assert cfg["source"] == {"houses": "procedural", "asset_sizes": None, "seed": 0}


def test_a_fatal_error_stops_the_run_with_its_message(tmp_path: Path, eval_episodes) -> None:
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        with pytest.raises(SemNavError, match=r"the broken test agent needs an optional dependency"):
            run_eval(plan(out, eval_episodes[:2], agents=("broken",), workers=workers))
        assert not (out / "episodes.jsonl").exists()  # nothing recorded: not an error record per episode


@pytest.mark.subprocess
def test_an_episode_that_kills_its_worker_becomes_an_error_record(tmp_path: Path, eval_episodes) -> None:
    out = tmp_path / "run"
    s = run_eval(plan(out, eval_episodes[:4], agents=("dying",), workers=2))
    rows = {d["episode_id"]: d for d in lines(out)}
    assert sorted(rows) == ["s0-00000", "s0-00001", "s0-00002", "s0-00003"]  # each once
    assert rows["s0-00001"]["error"] == "the worker process died while running this episode"
    assert all(rows[k]["success"] for k in ("s0-00000", "s0-00002", "s0-00003"))  # innocent ones re-run fine
    assert s["agents"]["dying"]["errors"] == 1 and s["agents"]["dying"]["episodes"] == 3
