"""Local navigation on the agent's own map: distance fields to a goal region -> discrete actions.

:data:`CONTROLLERS` is the plain registry of local controllers (name -> ``"module:Class"``); each
class has a frozen ``config_cls`` and ``from_config(config, embodiment)``.
"""

from semnav.navigation.controller import ControllerConfig, NavStatus, PathFollower

CONTROLLERS: dict[str, str] = {
    "fmm": "semnav.navigation.controller:PathFollower",
    "pointnav": "semnav.navigation.pointnav:PointNavController",
}
"""Registered local controllers: ``fmm`` (descends the planner's fast-marching distance field) and
``pointnav`` (VLFM's learned point-goal policy toward a point along that field's path, extra ``pointnav``)."""

__all__ = ["CONTROLLERS", "ControllerConfig", "NavStatus", "PathFollower"]
