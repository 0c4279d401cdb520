"""Agents and their registry: a plain table of name -> "module:attr" factory.

Every factory takes ``(camera, overrides)``: the :class:`~semnav.datatypes.CameraSpec` of the env and a
mapping of config overrides (``--set agent.<key>=...``), and returns an object following
:class:`semnav.interfaces.Agent`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from semnav.datatypes import CameraSpec

AGENTS: dict[str, str] = {
    "semnav": "semnav.agents.semnav:make_semnav",
    "semnav-greedy": "semnav.agents.semnav:make_semnav_greedy",
    "vlfm": "semnav.agents.semnav:make_vlfm",
    "frontier": "semnav.agents.semnav:make_frontier",
    "oracle": "semnav.agents.oracle:make_oracle",
}

DEFAULT_AGENT = "semnav"


def make_agent(name: str, camera: CameraSpec, overrides: Mapping[str, Any] | None = None) -> Any:
    """Build the agent registered as ``name`` (unknown names: ConfigError naming the nearest)."""
    from semnav.registry import lookup

    return lookup(AGENTS, name, "agent")(camera, dict(overrides or {}))
