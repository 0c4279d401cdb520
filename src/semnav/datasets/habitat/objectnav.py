"""Episodes of our worlds as a habitat ObjectNav-v1 dataset, and habitat episodes as our EpisodeSpecs.

Imports no habitat: the files are plain JSON that habitat-lab's ``ObjectNavDatasetV1`` reads.

:func:`export_dataset` writes, under ``out``:

* ``scenes/<house>.semnav.json``: one small *scene file* per house, which the ``Semnav-v0`` simulator
  (:mod:`semnav.envs.habitat.simulator`) opens as habitat-sim would open a ``.glb``: where the house comes
  from (procedural, or a ProcTHOR file with its asset sizes) and the settings its view points were
  computed with (grid resolution, agent radius, camera height, success distance);
* ``objectnav/<split>/<split>.json.gz``: the episodes, habitat's ObjectNav-v1 format: start positions
  and rotations in habitat's frame (:mod:`semnav.datasets.habitat.frames`), ``goals_by_category`` with every
  target instance of the episode's category and its **view points** (the cells of its success region,
  as :mod:`semnav.sim.geodesic` defines them, each a navigable position facing the object), HM3D's goal
  ids in ``category_to_task_category_id``; our episode id and geodesic distance in ``info``;
* ``objectnav_semnav.yaml``: a habitat config that runs habitat's own ObjectNav task, sensors and
  measures on these episodes with ``simulator.type: Semnav-v0`` and the embodiment of the export.

Start positions are rounded to float32 (habitat's GPS sensor holds the start as float32; a start it holds
exactly gives a GPS equal to ours). :func:`episode_specs` reads the episodes back as
:class:`~semnav.sim.episodes.EpisodeSpec` (with those rounded starts), for our own runner.

**Success.** Our success region is the set of view points itself, and the simulator's
``geodesic_distance`` to the episode's view points is our goal field (0 on a view point cell, half a cell
or more off it). The exported config therefore sets habitat's ``success_distance`` to
:data:`SUCCESS_EPSILON_M`, under half a cell, so that habitat's Success is exactly ours; habitat's
default 0.1 m would also accept the two cells around every region.
"""

from __future__ import annotations

import gzip
import json
import logging
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from semnav.atomic import write_atomic
from semnav.bounded import check_size, read_json
from semnav.categories import GOAL_ID, SEMANTIC_ID, object_goal
from semnav.datasets.habitat.frames import (
    float32_exact,
    habitat_position,
    habitat_rotation,
    world_xy,
    world_yaw,
)
from semnav.errors import SemNavError
from semnav.limits import LimitsConfig
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec, HouseTask
from semnav.sim.geodesic import success_region
from semnav.sim.houses import HouseSource

log = logging.getLogger(__name__)

SCENE_FORMAT = "semnav-scene"
SCENE_VERSION = 1
SCENE_SUFFIX = ".semnav.json"
SCENES_DIR = "scenes"
CONFIG_NAME = "objectnav_semnav.yaml"
FORMATS: dict[str, str] = {"objectnav": "ObjectNav-v1", "ovon": "OVON-v1"}
"""``export-habitat-dataset --format`` -> habitat's dataset type (OVON-v1 is registered by :mod:`semnav.envs.habitat`)."""
SUCCESS_EPSILON_M = 0.01
"""habitat ``success_distance`` of exported configs, metres: under half a grid cell (see the module docstring)."""
_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class SceneFile:
    """What a ``<house>.semnav.json`` scene file says.

    Attributes:
        house_id: the house in its source.
        houses: ``"procedural"`` or the absolute path of a ProcTHOR file or folder.
        asset_sizes: the ProcTHOR asset sizes JSON (None for procedural houses).
        grid_resolution: metres per cell of the ground-truth grid the view points lie on.
        agent_radius: metres, the radius the navigable cells were computed with.
        camera_height: metres, the height view points were tested from.
        success_distance: metres from the object within which view points lie.
    """

    house_id: str
    houses: str
    asset_sizes: str | None
    grid_resolution: float
    agent_radius: float
    camera_height: float
    success_distance: float

    def to_json(self) -> dict[str, Any]:
        return {"format": SCENE_FORMAT, "version": SCENE_VERSION, "house_id": self.house_id, "houses": self.houses,
                "asset_sizes": self.asset_sizes, "grid_resolution": self.grid_resolution,
                "agent_radius": self.agent_radius, "camera_height": self.camera_height,
                "success_distance": self.success_distance}

    @staticmethod
    def read(path: str | Path) -> SceneFile:
        """Read a scene file.

        Raises:
            SemNavError: the file is missing or is not a semnav scene file.
        """
        p = Path(path)
        if not p.is_file():
            raise SemNavError(f"scene {str(p)!r} is not on disk (check habitat.dataset.scenes_dir and the episodes' "
                              "scene_id)")
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise SemNavError(f"scene {str(p)!r}: not a semnav scene file ({e})") from None
        if not isinstance(d, dict) or d.get("format") != SCENE_FORMAT:
            raise SemNavError(f"scene {str(p)!r}: not a semnav scene file (Semnav-v0 opens the "
                              f"*{SCENE_SUFFIX} files of `semnav export-habitat-dataset`; for .glb scenes use "
                              "habitat-sim's Sim-v0)")
        if int(d.get("version", 0)) > SCENE_VERSION:
            raise SemNavError(f"scene {str(p)!r}: format version {d.get('version')} is newer than this semnav's "
                              f"({SCENE_VERSION}); upgrade semnav")
        return SceneFile(str(d["house_id"]), str(d["houses"]), d.get("asset_sizes"), float(d["grid_resolution"]),
                         float(d["agent_radius"]), float(d["camera_height"]), float(d["success_distance"]))


def scene_filename(house_id: str) -> str:
    """The scene file name of a house (characters other than letters, digits, ``_ . -`` become ``_``)."""
    return _SAFE.sub("_", house_id) + SCENE_SUFFIX


def _view_points(task: HouseTask, category: str, fmt: str = "objectnav", name: str = "") -> list[dict[str, Any]]:
    """habitat ObjectGoal dicts of the instances of ``category`` that have view points (``fmt`` ``ovon``: HM3D-OVON's
    goals, ``object_id`` ``"<name>_<id>"``, ``object_category`` the episode's string ``name``, view points with a
    ``radius``)."""
    goals = []
    grid = task.grid
    for ob in task.house.targets(category):
        region = success_region(grid, ob, task.success_distance, task.scene)
        cells = np.argwhere(region)
        if len(cells) == 0:
            continue
        xy = grid.to_world(cells)
        cx, cy = float(ob.center[0]), float(ob.center[1])
        vps = [{"agent_state": {"position": habitat_position(p).tolist(),
                                "rotation": habitat_rotation(math.atan2(cy - p[1], cx - p[0]))},
                "iou": None, **({"radius": None} if fmt == "ovon" else {})} for p in xy]
        label = name or category
        goals.append({
            "position": habitat_position((cx, cy), float(ob.center[2])).tolist(),
            "radius": None,
            "object_id": f"{label.replace(' ', '_')}_{ob.instance_id}" if fmt == "ovon" else str(ob.instance_id),
            "object_name": ob.name or f"{category}_{ob.instance_id}",
            "object_name_id": None,
            "object_category": label,
            "room_id": ob.room_id,
            "room_name": None,
            "view_points": vps,
        })
    return goals


def export_dataset(houses: HouseSource, identity: Mapping[str, Any], episodes: Sequence[EpisodeSpec], out: str | Path,
                   sim: SimConfig = SimConfig(), split: str = "val", fmt: str = "objectnav") -> Path:
    """Write ``episodes`` of ``houses`` as a habitat ObjectNav-v1 dataset under ``out`` (see the module docstring).

    Args:
        houses: the house source the episodes refer to.
        identity: its identity from :func:`semnav.datasets.sources.house_source` (``houses``, ``asset_sizes``).
        episodes: the episodes (our world frame).
        out: the dataset folder (created).
        sim: the simulator settings (grid, radius, camera, image size, steps) the dataset is made for.
        split: the split name (``{split}`` in habitat's ``data_path``).
        fmt: ``objectnav`` (habitat's ObjectNav-v1) or ``ovon`` (HM3D-OVON's OVON-v1: each episode's
            ``object_category`` is the words it asks for, ``target_name`` when set, with
            ``children_object_categories``; the world category stays in ``info.semnav_category``).

    Returns:
        The path of the habitat config written (``out/objectnav_semnav.yaml``).

    Raises:
        SemNavError: no episodes, or an episode whose category has no view point.
    """
    if not episodes:
        raise SemNavError("export-habitat-dataset: no episodes to export")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", split):
        raise SemNavError(f"split {split!r}: use letters, digits and _ . -")
    if fmt not in FORMATS:
        raise SemNavError(f"format {fmt!r}: expected one of {', '.join(FORMATS)}")
    out = Path(out).resolve()
    (out / SCENES_DIR).mkdir(parents=True, exist_ok=True)
    tasks: dict[str, HouseTask] = {}
    owners: dict[str, str] = {}
    goals_by_category: dict[str, list[dict[str, Any]]] = {}
    rows = []
    for spec in episodes:
        if spec.house_id not in tasks:
            name = scene_filename(spec.house_id)
            if owners.setdefault(name, spec.house_id) != spec.house_id:
                raise SemNavError(f"houses {owners[name]!r} and {spec.house_id!r} both map to scene file {name!r}")
            task = HouseTask(houses.get(spec.house_id), sim.occupancy, sim.camera_height, sim.success_distance,
                             sim.visibility)
            tasks[spec.house_id] = task
            scene = SceneFile(spec.house_id, str(identity.get("houses", "procedural")), identity.get("asset_sizes"),
                              sim.grid_resolution, sim.agent_radius, sim.camera_height, sim.success_distance)
            _write_json(out / SCENES_DIR / scene_filename(spec.house_id), scene.to_json())
        task = tasks[spec.house_id]
        scene_id = scene_filename(spec.house_id)
        words = spec.target if fmt == "ovon" else spec.object_category
        key = f"{scene_id}_{words}"
        if key not in goals_by_category:
            g = _view_points(task, spec.object_category, fmt, words)
            if not g:
                raise SemNavError(f"episode {spec.episode_id}: no {spec.object_category} in house {spec.house_id} has a "
                                  "view point")
            goals_by_category[key] = g
        rows.append(_episode_row(spec, scene_id, words, fmt))
    data = {"episodes": rows, **_category_tables(episodes, fmt), "goals_by_category": goals_by_category}
    path = out / "objectnav" / split / f"{split}.json.gz"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, gzip.compress(json.dumps(data).encode("utf-8"), mtime=0))
    cfg = out / CONFIG_NAME
    write_atomic(cfg, habitat_config_yaml(out, sim, split, FORMATS[fmt]))
    log.info("wrote %d episodes in %d houses to %s", len(rows), len(tasks), out)
    return cfg


def _episode_row(spec: EpisodeSpec, scene_id: str, words: str, fmt: str) -> dict[str, Any]:
    """One habitat episode dict of ``spec`` (its goals are in ``goals_by_category`` under ``<scene_id>_<words>``)."""
    info: dict[str, Any] = {"geodesic_distance": spec.geodesic_distance, "semnav_episode_id": spec.episode_id,
                            "house_id": spec.house_id}
    if words != spec.object_category:
        info["semnav_category"] = spec.object_category
    return {
        "episode_id": spec.episode_id,
        "scene_id": scene_id,
        "scene_dataset_config": "default",
        "start_position": float32_exact(habitat_position(spec.start_position)),
        "start_rotation": habitat_rotation(spec.start_yaw),
        "object_category": words,
        **({"children_object_categories": []} if fmt == "ovon" else {}),
        "goals": [],
        "start_room": None,
        "shortest_paths": None,
        "info": info,
    }


def _category_tables(episodes: Sequence[EpisodeSpec], fmt: str) -> dict[str, dict[str, int]]:
    """``category_to_task_category_id`` and ``category_to_scene_annotation_category_id`` of an export: HM3D's goal
    ids for the six targets (always listed), the ``objectgoal`` id of :func:`~semnav.categories.object_goal` for
    any other category; an OVON file names its goals by their words and carries none (habitat's OVON readers
    number the episodes' strings)."""
    if fmt == "ovon":
        return {}
    others = sorted({s.object_category for s in episodes} - set(GOAL_ID))
    cats = list(GOAL_ID) + others
    return {"category_to_task_category_id": {c: object_goal(c) for c in cats},
            "category_to_scene_annotation_category_id": {c: SEMANTIC_ID[c] for c in cats}}


def habitat_config_yaml(out: Path, sim: SimConfig, split: str, dataset_type: str = "ObjectNav-v1") -> str:
    """The text of ``objectnav_semnav.yaml``: habitat's HM3D ObjectNav benchmark on ``Semnav-v0``."""
    return f"""# @package _global_
# habitat-lab config written by `semnav export-habitat-dataset`: habitat's own ObjectNav task,
# sensors and measures on semnav worlds, simulated by the Semnav-v0 simulator (semnav.envs.habitat).
# Load it with habitat.get_config("{out / CONFIG_NAME}") after `import semnav.envs.habitat`.

defaults:
  - /benchmark/nav/objectnav: objectnav_hm3d
  - _self_

habitat:
  environment:
    max_episode_steps: {sim.max_steps}
  simulator:
    type: Semnav-v0
    forward_step_size: {sim.forward_step}
    turn_angle: {_num(sim.turn_deg)}
    agents:
      main_agent:
        height: {sim.camera_height}
        radius: {sim.agent_radius}
        sim_sensors:
          rgb_sensor:
            width: {sim.width}
            height: {sim.height}
            hfov: {_num(sim.hfov_deg)}
            position: [0, {sim.camera_height}, 0]
          depth_sensor:
            width: {sim.width}
            height: {sim.height}
            hfov: {_num(sim.hfov_deg)}
            min_depth: {sim.min_depth}
            max_depth: {sim.max_depth}
            position: [0, {sim.camera_height}, 0]
  task:
    measurements:
      success:
        # our view points are the success region itself: under half a grid cell, habitat's Success is ours
        success_distance: {SUCCESS_EPSILON_M}
  dataset:
    type: {dataset_type}
    split: {split}
    data_path: {out}/objectnav/{{split}}/{{split}}.json.gz
    scenes_dir: {out / SCENES_DIR}
"""


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else repr(float(v))


def _write_json(path: Path, data: Any) -> None:
    write_atomic(path, json.dumps(data, indent=1))


def read_dataset(path: str | Path, limits: LimitsConfig = LimitsConfig()) -> dict[str, Any]:
    """The JSON of a habitat ObjectNav-v1 episode file (gzip or plain), read whole within ``limits.document_mb``
    (:func:`semnav.bounded.read_json`).

    Raises:
        SemNavError: a missing file or one that is not an ObjectNav-v1 dataset; one beyond ``limits``
            (:class:`~semnav.errors.LimitExceeded`, naming the limit).
    """
    p = Path(path)
    if not p.is_file():
        raise SemNavError(f"habitat dataset {str(p)!r} is not on disk")
    try:
        data = read_json(p, limits)
    except (OSError, EOFError, ValueError) as e:
        raise SemNavError(f"habitat dataset {str(p)!r}: cannot be read ({e})") from None
    if not isinstance(data, dict) or "episodes" not in data:
        raise SemNavError(f"habitat dataset {str(p)!r}: no 'episodes' list")
    return data


def spec_of_episode(ep: Mapping[str, Any], index: int | None = None) -> EpisodeSpec:
    """Our :class:`EpisodeSpec` of one habitat episode dict (or attrs episode's ``__dict__``).

    The episode id is ``info["semnav_episode_id"]`` for episodes we exported, else
    ``<scene stem>-<episode_id>`` (habitat numbers the episodes of each file from 0). The house id
    is ``info["house_id"]`` or the scene path. The category is the episode's ``object_category`` string
    (HM3D's six, MP3D's 21, HM3D-OVON's free text), unless ``info["semnav_category"]`` names our world
    category (an OVON export of episodes named by a synonym); the string then becomes ``target_name``.
    """
    info = dict(ep.get("info") or {})
    scene = str(ep["scene_id"])
    words = str(ep.get("object_category") or "")
    category = str(info.get("semnav_category") or words)
    ep_id = info.get("semnav_episode_id")
    if ep_id is None:
        stem = Path(scene).name.split(".")[0]
        ep_id = f"{stem}-{ep.get('episode_id', index)}"
    start = ep["start_position"]
    rot = ep["start_rotation"]
    geo = info.get("geodesic_distance")
    return EpisodeSpec(episode_id=str(ep_id), house_id=str(info.get("house_id", scene)),
                       start_position=world_xy(start), start_yaw=world_yaw(rot),
                       object_category=category,
                       geodesic_distance=float(geo) if geo is not None else math.nan,
                       target_name=words if words != category else "")


def ovon_as_objectnav(data: Mapping[str, Any]) -> dict[str, Any]:
    """An HM3D-OVON (``OVON-v1``) episode file's JSON as habitat's ObjectNav-v1 reader takes it (a copy).

    OVON files name each goal by free text (``object_category``), group the goals in ``goals_by_category``
    under ``<scene file name>_<object_category>`` as ObjectNav-v1 does, and add what ObjectNav-v1's classes
    do not know: ``children_object_categories`` on episodes and ``radius`` on view points (both dropped here,
    on episodes' own ``goals`` too) and no category tables (empty here; :class:`semnav.envs.habitat.ovon.OVONDatasetV1`
    numbers the episodes' strings once all are read).
    """
    out = json.loads(json.dumps(data))
    out.setdefault("category_to_task_category_id", {})
    out.setdefault("category_to_scene_annotation_category_id", {})
    goal_lists = list(out.get("goals_by_category", {}).values())
    for ep in out.get("episodes", []):
        ep.pop("children_object_categories", None)
        goal_lists.append(ep.get("goals") or [])
    for goals in goal_lists:
        for g in goals:
            for v in g.get("view_points") or []:
                v.pop("radius", None)
    return out


def category_numbers(strings: Sequence[str]) -> dict[str, int]:
    """``objectgoal`` ids of an OVON dataset's goal strings: their index in sorted order (one id per string).

    >>> category_numbers(["sofa", "couch", "sofa"])
    {'couch': 0, 'sofa': 1}
    """
    return {c: i for i, c in enumerate(sorted(set(strings)))}


def episode_specs(path: str | Path, limits: LimitsConfig = LimitsConfig()) -> list[EpisodeSpec]:
    """The episodes of a habitat ObjectNav-v1 file as our EpisodeSpecs (see :func:`spec_of_episode`)."""
    data = read_dataset(path, limits)
    return [spec_of_episode(ep, i) for i, ep in enumerate(data["episodes"])]


CONTENT_DIR = "content"
"""habitat's folder of per-scene episode files beside a split's file (``<split>/content/<scene>.json.gz``)."""


def check_dataset_size(path: str | Path, limits: LimitsConfig = LimitsConfig()) -> None:
    """Refuse a habitat dataset that habitat-lab would read whole beyond ``limits.document_mb``: the split's
    file and every ``content/*.json.gz`` beside it, each streamed through and counted (nothing is kept).

    habitat-lab's own reader (``habitat.make_dataset``) decompresses each file into memory before it
    parses it; this runs first, so a decompression bomb is refused in one line instead.

    Raises:
        LimitExceeded: a file beyond the limit (named, with the limit and how to raise it).
        OSError, EOFError: a file cannot be read or its gzip data is corrupt.
    """
    p = Path(path)
    check_size(p, limits)
    content = p.parent / CONTENT_DIR
    if content.is_dir():
        for f in sorted(content.glob("*.json.gz")):
            check_size(f, limits)


__all__ = ["CONFIG_NAME", "CONTENT_DIR", "FORMATS", "SCENES_DIR", "SCENE_SUFFIX", "SUCCESS_EPSILON_M", "SceneFile",
           "category_numbers", "check_dataset_size", "episode_specs", "export_dataset", "habitat_config_yaml",
           "ovon_as_objectnav", "read_dataset", "scene_filename", "spec_of_episode"]
