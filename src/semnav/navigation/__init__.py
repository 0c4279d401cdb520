"""Local navigation on the agent's own map: distance fields to a goal region -> discrete actions.

The local controllers are registered in :data:`semnav.registry.CONTROLLERS`; each class has a frozen
``config_cls`` and ``from_config(config, embodiment)``.
"""

from semnav.navigation.controller import ControllerConfig, NavStatus, PathFollower

__all__ = ["ControllerConfig", "NavStatus", "PathFollower"]
