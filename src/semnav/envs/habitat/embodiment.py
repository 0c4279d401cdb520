"""The robot of a habitat config, as semnav's :class:`~semnav.sim.env.SimConfig` and Embodiment.

Imports no habitat: a habitat ``DictConfig`` (the whole config or its ``habitat`` node) is read by key,
so plain nested dicts work too (tests, robots that keep their settings in YAML). Nothing is assumed:
step, turn, camera size, field of view, camera height, depth range, radius and step limit all come
from the config, and a config our mapping cannot serve (an RGB and a depth camera that differ, a
tilted camera, unnormalised depth) is refused with the key that is wrong.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from semnav.errors import ConfigError
from semnav.sim.env import SimConfig

ACTION_TYPES: dict[str, str] = {
    "StopAction": "STOP",
    "MoveForwardAction": "MOVE_FORWARD",
    "TurnLeftAction": "TURN_LEFT",
    "TurnRightAction": "TURN_RIGHT",
}
"""habitat task action types -> our :class:`~semnav.datatypes.Action` names."""


def _get(node: Any, key: str, default: Any = ...) -> Any:
    """``node[key]`` of a config node (an omegaconf ``DictConfig`` or a dict: both are Mappings)."""
    try:
        if isinstance(node, Mapping) and key in node:
            return node[key]
    except Exception:  # noqa: BLE001 - DictConfig missing values
        pass
    if default is ...:
        raise ConfigError(f"habitat config has no '{key}'")
    return default


def habitat_node(config: Any) -> Any:
    """The ``habitat`` node of a config (the config itself when it is that node)."""
    return _get(config, "habitat", config)


def gpu_device_id(config: Any) -> Any:
    """``habitat.simulator.habitat_sim_v0.gpu_device_id`` of a config, ``"?"`` where it has none."""
    sim = _get(habitat_node(config), "simulator", None)
    return _get(_get(sim, "habitat_sim_v0", None), "gpu_device_id", "?")


def main_agent(sim: Any) -> Any:
    """The simulator's first agent node (``agents_order[0]``, else the only one)."""
    agents = _get(sim, "agents")
    order = list(_get(sim, "agents_order", None) or list(agents.keys()))
    if not order:
        raise ConfigError("habitat.simulator.agents is empty")
    return agents[order[0]]


def _sensor(agent: Any, kind: str) -> tuple[str, Any]:
    sensors = _get(agent, "sim_sensors")
    found = [(k, s) for k, s in sensors.items() if kind in str(_get(s, "type", k)).lower() or kind in k.lower()]
    if not found:
        raise ConfigError(f"habitat.simulator.agents.main_agent.sim_sensors has no {kind} sensor (ObjectNav needs RGB-D)")
    return found[0]


def sim_config_from_habitat(config: Any, base: SimConfig | None = None) -> SimConfig:
    """The :class:`SimConfig` (embodiment and camera) a habitat config describes.

    Args:
        config: a habitat config (``habitat.get_config(...)``) or its ``habitat`` node.
        base: where the fields habitat has no word for come from (grid resolution, success distance).

    Raises:
        ConfigError: a key that is missing or a setting our mapping cannot serve, named by its path.
    """
    h = habitat_node(config)
    sim = _get(h, "simulator")
    agent = main_agent(sim)
    rgb_key, rgb = _sensor(agent, "rgb")
    depth_key, depth = _sensor(agent, "depth")
    path = "habitat.simulator.agents.main_agent.sim_sensors"
    for key in ("width", "height", "hfov"):
        if float(_get(rgb, key)) != float(_get(depth, key)):
            raise ConfigError(f"{path}.{rgb_key}.{key}={_get(rgb, key)} differs from {depth_key}.{key}="
                              f"{_get(depth, key)}: semnav maps depth onto the RGB image pixel for pixel")
    pos_rgb = [float(v) for v in _get(rgb, "position", [0.0, 0.88, 0.0])]
    pos_depth = [float(v) for v in _get(depth, "position", pos_rgb)]
    if pos_rgb != pos_depth:
        raise ConfigError(f"{path}.{rgb_key}.position {pos_rgb} differs from {depth_key}.position {pos_depth}")
    for key, s in ((rgb_key, rgb), (depth_key, depth)):
        orient = [float(v) for v in _get(s, "orientation", [0.0, 0.0, 0.0])]
        if any(abs(v) > 1e-9 for v in orient):
            raise ConfigError(f"{path}.{key}.orientation={orient}: semnav's mapping needs a level camera (pitch 0)")
    if not bool(_get(depth, "normalize_depth", True)):
        raise ConfigError(f"{path}.{depth_key}.normalize_depth=False: semnav reads habitat's normalised depth "
                          "(set it to True)")
    base = base or SimConfig()
    try:
        return SimConfig(
            width=int(_get(rgb, "width")),
            height=int(_get(rgb, "height")),
            hfov_deg=float(_get(rgb, "hfov")),
            camera_height=pos_rgb[1],
            min_depth=float(_get(depth, "min_depth", 0.0)),
            max_depth=float(_get(depth, "max_depth", 10.0)),
            forward_step=float(_get(sim, "forward_step_size", 0.25)),
            turn_deg=float(_get(sim, "turn_angle", 10)),
            agent_radius=float(_get(agent, "radius", 0.1)),
            max_steps=int(_get(_get(h, "environment", {}), "max_episode_steps", 500) or 500),
            success_distance=base.success_distance,
            grid_resolution=base.grid_resolution,
        )
    except ValueError as e:
        raise ConfigError(f"habitat config: {e}") from None


def action_names(config: Any) -> dict[str, str]:
    """Our action name (``STOP``, ``MOVE_FORWARD``, ...) -> the habitat task action name, by action type.

    Raises:
        ConfigError: the task lacks one of the four ObjectNav actions.
    """
    actions = _get(_get(habitat_node(config), "task"), "actions")
    out: dict[str, str] = {}
    for name, a in actions.items():
        ours = ACTION_TYPES.get(str(_get(a, "type", "")))
        if ours is not None and ours not in out:
            out[ours] = str(name)
    missing = sorted(set(ACTION_TYPES.values()) - set(out))
    if missing:
        raise ConfigError(f"habitat.task.actions lacks {missing} (ObjectNav needs stop, move_forward, turn_left, "
                          "turn_right)")
    return out


__all__ = ["ACTION_TYPES", "action_names", "gpu_device_id", "habitat_node", "main_agent", "sim_config_from_habitat"]
