"""Old ``agent.*`` override spellings, translated to today's keys with a one-line warning.

Until parts were chosen by name, ``agent.scorer`` was a name and each part had a section of its
own (``agent.openai.*``, ``agent.lsp.*``, ``agent.nav.*``, ``agent.goal.*``). Those spellings keep
working for now: :func:`upgrade_overrides` rewrites them (the README lists every renamed key) and
logs one deprecation line per spelling and process. Keys that are no longer the agent's to set
(step, turn, radius: they come from the environment's embodiment) are a
:class:`~semnav.errors.ConfigError` naming the ``sim.*`` key to use instead.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Mapping
from typing import Any

from semnav.errors import ConfigError

log = logging.getLogger(__name__)

SCORER_SECTIONS = ("sim", "openai", "constant", "blip2")
PLANNER_SECTIONS = ("lsp", "greedy", "nearest")
GOAL_POINT_KEYS = ("erode_px", "outlier_m", "nearest_quantile")
FROM_EMBODIMENT = {
    "nav.turn_deg": "sim.turn_deg",
    "nav.forward_step": "sim.forward_step",
    "map.obstacles.agent_radius_m": "sim.agent_radius",
}
REMOVED = {
    "nav.coarse_factor": "the follower descends the planner's field: set agent.grid_cell_m",
    "nav.crop_margin_m": "the navigation grid is cropped by the agent",
    "geodesic.symmetrize": "distances are always symmetrised",
}

RENAMED: tuple[tuple[str, str], ...] = (
    ("agent.scorer=NAME", "agent.scorer.name=NAME"),
    ("agent.sim.* / agent.openai.* / agent.constant.* / agent.blip2.*", "agent.scorer.*"),
    ("agent.planner=NAME", "agent.planner.name=NAME"),
    ("agent.lsp.* / agent.greedy.* / agent.nearest.*", "agent.planner.*"),
    ("agent.nav.*", "agent.controller.*"),
    ("agent.goal.erode_px / outlier_m / nearest_quantile", "agent.goal_point.*"),
    ("agent.goal.* (tracking)", "agent.tracker.*"),
    ("agent.geodesic.coarse_cell_m", "agent.grid_cell_m"),
    ("agent.nav.turn_deg / agent.nav.forward_step", "sim.turn_deg / sim.forward_step (the embodiment)"),
    ("agent.map.obstacles.agent_radius_m", "sim.agent_radius (the embodiment)"),
)
"""(old, new) spellings, for the README table and messages."""

_warned: set[str] = set()


def _warn(old: str, new: str) -> None:
    if old not in _warned:
        _warned.add(old)
        log.warning("deprecated override agent.%s: use %s", old, new)


def _section_name(over: Mapping[str, Any], base: Mapping[str, Any], key: str, default: str) -> str:
    for src in (over, base):
        v = src.get(key)
        if isinstance(v, Mapping) and "name" in v:
            return str(v["name"])
    return default


def _move(over: dict[str, Any], old: str, new_key: str, effective: str, target_name: str) -> None:
    """Move section ``over[old]`` into ``over[new_key]`` if the agent's part is ``old``; else warn and drop."""
    section = over.pop(old)
    if not isinstance(section, Mapping):
        raise ConfigError(f"agent.{old}: expected a mapping of {old} settings, got {section!r}")
    if effective != target_name:
        _warn(f"{old}.*", f"agent.{new_key}.* (ignored: this agent's {new_key} is {effective!r})")
        return
    _warn(f"{old}.*", f"agent.{new_key}.*")
    dest = over.setdefault(new_key, {})
    if not isinstance(dest, dict):
        dest = over[new_key] = {"name": dest}
    for k, v in section.items():
        dest.setdefault(k, v)


def upgrade_overrides(overrides: Mapping[str, Any], base: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Today's spelling of a nested ``agent.*`` override mapping (a new dict; input unchanged).

    Args:
        overrides: nested overrides as given by the user.
        base: the variant's own overrides (to know which scorer and planner the agent uses).

    Raises:
        ConfigError: a key that now belongs to the environment, or one that was removed.

    >>> upgrade_overrides({"scorer": "openai", "openai": {"model": "m"}})
    {'scorer': {'name': 'openai', 'model': 'm'}}
    """
    over: dict[str, Any] = copy.deepcopy(dict(overrides))
    base = base or {}
    nav = over.get("nav")
    for dotted, sim_key in FROM_EMBODIMENT.items():
        node: Any = over
        for part in dotted.split("."):
            node = node.get(part) if isinstance(node, Mapping) else None
        if node is not None:
            raise ConfigError(f"agent.{dotted} is not the agent's to set: the environment's embodiment gives it "
                              f"(use --set {sim_key}=...)")
    for dotted, why in REMOVED.items():
        a, b = dotted.split(".")
        if isinstance(over.get(a), Mapping) and b in over[a]:
            raise ConfigError(f"agent.{dotted} was removed: {why}")
    for name in ("scorer", "planner"):
        if isinstance(over.get(name), str):
            _warn(f"{name}=NAME", f"agent.{name}.name=NAME")
            over[name] = {"name": over[name]}
    scorer = _section_name(over, base, "scorer", "sim")
    for sec in SCORER_SECTIONS:
        if sec in over:
            _move(over, sec, "scorer", scorer, sec)
    planner = _section_name(over, base, "planner", "lsp")
    for sec in PLANNER_SECTIONS:
        if sec in over:
            _move(over, sec, "planner", planner, sec)
    if nav is not None:
        over.pop("nav")
        _warn("nav.*", "agent.controller.*")
        ctrl = over.setdefault("controller", {})
        for k, v in dict(nav).items():
            ctrl.setdefault(k, v)
    goal = over.pop("goal", None)
    if goal is not None:
        if not isinstance(goal, Mapping):
            raise ConfigError(f"agent.goal: expected a mapping, got {goal!r}")
        _warn("goal.*", "agent.goal_point.* (extraction) and agent.tracker.* (tracking)")
        for k, v in goal.items():
            over.setdefault("goal_point" if k in GOAL_POINT_KEYS else "tracker", {}).setdefault(k, v)
    geo = over.pop("geodesic", None)
    if geo is not None:
        if not isinstance(geo, Mapping):
            raise ConfigError(f"agent.geodesic: expected a mapping, got {geo!r}")
        _warn("geodesic.coarse_cell_m", "agent.grid_cell_m")
        for k, v in geo.items():
            if k != "coarse_cell_m":
                raise ConfigError(f"unknown config key 'agent.geodesic.{k}'")
            over.setdefault("grid_cell_m", v)
    return over


__all__ = ["RENAMED", "upgrade_overrides"]
