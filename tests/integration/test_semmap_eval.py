"""`semnav eval --semmap` and `semnav show-house` on the shared SemExp sample: import.json, the oracle's SR,
a frontier run with workers that resumes, `report --topdown`, and the one-line refusals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines

from semnav.cli import main
from semnav.datasets.semmap.source import SemMapHouses
from semnav.datasets.sources import house_source_from_identity

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO.parent / "shared" / "data" / "semexp-sample"
SMALL = ["--set", "sim.width=96", "--set", "sim.height=72"]


@pytest.fixture(scope="module")
def sample() -> Path:
    if not (SAMPLE / "val_info.pbz2").is_file():
        pytest.skip(f"shared SemExp sample not found at {SAMPLE}")
    return SAMPLE


def test_oracle_reaches_the_goal_of_every_sample_episode(tmp_path: Path, sample: Path) -> None:
    out = tmp_path / "oracle"
    assert main(["eval", "--semmap", str(sample), "--agent", "oracle", *SMALL, "--out", str(out), "--quiet"]) == 0
    imported = json.loads((out / "import.json").read_text())
    assert (imported["total"], imported["imported"], imported["skipped"], imported["run"]) == (40, 40, [], 40)
    summary = json.loads((out / "summary.json").read_text())["agents"]["oracle"]
    assert summary["episodes"] == 40 and summary["errors"] == 0
    rows = lines(out)
    sr = sum(d["success"] for d in rows) / len(rows)
    assert sr >= 0.98
    assert {d["house_id"] for d in rows} == {"Sampleton#0", "Twofloor#0", "Twofloor#1"}
    cfg = json.loads((out / "config.json").read_text())
    houses = house_source_from_identity(cfg["source"])  # what `semnav report --topdown` rebuilds
    assert isinstance(houses, SemMapHouses) and houses.get("Twofloor#1").id == "Twofloor#1"


def test_frontier_run_with_workers_writes_import_json_and_records_and_resumes(tmp_path: Path, sample: Path,
                                                                          capsys) -> None:
    out = tmp_path / "frontier"
    cmd = ["eval", "--semmap", str(sample / "val_info.pbz2"), "--agent", "frontier", "--episodes", "3", "--workers",
           "2", *SMALL, "--out", str(out), "--quiet"]
    assert main(cmd) == 0
    imported = json.loads((out / "import.json").read_text())
    assert imported["imported"] == 40 and imported["run"] == 3
    rows = lines(out)
    # drawn with --seed 0 and spread over the scenes (issue 26): not the first three of Sampleton's file
    assert {d["house_id"].split("#")[0] for d in rows} == {"Sampleton", "Twofloor"}
    assert sum(imported["draw"]["per_house"].values()) == 3 and imported["draw"]["seed"] == 0
    first = sorted(d["episode_id"] for d in rows)
    assert all("error" not in d for d in rows)
    assert "Episodes: 3 of the 40 imported episodes, drawn with seed 0" in (out / "summary.md").read_text()
    capsys.readouterr()
    assert main(cmd) == 0  # the same command again: nothing left to run
    assert len(lines(out)) == 3
    assert main([*cmd[:6], "5", *cmd[7:]]) == 0  # two more episodes: the first three are kept
    assert len(lines(out)) == 5 and sorted(d["episode_id"] for d in lines(out)[:3]) == first
    assert json.loads((out / "summary.json").read_text())["agents"]["frontier"]["episodes"] == 5
    assert main(["report", str(out), "--topdown", "1"]) == 0
    assert list((out / "topdown" / "frontier").glob("*.png"))
    # a different wall placement (sim.agent_radius) is another run: refused in one line
    capsys.readouterr()
    assert main([*cmd, "--set", "sim.agent_radius=0.2"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("semnav: error")]
    assert len(err) == 1 and "different config" in err[0] and "agent_radius" in err[0]


@pytest.mark.parametrize(("extra", "match"), [
    (["--houses", "procedural"], "--semmap and --houses are two house sources"),
    (["--set", "sampler.min_geodesic=2"], "sampler.* settings do not apply"),
    (["--env", "habitat", "--habitat-config", "x.yaml"], "not --houses or --semmap"),
])
def test_semmap_refusals_are_one_line(tmp_path: Path, sample: Path, capsys, extra: list[str], match: str) -> None:
    assert main(["eval", "--semmap", str(sample), *extra, "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and match in err
    assert not (tmp_path / "x").exists()


def test_bad_semmap_file_is_one_line(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "val_info.pbz2"
    bad.write_bytes(b"BZh91AY&SY truncated")
    assert main(["eval", "--semmap", str(bad), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(bad) in err


def test_show_house_writes_one_png_per_floor(tmp_path: Path, sample: Path, capsys) -> None:
    out = tmp_path / "pictures"
    assert main(["show-house", "--semmap", str(sample), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["Sampleton_floor0.png", "Twofloor_floor0.png",
                                                     "Twofloor_floor1.png"]
    assert "navigable IoU" in capsys.readouterr().err
    assert main(["show-house", "--semmap", str(sample), "--scene", "Twofloor", "--out", str(tmp_path / "two")]) == 0
    assert len(list((tmp_path / "two").iterdir())) == 2
    assert main(["show-house", "--houses", "procedural", "--limit", "1", "--out", str(tmp_path / "proc")]) == 0
    assert [p.name for p in (tmp_path / "proc").iterdir()] == ["proc-0.png"]
    assert main(["show-house", "--out", str(tmp_path / "none")]) == 2
