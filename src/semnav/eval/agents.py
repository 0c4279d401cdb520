"""Building agents by name for an evaluation (the hook between the run config and the registry).

:func:`build_agent` calls :func:`semnav.agents.make_agent` with the camera of the run's simulator
(``run_config.sim.camera``) and the agent overrides of the run config: ``run_config.agent``, a
mapping (or a dataclass, turned into one) of ``--set agent.<key>=...`` values; none when the run
config has no ``agent`` section. The same overrides go to every agent of a run. An evaluation may
pass any other picklable ``(name, run_config) -> Agent`` callable instead (e.g. tests with special
agents).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

from semnav.config import to_dict
from semnav.interfaces import Agent
from semnav.datatypes import CameraSpec

AgentFactory = Callable[[str, Any], Agent]
"""``(agent name, run config) -> Agent``; must be picklable (a module-level function) for workers."""


def agent_overrides(run_config: Any) -> dict[str, Any]:
    """The ``agent`` section of a run config as a plain dict (empty when there is none)."""
    section = getattr(run_config, "agent", None)
    if section is None:
        return {}
    if isinstance(section, Mapping):
        return dict(section)
    if dataclasses.is_dataclass(section) and not isinstance(section, type):
        return dict(to_dict(section))
    raise TypeError(f"run_config.agent must be a mapping or a dataclass, got {type(section).__name__}")


def run_camera(run_config: Any) -> CameraSpec:
    """The camera of the run's simulator (``run_config.sim.camera``), default if absent."""
    sim = getattr(run_config, "sim", None)
    cam = getattr(sim, "camera", None)
    return cam if isinstance(cam, CameraSpec) else CameraSpec()


def build_agent(name: str, run_config: Any = None) -> Agent:
    """Construct the registered agent ``name`` (see the module docstring).

    Raises:
        ConfigError: unknown agent name (the message suggests the nearest), or bad overrides.
    """
    from semnav.agents import make_agent

    return make_agent(name, run_camera(run_config), agent_overrides(run_config))


def check_agent_names(names: list[str]) -> None:
    """Raise ConfigError (with a suggestion) for the first name that is not registered."""
    from semnav.agents import AGENTS
    from semnav.registry import lookup

    for n in names:
        if n not in AGENTS:
            lookup(AGENTS, n, "agent")


__all__ = ["AgentFactory", "agent_overrides", "build_agent", "check_agent_names", "run_camera"]
