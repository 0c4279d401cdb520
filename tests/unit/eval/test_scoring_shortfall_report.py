"""The summary says what each agent's value map got from its scorer, and warns, above the tables and on
stderr before the final line, when the answers cover too few of the frames its rule wanted (issue 26, item 1)."""

from __future__ import annotations

from pathlib import Path

import pytest

from semnav.cli.common import EXIT_ALL_ERRORED, error_status, finish
from semnav.eval.records import RecordFile
from semnav.eval.report import build_summary, summary_markdown, write_report
from semnav.outcomes.metrics import EpisodeRecord
from semnav.scoring.schedule import MIN_ANSWERED, ScoringConfig


def rec(i: int, agent: str, steps: int = 100, asked: int = 100, busy: int = 0, fused: int = 100, fallback: int = 0,
        late: int = 0, out: int = 0, floor: float | None = 0.5) -> dict:
    counters = {"plans": 3, "score_calls": asked, "scores_late": late, "scores_fused": fused,
                "scores_fallback": fallback, "scores_out": out, "score_skips_busy": busy}
    extra: dict = {"agent_counters": counters, "wall_s": 0.1}
    if floor is not None:
        extra["scoring_min_answered"] = floor
    return EpisodeRecord(f"e{i}", "h", "bed", agent, 4.0, 5.0, 0.0, True, True, steps, 0, extra).to_json()


def slow(i: int, agent: str = "slow", **kw) -> dict:
    """An episode like issue 26's: 4 calls sent, none answered, the other frames skipped for want of a slot."""
    return rec(i, agent, steps=100, asked=4, busy=96, fused=0, out=4, **kw)


def test_every_agent_with_counters_gets_what_its_value_map_got() -> None:
    s = build_summary([rec(0, "sync"), rec(1, "sync"), slow(0), slow(1)], ["sync", "slow"])
    sync, sl = s["agents"]["sync"]["scoring"], s["agents"]["slow"]["scoring"]
    assert sync["answered_share"] == 1.0 and sync["frames_wanted"] == 200 and sync["answered_per_step"] == 1.0
    assert sl["totals"] == {"score_calls": 8, "score_skips_busy": 192, "scores_fused": 0, "scores_fallback": 0,
                            "scores_late": 0, "scores_out": 8}
    assert sl["frames_wanted"] == 200 and sl["answered"] == 0 and sl["answered_share"] == 0.0
    assert sl["asked_per_step"] == 0.04 and sl["min_answered"] == 0.5
    assert s["scoring_shortfall"] == ["slow"]
    assert "scoring_shortfall" not in s["agents"]["sync"]
    assert s["agents"]["slow"]["scoring_shortfall"]["scores_out"] == 8


def test_fallbacks_are_not_answers() -> None:
    s = build_summary([rec(0, "throttled", fused=100, fallback=80)])
    sc = s["agents"]["throttled"]["scoring"]
    assert sc["answered"] == 20 and sc["answered_share"] == 0.2
    assert s["scoring_shortfall"] == ["throttled"]


def test_the_share_is_over_the_run_and_the_setting_decides() -> None:
    # half of the frames answered over the run: not below the default 50 %, though one episode had none
    assert build_summary([rec(0, "a"), slow(1, "a")])["scoring_shortfall"] == []
    assert build_summary([rec(0, "a", fused=40, floor=0.5)])["scoring_shortfall"] == ["a"]
    assert build_summary([rec(0, "a", fused=40, floor=0.3)])["scoring_shortfall"] == []
    assert build_summary([slow(0, floor=0.0)])["scoring_shortfall"] == []  # 0: never warn
    # records without the setting (another agent's, an older run's) are held to the documented default
    assert MIN_ANSWERED == ScoringConfig().min_answered == 0.5
    assert build_summary([slow(0, floor=None)])["agents"]["slow"]["scoring"]["min_answered"] == MIN_ANSWERED


def test_records_without_the_counters_get_no_entry() -> None:
    plain = EpisodeRecord("e0", "h", "bed", "oracle", 4.0, 5.0, 0.0, True, True, 20, 0, {}).to_json()
    s = build_summary([plain])
    assert "scoring" not in s["agents"]["oracle"] and s["scoring_shortfall"] == []
    assert "Scorer answers" not in summary_markdown(s)


def test_summary_md_warns_above_the_tables(tmp_path: Path) -> None:
    rf = RecordFile(tmp_path / "episodes.jsonl")
    for d in (rec(0, "sync"), slow(0)):
        rf.append(d)
    write_report(tmp_path, plots=False)
    md = (tmp_path / "summary.md").read_text()
    head = md.split("| agent |")[0]  # before the first table
    assert "**Warning: few scorer answers.**" in head
    assert ("- slow: the value map got answers for 0 of the 100 frames its rule wanted scored (0.0%, below "
            "agent.scoring.min_answered 50%): 4 asked, 96 skipped while max_in_flight calls were out, 4 still out "
            "when an episode ended, 0 fallbacks (no answer), 0 fused late") in head
    assert "- sync" not in head
    assert "| slow | 1 | 100 | 4 | 96 | 0 | 0 | 0 | 4 | 0.0% |" in md  # the "Scorer answers" table


def test_stderr_warns_before_the_final_line_and_an_error_comes_last(tmp_path: Path, capsys) -> None:
    rows = [slow(0), EpisodeRecord("e0", "h", "bed", "sync", 4.0, 5.0, 0.0, True, True, 20, 0, {}).to_json()]
    summary = build_summary(rows, ["slow", "sync"])
    summary["agents"]["broken"] = {"episodes": 0, "errors": 2}
    status, lines = error_status(summary, ["slow", "sync", "broken"])
    assert status == EXIT_ALL_ERRORED
    assert [line.split(":")[1] for line in lines] == [" warning", " error"]
    assert lines[0].startswith("semnav: warning: agent slow: the value map got answers for 0 of the 100 frames")
    table = tmp_path / "summary.md"
    table.write_text("TABLE\n")
    assert finish(summary, ["slow", "sync", "broken"], table, "results in X") == EXIT_ALL_ERRORED
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("semnav: warning: agent slow:")
    assert err[1] == "results in X"
    assert err[2].startswith("semnav: error: agent broken: every episode")  # the final line: the error


@pytest.mark.parametrize("bad", [-0.1, 1.5])
def test_min_answered_is_a_share(bad: float) -> None:
    with pytest.raises(ValueError, match="min_answered must be in"):
        ScoringConfig(min_answered=bad)
