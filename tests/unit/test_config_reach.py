"""Every setting of a run can be set: each field of the config tree has a ``--set`` key (issue 25).

The tree is :class:`semnav.eval.run_config.RunConfig` with its sections, every part a
:class:`~semnav.config.Choice` may name and every agent's config under ``agent``. A field with no key of
its own is one derived from another key (:data:`semnav.config.NOT_SETTINGS`, which names that key). The
``*Config`` classes of ``src/semnav`` outside the tree are listed in :data:`OUTSIDE_THE_TREE`, each with
why a run never sets it; a new config class must join the tree or that list.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import typing
from pathlib import Path

import pytest

import semnav
from semnav._compat import type_hints
from semnav.config import NOT_SETTINGS, from_mapping, parse_overrides
from semnav.errors import ConfigError
from semnav.eval.run_config import RunConfig
from semnav.registry import lookup, names, table

SRC = Path(semnav.__file__).parent

OUTSIDE_THE_TREE: dict[str, str] = {
    "OccupancyConfig": "derived from sim: SimConfig.occupancy (grid_resolution, agent_radius, camera_height)",
    "RobotBenchConfig": "the root of `semnav bench robot`'s own keys (--set robot.*, kinematics.*), beside eval's "
                        "RunConfig so that eval's config.json stays as it is; tests/unit/robot/test_robot_config.py "
                        "checks that each of its fields has a key",
    "RobotConfig": "in RobotBenchConfig (--set robot.* of `semnav bench robot`; the ROS node's parameters)",
    "KinematicsConfig": "in RobotBenchConfig (--set kinematics.* of `semnav bench robot`)",
    "GoalFollowerConfig": "in RobotBenchConfig (--set kinematics.goal.* of `semnav bench robot`)",
    "NodeConfig": "the ROS 2 node's settings: --params FILE / --set node.* of `semnav ros2 run`; "
                  "tests/unit/ros2/test_settings.py checks that each of its fields has a key",
    "TopicsConfig": "in NodeConfig (--set node.topics.* of `semnav ros2 run`)",
    "SimBridgeConfig": "`semnav ros2 sim | bench | record`'s --mode and --camera-hz",
}
"""Config classes no run sets, by class name, with the reason."""


def tree_keys() -> tuple[set[str], dict[type, set[str]]]:
    """Every ``--set`` key of the tree (leaves and ``*.name`` of choices), and each class's key prefixes."""
    keys: set[str] = set()
    where_of: dict[type, set[str]] = {}

    def walk(cls: type, where: str) -> None:
        where_of.setdefault(cls, set()).add(where)
        hints = type_hints(cls)
        for f in dataclasses.fields(cls):
            key = f"{where}.{f.name}" if where else f.name
            spec = f.metadata.get("choice")
            tp = hints[f.name]
            if spec is not None:
                keys.add(f"{key}.name")
                for name in table(spec[0]):
                    walk(lookup(spec[0], name).config_cls, key)
            elif dataclasses.is_dataclass(tp) and isinstance(tp, type):
                walk(tp, key)
            elif key not in ("agent", "agents"):
                keys.add(key)

    walk(RunConfig, "")
    for name in names("agent"):
        walk(lookup("agent", name).config_cls, "agent")
    return keys, where_of


def config_classes() -> dict[str, type]:
    """Every ``*Config`` class defined in ``src/semnav``, by ``module:name``."""
    out: dict[str, type] = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        module = ".".join(parts)
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ClassDef) and node.name.endswith("Config"):
                out[f"{module}:{node.name}"] = importlib.import_module(module).__dict__[node.name]
    return out


KEYS, WHERE = tree_keys()


def test_every_field_of_the_tree_has_a_key_or_is_derived() -> None:
    missing = []
    for cls, prefixes in WHERE.items():
        for f in dataclasses.fields(cls):
            for where in prefixes:
                key = f"{where}.{f.name}" if where else f.name
                sub = [k for k in KEYS if k.startswith(key + ".")]
                if key not in KEYS and not sub and key not in NOT_SETTINGS and key not in ("agent", "agents"):
                    missing.append(key)
    assert not missing, missing


def test_every_config_class_is_in_the_tree_or_listed_outside() -> None:
    inside = {c.__name__ for c in WHERE}
    found = {spec.partition(":")[2] for spec in config_classes()} - {"RunConfig"}
    assert found - inside - set(OUTSIDE_THE_TREE) == set()
    assert set(OUTSIDE_THE_TREE) & inside == set()  # the list holds only classes still outside
    assert set(OUTSIDE_THE_TREE) <= found  # and only classes that exist


def test_derived_keys_are_refused_naming_their_owner() -> None:
    assert NOT_SETTINGS and all(k.count(".") == 1 for k in NOT_SETTINGS)
    for key, owner in NOT_SETTINGS.items():
        with pytest.raises(ConfigError, match=rf"^{key} is not a setting"):
            RunConfig.from_overrides(parse_overrides([f"{key}=0.3"]))
        assert any(f" {k}" in owner for k in KEYS), (key, owner)  # it names the key to set instead


def test_the_derived_values_follow_their_owner() -> None:
    cfg = from_mapping(RunConfig, parse_overrides(["sim.agent_radius=0.25"]))
    assert cfg.procedural.agent_radius == cfg.sim.occupancy.agent_radius == cfg.embodiment.agent_radius_m == 0.25
    assert RunConfig().procedural.agent_radius == RunConfig().sim.agent_radius


def test_keys_are_many_and_reach_every_section() -> None:
    assert {k.split(".", 1)[0] for k in KEYS} == {"sim", "sampler", "procedural", "procthor", "semmap", "limits", "agent"}
    assert len(KEYS) > 180
    assert typing.get_origin(type_hints(RunConfig)["agent"]) is dict


def test_the_view_point_test_is_set_from_sim_for_scoring_and_sampling() -> None:
    from tests.houses import two_room_house

    from semnav.sim.env import ObjectNavEnv
    from semnav.sim.episodes import sample_episodes
    from semnav.sim.houses import HouseList

    cfg = from_mapping(RunConfig, parse_overrides(["sim.visibility.max_samples=3", "sim.visibility.tilts_deg=[0.0]",
                                                   "sim.camera_height=0.6", "sim.width=16", "sim.height=12"]))
    assert cfg.sim.visibility.max_samples == 3 and cfg.sim.visibility.tilts_deg == (0.0,)
    house = two_room_house()
    with ObjectNavEnv(HouseList([house]), cfg.sim) as env:
        scene = env.house_task(house.id).scene
    assert scene.config is cfg.sim.visibility and scene.camera_height == 0.6
    # the sampler measures starts to the view points of the same test: a stricter test moves them
    narrow = from_mapping(RunConfig, parse_overrides(["sim.visibility.hfov_deg=2", "sim.visibility.vfov_deg=2",
                                                      "sim.visibility.tilts_deg=[0.0]"])).sim.visibility
    loose = sample_episodes(HouseList([house]), 3, 0)
    strict = sample_episodes(HouseList([house]), 3, 0, visibility=narrow)
    assert [e.geodesic_distance for e in loose] != [e.geodesic_distance for e in strict]
