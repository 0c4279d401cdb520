"""`semnav sweep`: agents x a grid of agent.* settings in one evaluation, resumable, with sweep.md and sweep.png."""

from __future__ import annotations

import contextlib
import io
import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, six_episodes

from semnav.cli import main
from semnav.cli.common import with_agents
from semnav.errors import ConfigError
from semnav.eval.report import _fmt
from semnav.eval.run_config import RunConfig
from semnav.eval.sweep import (
    SWEEP_JSON,
    SWEEP_MD,
    SWEEP_PNG,
    expand,
    grid_settings,
    parse_grids,
    save_sweep_plot,
    sweep_markdown,
    write_sweep_report,
)

SMALL = ["--set", "sim.width=64", "--set", "sim.height=48", "--quiet", "--episodes", "2"]
AGENTS = ["--agent", "semnav", "--agent", "semnav-greedy"]
GRID = ["--grid", "agent.scorer.noise_sigma=0,0.3"]
LABELS = ["semnav.noise_sigma-0", "semnav.noise_sigma-0.3", "semnav-greedy.noise_sigma-0",
          "semnav-greedy.noise_sigma-0.3"]


def run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@dataclass
class Swept:
    out: Path
    argv: list[str]
    stdout: str


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Swept:
    six_episodes()  # skips without headless GL
    out = tmp_path_factory.mktemp("sweep") / "noise"
    argv = ["sweep", "--out", str(out), *AGENTS, *GRID, *SMALL]
    code, stdout, err = run(argv)
    assert code == 0, err
    return Swept(out, argv, stdout)


def _md_rows(text: str, first_cell: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in text.splitlines()
            if line.startswith(f"| {first_cell}")]


@pytest.mark.slow
def test_labels_records_and_settings(swept: Swept) -> None:
    sweep = json.loads((swept.out / SWEEP_JSON).read_text())
    assert list(sweep["labels"]) == LABELS
    assert sweep["grid"] == [{"key": "agent.scorer.noise_sigma", "values": [0, 0.3]}]
    assert sweep["labels"]["semnav-greedy.noise_sigma-0.3"] == {
        "agent": "semnav-greedy", "setting": "noise_sigma-0.3", "values": {"agent.scorer.noise_sigma": 0.3}}
    config = json.loads((swept.out / "config.json").read_text())
    assert config["command"] == "sweep" and config["agents"] == LABELS
    for label, entry in sweep["labels"].items():  # each label carries its agent's variant and its setting
        spec = config["agent_specs"][label]
        assert spec == {"variant": entry["agent"], "set": {"scorer": {"noise_sigma": entry["values"]["agent.scorer.noise_sigma"]}}}
    rows = lines(swept.out)
    episodes = sorted({d["episode_id"] for d in rows})
    assert len(episodes) == 2
    assert sorted((d["agent"], d["episode_id"]) for d in rows) == sorted((a, e) for a in LABELS for e in episodes)
    assert not any("error" in d for d in rows)


def test_sweep_md_matches_the_summary_and_is_printed(swept: Swept) -> None:
    summary = json.loads((swept.out / "summary.json").read_text())
    md = (swept.out / SWEEP_MD).read_text()
    assert md in swept.stdout
    table = [r for r in _md_rows(md, "semnav") if len(r) == 7]
    assert [r[2] for r in table] == LABELS  # one row per agent x setting, agent-major
    for agent, value, label, episodes, errors, sr, spl_ in table:
        s = summary["agents"][label]
        assert agent == label.split(".")[0] and value == label.split("-")[-1]
        assert (int(episodes), int(errors)) == (s["episodes"], s["errors"]) == (2, 0)
        assert (sr, spl_) == (_fmt(s["success_rate"]), _fmt(s["spl"]))
    diffs = _md_rows(md.split("## Paired differences")[1], "0")
    assert [(r[0], r[1]) for r in diffs] == [("0", "semnav-greedy"), ("0.3", "semnav-greedy")]
    for value, other, episodes, sr_diff, spl_diff, *_ in diffs:
        c = next(c for c in summary["comparisons"]
                 if (c["reference"], c["other"]) == (f"semnav.noise_sigma-{value}", f"{other}.noise_sigma-{value}"))
        assert (int(episodes), sr_diff, spl_diff) == (c["episodes"], _fmt(c["success_rate_diff"]), _fmt(c["spl_diff"]))


def test_sweep_png_and_rebuilding_the_reports(swept: Swept) -> None:
    png = (swept.out / SWEEP_PNG).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    assert width > 300 and height > 200
    md = (swept.out / SWEEP_MD).read_text()
    (swept.out / SWEEP_MD).unlink()
    (swept.out / SWEEP_PNG).unlink()
    assert write_sweep_report(swept.out) == [swept.out / SWEEP_MD, swept.out / SWEEP_PNG]
    assert (swept.out / SWEEP_MD).read_text() == md and (swept.out / SWEEP_PNG).is_file()
    code, stdout, _ = run(["report", str(swept.out)])  # a sweep folder is an eval folder
    assert code == 0 and "| semnav-greedy.noise_sigma-0.3 | 2 | 0 |" in stdout


def test_rerun_resumes_and_other_grids_are_refused(swept: Swept) -> None:
    before = (swept.out / "episodes.jsonl").read_bytes()
    code, stdout, err = run(swept.argv)
    assert code == 0, err
    assert (swept.out / "episodes.jsonl").read_bytes() == before  # nothing ran again
    assert (swept.out / SWEEP_MD).read_text() in stdout
    sweep_json = (swept.out / SWEEP_JSON).read_text()
    other = ["sweep", "--out", str(swept.out), *AGENTS, "--grid", "agent.scorer.noise_sigma=0,0.2", *SMALL]
    code, _, err = run(other)
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("semnav: error: ") and "another grid" in err and "noise_sigma=0,0.3 ->" in err
    assert (swept.out / SWEEP_JSON).read_text() == sweep_json
    assert (swept.out / "episodes.jsonl").read_bytes() == before
    code, _, err = run(["eval", "--out", str(swept.out), "--agent", "semnav", *SMALL])  # an eval would mix in
    assert code == 2 and "`semnav sweep` run" in err


@pytest.mark.parametrize("grid, extra, message", [
    (["--grid", "sim.width=64,96"], [], "only agent.* settings can be swept; sim.* changes the simulator"),
    (["--grid", "sampler.min_geodesic_m=1,2"], [], "sampler.* changes the episodes"),
    (["--grid", "agent.x"], [], "expected agent.KEY=V1,V2,..."),
    (["--grid", "agent.scorer.noise_sigma="], [], "one or more comma-separated values"),
    (["--grid", "agent.scorer.noise_sigma=0,,1"], [], "with none empty"),
    (["--grid", "agent.scorer.noise_sigma=0,0"], [], "value '0' is given twice"),
    (["--grid", "agent.scorer.noise_sigma=[1"], [], "cannot be parsed"),
    (["--grid", "agent.scorer.noise_sigma=.nan"], [], "not a finite number"),
    (["--grid", "scorer.noise_sigma=0,1"], [], "must be an agent setting"),
    (["--grid", "agent.=1"], [], "is not a setting name"),
    (["--grid", "agent.scorer=1", "--grid", "agent.scorer.noise_sigma=0,1"], [], "overlap"),
    (["--grid", "agent.scorer.noise_sigma=0", "--grid", "agent.scorer.noise_sigma=1"], [], "given twice"),
    (GRID, ["--agent", "oracle"], "agent oracle (oracle) has no setting agent.scorer"),
    (GRID, ["--set", "agent.scorer.noise_sigma=0.1"], "both in --set and in --grid"),
    (GRID, ["--agent", "semnav@n:scorer.noise_sigma=0.1"], "agent n sets scorer.noise_sigma itself"),
    (["--grid", "agent.scorer.noise_sigm=0,1"], [], "noise_sigm"),
    ([], [], "the following arguments are required: --grid"),
])
def test_bad_grids_are_one_line_errors(tmp_path: Path, grid: list[str], extra: list[str], message: str) -> None:
    out = tmp_path / "x"
    code, _, err = run(["sweep", "--out", str(out), "--agent", "semnav", *extra, *grid, *SMALL])
    assert code == 2, err
    assert err.startswith("semnav: error: ") and err.count("\n") == 1 and message in err, err
    assert not out.exists()  # refused before anything was written


def test_two_keys_labels_and_a_categorical_plot(tmp_path: Path) -> None:
    cfg, agents = with_agents(RunConfig(), ["semnav", "vlfm@v:planner.name=greedy"], None, "semnav")
    axes = parse_grids(["agent.scorer.noise_sigma=0,0.25", "agent.use_values=true,false"])
    cfg, sweep = expand(cfg, agents, axes)
    assert list(sweep.labels)[:4] == ["semnav.noise_sigma-0.use_values-true", "semnav.noise_sigma-0.use_values-false",
                                      "semnav.noise_sigma-0.25.use_values-true", "semnav.noise_sigma-0.25.use_values-false"]
    assert len(sweep.labels) == 8 and all(re.match(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$", lab) for lab in sweep.labels)
    assert cfg.agents["v.noise_sigma-0.25.use_values-false"] == {
        "variant": "vlfm", "set": {"planner": {"name": "greedy"}, "scorer": {"noise_sigma": 0.25}, "use_values": False}}
    # keys that end alike are told apart by more of their parts; strings are sanitised in labels
    with pytest.raises(ConfigError, match="overlap"):
        parse_grids(["agent.scorer=1", "agent.scorer.noise_sigma=0"])
    axes = parse_grids(["agent.scorer.noise_sigma=0", "agent.detector.noise_sigma=0", "agent.map.kind=a/b"])
    assert grid_settings(axes)[0].name == "scorer_noise_sigma-0.detector_noise_sigma-0.kind-a_b"
    # a categorical sweep.png and a sweep.md from a summary with some settings missing
    cfg, agents = with_agents(RunConfig(), ["semnav", "semnav-greedy"], None, "semnav")
    cfg, sweep = expand(cfg, agents, parse_grids(["agent.use_values=true,false"]))
    iv = {"mean": 0.5, "lo": 0.25, "hi": 0.75, "n": 4}
    summary = {"bootstrap": {"confidence": 0.95, "resamples": 2000, "seed": 0}, "comparisons": [],
               "agents": {lab: {"episodes": 4, "errors": 0, "success_rate": iv, "spl": iv}
                          for lab in list(sweep.labels)[:3]}}
    definition = sweep.definition()
    path = save_sweep_plot(summary, definition, tmp_path / SWEEP_PNG)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = sweep_markdown(summary, definition)
    assert "| semnav-greedy | false | semnav-greedy.use_values-false | 0 | 0 | n/a | n/a |" in md


@pytest.mark.egl
def test_report_rebuilds_the_sweep_table_and_plot(tmp_path: Path) -> None:
    from semnav.cli import main

    out = tmp_path / "sw"
    assert main(["sweep", "--agent", "frontier", "--grid", "agent.waypoint_tolerance_m=0.3,0.5", "--episodes", "1",
                 "--set", "sim.width=64", "--set", "sim.height=48", "--out", str(out), "--quiet"]) == 0
    (out / "sweep.md").unlink()
    (out / "sweep.png").unlink()
    assert main(["report", str(out)]) == 0
    assert (out / "sweep.md").is_file() and (out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
