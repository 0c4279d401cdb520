"""HM3D-OVON episodes without habitat (issue 29, item 5): the OVON-v1 export of open-vocabulary episodes,
its reading back as our EpisodeSpecs, and the rewrite that lets habitat's ObjectNav-v1 reader take OVON files."""

from __future__ import annotations

import dataclasses
import gzip
import json
from pathlib import Path
from typing import Any

import pytest

from semnav.categories import GOAL_ID, SEMANTIC_ID
from semnav.datasets.habitat import objectnav as ds
from semnav.sim.env import SimConfig
from semnav.sim.episodes import SamplerConfig, sample_episodes
from semnav.sim.houses import ProceduralHouses

SIM = SimConfig(width=64, height=48)


@pytest.fixture(scope="module")
def open_episodes() -> tuple[ProceduralHouses, list[Any]]:
    houses = ProceduralHouses()
    eps = sample_episodes(houses, 4, 0, SamplerConfig(episodes_per_house=4), SIM.occupancy, targets=("sofa", "table"))
    assert {e.object_category for e in eps} == {"sofa", "table"}
    named = [dataclasses.replace(e, target_name="couch") if e.object_category == "sofa" else e for e in eps]
    return houses, named


def _export(houses: Any, eps: list[Any], out: Path, fmt: str) -> dict[str, Any]:
    cfg = ds.export_dataset(houses, {"houses": "procedural", "asset_sizes": None}, eps, out, SIM, "val", fmt)
    with gzip.open(out / "objectnav" / "val" / "val.json.gz", "rt", encoding="utf-8") as f:
        data = json.load(f)
    return {"cfg": cfg.read_text(), "data": data}


def test_ovon_export_names_goals_by_their_words(open_episodes, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    houses, eps = open_episodes
    got = _export(houses, eps, tmp_path, "ovon")
    data = got["data"]
    assert "type: OVON-v1" in got["cfg"]
    assert "category_to_task_category_id" not in data
    for row, spec in zip(data["episodes"], eps):
        assert row["object_category"] == spec.target  # "couch" for the sofa episodes, "table" for the others
        assert row["children_object_categories"] == []
        assert row["info"].get("semnav_category") == ("sofa" if spec.target_name else None)
        goals = data["goals_by_category"][f"{row['scene_id']}_{row['object_category']}"]
        assert goals and all(g["object_category"] == spec.target for g in goals)
        assert all(g["object_id"].startswith(spec.target + "_") for g in goals)
        assert all("radius" in v for g in goals for v in g["view_points"])
    back = ds.episode_specs(tmp_path / "objectnav" / "val" / "val.json.gz")
    assert [(b.object_category, b.target_name) for b in back] == [(e.object_category, e.target_name) for e in eps]
    fixed = ds.ovon_as_objectnav(data)
    assert fixed["category_to_task_category_id"] == {} and fixed["category_to_scene_annotation_category_id"] == {}
    assert all("children_object_categories" not in r for r in fixed["episodes"])
    assert all("radius" not in v for gs in fixed["goals_by_category"].values() for g in gs for v in g["view_points"])
    assert "children_object_categories" in data["episodes"][0]  # a copy: the input is untouched
    assert ds.category_numbers([r["object_category"] for r in data["episodes"]]) == {"couch": 0, "table": 1}


def test_objectnav_export_of_open_vocabulary_episodes(open_episodes, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    houses, eps = open_episodes
    data = _export(houses, eps, tmp_path, "objectnav")["data"]
    assert data["category_to_task_category_id"] == {**GOAL_ID, "table": SEMANTIC_ID["table"]}
    assert [r["object_category"] for r in data["episodes"]] == [e.object_category for e in eps]  # the category
    with pytest.raises(Exception, match="format"):
        ds.export_dataset(houses, {"houses": "procedural", "asset_sizes": None}, eps, tmp_path / "x", SIM, "val", "goat")


def test_spec_of_an_hm3d_ovon_episode_keeps_its_free_text() -> None:
    ep = {"episode_id": "7", "scene_id": "hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb",
          "start_position": [1.0, 0.1, 2.0], "start_rotation": [0.0, 0.0, 0.0, 1.0],
          "object_category": "kitchen cabinet", "children_object_categories": [], "goals": [],
          "info": {"geodesic_distance": 4.5}}
    spec = ds.spec_of_episode(ep)
    assert spec.object_category == "kitchen cabinet" and spec.target_name == "" and spec.target == "kitchen cabinet"
    assert spec.episode_id == "TEEsavR23oF-7" and spec.geodesic_distance == 4.5
