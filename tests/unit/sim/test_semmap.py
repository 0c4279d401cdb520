"""SemExp / PONI semantic maps as houses (semnav.datasets.semmap): the restricted unpickler, the frames, the
built world against the map, episode import and its skips, on the shared sample and on hand-made maps."""

from __future__ import annotations

import bz2
import gzip
import io
import json
import math
import os
import pickle
import pickletools
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import ndimage

from semnav.datasets.semmap.build import (
    SemMapConfig,
    build_floor,
    closed_navigable,
    navigable_agreement,
    navigable_on_map,
    separators,
    solid_rectangles,
)
from semnav.datasets.semmap.episodes import import_episodes
from semnav.datasets.semmap.maps import (
    CELL_M,
    CHANNEL_CATEGORY,
    GOAL_CATEGORY,
    SEMEXP_GOALS,
    FloorMap,
    RestrictedUnpickler,
    habitat_to_world,
    habitat_yaw,
    load_info,
    restricted_loads,
)
from semnav.datasets.semmap.source import (
    SemMapHouses,
    resolve_semmap_path,
    semmap_source,
    source_from_identity,
)
from semnav.errors import SemMapFormatError
from semnav.sim.occupancy import build_occupancy, object_footprint_mask

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO.parent / "shared" / "data" / "semexp-sample"


@pytest.fixture(scope="module")
def sample() -> Path:
    if not (SAMPLE / "val_info.pbz2").is_file():
        pytest.skip(f"shared SemExp sample not found at {SAMPLE}")
    return SAMPLE


@pytest.fixture(scope="module")
def sample_houses(sample: Path) -> SemMapHouses:
    return SemMapHouses(sample / "val_info.pbz2")


def _one_line(e: BaseException) -> str:
    msg = str(e)
    assert "\n" not in msg, msg
    return msg


# --------------------------------------------------------------------------- hand-made maps
def room_map(h: int = 60, w: int = 80, objects: dict[int, tuple[int, int, int, int]] | None = None,
             walls: list[tuple[int, int, int, int]] = (), seed: int = 0, density: float = 0.85) -> np.ndarray:
    """A (16, h, w) float64 SemExp map: a walled rectangle, objects at (r0, r1, c0, c1) per channel, extra wall
    blocks, and channel 0 = cells more than 0.2 m from any wall or object, point-sampled at ``density``."""
    m = np.zeros((16, h, w))
    solid = np.zeros((h, w), dtype=bool)
    solid[:3, :] = solid[-3:, :] = solid[:, :3] = solid[:, -3:] = True
    for r0, r1, c0, c1 in walls:
        solid[r0:r1, c0:c1] = True
    occ = solid.copy()
    for ch, (r0, r1, c0, c1) in (objects or {}).items():
        m[ch, r0:r1, c0:c1] = 1.0
        occ[r0:r1, c0:c1] = True
    free = ndimage.distance_transform_edt(~occ) * CELL_M > 0.2
    keep = np.random.default_rng(seed).random((h, w)) < density
    m[0] = free & keep
    return m


def write_split(folder: Path, info: Any, episodes: dict[str, Any] | None = None, name: str = "val") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}_info.pbz2"
    with bz2.open(path, "wb") as f:
        f.write(pickle.dumps(info, protocol=4))
    if episodes is not None:
        (folder / "content").mkdir(exist_ok=True)
        for scene, eps in episodes.items():
            with gzip.open(folder / "content" / f"{scene}_episodes.json.gz", "wt", encoding="utf-8") as f:
                json.dump({"episodes": eps}, f)
    return path


def floor_entry(sem: np.ndarray, origin=(-200, -150), height: float = 0.0) -> dict[str, Any]:
    return {"floor_height": height, "sem_map": sem, "origin": np.array(origin)}


def episode(eid: int, cell: tuple[int, int], origin=(-200, -150), category: str = "bed", floor: int = 0,
            y: float = 0.02, theta: float = 0.3, **over: Any) -> dict[str, Any]:
    """An episode whose start is the centre of map cell (row, col), by the README's formula inverted."""
    r, c = cell
    x = origin[1] / 100 + (r + 0.5) / 20
    z = origin[0] / 100 + (c + 0.5) / 20
    ep = {"episode_id": eid, "scene_id": "gibson_semantic/S.glb", "start_position": [x, y, z],
          "start_rotation": [math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0], "object_category": category,
          "object_id": SEMEXP_GOALS.index(category) if category in SEMEXP_GOALS else 0, "floor_id": floor}
    ep.update(over)
    return ep


# --------------------------------------------------------------------------- restricted unpickler
class _Exploit:
    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):  # a pickle that calls os.system when loaded
        return os.system, (f"touch {self.target}",)


def test_pickle_calling_os_system_is_refused_and_runs_nothing(tmp_path: Path) -> None:
    target = tmp_path / "pwned"
    path = write_split(tmp_path, {"S": {0: {"sem_map": _Exploit(target)}}})
    with pytest.raises(SemMapFormatError) as e:
        load_info(path)
    msg = _one_line(e.value)
    assert str(path) in msg and f"{os.system.__module__}.system" in msg and "refused" in msg
    assert not target.exists()


@pytest.mark.parametrize("obj", [__import__("collections").OrderedDict(a=1), eval, getattr, Path("x")],
                         ids=["OrderedDict", "builtins.eval", "builtins.getattr", "pathlib.Path"])
def test_any_global_but_numpy_and_containers_is_refused(obj: Any) -> None:
    data = pickle.dumps({"x": obj})
    with pytest.raises(SemMapFormatError, match=r"f\.pbz2: refused to load the pickled global "):
        restricted_loads(data, "f.pbz2")


@pytest.mark.parametrize("protocol", [2, 3, 4, 5])
def test_numpy_arrays_scalars_and_containers_load(protocol: int) -> None:
    value = {"a": np.arange(12, dtype=np.float64).reshape(3, 4), "b": np.float64(2.5), "c": np.int64(-3),
             "d": [1, (2, 3), {4, 5}], "e": frozenset({"x"}), "f": b"bytes", "g": np.zeros((2, 2), dtype=bool),
             7: np.array([1, 2], dtype=np.int32)}
    back = restricted_loads(pickle.dumps(value, protocol=protocol))
    assert back.keys() == value.keys()
    for k, v in value.items():
        if isinstance(v, np.ndarray):
            assert back[k].dtype == v.dtype and np.array_equal(back[k], v)
        else:
            assert back[k] == v


def test_numpy_1_and_2_module_paths_both_load() -> None:
    """A pickle written by numpy 1.x names numpy.core, one by numpy 2 numpy._core: both load under this numpy."""
    arr = np.arange(6, dtype=np.float32).reshape(2, 3)
    data = pickle.dumps({"m": arr, "s": np.float64(1.5)}, protocol=2)  # GLOBAL opcodes: names as plain text
    names = {arg.split(" ")[0] for op, arg, _ in pickletools.genops(data) if op.name == "GLOBAL"}
    assert names & {"numpy._core.multiarray", "numpy.core.multiarray"}
    for old, new in ((b"numpy._core.", b"numpy.core."), (b"numpy.core.", b"numpy._core.")):
        other = data.replace(old, new)
        back = restricted_loads(other)
        assert np.array_equal(back["m"], arr) and back["m"].dtype == arr.dtype and back["s"] == 1.5


def test_the_sample_needs_only_numpy_array_globals(sample: Path) -> None:
    raw = bz2.open(sample / "val_info.pbz2").read()
    asked: list[tuple[str, str]] = []

    class Recording(RestrictedUnpickler):
        def find_class(self, module: str, name: str) -> Any:
            asked.append((module, name))
            return super().find_class(module, name)

    assert isinstance(Recording(io.BytesIO(raw), "sample").load(), dict)
    core = {m for m, n in asked if n == "_reconstruct"}
    assert core <= {"numpy.core.multiarray", "numpy._core.multiarray"} and len(core) == 1
    assert set(asked) <= {(next(iter(core)), "_reconstruct"), ("numpy", "ndarray"), ("numpy", "dtype"),
                          (next(iter(core)), "scalar")}


# --------------------------------------------------------------------------- malformed files
def test_truncated_bz2_is_one_clear_line(tmp_path: Path, sample: Path) -> None:
    p = tmp_path / "val_info.pbz2"
    p.write_bytes((sample / "val_info.pbz2").read_bytes()[:3000])
    with pytest.raises(SemMapFormatError) as e:
        load_info(p)
    assert str(p) in _one_line(e.value)


def test_not_bz2_is_one_clear_line(tmp_path: Path) -> None:
    p = tmp_path / "val_info.pbz2"
    p.write_bytes(b"this is not bz2 at all")
    with pytest.raises(SemMapFormatError, match="not a readable bz2 file") as e:
        load_info(p)
    _one_line(e.value)


@pytest.mark.parametrize(("info", "match"), [
    ([1, 2, 3], "expected a non-empty dict"),
    ({"S": [1]}, "scene 'S': expected a non-empty dict of floors"),
    ({"S": {"zero": {}}}, "floor id 'zero' is not an integer"),
    ({"S": {0: {"sem_map": np.zeros((16, 4, 4)), "floor_height": 0.0}}}, "missing origin"),
    ({"S": {0: floor_entry(np.zeros((15, 8, 8)))}}, "sem_map has 15 channels, expected 16"),
    ({"S": {0: floor_entry(np.zeros((8, 8)))}}, r"sem_map must be a \(16, H, W\) array"),
    ({"S": {0: floor_entry(np.full((16, 8, 8), np.nan))}}, "must hold finite numbers"),
    ({"S": {0: floor_entry(np.zeros((16, 8, 8)))}}, "channel 0 .* is empty"),
    ({"S": {0: floor_entry(np.ones((16, 8, 8)), origin=(1, 2, 3))}}, "origin must be two finite numbers"),
    ({"S": {0: dict(floor_entry(np.ones((16, 8, 8))), floor_height="low")}}, "floor_height must be a finite number"),
], ids=["list", "floors-list", "floor-id", "no-origin", "missing-channel", "2d", "nan", "no-floor", "origin", "height"])
def test_wrong_structure_is_one_clear_line(tmp_path: Path, info: Any, match: str) -> None:
    path = write_split(tmp_path, info)
    with pytest.raises(SemMapFormatError, match=match) as e:
        load_info(path)
    assert _one_line(e.value).startswith(str(path))


def test_unknown_scene_and_missing_paths_are_clear(tmp_path: Path, sample: Path) -> None:
    with pytest.raises(SemMapFormatError, match="no scene 'Nope' .*Sampleton, Twofloor"):
        load_info(sample / "val_info.pbz2", scenes=["Nope"])
    with pytest.raises(SemMapFormatError, match="no such file or folder"):
        resolve_semmap_path(tmp_path / "missing")
    with pytest.raises(SemMapFormatError, match="holds no \\*_info.pbz2"):
        resolve_semmap_path(tmp_path)
    write_split(tmp_path, {}, name="val")
    write_split(tmp_path, {}, name="train")
    with pytest.raises(SemMapFormatError, match="holds 2 splits"):
        resolve_semmap_path(tmp_path)
    assert resolve_semmap_path(sample) == (sample / "val_info.pbz2", sample / "content")
    assert resolve_semmap_path(sample / "val_info.pbz2") == (sample / "val_info.pbz2", sample / "content")


# --------------------------------------------------------------------------- frames
def test_habitat_to_world_is_a_proper_rotation_and_yaw_follows_the_quaternion() -> None:
    for theta in np.linspace(-3.0, 3.0, 13):
        q = [math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0]  # [w, x, y, z] about +y
        fwd_h = np.array([-math.sin(theta), 0.0, -math.cos(theta)])  # habitat: the agent looks along -z
        yaw = habitat_yaw(q)
        assert np.allclose(habitat_to_world(fwd_h), (math.cos(yaw), math.sin(yaw)), atol=1e-9)
        assert math.isclose(math.remainder(yaw - (theta + math.pi), 2 * math.pi), 0.0, abs_tol=1e-9)
    # (x, y, z) -> (z, x, y): a cyclic permutation, determinant +1 (no mirror)
    perm = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert round(np.linalg.det(perm)) == 1
    with pytest.raises(ValueError, match="zero quaternion"):
        habitat_yaw([0, 0, 0, 0])
    with pytest.raises(ValueError, match="straight up or down"):
        habitat_yaw([math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0])  # about +x by 90 degrees


def test_readme_row_col_formula_puts_every_sample_start_on_navigable_cells(sample: Path, sample_houses) -> None:
    for scene in ("Sampleton", "Twofloor"):
        eps = json.load(gzip.open(sample / "content" / f"{scene}_episodes.json.gz"))["episodes"]
        for ep in eps:
            fm = sample_houses.floor_map(f"{scene}#{ep['floor_id']}")
            x, _, z = ep["start_position"]
            row = int((x - fm.origin_cm[1] / 100) * 20)  # the README's formula, independently of ours
            col = int((z - fm.origin_cm[0] / 100) * 20)
            assert tuple(fm.cell_of(np.array(habitat_to_world(ep["start_position"])))) == (row, col)
            assert closed_navigable(fm)[row, col], (scene, ep["episode_id"])
            grid = build_occupancy(sample_houses.get(fm.house_id))
            assert grid.is_navigable(np.array(habitat_to_world(ep["start_position"]))), (scene, ep["episode_id"])


# --------------------------------------------------------------------------- the built world
def test_two_floor_scene_gives_two_houses(sample_houses) -> None:
    assert sample_houses.house_ids() == ["Sampleton#0", "Twofloor#0", "Twofloor#1"]
    f0, f1 = sample_houses.get("Twofloor#0"), sample_houses.get("Twofloor#1")
    assert f0.id == "Twofloor#0" and f1.id == "Twofloor#1"
    assert [o.category for o in f1.objects].count("bed") == 2 and not f0.targets("bed")
    assert sample_houses.floor_map("Twofloor#1").floor_height == 3.0
    with pytest.raises(KeyError, match="Twofloor#7"):
        sample_houses.get("Twofloor#7")


def test_objects_stand_where_the_map_has_them(sample_houses) -> None:
    for hid in sample_houses.house_ids():
        fm, b = sample_houses.floor_map(hid), sample_houses.build(hid)
        grid = build_occupancy(b.house)
        h, w = fm.shape
        rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
        cells = grid.to_cell(fm.cell_centres(np.stack([rr, cc], axis=-1)))
        for ob in b.house.objects:
            ch = CHANNEL_CATEGORY.index(ob.category)
            under = object_footprint_mask(grid, ob)[cells[..., 0], cells[..., 1]]
            # the box covers its component's cells and no cell outside its channel
            assert under.any() and not (under & ~fm.sem_map[ch]).any(), (hid, ob.name)
        for ch in range(1, 16):
            if fm.sem_map[ch].any():
                cats = [o for o in b.house.objects if o.category == CHANNEL_CATEGORY[ch]]
                covered = np.zeros((h, w), dtype=bool)
                for ob in cats:
                    covered |= object_footprint_mask(grid, ob)[cells[..., 0], cells[..., 1]]
                assert np.array_equal(covered, fm.sem_map[ch]), (hid, ch)
        # the occupancy grid's obstacles are the wall cells and the objects, cell for cell
        obstacle = grid.obstacle[cells[..., 0], cells[..., 1]]
        assert np.array_equal(obstacle, b.solid | b.object_cells), hid


def test_goal_channels_map_to_our_categories() -> None:
    assert [GOAL_CATEGORY[n] for n in SEMEXP_GOALS] == ["chair", "sofa", "plant", "bed", "toilet", "tv_monitor"]
    assert list(CHANNEL_CATEGORY[1:7]) == ["chair", "sofa", "plant", "bed", "toilet", "tv_monitor"]


def test_navigable_agrees_with_channel_0(sample_houses) -> None:
    for hid in sample_houses.house_ids():
        a = navigable_agreement(sample_houses.floor_map(hid), sample_houses.get(hid))
        assert a.recall == 1.0 and a.raw_recall == 1.0, (hid, a)  # every map cell stays navigable
        assert a.iou >= 0.95, (hid, a)  # and little else: a cell-wide rim on curved and diagonal edges


def test_walls_one_radius_beyond_channel_0_not_on_its_edge() -> None:
    """Walls on channel 0's own edge would take a second agent radius off the navigable region."""
    fm = FloorMap("S", 0, 0.0, room_map() > 0, (-200.0, -150.0))
    good = navigable_agreement(fm, build_floor(fm).house)
    tight = navigable_agreement(fm, build_floor(fm, SemMapConfig(agent_radius=0.0, object_clearance=0.0)).house)
    assert good.recall == 1.0 and good.iou > 0.95
    assert tight.recall < 0.8


def _thin_wall_map(clearance: float) -> np.ndarray:
    """Two rooms parted by a 10 cm wall with a 60 cm door at the top, a bed right of the wall, channel 0
    keeping ``clearance`` metres from walls and objects."""
    h, w = 80, 120
    solid = np.zeros((h, w), dtype=bool)
    solid[:2] = solid[-2:] = True
    solid[:, :2] = solid[:, -2:] = True
    solid[:, 59:61] = True
    solid[64:76, 59:61] = False
    sem = np.zeros((16, h, w))
    sem[4, 30:50, 64:84] = 1.0
    sem[0] = ndimage.distance_transform_edt(~(solid | (sem[4] > 0))) * CELL_M > clearance
    return sem


@pytest.mark.parametrize("clearance", [0.1, 0.15, 0.2])
def test_a_thin_wall_stays_a_wall_when_channel_0_keeps_less_than_our_radius(clearance: float) -> None:
    """Walls one radius beyond channel 0 would leave a 10 cm wall with 10 cm clearance out: the separators
    keep it, so that the robot walks round through the door and the bed is not seen through the wall."""
    from semnav.sim.episodes import HouseTask

    fm = FloorMap("T", 0, 0.0, _thin_wall_map(clearance) > 0, (0.0, 0.0))
    task = HouseTask(build_floor(fm).house)
    ours = navigable_on_map(fm, task.grid)
    assert not ours[:60, 57:63].any()  # nothing navigable across the wall below the door
    goal = task.goal("bed")
    start = fm.cell_centres(np.array([40, 50]))  # left of the wall, 0.7 m from the bed
    assert goal.distance_at(start) > 1.0  # round through the door
    cells = np.argwhere(goal.success)
    wall_col = task.grid.to_cell(fm.cell_centres(np.array([40, 59])))[1]
    assert not (cells[:, 1] < wall_col).any() or cells[cells[:, 1] < wall_col, 0].min() > \
        task.grid.to_cell(fm.cell_centres(np.array([63, 0])))[0]  # view points left of it only past the door
    # without separators the wall is gone where channel 0 keeps less than the radius
    loose = build_floor(fm, SemMapConfig(separator_dot=-1.0)).house
    leaks = navigable_on_map(fm, build_occupancy(loose))[:60, 57:63].any()
    assert leaks == (clearance < 0.18)


def test_walls_leave_no_crack_between_them(sample_houses) -> None:
    """A wall's far side is pulled in (so that the rasteriser fills its cells only) where free cells lie
    beyond it, never where another wall does: no slit to see or walk through between two walls."""
    pad = 40  # the room reaches past the map by less than this; cells off the map are solid
    for hid in sample_houses.house_ids():
        b, fm = sample_houses.build(hid), sample_houses.floor_map(hid)
        solid = np.pad(b.solid, pad, constant_values=True)
        ox, oy = fm.origin
        for wall in b.house.walls:
            (xa, ya), (xb, yb), half = wall.start, wall.end, wall.thickness / 2
            along_x = ya == yb
            lo = (min(xa, xb), min(ya, yb) - half) if along_x else (min(xa, xb) - half, min(ya, yb))
            hi = (max(xa, xb), max(ya, yb) + half) if along_x else (max(xa, xb) + half, max(ya, yb))
            c0, r0 = round((lo[0] - ox) / CELL_M) + pad, round((lo[1] - oy) / CELL_M) + pad
            cf, rf = (hi[0] - ox) / CELL_M + pad, (hi[1] - oy) / CELL_M + pad
            c1, r1 = math.ceil(cf - 1e-6), math.ceil(rf - 1e-6)
            assert solid[r0:r1, c0:c1].all(), (hid, wall.id)
            right, top = c1 - cf > 1e-6, r1 - rf > 1e-6
            if right and top and (r1 - r0, c1 - c0) == (1, 1) and not solid[r1, c1]:
                continue  # an inner corner's cell: its two slits end in walls (a sealed 5 cm notch)
            if right:  # pulled in on +x: nothing solid beyond
                assert not solid[r0:r1, c1].any(), (hid, wall.id)
            if top:  # pulled in on +y
                assert not solid[r1, c0:c1].any(), (hid, wall.id)


def test_tv_over_navigable_floor_hangs_on_the_wall_else_stands() -> None:
    sem = room_map(objects={6: (20, 26, 30, 50)})
    standing = build_floor(FloorMap("S", 0, 0.0, sem > 0, (0.0, 0.0))).house.targets("tv_monitor")[0]
    assert standing.z_min == 0.0 and math.isclose(standing.z_max, 1.05)
    sem[0, 20:26, 30:50] = 1.0  # the tv's cells are navigable floor: a wall-mounted screen
    hanging = build_floor(FloorMap("S", 0, 0.0, sem > 0, (0.0, 0.0))).house.targets("tv_monitor")[0]
    assert hanging.z_min == pytest.approx(1.1) and hanging.z_min > 0.88  # above the robot: no obstacle


def test_fronts_face_the_open_floor() -> None:
    # a bed against the top wall (rows 45..57), long along y: its foot (local +x) points down (-y)
    sem = room_map(objects={4: (17, 57, 30, 62)})
    bed = build_floor(FloorMap("S", 0, 0.0, sem > 0, (0.0, 0.0))).house.targets("bed")[0]
    assert bed.size[0] > bed.size[1] and math.isclose(math.sin(bed.yaw), -1.0, abs_tol=1e-6)


def test_small_objects_stand_on_their_support() -> None:
    sem = room_map(objects={7: (20, 40, 20, 50), 14: (25, 28, 30, 33)})  # a cup on a dining table
    house = build_floor(FloorMap("S", 0, 0.0, sem > 0, (0.0, 0.0))).house
    (table,), (cup,) = house.targets("table"), house.targets("cup")
    assert cup.z_min == pytest.approx(table.z_max)


def test_solid_rectangles_cover_exactly() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = ndimage.binary_dilation(rng.random((30, 40)) < 0.08, iterations=int(rng.integers(0, 3)))
        rects = solid_rectangles(m)
        cover = np.zeros(m.shape, dtype=int)
        for r0, r1, c0, c1 in rects:
            cover[r0:r1, c0:c1] += 1
        assert cover.max(initial=0) <= 1 and np.array_equal(cover > 0, m)


def test_pickled_source_keeps_built_houses_and_drops_maps(sample_houses) -> None:
    sample_houses.get("Sampleton#0")
    back = pickle.loads(pickle.dumps(sample_houses))
    assert back._maps is None and "Sampleton#0" in back._houses
    assert back.get("Sampleton#0") == sample_houses.get("Sampleton#0")
    assert back.get("Twofloor#1").id == "Twofloor#1"  # reads the file again for a floor not built yet


def test_identity_rebuilds_the_same_houses(sample: Path) -> None:
    houses, ident, content = semmap_source(sample, SemMapConfig(agent_radius=0.2))
    again = source_from_identity(json.loads(json.dumps(ident)))
    assert again.config == houses.config and again.get("Twofloor#0") == houses.get("Twofloor#0")
    assert content == sample / "content" and ident["semmap"] == str((sample / "val_info.pbz2").resolve())


# --------------------------------------------------------------------------- episodes
def test_every_sample_episode_is_imported(sample: Path, sample_houses) -> None:
    result = import_episodes(sample_houses, sample / "content")
    assert result.total == 40 and len(result.episodes) == 40 and not result.skipped
    d = result.to_json()
    assert d["total"] == 40 and d["imported"] == 40 and d["skipped"] == []
    by_id = {e.episode_id: e for e in result.episodes}
    for scene in ("Sampleton", "Twofloor"):
        for ep in json.load(gzip.open(sample / "content" / f"{scene}_episodes.json.gz"))["episodes"]:
            spec = by_id[f"{scene}-{ep['episode_id']:04d}"]
            assert spec.house_id == f"{scene}#{ep['floor_id']}"
            assert spec.object_category == GOAL_CATEGORY[ep["object_category"]]
            assert SEMEXP_GOALS[ep["object_id"]] == ep["object_category"]
            assert spec.start_position == pytest.approx(habitat_to_world(ep["start_position"]))
            assert math.isfinite(spec.geodesic_distance) and spec.geodesic_distance >= 0.0
    assert set(result.at_goal) == {e.episode_id for e in result.episodes if e.geodesic_distance == 0.0}


def test_bad_episodes_are_skipped_with_their_reason(tmp_path: Path) -> None:
    origin = (-200, -150)
    # floor 0: a room split in two by a wall (cols 38..42): a bed on the right, a chair on the left;
    # floor 1: a plain room with a toilet only
    f0 = room_map(objects={4: (10, 30, 55, 75), 1: (40, 48, 10, 18)}, walls=[(0, 60, 38, 42)])
    f1 = room_map(objects={5: (10, 20, 10, 20)}, seed=1)
    info = {"S": {0: floor_entry(f0, origin), 1: floor_entry(f1, origin, height=3.0)}}
    eps = [
        episode(0, (51, 47)),  # good: bed, same side
        episode(1, (20, 10)),  # bed on the other side of the wall
        episode(2, (1, 1)),  # in the outer wall
        episode(3, (51, 47), category="couch"),  # no couch (our sofa) on the floor
        episode(4, (51, 47), category="lamp"),
        episode(5, (51, 47), object_id=0),  # object_id 0 is a chair, not a bed
        episode(6, (51, 47), floor=5),
        episode(7, (51, 47), y=2.5),  # far from floor 0's height
        episode(8, (51, 47), start_rotation=[0, 0, 0, 0]),
        episode(9, (51, 47), start_position=[1.0, 2.0]),
        episode(0, (51, 49)),  # id 0 again
        episode(10, (40, 40), category="toilet", floor=1, y=3.02),  # good: floor 1
        "not an episode",
    ]
    path = write_split(tmp_path, info, {"S": eps})
    houses = SemMapHouses(path)
    result = import_episodes(houses, tmp_path / "content")
    assert [e.episode_id for e in result.episodes] == ["S-0000", "S-0010"]
    assert result.episodes[1].house_id == "S#1" and result.episodes[1].object_category == "toilet"
    assert not result.at_goal and result.episodes[0].geodesic_distance > 0.1
    reasons = {(s.episode_id, s.floor): s.reason.split(":")[0] for s in result.skipped}
    assert reasons == {
        ("1", 0): "unreachable", ("2", 0): "start not navigable", ("3", 0): "no view point",
        ("4", 0): "unknown category", ("5", 0): "inconsistent target", ("6", 5): "no map", ("7", 0): "off its floor",
        ("8", 0): "malformed", ("9", 0): "malformed", ("0", 0): "duplicate", ("#12", None): "malformed",
    }
    assert result.total == len(eps)
    d = result.to_json()
    assert d["imported"] == 2 and len(d["skipped"]) == 11
    assert set(d["skipped"][0]) == {"scene", "floor", "episode_id", "reason"}


def test_start_a_little_off_the_navigable_cells_is_snapped(tmp_path: Path) -> None:
    origin = (-200, -150)
    sem = room_map(objects={4: (10, 30, 55, 75)})
    fm = FloorMap("S", 0, 0.0, sem > 0, (float(origin[0]), float(origin[1])))
    ours = navigable_on_map(fm, build_occupancy(build_floor(fm).house))
    first = int(np.flatnonzero(ours[40])[0])  # the first navigable column of row 40
    path = write_split(tmp_path, {"S": {0: floor_entry(sem, origin)}},
                       {"S": [episode(0, (40, first - 1)), episode(1, (40, first - 3))]})  # 5 cm off, 15 cm off
    result = import_episodes(SemMapHouses(path), tmp_path / "content")
    assert [e.episode_id for e in result.episodes] == ["S-0000"] and result.snapped == 1
    assert result.episodes[0].start_position == pytest.approx(fm.cell_centres(np.array([40, first])), abs=0.03)
    assert result.skipped[0].reason.startswith("start not navigable")


def test_missing_content_folder_is_clear(tmp_path: Path) -> None:
    path = write_split(tmp_path, {"S": {0: floor_entry(room_map())}})
    with pytest.raises(SemMapFormatError, match="no such folder"):
        import_episodes(SemMapHouses(path), tmp_path / "content")
    (tmp_path / "content").mkdir()
    with pytest.raises(SemMapFormatError, match="no episode file"):
        import_episodes(SemMapHouses(path), tmp_path / "content")
    (tmp_path / "content" / "S_episodes.json.gz").write_bytes(b"\x1f\x8b garbage")
    with pytest.raises(SemMapFormatError, match="S_episodes.json.gz: cannot read"):
        import_episodes(SemMapHouses(path), tmp_path / "content")


def test_navigable_on_map_samples_every_cell(sample_houses) -> None:
    fm = sample_houses.floor_map("Sampleton#0")
    ours = navigable_on_map(fm, build_occupancy(sample_houses.get("Sampleton#0")))
    assert ours.shape == fm.shape and ours.dtype == bool and ours.sum() > 0.5 * fm.sem_map[0].sum()


def test_separators_mark_strips_between_floor_not_faces_or_corners() -> None:
    nav = np.zeros((40, 40), dtype=bool)
    nav[10:30, 10:30] = True
    assert not separators(nav).any()  # outside a room: every wall face and corner has the floor on one side
    nav[18:22, 18:22] = False  # a pillar 20 cm wide
    sep = separators(nav)
    assert sep[18:22, 18:22].any() and not sep[~((np.arange(40)[:, None] >= 18) & (np.arange(40)[:, None] < 22)
                                                  & (np.arange(40) >= 18) & (np.arange(40) < 22))].any()
    nav[:, 24:26] = False  # a 10 cm strip parting the room
    sep = separators(nav)
    assert sep[12:28, 24:26].all() and not (sep & nav).any()


# --------------------------------------------------------------------------- starts the navigation mesh allowed
def _navmesh_floor(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A cluttered floor whose navigation mesh was built for a 0.1 m agent: two rooms parted by a 10 cm wall
    with a 0.8 m door, a bed 0.35 m from a wall, a table with three chairs 0.25-0.3 m from it and a
    refrigerator against the wall; returns (the (16, h, w) map, channel 0 the mesh point-sampled at 85 %,
    the (h, w) mesh)."""
    h, w = 90, 130
    solid = np.zeros((h, w), dtype=bool)
    solid[:2] = solid[-2:] = True
    solid[:, :2] = solid[:, -2:] = True
    solid[:, 64:66] = True
    solid[60:76, 64:66] = False
    sem = np.zeros((16, h, w))
    sem[4, 9:41, 90:118] = 1.0  # bed
    sem[7, 30:46, 20:40] = 1.0  # dining table
    sem[1, 24:29, 24:29] = sem[1, 47:52, 30:35] = sem[1, 36:41, 13:18] = 1.0  # chairs
    sem[10, 2:20, 50:64] = 1.0  # refrigerator
    occ = solid | (sem[1:].sum(axis=0) > 0)
    mesh = ndimage.distance_transform_edt(~occ) * CELL_M > 0.1
    sem[0] = mesh & (np.random.default_rng(seed).random((h, w)) < 0.85)
    return sem, mesh


def test_every_start_the_navigation_mesh_allowed_is_kept(tmp_path: Path) -> None:
    """400 starts drawn anywhere on a 0.1 m agent's navigation mesh, clutter included: at most 1 % refused,
    each with its reason. The mesh lets a start lie 0.1 m from a chair, where our 0.18 m robot cannot stand;
    the clearance rule snaps it by up to ``agent_radius - navmesh_radius + 0.05`` (0.13 m). A mesh built for
    our own radius (``navmesh_radius=0.18``: the 0.1 m snap of before) refuses more than 1 % of these
    starts, as the real Gibson maps lost 4.5 % of theirs."""
    origin = (-200, -150)
    sem, mesh = _navmesh_floor()
    cells = np.argwhere(mesh)
    rng = np.random.default_rng(1)
    eps = []
    for i, (r, c) in enumerate(cells[rng.choice(len(cells), 400, replace=False)]):
        ep = episode(i, (int(r), int(c)))
        ep["start_position"][0] += float(rng.uniform(-0.024, 0.024))  # anywhere in the cell
        ep["start_position"][2] += float(rng.uniform(-0.024, 0.024))
        eps.append(ep)
    path = write_split(tmp_path, {"S": {0: floor_entry(sem, origin)}}, {"S": eps})
    assert SemMapConfig().snap_radius == pytest.approx(0.13)
    result = import_episodes(SemMapHouses(path), tmp_path / "content")
    assert len(result.skipped) <= 4, [s.reason for s in result.skipped][:5]
    assert all(s.reason for s in result.skipped) and result.snapped > 0
    given = {f"S-{ep['episode_id']:04d}": habitat_to_world(ep["start_position"]) for ep in eps}
    for e in result.episodes:  # a snap moves a start by the rule's radius at most
        assert math.dist(e.start_position, given[e.episode_id]) <= 0.13 + 1e-9
    tight = import_episodes(SemMapHouses(path, SemMapConfig(navmesh_radius=0.18)), tmp_path / "content")
    refused = [s for s in tight.skipped if s.reason.startswith("start not navigable")]
    assert len(refused) > 4 and "within 0.10 m" in refused[0].reason


def test_show_house_marks_the_mesh_floor_our_robot_may_not_stand_on() -> None:
    """The picture's difference: the closed channel 0 of a 0.1 m agent's mesh around the chairs is orange on
    the map panel (our 0.18 m robot's grid does not keep it); the sample, whose channel 0 keeps 0.2 m, has none."""
    from semnav.viz.semmap_plot import _LOST, map_image

    sem, _ = _navmesh_floor()
    fm = FloorMap("S", 0, 0.0, sem > 0, (-200.0, -150.0))
    b = build_floor(fm)
    ours = navigable_on_map(fm, build_occupancy(b.house))
    img = map_image(fm, b, ours)
    lost = np.all(np.isclose(img, _LOST), axis=-1)
    assert lost.any() and not (lost & ours).any()
    assert lost[22:32, 22:31].any()  # round the first chair (rows 24-28, cols 24-28)
    sample_like = FloorMap("S", 0, 0.0, room_map() > 0, (-200.0, -150.0))
    b2 = build_floor(sample_like)
    ours2 = navigable_on_map(sample_like, build_occupancy(b2.house))
    assert not np.all(np.isclose(map_image(sample_like, b2, ours2), _LOST), axis=-1).any()
