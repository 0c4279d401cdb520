"""The one registry of parts and agents: per kind, a plain table of name -> ``"module:attr"``.

A table entry *is* the registration: a part is registered by adding its name and the
``"module:Class"`` of its class to the table of its kind below (the class is imported only when
that name is used, so importing this module, ``import semnav`` and ``semnav --help`` import no
optional dependency). Every registered class has

* ``config_cls``: its frozen config dataclass (its fields are the ``--set`` keys under the part's
  section, e.g. ``agent.scorer.noise_sigma``), and
* ``from_config(config, *context)``: the one way it is built (context: the
  :class:`~semnav.datatypes.Embodiment` for controllers and agents, nothing for the others).

Kinds: ``scorer``, ``planner``, ``detector``, ``goal_point``, ``verifier``, ``controller`` (parts of
an agent, chosen by ``agent.<part>.name=...``, see :class:`semnav.config.Choice`) and ``agent``
(``--agent NAME``; that table is :data:`semnav.agents.AGENTS`, generated from the variants and
resolved by name like any entry here).

>>> build("scorer", choose("scorer", {"name": "constant", "value": 0.25})).score(
...     __import__("numpy").zeros((1, 1, 3), "uint8"), "bed")
0.25
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal, Protocol, cast, overload

from semnav.errors import ConfigError

if TYPE_CHECKING:
    from semnav.config import Choice
    from semnav.interfaces import Agent, Detector, FrontierScorer, Planner

Kind = Literal["scorer", "planner", "detector", "goal_point", "verifier", "controller", "agent"]
"""The kinds of registered things."""

SCORERS: dict[str, str] = {
    "sim": "semnav.scoring.sim_semantic:SimSemanticScorer",
    "openai": "semnav.scoring.openai_vlm:OpenAIVLMScorer",
    "blip2": "semnav.scoring.blip2_itm:Blip2ITMScorer",
    "constant": "semnav.scoring.constant:ConstantScorer",
    "learned": "semnav.scoring.learned:LearnedScorer",
}
"""Frontier scorers; ``"sim"`` is the default on the embedded simulator; ``learned`` scores from pixels
(the shipped network, extra ``learned``)."""

PLANNERS: dict[str, str] = {
    "lsp": "semnav.planning.lsp:LSPPlanner",
    "greedy": "semnav.planning.ranked:GreedyPlanner",
    "nearest": "semnav.planning.ranked:NearestFrontierPlanner",
}
"""Frontier planners: ``lsp`` (SemNav), ``greedy`` (SemNav-Greedy, VLFM), ``nearest`` (classical)."""

DETECTORS: dict[str, str] = {
    "ground_truth": "semnav.perception.oracle:GroundTruthDetector",
    "ultralytics": "semnav.perception.ultralytics:UltralyticsDetector",
    "learned": "semnav.perception.learned:LearnedDetector",
}
"""Detectors: ``ground_truth`` (simulator labels), ``ultralytics`` (YOLO + SAM, extra ``detect``) and
``learned`` (the shipped segmentation network from pixels, extra ``learned``)."""

GOAL_POINTS: dict[str, str] = {
    "closest": "semnav.perception.goal_point:ClosestPointExtractor",
}
"""Goal-point extractors: ``closest`` (the object point nearest the agent, from mask + depth)."""

VERIFIERS: dict[str, str] = {
    "none": "semnav.perception.verify:NoVerifier",
    "sim": "semnav.perception.verify:SimVerifier",
    "openai": "semnav.perception.verify:OpenAIVerifier",
}
"""Detection verifiers (:mod:`semnav.perception.verify`): ``none``, ``sim`` (the simulator's stand-in)
and ``openai`` (a yes/no question to an OpenAI-compatible VLM, extra ``vlm``)."""

CONTROLLERS: dict[str, str] = {
    "fmm": "semnav.navigation.controller:PathFollower",
    "pointnav": "semnav.navigation.pointnav:PointNavController",
}
"""Local controllers: ``fmm`` (descends the planner's fast-marching distance field) and ``pointnav``
(VLFM's learned point-goal policy toward a point along that field's path, extra ``pointnav``)."""

AGENTS_TABLE = "semnav.agents:AGENTS"
"""Where the agent table lives (generated there from the variants; loaded by name, not imported here)."""

PART_TABLES: dict[Kind, dict[str, str]] = {
    "scorer": SCORERS,
    "planner": PLANNERS,
    "detector": DETECTORS,
    "goal_point": GOAL_POINTS,
    "verifier": VERIFIERS,
    "controller": CONTROLLERS,
}
"""The table of each kind of part (agents: :data:`AGENTS_TABLE`)."""

WHAT: dict[Kind, str] = {
    "scorer": "scorer", "planner": "planner", "detector": "detector", "goal_point": "goal point extractor",
    "verifier": "verifier", "controller": "controller", "agent": "agent",
}
"""How messages name each kind."""


class PartClass(Protocol):
    """What every registered class is: a frozen config class and the one constructor from it."""

    config_cls: type
    """The frozen dataclass of its settings."""

    def from_config(self, config: Any, *context: Any) -> Any:
        """Build the part (a classmethod of the registered class) from its config and context."""
        ...


def load_attr(spec: str) -> Any:
    """Import ``"package.module:attr"`` and return the attribute."""
    module, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module), attr)


def check_name(table: Mapping[str, Any], name: str, what: str) -> None:
    """Raise a ConfigError that suggests the nearest name when ``name`` is not in ``table``."""
    if name not in table:
        close = difflib.get_close_matches(name, list(table), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown {what} {name!r}{hint} (known: {', '.join(sorted(table))})")


def table(kind: Kind) -> Mapping[str, str]:
    """The name -> ``"module:attr"`` table of ``kind``."""
    if kind == "agent":
        return cast("Mapping[str, str]", load_attr(AGENTS_TABLE))
    return PART_TABLES[kind]


def names(kind: Kind) -> list[str]:
    """The registered names of ``kind``, sorted."""
    return sorted(table(kind))


def lookup(kind: Kind, name: str) -> PartClass:
    """The class registered as ``name`` of ``kind`` (imports its module only).

    Raises:
        ConfigError: an unregistered name (the message suggests the nearest one).
    """
    tab = table(kind)
    check_name(tab, name, WHAT[kind])
    return cast(PartClass, load_attr(tab[name]))


def choose(kind: Kind, value: Any, where: str | None = None, default: str | None = None) -> Choice:
    """A :class:`~semnav.config.Choice` of ``kind`` from ``{"name": NAME, **fields}`` (or a bare name).

    Args:
        kind: what is chosen.
        value: a mapping of the name and the part's config fields, a name, or a Choice (returned as is).
        where: the dotted key of the section, for messages (default: the kind).
        default: the name when ``value`` has none.

    Raises:
        ConfigError: unknown name (naming the nearest), unknown field or bad value.
    """
    from semnav.config import Choice, from_mapping

    where = where or WHAT[kind]
    if isinstance(value, Choice):
        return value
    if isinstance(value, str):
        value = {"name": value}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected a name or a mapping with 'name', got {value!r}")
    data = dict(value)
    name = data.pop("name", default)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}: needs a 'name' (a registered {WHAT[kind]})")
    try:
        cls = lookup(kind, name)
    except ConfigError as e:  # an unknown name: say which key holds it
        raise ConfigError(f"{where}: {e}") from None
    return Choice(name, from_mapping(cls.config_cls, data, where))


def choice_field(kind: Kind, default: str) -> Any:
    """A dataclass field holding a :class:`~semnav.config.Choice` of ``kind``, ``default`` when not given.

    :func:`semnav.config.from_mapping` builds it with :func:`choose` (the field's ``"choose"`` metadata), so
    ``{"name": NAME, **fields}`` in a mapping or ``--set agent.<field>.name=NAME`` picks the part; the
    metadata ``"choice"`` is ``(kind, default)``.
    """
    return dataclasses.field(default_factory=lambda: choose(kind, {"name": default}),
                             metadata={"choice": (kind, default),
                                       "choose": lambda value, where: choose(kind, value, where, default)})


@overload
def build(kind: Literal["scorer"], choice: Choice, *context: Any) -> FrontierScorer: ...
@overload
def build(kind: Literal["planner"], choice: Choice, *context: Any) -> Planner: ...
@overload
def build(kind: Literal["detector"], choice: Choice, *context: Any) -> Detector: ...
@overload
def build(kind: Literal["agent"], choice: Choice, *context: Any) -> Agent: ...
@overload
def build(kind: Kind, choice: Choice, *context: Any) -> Any: ...
def build(kind: Kind, choice: Choice, *context: Any) -> Any:
    """Build the chosen part: ``lookup(kind, choice.name).from_config(choice.config, *context)``.

    Args:
        kind: what is built.
        choice: the registered name and its config (:func:`choose`).
        context: what the kind is built with besides its config (controllers, agents: the Embodiment).
    """
    return lookup(kind, choice.name).from_config(choice.config, *context)


def label_free_overrides(agent: Any) -> dict[str, dict[str, str]]:
    """The ``agent.*`` overrides that swap each part of ``agent`` reading simulator labels for one that does not.

    For every kind of :data:`PART_TABLES` whose part on ``agent`` (its attribute of that name: ``scorer``,
    ``detector``, ``verifier``, ...) declares ``needs_labels``, the first part registered for that kind
    whose class does not: derived from the tables, so a suggestion built from it never names a part that is
    not registered. Empty when no part of ``agent`` reads labels (an agent such as the oracle, which reads
    simulator truth itself, has none to swap).

    >>> class A: pass
    >>> label_free_overrides(A())
    {}
    """
    out: dict[str, dict[str, str]] = {}
    for kind, tab in PART_TABLES.items():
        if not getattr(getattr(agent, kind, None), "needs_labels", False):
            continue
        free = [name for name in tab if not getattr(lookup(kind, name), "needs_labels", False)]
        if free:
            out[kind] = {"name": free[0]}
    return out


def make(kind: Kind, name: str, mapping: Mapping[str, Any] | None = None, *context: Any) -> Any:
    """:func:`build` of :func:`choose`: the part ``name`` of ``kind`` with its config from a plain mapping.

    >>> make("planner", "lsp", {"success_cost": 2}).config.success_cost
    2.0
    """
    return build(kind, choose(kind, {**dict(mapping or {}), "name": name}, f"{kind}.{name}"), *context)


__all__ = ["CONTROLLERS", "DETECTORS", "GOAL_POINTS", "Kind", "PLANNERS", "PartClass", "SCORERS", "VERIFIERS",
           "build", "check_name", "choice_field", "choose", "label_free_overrides", "load_attr", "lookup", "make", "names",
           "table"]
