"""Open-vocabulary episode sets: ``--targets`` selections, the OVON-style ``--split`` sets, a census of goals.

* :func:`target_selection` turns ``--targets`` / ``--split`` into what the sampler draws: None for ``hm3d``
  (the six ObjectNav targets, today's sampler), else a tuple of categories, and for the synonym split the
  name each category is given by;
* :func:`sample_selection` samples the episodes (:func:`semnav.sim.episodes.sample_episodes`) and, for the
  synonym split, names each episode's target by its synonym (``EpisodeSpec.target_name``);
* :class:`TargetCensus` counts, over the houses the sampler visited, every selected category's instances,
  those without a reachable view point (never asked for) and the size of the success regions: the run
  folder's ``targets.json``.

The splits are fixed in the shipped table (:mod:`semnav.house_stats`): ``ovon-val-seen`` (categories most
homes hold), ``ovon-val-synonym`` (the same objects named by another word: "couch", "fridge"),
``ovon-val-unseen`` (rare or absent in the counted houses).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from semnav.categories import TARGET_SETS, resolve_targets
from semnav.errors import SemNavError
from semnav.house_stats import SPLIT_NAMES, shipped_stats
from semnav.sim.episodes import EpisodeSpec, HouseTask, SamplerConfig, sample_episodes
from semnav.sim.geodesic import success_region
from semnav.sim.houses import HouseSource
from semnav.sim.occupancy import OccupancyConfig
from semnav.sim.visibility import VisibilityConfig

log = logging.getLogger(__name__)

TARGETS_JSON = "targets.json"
"""What ``eval`` / ``export-habitat-dataset`` write beside the episodes for a selection other than ``hm3d``."""

SMALL_REGION_M2 = 0.5
"""A success region (all view points of one instance) under this many square metres counts as small in
``targets.json``: fewer than two agent footprints (a 0.18 m radius disc is 0.1 m²) of places to stop."""


@dataclass(frozen=True)
class Selection:
    """What ``--targets`` / ``--split`` asked for.

    Attributes:
        spec: the value as given (``"hm3d"``, ``"all"``, ``"sofa,laptop"``, or a split name).
        categories: the categories to draw; None: ``hm3d`` with today's sampler.
        names: category -> the words the agent is given (the synonym split), else empty.
        split: the split's name, or None.
    """

    spec: str
    categories: tuple[str, ...] | None
    names: Mapping[str, str] = field(default_factory=dict)
    split: str | None = None

    @property
    def legacy(self) -> bool:
        """Whether this is ``--targets hm3d``: today's episodes, nothing written beside them."""
        return self.categories is None

    def identity(self) -> dict[str, Any]:
        """What a run folder remembers of the selection (empty for ``hm3d``)."""
        if self.legacy:
            return {}
        return {"targets": self.split or self.spec}


def target_selection(targets: str | None, split: str | None, strict: bool = True) -> Selection:
    """The :class:`Selection` of ``--targets`` (default ``hm3d``) and ``--split``.

    Raises:
        SemNavError: both given, an unknown split; UnknownCategory: (``strict``) a name no category matches.
    """
    if split is not None:
        if targets is not None and targets.strip().lower() != "hm3d":
            raise SemNavError("--split and --targets both choose the targets: give one of them")
        if split not in SPLIT_NAMES:
            raise SemNavError(f"--split {split!r}: expected one of {', '.join(SPLIT_NAMES)}")
        stats = shipped_stats()
        if split == "ovon-val-synonym":
            names = {c: name for name, c in stats.synonym_of.items()}
            return Selection(split, tuple(names), names, split)
        return Selection(split, stats.splits[split], {}, split)
    spec = (targets or "hm3d").strip()
    if spec.lower() == "hm3d":
        return Selection("hm3d", None)
    try:
        cats = resolve_targets(spec, strict)
    except ValueError as e:
        if isinstance(e, SemNavError):
            raise
        raise SemNavError(str(e)) from None
    unknown = [c for c in cats if c not in TARGET_SETS["all"]]
    for name in unknown:
        log.warning("--targets %r is no category of the worlds: no episode can ask for it (kept: --no-strict)", name)
    return Selection(spec, cats)


@dataclass
class TargetCensus:
    """Per category of a selection, over the houses visited: its instances, those with no view point, those
    whose view points all lie off the house's largest navigable component (unreachable from every start),
    and the view-point area of each reachable instance (square metres). Filled by :meth:`add`, a sampler hook."""

    categories: tuple[str, ...]
    houses: list[str] = field(default_factory=list)
    instances: dict[str, int] = field(default_factory=dict)
    missing: dict[str, int] = field(default_factory=dict)
    unreachable: dict[str, int] = field(default_factory=dict)
    areas: dict[str, list[float]] = field(default_factory=dict)

    def add(self, task: HouseTask) -> None:
        """Count one house's instances of the selected categories."""
        self.houses.append(task.house.id)
        grid = task.grid
        comp = grid.largest_component()
        cell_m2 = grid.resolution ** 2
        for c in task.house.target_categories(self.categories):
            for ob in task.house.targets(c):
                region = success_region(grid, ob, task.success_distance, task.scene)
                self.instances[c] = self.instances.get(c, 0) + 1
                if not region.any():
                    self.missing[c] = self.missing.get(c, 0) + 1
                elif not (region & comp).any():
                    self.unreachable[c] = self.unreachable.get(c, 0) + 1
                else:
                    self.areas.setdefault(c, []).append(float((region & comp).sum()) * cell_m2)

    def to_json(self, selection: Selection) -> dict[str, Any]:
        """The ``targets.json`` of a run: totals, then one row per category held by a visited house."""
        per: dict[str, Any] = {}
        for c in self.categories:
            if c not in self.instances:
                continue
            a = np.asarray(self.areas.get(c, []), dtype=np.float64)
            per[c] = {"instances": self.instances[c], "without_view_point": self.missing.get(c, 0),
                      "unreachable": self.unreachable.get(c, 0),
                      "median_region_m2": round(float(np.median(a)), 3) if a.size else None,
                      "small_regions": int(np.sum(a < SMALL_REGION_M2))}
        return {"targets": selection.spec, "split": selection.split, "houses": len(self.houses),
                "categories": len(self.categories), "categories_present": len(per),
                "instances": int(sum(self.instances.values())),
                "without_view_point": int(sum(self.missing.values())),
                "unreachable": int(sum(self.unreachable.values())),
                "small_region_m2": SMALL_REGION_M2, "per_category": per}


def sample_selection(selection: Selection, houses: HouseSource, count: int, seed: int, config: SamplerConfig,
                     occupancy: OccupancyConfig, camera_height: float, success_distance: float,
                     visibility: VisibilityConfig) -> tuple[list[EpisodeSpec], TargetCensus | None]:
    """``count`` episodes of ``selection`` from ``seed`` and, for a selection other than ``hm3d``, its census.

    The synonym split's episodes name their target by the split's synonym (``target_name``); their
    ``object_category`` is the category, whose instances are the goals.
    """
    if selection.legacy:
        return sample_episodes(houses, count, seed, config, occupancy, camera_height, success_distance,
                               visibility), None
    assert selection.categories is not None
    census = TargetCensus(selection.categories)
    episodes = sample_episodes(houses, count, seed, config, occupancy, camera_height, success_distance, visibility,
                               targets=selection.categories, on_house=census.add)
    if selection.names:
        episodes = [replace(e, target_name=selection.names.get(e.object_category, "")) for e in episodes]
    return episodes, census


def census_line(data: Mapping[str, Any]) -> str:
    """One line for the terminal about a ``targets.json``."""
    lost = data["without_view_point"] + data["unreachable"]
    return (f"targets {data['targets']}: {data['categories_present']} of {data['categories']} categories held by the "
            f"{data['houses']} houses visited; {lost} of {data['instances']} instances have no reachable view point "
            f"({data['without_view_point']} none at all) and are never asked for (details in {TARGETS_JSON})")


__all__ = ["SMALL_REGION_M2", "TARGETS_JSON", "Selection", "TargetCensus", "census_line", "sample_selection",
           "target_selection"]
