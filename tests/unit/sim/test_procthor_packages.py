"""ProcTHOR from AI2's packages: procthor's asset database as the default ``--asset-sizes``, ``prior:`` houses.

Neither package is installed here (and nothing may be fetched): fake ``procthor`` and ``prior`` packages in
``tmp_path`` stand in for them. The fake procthor's ``__init__`` raises, so a test passes only if semnav
finds the database without importing the package. Tests that read ``../shared/data/procthor`` skip
without it.
"""

from __future__ import annotations

import copy
import importlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import semnav.datasets.procthor.prior as pkgs
from semnav._compat import strict_zip
from semnav.cli import main
from semnav.datasets.procthor.assets import AssetInfo, load_asset_sizes
from semnav.datasets.sources import house_source, house_source_from_identity
from semnav.errors import DependencyNotInstalled, ProcTHORFormatError, SemNavError

PROCTHOR_DIR = Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "procthor"
REDUCED = PROCTHOR_DIR / "asset_sizes.json"
needs_data = pytest.mark.skipif(not REDUCED.is_file(), reason=f"shared ProcTHOR data not found at {PROCTHOR_DIR}")

# Two assets as they appear in procthor 0.0.1.dev2's procthor/databases/asset-database.json (every key of an
# entry kept; the reduced table rounds the same boxes to 0.1 mm).
FULL_ENTRY_KEYS = ("assetId", "boundingBox", "materials", "maxImagePixelLength", "objectType", "primaryProperty",
                   "scenes", "secondaryProperties", "split", "states")
REDUCED_TABLE = {
    "Alarm_Clock_1": {"objectType": "AlarmClock", "bbox_xyz_m": [0.1586, 0.2174, 0.0859]},
    "Bed_1": {"objectType": "Bed", "bbox_xyz_m": [1.6, 0.9, 2.2]},
    "Bed_2": {"objectType": "Bed", "bbox_xyz_m": [1.2, 0.8, 2.1]},
}


def _full_entry(asset_id: str, object_type: str, bbox: list[float]) -> dict[str, Any]:
    return {
        "assetId": asset_id,
        "boundingBox": {"x": bbox[0], "y": bbox[1], "z": bbox[2]},
        "materials": [[object_type, f"{asset_id}_Mat"]],
        "maxImagePixelLength": 0.67,
        "objectType": object_type,
        "primaryProperty": "CanPickup" if object_type == "AlarmClock" else "Static",
        "scenes": ["FloorPlan301"],
        "secondaryProperties": [],
        "split": "train",
        "states": {},
    }


def full_database(reduced: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The asset-database.json layout ({objectType: [entry, ...]}) of a reduced table."""
    out: dict[str, list[dict[str, Any]]] = {}
    for aid, e in reduced.items():
        out.setdefault(e["objectType"], []).append(_full_entry(aid, e["objectType"], e["bbox_xyz_m"]))
    return out


def _p(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def one_room_house(asset: str = "Bed_1") -> dict[str, Any]:
    """A 4 m x 3 m bedroom (Unity x-z) with four wall faces and one bed: ProcTHOR's house layout."""
    corners = [(0, 0), (0, 3), (4, 3), (4, 0)]
    walls = []
    for (ax, az), (bx, bz) in strict_zip(corners, corners[1:] + corners[:1]):
        walls.append({"id": f"wall|1|{ax}|{az}|{bx}|{bz}", "roomId": "room|1",
                      "polygon": [_p(ax, 0, az), _p(bx, 0, bz), _p(ax, 2.5, az), _p(bx, 2.5, bz)]})
    return {
        "rooms": [{"id": "room|1", "roomType": "Bedroom", "floorPolygon": [_p(x, 0, z) for x, z in corners]}],
        "walls": walls, "doors": [], "windows": [],
        "objects": [{"id": "1|0", "assetId": asset, "position": _p(1.5, 0.45, 1.5), "rotation": _p(0, 90, 0)}],
        "metadata": {"agent": {"position": _p(3.0, 0.9, 1.0), "rotation": _p(0, 0, 0), "horizon": 0}},
    }


def _write(path: Path, data: Any) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.fixture
def fake_procthor(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A findable ``procthor`` package whose ``__init__`` raises; returns its asset database path."""
    root = tmp_path / "site"
    _write(root / "procthor" / "databases" / "asset-database.json", full_database(REDUCED_TABLE))
    (root / "procthor" / "__init__.py").write_text("raise RuntimeError('procthor must not be imported')\n")
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.delitem(sys.modules, "procthor", raising=False)
    importlib.invalidate_caches()
    return root / "procthor" / "databases" / "asset-database.json"


FAKE_PRIOR = '''
import json, pathlib
CALLS = []

def load_dataset(dataset, revision="main", entity="allenai", offline=False, **kwargs):
    CALLS.append(dataset)
    splits = json.loads((pathlib.Path(__file__).parent / "splits.json").read_text())
    if "error" in splits:
        raise RuntimeError(splits["error"])
    return splits  # like prior's DatasetDict: split name -> sequence of house dicts, KeyError otherwise
'''


@pytest.fixture
def fake_prior(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """An importable ``prior`` package; write its ``splits.json`` (the returned path) before use."""
    root = tmp_path / "prior_site"
    (root / "prior").mkdir(parents=True)
    (root / "prior" / "__init__.py").write_text(FAKE_PRIOR)
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.delitem(sys.modules, "prior", raising=False)
    importlib.invalidate_caches()
    yield root / "prior" / "splits.json"
    sys.modules.pop("prior", None)


@pytest.fixture
def no_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    """As if neither procthor nor prior were installed (whatever this machine has)."""
    monkeypatch.setattr(pkgs, "_find_spec", lambda name: None)


# ---------------------------------------------------------------------------------- asset formats
def test_both_asset_formats_give_the_same_sizes(tmp_path: Path) -> None:
    reduced = load_asset_sizes(_write(tmp_path / "asset_sizes.json", REDUCED_TABLE))
    db = full_database(REDUCED_TABLE)
    assert set(db["Bed"][0]) == set(FULL_ENTRY_KEYS)
    full = load_asset_sizes(_write(tmp_path / "asset-database.json", db))
    assert dict(full.assets) == dict(reduced.assets)
    assert full["Bed_2"] == AssetInfo("Bed", (1.2, 0.8, 2.1))


@needs_data
def test_shared_table_in_the_full_format_loads_the_same_houses(tmp_path: Path) -> None:
    reduced = json.loads(REDUCED.read_text(encoding="utf-8"))
    full_path = _write(tmp_path / "asset-database.json", full_database(reduced))
    assert dict(load_asset_sizes(full_path).assets) == dict(load_asset_sizes(REDUCED).assets)
    houses = str(PROCTHOR_DIR / "procthor-gen-hallway10.jsonl.gz")
    a, ident_a = house_source(houses, str(REDUCED))
    b, ident_b = house_source(houses, str(full_path))
    assert ident_b["asset_sizes"] == str(full_path.resolve()) != ident_a["asset_sizes"]
    ids = a.sample_ids(10, 0)  # type: ignore[attr-defined]
    assert ids == b.sample_ids(10, 0) and all(a.get(h) == b.get(h) for h in ids)


@needs_data
def test_real_procthor_database_matches_the_shared_table_when_installed() -> None:
    found = pkgs.default_asset_sizes()
    if found is None:
        pytest.skip("AI2's procthor package is not installed")
    real, shared = load_asset_sizes(found), load_asset_sizes(REDUCED)
    assert set(real.assets) == set(shared.assets)
    for aid, info in shared.assets.items():
        assert real[aid].object_type == info.object_type
        assert real[aid].bbox == pytest.approx(info.bbox, abs=1e-4)  # the shared table is rounded to 0.1 mm


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ([1, 2], "not an asset table: expected a non-empty JSON object"),
        ({}, "not an asset table: expected a non-empty JSON object"),
        ({"Bed": [_full_entry("Bed_1", "Bed", [1, 1, 2])], "Bed_2": {"objectType": "Bed", "bbox_xyz_m": [1, 1, 2]}},
         "'Bed_2' holds a dict, not a list"),
        ({"Bed_1": {"objectType": "Bed", "bbox_xyz_m": [1, 1, 2]}, "Bed_2": 3}, "'Bed_2' holds a int, not an object"),
        ({"Bed_1": "big"}, "'Bed_1' holds a str, not an object"),
        ({"Bed": [{"assetId": "Bed_1", "boundingBox": {"x": 1, "y": 0, "z": 2}}]}, r"Bed\[0\]\.boundingBox"),
        ({"Bed": [{"boundingBox": {"x": 1, "y": 1, "z": 2}}]}, r"Bed\[0\]\.assetId"),
    ],
)
def test_malformed_asset_file_is_one_clear_line(tmp_path: Path, data: Any, match: str) -> None:
    path = _write(tmp_path / "bad.json", data)
    with pytest.raises(ProcTHORFormatError, match=match) as e:
        load_asset_sizes(path)
    assert "\n" not in str(e.value) and str(path) in str(e.value)


def test_malformed_asset_file_through_house_source(tmp_path: Path) -> None:
    houses = tmp_path / "h.jsonl"
    houses.write_text(json.dumps(one_room_house()) + "\n")
    with pytest.raises(SemNavError, match="not an asset table") as e:
        house_source(str(houses), str(_write(tmp_path / "bad.json", {"Bed_1": [1], "Bed_2": 2})))
    assert "\n" not in str(e.value)


# ------------------------------------------------------------------------- default --asset-sizes
def test_default_is_procthors_database_found_without_importing_it(fake_procthor: Path, tmp_path: Path) -> None:
    assert pkgs.default_asset_sizes() == fake_procthor
    assert "procthor" not in sys.modules
    houses = tmp_path / "h.jsonl"
    houses.write_text(json.dumps(one_room_house("Bed_2")) + "\n")
    source, ident = house_source(str(houses))
    assert ident == {"houses": str(houses.resolve()), "asset_sizes": str(fake_procthor.resolve())}
    (house,) = [source.get(h) for h in source.sample_ids(1, 0)]
    assert house.objects[0].category == "bed"
    assert house.objects[0].size == pytest.approx((2.1, 1.2, 0.8))  # (bbox z, bbox x, bbox y)
    # the identity rebuilds the same houses (resume, semnav report), and still nothing is imported
    again = house_source_from_identity(ident)
    assert again.get(house.id) == house
    assert "procthor" not in sys.modules
    with pytest.raises(RuntimeError, match="must not be imported"):
        importlib.import_module("procthor")  # the fake really would have failed had it been imported


def test_given_asset_sizes_win_over_the_default(fake_procthor: Path, tmp_path: Path) -> None:
    houses = tmp_path / "h.jsonl"
    houses.write_text(json.dumps(one_room_house()) + "\n")
    sizes = _write(tmp_path / "mine.json", REDUCED_TABLE)
    _, ident = house_source(str(houses), str(sizes))
    assert ident["asset_sizes"] == str(sizes.resolve())


def test_package_without_database_gives_no_default(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "procthor").mkdir()
    (tmp_path / "procthor" / "__init__.py").write_text("raise RuntimeError('no')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "procthor", raising=False)
    importlib.invalidate_caches()
    assert pkgs.default_asset_sizes() is None


def test_no_asset_sizes_and_no_package_is_one_line_with_the_install_hint(no_packages: None, tmp_path: Path) -> None:
    houses = tmp_path / "h.jsonl"
    houses.write_text(json.dumps(one_room_house()) + "\n")
    with pytest.raises(SemNavError) as e:
        house_source(str(houses))
    msg = str(e.value)
    assert "\n" not in msg and 'pip install "semnav[procthor]"' in msg and "--asset-sizes PATH" in msg


def test_cli_says_it_in_one_line(no_packages: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    houses = tmp_path / "h.jsonl"
    houses.write_text(json.dumps(one_room_house()) + "\n")
    assert main(["eval", "--out", str(tmp_path / "run"), "--houses", str(houses), "--quiet"]) != 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("semnav: error")]
    assert len(err) == 1 and 'pip install "semnav[procthor]"' in err[0]
    assert main(["eval", "--out", str(tmp_path / "run2"), "--houses", "prior:procthor-10k/val", "--quiet"]) != 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("semnav: error")]
    assert len(err) == 1 and err[0].endswith("pip install prior")


# ------------------------------------------------------------------------------------ prior: houses
def test_prior_without_the_package_is_one_line(no_packages: None) -> None:
    with pytest.raises(DependencyNotInstalled) as e:
        house_source("prior:procthor-10k/val", str(REDUCED))
    assert str(e.value) == ("--houses prior:procthor-10k/val needs AI2's prior package, which downloads "
                            "ProcTHOR-10k: pip install prior")


@pytest.mark.parametrize("bad", ["prior:", "prior:procthor-10k", "prior:procthor-10k/dev", "prior:procthor-100k/val"])
def test_prior_names_are_checked(bad: str) -> None:
    with pytest.raises(SemNavError, match="not a prior dataset split semnav reads .*prior:procthor-10k/train"):
        house_source(bad)


def test_prior_split_builds_houses(fake_prior: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    bad = copy.deepcopy(one_room_house())
    del bad["rooms"]
    _write(fake_prior, {"val": [one_room_house("Bed_1"), bad, json.dumps(one_room_house("Bed_2"))],
                        "train": [one_room_house()]})
    sizes = _write(tmp_path / "asset_sizes.json", REDUCED_TABLE)
    source, ident = house_source("prior:procthor-10k/val", str(sizes))
    assert ident == {"houses": "prior:procthor-10k/val", "asset_sizes": str(sizes.resolve())}
    assert sorted(source.sample_ids(2, 0)) == ["procthor-10k-val#0", "procthor-10k-val#2"]  # #1 skipped
    assert any("prior:procthor-10k/val[1]" in r.getMessage() and "rooms" in r.getMessage() for r in caplog.records)
    h0, h2 = source.get("procthor-10k-val#0"), source.get("procthor-10k-val#2")
    assert h0.source == "prior:procthor-10k/val[0]"
    assert h0.objects[0].size == pytest.approx((2.2, 1.6, 0.9)) and h2.objects[0].size == pytest.approx((2.1, 1.2, 0.8))
    assert sys.modules["prior"].CALLS == ["procthor-10k"]  # type: ignore[attr-defined]
    assert house_source_from_identity(ident).get("procthor-10k-val#2") == h2
    with pytest.raises(SemNavError, match="has no split 'test'"):
        house_source("prior:procthor-10k/test", str(sizes))


def test_prior_uses_the_default_asset_sizes(fake_prior: Path, fake_procthor: Path) -> None:
    _write(fake_prior, {"train": [one_room_house()]})
    source, ident = house_source("prior:procthor-10k/train")
    assert ident == {"houses": "prior:procthor-10k/train", "asset_sizes": str(fake_procthor.resolve())}
    assert source.sample_ids(1, 0) == ["procthor-10k-train#0"]
    assert "procthor" not in sys.modules


def test_prior_without_asset_sizes(fake_prior: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _write(fake_prior, {"val": [one_room_house()]})
    monkeypatch.setattr(pkgs, "default_asset_sizes", lambda: None)
    with pytest.raises(SemNavError, match=r'prior:procthor-10k/val needs ProcTHOR asset sizes: pip install "semnav\['):
        house_source("prior:procthor-10k/val")


def test_prior_failure_is_one_line(fake_prior: Path, tmp_path: Path) -> None:
    _write(fake_prior, {"error": "Could not find dataset.\nIf you're using a private repo, ..."})
    with pytest.raises(SemNavError, match="prior could not load procthor-10k") as e:
        house_source("prior:procthor-10k/val", str(_write(tmp_path / "s.json", REDUCED_TABLE)))
    assert "\n" not in str(e.value)


def test_prior_split_with_no_loadable_house(fake_prior: Path, tmp_path: Path) -> None:
    _write(fake_prior, {"val": [{"rooms": 1}]})
    with pytest.raises(SemNavError, match=r"no house loaded \(1 problems\)"):
        house_source("prior:procthor-10k/val", str(_write(tmp_path / "s.json", REDUCED_TABLE)))


@needs_data
def test_prior_split_of_real_procthor_houses(fake_prior: Path) -> None:
    import gzip

    with gzip.open(PROCTHOR_DIR / "procthor100k-tiny-train.jsonl.gz", "rt", encoding="utf-8") as f:
        lines = [json.loads(line) for line in f if line.strip()][:4]
    _write(fake_prior, {"val": lines})
    source, _ = house_source("prior:procthor-10k/val", str(REDUCED))
    from semnav.datasets.procthor.load import load_houses

    want = load_houses(PROCTHOR_DIR / "procthor100k-tiny-train.jsonl.gz", REDUCED).houses[:4]
    got = [source.get(f"procthor-10k-val#{i}") for i in range(4)]
    assert [(len(h.rooms), len(h.walls), len(h.objects)) for h in got] == \
        [(len(h.rooms), len(h.walls), len(h.objects)) for h in want]
    assert [h.objects for h in got] == [h.objects for h in want]
