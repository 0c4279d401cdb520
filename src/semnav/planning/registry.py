"""Planner registry: a plain table of name -> "module:Class" and a factory that builds its config."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from semnav.config import from_mapping
from semnav.planning.base import Planner
from semnav.registry import lookup

PLANNERS: dict[str, str] = {
    "lsp": "semnav.planning.lsp:LSPPlanner",
    "greedy": "semnav.planning.greedy:GreedyPlanner",
    "nearest": "semnav.planning.nearest:NearestFrontierPlanner",
}


def make_planner(name: str, config_mapping: Mapping[str, Any] | None = None) -> Planner:
    """Build the planner registered as ``name`` with its config from a plain mapping.

    Raises:
        ConfigError: unknown planner name or config key, or an invalid value.

    >>> make_planner("lsp", {"success_cost": 2}).config.success_cost
    2.0
    """
    cls = lookup(PLANNERS, name, "planner")
    config = from_mapping(cls.config_cls, dict(config_mapping or {}), where=f"planner.{name}")
    planner: Planner = cls(config)
    return planner
