"""The summary marks every agent whose scorer fell back (issue 13, item 2)."""

from __future__ import annotations

from pathlib import Path

from semnav.eval.records import RecordFile
from semnav.eval.report import build_summary, summary_markdown, write_report
from semnav.outcomes.metrics import EpisodeRecord


def rec(i: int, agent: str, failures: int = 0, parse_failures: int = 0, calls: int = 100) -> dict:
    usage = {"calls": calls, "requests": calls, "prompt_tokens": 0, "completion_tokens": 0, "failures": failures,
             "parse_failures": parse_failures, "retries": 0, "cache_hits": 0}
    return EpisodeRecord(f"e{i}", "h", "bed", agent, 4.0, 5.0, 0.0, True, True, 20, 0,
                         {"vlm_usage": usage, "wall_s": 0.1}).to_json()


def rows() -> list[dict]:
    return [rec(0, "clean"), rec(1, "clean"),
            rec(0, "flaky", failures=3), rec(1, "flaky", parse_failures=2), rec(2, "flaky"),
            EpisodeRecord("e0", "h", "bed", "local", 4.0, 5.0, 0.0, True, True, 20, 0, {}).to_json()]


def test_summary_json_marks_agents_with_scorer_failures() -> None:
    s = build_summary(rows(), ["clean", "flaky", "local"])
    assert s["scorer_failures"] == ["flaky"]
    assert "scorer_failures" not in s["agents"]["clean"] and "scorer_failures" not in s["agents"]["local"]
    assert s["agents"]["flaky"]["scorer_failures"] == {"calls": 300, "failures": 3, "parse_failures": 2,
                                                       "fallback_rate": round(5 / 300, 4), "episodes": 2,
                                                       "episodes_with_usage": 3}


def test_no_scorer_failures_no_mark() -> None:
    s = build_summary([rec(0, "clean"), rec(1, "clean")])
    assert s["scorer_failures"] == []
    assert "scorer failures" not in summary_markdown(s).lower()


def test_summary_md_warns_above_the_tables(tmp_path: Path) -> None:
    rf = RecordFile(tmp_path / "episodes.jsonl")
    for d in rows():
        rf.append(d)
    write_report(tmp_path, plots=False)
    md = (tmp_path / "summary.md").read_text()
    head = md.split("| agent |")[0]  # before the first table
    assert "**Warning: scorer failures.**" in head
    assert "- flaky: 5 of 300 scorer calls (1.7%) fell back (3 failed, 2 unparsable) in 2 of 3 episodes" in head
    assert "- clean" not in head and "- local" not in head
