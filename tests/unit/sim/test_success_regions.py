"""Success regions as Habitat defines them: view points seen in 3D from camera height.

Small hand-made rooms (a 4 m x 4 m room, walls 2.5 m tall and 0.1 m thick) hold the cases of issue 12:
objects on furniture, a view through a wall, a view blocked by a tall wardrobe. The last tests read the
shared ProcTHOR houses and skip when ``../shared/data/procthor`` is absent.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from tests.houses import two_room_house

import semnav.sim.episodes as episodes
from semnav._compat import strict_zip
from semnav.sim.episodes import HouseTask, SamplerConfig, format_region_gaps, region_census, sample_episodes
from semnav.sim.geodesic import candidate_cells, footprint_success_region, goal_field, success_region
from semnav.sim.house import House, HouseObject, Room, Wall
from semnav.sim.houses import HouseList
from semnav.sim.occupancy import build_occupancy
from semnav.sim.visibility import (
    BoxSet,
    VisibilityConfig,
    VisibilityScene,
    footprint_distance,
    in_view,
    object_samples,
    segments_blocked,
)

PROCTHOR_DIR = Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "procthor"
needs_data = pytest.mark.skipif(
    not (PROCTHOR_DIR / "asset_sizes.json").is_file(),
    reason=f"shared ProcTHOR data not found at {PROCTHOR_DIR.resolve()}",
)

FACE_SOUTH = -math.pi / 2  # a front-facing object (front = local +x) turned to face -y


def room_house(*objects: HouseObject, hid: str = "room") -> House:
    """One 4 m x 4 m living room, x and y in [0, 4], holding ``objects``."""
    t = 0.1
    walls = (
        Wall("s", (-0.05, 0.0), (4.05, 0.0), t, 2.5, rooms=("r",)),
        Wall("n", (-0.05, 4.0), (4.05, 4.0), t, 2.5, rooms=("r",)),
        Wall("w", (0.0, -0.05), (0.0, 4.05), t, 2.5, rooms=("r",)),
        Wall("e", (4.0, -0.05), (4.0, 4.05), t, 2.5, rooms=("r",)),
    )
    room = Room("r", "living_room", ((0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)))
    return House(hid, (room,), walls, tuple(objects), source="test").validate()


def region_of(house: House, iid: int) -> tuple[np.ndarray, HouseTask]:
    task = HouseTask(house)
    ob = next(o for o in house.objects if o.instance_id == iid)
    return success_region(task.grid, ob, 1.0, task.scene), task


def at(task: HouseTask, region: np.ndarray, x: float, y: float) -> bool:
    c = task.grid.to_cell(np.array([x, y]))
    return bool(region[c[0], c[1]])


def is_candidate(task: HouseTask, obj: HouseObject, x: float, y: float) -> bool:
    """Navigable and within 1 m of the object's box: only visibility decides."""
    c = task.grid.to_cell(np.array([x, y]))
    return bool(task.grid.navigable[c[0], c[1]]) and float(footprint_distance(obj, task.grid.to_world(c))) <= 1.0


# ------------------------------------------------------------------------------ objects on furniture
DRESSER = HouseObject(1, "dresser", (2.0, 3.7, 0.5), (0.5, 1.2, 1.0), yaw=FACE_SOUTH)  # y in [3.45, 3.95], 1 m tall
PLANT_ON_DRESSER = HouseObject(2, "plant", (2.0, 3.7, 1.25), (0.3, 0.3, 0.5))  # z in [1.0, 1.5]


def test_plant_on_a_dresser_has_view_points() -> None:
    house = room_house(DRESSER, PLANT_ON_DRESSER)
    region, task = region_of(house, 2)
    # the 2D rule saw the dresser (spanning the camera height) in the way from everywhere
    assert not footprint_success_region(task.grid, PLANT_ON_DRESSER, 1.0).any()
    assert region.sum() > 100
    assert at(task, region, 2.0, 2.9)  # 0.55 m in front of the dresser
    assert at(task, region, 1.3, 3.0)
    g = goal_field(house, task.grid, "plant", 1.0, task.scene)
    assert g.instance_ids == (2,) and g.missing_ids == ()
    assert g.is_success(np.array([2.0, 2.9]))
    assert g.distance_at(np.array([2.0, 1.0])) == pytest.approx(1.55, abs=0.06)  # to the rim, 1 m from y = 3.55


def test_support_blocks_only_where_it_is_in_the_way() -> None:
    """A small plant on a 1.3 m cabinet: hidden behind the cabinet's top edge close up, seen from farther."""
    cabinet = HouseObject(1, "cabinet", (2.0, 3.7, 0.65), (0.5, 1.2, 1.3), yaw=FACE_SOUTH)
    plant = HouseObject(2, "plant", (2.0, 3.7, 1.4), (0.2, 0.2, 0.2))  # z in [1.3, 1.5]
    region, task = region_of(room_house(cabinet, plant), 2)
    assert is_candidate(task, plant, 2.0, 3.2) and is_candidate(task, plant, 2.0, 2.65)
    assert not at(task, region, 2.0, 3.2)  # 0.25 m from the front: the top edge hides the plant
    assert at(task, region, 2.0, 2.65)  # 0.8 m from the front: seen over it


def test_tv_on_a_stand_has_view_points() -> None:
    stand = HouseObject(1, "tv_stand", (2.0, 3.725, 0.275), (0.45, 1.4, 0.55), yaw=FACE_SOUTH)
    tv = HouseObject(2, "tv_monitor", (2.0, 3.75, 0.875), (0.1, 1.1, 0.65), yaw=FACE_SOUTH)  # z in [0.55, 1.2]
    region, task = region_of(room_house(stand, tv), 2)
    assert region.sum() > 100
    assert at(task, region, 2.0, 2.9) and at(task, region, 1.0, 3.2)


def test_wall_tv_above_a_sofa_has_view_points() -> None:
    """A tv hung over a sofa that spans the camera height (the ProcTHOR living-room case)."""
    sofa = HouseObject(1, "sofa", (2.0, 3.5, 0.45), (0.9, 2.0, 0.9), yaw=FACE_SOUTH)  # y in [3.05, 3.95]
    tv = HouseObject(2, "tv_monitor", (2.0, 3.9, 1.9), (0.08, 1.1, 0.65), yaw=FACE_SOUTH)  # z in [1.575, 2.225]
    region, task = region_of(room_house(sofa, tv), 2)
    assert not footprint_success_region(task.grid, tv, 1.0).any()  # the 2D rule: the sofa is in the way
    assert region.sum() > 50
    assert at(task, region, 0.7, 3.5) and at(task, region, 3.3, 3.5)  # beside the sofa, seen over its arms


def test_chair_partly_under_a_table_has_view_points() -> None:
    table = HouseObject(1, "table", (2.0, 2.0, 0.375), (1.2, 0.8, 0.75))  # y in [1.6, 2.4]
    chair = HouseObject(2, "chair", (2.0, 2.45, 0.45), (0.45, 0.45, 0.9), yaw=FACE_SOUTH)  # half under the top
    region, task = region_of(room_house(table, chair), 2)
    assert region.sum() > 100
    assert at(task, region, 2.0, 3.3)  # behind its back
    assert at(task, region, 1.0, 2.4)  # beside the table


# ------------------------------------------------------------------------------ occlusion
def test_point_behind_a_wall_is_not_a_view_point() -> None:
    """A chair 0.25 m from the wall between two rooms; a point 0.65 m away on the wall's other side."""
    h = two_room_house()
    chair = HouseObject(2, "chair", (3.5, 0.8, 0.45), (0.5, 0.5, 0.9), room_id="west")
    house = replace(h, objects=(h.objects[0], chair)).validate()
    region, task = region_of(house, 2)
    assert is_candidate(task, chair, 4.4, 0.8)
    assert not at(task, region, 4.4, 0.8)
    assert at(task, region, 2.6, 0.8)  # as far on its own side
    pts = task.grid.to_world(np.argwhere(region))
    assert not np.any((pts[:, 0] > 4.05) & (pts[:, 1] < 1.5))  # nothing behind the wall's solid part


def test_tall_wardrobe_blocks_the_view() -> None:
    chair = HouseObject(1, "chair", (2.0, 2.0, 0.45), (0.5, 0.5, 0.9))  # x in [1.75, 2.25]
    wardrobe = HouseObject(2, "wardrobe", (2.6, 2.0, 1.0), (0.3, 1.2, 2.0))  # x in [2.45, 2.75], y in [1.4, 2.6]
    open_region, open_task = region_of(room_house(chair), 1)
    region, task = region_of(room_house(chair, wardrobe), 1)
    assert is_candidate(task, chair, 3.1, 2.0)
    assert at(open_task, open_region, 3.1, 2.0)  # without the wardrobe it is a view point
    assert not at(task, region, 3.1, 2.0)
    assert at(task, region, 2.0, 3.0) and at(task, region, 1.2, 2.0)
    assert region.sum() < open_region.sum()


def test_object_inside_a_closed_cabinet_has_no_view_point() -> None:
    cabinet = HouseObject(1, "wardrobe", (2.0, 2.0, 1.0), (0.6, 1.0, 2.0))
    plant = HouseObject(2, "plant", (2.0, 2.0, 0.5), (0.25, 0.25, 0.4))
    region, task = region_of(room_house(cabinet, plant), 2)
    assert len(candidate_cells(task.grid, plant, 1.0)) > 100
    assert not region.any()


# ------------------------------------------------------------------------------ building blocks
def test_segments_blocked_by_oriented_boxes() -> None:
    # one box 1 m x 0.2 m x 1 m centred at (0, 0, 0.5), turned 90 degrees: it spans y in [-0.5, 0.5]
    boxes = BoxSet.from_arrays(np.array([[0.0, 0.0, 0.5]]), np.array([[0.5, 0.1, 0.5]]), np.array([math.pi / 2]),
                               np.array([7]))
    a = np.array([[-1.0, 0.4, 0.5], [-1.0, 0.6, 0.5], [-1.0, 0.0, 1.2], [-1.0, 0.0, 0.5], [0.2, 0.0, 0.5]])
    b = np.array([[1.0, 0.4, 0.5], [1.0, 0.6, 0.5], [1.0, 0.0, 1.2], [-0.1, 0.0, 0.5], [1.0, 0.0, 0.5]])
    assert segments_blocked(a, b, boxes).tolist() == [True, False, False, False, False]
    # a segment that ends on the box's top face is not blocked by it
    assert not segments_blocked(np.array([[-1.0, 0.0, 1.5]]), np.array([[0.0, 0.0, 1.0]]), boxes)[0]
    assert boxes.lo[0] == pytest.approx([-0.1, -0.5, 0.0]) and boxes.hi[0] == pytest.approx([0.1, 0.5, 1.0])


def test_in_view_uses_the_tilted_fields_of_view() -> None:
    cam = np.array([[0.0, 0.0, 0.88]])
    target = np.array([1.0, 0.0])
    pts = np.array([[1.0, 0.0, 0.3],   # 30 degrees down: in the straight view
                    [0.3, 0.0, 0.0],   # 71 degrees down: beyond 30 + 31.7
                    [0.5, 0.0, 0.0],   # 60 degrees down: in the tilted view only
                    [1.0, 1.0, 0.88],  # 45 degrees to the side: beyond half of 79
                    [-1.0, 0.0, 0.88]])  # behind
    assert in_view(cam, pts, target).tolist() == [[True, False, True, False, False]]
    straight = VisibilityConfig(tilts_deg=(0.0,))
    assert in_view(cam, pts, target, straight).tolist() == [[True, False, False, False, False]]


def test_object_samples_lie_inside_the_drawn_parts() -> None:
    plant = HouseObject(2, "plant", (2.0, 3.7, 1.25), (0.3, 0.3, 0.5), yaw=0.4)
    pts = object_samples(plant, VisibilityConfig(max_samples=500))
    assert len(pts) == 15 * 5  # pot, soil and three foliage blobs; the 4 cm stem carries none
    assert len(object_samples(plant)) == VisibilityConfig().max_samples
    assert np.all(footprint_distance(plant, pts[:, :2]) == 0.0)
    assert np.all((pts[:, 2] > plant.z_min) & (pts[:, 2] < plant.z_max))
    scene = VisibilityScene(room_house(PLANT_ON_DRESSER))
    assert scene.boxes.owner.tolist().count(2) == 6  # pot, soil, stem, three foliage blobs


def test_doctests() -> None:
    import doctest

    result = doctest.testmod(episodes)
    assert result.attempted >= 1 and result.failed == 0


def test_success_region_without_a_scene_warns_and_uses_the_footprint_rule() -> None:
    house = room_house(DRESSER, PLANT_ON_DRESSER)
    grid = build_occupancy(house)
    with pytest.warns(DeprecationWarning):
        old = success_region(grid, PLANT_ON_DRESSER, 1.0)
    assert not old.any()
    assert success_region(grid, PLANT_ON_DRESSER, 1.0, house).any()


# ------------------------------------------------------------------------------ the sampler
def test_region_census_counts_instances_without_view_points(caplog) -> None:
    cabinet = HouseObject(1, "wardrobe", (2.0, 2.0, 1.0), (0.6, 1.0, 2.0))
    hidden = HouseObject(2, "plant", (2.0, 2.0, 0.5), (0.25, 0.25, 0.4))
    seen = HouseObject(3, "plant", (0.6, 0.6, 0.3), (0.3, 0.3, 0.6))
    chair = HouseObject(4, "chair", (3.0, 3.2, 0.45), (0.5, 0.5, 0.9))
    house = room_house(cabinet, hidden, seen, chair)
    task = HouseTask(house)
    assert task.instances_without_region() == {"plant": (2,)}
    assert task.goal("plant").instance_ids == (3,) and task.goal("plant").missing_ids == (2,)
    with caplog.at_level(logging.INFO, logger="semnav.sim.episodes"):
        total, gaps = region_census(HouseList([house]), [house.id])
    assert total == 3
    assert [(g.house_id, g.category, g.instance_ids, g.instances) for g in gaps] == [("room", "plant", (2,), 2)]
    assert "1 of 2 plant instances have no view point (ids 2)" in caplog.text
    assert format_region_gaps(total, gaps).splitlines() == ["1 of 3 target instances have no view point",
                                                            "  room  plant: 1 of 2 (ids 2)"]
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="semnav.sim.episodes"):
        sample_episodes(HouseList([house]), 3, seed=0, config=SamplerConfig(episodes_per_house=3))
    assert "3 episodes from 1 houses; 1 target instances in them have no view point" in caplog.text


def _footprint_rule_draws(task: HouseTask, seed: int, count: int, config: SamplerConfig) -> list[tuple[str, tuple[int, int], float]]:
    """The pre-3D sampler's draws, written out: (category, start cell, yaw) per episode."""
    rng = np.random.default_rng(seed)
    comp = task.grid.largest_component()
    cats = []
    for c in task.house.target_categories():
        d = task.draw_field(c)
        if d is not None:
            ok = comp & np.isfinite(d.distance) & (d.distance >= config.min_geodesic) & (d.distance <= config.max_geodesic)
            if ok.any():
                cats.append((c, d))
    out = []
    for _ in range(count):
        c, d = cats[int(rng.integers(len(cats)))]
        ok = comp & np.isfinite(d.distance) & (d.distance >= config.min_geodesic) & (d.distance <= config.max_geodesic)
        cells = np.argwhere(ok & ~d.success)
        cell = cells[int(rng.integers(len(cells)))]
        out.append((c, (int(cell[0]), int(cell[1])), float(rng.uniform(-math.pi, math.pi))))
    return out


def test_sampler_keeps_the_footprint_rule_draws_and_measures_to_view_points() -> None:
    """The plant on the dresser has no footprint-rule cell: plant episodes are drawn for the floor plant, as
    before; their starts are kept where still valid, redrawn where the dresser plant's view points make them
    invalid, and every geodesic distance is measured to the 3D view points."""
    floor_plant = HouseObject(3, "plant", (0.5, 0.5, 0.3), (0.3, 0.3, 0.6))
    chair = HouseObject(4, "chair", (3.4, 0.6, 0.45), (0.5, 0.5, 0.9))
    house = room_house(DRESSER, PLANT_ON_DRESSER, floor_plant, chair)
    config = SamplerConfig(episodes_per_house=40, min_geodesic=1.0)
    eps = sample_episodes(HouseList([house]), 40, seed=5, config=config)
    task = HouseTask(house)
    ref = _footprint_rule_draws(task, 5, 40, config)
    assert [e.object_category for e in eps] == [r[0] for r in ref]
    assert [e.start_yaw for e in eps] == [r[2] for r in ref]
    kept = redrawn = 0
    for e, (_, cell, _) in strict_zip(eps, ref):
        g = task.goal(e.object_category)
        start = np.array(e.start_position)
        assert g.distance_at(start) == pytest.approx(e.geodesic_distance)
        assert e.geodesic_distance >= 1.0 and not g.is_success(start)
        if tuple(task.grid.to_cell(start)) == cell:
            kept += 1
        else:
            redrawn += 1
            ok_before = task.draw_field(e.object_category)
            assert ok_before is not None
            c = np.array(cell)
            assert g.distance[c[0], c[1]] < 1.0  # redrawn only because the 3D view points made it invalid
    assert kept > 20 and redrawn >= 1
    plant = [e for e in eps if e.object_category == "plant"]
    old = task.draw_field("plant")
    assert old is not None and plant
    # the dresser plant is a goal now: some plant episodes are shorter than to the floor plant alone
    assert any(e.geodesic_distance < old.distance_at(np.array(e.start_position)) - 0.5 for e in plant)


# ------------------------------------------------------------------------------ the shared ProcTHOR houses
@pytest.fixture(scope="module")
def hallway_houses() -> list[House]:
    from semnav.datasets.procthor.load import load_houses

    return list(load_houses(PROCTHOR_DIR / "procthor-gen-hallway10.jsonl.gz", PROCTHOR_DIR / "asset_sizes.json").houses)


@needs_data
def test_procthor_hallway_houses_give_every_target_a_view_point(hallway_houses: list[House]) -> None:
    """Before 3D view points 5 of these houses' target instances (plants on counters and dressers) had none."""
    src = HouseList(hallway_houses)
    total, gaps = region_census(src, [h.id for h in hallway_houses])
    assert total > 80
    assert gaps == []
    h = src.get("procthor-gen-hallway10#2")
    plant = next(o for o in h.objects if o.instance_id == 56)  # a houseplant standing on a kitchen counter
    task = HouseTask(h)
    assert not footprint_success_region(task.grid, plant, 1.0).any()
    region = success_region(task.grid, plant, 1.0, task.scene)
    assert (region & task.grid.largest_component()).any()
