"""build_agent: registry lookup with the run's camera and the run config's agent overrides."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest

from semnav.agents.oracle import OracleAgent, OracleConfig
from semnav.datatypes import CameraSpec, Embodiment
from semnav.errors import ConfigError
from semnav.eval.agents import agent_overrides, build_agent, check_agent_names, run_embodiment
from semnav.eval.run_config import RunConfig
from semnav.sim.env import SimConfig


def Run(agent: dict[str, Any] | None = None) -> RunConfig:  # noqa: N802 - reads like the run config it builds
    return RunConfig(sim=replace(SimConfig(), width=64, height=48),
                     agent={"max_expansions": 7} if agent is None else agent)


def test_oracle_with_defaults_and_with_overrides() -> None:
    assert build_agent("oracle").config == OracleConfig()
    assert build_agent("oracle", RunConfig()).config == OracleConfig()  # a run config without agent overrides
    a = build_agent("oracle", Run())
    assert isinstance(a, OracleAgent) and a.config.max_expansions == 7 and a.name == "oracle"
    with pytest.raises(ConfigError, match="max_expansion"):
        build_agent("oracle", Run(agent={"max_expansion": 3}))


def test_embodiment_and_overrides_helpers() -> None:
    assert run_embodiment(Run()).camera == CameraSpec(64, 48, SimConfig().camera.hfov)
    assert run_embodiment(None) == Embodiment()
    assert agent_overrides(Run()) == {"max_expansions": 7} and agent_overrides(None) == {}


def test_unknown_names_suggest_the_nearest() -> None:
    with pytest.raises(ConfigError, match="did you mean 'oracle'"):
        build_agent("oracel")
    with pytest.raises(ConfigError, match="unknown agent 'x'"):
        check_agent_names(["oracle", "x"])
    check_agent_names(["oracle"])
