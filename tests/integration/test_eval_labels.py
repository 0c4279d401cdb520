"""Agents configured one by one: labels with their own overrides, an agents file, global keys per agent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines

from semnav.cli import main
from semnav.errors import ConfigError
from semnav.eval.agents import AgentSpec, load_agents_file

SMALL = ["--set", "sim.width=64", "--set", "sim.height=48", "--quiet", "--episodes", "2"]


def test_spec_parsing_and_errors() -> None:
    s = AgentSpec.parse("semnav@noisy:scorer.noise_sigma=0.2, planner.name=greedy")
    assert (s.label, s.variant) == ("noisy", "semnav")
    assert s.overrides == {"scorer": {"noise_sigma": 0.2}, "planner": {"name": "greedy"}}
    assert AgentSpec.parse("vlfm").overrides == {} and AgentSpec.parse("vlfm@v2").label == "v2"
    with pytest.raises(ConfigError, match="needs a label"):
        AgentSpec.parse("semnav:scorer.noise_sigma=0.2")
    with pytest.raises(ConfigError, match="label"):
        AgentSpec.parse("semnav@no/slash")


def test_agents_file(tmp_path: Path) -> None:
    p = tmp_path / "agents.yaml"
    p.write_text("semnav: {}\nnoisy:\n  variant: semnav\n  set: {scorer.noise_sigma: 0.2, planner: {name: greedy}}\n")
    specs = load_agents_file(p)
    assert [(s.label, s.variant) for s in specs] == [("semnav", "semnav"), ("noisy", "semnav")]
    assert specs[1].overrides == {"scorer": {"noise_sigma": 0.2}, "planner": {"name": "greedy"}}
    (tmp_path / "bad.yaml").write_text("x:\n  variant: semnav\n  sets: {}\n")
    with pytest.raises(ConfigError, match="unknown key"):
        load_agents_file(tmp_path / "bad.yaml")


@pytest.mark.slow
@pytest.mark.egl
def test_two_configurations_of_one_agent_in_one_run(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    (tmp_path / "agents.yaml").write_text("blind:\n  variant: frontier\n  set: {detector.miss_rate: 1.0}\n")
    rc = main(["eval", "--out", str(out), "--agent", "oracle", "--agent", "frontier",
               "--agent", "frontier@greedy:planner.name=greedy", "--agents", str(tmp_path / "agents.yaml"),
               "--set", "agent.max_steps_hint=1", *SMALL])
    assert rc == 2 and "agent.max_steps_hint" in capsys.readouterr().err  # a global key no agent takes
    # a global key applies to the agents that have it: the oracle has no stop radius, and that is fine
    rc = main(["eval", "--out", str(out), "--agent", "oracle", "--agent", "frontier",
               "--agent", "frontier@greedy:planner.name=greedy", "--agents", str(tmp_path / "agents.yaml"),
               "--set", "agent.stop_radius_m=0.8", *SMALL])
    assert rc == 0
    rows = lines(out)
    assert sorted({d["agent"] for d in rows}) == ["blind", "frontier", "greedy", "oracle"]
    blind = [d for d in rows if d["agent"] == "blind"]
    assert blind and all(d["extra"]["saw_target_step"] is None for d in blind)  # its own override: it detects nothing
    assert any(d["extra"]["saw_target_step"] is not None for d in rows if d["agent"] == "frontier")
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["agent_specs"]["greedy"] == {"variant": "frontier", "set": {"planner": {"name": "greedy"}}}
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["agents"]) == {"blind", "frontier", "greedy", "oracle"}
    # resume with other overrides for a label: refused, naming the difference
    rc = main(["eval", "--out", str(out), "--agent", "frontier@greedy:planner.name=lsp", *SMALL])
    assert rc == 2 and "agent 'greedy' with other settings" in capsys.readouterr().err
    # adding a new label to the folder is fine: the others are kept
    assert main(["eval", "--out", str(out), "--agent", "frontier@lsp:planner.name=lsp",
                 "--set", "agent.stop_radius_m=0.8", *SMALL]) == 0
    assert {d["agent"] for d in lines(out)} == {"blind", "frontier", "greedy", "oracle", "lsp"}
