"""The vocabulary of semnav.categories: names as people type them -> world categories (issue 29, item 2)."""

from __future__ import annotations

import pytest

from semnav.categories import (
    COCO_CLASSES,
    NAMES,
    NATURAL_NAMES,
    OBJECT_CATEGORIES,
    STRUCTURE_CATEGORIES,
    SYNONYMS,
    TARGET_CATEGORIES,
    close_names,
    lookup,
    names_of,
    natural_name,
    object_goal,
    resolve,
    resolve_targets,
    words,
)
from semnav.errors import SemNavError, UnknownCategory


@pytest.mark.parametrize(("typed", "category"), [
    ("couch", "sofa"), ("Couch", "sofa"), ("COUCHES", "sofa"), ("settee", "sofa"),
    ("tv", "tv_monitor"), ("TV", "tv_monitor"), ("television", "tv_monitor"), ("Televisions", "tv_monitor"),
    ("potted plant", "plant"), ("potted plants", "plant"), ("HousePlant", "plant"),
    ("office chair", "chair"), ("my office chairs", "chair"), ("ArmChair", "chair"),
    ("fridge", "refrigerator"), ("Fridge", "refrigerator"), ("trash can", "garbage_can"), ("GarbageCan", "garbage_can"),
    ("my laptop", "laptop"), ("the Laptops", "laptop"), ("lap top", "laptop"), ("TVStand", "tv_stand"),
    ("knives", "knife"), ("shelves", "shelf"), ("boxes", "box"), ("potatoes", "potato"), ("dog beds", "dog_bed"),
    ("tv_monitor", "tv_monitor"), ("garbage_can", "garbage_can"), ("garbage-can", "garbage_can"),
])
def test_names_people_type_find_the_category(typed: str, category: str) -> None:
    assert lookup(typed) == category
    assert resolve(typed) == category


def test_every_category_is_found_by_its_names_and_every_name_by_one_category() -> None:
    for c in OBJECT_CATEGORIES:
        assert lookup(c) == c
        assert lookup(natural_name(c)) == c
        assert lookup(c.upper()) == c
        for name in names_of(c):
            assert lookup(name) == c, (name, c)
    assert set(SYNONYMS) <= set(OBJECT_CATEGORIES)
    assert set(NAMES.values()) == set(OBJECT_CATEGORIES)
    squashed: dict[str, str] = {}
    for key, c in NAMES.items():  # "lap top" and "laptop" must not name two categories
        assert squashed.setdefault(key.replace(" ", ""), c) == c, key
    for s in STRUCTURE_CATEGORIES + ("other",):
        assert lookup(s) is None  # walls and "other" are not targets


def test_words_splits_camel_case_and_drops_articles() -> None:
    assert words("TVStand") == "tv stand"
    assert words("  My   Office_Chair ") == "office chair"
    assert words("a") == "a"  # a lone word is kept even if it is an article


def test_unknown_name_is_one_line_with_close_names() -> None:
    with pytest.raises(UnknownCategory) as e:
        resolve("sofaa")
    msg = str(e.value)
    assert "\n" not in msg and "'sofaa'" in msg and "sofa" in msg and "--no-strict" in msg
    assert e.value.suggestions[0] == "sofa"
    assert isinstance(e.value, SemNavError) and e.value.exit_code == 2
    assert close_names("refridgerator") == ("refrigerator",)
    assert close_names("zzzzqqq") == ()
    with pytest.raises(UnknownCategory, match="fireplace"):
        resolve("fireplace")
    assert resolve(" red mug ", strict=False) == "red mug"  # any name passes through, as typed
    assert resolve("Couch", strict=False) == "sofa"  # a known name still resolves


def test_resolve_targets() -> None:
    assert resolve_targets("hm3d") == TARGET_CATEGORIES
    assert resolve_targets("ALL") == OBJECT_CATEGORIES
    assert resolve_targets("Couch, tv,sofa,,") == ("sofa", "tv_monitor")
    assert resolve_targets(["fridge", "hm3d"])[:2] == ("refrigerator", "chair")
    with pytest.raises(UnknownCategory):
        resolve_targets("sofa,spaceship")
    assert resolve_targets("sofa,spaceship", strict=False) == ("sofa", "spaceship")
    with pytest.raises(ValueError):
        resolve_targets(" , ")


def test_natural_names_coco_names_and_goal_ids_are_one_table() -> None:
    assert len(COCO_CLASSES) == 80 and len(set(COCO_CLASSES)) == 80
    for t in TARGET_CATEGORIES:
        assert NATURAL_NAMES[t] in COCO_CLASSES  # the detectors' class of each target
    assert [object_goal(t) for t in TARGET_CATEGORIES] == [0, 1, 2, 3, 4, 5]
    assert len({object_goal(c) for c in OBJECT_CATEGORIES}) == len(OBJECT_CATEGORIES)
    assert min(object_goal(c) for c in OBJECT_CATEGORIES if c not in TARGET_CATEGORIES) >= 6
    # COCO names that are synonyms of our categories are found by the vocabulary
    assert {lookup(n) for n in ("dining table", "remote", "clock", "cell phone", "oven")} == {
        "table", "remote_control", "alarm_clock", "cell_phone", "stove"}
