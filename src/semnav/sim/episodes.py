"""ObjectNav episodes: seeded sampling, and gzipped-JSON episode sets in the spirit of habitat's.

An episode is a house id, a start pose in the world frame and a target category. Starts lie on the
house's largest navigable component, with the target reachable and at least ``min_geodesic`` metres
away (geodesic, to the nearest view point).

**Draws stay the same across the change to 3D view points.** The seeded draw of a category and a
start cell is made against the pre-3D footprint rule's goal fields
(:func:`~semnav.sim.geodesic.footprint_goal_field`), exactly as before, so a seed yields the same
episode ids, categories, starts and headings as it did. Each drawn start is then measured against
the 3D view points (:func:`~semnav.sim.geodesic.goal_field`): ``geodesic_distance`` is the distance
to them, and a start that the 3D regions make invalid (inside a view-point region, nearer than
``min_geodesic``, or unreachable) is replaced by a draw from its own sub-stream (seeded by the
episode's place in the set: seed, house and index), leaving every other draw untouched. A
consequence: a category whose instances all lacked a footprint-rule cell in a house (say the
house's only plant stands on a dresser) is still not offered as a target there, although it has
view points now. :func:`region_census` counts the target instances without view points.
"""

from __future__ import annotations

import gzip
import json
import logging
import math
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.atomic import write_atomic
from semnav.bounded import read_json
from semnav.categories import TARGET_CATEGORIES
from semnav.datatypes import SUCCESS_DISTANCE_M
from semnav.errors import EpisodeSamplingError
from semnav.limits import LimitsConfig
from semnav.sim.geodesic import GoalField, GoalRegions, field_from_regions, footprint_goal_field, goal_regions
from semnav.sim.house import House
from semnav.sim.houses import HouseSource
from semnav.sim.occupancy import OccupancyConfig, OccupancyGrid, build_occupancy
from semnav.sim.visibility import VisibilityConfig, VisibilityScene

log = logging.getLogger(__name__)

FORMAT_VERSION = 1


@dataclass(frozen=True)
class EpisodeSpec:
    """One ObjectNav episode.

    Attributes:
        episode_id: unique id within its set.
        house_id: the house (resolved by a :class:`~semnav.sim.houses.HouseSource`).
        start_position: (x, y) metres, world frame.
        start_yaw: heading in radians, world frame, CCW from +x.
        object_category: target category name (a world category: its instances are the goals).
        geodesic_distance: metres from the start to the nearest view point of the category.
        target_name: the words the agent is given instead of the category's name ("couch" for a sofa,
            the ``ovon-val-synonym`` split); empty: the category itself. The episode file carries it only
            when set.
    """

    episode_id: str
    house_id: str
    start_position: tuple[float, float]
    start_yaw: float
    object_category: str
    geodesic_distance: float
    target_name: str = ""

    @property
    def target(self) -> str:
        """What the agent is asked to find: ``target_name``, else ``object_category``."""
        return self.target_name or self.object_category

    def to_json(self) -> dict[str, Any]:
        """Habitat-flavoured JSON: 3D position (z up) and an (x, y, z, w) quaternion about +z."""
        x, y = self.start_position
        out: dict[str, Any] = {
            "episode_id": self.episode_id,
            "scene_id": self.house_id,
            "start_position": [x, y, 0.0],
            "start_rotation": [0.0, 0.0, math.sin(self.start_yaw / 2.0), math.cos(self.start_yaw / 2.0)],
            "start_yaw": self.start_yaw,
            "object_category": self.object_category,
        }
        if self.target_name:
            out["target_name"] = self.target_name
        out["info"] = {"geodesic_distance": self.geodesic_distance}
        return out

    @staticmethod
    def from_json(d: dict[str, Any]) -> EpisodeSpec:
        """Inverse of :meth:`to_json`."""
        yaw = d.get("start_yaw")
        if yaw is None:
            qx, qy, qz, qw = d["start_rotation"]
            yaw = 2.0 * math.atan2(qz, qw)
        return EpisodeSpec(
            episode_id=str(d["episode_id"]),
            house_id=str(d["scene_id"]),
            start_position=(float(d["start_position"][0]), float(d["start_position"][1])),
            start_yaw=float(yaw),
            object_category=str(d["object_category"]),
            geodesic_distance=float(d["info"]["geodesic_distance"]),
            target_name=str(d.get("target_name") or ""),
        )


@dataclass(frozen=True)
class SamplerConfig:
    """Episode sampling parameters.

    Attributes:
        episodes_per_house: episodes drawn in each house before moving to the next.
        min_geodesic: shortest allowed start-to-goal geodesic distance, metres.
        max_geodesic: longest allowed, metres (Habitat's ObjectNav: 30 m).

    The view points episodes are drawn for lie within ``sim.success_distance`` of the object, the radius
    they are scored against: there is no second setting (``sampler.success_distance`` is refused,
    naming ``sim.success_distance``), :func:`sample_episodes` takes it from the simulator's settings.
    """

    episodes_per_house: int = 5
    min_geodesic: float = 1.0
    max_geodesic: float = 30.0

    def __post_init__(self) -> None:
        if self.episodes_per_house < 1:
            raise ValueError(f"episodes_per_house must be >= 1, got {self.episodes_per_house}")
        if not (math.isfinite(self.min_geodesic) and self.min_geodesic >= 0.0):
            raise ValueError(f"min_geodesic must be a finite number >= 0 metres, got {self.min_geodesic}")
        if not (math.isfinite(self.max_geodesic) and self.max_geodesic >= self.min_geodesic):
            raise ValueError(f"max_geodesic must be finite and >= min_geodesic ({self.min_geodesic} m), "
                             f"got {self.max_geodesic}")


class HouseTask:
    """Per-house ground truth shared by the env and the sampler: occupancy and goal fields (cached).

    Args:
        house: the house.
        occupancy: occupancy-grid settings.
        camera_height: metres; view points are tested for visibility from this height.
        success_distance: view points lie within this many metres of an instance's box.
        visibility: how view points test visibility (``sim.visibility``).
    """

    def __init__(self, house: House, occupancy: OccupancyConfig = OccupancyConfig(), camera_height: float = 0.88,
                 success_distance: float = 1.0, visibility: VisibilityConfig = VisibilityConfig()) -> None:
        self.house = house
        self.grid: OccupancyGrid = build_occupancy(house, occupancy, camera_height)
        self.success_distance = success_distance
        self.camera_height = camera_height
        self.visibility = visibility
        self._scene: VisibilityScene | None = None
        self._regions: dict[str, GoalRegions] = {}
        self._goals: dict[str, GoalField | None] = {}
        self._draws: dict[str, GoalField | None] = {}

    @property
    def scene(self) -> VisibilityScene:
        """The house's 3D occluders for the view-point test (built on first use)."""
        if self._scene is None:
            self._scene = VisibilityScene(self.house, self.visibility, self.camera_height)
        return self._scene

    def regions(self, category: str) -> GoalRegions:
        """The view points of ``category``'s instances (cached; no distance field)."""
        if category not in self._regions:
            self._regions[category] = goal_regions(self.house, self.grid, category, self.success_distance, self.scene)
        return self._regions[category]

    def goal(self, category: str) -> GoalField:
        """The goal field of ``category`` (raises EpisodeSamplingError if it has no view point)."""
        if category not in self._goals:
            try:
                self._goals[category] = field_from_regions(self.house, self.grid, self.regions(category))
            except EpisodeSamplingError:
                self._goals[category] = None
        g = self._goals[category]
        if g is None:
            raise EpisodeSamplingError(f"house {self.house.id!r}: no reachable view point for {category!r}")
        return g

    def draw_field(self, category: str) -> GoalField | None:
        """The pre-3D footprint-rule field the sampler draws starts with (None if it has no cell)."""
        if category not in self._draws:
            try:
                self._draws[category] = footprint_goal_field(self.house, self.grid, category, self.success_distance)
            except EpisodeSamplingError:
                self._draws[category] = None
        return self._draws[category]

    def instances_without_region(self, categories: tuple[str, ...] = TARGET_CATEGORIES) -> dict[str, tuple[int, ...]]:
        """Category of ``categories`` (default: the six targets) -> ids of its instances with no view point
        (categories with none left out)."""
        out: dict[str, tuple[int, ...]] = {}
        for c in self.house.target_categories(categories):
            missing = self.regions(c).missing_ids
            if missing:
                out[c] = missing
        return out


@dataclass(frozen=True)
class RegionGap:
    """Target instances of one category in one house that have no view point.

    Attributes:
        house_id: the house.
        category: the target category.
        instance_ids: the instances without a view point.
        instances: how many instances of the category the house holds.
    """

    house_id: str
    category: str
    instance_ids: tuple[int, ...]
    instances: int


def house_region_gaps(task: HouseTask, categories: tuple[str, ...] = TARGET_CATEGORIES) -> list[RegionGap]:
    """The :class:`RegionGap` of every category of ``categories`` (default: the six) in ``task``'s house that has one."""
    h = task.house
    return [RegionGap(h.id, c, ids, len(h.targets(c))) for c, ids in task.instances_without_region(categories).items()]


def region_census(houses: HouseSource, house_ids: Iterable[str], occupancy: OccupancyConfig = OccupancyConfig(),
                  camera_height: float = 0.88, success_distance: float = 1.0,
                  visibility: VisibilityConfig = VisibilityConfig(),
                  categories: tuple[str, ...] = TARGET_CATEGORIES) -> tuple[int, list[RegionGap]]:
    """Count the instances of ``categories`` (default: the six targets) without a view point over some houses.

    Returns:
        (number of instances looked at, the gaps found), houses in the given order. Each gap is also
        logged at INFO.
    """
    total = 0
    gaps: list[RegionGap] = []
    for hid in dict.fromkeys(house_ids):
        task = HouseTask(houses.get(hid), occupancy, camera_height, success_distance, visibility)
        total += sum(len(task.house.targets(c)) for c in task.house.target_categories(categories))
        found = house_region_gaps(task, categories)
        _log_gaps(found)
        gaps += found
    return total, gaps


def format_region_gaps(total: int, gaps: list[RegionGap]) -> str:
    """A few lines for a terminal: how many of ``total`` target instances lack a view point, and which.

    >>> print(format_region_gaps(12, [RegionGap("h1", "plant", (5, 7), 3)]))
    2 of 12 target instances have no view point
      h1  plant: 2 of 3 (ids 5, 7)
    """
    missing = sum(len(g.instance_ids) for g in gaps)
    lines = [f"{missing} of {total} target instances have no view point"]
    lines += [f"  {g.house_id}  {g.category}: {len(g.instance_ids)} of {g.instances} (ids {', '.join(map(str, g.instance_ids))})"
              for g in gaps]
    return "\n".join(lines)


def _log_gaps(gaps: list[RegionGap]) -> None:
    for g in gaps:
        log.info("house %s: %d of %d %s instances have no view point (ids %s)", g.house_id, len(g.instance_ids),
                 g.instances, g.category, ", ".join(map(str, g.instance_ids)))


def _valid_starts(g: GoalField, comp: NDArray[np.bool_], config: SamplerConfig) -> NDArray[np.bool_]:
    return comp & np.isfinite(g.distance) & (g.distance >= config.min_geodesic) & (g.distance <= config.max_geodesic) \
        & ~g.success


def sample_in_house(task: HouseTask, rng: np.random.Generator, count: int, config: SamplerConfig,
                    id_prefix: str, targets: tuple[str, ...] | None = None) -> list[EpisodeSpec]:
    """Sample up to ``count`` episodes in one house (fewer if the house allows fewer).

    ``targets`` None (the six ObjectNav targets, ``--targets hm3d``): the draws (category, start cell,
    heading) use the footprint-rule fields, as before the 3D view points; each start is measured against
    the 3D view points and, if they make it invalid, replaced from a sub-stream of its own (see the module
    docstring). With ``targets`` (any categories): :func:`sample_open_vocabulary`.
    """
    if targets is not None:
        return sample_open_vocabulary(task, rng, count, config, id_prefix, targets)
    comp = task.grid.largest_component()
    cats: list[tuple[str, GoalField]] = []
    for c in task.house.target_categories():
        d = task.draw_field(c)
        if d is None:
            continue
        ok = comp & np.isfinite(d.distance) & (d.distance >= config.min_geodesic) & (d.distance <= config.max_geodesic)
        if ok.any():
            cats.append((c, d))
    if not cats:
        return []
    out: list[EpisodeSpec] = []
    redrawn = 0
    for k in range(count):
        cat, d = cats[int(rng.integers(len(cats)))]
        ok = comp & np.isfinite(d.distance) & (d.distance >= config.min_geodesic) & (d.distance <= config.max_geodesic)
        ok &= ~d.success
        cells = np.argwhere(ok)
        cell = cells[int(rng.integers(len(cells)))]
        yaw = float(rng.uniform(-math.pi, math.pi))
        fixed = _measure_or_redraw(task, comp, config, cat, cell, f"{id_prefix}-{k}")
        if fixed is None:
            log.warning("house %s: no start valid under the view points for episode %s-%d; skipped",
                        task.house.id, id_prefix, k)
            continue
        cat2, cell2, dist = fixed
        redrawn += int(cat2 != cat or not np.array_equal(cell2, cell))
        xy = task.grid.to_world(cell2)
        out.append(EpisodeSpec(
            episode_id=f"{id_prefix}-{k}",
            house_id=task.house.id,
            start_position=(float(xy[0]), float(xy[1])),
            start_yaw=yaw,
            object_category=cat2,
            geodesic_distance=dist,
        ))
    if redrawn:
        log.info("house %s: %d of %d drawn starts were invalid under the view points and were redrawn",
                 task.house.id, redrawn, count)
    return out


def sample_open_vocabulary(task: HouseTask, rng: np.random.Generator, count: int, config: SamplerConfig,
                           id_prefix: str, targets: tuple[str, ...]) -> list[EpisodeSpec]:
    """Up to ``count`` episodes of the categories ``targets`` in one house, drawn against the 3D view points.

    The candidates are the categories of ``targets`` the house holds (in that order) whose view points
    (:meth:`HouseTask.goal`, the success regions episodes are scored with) leave a valid start on the
    house's largest navigable component: not on a view point, ``min_geodesic`` to ``max_geodesic``
    metres away. A category without one is never drawn in this house (its instances without a view
    point are counted by :func:`house_region_gaps`). Each episode draws a category uniformly among the
    candidates, a start cell uniformly among its valid starts and a heading uniformly in [-pi, pi).
    """
    comp = task.grid.largest_component()
    cats: list[tuple[str, GoalField, NDArray[np.int64]]] = []
    for c in task.house.target_categories(targets):
        try:
            g = task.goal(c)
        except EpisodeSamplingError:
            continue
        cells = np.argwhere(_valid_starts(g, comp, config))
        if len(cells):
            cats.append((c, g, cells))
    out: list[EpisodeSpec] = []
    if not cats:
        return out
    for k in range(count):
        cat, g, cells = cats[int(rng.integers(len(cats)))]
        cell = cells[int(rng.integers(len(cells)))]
        yaw = float(rng.uniform(-math.pi, math.pi))
        xy = task.grid.to_world(cell)
        out.append(EpisodeSpec(f"{id_prefix}-{k}", task.house.id, (float(xy[0]), float(xy[1])), yaw, cat,
                               float(g.distance[cell[0], cell[1]])))
    return out


def _measure_or_redraw(task: HouseTask, comp: NDArray[np.bool_], config: SamplerConfig, cat: str,
                       cell: NDArray[np.int64], key: str) -> tuple[str, NDArray[np.int64], float] | None:
    """(category, start cell, geodesic metres to the view points) for a drawn start.

    The drawn ``cat`` and ``cell`` when valid under the 3D view points; otherwise a start drawn
    uniformly from the valid cells of ``cat`` (or, if it has none, of a category drawn among those
    that have some), with a generator seeded by ``key`` alone. None if no category has a valid start.
    """
    def valid(c: str) -> tuple[GoalField, NDArray[np.bool_]] | None:
        try:
            g = task.goal(c)
        except EpisodeSamplingError:
            return None
        return g, _valid_starts(g, comp, config)

    first = valid(cat)
    if first is not None and first[1][cell[0], cell[1]]:
        return cat, cell, float(first[0].distance[cell[0], cell[1]])
    sub = np.random.default_rng(zlib.crc32(key.encode("utf-8")))
    choice = first if first is not None and first[1].any() else None
    if choice is None:
        others = [(c, v) for c in task.house.target_categories() if (v := valid(c)) is not None and v[1].any()]
        if not others:
            return None
        cat, choice = others[int(sub.integers(len(others)))]
    g, ok = choice
    cells = np.argwhere(ok)
    new = cells[int(sub.integers(len(cells)))]
    return cat, new, float(g.distance[new[0], new[1]])


def sample_episodes(houses: HouseSource, count: int, seed: int, config: SamplerConfig = SamplerConfig(),
                    occupancy: OccupancyConfig = OccupancyConfig(), camera_height: float = 0.88,
                    success_distance: float = SUCCESS_DISTANCE_M,
                    visibility: VisibilityConfig = VisibilityConfig(), targets: tuple[str, ...] | None = None,
                    on_house: Callable[[HouseTask], None] | None = None) -> list[EpisodeSpec]:
    """Sample ``count`` episodes deterministically from ``seed``.

    Args:
        houses: where the houses come from.
        count: how many episodes.
        seed: the sampling seed.
        config: the sampler's settings.
        occupancy: the simulator's occupancy-grid settings (``sim.occupancy``).
        camera_height: metres (``sim.camera_height``): view points are tested for visibility from it.
        success_distance: metres (``sim.success_distance``): the view points the starts are measured to
            are the ones the episodes are scored against.
        visibility: the view-point test (``sim.visibility``), the one the episodes are scored with.
        targets: the categories to draw (``--targets``); None: the six ObjectNav targets with the
            pre-3D draws that keep seeded sets as they were (see :func:`sample_in_house`).
        on_house: called with each house's :class:`HouseTask` once its episodes are drawn (a census of
            its success regions, for example).

    Houses are drawn from ``houses.sample_ids``; a house that yields no episode is skipped (logged).

    Raises:
        EpisodeSamplingError: when too many houses in a row yield nothing.
    """
    if count <= 0:
        return []
    rng = np.random.default_rng(seed)
    per = max(1, config.episodes_per_house)
    out: list[EpisodeSpec] = []
    attempts = 0
    gapped: dict[str, list[RegionGap]] = {}
    budget = 4 * (count // per + 1) + 10
    ids = houses.sample_ids(budget, seed)
    for hid in ids:
        if len(out) >= count:
            break
        attempts += 1
        task = HouseTask(houses.get(hid), occupancy, camera_height, success_distance, visibility)
        n = min(per, count - len(out))
        got = sample_in_house(task, rng, n, config, f"s{seed}-{len(out):05d}", targets)
        if hid not in gapped:
            gapped[hid] = house_region_gaps(task) if targets is None else house_region_gaps(task, targets)
            _log_gaps(gapped[hid])
        if on_house is not None:
            on_house(task)
        if not got:
            log.warning("house %s has no valid episode (no reachable target); skipped", hid)
        # renumber to stable, globally unique ids
        for e in got:
            out.append(EpisodeSpec(f"s{seed}-{len(out):05d}", e.house_id, e.start_position, e.start_yaw,
                                   e.object_category, e.geodesic_distance))
    missing = sum(len(g.instance_ids) for gaps in gapped.values() for g in gaps)
    log.info("sampled %d episodes from %d houses; %d %s instances in them have no view point",
             len(out), len(gapped), missing, "target" if targets is None else "candidate")
    if len(out) < count:
        raise EpisodeSamplingError(f"only {len(out)} of {count} episodes could be sampled from {attempts} houses")
    return out


def save_episodes(episodes: list[EpisodeSpec], path: str | Path) -> None:
    """Write an episode set as gzipped JSON ``{"version", "episodes": [...]}`` (atomically: :mod:`semnav.atomic`)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    others = sorted({e.object_category for e in episodes} - set(TARGET_CATEGORIES))
    data = {"version": FORMAT_VERSION, "episodes": [e.to_json() for e in episodes],
            "categories": list(TARGET_CATEGORIES) + others}
    write_atomic(p, gzip.compress(json.dumps(data).encode("utf-8"), mtime=0))


def load_episodes(path: str | Path, limits: LimitsConfig = LimitsConfig()) -> list[EpisodeSpec]:
    """Read an episode set written by :func:`save_episodes` (gzip or plain JSON), read whole within
    ``limits.document_mb`` (:func:`semnav.bounded.read_json`).

    Raises:
        LimitExceeded: the file is beyond ``limits``.
    """
    data = read_json(path, limits)
    return [EpisodeSpec.from_json(d) for d in data["episodes"]]


__all__ = [
    "EpisodeSpec", "SamplerConfig", "HouseTask", "RegionGap", "format_region_gaps", "house_region_gaps", "region_census",
    "sample_episodes", "sample_in_house", "sample_open_vocabulary", "save_episodes", "load_episodes",
]
