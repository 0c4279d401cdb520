"""Agents and their registry: a plain table of name -> "module:attr" factory.

Every factory takes ``(embodiment, overrides)``: the :class:`~semnav.datatypes.Embodiment` of the
env (camera, step, turn, radius) and a nested mapping of config overrides (``--set agent.<key>=...``),
and returns an object following :class:`semnav.interfaces.Agent`. :data:`AGENT_CONFIGS` names the
config class of each, so a run can tell which ``agent.*`` keys an agent accepts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from semnav.datatypes import Embodiment

AGENTS: dict[str, str] = {
    "semnav": "semnav.agents.semnav:make_semnav",
    "semnav-paper": "semnav.agents.semnav:make_semnav_paper",
    "semnav-authors": "semnav.agents.semnav:make_semnav_authors",
    "semnav-greedy": "semnav.agents.semnav:make_semnav_greedy",
    "vlfm": "semnav.agents.semnav:make_vlfm",
    "frontier": "semnav.agents.semnav:make_frontier",
    "oracle": "semnav.agents.oracle:make_oracle",
}

AGENT_CONFIGS: dict[str, str] = {
    "semnav": "semnav.agents.semnav:SemNavConfig",
    "semnav-paper": "semnav.agents.semnav:SemNavConfig",
    "semnav-authors": "semnav.agents.semnav:SemNavConfig",
    "semnav-greedy": "semnav.agents.semnav:SemNavConfig",
    "vlfm": "semnav.agents.semnav:SemNavConfig",
    "frontier": "semnav.agents.semnav:SemNavConfig",
    "oracle": "semnav.agents.oracle:OracleConfig",
}
"""The config class of each registered agent (its top-level fields are the ``agent.*`` keys it takes)."""

DEFAULT_AGENT = "semnav"


def make_agent(name: str, embodiment: Embodiment | None = None, overrides: Mapping[str, Any] | None = None) -> Any:
    """Build the agent registered as ``name`` (unknown names: ConfigError naming the nearest).

    Args:
        name: a key of :data:`AGENTS`.
        embodiment: the env's robot; default :class:`~semnav.datatypes.Embodiment` (habitat ObjectNav).
        overrides: nested config overrides.
    """
    from semnav.registry import lookup

    if embodiment is not None and not isinstance(embodiment, Embodiment):
        raise TypeError(f"make_agent needs an Embodiment (env.embodiment), got {type(embodiment).__name__}")
    return lookup(AGENTS, name, "agent")(embodiment or Embodiment(), dict(overrides or {}))


def agent_keys(name: str) -> frozenset[str]:
    """The top-level ``agent.*`` keys agent ``name`` accepts (old spellings included for SemNav)."""
    import dataclasses

    from semnav.registry import load_attr, lookup

    lookup(AGENTS, name, "agent")
    cls = load_attr(AGENT_CONFIGS[name])
    keys = {f.name for f in dataclasses.fields(cls)}
    if AGENT_CONFIGS[name].endswith(":SemNavConfig"):
        from semnav.agents.legacy import PLANNER_SECTIONS, SCORER_SECTIONS

        keys |= {*SCORER_SECTIONS, *PLANNER_SECTIONS, "nav", "goal", "geodesic"}
    return frozenset(keys)
