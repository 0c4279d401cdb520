"""Agents and their table (the ``agent`` kind of :mod:`semnav.registry`).

:data:`AGENTS` is generated: every SemNav variant of :data:`~semnav.agents.variants.VARIANTS` is the
class :class:`~semnav.agents.semnav.SemNavAgent` with that variant's overrides as its base, plus the
``oracle``. Every agent class has a ``config_cls`` (its top-level fields are the ``agent.*`` keys it
takes) and ``from_config(config, embodiment, name)``, so an agent is built like every part
(:func:`semnav.registry.build`) from a config made of its variant's overrides and the run's
(:func:`agent_config`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from semnav.agents.variants import VARIANTS
from semnav.datatypes import Embodiment

if TYPE_CHECKING:
    from semnav.interfaces import Agent

SEMNAV_AGENT = "semnav.agents.semnav:SemNavAgent"
"""The class of every variant of :data:`~semnav.agents.variants.VARIANTS`."""

AGENTS: dict[str, str] = {**dict.fromkeys(VARIANTS, SEMNAV_AGENT), "oracle": "semnav.agents.oracle:OracleAgent"}
"""Registered agents: name -> ``"module:Class"`` (imported when built)."""

DEFAULT_AGENT = "semnav"


def agent_config(name: str, overrides: Mapping[str, Any] | None = None) -> Any:
    """The config of agent ``name``: its variant's overrides, then ``overrides``, over its config class's defaults.

    Old override spellings of SemNav (``scorer=openai``, ``openai.*``, ``nav.*``, ...) are translated
    with a one-line deprecation warning (see :mod:`semnav.agents.legacy`).

    Raises:
        ConfigError: an unknown agent (naming the nearest), key or value.
    """
    from semnav.config import from_mapping, merge
    from semnav.registry import lookup

    cls = lookup("agent", name)
    over = dict(overrides or {})
    base = VARIANTS.get(name, {})
    if name in VARIANTS:
        from semnav.agents.legacy import upgrade_overrides

        over = upgrade_overrides(over, base)
    return from_mapping(cls.config_cls, merge(base, over), "agent")


def make_agent(name: str, embodiment: Embodiment | None = None, overrides: Mapping[str, Any] | None = None,
               label: str | None = None) -> Agent:
    """Build the agent registered as ``name`` (unknown names: ConfigError naming the nearest).

    Args:
        name: a key of :data:`AGENTS`.
        embodiment: the env's robot; default :class:`~semnav.datatypes.Embodiment` (habitat ObjectNav).
        overrides: nested config overrides.
        label: the agent's name in records (default ``name``).
    """
    from semnav.config import Choice
    from semnav.registry import build

    if embodiment is not None and not isinstance(embodiment, Embodiment):
        raise TypeError(f"make_agent needs an Embodiment (env.embodiment), got {type(embodiment).__name__}")
    return build("agent", Choice(name, agent_config(name, overrides)), embodiment or Embodiment(), label or name)


def agent_keys(name: str) -> frozenset[str]:
    """The top-level ``agent.*`` keys agent ``name`` accepts (old spellings included for SemNav)."""
    import dataclasses

    from semnav.registry import lookup

    keys = {f.name for f in dataclasses.fields(lookup("agent", name).config_cls)}
    if AGENTS[name] == SEMNAV_AGENT:
        from semnav.agents.legacy import PLANNER_SECTIONS, SCORER_SECTIONS

        keys |= {*SCORER_SECTIONS, *PLANNER_SECTIONS, "nav", "goal", "geodesic"}
    return frozenset(keys)
