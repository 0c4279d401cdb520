"""The habitat-lab integration modules that import no habitat: frames, dataset, embodiment, _require.

habitat-lab is not installed where these run (tests/habitat/ has its own environment): everything here
is plain numpy / JSON / nested dicts. The frame map is checked against a rotation matrix computed
here from the quaternion; the exported dataset against habitat's ObjectNav-v1 fields and against the
simulator's own success regions; the embodiment reader against dicts shaped like habitat's config.
"""

from __future__ import annotations

import gzip
import importlib.util
import json
import math
import os
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from semnav.categories import GOAL_ID
from semnav.datasets.habitat import objectnav as ds
from semnav.datasets.habitat.frames import (
    float32_exact,
    habitat_position,
    habitat_positions,
    habitat_rotation,
    world_xy,
    world_yaw,
)
from semnav.envs.habitat import _require
from semnav.envs.habitat.embodiment import action_names, sim_config_from_habitat
from semnav.errors import ConfigError, DependencyNotInstalled, SemNavError
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec, HouseTask, SamplerConfig, sample_episodes
from semnav.sim.houses import ProceduralHouses

HABITAT_PRESENT = importlib.util.find_spec("habitat") is not None
COORD = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)
YAW = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)
PROPS = settings(max_examples=200, deadline=None)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _ang(a: float, b: float) -> float:
    """Unsigned angular difference of two angles, radians."""
    return abs(_wrap(a - b))


def _rotmat(q: list[float]) -> np.ndarray:
    """Rotation matrix of a unit quaternion given as habitat's coefficients [x, y, z, w]."""
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _qmul(a: list[float], b: list[float]) -> list[float]:
    """Hamilton product a * b of [x, y, z, w] quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz]


# ---------------------------------------------------------------------------------------------- frames


def _frame_matrix() -> np.ndarray:
    """Columns: where our world +x, +y, +z (up) land in habitat's frame."""
    ex = habitat_position((1.0, 0.0))
    ey = habitat_position((0.0, 1.0))
    ez = habitat_position((0.0, 0.0), height=1.0)
    return np.stack([ex, ey, ez], axis=1)


def test_frame_map_is_a_proper_rotation() -> None:
    m = _frame_matrix()
    np.testing.assert_array_equal(m[:, 0], [1.0, 0.0, 0.0])  # our +x -> habitat +x
    np.testing.assert_array_equal(m[:, 1], [0.0, 0.0, -1.0])  # our +y -> habitat -z
    np.testing.assert_array_equal(m[:, 2], [0.0, 1.0, 0.0])  # our up -> habitat +y (up)
    np.testing.assert_allclose(m.T @ m, np.eye(3), atol=0)
    assert np.linalg.det(m) == pytest.approx(1.0)  # right-handed, not a reflection


@PROPS
@given(COORD, COORD, COORD)
def test_habitat_position_is_the_frame_rotation_and_world_xy_inverts_it(x: float, y: float, h: float) -> None:
    p = habitat_position((x, y), height=h)
    assert p.shape == (3,) and p.dtype == np.float64
    np.testing.assert_array_equal(p, _frame_matrix() @ np.array([x, y, h]))
    assert world_xy(p) == (x, y)
    assert world_xy(p.tolist()) == (x, y)
    assert habitat_position(np.array([x, y]))[1] == 0.0


@PROPS
@given(st.lists(st.tuples(COORD, COORD), min_size=0, max_size=6), COORD)
def test_habitat_positions_matches_habitat_position_row_by_row(pts: list[tuple[float, float]], h: float) -> None:
    arr = np.array(pts, dtype=np.float64).reshape(-1, 2)
    out = habitat_positions(arr, h)
    assert out.shape == (len(pts), 3)
    for row, p in zip(out, pts):
        np.testing.assert_array_equal(row, habitat_position(p, h))


@PROPS
@given(YAW)
def test_habitat_rotation_is_a_unit_quaternion_about_up(yaw: float) -> None:
    q = habitat_rotation(yaw)
    assert len(q) == 4
    x, y, z, w = q
    assert x == 0.0 and z == 0.0
    assert x * x + y * y + z * z + w * w == pytest.approx(1.0, abs=1e-12)
    r = _rotmat(q)
    np.testing.assert_allclose(r @ np.array([0.0, 1.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)  # up stays up
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)


@PROPS
@given(YAW)
def test_forward_of_habitat_rotation_is_our_heading(yaw: float) -> None:
    fwd = _rotmat(habitat_rotation(yaw)) @ np.array([0.0, 0.0, -1.0])  # habitat agents look along -z
    np.testing.assert_allclose(fwd, [math.cos(yaw), 0.0, -math.sin(yaw)], atol=1e-12)
    # ... which is our heading direction (cos, sin, 0) carried through the frame map
    np.testing.assert_allclose(fwd, _frame_matrix() @ np.array([math.cos(yaw), math.sin(yaw), 0.0]), atol=1e-12)


def test_habitat_identity_rotation_is_our_yaw_half_pi() -> None:
    np.testing.assert_allclose(habitat_rotation(math.pi / 2), [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    assert world_yaw([0.0, 0.0, 0.0, 1.0]) == pytest.approx(math.pi / 2, abs=1e-15)


@PROPS
@given(YAW)
def test_world_yaw_inverts_habitat_rotation(yaw: float) -> None:
    back = world_yaw(habitat_rotation(yaw))
    assert -math.pi <= back < math.pi
    assert _ang(back, _wrap(yaw)) < 1e-9


@PROPS
@given(YAW, st.floats(min_value=-0.5, max_value=0.5), st.floats(min_value=-0.5, max_value=0.5))
def test_world_yaw_ignores_a_small_tilt(yaw: float, pitch: float, roll: float) -> None:
    # pitch about the agent's own x axis, roll about its own z axis, then the heading about +y
    q_pitch = [math.sin(pitch / 2), 0.0, 0.0, math.cos(pitch / 2)]
    q_roll = [0.0, 0.0, math.sin(roll / 2), math.cos(roll / 2)]
    q = _qmul(habitat_rotation(yaw), q_pitch)
    assert _ang(world_yaw(q), yaw) < 1e-9
    # roll before pitch moves the forward vector off the heading plane only by a tilt as well
    q2 = _qmul(habitat_rotation(yaw), _qmul(q_pitch, q_roll))
    fwd = _rotmat(q2) @ np.array([0.0, 0.0, -1.0])
    assert _ang(world_yaw(q2), math.atan2(-fwd[2], fwd[0])) < 1e-9


@PROPS
@given(YAW)
def test_world_yaw_reads_numpy_quaternion_components_as_wxyz(yaw: float) -> None:
    x, y, z, w = habitat_rotation(yaw)
    q = SimpleNamespace(components=np.array([w, x, y, z]))
    assert _ang(world_yaw(q), yaw) < 1e-9


def test_world_yaw_components_are_not_read_as_xyzw() -> None:
    x, y, z, w = habitat_rotation(0.3)
    as_wxyz = world_yaw(SimpleNamespace(components=(w, x, y, z)))
    assert as_wxyz == pytest.approx(0.3, abs=1e-12)
    # the same four numbers as a plain [x, y, z, w] list are a different rotation
    assert abs(world_yaw([w, x, y, z]) - 0.3) > 0.1


@PROPS
@given(st.lists(st.floats(min_value=-3e38, max_value=3e38, allow_nan=False, allow_infinity=False), max_size=5))
def test_float32_exact_returns_floats_float32_holds(values: list[float]) -> None:
    out = float32_exact(values)
    assert len(out) == len(values)
    for v, r in zip(values, out):
        assert type(r) is float
        assert float(np.float32(r)) == r  # float32 holds it exactly
        assert r == float(np.float32(v))  # and it is the nearest float32
        assert abs(r - v) <= abs(v) * 2.0 ** -24 + 1e-45 * 2


def test_float32_exact_of_an_array() -> None:
    out = float32_exact(np.array([0.1, -2.0, 1.0 / 3.0]))
    assert out[1] == -2.0
    assert out[0] != 0.1 and abs(out[0] - 0.1) < 1e-8
    assert np.float32(out[2]) == np.float32(1.0 / 3.0)


# --------------------------------------------------------------------------------------------- dataset

SIM = SimConfig(width=64, height=48)


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    houses = ProceduralHouses()
    eps = sample_episodes(houses, 6, 0, SamplerConfig(episodes_per_house=3), SIM.occupancy, SIM.camera_height,
                          SIM.success_distance)
    assert len(eps) == 6 and len({e.house_id for e in eps}) >= 2
    out = tmp_path_factory.mktemp("habitat_ds")
    cfg = ds.export_dataset(houses, {"houses": "procedural", "asset_sizes": None}, eps, out, SIM, "val")
    path = out / "objectnav" / "val" / "val.json.gz"
    with gzip.open(path, "rt", encoding="utf-8") as f:
        data = json.load(f)
    return {"houses": houses, "episodes": eps, "out": out.resolve(), "cfg": cfg, "path": path, "data": data}


def test_export_writes_the_three_kinds_of_file(exported: dict[str, Any]) -> None:
    out: Path = exported["out"]
    assert exported["cfg"] == out / ds.CONFIG_NAME and exported["cfg"].is_file()
    assert exported["path"].is_file()
    scenes = sorted(p.name for p in (out / ds.SCENES_DIR).iterdir())
    assert scenes == sorted(ds.scene_filename(h) for h in {e.house_id for e in exported["episodes"]})
    assert not list(out.rglob("*.tmp"))


def test_export_has_objectnav_v1_episode_fields(exported: dict[str, Any]) -> None:
    data = exported["data"]
    eps: list[EpisodeSpec] = exported["episodes"]
    assert [r["episode_id"] for r in data["episodes"]] == [e.episode_id for e in eps]
    for row, spec in zip(data["episodes"], eps):
        assert row["scene_id"] == ds.scene_filename(spec.house_id)
        assert (exported["out"] / ds.SCENES_DIR / row["scene_id"]).is_file()
        assert len(row["start_position"]) == 3 and all(isinstance(v, float) for v in row["start_position"])
        assert row["start_position"][1] == 0.0
        assert len(row["start_rotation"]) == 4
        assert row["object_category"] == spec.object_category
        assert row["info"]["geodesic_distance"] == spec.geodesic_distance
        assert row["info"]["semnav_episode_id"] == spec.episode_id
        assert row["info"]["house_id"] == spec.house_id
        assert row["goals"] == []
        key = f"{os.path.basename(row['scene_id'])}_{row['object_category']}"
        assert key in data["goals_by_category"]


def test_export_category_maps_are_hm3d_goal_ids(exported: dict[str, Any]) -> None:
    data = exported["data"]
    assert data["category_to_task_category_id"] == GOAL_ID
    assert len(GOAL_ID) == 6
    assert set(data["category_to_scene_annotation_category_id"]) == set(GOAL_ID)
    assert all(isinstance(v, int) for v in data["category_to_scene_annotation_category_id"].values())


def test_export_goals_carry_view_points_facing_their_object(exported: dict[str, Any]) -> None:
    data = exported["data"]
    houses = exported["houses"]
    keys = {f"{ds.scene_filename(e.house_id)}_{e.object_category}": (e.house_id, e.object_category)
            for e in exported["episodes"]}
    assert set(data["goals_by_category"]) == set(keys)  # one entry per (scene, category) of the episodes
    for key, goals in data["goals_by_category"].items():
        assert goals
        house_id, category = keys[key]
        house = houses.get(house_id)
        for g in goals:
            assert g["object_category"] == category
            ob = next(o for o in house.objects if str(o.instance_id) == g["object_id"])
            assert ob.category == category
            np.testing.assert_allclose(g["position"], habitat_position(ob.center[:2], ob.center[2]), atol=0)
            assert g["view_points"]
            for vp in g["view_points"]:
                pos = vp["agent_state"]["position"]
                assert len(pos) == 3 and pos[1] == 0.0
                x, y = world_xy(pos)
                facing = math.atan2(ob.center[1] - y, ob.center[0] - x)
                assert _ang(world_yaw(vp["agent_state"]["rotation"]), facing) < 1e-9


def test_view_points_are_exactly_the_success_cells(exported: dict[str, Any]) -> None:
    data = exported["data"]
    houses = exported["houses"]
    tasks: dict[str, HouseTask] = {}
    checked = 0
    for row in data["episodes"]:
        hid = row["info"]["house_id"]
        if hid not in tasks:
            tasks[hid] = HouseTask(houses.get(hid), SIM.occupancy, SIM.camera_height, SIM.success_distance, SIM.visibility)
        task = tasks[hid]
        goal = task.goal(row["object_category"])
        key = f"{os.path.basename(row['scene_id'])}_{row['object_category']}"
        goals = data["goals_by_category"][key]
        assert {int(g["object_id"]) for g in goals} == set(goal.instance_ids)
        cells: set[tuple[int, int]] = set()
        for g in goals:
            xy = np.array([world_xy(vp["agent_state"]["position"]) for vp in g["view_points"]])
            c = task.grid.to_cell(xy)
            assert task.grid.inside(c).all()
            per = {(int(r), int(k)) for r, k in c}
            assert len(per) == len(c)  # one view point per cell
            cells |= per
        want = {(int(r), int(k)) for r, k in np.argwhere(goal.success)}
        assert cells == want
        assert all(task.grid.navigable[r, k] for r, k in cells)
        checked += 1
    assert checked == len(exported["episodes"])


def test_episode_specs_read_the_export_back(exported: dict[str, Any]) -> None:
    back = ds.episode_specs(exported["path"])
    eps: list[EpisodeSpec] = exported["episodes"]
    assert [b.episode_id for b in back] == [e.episode_id for e in eps]
    for b, e in zip(back, eps):
        assert b.house_id == e.house_id
        assert b.object_category == e.object_category
        assert b.geodesic_distance == e.geodesic_distance
        assert _ang(b.start_yaw, e.start_yaw) < 1e-12
        assert b.start_position == tuple(float(np.float32(v)) for v in e.start_position)
        assert all(float(np.float32(v)) == v for v in b.start_position)
        assert np.allclose(b.start_position, e.start_position, rtol=0, atol=1e-6)


def test_scene_files_round_trip(exported: dict[str, Any], tmp_path: Path) -> None:
    for hid in {e.house_id for e in exported["episodes"]}:
        sf = ds.SceneFile.read(exported["out"] / ds.SCENES_DIR / ds.scene_filename(hid))
        assert sf == ds.SceneFile(hid, "procedural", None, SIM.grid_resolution, SIM.agent_radius, SIM.camera_height,
                                  SIM.success_distance)
    other = ds.SceneFile("train_7", "/data/procthor/houses.jsonl.gz", "/data/procthor/asset_sizes.json", 0.1, 0.25,
                         1.2, 0.5)
    p = tmp_path / "x.semnav.json"
    p.write_text(json.dumps(other.to_json()), encoding="utf-8")
    assert ds.SceneFile.read(p) == other
    assert ds.SceneFile.read(str(p)) == other


def test_scene_file_refuses_missing_foreign_and_newer_files(tmp_path: Path) -> None:
    good = ds.SceneFile("h", "procedural", None, 0.05, 0.18, 0.88, 1.0).to_json()
    missing = tmp_path / "nope.semnav.json"
    with pytest.raises(SemNavError, match="not on disk") as e:
        ds.SceneFile.read(missing)
    assert str(missing) in str(e.value)
    cases = {
        "foreign.json": json.dumps({"format": "glb", "house_id": "h"}),
        "list.json": json.dumps([good]),
        "broken.json": "{not json",
    }
    for name, text in cases.items():
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        with pytest.raises(SemNavError, match="not a semnav scene file") as e:
            ds.SceneFile.read(p)
        assert str(p) in str(e.value)
    newer = tmp_path / "newer.semnav.json"
    newer.write_text(json.dumps({**good, "version": ds.SCENE_VERSION + 1}), encoding="utf-8")
    with pytest.raises(SemNavError, match="newer") as e:
        ds.SceneFile.read(newer)
    assert str(newer) in str(e.value) and str(ds.SCENE_VERSION + 1) in str(e.value)
    same = tmp_path / "same.semnav.json"
    same.write_text(json.dumps({**good, "version": ds.SCENE_VERSION}), encoding="utf-8")
    assert ds.SceneFile.read(same).house_id == "h"


def test_scene_filename_sanitises_ids() -> None:
    assert ds.scene_filename("a/b c") == "a_b_c.semnav.json"
    assert ds.scene_filename("proc-12") == "proc-12.semnav.json"
    assert ds.scene_filename("train_3.v2") == "train_3.v2.semnav.json"
    assert ds.scene_filename("x\\y:z") == "x_y_z.semnav.json"


@PROPS
@given(st.text(min_size=1, max_size=20))
def test_scene_filename_is_a_plain_file_name(house_id: str) -> None:
    name = ds.scene_filename(house_id)
    assert name.endswith(ds.SCENE_SUFFIX)
    stem = name[: -len(ds.SCENE_SUFFIX)]
    assert stem and all(ch.isascii() and (ch.isalnum() or ch in "_.-") for ch in stem)
    assert Path(name).name == name


def test_export_refuses_no_episodes_and_bad_splits(exported: dict[str, Any], tmp_path: Path) -> None:
    houses = exported["houses"]
    eps = exported["episodes"][:1]
    with pytest.raises(SemNavError, match="no episodes"):
        ds.export_dataset(houses, {}, [], tmp_path / "empty", SIM)
    for split in ("", "val/x", "a b", "../val"):
        out = tmp_path / f"bad{len(split)}"
        with pytest.raises(SemNavError, match="split"):
            ds.export_dataset(houses, {}, eps, out, SIM, split)
        assert not out.exists()  # refused before anything is written


def test_export_refuses_house_ids_that_share_a_scene_file(tmp_path: Path) -> None:
    from tests.houses import two_room_house

    from semnav.sim.houses import HouseList

    h = two_room_house()
    src = HouseList([replace(h, id="a b"), replace(h, id="a/b")])
    eps = [EpisodeSpec("e1", "a b", (1.0, 1.0), 0.0, "bed", 5.0), EpisodeSpec("e2", "a/b", (1.0, 2.0), 0.0, "bed", 5.0)]
    with pytest.raises(SemNavError, match="a_b"):
        ds.export_dataset(src, {}, eps, tmp_path / "c", SIM)


def test_export_refuses_a_category_without_view_points(exported: dict[str, Any], tmp_path: Path) -> None:
    spec = replace(exported["episodes"][0], object_category="no_such_category", episode_id="odd-1")
    with pytest.raises(SemNavError, match="odd-1"):
        ds.export_dataset(exported["houses"], {}, [spec], tmp_path / "o", SIM)


def test_exported_yaml_is_the_config_of_the_export(exported: dict[str, Any]) -> None:
    out: Path = exported["out"]
    text = exported["cfg"].read_text(encoding="utf-8")
    assert text == ds.habitat_config_yaml(out, SIM, "val")
    assert "type: Semnav-v0" in text
    assert f"data_path: {out}/objectnav/{{split}}/{{split}}.json.gz" in text
    assert f"scenes_dir: {out / ds.SCENES_DIR}" in text
    assert "success_distance: 0.01" in text and ds.SUCCESS_EPSILON_M == 0.01
    h = yaml.safe_load(text)["habitat"]
    assert h["dataset"]["data_path"].format(split="val") == str(exported["path"])
    assert h["dataset"]["split"] == "val" and h["dataset"]["type"] == "ObjectNav-v1"


def test_config_yaml_carries_the_embodiment(tmp_path: Path) -> None:
    sim = SimConfig(width=320, height=240, hfov_deg=90.0, camera_height=1.2, min_depth=0.1, max_depth=10.0,
                    forward_step=0.1, turn_deg=15.0, agent_radius=0.25, max_steps=300, success_distance=0.5,
                    grid_resolution=0.1)
    text = ds.habitat_config_yaml(tmp_path, sim, "mini_val")
    for line in ("type: Semnav-v0", "max_episode_steps: 300", "forward_step_size: 0.1", "turn_angle: 15",
                 "radius: 0.25", "width: 320", "height: 240", "hfov: 90", "min_depth: 0.1", "max_depth: 10.0",
                 "position: [0, 1.2, 0]", "success_distance: 0.01", "split: mini_val"):
        assert line in text, line
    h = yaml.safe_load(text)["habitat"]
    assert h["simulator"]["type"] == "Semnav-v0"
    assert h["task"]["measurements"]["success"]["success_distance"] == ds.SUCCESS_EPSILON_M
    # the embodiment reader gives back the robot the config was written for
    assert sim_config_from_habitat(h, base=sim) == sim
    assert sim_config_from_habitat({"habitat": h}, base=sim) == sim
    assert "turn_angle: 12.5" in ds.habitat_config_yaml(tmp_path, replace(sim, turn_deg=12.5), "val")


def test_spec_of_a_habitat_episode() -> None:
    ep = {"episode_id": "7", "scene_id": "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb",
          "start_position": [1.5, 0.13, -2.25], "start_rotation": habitat_rotation(0.4),
          "object_category": "chair", "info": {}}
    s = ds.spec_of_episode(ep)
    assert s.episode_id == "TEEsavR23oF-7"
    assert s.house_id == ep["scene_id"]
    assert s.start_position == (1.5, 2.25)
    assert s.start_yaw == pytest.approx(0.4, abs=1e-12)
    assert s.object_category == "chair"
    assert math.isnan(s.geodesic_distance)
    s2 = ds.spec_of_episode({**ep, "info": {"geodesic_distance": 3.5}})
    assert s2.geodesic_distance == 3.5
    no_id = {k: v for k, v in ep.items() if k != "episode_id"}
    assert ds.spec_of_episode({**no_id, "info": None}, 4).episode_id == "TEEsavR23oF-4"


def test_read_dataset_plain_json_and_refusals(tmp_path: Path) -> None:
    ep = {"episode_id": "0", "scene_id": "a/b.glb", "start_position": [0.0, 0.0, 0.0],
          "start_rotation": [0.0, 0.0, 0.0, 1.0], "object_category": "bed"}
    p = tmp_path / "plain.json"
    p.write_text(json.dumps({"episodes": [ep]}), encoding="utf-8")
    (s,) = ds.episode_specs(p)
    assert s.episode_id == "b-0" and s.start_yaw == pytest.approx(math.pi / 2)
    missing = tmp_path / "none.json.gz"
    with pytest.raises(SemNavError, match="not on disk") as e:
        ds.read_dataset(missing)
    assert str(missing) in str(e.value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"scenes": []}), encoding="utf-8")
    with pytest.raises(SemNavError, match="episodes"):
        ds.read_dataset(bad)
    notgz = tmp_path / "fake.json.gz"  # plain JSON whatever its name: read as it is (compression is told by content)
    notgz.write_text("{}", encoding="utf-8")
    with pytest.raises(SemNavError, match="no 'episodes' list"):
        ds.read_dataset(notgz)
    corrupt = tmp_path / "corrupt.json.gz"
    corrupt.write_bytes(b"\x1f\x8b" + b"not deflate data" * 4)
    with pytest.raises(SemNavError, match="cannot be read"):
        ds.read_dataset(corrupt)


# ------------------------------------------------------------------------------------------ embodiment


def _habitat_cfg(*, turn: float = 30, step: float = 0.25, width: int = 640, height: int = 480, hfov: float = 79,
                 cam: float = 0.88, min_depth: float = 0.5, max_depth: float = 5.0, radius: float = 0.18,
                 steps: int = 500) -> dict[str, Any]:
    """A nested dict shaped like habitat's objectnav_hm3d config (HM3D's values by default)."""
    return {"habitat": {
        "simulator": {
            "forward_step_size": step,
            "turn_angle": turn,
            "agents_order": ["main_agent"],
            "agents": {"main_agent": {"height": cam, "radius": radius, "sim_sensors": {
                "rgb_sensor": {"type": "HabitatSimRGBSensor", "width": width, "height": height, "hfov": hfov,
                               "position": [0, cam, 0], "orientation": [0.0, 0.0, 0.0]},
                "depth_sensor": {"type": "HabitatSimDepthSensor", "width": width, "height": height, "hfov": hfov,
                                 "position": [0, cam, 0], "min_depth": min_depth, "max_depth": max_depth,
                                 "normalize_depth": True},
            }}},
        },
        "environment": {"max_episode_steps": steps},
        "task": {"actions": {"stop": {"type": "StopAction"}, "move_forward": {"type": "MoveForwardAction"},
                             "turn_left": {"type": "TurnLeftAction"}, "turn_right": {"type": "TurnRightAction"},
                             "look_up": {"type": "LookUpAction"}, "look_down": {"type": "LookDownAction"}}},
    }}


def _sensors(cfg: dict[str, Any]) -> dict[str, Any]:
    return cfg["habitat"]["simulator"]["agents"]["main_agent"]["sim_sensors"]


def test_hm3d_config_is_our_default_robot() -> None:
    cfg = _habitat_cfg()
    assert sim_config_from_habitat(cfg) == SimConfig()
    assert sim_config_from_habitat(cfg["habitat"]) == SimConfig()


def test_other_embodiments_come_through_exactly() -> None:
    cfg = _habitat_cfg(turn=15, step=0.1, width=320, height=240, hfov=90, cam=1.2, min_depth=0.1, max_depth=10.0,
                       radius=0.25, steps=300)
    base = SimConfig(success_distance=0.3, grid_resolution=0.02)
    got = sim_config_from_habitat(cfg, base=base)
    assert got == SimConfig(width=320, height=240, hfov_deg=90.0, camera_height=1.2, min_depth=0.1, max_depth=10.0,
                            forward_step=0.1, turn_deg=15.0, agent_radius=0.25, max_steps=300,
                            success_distance=0.3, grid_resolution=0.02)
    assert type(got.width) is int and type(got.max_steps) is int


def test_the_first_agent_of_agents_order_is_the_robot() -> None:
    cfg = _habitat_cfg()
    sim = cfg["habitat"]["simulator"]
    other = json.loads(json.dumps(sim["agents"]["main_agent"]))
    other["radius"] = 0.3
    sim["agents"] = {"helper": json.loads(json.dumps(sim["agents"]["main_agent"])), "robot": other}
    sim["agents_order"] = ["robot", "helper"]
    assert sim_config_from_habitat(cfg).agent_radius == 0.3


@pytest.mark.parametrize("spoil, key", [
    (lambda s: s["depth_sensor"].update(width=320), "rgb_sensor.width"),
    (lambda s: s["depth_sensor"].update(hfov=90), "rgb_sensor.hfov"),
    (lambda s: s["depth_sensor"].update(position=[0, 1.0, 0]), "position"),
    (lambda s: s["rgb_sensor"].update(orientation=[-0.5, 0.0, 0.0]), "rgb_sensor.orientation"),
    (lambda s: s["depth_sensor"].update(orientation=[0.0, 0.1, 0.0]), "depth_sensor.orientation"),
    (lambda s: s["depth_sensor"].update(normalize_depth=False), "depth_sensor.normalize_depth"),
    (lambda s: s.pop("depth_sensor"), "no depth sensor"),
    (lambda s: s.pop("rgb_sensor"), "no rgb sensor"),
])
def test_configs_our_mapping_cannot_serve_are_refused_by_key(spoil: Any, key: str) -> None:
    cfg = _habitat_cfg()
    spoil(_sensors(cfg))
    with pytest.raises(ConfigError) as e:
        sim_config_from_habitat(cfg)
    assert key in str(e.value)
    assert "sim_sensors" in str(e.value)


def test_missing_keys_and_bad_values_are_config_errors() -> None:
    cfg = _habitat_cfg()
    del cfg["habitat"]["simulator"]["agents"]
    with pytest.raises(ConfigError, match="'agents'"):
        sim_config_from_habitat(cfg)
    cfg = _habitat_cfg()
    del _sensors(cfg)["rgb_sensor"]["width"]
    with pytest.raises(ConfigError, match="'width'"):
        sim_config_from_habitat(cfg)
    with pytest.raises(ConfigError, match="turn_deg"):
        sim_config_from_habitat(_habitat_cfg(turn=0))
    with pytest.raises(ConfigError, match="'simulator'"):
        sim_config_from_habitat({"habitat": {}})


def test_action_names_map_by_type() -> None:
    cfg = _habitat_cfg()
    assert action_names(cfg) == {"STOP": "stop", "MOVE_FORWARD": "move_forward", "TURN_LEFT": "turn_left",
                                 "TURN_RIGHT": "turn_right"}
    cfg["habitat"]["task"]["actions"] = {"look_up": {"type": "LookUpAction"}, "halt": {"type": "StopAction"},
                                         "go": {"type": "MoveForwardAction"}, "ccw": {"type": "TurnLeftAction"},
                                         "cw": {"type": "TurnRightAction"}, "halt2": {"type": "StopAction"}}
    assert action_names(cfg) == {"STOP": "halt", "MOVE_FORWARD": "go", "TURN_LEFT": "ccw", "TURN_RIGHT": "cw"}
    assert action_names(cfg["habitat"])["STOP"] == "halt"


def test_action_names_refuse_a_task_without_turn_right() -> None:
    cfg = _habitat_cfg()
    del cfg["habitat"]["task"]["actions"]["turn_right"]
    cfg["habitat"]["task"]["actions"]["turn_right"] = {"type": "TurnLeftAction"}  # the name alone is not enough
    with pytest.raises(ConfigError, match="TURN_RIGHT"):
        action_names(cfg)


# -------------------------------------------------------------------------------------------- _require


def test_minor_versions() -> None:
    assert _require.minor("0.3.320250127") == (0, 3)
    assert _require.minor("0.2.5") == (0, 2)
    assert _require.minor("1.10.2") == (1, 10)
    assert _require.minor("0") == (0,)


def test_minor_of_a_prerelease_keeps_the_leading_number() -> None:
    assert _require.minor("1.10rc1") == (1, 10)
    assert _require.minor("0.3a1") == (0, 3)


def test_check_versions() -> None:
    with pytest.raises(SemNavError) as e:
        _require.check_versions("0.3.3", "0.2.5")
    assert "0.3.3" in str(e.value) and "0.2.5" in str(e.value)
    _require.check_versions("0.3.3", "0.3.320250127")
    _require.check_versions("0.2.5", "0.2.4")
    with pytest.raises(SemNavError):
        _require.check_versions("1.3.0", "0.3.0")


def _fake_versions(monkeypatch: pytest.MonkeyPatch, versions: dict[str, str]) -> None:
    monkeypatch.setattr(_require, "_version", lambda dist: versions.get(dist))


def test_check_cv2(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_versions(monkeypatch, {"opencv-python": "4.10.0.84", "opencv-python-headless": "4.9.0.80"})
    with pytest.raises(SemNavError) as e:
        _require.check_cv2()
    assert "4.10.0.84" in str(e.value) and "4.9.0.80" in str(e.value)
    for versions in ({"opencv-python": "4.10.0.84", "opencv-python-headless": "4.10.0.84"},
                     {"opencv-python-headless": "4.9.0.80"}, {"opencv-python": "4.9.0.80"}, {}):
        _fake_versions(monkeypatch, versions)
        _require.check_cv2()


def test_version_of_an_absent_distribution() -> None:
    assert _require._version("semnav-no-such-distribution-xyz") is None
    assert _require._version("numpy") == np.__version__


def _fake_import(monkeypatch: pytest.MonkeyPatch, modules: dict[str, Any]) -> None:
    def import_module(name: str) -> Any:
        m = modules[name]
        if isinstance(m, BaseException):
            raise m
        return m

    monkeypatch.setattr(_require, "importlib", SimpleNamespace(import_module=import_module))


@pytest.mark.skipif(HABITAT_PRESENT, reason="habitat-lab is installed here")
def test_require_habitat_without_habitat() -> None:
    with pytest.raises(DependencyNotInstalled) as e:
        _require.require_habitat()
    assert 'semnav[habitat]' in str(e.value)
    assert isinstance(e.value, ImportError)


def test_require_habitat_paths(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_versions(monkeypatch, {})
    _fake_import(monkeypatch, {"habitat": ImportError("no magnum", name="magnum")})
    with pytest.raises(DependencyNotInstalled) as e:
        _require.require_habitat()
    assert "'magnum'" in str(e.value) and "habitat-sim" in str(e.value)
    _fake_import(monkeypatch, {"habitat": ImportError("other", name="gym")})
    with pytest.raises(ImportError) as e2:
        _require.require_habitat()
    assert not isinstance(e2.value, SemNavError)
    lab = SimpleNamespace(__version__="0.3.3")
    _fake_import(monkeypatch, {"habitat": lab, "habitat_sim": SimpleNamespace(__version__="0.2.5")})
    with pytest.raises(SemNavError, match="0.2.5"):
        _require.require_habitat()
    _fake_import(monkeypatch, {"habitat": lab, "habitat_sim": SimpleNamespace(__version__="0.3.320250127")})
    assert _require.require_habitat() is lab


# ------------------------------------------------------------------------------------------- __init__


def test_package_imports_without_habitat() -> None:
    import semnav.envs.habitat as hab

    assert hab.sim_config_from_habitat is sim_config_from_habitat
    assert "HabitatAgent" in hab.__all__ and hab.__all__ == sorted(hab.__all__)
    with pytest.raises(AttributeError, match="no_such_name"):
        hab.no_such_name  # noqa: B018


@pytest.mark.skipif(HABITAT_PRESENT, reason="habitat-lab is installed here")
def test_habitat_names_need_habitat() -> None:
    import semnav.envs.habitat as hab

    for name in ("HabitatAgent", "SemnavSim"):
        with pytest.raises(DependencyNotInstalled, match=r"semnav\[habitat\]"):
            getattr(hab, name)
    assert "habitat" not in sys.modules


@pytest.mark.skipif(importlib.util.find_spec("habitat") is not None, reason="habitat-lab is installed here")
def test_eval_env_habitat_without_habitat_lab_says_what_to_install(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from semnav.cli import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text("habitat: {}\n")
    assert main(["eval", "--env", "habitat", "--habitat-config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert 'pip install "semnav[habitat]"' in err and "\n" == err[-1] and err.count("\n") == 1
