"""Summaries from hand-made records: metrics, categories, outcomes, VLM usage, paired comparisons, files."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from semnav.errors import SemNavError
from semnav.eval.records import RecordFile
from semnav.eval.report import build_summary, strip_timing, summary_markdown, write_report
from semnav.outcomes.metrics import EpisodeRecord


def r(i: int, agent: str, success: bool, cat: str = "bed", p: float = 5.0, d: float = 0.0, **extra) -> dict:
    # geodesic 4 m: SPL = 4 / max(p, 4) on success
    return EpisodeRecord(f"e{i}", "h", cat, agent, 4.0, p, d, success, True, 20, 1,
                         dict(extra, agent_ms_per_step=3.0 + i, wall_s=0.5)).to_json()


def rows() -> list[dict]:
    out = [
        r(0, "a", True, "bed", p=5.0),       # SPL 0.8
        r(1, "a", False, "bed", d=1.0),      # stopped too far
        r(2, "a", True, "chair", p=4.0),     # SPL 1.0
        r(3, "a", False, "chair", d=6.0, saw_target_step=4),  # wrong goal (an old record: saw, no final goal key)
        {"episode_id": "e4", "agent": "a", "error": "RuntimeError: boom", "traceback": "..."},
        r(0, "b", True, "bed", p=8.0),       # SPL 0.5
        r(1, "b", True, "bed", p=4.0),       # SPL 1.0
        r(2, "b", False, "chair", d=6.0, failure_hint="no frontier left"),    # gave up exploring
        r(3, "b", True, "chair", p=5.0),     # SPL 0.8
        r(4, "b", True, "chair", p=4.0),     # only b has e4
    ]
    out[5]["extra"]["vlm_usage"] = {"calls": 10, "requests": 6, "prompt_tokens": 1000, "completion_tokens": 20,
                                    "failures": 1, "parse_failures": 0, "retries": 2, "cache_hits": 4}
    out[6]["extra"]["vlm_usage"] = {"calls": 30, "requests": 30, "prompt_tokens": 3000, "completion_tokens": 60,
                                    "failures": 0, "parse_failures": 1, "retries": 0, "cache_hits": 0}
    return out


def test_summary_metrics_categories_outcomes() -> None:
    s = build_summary(rows(), agents=["a", "b"])
    a, b = s["agents"]["a"], s["agents"]["b"]
    assert list(s["agents"]) == ["a", "b"]
    assert (a["episodes"], a["errors"], a["error_episodes"]) == (4, 1, ["e4"])
    assert a["success_rate"]["mean"] == pytest.approx(0.5)
    assert a["spl"]["mean"] == pytest.approx((0.8 + 1.0) / 4)
    assert a["spl"]["lo"] <= a["spl"]["mean"] <= a["spl"]["hi"] and a["spl"]["n"] == 4
    assert a["distance_to_goal"]["mean"] == pytest.approx(7.0 / 4)
    assert a["per_category"]["bed"]["success_rate"]["mean"] == pytest.approx(0.5)
    assert a["per_category"]["chair"]["spl"]["mean"] == pytest.approx(0.5)
    fm = a["failure_modes"]
    assert (fm["success"]["count"], fm["stopped_too_far"]["count"], fm["wrong_goal"]["count"],
            fm["error"]["count"], fm["no_frontier_left"]["count"]) == (2, 1, 1, 1, 0)
    assert fm["success"]["fraction"] == pytest.approx(0.4)  # of all 5 episodes, the error included
    assert b["failure_modes"]["no_frontier_left"]["count"] == 1
    assert b["failure_modes"]["stopped_elsewhere"]["count"] == 0
    # every failed episode listed with its outcome and cause, successes not
    assert [(f["episode_id"], f["outcome"], f["cause"]) for f in a["failures"]] == [
        ("e1", "stopped_too_far", ""), ("e3", "wrong_goal", ""), ("e4", "error", "RuntimeError: boom")]
    assert b["failures"] == [{"episode_id": "e2", "house_id": "h", "object_category": "chair",
                              "outcome": "no_frontier_left", "cause": "no frontier left", "distance_to_goal": 6.0,
                              "steps": 20}]
    assert "vlm_usage" not in a
    u = b["vlm_usage"]
    assert u["episodes_with_usage"] == 2 and u["totals"]["calls"] == 40
    assert u["calls_per_episode"] == pytest.approx(20.0)
    assert u["tokens_per_episode"] == pytest.approx((4000 + 80) / 2)
    assert u["cache_hit_rate"] == pytest.approx(4 / 40) and u["failure_rate"] == pytest.approx(2 / 40)
    assert s["timing"]["a"]["agent_ms_per_step"] == pytest.approx((3 + 4 + 5 + 6) / 4)


def test_paired_comparison_uses_common_completed_episodes() -> None:
    (c,) = build_summary(rows(), agents=["a", "b"])["comparisons"]
    assert (c["reference"], c["other"], c["episodes"]) == ("a", "b", 4)  # e4 errored for a
    # SR: a = [1, 0, 1, 0], b = [1, 1, 0, 1] -> mean difference 1/4
    assert c["success_rate_diff"]["mean"] == pytest.approx(0.25)
    # SPL: a = [0.8, 0, 1, 0], b = [0.5, 1, 0, 0.8] -> (-0.3 + 1 - 1 + 0.8) / 4
    assert c["spl_diff"]["mean"] == pytest.approx(0.125)
    assert c["spl_diff"]["lo"] <= 0.125 <= c["spl_diff"]["hi"]
    assert (c["other_only_success"], c["reference_only_success"]) == (2, 1)


def test_summary_does_not_depend_on_record_order() -> None:
    rs = rows()
    shuffled = rs[:]
    random.Random(4).shuffle(shuffled)
    assert build_summary(shuffled, ["a", "b"]) == build_summary(rs, ["a", "b"])
    # agents not in the order list follow by name; listed agents without records are skipped
    assert list(build_summary(rs, ["b", "zz"])["agents"]) == ["b", "a"]


def test_markdown_tables() -> None:
    md = summary_markdown(build_summary(rows(), ["a", "b"]))
    assert "| a | 4 | 1 | 0.500 [" in md
    assert "## Per category" in md and "| b | chair | 3 |" in md
    assert "## VLM usage" in md and "| b | 2 | 20.0 | 1.0 | 2040.0 | 36 | 0.1 | 1 | 1 | 2 |" in md
    assert "## Paired comparisons" in md and "| a | b | 4 | 0.250 [" in md
    assert "e4" in md.split("## Errors")[1]
    failed = md.split("## Failed episodes")[1].split("##")[0]
    assert "| b | e2 | h | chair | no_frontier_left | no frontier left | 6.00 | 20 |" in failed
    assert "| a | e4 | " in failed and "| RuntimeError: boom | n/a | n/a |" in failed
    assert "| a | e0 |" not in failed  # a success is not a failure
    # the outcome table has the new columns, in order
    assert "| agent | success | no_frontier_left | stopped_too_far | wrong_goal | stopped_elsewhere |" in md


def test_write_report_regenerates_identical_files(tmp_path: Path) -> None:
    rf = RecordFile(tmp_path / "episodes.jsonl")
    for d in rows():
        rf.append(d)
    (tmp_path / "config.json").write_text(json.dumps({"agents": ["b", "a"]}))
    s1 = write_report(tmp_path)
    first = (tmp_path / "summary.json").read_text(), (tmp_path / "summary.md").read_text()
    assert list(s1["agents"]) == ["b", "a"]  # order from config.json
    assert {p.name for p in (tmp_path / "plots").iterdir()} == {"metrics.png", "categories.png", "failure_modes.png"}
    (tmp_path / "summary.json").unlink()
    s2 = write_report(tmp_path, plots=False)
    assert ((tmp_path / "summary.json").read_text(), (tmp_path / "summary.md").read_text()) == first
    assert strip_timing(s1) == strip_timing(s2) and "timing" not in strip_timing(s1)
    with pytest.raises(SemNavError, match="no episodes.jsonl"):
        write_report(tmp_path / "nothing")


# ----------------------------------------------------------------------------- issue 26, item 4: membership
def run_folder(tmp_path: Path, extra_rows: list[dict], drop: tuple[tuple[str, str], ...] = ()) -> Path:
    """A folder of a run of agents a, b on episodes e0..e3 (house h; e0, e1 bed, e2, e3 chair): the records of
    :func:`rows` of those episodes but the (agent, episode) pairs of ``drop``, then ``extra_rows``."""
    from semnav.sim.episodes import EpisodeSpec, save_episodes

    save_episodes([EpisodeSpec(f"e{i}", "h", (1.0, 1.0), 0.0, "bed" if i < 2 else "chair", 4.0) for i in range(4)],
                  tmp_path / "episodes.json.gz")
    (tmp_path / "config.json").write_text(json.dumps({"agents": ["a", "b"]}))
    rf = RecordFile(tmp_path / "episodes.jsonl")
    for d in [x for x in rows() if x["episode_id"] != "e4" and (x["agent"], x["episode_id"]) not in drop] + extra_rows:
        rf.append(d)
    return tmp_path


def test_records_of_other_agents_or_episodes_are_set_aside_with_a_warning(tmp_path: Path, caplog) -> None:
    ghosts = [r(0, "ghost", True), r(9, "a", True), r(4, "b", True), dict(r(3, "b", True, "chair"), house_id="elsewhere"),
              {"episode_id": "e7", "agent": "a", "error": "RuntimeError: x"}]
    out = run_folder(tmp_path, ghosts, drop=(("b", "e3"),))
    with caplog.at_level("WARNING"):
        s = write_report(out, plots=False)
    assert list(s["agents"]) == ["a", "b"] and not any(c["other"] == "ghost" for c in s["comparisons"])
    assert (s["agents"]["a"]["episodes"], s["agents"]["a"]["errors"]) == (4, 0)  # not 5 episodes, not an error
    assert s["agents"]["b"]["episodes"] == 3  # e4 is not an episode of the run; e3 in another house is not its e3
    clean = build_summary([x for x in rows() if x["episode_id"] != "e4" and (x["agent"], x["episode_id"]) != ("b", "e3")],
                          ["a", "b"])
    assert strip_timing({**s, "set_aside": None}) == strip_timing({**clean, "set_aside": None})
    aside = {(d["agent"], d["episode_id"], d["why"]) for d in s["set_aside"]["records"]}
    assert aside == {("ghost", "e0", "agent"), ("a", "e9", "episode"), ("b", "e4", "episode"), ("a", "e7", "episode"),
                     ("b", "e3", "mismatch")}
    warned = [m for m in caplog.messages if "left out of the summary" in m]
    assert len(warned) == 3 and all("\n" not in m and "delete their lines" in m for m in warned)
    assert any("--agent ghost" in m for m in warned)
    md = (out / "summary.md").read_text()
    assert "**Warning: records set aside.**" in md and md.index("records set aside") < md.index("| agent |")


def test_a_run_without_strangers_has_nothing_set_aside(tmp_path: Path) -> None:
    s = write_report(run_folder(tmp_path, []), plots=False)
    assert s["set_aside"] == {"records": [], "warnings": []}
    assert "set aside" not in (tmp_path / "summary.md").read_text()
