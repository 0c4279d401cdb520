"""Episodes for any category of a house (issue 29, item 1): sampled against the 3D view points, a category
without a reachable view point never drawn, and the census of instances that have none."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.datasets.ovon import TargetCensus, sample_selection, target_selection
from semnav.errors import EpisodeSamplingError, SemNavError, UnknownCategory
from semnav.sim.episodes import (
    EpisodeSpec,
    HouseTask,
    SamplerConfig,
    load_episodes,
    sample_episodes,
    save_episodes,
)
from semnav.sim.house import House, HouseObject
from semnav.sim.houses import HouseList
from semnav.sim.occupancy import OccupancyConfig
from semnav.sim.task import ObjectNavTask
from semnav.sim.visibility import VisibilityConfig


def _house() -> House:
    """two_room_house plus a table with a laptop on it (west room) and a credit card shut inside a safe (east)."""
    h = two_room_house()
    extra = (
        HouseObject(3, "table", (2.0, 3.0, 0.375), (1.0, 0.6, 0.75), room_id="west"),
        HouseObject(4, "laptop", (2.0, 3.0, 0.77), (0.35, 0.25, 0.03), room_id="west"),
        HouseObject(5, "safe", (5.0, 0.6, 0.3), (0.6, 0.6, 0.6), room_id="east"),
        HouseObject(6, "credit_card", (5.0, 0.6, 0.3), (0.09, 0.05, 0.01), room_id="east"),
    )
    return dataclasses.replace(h, objects=h.objects + extra).validate()


def _sample(n: int, targets: tuple[str, ...] | None, seed: int = 0) -> list[EpisodeSpec]:
    return sample_episodes(HouseList([_house()]), n, seed, SamplerConfig(episodes_per_house=n), targets=targets)


def test_a_non_hm3d_category_is_sampled_with_its_view_points() -> None:
    eps = _sample(6, ("laptop",))
    assert len(eps) == 6 and {e.object_category for e in eps} == {"laptop"}
    task = HouseTask(_house())
    goal = task.goal("laptop")
    assert goal.success.sum() > 0  # the laptop on the table is seen over it, in 3D
    comp = task.grid.largest_component()
    for e in eps:
        xy = np.array(e.start_position)
        cell = task.grid.to_cell(xy)
        assert comp[cell[0], cell[1]] and not goal.is_success(xy)
        assert e.geodesic_distance == pytest.approx(goal.distance_at(xy))
        assert 1.0 <= e.geodesic_distance <= 30.0 and math.isfinite(e.start_yaw)
    assert _sample(6, ("laptop",)) == eps  # seeded
    obs = ObjectNavTask()
    obs._episode = eps[0]
    from semnav.categories import SEMANTIC_ID

    assert int(obs.observation()["objectgoal"][0]) == SEMANTIC_ID["laptop"]


def test_a_category_without_a_view_point_is_never_drawn_and_is_counted() -> None:
    task = HouseTask(_house())
    assert task.regions("credit_card").missing_ids == (6,)  # shut inside the safe
    eps = _sample(8, ("credit_card", "laptop", "bed"))
    cats = {e.object_category for e in eps}
    assert "credit_card" not in cats and cats <= {"laptop", "bed"}
    with pytest.raises(EpisodeSamplingError):
        _sample(2, ("credit_card",))
    census = TargetCensus(("credit_card", "laptop", "bed", "sofa"))
    census.add(task)
    data = census.to_json(target_selection("credit_card,laptop,bed,sofa", None))
    assert data["instances"] == 3 and data["without_view_point"] == 1 and data["categories_present"] == 3
    assert data["per_category"]["credit_card"]["median_region_m2"] is None
    assert data["per_category"]["laptop"]["median_region_m2"] > 0


def test_episode_files_carry_the_category_string_and_target_name(tmp_path) -> None:  # type: ignore[no-untyped-def]
    eps = _sample(3, ("laptop", "table"))
    named = [dataclasses.replace(eps[0], target_name="notebook computer"), *eps[1:]]
    save_episodes(named, tmp_path / "e.json.gz")
    assert load_episodes(tmp_path / "e.json.gz") == named
    assert named[0].target == "notebook computer" and named[1].target == named[1].object_category
    assert "target_name" not in eps[1].to_json()  # only when set: today's episode files stay as they were


def test_hm3d_keeps_todays_sampler() -> None:
    houses = HouseList([_house()])
    legacy = sample_episodes(houses, 4, 3, SamplerConfig(episodes_per_house=4))
    sel = target_selection(None, None)
    assert sel.legacy and sel.identity() == {}
    got, census = sample_selection(sel, houses, 4, 3, SamplerConfig(episodes_per_house=4), OccupancyConfig(),
                                   0.88, 1.0, VisibilityConfig())
    assert got == legacy and census is None
    assert {e.object_category for e in legacy} <= {"bed", "chair"}


def test_selections_of_targets_and_splits() -> None:
    assert target_selection("Couch,TV", None).categories == ("sofa", "tv_monitor")
    assert target_selection("Couch", None).categories == target_selection("sofa", None).categories
    with pytest.raises(UnknownCategory):
        target_selection("spaceship", None)
    assert target_selection("sofa,spaceship", None, strict=False).categories == ("sofa", "spaceship")
    with pytest.raises(SemNavError, match="--split and --targets"):
        target_selection("all", "ovon-val-seen")
    syn = target_selection(None, "ovon-val-synonym")
    assert syn.names["sofa"] == "couch" and syn.categories is not None and "sofa" in syn.categories
    houses = HouseList([_house()])
    eps, census = sample_selection(target_selection(None, "ovon-val-synonym"), houses, 3, 0,
                                   SamplerConfig(episodes_per_house=3), OccupancyConfig(), 0.88, 1.0, VisibilityConfig())
    assert census is not None and all(e.target_name == syn.names[e.object_category] for e in eps)
