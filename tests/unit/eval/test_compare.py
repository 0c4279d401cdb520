"""``semnav compare``: run folders paired by episode id (a table, a curve) or merged into one folder for the report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from semnav.cli import main
from semnav.errors import SemNavError
from semnav.eval.compare import compare, labelled, markdown, merge, plot
from semnav.eval.report import write_report
from semnav.outcomes.metrics import EpisodeRecord
from semnav.sim.episodes import EpisodeSpec, save_episodes


def _folder(path: Path, outcomes: dict[str, tuple[bool, float]], agent: str = "semnav",
            episodes: tuple[str, ...] | None = None) -> Path:
    """A run folder of ``agent``: one record per episode id (success, path length; geodesic 4 m) and, with
    ``episodes``, its config.json and episodes.json.gz (those ids, house h)."""
    path.mkdir()
    with (path / "episodes.jsonl").open("w") as f:
        for eid, (ok, length) in outcomes.items():
            rec = EpisodeRecord(eid, "h", "bed", agent, 4.0, length, 0.0 if ok else 3.0, ok, True, 40, 0)
            f.write(json.dumps(rec.to_json()) + "\n")
    if episodes is not None:
        save_episodes([EpisodeSpec(e, "h", (1.0, 1.0), 0.0, "bed", 4.0) for e in episodes], path / "episodes.json.gz")
        (path / "config.json").write_text(json.dumps({"agents": [agent], "agent_specs": {agent: {"variant": agent}}}))
    return path


def test_pairs_by_episode_id(tmp_path: Path) -> None:
    base = _folder(tmp_path / "base", {f"e{i}": (True, 5.0) for i in range(6)})
    noisy = _folder(tmp_path / "noisy", {"e0": (False, 9.0), "e1": (True, 8.0), "e2": (True, 5.0), "e9": (True, 4.0)})
    rows = compare(("base", base), [("noisy", noisy)], "semnav")
    by = {r.label: r for r in rows}
    assert by["base"].n == 6 and by["noisy"].n == 3  # e9 is not in the base, e3-e5 not in the run
    assert by["noisy"].sr.mean == 2 / 3
    assert abs(by["noisy"].d_sr.mean - (-1 / 3)) < 1e-12
    assert abs(by["noisy"].d_spl.mean - ((0.0 - 0.8) + (0.5 - 0.8) + 0.0) / 3) < 1e-12
    assert by["noisy"].only_base == ("e0",) and by["noisy"].only_run == ()
    assert "| noisy | 3 |" in markdown(rows)
    common = compare(("base", base), [("noisy", noisy)], "semnav", common=True)
    assert [r.n for r in common] == [3, 3]  # every row on e0-e2
    out = plot(common, {"base": 0.0, "noisy": 1.0}, tmp_path / "curve.png", "multiplier")
    assert out.stat().st_size > 1000
    with pytest.raises(SemNavError, match="no --x value"):
        plot(common, {"other": 1.0}, tmp_path / "none.png", "m")


def test_refusals(tmp_path: Path) -> None:
    base = _folder(tmp_path / "base", {"e0": (True, 5.0)})
    other = _folder(tmp_path / "other", {"e1": (True, 5.0)})
    with pytest.raises(SemNavError, match="no episode in common"):
        compare(("base", base), [("other", other)])
    with pytest.raises(SemNavError, match="no episode record of agent 'ghost'"):
        compare(("base", base), [("other", other)], "ghost")
    with pytest.raises(SemNavError, match="not a run folder"):
        compare(("base", tmp_path), [("other", other)])
    assert labelled("x=a/b") == ("x", Path("a/b")) and labelled("a/b", "base") == ("base", Path("a/b"))
    with pytest.raises(SemNavError, match="LABEL=DIR"):
        labelled("a/b")


def test_merge_makes_one_folder_that_the_report_pairs(tmp_path: Path) -> None:
    ids = ("e0", "e1", "e2")
    before = _folder(tmp_path / "before", {"e0": (True, 4.0), "e1": (False, 9.0), "e2": (True, 8.0)}, episodes=ids)
    after = _folder(tmp_path / "after", {"e0": (True, 4.0), "e1": (True, 5.0), "e2": (True, 4.0)}, episodes=ids)
    out = merge([("before", before), ("after", after)], tmp_path / "paired")
    assert json.loads((out / "config.json").read_text())["agents"] == ["semnav@before", "semnav@after"]
    s = write_report(out, plots=False)
    assert list(s["agents"]) == ["semnav@before", "semnav@after"]
    assert s["agents"]["semnav@after"]["success_rate"]["mean"] == 1.0
    (c,) = s["comparisons"]
    assert c["episodes"] == 3
    with pytest.raises(SemNavError, match="same episodes"):
        merge([("before", before), ("x", _folder(tmp_path / "x", {"e0": (True, 4.0)}, episodes=("e0",)))],
              tmp_path / "bad")
    with pytest.raises(SemNavError, match="labels must differ"):
        merge([("a", before), ("a", after)], tmp_path / "bad2")
    with pytest.raises(SemNavError, match="new folder"):
        merge([("before", before), ("after", after)], before)


def test_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ids = ("e0", "e1")
    a = _folder(tmp_path / "m0", {"e0": (True, 4.0), "e1": (True, 4.0)}, episodes=ids)
    b = _folder(tmp_path / "m1", {"e0": (True, 8.0), "e1": (False, 9.0)}, episodes=ids)
    png, md = tmp_path / "curve.png", tmp_path / "t.md"
    assert main(["compare", str(a), f"m1={b}", "--md", str(md), "--plot", str(png), "--x", "base=0", "--x", "m1=1",
                 "--merge", str(tmp_path / "merged")]) == 0
    assert "| m1 | 2 | 0.500" in md.read_text() and png.is_file()
    assert (tmp_path / "merged" / "episodes.jsonl").read_text().count('"semnav@m1"') == 2
    assert main(["compare", str(a), str(b)]) == 2  # a run without a label
    assert "expected LABEL=DIR" in capsys.readouterr().err
    assert main(["compare", str(a), f"m1={tmp_path / 'nope'}"]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert main(["compare", str(a), f"m1={b}", "--plot", str(png), "--x", "m1=high"]) == 2
    assert "LABEL=NUMBER" in capsys.readouterr().err
