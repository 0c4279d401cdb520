"""SemExp's episode files (``content/<scene>_episodes.json.gz``) as our episodes on the built floors, and the
seeded draw of ``--episodes N`` of them spread over scenes and floors (:func:`draw_episodes`)."""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from semnav.bounded import read_json
from semnav.datasets.semmap.maps import (
    EPISODES_SUFFIX,
    GOAL_CATEGORY,
    SEMEXP_GOALS,
    FloorMap,
    habitat_to_world,
    habitat_yaw,
)
from semnav.datasets.semmap.source import SemMapHouses
from semnav.errors import EpisodeSamplingError, SemMapFormatError
from semnav.limits import LimitsConfig
from semnav.sim.episodes import EpisodeSpec, HouseTask
from semnav.sim.occupancy import OccupancyConfig, OccupancyGrid
from semnav.sim.visibility import VisibilityConfig

log = logging.getLogger(__name__)

@dataclass(frozen=True)
class SkippedEpisode:
    """An episode of the files that was not imported, and why.

    Attributes:
        scene: the scene.
        floor: its floor id (None when the episode does not give a usable one).
        episode_id: the file's episode id.
        reason: one line.
    """

    scene: str
    floor: int | None
    episode_id: str
    reason: str

    def to_json(self) -> dict[str, Any]:
        """``{scene, floor, episode_id, reason}``."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ImportResult:
    """The episodes of a split, imported onto its houses.

    Attributes:
        episodes: the imported episodes, scenes by name, each file's episodes in file order.
        skipped: the episodes left out, each with its reason.
        total: episodes read from the files.
        snapped: imported episodes whose start was moved onto a navigable cell (at most ``snap_radius`` metres).
        missing_files: scenes of the info file without an episode file.
        at_goal: ids of imported episodes whose start already lies in the success region (a STOP succeeds).
    """

    episodes: tuple[EpisodeSpec, ...]
    skipped: tuple[SkippedEpisode, ...]
    total: int
    snapped: int = 0
    missing_files: tuple[str, ...] = ()
    at_goal: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """``{"total", "imported", "skipped": [...], "skip_reasons", "snapped", "start_at_goal", "missing_episode_files"}``."""
        reasons: dict[str, int] = {}
        for s in self.skipped:
            key = s.reason.split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
        return {"total": self.total, "imported": len(self.episodes), "skipped": [s.to_json() for s in self.skipped],
                "skip_reasons": reasons, "snapped": self.snapped, "start_at_goal": list(self.at_goal),
                "missing_episode_files": list(self.missing_files)}


def read_episode_file(path: str | Path, limits: LimitsConfig = LimitsConfig()) -> list[Any]:
    """The raw episode list of one ``<scene>_episodes.json.gz`` (gzip or plain JSON ``{"episodes": [...]}``),
    read whole within ``limits.document_mb`` (:func:`semnav.bounded.read_json`).

    Raises:
        SemMapFormatError: unreadable, not JSON, or no ``episodes`` list (one line naming the file).
        LimitExceeded: beyond ``limits`` (one line naming the limit).
    """
    p = Path(path)
    try:
        data = read_json(p, limits)
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise SemMapFormatError(f"{p}: cannot read ({type(e).__name__}: {e})") from None
    except json.JSONDecodeError as e:
        raise SemMapFormatError(f"{p}: line {e.lineno}: not valid JSON ({e.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise SemMapFormatError(f"{p}: expected {{\"episodes\": [...]}}")
    return list(data["episodes"])


def _number_list(v: Any, n: int) -> list[float] | None:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        return None
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
        return None
    return [float(x) for x in v]


def _episode_label(eid: Any) -> str:
    return f"{eid:04d}" if isinstance(eid, int) and not isinstance(eid, bool) and eid >= 0 else str(eid)


def _snap(grid: OccupancyGrid, xy: tuple[float, float], radius: float) -> tuple[float, float] | None:
    """The nearest navigable cell centre within ``radius`` metres of ``xy`` (None if there is none)."""
    cell = grid.to_cell(np.array(xy))
    k = int(math.ceil(radius / grid.resolution)) + 1
    h, w = grid.shape
    r0, r1 = max(int(cell[0]) - k, 0), min(int(cell[0]) + k + 1, h)
    c0, c1 = max(int(cell[1]) - k, 0), min(int(cell[1]) + k + 1, w)
    if r0 >= r1 or c0 >= c1:
        return None
    cells = np.argwhere(grid.navigable[r0:r1, c0:c1]) + np.array([r0, c0])
    if len(cells) == 0:
        return None
    centres = grid.to_world(cells)
    d = np.hypot(centres[:, 0] - xy[0], centres[:, 1] - xy[1])
    i = int(np.argmin(d))
    return (float(centres[i, 0]), float(centres[i, 1])) if d[i] <= radius + 1e-9 else None


class _Skip(Exception):
    """An episode left out: the one-line reason and the floor it names (None when it gives no usable one)."""

    def __init__(self, reason: str, floor: int | None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.floor = floor


def _floor_of(ep: Mapping[str, Any], floors: Mapping[int, FloorMap]) -> int:
    """The episode's ``floor_id``; a scene of one floor may leave it out.

    Raises:
        _Skip: the floor id is not an integer.
    """
    raw = ep.get("floor_id")
    if isinstance(raw, int) and not isinstance(raw, bool):
        return raw
    if raw is None and len(floors) == 1:
        return next(iter(floors))
    raise _Skip(f"malformed: floor_id {raw!r} is not an integer", None)


def _start_fields(ep: Mapping[str, Any], floor: int) -> tuple[list[float], list[float], Any]:
    """The episode's start position (habitat, metres), rotation ``[w, x, y, z]`` and SemExp category name.

    Raises:
        _Skip: a field is missing or malformed, or the category is unknown or disagrees with ``object_id``.
    """
    pos = _number_list(ep.get("start_position"), 3)
    rot = _number_list(ep.get("start_rotation"), 4)
    cat_name = ep.get("object_category")
    if pos is None:
        raise _Skip(f"malformed: start_position {ep.get('start_position')!r} is not three numbers", floor)
    if rot is None:
        raise _Skip(f"malformed: start_rotation {ep.get('start_rotation')!r} is not four numbers [w, x, y, z]", floor)
    if cat_name not in GOAL_CATEGORY:
        raise _Skip(f"unknown category: {cat_name!r} is not one of {', '.join(SEMEXP_GOALS)}", floor)
    oid = ep.get("object_id")
    if oid is not None and (not isinstance(oid, int) or isinstance(oid, bool) or not 0 <= oid < len(SEMEXP_GOALS)
                            or SEMEXP_GOALS[oid] != cat_name):
        raise _Skip(f"inconsistent target: object_id {oid!r} is not {cat_name!r} (SemExp's order: "
                    f"{', '.join(SEMEXP_GOALS)})", floor)
    return pos, rot, cat_name


class _Importer:
    """The episodes of a split as they are read, with what was skipped (scratch for :func:`import_episodes`)."""

    def __init__(self, houses: SemMapHouses, occupancy: OccupancyConfig, camera_height: float,
                 success_distance: float, visibility: VisibilityConfig) -> None:
        self.houses = houses
        self.occupancy = occupancy
        self.camera_height = camera_height
        self.success_distance = success_distance
        self.visibility = visibility
        self.episodes: list[EpisodeSpec] = []
        self.skipped: list[SkippedEpisode] = []
        self.at_goal: list[str] = []
        self.tasks: dict[str, HouseTask] = {}
        self.seen: set[str] = set()
        self.total = 0
        self.snapped = 0

    def scene(self, scene: str, path: Path, floors: Mapping[int, FloorMap]) -> None:
        """Import every episode of one scene's file, in file order."""
        for i, ep in enumerate(read_episode_file(path, self.houses.limits)):
            self.total += 1
            eid = ep.get("episode_id", f"#{i}") if isinstance(ep, dict) else f"#{i}"
            try:
                self.episode(scene, path, floors, eid, ep)
            except _Skip as s:
                self.skipped.append(SkippedEpisode(scene, s.floor, str(eid), s.reason))

    def episode(self, scene: str, path: Path, floors: Mapping[int, FloorMap], eid: Any, ep: Any) -> None:
        """Import one episode (raises :class:`_Skip` with the reason it is left out)."""
        if not isinstance(ep, dict):
            raise _Skip(f"malformed: expected an object, got {type(ep).__name__}", None)
        floor = _floor_of(ep, floors)
        pos, rot, cat_name = _start_fields(ep, floor)
        fm = floors.get(floor)
        if fm is None:
            raise _Skip(f"no map: scene {scene} has no floor {floor} (it has {sorted(floors)})", floor)
        if abs(pos[1] - fm.floor_height) > self.houses.config.floor_tolerance:
            raise _Skip(f"off its floor: start height {pos[1]:.2f} m is {abs(pos[1] - fm.floor_height):.2f} m from "
                        f"floor {floor}'s floor_height {fm.floor_height:.2f} m", floor)
        label = f"{scene}-{_episode_label(eid)}"
        if label in self.seen:
            raise _Skip(f"duplicate: episode id {eid!r} repeats in {path.name}", floor)
        try:
            yaw = habitat_yaw(rot)
        except ValueError as e:
            raise _Skip(f"malformed: {e}", floor) from None
        hid = fm.house_id
        if hid not in self.tasks:
            self.tasks[hid] = HouseTask(self.houses.get(hid), self.occupancy, self.camera_height,
                                        self.success_distance, self.visibility)
        task = self.tasks[hid]
        xy = self.start(task, habitat_to_world(pos), floor)
        category = GOAL_CATEGORY[str(cat_name)]
        try:
            goal = task.goal(category)
        except EpisodeSamplingError:
            raise _Skip(f"no view point: no {category} on floor {floor} has a navigable view point", floor) from None
        dist = goal.distance_at(np.array(xy))
        if not math.isfinite(dist):
            raise _Skip(f"unreachable: no path from the start to a {category} view point", floor)
        if goal.is_success(np.array(xy)):
            self.at_goal.append(label)  # imported (STOP at once succeeds, SPL 1), and said in import.json
        self.seen.add(label)
        self.episodes.append(EpisodeSpec(label, hid, (float(xy[0]), float(xy[1])), yaw, category, float(dist)))

    def start(self, task: HouseTask, xy: tuple[float, float], floor: int) -> tuple[float, float]:
        """The start (world x, y metres), snapped onto a navigable cell within ``snap_radius`` if it is not on one."""
        if bool(task.grid.is_navigable(np.array(xy))):
            return xy
        radius = self.houses.config.snap_radius
        near = _snap(task.grid, xy, radius)
        if near is None:
            raise _Skip(f"start not navigable: ({xy[0]:.2f}, {xy[1]:.2f}) m has no navigable cell within "
                        f"{radius:.2f} m", floor)
        self.snapped += 1
        return near

    def result(self, missing: list[str]) -> ImportResult:
        """The :class:`ImportResult` (each skip, the starts at their goal and a summary logged)."""
        for s in self.skipped:
            log.warning("skipped episode %s of %s floor %s: %s", s.episode_id, s.scene, s.floor, s.reason)
        at_goal = self.at_goal
        if at_goal:
            log.warning("%d imported episode(s) start inside their target's success region (geodesic distance 0): %s",
                        len(at_goal), ", ".join(at_goal[:5]) + (", ..." if len(at_goal) > 5 else ""))
        log.info("imported %d of %d semantic-map episodes (%d skipped, %d starts snapped)", len(self.episodes),
                 self.total, len(self.skipped), self.snapped)
        return ImportResult(tuple(self.episodes), tuple(self.skipped), self.total, self.snapped, tuple(missing),
                            tuple(at_goal))


def import_episodes(houses: SemMapHouses, content_dir: str | Path, occupancy: OccupancyConfig = OccupancyConfig(),
                    camera_height: float = 0.88, success_distance: float = 1.0,
                    visibility: VisibilityConfig = VisibilityConfig()) -> ImportResult:
    """Read every scene's episode file and turn its episodes into :class:`EpisodeSpec` s on our houses.

    Each start goes through the frame map of :func:`habitat_to_world` and :func:`habitat_yaw`; its
    geodesic distance is measured by our simulator, as for every house. An episode is skipped, with its
    reason, when a field is missing or malformed, its category is not one of SemExp's six (or disagrees
    with its ``object_id``), its floor has no map, its start height is off its floor, its start is not
    navigable (after a snap of at most ``snap_radius``), its target has no view point on the floor, the
    target is unreachable from the start, or its id repeats. An episode whose start already lies in the
    success region is imported (geodesic distance 0) and listed in :attr:`ImportResult.at_goal`.

    Args:
        houses: the split's houses.
        content_dir: the folder of ``<scene>_episodes.json.gz`` files.
        occupancy: the simulator's occupancy settings (``SimConfig.occupancy``).
        camera_height: metres (view points are tested from it).
        success_distance: metres (view points lie within it of an instance).
        visibility: the view-point test (``SimConfig.visibility``).

    Returns:
        The :class:`ImportResult`; episode ids are ``"<scene>-<episode_id>"`` (numbers 4 digits wide).

    Raises:
        SemMapFormatError: ``content_dir`` missing or holding no episode file of the info file's scenes, or
            an episode file that cannot be read at all.
    """
    folder = Path(content_dir)
    if not folder.is_dir():
        raise SemMapFormatError(f"{folder}: no such folder (the episodes, content/<scene>{EPISODES_SUFFIX}, go beside "
                                f"the info file)")
    maps = houses.maps()
    scenes = list(dict.fromkeys(m.scene for m in maps.values()))
    floors_of: dict[str, dict[int, FloorMap]] = {}
    for m in maps.values():
        floors_of.setdefault(m.scene, {})[m.floor] = m
    importer = _Importer(houses, occupancy, camera_height, success_distance, visibility)
    missing: list[str] = []
    for scene in scenes:
        path = folder / f"{scene}{EPISODES_SUFFIX}"
        if not path.is_file():
            missing.append(scene)
            log.warning("%s: no episode file for scene %s", path, scene)
            continue
        importer.scene(scene, path, floors_of[scene])
    if importer.total == 0 and missing:
        raise SemMapFormatError(f"{folder}: no episode file of the info file's scenes (looked for "
                                f"{missing[0]}{EPISODES_SUFFIX}, ...)")
    return importer.result(missing)


def floor_starts(content_dir: str | Path, fm: FloorMap,
                 limits: LimitsConfig = LimitsConfig()) -> list[tuple[float, float, float, str]]:
    """The episode starts of one floor as the files give them, for pictures: (x, y, yaw, our category).

    World frame (:func:`habitat_to_world`, :func:`habitat_yaw`); no check beyond the fields' types (an
    episode :func:`import_episodes` would skip for its start or target is drawn all the same). A missing
    episode file gives no start.

    Raises:
        SemMapFormatError: the scene's episode file exists but cannot be read.
    """
    path = Path(content_dir) / f"{fm.scene}{EPISODES_SUFFIX}"
    if not path.is_file():
        return []
    out: list[tuple[float, float, float, str]] = []
    for ep in read_episode_file(path, limits):
        if not isinstance(ep, dict) or ep.get("floor_id", fm.floor) != fm.floor:
            continue
        pos, rot = _number_list(ep.get("start_position"), 3), _number_list(ep.get("start_rotation"), 4)
        if pos is None or rot is None:
            continue
        try:
            yaw = habitat_yaw(rot)
        except ValueError:
            continue
        x, y = habitat_to_world(pos)
        out.append((x, y, yaw, GOAL_CATEGORY.get(str(ep.get("object_category")), "")))
    return out




@dataclass(frozen=True)
class EpisodeDraw:
    """The episodes a ``--semmap`` run runs, and how they were chosen (:func:`draw_episodes`).

    Attributes:
        episodes: the episodes, in run order.
        imported: how many episodes the split's files gave (the pool drawn from).
        seed: the draw's seed, or None when every imported episode runs in file order.
        asked: the count asked for (``--episodes``), or None.
    """

    episodes: tuple[EpisodeSpec, ...]
    imported: int
    seed: int | None
    asked: int | None = None

    def per_house(self) -> dict[str, int]:
        """House (floor) id -> how many of the episodes are on it, by id."""
        out: dict[str, int] = {}
        for e in self.episodes:
            out[e.house_id] = out.get(e.house_id, 0) + 1
        return dict(sorted(out.items()))

    def describe(self) -> str:
        """One line: how many, from how many, how they were chosen and where they are."""
        if self.seed is None:
            return f"all {self.imported} imported episodes, in file order"
        where = ", ".join(f"{h} {n}" for h, n in self.per_house().items())
        more = (f" (--episodes {self.asked} asks for more than the split has)"
                if self.asked is not None and self.asked > self.imported else "")
        return (f"{len(self.episodes)} of the {self.imported} imported episodes{more}, drawn with seed {self.seed} and "
                f"spread over scenes and floors: {where}")

    def to_json(self) -> dict[str, Any]:
        """``{"seed", "asked", "per_house", "describe"}`` (for ``import.json``)."""
        return {"seed": self.seed, "asked": self.asked, "per_house": self.per_house(), "describe": self.describe()}


def draw_episodes(imported: Sequence[EpisodeSpec], count: int | None, seed: int,
                  scene_of: Mapping[str, str]) -> EpisodeDraw:
    """``count`` of the imported episodes, drawn with ``seed`` and spread over scenes and floors.

    Scenes take turns in a seeded order; each scene's turn takes the next episode of its next floor (its
    floors, too, take turns in a seeded order), each floor's episodes in a seeded order; a scene or floor
    with none left drops out. So ``--episodes N`` of a five-scene split runs about N / 5 episodes of each
    scene (fewer of a scene that has fewer), not the first N of the first scene's file, and the draw for
    N is the first N of the draw for any larger count (a resume with more episodes keeps the earlier ones).

    Args:
        imported: the imported episodes (:attr:`ImportResult.episodes`, file order).
        count: how many (``--episodes``); None: all of them, in file order.
        seed: the run's seed (``--seed``).
        scene_of: house (floor) id -> its scene (``SemMapHouses.maps()``'s floor maps); a house not in it
            is a scene of its own.

    Returns:
        The :class:`EpisodeDraw`.
    """
    if count is None:
        return EpisodeDraw(tuple(imported), len(imported), None)
    rng = np.random.default_rng(seed)
    floors: dict[str, dict[str, list[EpisodeSpec]]] = {}
    for e in imported:
        floors.setdefault(scene_of.get(e.house_id, e.house_id), {}).setdefault(e.house_id, []).append(e)
    scenes = sorted(floors)
    turns: dict[str, deque[deque[EpisodeSpec]]] = {}
    for scene in scenes:  # scenes, floors and episodes by name: the draw does not depend on the files' order
        hids = sorted(floors[scene])
        turns[scene] = deque()
        for h in (hids[j] for j in rng.permutation(len(hids))):
            pool = sorted(floors[scene][h], key=lambda e: e.episode_id)
            turns[scene].append(deque(pool[i] for i in rng.permutation(len(pool))))
    order = [scenes[i] for i in rng.permutation(len(scenes))]
    out: list[EpisodeSpec] = []
    while len(out) < count and order:
        for scene in order:
            floor = turns[scene].popleft()
            out.append(floor.popleft())
            if floor:
                turns[scene].append(floor)
            if len(out) == count:
                break
        order = [s for s in order if turns[s]]
    return EpisodeDraw(tuple(out), len(imported), seed, count)
