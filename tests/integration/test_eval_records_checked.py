"""Records are checked for meaning, not presence (issue 26, item 4), through the CLI.

Before: a resume counted a record of an agent or an episode that is not the run's (a "ghost" agent row and
a paired comparison; "4 episodes" in a 3-episode run); ``"success": "false"`` counted as a success;
``"agent": ["oracle"]`` and ``"steps": -5`` were accepted; ``"distance_to_goal": "abc"`` was a traceback with
exit 1. Now the strangers are set aside with a warning line that says how to repair it, and a bad value
refuses the file in one line (exit 2) that names the line, the field and the repair, with nothing written.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from tests.integration.eval_helpers import six_episodes

from semnav.cli import main

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


def eval_argv(out: Path) -> list[str]:
    return ["eval", "--out", str(out), "--episodes", "3", "--agent", "oracle", "--quiet", *SMALL_SETS]


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 3-episode oracle eval folder (copy it before changing it)."""
    six_episodes()  # skips without headless GL
    out = tmp_path_factory.mktemp("finished") / "run"
    assert main(eval_argv(out)) == 0
    return out


def edited(finished: Path, tmp_path: Path, edit) -> tuple[Path, list[dict]]:
    """A copy of the run whose record lines went through ``edit(rows) -> rows`` (written one JSON object a line)."""
    out = tmp_path / "run"
    shutil.copytree(finished, out)
    rows = [json.loads(s) for s in (out / "episodes.jsonl").read_text().splitlines()]
    (out / "episodes.jsonl").write_text("".join(json.dumps(d) + "\n" for d in edit(rows)))
    return out, rows


def set_aside_warnings(caplog: pytest.LogCaptureFixture) -> list[str]:
    got = [r.getMessage() for r in caplog.records if r.levelname == "WARNING" and "left out of the summary" in r.getMessage()]
    caplog.clear()
    return got


def test_a_resume_sets_aside_records_of_another_agent_or_episode(finished: Path, tmp_path: Path, caplog) -> None:
    out, rows = edited(finished, tmp_path, lambda rs: [*rs, dict(rs[0], agent="ghost"),
                                                       dict(rs[1], episode_id="s0-99999")])
    caplog.clear()
    assert main(eval_argv(out)) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["agents"]) == ["oracle"] and summary["comparisons"] == []  # no ghost row, no pairing
    assert summary["agents"]["oracle"]["episodes"] == 3  # not 4 in a 3-episode run
    warned = set_aside_warnings(caplog)
    assert len(warned) == 2, warned
    assert "agent 'ghost'" in warned[0] and "--agent ghost" in warned[0]
    assert "oracle/s0-99999" in warned[1] and "--episodes and --seed" in warned[1]
    assert "records set aside" in (out / "summary.md").read_text()
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 5  # set aside, never deleted
    assert main(["report", str(out)]) == 0  # report reads them the same way
    assert len(set_aside_warnings(caplog)) == 2
    assert json.loads((out / "summary.json").read_text())["agents"]["oracle"]["episodes"] == 3


@pytest.mark.parametrize(("name", "value", "said"), [
    ("success", "false", "'success' is \"false\" (a string): want true or false"),
    ("agent", ["oracle"], "'agent' is [\"oracle\"] (a list): want a string"),
    ("steps", -5, "'steps' is -5 (a number): want a whole number >= 0"),
    ("distance_to_goal", "abc", "'distance_to_goal' is \"abc\" (a string)"),
])
def test_a_bad_value_is_refused_by_report_and_resume_in_one_line(finished: Path, tmp_path: Path, capsys,
                                                                  name: str, value: object, said: str) -> None:
    out, _ = edited(finished, tmp_path, lambda rs: [rs[0], dict(rs[1], **{name: value}), rs[2]])
    (out / "summary.json").unlink()
    records = (out / "episodes.jsonl").read_bytes()
    for argv in (["report", str(out)], eval_argv(out)):
        capsys.readouterr()
        assert main(argv) == 2, argv
        err = [s for s in capsys.readouterr().err.splitlines() if not s.startswith("INFO ")]
        assert len(err) == 1 and err[0].startswith("semnav: error: "), err
        assert "line 2 is not a valid record" in err[0] and said in err[0]
        assert f"sed -i '2d' {out / 'episodes.jsonl'}" in err[0]
        assert not (out / "summary.json").exists() and (out / "episodes.jsonl").read_bytes() == records


def test_the_run_page_and_the_rescore_tool_read_records_the_same_way(finished: Path, tmp_path: Path, caplog) -> None:
    import runpy

    from semnav.eval.report import write_report
    from semnav.eval.run_page import write_run_page

    out, _ = edited(finished, tmp_path, lambda rs: [*rs, dict(rs[0], agent="ghost")])
    page = write_run_page(out, write_report(out, plots=False), pictures=False).read_text()
    assert page.count("data-outcome=") == 3 and "<td>ghost</td>" not in page  # the episode table: the run's 3 rows
    assert "Records set aside" in page and "--agent ghost" in page
    tool = runpy.run_path(str(Path(__file__).resolve().parents[2] / "tools" / "rescore.py"))
    dst = tmp_path / "rescored.jsonl"
    assert tool["main"]([str(out), str(dst)]) == 0
    assert sorted(json.loads(s)["agent"] for s in dst.read_text().splitlines()) == ["oracle"] * 3
    bad, _ = edited(finished, tmp_path / "bad", lambda rs: [rs[0], dict(rs[1], success="false"), rs[2]])
    caplog.clear()
    assert tool["main"]([str(bad), str(tmp_path / "bad.jsonl")]) == 2  # was a success counted, or a traceback
    assert not (tmp_path / "bad.jsonl").exists()
    assert any("line 2 is not a valid record" in r.getMessage() for r in caplog.records if r.levelname == "ERROR")
