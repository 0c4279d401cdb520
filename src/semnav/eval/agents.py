"""Agents of an evaluation: labels, each a registered variant with its own overrides.

An evaluation runs a list of *labels*. Each label names a registered agent (its *variant*) and
that label's own overrides; results, resume and the paired comparisons key on the label. Labels
come from ``--agent`` specs (:meth:`AgentSpec.parse`) or an agents file (:func:`load_agents_file`)
and are kept in the run config's ``agents`` section, so ``config.json`` records them and a resume
with other overrides for a label is refused.

Overrides of a label = the run's global ``--set agent.*`` keys that this agent accepts (a key is
applied to every agent whose config has it; a key no agent of the run has is an error naming the
nearest), then the label's own overrides on top.

:func:`build_agent` builds a label with the run's :class:`~semnav.datatypes.Embodiment`
(``run_config.sim.embodiment``). An evaluation may pass any other picklable
``(label, run_config) -> Agent`` callable instead (e.g. tests with special agents).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semnav.config import merge, parse_overrides, read_config_file, suggest
from semnav.datatypes import Embodiment
from semnav.errors import ConfigError
from semnav.eval.run_config import RunConfig
from semnav.interfaces import Agent

AgentFactory = Callable[[str, RunConfig], Agent]
"""``(agent label, run config) -> Agent``; must be picklable (a module-level function) for workers."""

_LABEL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")
_SPLIT = re.compile(r",(?=\s*[A-Za-z_][\w.]*\s*=)")


@dataclass(frozen=True)
class AgentSpec:
    """One agent of a run.

    Attributes:
        label: the name in records, tables and comparisons (letters, digits, ``_ . + -``).
        variant: a registered agent (:data:`semnav.agents.AGENTS`).
        overrides: nested ``agent.*`` overrides of this label only.
    """

    label: str
    variant: str
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not _LABEL.match(self.label):
            raise ConfigError(f"agent label {self.label!r}: use letters, digits and _ . + - (starting with a letter "
                              "or digit)")

    @staticmethod
    def parse(text: str) -> AgentSpec:
        """``VARIANT[@LABEL][:KEY=VALUE[,KEY=VALUE...]]``, keys relative to ``agent.``.

        >>> AgentSpec.parse("semnav@noisy:scorer.noise_sigma=0.2,planner.name=greedy")
        AgentSpec(label='noisy', variant='semnav', overrides={'scorer': {'noise_sigma': 0.2}, 'planner': {'name': 'greedy'}})
        >>> AgentSpec.parse("oracle").label
        'oracle'
        """
        head, sep, rest = text.partition(":")
        variant, at, label = head.strip().partition("@")
        variant, label = variant.strip(), label.strip()
        if not variant or (at and not label):
            raise ConfigError(f"--agent {text!r}: expected VARIANT[@LABEL][:KEY=VALUE,...]")
        over: dict[str, Any] = {}
        if sep:
            items = [s.strip() for s in _SPLIT.split(rest) if s.strip()]
            if not items:
                raise ConfigError(f"--agent {text!r}: nothing after ':'")
            items = [s[len("agent."):] if s.startswith("agent.") else s for s in items]
            over = parse_overrides(items)
            if not label:
                raise ConfigError(f"--agent {text!r}: an agent with its own overrides needs a label "
                                  f"({variant}@LABEL:...), so that results can tell it apart")
        return AgentSpec(label or variant, variant, over)

    def as_dict(self) -> dict[str, Any]:
        """The form kept in the run config (``agents.<label>``)."""
        return {"variant": self.variant, "set": dict(self.overrides)}


def _nest(m: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted keys -> nested dicts, recursively (``{"a.b": 1}`` -> ``{"a": {"b": 1}}``)."""
    out: dict[str, Any] = {}
    for k, v in m.items():
        parts = str(k).split(".")
        if not all(parts):
            raise ConfigError(f"override key {k!r} has an empty part")
        node: Any = _nest(v) if isinstance(v, Mapping) else v
        for part in reversed(parts):
            node = {part: node}
        out = merge(out, node)
    return out


def load_agents_file(path: str | Path) -> list[AgentSpec]:
    """Agents from a YAML file: one entry per label, ``variant`` (default: the label) and ``set``.

    ``set`` holds overrides relative to ``agent.``, nested or dotted::

        semnav: {}
        noisy:
          variant: semnav
          set: {scorer.noise_sigma: 0.2}

    Raises:
        ConfigError: unreadable file, bad structure, unknown entry key.
    """
    p = Path(path)
    data = read_config_file(p, "agents file")
    if not isinstance(data, Mapping) or not data:
        raise ConfigError(f"{p}: expected a mapping of label -> {{variant, set}}")
    out = []
    for label, entry in data.items():
        entry = {} if entry is None else entry
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{p}: entry {label!r} must be a mapping with 'variant' and/or 'set'")
        bad = set(entry) - {"variant", "set"}
        if bad:
            raise ConfigError(f"{p}: entry {label!r} has unknown key(s) {sorted(bad)}; expected 'variant' and 'set'")
        sets = entry.get("set") or {}
        if not isinstance(sets, Mapping):
            raise ConfigError(f"{p}: entry {label!r}: 'set' must be a mapping")
        sets = {str(k)[len("agent."):] if str(k).startswith("agent.") else str(k): v for k, v in sets.items()}
        over = _nest(sets)
        out.append(AgentSpec(str(label), str(entry.get("variant") or label), over))
    return out


def resolve_specs(specs: Sequence[AgentSpec], global_overrides: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The run config's ``agents`` section, checked: names exist, labels unique, every global key used.

    Raises:
        ConfigError: an unknown variant (naming the nearest), a repeated label, or a global
            ``agent.*`` key that no agent of the run accepts.
    """
    from semnav.agents import AGENTS
    from semnav.registry import WHAT, check_name

    out: dict[str, dict[str, Any]] = {}
    for s in specs:
        check_name(AGENTS, s.variant, WHAT["agent"])
        if s.label in out:
            raise ConfigError(f"agent label {s.label!r} is given twice")
        out[s.label] = s.as_dict()
    check_global_keys([s.variant for s in specs], global_overrides)
    return out


def check_global_keys(variants: Sequence[str], global_overrides: Mapping[str, Any]) -> None:
    """Raise ConfigError (naming the nearest) for a global ``agent.*`` key none of ``variants`` accepts."""
    from semnav.agents import agent_keys

    accepted: set[str] = set()
    for v in variants:
        accepted |= agent_keys(v)
    for key in global_overrides:
        if key not in accepted:
            raise ConfigError(f"unknown config key 'agent.{key}'{suggest(str(key), sorted(accepted))} "
                              "(no agent of this run takes it)")


def agent_overrides(run_config: RunConfig | None) -> dict[str, Any]:
    """The global ``agent`` section of a run config as a plain dict (empty without a run config)."""
    return dict(run_config.agent) if run_config is not None else {}


def run_embodiment(run_config: RunConfig | None) -> Embodiment:
    """The robot of the run's simulator (``run_config.sim.embodiment``; the default without a run config)."""
    return run_config.embodiment if run_config is not None else Embodiment()


def label_overrides(label: str, run_config: RunConfig | None) -> tuple[str, dict[str, Any]]:
    """(variant, merged overrides) of ``label`` in the run (see the module docstring)."""
    from semnav.agents import agent_keys

    specs = run_config.agents if run_config is not None else {}
    entry = specs.get(label)
    variant = str(entry.get("variant", label)) if entry else label
    own = dict(entry.get("set") or {}) if entry else {}
    glob = agent_overrides(run_config)
    if glob and specs:  # a run of several agents: each takes the global keys it has
        check_global_keys([str(e.get("variant")) for e in specs.values()], glob)
        keys = agent_keys(variant)
        glob = {k: v for k, v in glob.items() if k in keys}
    return variant, merge(glob, own)


def build_agent(label: str, run_config: RunConfig | None = None) -> Agent:
    """Construct the agent of ``label`` (see the module docstring).

    Raises:
        ConfigError: unknown agent name (the message suggests the nearest), or bad overrides.
    """
    from semnav.agents import make_agent

    variant, over = label_overrides(label, run_config)
    return make_agent(variant, run_embodiment(run_config), over, label)


def check_agent_names(names: list[str]) -> None:
    """Raise ConfigError (with a suggestion) for the first name that is not registered."""
    from semnav.agents import AGENTS
    from semnav.registry import WHAT, check_name

    for n in names:
        check_name(AGENTS, n, WHAT["agent"])


__all__ = ["AgentFactory", "AgentSpec", "agent_overrides", "build_agent", "check_agent_names", "check_global_keys",
           "label_overrides", "load_agents_file", "resolve_specs", "run_embodiment"]
