"""ProcTHOR objects are drawn facing the way ProcTHOR turned them.

ProcTHOR assets face their own +z; the part builders (``sim/object_parts.py``) draw an object's front on
its local +x. The loader maps one onto the other (``procthor.object_box``): a tv's screen, a sofa's
seat and a bed's foot end face away from the wall they stand against. The synthetic-record tests
always run (the GL one skips without headless OpenGL); the shared-data test skips when
``../shared/data/procthor`` is absent.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from shapely.geometry import Point

from semnav.datasets.procthor.assets import AssetInfo, AssetTable, load_asset_sizes
from semnav.datasets.procthor.convert import house_from_procthor
from semnav.datasets.procthor.load import load_houses
from semnav.datatypes import CameraSpec, Pose2D
from semnav.errors import RendererUnavailable
from semnav.sim.house import House, HouseObject
from semnav.sim.mesh_style import PATTERN_SCREEN
from semnav.sim.meshes import MeshBuilder, add_object
from semnav.sim.object_parts import object_parts

PROCTHOR_DIR = Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "procthor"
FILES = ("procthor100k-tiny-train.jsonl.gz", "procthor-gen-houses27.jsonl.gz", "procthor-gen-hallway10.jsonl.gz")

TV_BBOX = (1.2, 0.7, 0.1)  # ProcTHOR asset frame: 1.2 m wide (x), 0.7 m tall (y), 0.1 m deep (z)
ASSETS = AssetTable(
    {
        "TestTV": AssetInfo("Television", TV_BBOX),
        "TestSofa": AssetInfo("Sofa", (2.0, 0.9, 0.9)),
        "TestBed": AssetInfo("Bed", (1.6, 0.9, 2.1)),
    },
    source="test",
)


def _p(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def _room_with(objects: list[dict[str, Any]]) -> dict[str, Any]:
    """One 4 m x 4 m ProcTHOR room (Unity x 0..4, z 0..4) holding ``objects``, no walls needed."""
    return {
        "rooms": [{"id": "room|1", "roomType": "LivingRoom",
                   "floorPolygon": [_p(0, 0, 0), _p(0, 0, 4), _p(4, 0, 4), _p(4, 0, 0)]}],
        "walls": [],
        "objects": objects,
    }


# Unity rotation.y -> the wall the object stands against, and where its centre is (Unity x, z) for a
# box of depth ``d`` (along its own z) 2.5 cm off that wall, as ProcTHOR places furniture.
def _against_wall(rotation_y: float, d: float) -> tuple[float, float]:
    off = 0.025 + d / 2
    return {0.0: (2.0, off), 90.0: (off, 2.0), 180.0: (2.0, 4.0 - off), 270.0: (4.0 - off, 2.0)}[rotation_y]


def _facing(rotation_y: float) -> np.ndarray:
    """Where ProcTHOR's forward (+z turned clockwise from above by rotation.y) points in our x-y."""
    t = math.radians(rotation_y)
    return np.array([math.sin(t), math.cos(t)])


def _load_one(asset: str, rotation_y: float, depth: float, height: float) -> HouseObject:
    x, z = _against_wall(rotation_y, depth)
    rec = {"id": "1|1", "assetId": asset, "position": _p(x, height / 2, z), "rotation": _p(0, rotation_y, 0)}
    (obj,) = house_from_procthor(_room_with([rec]), ASSETS, "synthetic").objects
    return obj


def _vertices(obj: HouseObject) -> np.ndarray:
    b = MeshBuilder()
    add_object(b, obj, 0)
    return b.build().vertices


def _wall_distance(xy: np.ndarray) -> float:
    """Metres from a point to the boundary of the 4 m x 4 m room."""
    return float(min(xy[0], 4.0 - xy[0], xy[1], 4.0 - xy[1]))


# ------------------------------------------------------------------------------ synthetic records
@pytest.mark.parametrize("rotation_y", [0.0, 90.0, 180.0, 270.0])
def test_synthetic_tv_is_a_wide_thin_panel_facing_the_room(rotation_y: float) -> None:
    tv = _load_one("TestTV", rotation_y, TV_BBOX[2], TV_BBOX[1])
    front = _facing(rotation_y)
    side = np.array([-front[1], front[0]])
    # the box: depth along local x (the front), width along local y; its yaw is where it faces
    assert tv.category == "tv_monitor" and tv.size == pytest.approx((0.1, 1.2, 0.7))
    np.testing.assert_allclose([math.cos(tv.yaw), math.sin(tv.yaw)], front, atol=1e-12)
    v = _vertices(tv)
    xy = v["pos"][:, :2].astype(np.float64)
    along_front, along_side = xy @ front, xy @ side
    assert np.ptp(along_side) > 1.1  # a 1.2 m wide panel ...
    assert np.ptp(along_front) <= 0.1 + 1e-6  # ... 6 cm deep (not the former 6 cm x 10 cm x 70 cm post)
    assert np.ptp(v["pos"][:, 2]) == pytest.approx(0.7, abs=1e-6)
    # the screen: its outward faces point away from the wall, and it lies on the room side of the panel
    screen = v["pattern"] == PATTERN_SCREEN
    assert screen.sum() >= 30
    assert float(np.max(along_front[screen])) == pytest.approx(float(np.max(along_front)))  # frontmost surface
    assert float(np.min(along_front[screen])) > float(np.min(along_front)) + 0.03  # the panel's back is behind it
    screen_front = float(np.max(along_front[screen]))
    back = float(np.min(along_front))
    assert _wall_distance(front * screen_front + side * float(np.mean(along_side[screen]))) > _wall_distance(
        front * back + side * float(np.mean(along_side[screen])))
    assert _wall_distance(np.array(tv.center[:2]) - front * tv.size[0] / 2) == pytest.approx(0.025, abs=1e-9)


@pytest.mark.parametrize("rotation_y", [90.0, 180.0])
def test_synthetic_sofa_and_bed_have_their_back_to_the_wall(rotation_y: float) -> None:
    sofa = _load_one("TestSofa", rotation_y, 0.9, 0.9)
    bed = _load_one("TestBed", rotation_y, 2.1, 0.9)
    front = _facing(rotation_y)
    for obj, long_side in ((sofa, 2.0), (bed, 1.6)):
        assert obj.size[1] == pytest.approx(long_side)  # width (local y) = the asset's x
        parts = object_parts(obj)
        tall = [p for p in parts if p.hi[2] >= obj.size[2] - 1e-9]  # the backrest / the headboard
        assert tall and all(p.hi[0] < 0.0 for p in tall), obj.category  # ... at local -x
        c, s = math.cos(obj.yaw), math.sin(obj.yaw)
        for p in tall:
            lx = (p.lo[0] + p.hi[0]) / 2
            world = np.array(obj.center[:2]) + lx * np.array([c, s])
            assert _wall_distance(world) < _wall_distance(np.array(obj.center[:2])), obj.category
        np.testing.assert_allclose([c, s], front, atol=1e-12)
    # the sofa's arms sit at the ends of its long side
    arms = [p for p in object_parts(sofa) if p.hi[2] == pytest.approx(0.72 * 0.9) and p.lo[0] <= -0.45 + 1e-9]
    assert len(arms) == 2 and {round(np.sign(p.lo[1] + p.hi[1]), 0) for p in arms} == {-1.0, 1.0}
    assert all(abs(p.hi[1] - p.lo[1]) < 0.25 for p in arms)


@pytest.mark.egl
def test_synthetic_tv_renders_as_a_panel() -> None:
    """What the camera sees: 2 m in front of the tv its pixels span its 1.2 m width, mostly the bluish
    screen; side-on it is a thin sliver; from behind no screen shows."""
    from semnav.sim.render import Renderer, create_egl_context

    try:
        create_egl_context().release()
    except RendererUnavailable as e:
        pytest.skip(f"no headless OpenGL: {e}")
    tv = _load_one("TestTV", 90.0, TV_BBOX[2], TV_BBOX[1])  # against the west wall, facing +x
    tv = HouseObject(tv.instance_id, tv.category, (tv.center[0], tv.center[1], 0.88), tv.size, tv.yaw, tv.room_id, tv.name)
    house = House("tv", house_from_procthor(_room_with([]), ASSETS).rooms, (), (tv,)).validate()
    x, y = tv.center[0], tv.center[1]
    with Renderer(house, CameraSpec(width=320, height=240)) as r:
        views = {"front": r.render(Pose2D(x + 2.0, y, math.pi)), "side": r.render(Pose2D(x, y - 2.0, math.pi / 2)),
                 "back": r.render(Pose2D(x - 2.0, y, 0.0))}
    masks = {k: f.instance == tv.instance_id for k, f in views.items()}
    cols = {k: int(m.any(axis=0).sum()) for k, m in masks.items()}
    bluish = {k: float(np.mean(f.rgb[masks[k]][:, 2].astype(int) - f.rgb[masks[k]][:, 0] > 6)) for k, f in views.items()}
    focal = 160 / math.tan(math.radians(79.0) / 2)  # pixels
    # the 1.2 m panel seen from 1.97 m (its screen) and 2.03 m (its back): ~ 118 and ~ 115 columns
    assert cols["front"] == pytest.approx(focal * 1.2 / 1.97, rel=0.05)
    assert cols["back"] == pytest.approx(focal * 1.2 / 2.03, rel=0.05)
    assert cols["side"] < 12
    assert bluish["front"] > 0.6 and bluish["back"] < 0.1, bluish


# ------------------------------------------------------------------------------ shared real data
@pytest.fixture(scope="module")
def houses() -> list[House]:
    if not (PROCTHOR_DIR / "asset_sizes.json").is_file():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR.resolve()}")
    assets = load_asset_sizes(PROCTHOR_DIR / "asset_sizes.json")
    return [h for f in FILES for h in load_houses(PROCTHOR_DIR / f, assets).houses]


FRONTED = ("tv_monitor", "sofa", "bed", "toilet", "dresser", "tv_stand", "refrigerator", "counter", "shelf", "desk")


def test_shared_objects_face_away_from_their_wall(houses: list[House]) -> None:
    """On the 57 shared houses: the back (local -x) of every object with a front is never farther from
    its room's boundary than its front; tvs, sofas and beds mostly stand with their back 2.5 cm
    (ProcTHOR's gap) off a wall; as drawn, every tv is a panel at least 0.5 m wide whose screen is on
    the room side, and every bed's headboard and sofa's backrest is on the wall side; a tv on a tv
    stand faces the way the stand does."""
    back_gap: dict[str, list[float]] = {c: [] for c in FRONTED}
    n_tv = n_tall = n_on_stand = 0
    for h in houses:
        shapes = h.room_shapes()
        for o in h.objects:
            if o.category not in FRONTED:
                continue
            edge = shapes[o.room_id].exterior
            f = np.array([math.cos(o.yaw), math.sin(o.yaw)])
            c = np.array(o.center[:2])

            def gap(local_x: float) -> float:
                return float(edge.distance(Point(*(c + f * local_x))))  # noqa: B023

            d_back, d_front = gap(-o.size[0] / 2), gap(o.size[0] / 2)
            back_gap[o.category].append(d_back)
            assert d_back <= d_front + 0.01, (h.id, o.name, d_back, d_front)
            parts = object_parts(o)
            if o.category == "tv_monitor":
                n_tv += 1
                panel = [p for p in parts if p.hi[2] >= o.size[2] - 1e-9]
                width = max(p.hi[1] for p in panel) - min(p.lo[1] for p in panel)
                depth = max(p.hi[0] for p in panel) - min(p.lo[0] for p in panel)
                assert width >= 0.5 and depth <= 0.06 + 1e-9, (h.id, o.name, width, depth)
                (screen,) = [p for p in parts if p.pattern == PATTERN_SCREEN]
                if d_back < 0.15:
                    assert gap(screen.hi[0]) > gap(min(p.lo[0] for p in panel)), (h.id, o.name)
                stands = [s for s in h.objects if s.category == "tv_stand" and abs(s.z_max - o.z_min) < 0.05
                          and Point(*c).within(_poly(s))]
                for s in stands:
                    n_on_stand += 1
                    assert float(np.dot(f, [math.cos(s.yaw), math.sin(s.yaw)])) > 0.99, (h.id, o.name, s.name)
            elif o.category in ("sofa", "bed") and d_back < 0.15:
                tall = [p for p in parts if p.hi[2] >= o.size[2] - 1e-9]
                assert tall, (h.id, o.name)
                for p in tall:
                    assert gap((p.lo[0] + p.hi[0]) / 2) < gap(0.0), (h.id, o.name)
                    n_tall += 1
    assert n_tv == 99 and n_on_stand >= 30 and n_tall >= 100
    for cat, share in (("tv_monitor", 0.75), ("sofa", 0.85), ("bed", 0.95)):  # some tvs stand on a stand in the room
        gaps = np.array(back_gap[cat])
        assert np.median(gaps) <= 0.03 and np.mean(gaps < 0.1) >= share, (cat, np.median(gaps), np.mean(gaps < 0.1))
    for cat in ("bed", "toilet", "dresser", "refrigerator", "counter", "shelf", "desk"):
        assert np.mean(np.array(back_gap[cat]) < 0.05) >= 0.95, cat


def _poly(o: HouseObject):
    from shapely.geometry import Polygon

    return Polygon(o.footprint())
