"""Tests of the seeded procedural house generator (semnav.sim.procedural) and its top-down plot.

The navigability test re-implements the rule independently of the generator: exact shapely buffers of
walls and furniture instead of the generator's per-room raster, over the whole house at once.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from semnav._compat import strict_zip
from semnav.categories import ROOM_TYPES, TARGET_CATEGORIES
from semnav.errors import ConfigError
from semnav.sim.house import House, HouseObject, Wall
from semnav.sim.procedural import ProceduralConfig, generate_house

SEEDS = range(50)
RADIUS = 0.18
RES = 0.05


@pytest.fixture(scope="module")
def houses() -> list[House]:
    return [generate_house(s) for s in SEEDS]


# ----------------------------------------------------------------------------- helpers
def _fp(o: HouseObject) -> Polygon:
    return Polygon(o.footprint())


def _front(o: HouseObject) -> np.ndarray:
    return np.array([math.cos(o.yaw), math.sin(o.yaw)])


def _wall_boxes(w: Wall, max_bottom: float = 0.9) -> list[Polygon]:
    """Solid wall pieces starting below ``max_bottom`` as floor polygons (door holes left open)."""
    p0, d = np.asarray(w.start, dtype=float), w.direction
    n = np.array([-d[1], d[0]]) * w.thickness / 2.0
    out = []
    for s0, s1, z0, _z1 in w.solid_pieces():
        if z0 < max_bottom:
            a, b = p0 + d * s0, p0 + d * s1
            out.append(Polygon([a + n, b + n, b - n, a - n]))
    return out


def _full_wall_box(w: Wall) -> Polygon:
    p0, p1, d = np.asarray(w.start, dtype=float), np.asarray(w.end, dtype=float), w.direction
    n = np.array([-d[1], d[0]]) * w.thickness / 2.0
    return Polygon([p0 + n, p1 + n, p1 - n, p0 - n])


def _door_centres(h: House) -> list[tuple[str, np.ndarray]]:
    out = []
    for w in h.walls:
        for o in w.openings:
            if o.kind == "door":
                out.append((o.id, np.asarray(w.start) + w.direction * (o.start + o.end) / 2.0))
    return out


def _stands_on(top: HouseObject, base: HouseObject) -> bool:
    return abs(top.z_min - base.z_max) < 1e-6 and _fp(base).buffer(1e-6).contains(_fp(top))


def _free_space(h: House) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centres (X, Y) and the free mask: floor eroded by RADIUS minus obstacles dilated by RADIUS."""
    x0, y0, x1, y1 = h.bounds(margin=0.3)
    xs = x0 + (np.arange(int(math.ceil((x1 - x0) / RES))) + 0.5) * RES
    ys = y0 + (np.arange(int(math.ceil((y1 - y0) / RES))) + 0.5) * RES
    X, Y = np.meshgrid(xs, ys)
    floor = unary_union([r.shape() for r in h.rooms])
    obstacles = [b for w in h.walls for b in _wall_boxes(w)] + [_fp(o) for o in h.objects if o.z_min < 0.9]
    blocked = unary_union([p.buffer(RADIUS) for p in obstacles])
    free = shapely.contains_xy(floor.buffer(-RADIUS), X, Y) & ~shapely.contains_xy(blocked, X, Y)
    return X, Y, free


# ----------------------------------------------------------------------------- config and determinism
@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_rooms": 6, "max_rooms": 4},
        {"min_rooms": 2},
        {"max_rooms": 13},
        {"min_area": 100.0, "max_area": 50.0},
        {"door_slack": (0.1, 0.2)},
        {"door_slack": (0.64, 0.54)},
        {"door_slack": (0.9, 1.1)},
        {"window_prob": 1.5},
        {"clutter": -0.1},
        {"hallway_width": (0.5, 0.8)},
        {"window_bottom": 2.2, "window_top": 2.0},
    ],
)
def test_bad_config_raises(kwargs: dict) -> None:
    with pytest.raises(ConfigError, match="ProceduralConfig"):
        ProceduralConfig(**kwargs)


def test_impossible_area_range_raises() -> None:
    cfg = ProceduralConfig(min_rooms=10, max_rooms=10, min_area=20.0, max_area=40.0, max_layout_attempts=30)
    with pytest.raises(ConfigError, match="no floor plan"):
        generate_house(1, cfg)


@pytest.mark.parametrize("seed", [0, 7, 123456789])
def test_same_seed_same_house(seed: int) -> None:
    a, b = generate_house(seed), generate_house(seed)
    assert a.id == b.id == f"proc-{seed}"
    assert a.rooms == b.rooms
    assert a.walls == b.walls
    assert a.objects == b.objects
    assert a == b


def test_different_seeds_differ(houses: list[House]) -> None:
    layouts = {h.rooms for h in houses[:20]}
    assert len(layouts) == 20
    furnishings = {h.objects for h in houses[:20]}
    assert len(furnishings) == 20


def test_config_changes_house() -> None:
    base = generate_house(3)
    bare = generate_house(3, replace(ProceduralConfig(), clutter=0.0, plant_prob=0.0))
    distractors = {"shelf", "bookshelf", "cabinet", "lamp", "other", "washing_machine", "wardrobe", "dresser"}
    assert sum(o.category in distractors for o in bare.objects) < sum(o.category in distractors for o in base.objects)


# ----------------------------------------------------------------------------- layout
def test_rooms_and_area(houses: list[House]) -> None:
    counts = set()
    for h in houses:
        assert h.validate() is h
        assert h.source == "procedural"
        assert 3 <= len(h.rooms) <= 10, h.id
        assert 30.0 <= h.floor_area() <= 200.0, (h.id, h.floor_area())
        types = [r.room_type for r in h.rooms]
        assert set(types) <= set(ROOM_TYPES)
        assert types.count("living_room") == 1 and "bedroom" in types and "bathroom" in types, (h.id, types)
        assert ("hallway" in types) == (len(h.rooms) >= 4), (h.id, types)
        assert types.count("bathroom") <= 1 + (types.count("bedroom") - 1) // 2, (h.id, types)
        counts.add(len(h.rooms))
        # rooms tile without overlap
        shapes = [r.shape() for r in h.rooms]
        assert abs(unary_union(shapes).area - sum(s.area for s in shapes)) < 1e-6
    assert len(counts) >= 6, counts
    assert min(counts) == 3 and max(counts) == 10


def test_room_dimensions(houses: list[House]) -> None:
    for h in houses:
        for r in h.rooms:
            a = np.asarray(r.polygon)
            w, d = a.max(axis=0) - a.min(axis=0)
            short = min(w, d)
            if r.room_type == "hallway":
                assert 1.2 - 1e-6 <= short <= 1.6 + 1e-6, (h.id, r.id, short)
            else:
                assert short >= 2.4 - 1e-6, (h.id, r.id, r.room_type, short)
            if r.room_type == "bathroom":
                assert r.shape().area <= 14.0, (h.id, r.id, r.shape().area)


def test_walls_enclose_rooms_without_gaps(houses: list[House]) -> None:
    for h in houses[:20]:
        walls = unary_union([_full_wall_box(w) for w in h.walls])
        # every room boundary lies inside wall boxes, corners included (mitred band of 0.045 m)
        for r in h.rooms:
            band = r.shape().exterior.buffer(0.045, join_style="mitre")
            assert walls.covers(band), (h.id, r.id, band.difference(walls).area)
        outer = unary_union([r.shape() for r in h.rooms]).exterior.buffer(0.045, join_style="mitre")
        assert walls.covers(outer), h.id
        for w in h.walls:
            assert w.thickness == pytest.approx(0.1) and w.height == pytest.approx(2.5)
            mid = Point((np.asarray(w.start) + np.asarray(w.end)) / 2.0)
            touching = {r.id for r in h.rooms if r.shape().exterior.distance(mid) < 1e-6}
            assert set(w.rooms) == touching, (h.id, w.id, w.rooms, touching)


def test_doors_connect_every_room(houses: list[House]) -> None:
    for h in houses:
        shapes = h.room_shapes()
        adj: dict[str, list[str]] = {r.id: [] for r in h.rooms}
        for w in h.walls:
            for o in w.openings:
                if o.kind != "door":
                    assert not o.passable
                    continue
                assert o.passable and o.bottom == 0.0 and o.top == pytest.approx(2.05)
                a, b = o.rooms
                assert set(o.rooms) == set(w.rooms), (h.id, o.id)
                adj[a].append(b)
                adj[b].append(a)
                # the door lies on the shared boundary, clear of its ends
                shared = shapes[a].boundary.intersection(shapes[b].boundary)
                shared = shapely.line_merge(shared) if shared.geom_type == "MultiLineString" else shared
                assert isinstance(shared, LineString), (h.id, o.id, shared.geom_type)
                p = np.asarray(w.start) + w.direction * o.start
                q = np.asarray(w.start) + w.direction * o.end
                ends = [Point(c) for c in shared.coords]
                margin = 0.05 - 1e-6 if o.id.startswith("arch") else 0.3 - 1e-6
                for pt in (Point(p), Point(q)):
                    assert shared.distance(pt) < 1e-6, (h.id, o.id)
                    assert min(e.distance(pt) for e in ends) >= margin, (h.id, o.id)
                if not o.id.startswith("arch"):
                    assert 0.9 - 1e-6 <= o.end - o.start <= 1.0 + 1e-6, (h.id, o.id)
                else:
                    hall = next(r for r in (a, b) if h.rooms[[x.id for x in h.rooms].index(r)].room_type == "hallway")
                    assert o.end - o.start == pytest.approx(shared.length - 0.1), (h.id, o.id, hall)
        # BFS from the first room reaches all
        start = h.rooms[0].id
        seen, todo = {start}, deque([start])
        while todo:
            for nb in adj[todo.popleft()]:
                if nb not in seen:
                    seen.add(nb)
                    todo.append(nb)
        assert seen == set(adj), (h.id, set(adj) - seen)
        # a hallway has a door to every room along it
        for hall in (r for r in h.rooms if r.room_type == "hallway"):
            for r in h.rooms:
                if r.id != hall.id and shapes[r.id].intersection(shapes[hall.id]).length >= 1.0:
                    assert r.id in adj[hall.id], (h.id, hall.id, r.id)


def test_windows_on_exterior_walls(houses: list[House]) -> None:
    n = 0
    for h in houses:
        for w in h.walls:
            for o in w.openings:
                if o.kind == "window":
                    n += 1
                    assert len(w.rooms) == 1, (h.id, w.id)
                    assert 0.9 - 1e-6 <= o.bottom < o.top <= 2.0 + 1e-6
                    assert 0.0 <= o.start < o.end <= w.length
    assert n >= 3 * len(houses)


# ----------------------------------------------------------------------------- furniture
def test_objects_ids_rooms_and_heights(houses: list[House]) -> None:
    for h in houses:
        assert [o.instance_id for o in h.objects] == list(range(1, len(h.objects) + 1))
        shapes = h.room_shapes()
        stacked = 0
        for o in h.objects:
            assert o.room_id in shapes, (h.id, o.instance_id)
            assert shapes[o.room_id].buffer(1e-6).contains(_fp(o)), (h.id, o.name, o.room_id)
            if o.z_min < 1e-6:
                assert o.center[2] == pytest.approx(o.size[2] / 2.0)
            else:
                stacked += 1
                assert any(_stands_on(o, b) for b in h.objects if b is not o), (h.id, o.name)
        assert len(h.objects) >= 3 * len(h.rooms), (h.id, len(h.objects))


def test_no_footprint_overlaps_except_stacked(houses: list[House]) -> None:
    for h in houses:
        fps = [_fp(o) for o in h.objects]
        tree = shapely.STRtree(fps)
        for i, j in strict_zip(*tree.query(fps, predicate="intersects")):
            if i >= j:
                continue
            if fps[i].intersection(fps[j]).area < 1e-6:
                continue
            a, b = h.objects[i], h.objects[j]
            assert _stands_on(a, b) or _stands_on(b, a), (h.id, a.name, b.name)


def test_room_type_priors(houses: list[House]) -> None:
    living, living_sofa, living_tv = 0, 0, 0
    for h in houses:
        types = {r.id: r.room_type for r in h.rooms}
        by_room: dict[str, list[HouseObject]] = {r.id: [] for r in h.rooms}
        for o in h.objects:
            by_room[o.room_id].append(o)
            t = types[o.room_id]
            if o.category == "bed":
                assert t == "bedroom", (h.id, t)
            if o.category == "toilet":
                assert t == "bathroom", (h.id, t)
            if o.category == "sofa":
                assert t in ("living_room", "office"), (h.id, t)
            if o.category in ("stove", "refrigerator", "counter"):
                assert t in ("kitchen", "living_room"), (h.id, o.category, t)
            if o.category == "bathtub":
                assert t == "bathroom"
        for rid, objs in by_room.items():
            cats = [o.category for o in objs]
            if types[rid] == "bedroom":
                assert 1 <= cats.count("bed") <= 2, (h.id, rid, cats)
            if types[rid] == "bathroom":
                assert cats.count("toilet") == 1 and "sink" in cats, (h.id, rid, cats)
            if types[rid] == "kitchen":
                assert "sink" in cats and "stove" in cats, (h.id, rid, cats)
            if types[rid] == "office":
                assert "desk" in cats and "chair" in cats, (h.id, rid, cats)
            if types[rid] == "dining_room":
                assert "table" in cats and "chair" in cats, (h.id, rid, cats)
            if types[rid] == "living_room":
                living += 1
                living_sofa += "sofa" in cats
                living_tv += "tv_monitor" in cats
    assert living_sofa >= 0.9 * living and living_tv >= 0.9 * living, (living, living_sofa, living_tv)


def test_supports_and_facing(houses: list[House]) -> None:
    for h in houses:
        shapes = h.room_shapes()
        for o in h.objects:
            f = _front(o)
            c = np.asarray(o.center[:2])
            if o.category == "tv_monitor":
                assert any(_stands_on(o, b) and b.category in ("tv_stand", "desk", "dresser") for b in h.objects), (h.id, o.name)
            if o.name == "dining_chair":
                ahead = Point(c + f * (o.size[0] / 2.0 + 0.1))
                assert any(b.category == "table" and _fp(b).distance(ahead) < 1e-6 for b in h.objects), (h.id, o.instance_id)
            if o.name == "desk_chair":
                ahead = Point(c + f * (o.size[0] / 2.0 + 0.1))
                assert any(b.category == "desk" and _fp(b).distance(ahead) < 1e-6 for b in h.objects), (h.id, o.instance_id)
            if o.category == "desk":
                chairs = [b for b in h.objects if b.name == "desk_chair" and b.room_id == o.room_id]
                assert any(_fp(o).distance(Point(np.asarray(b.center[:2]) + _front(b) * (b.size[0] / 2.0 + 0.1))) < 1e-6
                           for b in chairs), (h.id, o.instance_id, "desk without its chair")
            if o.category in ("bed", "sofa", "toilet", "wardrobe", "tv_stand", "bookshelf", "dresser", "refrigerator",
                              "stove", "desk", "bathtub", "nightstand") and o.z_min < 1e-6:
                back = Point(c - f * (o.size[0] / 2.0 + 0.0))
                front = Point(c + f * (o.size[0] / 2.0 + 0.3))
                room = shapes[o.room_id]
                assert room.exterior.distance(back) <= 0.1, (h.id, o.name, "back not at a wall")
                assert room.contains(front) and room.exterior.distance(front) > 0.1, (h.id, o.name, "faces a wall")


def test_targets_present(houses: list[House]) -> None:
    seen = set()
    for h in houses:
        cats = h.target_categories()
        assert len(cats) >= 3, (h.id, cats)
        seen |= set(cats)
    assert seen == set(TARGET_CATEGORIES)


# ----------------------------------------------------------------------------- navigability
def test_navigable_free_space(houses: list[House]) -> None:
    """All doors in one component, every target within 1 m of it, and no other pocket of free floor.

    Free space: union of room floors eroded by 0.18 m minus walls (door holes open) and objects whose
    bottom is below 0.9 m, each dilated by 0.18 m; cell centres on a 5 cm grid; 4-connectivity. Outside
    the doors' component only slivers at most two cells wide are tolerated (no 3x3 block of free cells):
    they appear where the clearance is within millimetres of 0.18 m and depend on the raster's offset.
    """
    for h in houses:
        X, Y, free = _free_space(h)
        labels, _ = ndimage.label(free)
        door_ids = set()
        for oid, c in _door_centres(h):
            near = free & ((X - c[0]) ** 2 + (Y - c[1]) ** 2 <= 0.1**2)
            assert near.any(), (h.id, oid, "door not passable")
            door_ids |= set(np.unique(labels[near]).tolist())
        assert len(door_ids) == 1, (h.id, "doors in several components", door_ids)
        main = labels == door_ids.pop()
        pocket = ndimage.binary_erosion(free & ~main, structure=np.ones((3, 3), dtype=bool))
        assert not pocket.any(), (h.id, "pocket of free floor cut off", int((free & ~main).sum()))
        px, py = X[main], Y[main]
        for o in h.objects:
            if o.category in TARGET_CATEGORIES:
                reach = _fp(o).buffer(1.0)
                assert shapely.contains_xy(reach, px, py).any(), (h.id, o.name, o.instance_id, "unreachable")


# ----------------------------------------------------------------------------- plot
def test_plot_house_topdown(tmp_path, houses: list[House]) -> None:
    from matplotlib.axes import Axes

    from semnav.viz.house_plot import plot_house_topdown, save_house_topdown

    h = houses[2]
    ax = plot_house_topdown(h)
    assert isinstance(ax, Axes)
    assert len(ax.patches) >= len(h.rooms) + len(h.objects)
    x0, y0, x1, y1 = h.bounds()
    assert ax.get_xlim()[0] < x0 and ax.get_xlim()[1] > x1
    out = save_house_topdown(h, tmp_path / "h.png", dpi=40)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
