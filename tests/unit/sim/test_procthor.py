"""ProcTHOR loader: conventions checked on a hand-made house and on the shared real files.

The tests that read ``../shared/data/procthor`` (the ``shared`` folder beside the repository) skip
with the reason when it is absent; the hand-made-house tests always run.
"""

from __future__ import annotations

import copy
import doctest
import gzip
import json
import logging
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from shapely.geometry import LineString, Point

import semnav.datasets.procthor.categories as categories_mod
import semnav.datasets.procthor.convert as convert_mod
import semnav.datasets.procthor.rooms as rooms_mod
from semnav._compat import strict_zip
from semnav.categories import ALL_CATEGORIES
from semnav.datasets.procthor.assets import AssetInfo, AssetTable, load_asset_sizes
from semnav.datasets.procthor.categories import PROCTHOR_CATEGORY
from semnav.datasets.procthor.convert import ProcTHORConfig, house_from_procthor, object_box
from semnav.datasets.procthor.load import LoadResult, load_houses
from semnav.datasets.procthor.rooms import connected_components, room_graph
from semnav.errors import ConfigError, ProcTHORFormatError
from semnav.sim.house import House, HouseObject

PROCTHOR_DIR = Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "procthor"
FILES = {
    "procthor100k-tiny-train.jsonl.gz": 20,
    "procthor-gen-houses27.jsonl.gz": 27,
    "procthor-gen-hallway10.jsonl.gz": 10,
}
needs_data = pytest.mark.skipif(
    not (PROCTHOR_DIR / "asset_sizes.json").is_file(),
    reason=f"shared ProcTHOR data not found at {PROCTHOR_DIR.resolve()}",
)


# ------------------------------------------------------------------------------ a hand-made house
def _p(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def _wall(wid: str, room: str, a: tuple[float, float], b: tuple[float, float], h: float = 2.5) -> dict[str, Any]:
    """A ProcTHOR wall face from (x, z) a to b (polygon: bottom a, bottom b, top a, top b)."""
    return {
        "id": wid,
        "roomId": room,
        "polygon": [_p(a[0], 0, a[1]), _p(b[0], 0, b[1]), _p(a[0], h, a[1]), _p(b[0], h, b[1])],
    }


def tiny_house() -> dict[str, Any]:
    """Two rooms in Unity coordinates: room|1 bedroom x 0..4, room|2 kitchen x 4..7, both z 0..3.

    The shared boundary x = 4 carries a door 1..2 m along wall0 (from its p0 at z = 0); room|1's
    south wall carries a window. Only some walls exist (enough for the checks).
    """
    return {
        "rooms": [
            {"id": "room|1", "roomType": "Bedroom",
             "floorPolygon": [_p(0, 0, 0), _p(0, 0, 3), _p(4, 0, 3), _p(4, 0, 0)]},
            {"id": "room|2", "roomType": "Kitchen",
             "floorPolygon": [_p(4, 0, 0), _p(4, 0, 3), _p(7, 0, 3), _p(7, 0, 0)]},
        ],
        "walls": [
            _wall("wall|1|4.00|0.00|4.00|3.00", "room|1", (4, 0), (4, 3)),
            _wall("wall|2|4.00|0.00|4.00|3.00", "room|2", (4, 3), (4, 0)),
            _wall("wall|1|0.00|0.00|4.00|0.00", "room|1", (4, 0), (0, 0)),
            # exterior face: top corners listed first, as in the real files
            {"id": "wall|exterior|0.00|0.00|4.00|0.00", "roomId": "room|1",
             "polygon": [_p(0, 2.5, 0), _p(4, 2.5, 0), _p(0, 0, 0), _p(4, 0, 0)]},
        ],
        "doors": [
            {"id": "door|1|2", "room0": "room|1", "room1": "room|2",
             "wall0": "wall|1|4.00|0.00|4.00|3.00", "wall1": "wall|2|4.00|0.00|4.00|3.00",
             "assetId": "Doorway_1", "holePolygon": [_p(1.0, 0, 0), _p(2.0, 2.1, 0)]},
            {"id": "door|1|1", "room0": "room|1", "room1": "room|1",
             "wall0": "wall|1|0.00|0.00|4.00|0.00", "wall1": "wall|exterior|0.00|0.00|4.00|0.00",
             "assetId": "Doorway_2", "holePolygon": [_p(0.2, 0, 0), _p(1.0, 2.0, 0)], "openness": 0},
        ],
        "windows": [
            {"id": "window|1|0", "room0": "room|1", "room1": "room|1",
             "wall0": "wall|1|0.00|0.00|4.00|0.00", "wall1": "wall|exterior|0.00|0.00|4.00|0.00",
             "assetId": "Window_1", "holePolygon": [_p(0.5, 0.8, 0), _p(1.5, 2.0, 0)]},
        ],
        "objects": [
            {"id": "1|0", "assetId": "TestBed", "position": _p(2.0, 0.25, 1.5), "rotation": _p(0, 90, 0),
             "children": [{"id": "1|0|1", "assetId": "TestPillow", "position": _p(2.8, 0.55, 1.5),
                           "rotation": _p(0, 90, 0)}]},
            {"id": "2|0", "assetId": "TestChair", "position": _p(5.5, 0.45, 2.0), "rotation": _p(0, 30, 0)},
            {"id": "2|1", "assetId": "TestBat", "position": _p(6.0, 0.04, 0.5), "rotation": _p(270, 0, 0)},
        ],
        "metadata": {"agent": {"position": _p(5.5, 0.9, 1.0), "rotation": _p(0, 30, 0), "horizon": 0}},
    }


ASSETS = AssetTable(
    {
        "TestBed": AssetInfo("Bed", (1.0, 0.5, 2.0)),
        "TestPillow": AssetInfo("Pillow", (0.5, 0.1, 0.3)),
        "TestChair": AssetInfo("Chair", (0.5, 0.9, 0.6)),
        "TestBat": AssetInfo("BaseballBat", (0.08, 0.96, 0.09)),
    },
    source="test",
)


def _write_jsonl(path: Path, lines: list[str]) -> Path:
    path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    return path


def _obj(house: House, name_prefix: str):
    (o,) = [o for o in house.objects if o.name.startswith(name_prefix + "/")]
    return o


# ------------------------------------------------------------------------- hand-made house tests
def test_tiny_house_rooms_agent_and_objects() -> None:
    h = house_from_procthor(tiny_house(), ASSETS, "tiny")
    assert [(r.id, r.room_type) for r in h.rooms] == [("room|1", "bedroom"), ("room|2", "kitchen")]
    assert h.rooms[0].polygon == ((0, 0), (0, 3), (4, 3), (4, 0))  # (x, z) -> (x, y), same numbers
    # agent: Unity forward +z turned 30 deg towards +x faces (sin 30, cos 30): yaw = 90 - 30 deg
    assert (h.agent_start.x, h.agent_start.y) == (5.5, 1.0)
    assert h.agent_start.yaw == pytest.approx(math.radians(60.0))
    # bed: bbox x 1.0, z 2.0 rotated 90 deg in Unity -> long side along world x, facing +x (front =
    # local +x = asset +z, so the size is (bbox z, bbox x, bbox y))
    bed = _obj(h, "1|0")
    assert bed.category == "bed" and bed.room_id == "room|1" and bed.instance_id == 1
    assert bed.center == (2.0, 1.5, 0.25) and bed.size == (2.0, 1.0, 0.5)
    assert bed.yaw == pytest.approx(0.0, abs=1e-12)
    fp = bed.footprint()
    assert np.ptp(fp[:, 0]) == pytest.approx(2.0) and np.ptp(fp[:, 1]) == pytest.approx(1.0)
    assert [o.instance_id for o in h.objects] == [1, 2, 3, 4]  # the pillow child is loaded too
    assert _obj(h, "1|0|1").category == "pillow" and _obj(h, "1|0|1").center == (2.8, 1.5, 0.55)
    # chair at rotation 30: Unity forward (+z) turns towards +x -> faces (sin 30, cos 30) in (x, y)
    chair = _obj(h, "2|0")
    forward = np.array([math.cos(chair.yaw), math.sin(chair.yaw)])  # local +x = asset +z
    np.testing.assert_allclose(forward, [0.5, math.sqrt(3) / 2], atol=1e-12)
    # bat lying on the floor (x rotation 270): its 0.96 m length is horizontal, 0.09 m tall
    bat = _obj(h, "2|1")
    assert bat.size == pytest.approx((0.96, 0.08, 0.09)) and bat.z_min == pytest.approx(-0.005)


def test_tiny_house_walls_doors_and_windows() -> None:
    h = house_from_procthor(tiny_house(), ASSETS, "tiny", ProcTHORConfig(wall_face_thickness=0.05))
    walls = {w.id: w for w in h.walls}
    w0, w1 = walls["wall|1|4.00|0.00|4.00|3.00"], walls["wall|2|4.00|0.00|4.00|3.00"]
    # each face lies on its own room's side of x = 4; together a 0.1 m wall centred on the boundary
    assert w0.start == pytest.approx((3.975, 0.0)) and w0.end == pytest.approx((3.975, 3.0))
    assert w1.start == pytest.approx((4.025, 3.0)) and w1.end == pytest.approx((4.025, 0.0))
    # the door 1..2 m from wall0's p0 (z = 0) is cut through both faces at world y 1..2
    (d0,), (d1,) = w0.openings, w1.openings
    assert (d0.kind, d0.start, d0.end, d0.bottom, d0.top) == ("door", 1.0, 2.0, 0.0, 2.1)
    assert (d1.start, d1.end) == pytest.approx((1.0, 2.0))  # wall1 runs from y = 3 down to 0
    assert d0.rooms == d1.rooms == ("room|1", "room|2") and d0.passable
    # window: on the room face (p0 = x 4) and on the exterior face (its lowest corners: x 0 -> 4)
    south, ext = walls["wall|1|0.00|0.00|4.00|0.00"], walls["wall|exterior|0.00|0.00|4.00|0.00"]
    (win,) = [o for o in south.openings if o.kind == "window"]
    assert (win.start, win.end, win.bottom, win.top) == (0.5, 1.5, 0.8, 2.0) and not win.passable
    (xwin,) = ext.openings
    assert (xwin.start, xwin.end) == pytest.approx((2.5, 3.5))  # world x 3.5..2.5 on both faces
    assert south.start[1] == pytest.approx(0.025) and ext.start[1] == pytest.approx(-0.025)
    # the front door (room0 == room1, to the exterior) is not cut: the house stays closed
    assert all(o.id != "door|1|1" for w in h.walls for o in w.openings)
    assert room_graph(h) == {"room|1": {"room|2"}, "room|2": {"room|1"}}


def test_room_graph_sees_open_boundaries_and_solid_walls() -> None:
    d = tiny_house()
    d["doors"] = []
    closed = house_from_procthor(d, ASSETS, "closed")
    assert connected_components(room_graph(closed)) == [{"room|1"}, {"room|2"}]
    for w in d["walls"][:2]:
        w["empty"] = True  # ProcTHOR's open-plan connection: no wall at all
    open_plan = house_from_procthor(d, ASSETS, "open")
    assert room_graph(open_plan)["room|1"] == {"room|2"}


def test_malformed_lines_name_file_line_and_field(tmp_path: Path) -> None:
    good = json.dumps(tiny_house())
    missing = tiny_house()
    del missing["rooms"][1]["floorPolygon"][2]["x"]
    badtype = tiny_house()
    badtype["objects"][0]["position"]["z"] = "north"
    path = _write_jsonl(tmp_path / "houses.jsonl", [good, "{not json", json.dumps(missing), "", json.dumps(badtype), good])
    res = load_houses(path, ASSETS)
    assert isinstance(res, LoadResult)
    # ids carry the 1-based line; a bad object skips that object only (issue 13), not its house
    assert [h.id for h in res.houses] == ["houses#1", "houses#5", "houses#6"]
    assert len(res.houses[1].objects) == len(res.houses[0].objects) - 1 and res.skipped_bad_objects == 1
    assert len(res.problems) == 3
    p2, p3, p5 = res.problems
    assert p2.startswith(f"{path}:2:") and "not valid JSON" in p2
    assert p3.startswith(f"{path}:3:") and "rooms[1].floorPolygon[2].x" in p3 and "missing" in p3
    assert p5.startswith(f"{path}:5:") and "objects[0].position.z" in p5 and "'north'" in p5
    with pytest.raises(ProcTHORFormatError, match=r"houses\.jsonl:2: not valid JSON"):
        load_houses(path, ASSETS, strict=True)
    bad_only = _write_jsonl(tmp_path / "bad.jsonl", ["[1, 2]", json.dumps(missing)])
    with pytest.raises(ProcTHORFormatError, match=r"bad\.jsonl: no house loaded \(2 problems\)"):
        load_houses(bad_only, ASSETS)


def test_invalid_house_is_reported_and_skipped(tmp_path: Path) -> None:
    d = tiny_house()
    d["rooms"][0]["floorPolygon"] = [_p(0, 0, 0), _p(4, 0, 3), _p(4, 0, 0), _p(0, 0, 3)]  # bow-tie
    path = _write_jsonl(tmp_path / "h.jsonl", [json.dumps(d), json.dumps(tiny_house())])
    res = load_houses(path, ASSETS)
    assert len(res.houses) == 1
    (msg,) = res.problems
    assert msg.startswith(f"{path}:1: invalid after conversion") and "self-intersecting" in msg


def test_unknown_assets_one_warning_with_count(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    d = tiny_house()
    d["objects"][1]["assetId"] = "Mystery_1"
    d["objects"][2]["assetId"] = "Mystery_2"
    d["objects"][0]["children"][0]["assetId"] = "Mystery_1"
    path = _write_jsonl(tmp_path / "u.jsonl", [json.dumps(d), json.dumps(d)])
    with caplog.at_level(logging.WARNING, logger="semnav.datasets.procthor"):
        res = load_houses(path, ASSETS)
    assert len(res.houses) == 2 and all(len(h.objects) == 1 for h in res.houses)  # only the bed
    assert res.skipped_unknown_assets == 6 and res.unknown_asset_ids == ("Mystery_1", "Mystery_2")
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1
    assert "skipped 6 objects" in warnings[0].getMessage() and "2 distinct" in warnings[0].getMessage()


def test_file_layouts_json_jsonl_gz(tmp_path: Path) -> None:
    d = tiny_house()
    single = tmp_path / "one.json"
    single.write_text(json.dumps(d), encoding="utf-8")
    gz = tmp_path / "many.jsonl.gz"
    with gzip.open(gz, "wt", encoding="utf-8") as f:
        f.write(json.dumps(d) + "\n" + json.dumps(d) + "\n")
    listed = tmp_path / "list.json"
    listed.write_text(json.dumps([d, d, d]), encoding="utf-8")
    assert [h.id for h in load_houses(single, ASSETS).houses] == ["one"]
    assert [h.id for h in load_houses(gz, ASSETS).houses] == ["many#1", "many#2"]
    assert [h.id for h in load_houses(listed, ASSETS).houses] == ["list#0", "list#1", "list#2"]
    assert load_houses(single, ASSETS).houses[0].source == str(single)


def test_asset_table_formats_and_errors(tmp_path: Path) -> None:
    reduced = tmp_path / "sizes.json"
    reduced.write_text(json.dumps({"Bed_1": {"objectType": "Bed", "bbox_xyz_m": [1.5, 0.9, 2.4]}}))
    t = load_asset_sizes(reduced)
    assert len(t) == 1 and "Bed_1" in t and t["Bed_1"] == AssetInfo("Bed", (1.5, 0.9, 2.4))
    raw = tmp_path / "asset-database.json"  # ProcTHOR's own layout
    raw.write_text(json.dumps({"Sofa": [{"assetId": "Sofa_1", "boundingBox": {"x": 2.0, "y": 0.8, "z": 0.9}}]}))
    assert load_asset_sizes(raw)["Sofa_1"] == AssetInfo("Sofa", (2.0, 0.8, 0.9))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"Bed_1": {"objectType": "Bed", "bbox_xyz_m": [1.5, -1, 2.4]}}))
    with pytest.raises(ProcTHORFormatError, match=r"bad\.json: Bed_1\.bbox_xyz_m"):
        load_asset_sizes(bad)
    with pytest.raises(ProcTHORFormatError, match="cannot read"):
        load_asset_sizes(tmp_path / "absent.json")
    with pytest.raises(TypeError):
        t.assets["x"] = AssetInfo("Bed", (1, 1, 1))  # type: ignore[index]


def test_config_rejects_bad_values() -> None:
    with pytest.raises(ConfigError, match="wall_face_thickness"):
        ProcTHORConfig(wall_face_thickness=0.0)
    with pytest.raises(ConfigError):
        ProcTHORConfig(min_object_size=-1.0)
    tiny = house_from_procthor(tiny_house(), ASSETS, "t", ProcTHORConfig(min_object_size=0.55))
    assert [o.category for o in tiny.objects] == ["bed", "chair", "baseball_bat"]  # 0.5 m pillow skipped


def test_object_box_rotations() -> None:
    # upright: (bbox z, bbox x, bbox y), yaw = 90 deg - rotation.y (local +x = the asset's forward +z)
    assert object_box((1.0, 0.5, 2.0), (0, 0, 0)) == ((2.0, 1.0, 0.5), pytest.approx(math.pi / 2))
    size, yaw = object_box((1.0, 0.5, 2.0), (0, 45, 0))
    assert size == (2.0, 1.0, 0.5) and yaw == pytest.approx(math.pi / 4)
    # lying about z by 90: asset y (height) becomes horizontal along asset x = our local y
    size, _ = object_box((0.1, 1.0, 0.2), (0, 0, 90))
    assert size == pytest.approx((0.2, 1.0, 0.1))
    # the footprint is the rectangle the former rule (local x = asset x, yaw = -rotation.y) gave
    for ry in (0.0, 30.0, 90.0, 180.0, 270.0, 333.0):
        size, yaw = object_box((1.0, 0.5, 2.0), (0, ry, 0))
        new = HouseObject(1, "bed", (0.0, 0.0, 0.25), size, yaw).footprint()
        old = HouseObject(1, "bed", (0.0, 0.0, 0.25), (1.0, 2.0, 0.5), -math.radians(ry)).footprint()
        assert sorted(map(tuple, new.round(9))) == sorted(map(tuple, old.round(9))), ry
        # and the local +x axis is the asset's forward +z: (sin ry, cos ry) in our x-y plane
        np.testing.assert_allclose([math.cos(yaw), math.sin(yaw)],
                                   [math.sin(math.radians(ry)), math.cos(math.radians(ry))], atol=1e-12)


def test_category_table_covers_known_categories_and_doctests() -> None:
    assert set(PROCTHOR_CATEGORY.values()) <= set(ALL_CATEGORIES)
    targets = {k: v for k, v in PROCTHOR_CATEGORY.items() if v in ("chair", "bed", "plant", "toilet", "tv_monitor", "sofa")}
    assert targets == {"Bed": "bed", "Sofa": "sofa", "Chair": "chair", "ArmChair": "chair", "Toilet": "toilet",
                       "Television": "tv_monitor", "HousePlant": "plant"}
    for mod in (categories_mod, convert_mod, rooms_mod):
        result = doctest.testmod(mod)
        assert result.attempted > 0 and result.failed == 0, mod.__name__


# ------------------------------------------------------------------------------ shared real data
@pytest.fixture(scope="module")
def shared() -> dict[str, tuple[LoadResult, list[dict[str, Any]]]]:
    if not (PROCTHOR_DIR / "asset_sizes.json").is_file():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR.resolve()}")
    assets = load_asset_sizes(PROCTHOR_DIR / "asset_sizes.json")
    out = {}
    for name in FILES:
        with gzip.open(PROCTHOR_DIR / name, "rt", encoding="utf-8") as f:
            raw = [json.loads(line) for line in f if line.strip()]
        out[name] = (load_houses(PROCTHOR_DIR / name, assets), raw)
    return out


def _houses(shared) -> list[tuple[House, dict[str, Any]]]:
    return [(h, r) for res, raw in shared.values() for h, r in strict_zip(res.houses, raw)]


@needs_data
def test_every_shared_house_loads_and_validates(shared) -> None:
    for name, (res, raw) in shared.items():
        assert len(res.houses) == FILES[name] == len(raw), name
        assert res.problems == () and res.skipped_unknown_assets == 0, (name, res.problems[:3])
        for h in res.houses:
            h.validate()
            assert h.target_categories(), h.id
    assets = load_asset_sizes(PROCTHOR_DIR / "asset_sizes.json")
    assert len(assets) == 1653
    types = {a.object_type for a in assets.assets.values()}
    assert types <= set(PROCTHOR_CATEGORY), types - set(PROCTHOR_CATEGORY)  # no type falls to "other"


@needs_data
def test_hand_checked_house(shared) -> None:
    """tiny-train line 1, read by hand from its JSON.

    room|5 Bathroom floorPolygon (5.359, 0), (5.359, 1.786), (10.719, 1.786), (10.719, 0);
    room|8 Kitchen x 7.146..10.719, z 5.359..10.719. Bed_16 (bbox x 1.5373, y 0.9165, z 2.3724) at
    (9.5078, 0.4583, 4.5653), rotation.y 270, in room|4 (x 5.359..10.719, z 1.786..5.359): its long
    side (z) must run along world x, headboard against the east wall x = 10.719 where its pillows lie.
    """
    res, _ = shared["procthor100k-tiny-train.jsonl.gz"]
    h = res.houses[0]
    assert h.id == "procthor100k-tiny-train#1"
    rooms = {r.id: r for r in h.rooms}
    c5, c8 = rooms["room|5"].shape().centroid, rooms["room|8"].shape().centroid
    assert (rooms["room|5"].room_type, c5.x, c5.y) == ("bathroom", pytest.approx(8.039), pytest.approx(0.893))
    assert (rooms["room|8"].room_type, c8.x, c8.y) == ("kitchen", pytest.approx(8.9325), pytest.approx(8.039))
    bed = _obj(h, "4|0|0")
    assert bed.name == "4|0|0/Bed_16" and bed.category == "bed" and bed.room_id == "room|4"
    assert bed.center == pytest.approx((9.5078, 4.5653, 0.4583), abs=1e-4)
    fp = bed.footprint()
    assert np.ptp(fp[:, 0]) == pytest.approx(2.3724) and np.ptp(fp[:, 1]) == pytest.approx(1.5373)
    assert fp[:, 0].max() == pytest.approx(10.694, abs=1e-3)  # 2.5 cm off the east wall
    # rotation.y 270: the bed faces west (local +x), its headboard (local -x) against the east wall
    assert math.cos(bed.yaw) == pytest.approx(-1.0) and bed.size[0] == pytest.approx(2.3724)
    assert rooms["room|4"].shape().contains(_poly(fp))
    # the other axis convention (bbox x along local x at yaw 0) pushes the bed through the north wall
    swapped = replace(bed, size=(bed.size[1], bed.size[0], bed.size[2]))
    assert not rooms["room|4"].shape().contains(_poly(swapped.footprint()))
    pillows = [o for o in h.objects if o.name.endswith("/pillow_3") and o.room_id == "room|4"]
    assert len(pillows) == 2 and all(p.center[0] > bed.center[0] + 0.5 for p in pillows)
    assert h.agent_start is not None and (h.agent_start.x, h.agent_start.y) == (6.25, 7.75)
    assert h.room_at(h.agent_start.x, h.agent_start.y).id == "room|9"
    assert math.cos(h.agent_start.yaw) == pytest.approx(-1.0)  # rotation.y 270: facing -x


def _poly(fp: np.ndarray):
    from shapely.geometry import Polygon

    return Polygon(fp)


@needs_data
def test_not_mirrored_and_rotation_sense(shared) -> None:
    """Why the picture is ProcTHOR's own top view and the yaw rule is right.

    Seen from above (looking down Unity's -y) with x to the right, Unity's z points up the page;
    ours maps (x, z) -> (x, y) unchanged and our z is up, so plotting x right / y up shows what a
    camera above ProcTHOR's house sees (not mirrored): every coordinate is copied, never negated.
    The handedness-sensitive part is the yaw: ProcTHOR's own object ids name the room they were
    placed in ("4|0|0" -> room|4), and dining chairs face their table only with the asset's +z
    turned clockwise (seen from above) by rotation.y, i.e. yaw = pi/2 - radians(rotation.y); with the
    opposite sense they face sideways on average.
    """
    for h, raw in _houses(shared):
        rooms = {r.id: r for r in h.rooms}
        for r, rr in strict_zip(h.rooms, raw["rooms"]):
            assert r.polygon == tuple((q["x"], q["z"]) for q in rr["floorPolygon"])
        for o in h.objects:
            nums = [p for p in o.name.split("/")[0].split("|") if p.isdigit()]
            assert o.room_id == f"room|{nums[0]}", (h.id, o.name)
            assert rooms[o.room_id].shape().distance(Point(o.center[:2])) == 0.0
    cos_ours, cos_flipped = [], []
    for h, _ in _houses(shared):
        tables = [o for o in h.objects if o.category in ("table", "coffee_table", "desk")]
        for c in (o for o in h.objects if o.category == "chair"):
            t = min(tables, key=lambda t: math.dist(t.center[:2], c.center[:2]), default=None)
            if t is None or math.dist(t.center[:2], c.center[:2]) > 1.5:
                continue
            to_table = np.subtract(t.center[:2], c.center[:2])
            to_table /= np.linalg.norm(to_table)
            # the mirrored rule (rotation.y counter-clockwise) would give yaw pi/2 + radians(rotation.y)
            for yaw, acc in ((c.yaw, cos_ours), (math.pi - c.yaw, cos_flipped)):
                acc.append(float(np.dot([math.cos(yaw), math.sin(yaw)], to_table)))  # local +x = forward
    assert len(cos_ours) > 100
    assert np.mean(cos_ours) > 0.85 and abs(np.mean(cos_flipped)) < 0.2


@needs_data
def test_objects_inside_rooms_clear_of_the_boundary(shared) -> None:
    """Floor-standing footprints lie in their room; ProcTHOR keeps furniture other than chairs
    (placed around tables) >= 2.5 cm off the boundary, and our footprints agree (a wrong yaw or
    axis rule would push long boxes through walls). Objects on top of others may overhang their
    support and the wall line in the data itself (e.g. a box on a coffee table), so they are not
    checked here; leaning baseball bats only get the extent of their tilted box."""
    n = 0
    for h, _ in _houses(shared):
        shapes = h.room_shapes()
        for o in h.objects:
            if o.z_min > 0.05 or o.category == "baseball_bat":
                continue
            fp = _poly(o.footprint())
            assert shapes[o.room_id].buffer(1e-3).contains(fp), (h.id, o.name)
            if o.category not in ("chair", "basketball"):
                assert shapes[o.room_id].buffer(-0.02).contains(fp), (h.id, o.name)
                n += 1
    assert n > 800


@needs_data
def test_doors_lie_on_walls_between_their_rooms(shared) -> None:
    n_doors = 0
    for h, raw in _houses(shared):
        shapes = h.room_shapes()
        faces_per_door: dict[str, int] = {}
        for w in h.walls:
            normal = np.array([-w.direction[1], w.direction[0]])
            for o in w.openings:
                if o.kind == "window":
                    assert not o.passable and o.bottom > 0.3
                    continue
                faces_per_door[o.id] = faces_per_door.get(o.id, 0) + 1
                mid = np.asarray(w.start) + w.direction * (o.start + o.end) / 2.0
                sides = {h.room_at(*(mid + s * 0.3 * normal)).id for s in (-1.0, 1.0)}
                assert sides == set(o.rooms) and len(o.rooms) == 2 and o.passable, (h.id, o.id)
                a, b = o.rooms
                shared_edge = shapes[a].boundary.intersection(shapes[b].boundary)
                assert shared_edge.length > o.end - o.start and shared_edge.distance(Point(mid)) <= w.thickness
        interior = [d["id"] for d in raw["doors"] if d["room0"] != d["room1"]]
        assert sorted(faces_per_door) == sorted(interior) and set(faces_per_door.values()) <= {2}, h.id
        n_doors += len(interior)
    assert n_doors == 128


@needs_data
def test_doorways_are_clear_of_furniture(shared) -> None:
    """ProcTHOR keeps doorways free: the 0.4 m deep strips on both sides of every door hole hold
    (almost) no floor furniture. Measuring the hole from wall0's other end would block many."""
    area, area_reversed, n = 0.0, 0.0, 0
    for h, _ in _houses(shared):
        furniture = [_poly(o.footprint()) for o in h.objects if o.z_min < 0.1 and o.z_max > 0.3]
        for w in h.walls:
            p0 = np.asarray(w.start)
            for o in (o for o in w.openings if o.kind == "door"):
                for (s0, s1), acc in (((o.start, o.end), "ours"), ((w.length - o.end, w.length - o.start), "rev")):
                    strip = LineString([p0 + w.direction * s0, p0 + w.direction * s1]).buffer(0.4, cap_style="flat")
                    a = sum(strip.intersection(f).area for f in furniture)
                    if acc == "ours":
                        area += a
                        assert a < 0.01, (h.id, o.id)
                    else:
                        area_reversed += a
                n += 1
    assert n == 256 and area < 0.05 and area_reversed > 10.0


@needs_data
def test_multi_room_houses_are_connected(shared) -> None:
    """Room graph from geometry equals ProcTHOR's topology (doors + empty walls); all connected."""
    disconnected = []
    for h, raw in _houses(shared):
        g = room_graph(h)
        truth = {frozenset((d["room0"], d["room1"])) for d in raw["doors"] if d["room0"] != d["room1"]}
        empty: dict[str, set[str]] = {}
        for w in raw["walls"]:
            if w.get("empty"):
                empty.setdefault("|".join(w["id"].split("|")[2:]), set()).add(w["roomId"])
        truth |= {frozenset(rs) for rs in empty.values() if len(rs) == 2}
        assert {frozenset((a, b)) for a in g for b in g[a]} == truth, h.id
        if len(connected_components(g)) > 1:
            disconnected.append(h.id)
    assert disconnected == []


@needs_data
def test_shared_house_with_broken_line_still_loads_the_rest(shared, tmp_path: Path) -> None:
    _, raw = shared["procthor-gen-hallway10.jsonl.gz"]
    broken = copy.deepcopy(raw[1])
    del broken["walls"][3]["polygon"]
    lines = [json.dumps(raw[0]), json.dumps(broken), json.dumps(raw[2])[:-40]]
    path = _write_jsonl(tmp_path / "real.jsonl", lines)
    res = load_houses(path, PROCTHOR_DIR / "asset_sizes.json")
    assert [h.id for h in res.houses] == ["real#1"]
    assert f"{path}:2: field walls[3].polygon: missing" in res.problems[0]
    assert res.problems[1].startswith(f"{path}:3: not valid JSON")
