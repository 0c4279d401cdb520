"""The fidelity presets run end to end and differ where they say they do (docs/fidelity.md)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from semnav.agents import make_agent
from semnav.eval.runner import run_episode
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import sample_episodes
from semnav.sim.houses import ProceduralHouses

SIM = replace(SimConfig(), width=160, height=120)


@pytest.fixture(scope="module")
def runs() -> dict[str, list]:
    houses = ProceduralHouses()
    eps = sample_episodes(houses, 3, 11)
    out: dict[str, list] = {}
    with ObjectNavEnv(houses, SIM) as env:
        for name in ("semnav", "semnav-paper", "semnav-authors", "vlfm"):
            out[name] = [run_episode(env, make_agent(name, SIM.embodiment), e, name) for e in eps]
    return out


@pytest.mark.egl
@pytest.mark.slow
def test_every_preset_finds_the_targets_with_perfect_perception(runs: dict[str, list]) -> None:
    for name, recs in runs.items():
        assert sum(r.success for r in recs) >= 2, (name, [r.extra.get("final_reason") for r in recs])


@pytest.mark.egl  # its fixture renders (in the first test that asks for it)
@pytest.mark.slow
def test_presets_stop_and_plan_as_documented(runs: dict[str, list]) -> None:
    for name in ("semnav-paper", "semnav-authors", "vlfm"):  # the plain 0.9 m stop
        assert all(r.extra["final_reason"] == "goal within stop radius" for r in runs[name] if r.success), name
    assert all(r.extra["final_reason"] != "goal within stop radius" for r in runs["semnav"] if r.success)

    def plans_per_explore_step(name: str) -> float:
        recs = runs[name]
        return sum(r.extra["agent_counters"]["plans"] for r in recs) / sum(r.extra["modes"].get("explore", 0) for r in recs)

    assert plans_per_explore_step("semnav-paper") > 1.5 * plans_per_explore_step("semnav")  # every step vs every 4
    assert all("cyclic_skips" in r.extra["agent_counters"] for r in runs["vlfm"] + runs["semnav-authors"])
    assert all("cyclic_skips" not in r.extra["agent_counters"] for r in runs["semnav"])
