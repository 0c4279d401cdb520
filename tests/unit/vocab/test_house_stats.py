"""The co-occurrence table of semnav.house_stats, its splits, and the command that makes it (issue 29, items 3, 4)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.conftest import PROCTHOR_DIR

from semnav.categories import OBJECT_CATEGORIES, SYNONYMS, TARGET_CATEGORIES
from semnav.house_stats import (
    SPLIT_NAMES,
    HouseStats,
    RoomContents,
    count_rooms,
    ovon_splits,
    shipped_stats,
    split_of,
)

REPO = Path(__file__).resolve().parents[3]


def _rooms() -> list[RoomContents]:
    return [RoomContents("h1", "bathroom", frozenset({"toilet", "sink", "towel"})),
            RoomContents("h1", "bedroom", frozenset({"bed", "lamp"})),
            RoomContents("h2", "bathroom", frozenset({"toilet", "sink"})),
            RoomContents("h2", "kitchen", frozenset({"sink", "refrigerator", "not_a_category"}))]


def test_count_rooms_sums_rooms_pairs_and_houses() -> None:
    s = count_rooms(_rooms(), ["a.jsonl.gz"])
    assert s.houses == 2 and s.total_rooms == 4
    assert s.rooms == {"bathroom": 2, "bedroom": 1, "kitchen": 1}
    assert s.room_counts["sink"] == {"bathroom": 2, "kitchen": 1}
    assert s.pair_counts["toilet"]["sink"] == s.pair_counts["sink"]["toilet"] == 2
    assert "refrigerator" not in s.pair_counts["toilet"]
    assert s.houses_with == {"toilet": 2, "sink": 2, "towel": 1, "bed": 1, "lamp": 1, "refrigerator": 1}
    assert "not_a_category" not in s.room_counts
    again = HouseStats.from_json(json.loads(json.dumps(s.to_json())))
    assert again.to_json() == s.to_json()
    with pytest.raises(ValueError, match="garage"):
        count_rooms([RoomContents("h", "garage", frozenset())], [])


def test_splits_follow_their_rule() -> None:
    splits, synonym_of = ovon_splits({"toilet": 2, "sink": 1, "sofa": 4}, 4)
    assert splits["ovon-val-seen"] == ("sofa", "toilet")  # held by at least half of 4 houses, most frequent first
    assert synonym_of == {SYNONYMS["sofa"][0]: "sofa", SYNONYMS["toilet"][0]: "toilet"}
    assert splits["ovon-val-synonym"] == tuple(synonym_of)
    assert "sink" in splits["ovon-val-unseen"] and len(splits["ovon-val-unseen"]) == len(OBJECT_CATEGORIES) - 2


def test_shipped_splits_are_fixed_disjoint_and_cover_every_category() -> None:
    s = shipped_stats()
    assert set(s.splits) == set(SPLIT_NAMES)
    seen, unseen = set(s.splits["ovon-val-seen"]), set(s.splits["ovon-val-unseen"])
    assert not seen & unseen and seen | unseen == set(OBJECT_CATEGORIES)
    assert set(TARGET_CATEGORIES) <= seen  # the six HM3D targets are common in homes
    assert len(seen) >= 20 and len(unseen) >= 20
    assert (s.splits, s.synonym_of) == ovon_splits(s.houses_with, s.houses)  # the file follows the rule
    for name, c in s.synonym_of.items():
        assert c in seen and name not in OBJECT_CATEGORIES and name in SYNONYMS[c]
    assert split_of("sofa") == "ovon-val-seen" and split_of("sofa", "couch") == "ovon-val-synonym"
    rare = s.splits["ovon-val-unseen"][-1]
    assert split_of(rare) == "ovon-val-unseen" and split_of("fireplace") is None


def test_shipped_table_is_what_the_command_makes_from_the_train_houses(tmp_path: Path) -> None:
    train = PROCTHOR_DIR / "procthor100k-tiny-train.jsonl.gz"
    if not train.is_file():
        pytest.skip(f"shared ProcTHOR data not found at {PROCTHOR_DIR}")
    import importlib.util

    spec = importlib.util.spec_from_file_location("house_stats_tool", REPO / "tools" / "house_stats.py")
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    out = tmp_path / "stats.json"
    assert tool.main(["--houses", str(train), "--asset-sizes", str(PROCTHOR_DIR / "asset_sizes.json"),
                      "--out", str(out)]) == 0
    shipped = REPO / "src" / "semnav" / "data" / "house_stats.json"
    assert out.read_bytes() == shipped.read_bytes()
