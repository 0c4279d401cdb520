"""ProcTHOR loader robustness (issue 13, item 6): one bad object never drops its house.

A synthetic ProcTHOR record (one room, a bed with a pillow child, a chair, a sofa) is spoiled one
object at a time: the object is skipped with a warning that names its place in the source file
(``objects[1]``, ``objects[0].children[0]``) and its id, and the house loads with the others.
A property test fuzzes whole records: the loader returns a house or raises its documented errors,
and a spoiled object never takes the house with it.
"""

from __future__ import annotations

import copy
import json
import logging
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semnav.datasets.procthor.assets import AssetInfo, AssetTable
from semnav.datasets.procthor.convert import house_from_procthor
from semnav.datasets.procthor.load import LoadResult, load_houses
from semnav.errors import HouseValidationError, ProcTHORFormatError
from semnav.sim.house import FLOOR_TOLERANCE_M, House


def _p(x: Any, y: Any, z: Any) -> dict[str, Any]:
    return {"x": x, "y": y, "z": z}


def _wall(wid: str, a: tuple[float, float], b: tuple[float, float]) -> dict[str, Any]:
    return {"id": wid, "roomId": "room|1",
            "polygon": [_p(a[0], 0, a[1]), _p(b[0], 0, b[1]), _p(a[0], 2.5, a[1]), _p(b[0], 2.5, b[1])]}


def record() -> dict[str, Any]:
    """One 5 x 4 m bedroom (Unity x 0..5, z 0..4) with four walls and five objects."""
    return {
        "rooms": [{"id": "room|1", "roomType": "Bedroom",
                   "floorPolygon": [_p(0, 0, 0), _p(0, 0, 4), _p(5, 0, 4), _p(5, 0, 0)]}],
        "walls": [_wall("wall|1|a", (0, 0), (5, 0)), _wall("wall|1|b", (5, 0), (5, 4)),
                  _wall("wall|1|c", (5, 4), (0, 4)), _wall("wall|1|d", (0, 4), (0, 0))],
        "doors": [],
        "windows": [],
        "objects": [
            {"id": "Bed|1", "assetId": "TestBed", "position": _p(2.0, 0.25, 2.0), "rotation": _p(0, 90, 0),
             "children": [{"id": "Pillow|1", "assetId": "TestPillow", "position": _p(2.8, 0.55, 2.0),
                           "rotation": _p(0, 90, 0)}]},
            {"id": "Chair|1", "assetId": "TestChair", "position": _p(4.0, 0.45, 1.0), "rotation": _p(0, 30, 0)},
            {"id": "Sofa|1", "assetId": "TestSofa", "position": _p(1.0, 0.4, 3.3), "rotation": _p(0, 180, 0)},
            {"id": "Plant|1", "assetId": "TestPlant", "position": _p(4.5, 0.3, 3.5), "rotation": _p(0, 0, 0)},
        ],
        "metadata": {"agent": {"position": _p(3.5, 0.9, 2.5), "rotation": _p(0, 0, 0), "horizon": 0}},
    }


ASSETS = AssetTable({
    "TestBed": AssetInfo("Bed", (1.0, 0.5, 2.0)),
    "TestPillow": AssetInfo("Pillow", (0.5, 0.1, 0.3)),
    "TestChair": AssetInfo("Chair", (0.5, 0.9, 0.6)),
    "TestSofa": AssetInfo("Sofa", (2.0, 0.8, 0.9)),
    "TestPlant": AssetInfo("HousePlant", (0.4, 0.6, 0.4)),
}, source="test")

ALL_IDS = ["Bed|1", "Pillow|1", "Chair|1", "Sofa|1", "Plant|1"]


def _ids(house: House) -> list[str]:
    return [o.name.split("/")[0] for o in house.objects]


def test_the_synthetic_record_loads_whole() -> None:
    h = house_from_procthor(record(), ASSETS, "synthetic")
    assert _ids(h) == ALL_IDS and [o.instance_id for o in h.objects] == [1, 2, 3, 4, 5]


def _spoil_below_floor(d: dict[str, Any]) -> None:
    # the chair is 0.9 m tall: centre at 0.39 m puts its bottom 6 cm below the floor (the case)
    d["objects"][1]["position"]["y"] = 0.45 - 0.06


def _spoil_nan(d: dict[str, Any]) -> None:
    d["objects"][1]["position"]["x"] = math.nan


@pytest.mark.parametrize(("spoil", "words"), [
    (_spoil_below_floor, "below the floor"),
    (_spoil_nan, "objects[1].position.x: expected a finite number, got nan"),
])
def test_one_bad_object_is_skipped_with_its_source_index_and_id(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, spoil: Any, words: str
) -> None:
    """Issue 13 item 6: before, the whole house was dropped ('objects[1] ... is below the floor' named the
    index in the converted list, not the source file)."""
    d = record()
    spoil(d)
    path = tmp_path / "h.jsonl"
    path.write_text(json.dumps(d) + "\n", encoding="utf-8")  # json writes NaN as NaN, as Python reads it
    with caplog.at_level(logging.WARNING, logger="semnav.datasets.procthor"):
        res = load_houses(path, ASSETS)
    assert isinstance(res, LoadResult) and len(res.houses) == 1
    assert _ids(res.houses[0]) == ["Bed|1", "Pillow|1", "Sofa|1", "Plant|1"]
    assert [o.instance_id for o in res.houses[0].objects] == [1, 2, 3, 4]  # ids stay dense
    assert res.skipped_bad_objects == 1
    (msg,) = res.problems
    assert msg.startswith(f"{path}:1: objects[1] (id 'Chair|1'): object skipped") and words in msg
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert warnings == [msg]


def test_a_bad_child_is_named_by_its_path_in_the_source(caplog: pytest.LogCaptureFixture) -> None:
    d = record()
    d["objects"][0]["children"][0]["position"]["y"] = -1.0
    with caplog.at_level(logging.WARNING, logger="semnav.datasets.procthor"):
        h = house_from_procthor(d, ASSETS, "child")
    assert _ids(h) == ["Bed|1", "Chair|1", "Sofa|1", "Plant|1"]
    (w,) = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert "objects[0].children[0] (id 'Pillow|1'): object skipped" in w and "below the floor" in w


def test_a_bad_parent_keeps_its_children() -> None:
    """Children carry their own world positions: a parent with a broken field does not take them along."""
    d = record()
    d["objects"][0]["position"] = "under the bed"
    h = house_from_procthor(d, ASSETS, "parent")
    assert _ids(h) == ["Pillow|1", "Chair|1", "Sofa|1", "Plant|1"]


@pytest.mark.parametrize("spoil", [
    lambda d: d["objects"].__setitem__(2, "not an object"),
    lambda d: d["objects"][2].pop("id"),
    lambda d: d["objects"][2].__setitem__("assetId", 7),
    lambda d: d["objects"][2].__setitem__("rotation", {"x": 0, "y": "left", "z": 0}),
    lambda d: d["objects"][2]["position"].__setitem__("z", 10**400),
    lambda d: d["objects"][2]["position"].__setitem__("y", True),
])
def test_malformed_objects_are_skipped_not_the_house(spoil: Any) -> None:
    d = record()
    spoil(d)
    h = house_from_procthor(d, ASSETS, "malformed")
    assert _ids(h) == ["Bed|1", "Pillow|1", "Chair|1", "Plant|1"]


def test_a_malformed_children_list_skips_the_children_only(caplog: pytest.LogCaptureFixture) -> None:
    d = record()
    d["objects"][0]["children"] = {"id": "oops"}
    with caplog.at_level(logging.WARNING, logger="semnav.datasets.procthor"):
        h = house_from_procthor(d, ASSETS, "children")
    assert _ids(h) == ["Bed|1", "Chair|1", "Sofa|1", "Plant|1"]
    assert any("objects[0].children (id 'Bed|1'): children skipped" in r.getMessage() for r in caplog.records)


def test_a_bad_agent_start_drops_the_start_not_the_house(tmp_path: Path) -> None:
    d = record()
    d["metadata"]["agent"]["position"]["z"] = math.inf
    path = tmp_path / "a.jsonl"
    path.write_text(json.dumps(d) + "\n", encoding="utf-8")
    res = load_houses(path, ASSETS)
    (h,) = res.houses
    assert h.agent_start is None and len(h.objects) == 5
    assert any("metadata.agent" in p and "start dropped" in p for p in res.problems)


def test_an_object_just_within_the_floor_tolerance_stays() -> None:
    d = record()
    d["objects"][1]["position"]["y"] = 0.45 - FLOOR_TOLERANCE_M + 0.005
    assert _ids(house_from_procthor(d, ASSETS, "ok")) == ALL_IDS


def test_a_room_with_two_corners_is_a_malformed_house_not_a_crash(tmp_path: Path) -> None:
    d = record()
    d["rooms"][0]["floorPolygon"] = d["rooms"][0]["floorPolygon"][:2]
    with pytest.raises(ProcTHORFormatError, match=r"rooms\[0\]\.floorPolygon: needs at least 3 corners"):
        house_from_procthor(d, ASSETS, "flat")
    path = tmp_path / "r.jsonl"
    path.write_text(json.dumps(d) + "\n" + json.dumps(record()) + "\n", encoding="utf-8")
    res = load_houses(path, ASSETS)
    assert [h.id for h in res.houses] == ["r#2"] and "rooms[0].floorPolygon" in res.problems[0]


# ----------------------------------------------------------------------------------- fuzzing
JSON_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(10**30), max_value=10**30), st.just(10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-10.0, 10.0), st.text(max_size=6),
)
JSON_VALUES = st.recursive(
    JSON_SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=6,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices) into a JSON tree, the root excluded."""
    out: list[tuple[Any, ...]] = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
    for k, v in items:
        out.append((*prefix, k))
        out.extend(_paths(v, (*prefix, k)))
    return out


PATHS = _paths(record())


@st.composite
def spoiled_records(draw: st.DrawFn) -> tuple[dict[str, Any], list[tuple[Any, ...]]]:
    """The synthetic record with 1-3 places replaced by random JSON values or deleted."""
    d = copy.deepcopy(record())
    touched: list[tuple[Any, ...]] = []
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        node: Any = d
        try:
            for k in path[:-1]:
                node = node[k]
            if isinstance(node, (dict, list)) and (path[-1] in node if isinstance(node, dict) else path[-1] < len(node)):
                if draw(st.booleans()) and isinstance(node, dict):
                    del node[path[-1]]
                else:
                    node[path[-1]] = draw(JSON_VALUES)
                touched.append(path)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier change removed or replaced this place
    return d, touched


_OWN = {0: {"Bed|1", "Pillow|1"}, 1: {"Chair|1"}, 2: {"Sofa|1"}, 3: {"Plant|1"}}


def _objects_touched(path: tuple[Any, ...]) -> set[str] | None:
    """The object ids a change at ``path`` may lose, or None when it is not inside one object."""
    if path[0] != "objects" or len(path) == 1:
        return None
    if path[1] == 0 and len(path) >= 3:
        return {"Pillow|1"} if path[2] == "children" else {"Bed|1"}
    return _OWN[path[1]]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spoiled_records())
def test_fuzzed_records_load_or_raise_documented_errors(case: tuple[dict[str, Any], list[tuple[Any, ...]]]) -> None:
    """Never an undocumented exception; changes inside objects never drop the house, and every object
    no change touched is still there."""
    d, touched = case
    lost = [_objects_touched(p) for p in touched]
    objects_only = all(t is not None for t in lost)
    try:
        house = house_from_procthor(d, ASSETS, "fuzz")
    except (ProcTHORFormatError, HouseValidationError):
        assert not objects_only, f"a change inside objects dropped the house: {touched}"
        return
    assert isinstance(house, House) and len(house.objects) <= len(ALL_IDS)
    if objects_only:
        may_lose = set().union(*[t for t in lost if t is not None])
        assert set(ALL_IDS) - may_lose <= set(_ids(house)), (touched, _ids(house))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(spoiled_records(), min_size=1, max_size=3))
def test_fuzzed_files_load_or_raise_procthor_format_error(tmp_path_factory: pytest.TempPathFactory,
                                                           cases: list[tuple[dict[str, Any], Any]]) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "houses.jsonl"
    lines = [json.dumps(d) for d, _ in cases] + [json.dumps(record())]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    res = load_houses(path, ASSETS)  # the last line is good: a result, never an exception
    assert res.houses[-1].id == f"houses#{len(lines)}" and len(res.houses[-1].objects) == 5
