"""Derived co-occurrence priors of the stand-in scorer (semnav.scoring.priors, issue 29 item 3)."""

from __future__ import annotations

import numpy as np
import pytest

from semnav.categories import OBJECT_CATEGORIES, ROOM_TYPES, TARGET_CATEGORIES
from semnav.datatypes import LabelFrames
from semnav.errors import ConfigError
from semnav.house_stats import RoomContents, count_rooms
from semnav.scoring.priors import (
    OBJECT_PRIOR,
    PSEUDO_ROOMS,
    ROOM_PRIOR,
    base_rate,
    derived_object_prior,
    derived_room_prior,
    object_prior,
    room_prior,
)
from semnav.scoring.sim_semantic import SimSemanticConfig, SimSemanticScorer


def _stats():  # type: ignore[no-untyped-def]
    rooms = [RoomContents(f"h{i}", "bathroom", frozenset({"toilet", "sink"})) for i in range(4)]
    rooms += [RoomContents(f"h{i}", "kitchen", frozenset({"sink", "toaster"})) for i in range(4)]
    rooms += [RoomContents(f"h{i}", "bedroom", frozenset({"bed"})) for i in range(2)]
    return count_rooms(rooms, ["test"])


def test_derived_priors_follow_the_formulas() -> None:
    s = _stats()
    p = base_rate("toilet", s)
    assert p == pytest.approx((4 + 1) / (10 + 2))
    rp = derived_room_prior("toilet", s)
    assert rp["bathroom"] == pytest.approx((4 + PSEUDO_ROOMS * p) / (4 + PSEUDO_ROOMS))
    assert rp["kitchen"] == pytest.approx(PSEUDO_ROOMS * p / (4 + PSEUDO_ROOMS))
    assert rp["office"] == pytest.approx(p)  # a type never counted: the base rate
    assert rp["bathroom"] > p > rp["kitchen"]
    op = derived_object_prior("toilet", s)
    q = (4 + PSEUDO_ROOMS * p) / (8 + PSEUDO_ROOMS)  # rooms with a sink: 8, four of them with a toilet
    assert op["sink"] == pytest.approx((q - p) / (1 - p))
    assert "toaster" not in op and "bed" not in op and "toilet" not in op  # no evidence for a toilet


def test_hand_priors_stay_for_the_six_and_derived_ones_cover_every_category() -> None:
    for t in TARGET_CATEGORIES:
        assert room_prior(t) is ROOM_PRIOR[t] and object_prior(t) is OBJECT_PRIOR[t]
        assert room_prior(t, "derived") == derived_room_prior(t)
    for c in OBJECT_CATEGORIES:
        row = room_prior(c)
        assert set(row) == set(ROOM_TYPES) and all(0.0 < v < 1.0 for v in row.values())
        assert all(0.0 < v <= 1.0 for v in object_prior(c).values())
    # what the shipped table says, common sense: toilets in bathrooms, beds in bedrooms, kettles in kitchens
    assert max(derived_room_prior("toilet"), key=derived_room_prior("toilet").get) == "bathroom"
    assert max(derived_room_prior("bed"), key=derived_room_prior("bed").get) == "bedroom"
    assert max(derived_room_prior("kettle"), key=derived_room_prior("kettle").get) == "kitchen"
    with pytest.raises(ValueError):
        room_prior("sofa", "made-up")
    with pytest.raises(ConfigError, match="priors"):
        SimSemanticConfig(priors="made-up")


def _room_view(room_type: str, seen: str | None = None) -> LabelFrames:
    sem = np.full((40, 60), 1, dtype=np.int32)  # floor
    if seen is not None:
        from semnav.categories import SEMANTIC_ID

        sem[10:20, 10:20] = SEMANTIC_ID[seen]
    return LabelFrames(sem, np.zeros_like(sem), np.zeros_like(sem), (room_type,), None)


def test_stand_in_scores_any_category_and_names_as_typed() -> None:
    rgb = np.zeros((40, 60, 3), np.uint8)
    scorer = SimSemanticScorer()
    kitchen, bathroom = _room_view("kitchen"), _room_view("bathroom")
    assert scorer.score(rgb, "kettle", kitchen) > scorer.score(rgb, "kettle", bathroom)
    assert scorer.score(rgb, "toilet paper", bathroom) > scorer.score(rgb, "toilet paper", kitchen)
    assert scorer.score(rgb, "Couch", kitchen) == scorer.score(rgb, "sofa", kitchen)  # the vocabulary
    assert scorer.usage().failures == 0
    derived = SimSemanticScorer(SimSemanticConfig(priors="derived"))
    assert derived.score(rgb, "toilet", bathroom) != scorer.score(rgb, "toilet", bathroom)  # another table
    assert derived.score(rgb, "kettle", kitchen) == scorer.score(rgb, "kettle", kitchen)  # the same one
