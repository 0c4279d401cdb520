"""Open-vocabulary targets end to end (issue 29): a synonym or another case gives the canonical name's episodes
and results; an unknown name is one line with suggestions and exit 2; the agent told a synonym acts as told the
category; OVON exports read back with their strings."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, without_timing

from semnav.cli import main

SMALL_SETS = ["--set", "sim.width=96", "--set", "sim.height=72"]


def _eval(out: Path, targets: str, *extra: str) -> int:
    return main(["eval", "--out", str(out), "--episodes", "2", "--seed", "4", "--agent", "oracle", "--agent", "semnav",
                 "--quiet", "--targets", targets, *SMALL_SETS, *extra])


@pytest.mark.egl
@pytest.mark.slow
def test_synonym_and_case_give_the_canonical_names_episodes_and_results(tmp_path: Path, capsys) -> None:
    assert _eval(tmp_path / "canon", "sofa,tv_monitor") == 0
    assert _eval(tmp_path / "typed", "Couches, TELEVISION") == 0
    err = capsys.readouterr().err
    assert "targets" in err and "targets.json" in err
    a, b = tmp_path / "canon", tmp_path / "typed"
    from semnav.sim.episodes import load_episodes

    assert load_episodes(a / "episodes.json.gz") == load_episodes(b / "episodes.json.gz")
    assert {e.object_category for e in load_episodes(a / "episodes.json.gz")} <= {"sofa", "tv_monitor"}
    assert without_timing(lines(a)) == without_timing(lines(b))
    census = json.loads((a / "targets.json").read_text())
    assert census["categories"] == 2 and set(census["per_category"]) <= {"sofa", "tv_monitor"}


def test_unknown_target_is_one_line_with_suggestions_and_exit_2(tmp_path: Path, capsys) -> None:
    assert _eval(tmp_path / "x", "sofaa") == 2
    err = [s for s in capsys.readouterr().err.splitlines() if not s.startswith(("INFO ", "WARNING "))]
    assert len(err) == 1 and err[0].startswith("semnav: error: unknown target 'sofaa'") and "sofa" in err[0]
    assert not (tmp_path / "x").exists()
    assert main(["eval", "--out", str(tmp_path / "y"), "--targets", "all", "--split", "ovon-val-seen"]) == 2
    assert "--split and --targets" in capsys.readouterr().err
    for where in (["--semmap", str(tmp_path)], ["--env", "habitat", "--habitat-config", "x.yaml"]):
        assert main(["eval", "--out", str(tmp_path / "z"), "--targets", "all", *where]) == 2  # their own episodes
        assert "not --targets or --split" in capsys.readouterr().err


@pytest.mark.egl
@pytest.mark.slow
def test_an_agent_told_a_synonym_acts_as_told_the_category(tmp_path: Path) -> None:
    """The synonym split's episodes give the agent the words ("couch"): its ground-truth detector, stand-in
    scorer and verifier read them through the vocabulary, so the episode runs as the category's own."""
    from semnav.agents import make_agent
    from semnav.eval.runner import TIMING_KEYS, run_episode
    from semnav.sim.env import ObjectNavEnv, SimConfig
    from semnav.sim.episodes import SamplerConfig, sample_episodes
    from semnav.sim.houses import ProceduralHouses

    sim = dataclasses.replace(SimConfig(), width=96, height=72, max_steps=150)
    houses = ProceduralHouses()
    spec = sample_episodes(houses, 1, 2, SamplerConfig(episodes_per_house=1), sim.occupancy, targets=("sofa",))[0]
    named = dataclasses.replace(spec, target_name="couch")
    with ObjectNavEnv(houses, sim) as env:
        rec_a = run_episode(env, make_agent("semnav", sim.embodiment), spec, "semnav")
        rec_b = run_episode(env, make_agent("semnav", sim.embodiment), named, "semnav")
    strip = {*TIMING_KEYS, "target_name"}
    assert rec_b.extra["target_name"] == "couch" and "target_name" not in rec_a.extra
    assert dataclasses.replace(rec_a, extra={k: v for k, v in rec_a.extra.items() if k not in strip}) == \
        dataclasses.replace(rec_b, extra={k: v for k, v in rec_b.extra.items() if k not in strip})
    assert rec_a.steps > 1  # it searched
