"""Object–room co-occurrence counted in house data, and the OVON-style category splits made from it.

One table, shipped in the package (``semnav/data/house_stats.json``), holds what was counted over a set of
houses (by default the 20 houses of ``procthor100k-tiny-train.jsonl.gz`` in ``../shared/data/procthor``, the
ProcTHOR *train* houses: the other 37 shared houses stay unseen by it). For each room of each house it
records the room's type and the categories standing in it; the table keeps the sums:

* ``rooms[type]``: rooms of that type;
* ``room_counts[category][type]``: rooms of that type holding at least one instance of the category;
* ``pair_counts[a][b]``: rooms holding both ``a`` and ``b`` (symmetric; ``a != b``);
* ``houses_with[category]``: houses holding at least one instance (the category's frequency);
* ``splits``: the fixed OVON-style splits (:func:`ovon_splits`), written with the counts.

``tools/house_stats.py`` writes it (``python tools/house_stats.py --out src/semnav/data/house_stats.json``);
the same command on the same houses writes the same file (``tests/unit/test_house_stats.py`` checks it).
The stand-in scorer's derived priors (:mod:`semnav.scoring.priors`) and the ``--split`` episode sets
(:mod:`semnav.datasets.ovon`) read it; ``docs/open-vocabulary.md`` says how it was made.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from itertools import combinations
from typing import Any

from semnav.categories import OBJECT_CATEGORIES, ROOM_TYPES, SYNONYMS

FORMAT = "semnav-house-stats"
VERSION = 1
STATS_RESOURCE = "data/house_stats.json"
"""Where the shipped table lives inside the ``semnav`` package."""

SPLIT_NAMES: tuple[str, ...] = ("ovon-val-seen", "ovon-val-synonym", "ovon-val-unseen")
"""The three splits, as ``semnav eval --split`` names them."""

SEEN_SHARE = 0.5
"""A category is *seen* when at least this share of the counted houses hold it (a majority of homes)."""


@dataclass(frozen=True)
class RoomContents:
    """One room as counted: its house, its type and the categories standing in it."""

    house_id: str
    room_type: str
    categories: frozenset[str]


@dataclass(frozen=True, eq=False)
class HouseStats:
    """The counts of the module docstring (plain mappings; see :func:`count_rooms`).

    Attributes:
        sources: names of the files the houses came from.
        houses: how many houses were counted.
        rooms: room type -> rooms of that type.
        room_counts: category -> room type -> rooms of that type holding it.
        pair_counts: category -> other category -> rooms holding both.
        houses_with: category -> houses holding it.
        splits: split name -> its names (categories; for the synonym split the names given to the agent).
        synonym_of: synonym split name -> its category.
    """

    sources: tuple[str, ...]
    houses: int
    rooms: Mapping[str, int]
    room_counts: Mapping[str, Mapping[str, int]]
    pair_counts: Mapping[str, Mapping[str, int]]
    houses_with: Mapping[str, int]
    splits: Mapping[str, tuple[str, ...]]
    synonym_of: Mapping[str, str]

    @property
    def total_rooms(self) -> int:
        """Rooms counted, of every type."""
        return int(sum(self.rooms.values()))

    def rooms_with(self, category: str) -> int:
        """Rooms holding ``category``, of every type."""
        return int(sum(self.room_counts.get(category, {}).values()))

    def to_json(self) -> dict[str, Any]:
        """The JSON of the shipped file (keys sorted where they are names, for a stable file)."""
        return {"format": FORMAT, "version": VERSION, "sources": list(self.sources), "houses": self.houses,
                "rooms": dict(sorted(self.rooms.items())),
                "room_counts": {c: dict(sorted(v.items())) for c, v in sorted(self.room_counts.items())},
                "pair_counts": {c: dict(sorted(v.items())) for c, v in sorted(self.pair_counts.items())},
                "houses_with": dict(sorted(self.houses_with.items())),
                "splits": {k: list(v) for k, v in self.splits.items()},
                "synonym_of": dict(self.synonym_of)}

    @staticmethod
    def from_json(d: Mapping[str, Any]) -> HouseStats:
        """Inverse of :meth:`to_json`.

        Raises:
            ValueError: not a house-stats table, or a newer version.
        """
        if d.get("format") != FORMAT or int(d.get("version", 0)) > VERSION:
            raise ValueError(f"not a {FORMAT} table of version <= {VERSION}")
        return HouseStats(tuple(d["sources"]), int(d["houses"]), dict(d["rooms"]),
                          {c: dict(v) for c, v in d["room_counts"].items()},
                          {c: dict(v) for c, v in d["pair_counts"].items()}, dict(d["houses_with"]),
                          {k: tuple(v) for k, v in d["splits"].items()}, dict(d["synonym_of"]))


def count_rooms(rooms: Iterable[RoomContents], sources: Iterable[str]) -> HouseStats:
    """Sum the rooms' contents into a :class:`HouseStats` (only :data:`~semnav.categories.OBJECT_CATEGORIES`
    and :data:`~semnav.categories.ROOM_TYPES` count), with the splits of :func:`ovon_splits`."""
    n_rooms: dict[str, int] = {}
    room_counts: dict[str, dict[str, int]] = {}
    pairs: dict[str, dict[str, int]] = {}
    per_house: dict[str, set[str]] = {}
    known = set(OBJECT_CATEGORIES)
    for room in rooms:
        if room.room_type not in ROOM_TYPES:
            raise ValueError(f"house {room.house_id}: room type {room.room_type!r} is not one of {ROOM_TYPES}")
        cats = sorted(room.categories & known)
        n_rooms[room.room_type] = n_rooms.get(room.room_type, 0) + 1
        per_house.setdefault(room.house_id, set()).update(cats)
        for c in cats:
            row = room_counts.setdefault(c, {})
            row[room.room_type] = row.get(room.room_type, 0) + 1
        for a, b in combinations(cats, 2):
            for x, y in ((a, b), (b, a)):
                pairs.setdefault(x, {})[y] = pairs.setdefault(x, {}).get(y, 0) + 1
    houses_with: dict[str, int] = {}
    for cats_in_house in per_house.values():
        for c in cats_in_house:
            houses_with[c] = houses_with.get(c, 0) + 1
    splits, synonym_of = ovon_splits(houses_with, len(per_house))
    return HouseStats(tuple(sources), len(per_house), n_rooms, room_counts, pairs, houses_with, splits, synonym_of)


def ovon_splits(houses_with: Mapping[str, int], houses: int) -> tuple[dict[str, tuple[str, ...]], dict[str, str]]:
    """The OVON-style splits of the object categories, by their frequency in the counted houses.

    * ``ovon-val-seen``: categories held by at least :data:`SEEN_SHARE` of the houses (the common ones a
      detector or a VLM has surely been told about), most frequent first;
    * ``ovon-val-synonym``: the seen categories that have a synonym, each named by its first synonym
      (:data:`~semnav.categories.SYNONYMS`: "couch" for a sofa): the same objects, other words;
    * ``ovon-val-unseen``: every other object category (rare in, or absent from, the counted houses).

    Returns:
        (split name -> names, synonym name -> its category).
    """
    order = sorted(OBJECT_CATEGORIES, key=lambda c: (-houses_with.get(c, 0), c))
    seen = tuple(c for c in order if houses and houses_with.get(c, 0) >= SEEN_SHARE * houses)
    synonym_of = {SYNONYMS[c][0]: c for c in seen if SYNONYMS.get(c)}
    unseen = tuple(c for c in order if c not in seen)
    return {"ovon-val-seen": seen, "ovon-val-synonym": tuple(synonym_of), "ovon-val-unseen": unseen}, synonym_of


@lru_cache(maxsize=1)
def shipped_stats() -> HouseStats:
    """The table shipped in the package (read once)."""
    text = resources.files("semnav").joinpath(STATS_RESOURCE).read_text(encoding="utf-8")
    return HouseStats.from_json(json.loads(text))


def split_of(category: str, target_name: str = "", stats: HouseStats | None = None) -> str | None:
    """The split an episode belongs to: ``ovon-val-synonym`` when it names a seen category by a synonym of
    the split, else the split holding its category; None for a name no split holds.

    >>> split_of("sofa"), split_of("sofa", "couch")
    ('ovon-val-seen', 'ovon-val-synonym')
    """
    s = stats if stats is not None else shipped_stats()
    if target_name and s.synonym_of.get(target_name) == category:
        return "ovon-val-synonym"
    for name in ("ovon-val-seen", "ovon-val-unseen"):
        if category in s.splits[name]:
            return name
    return None


__all__ = ["SEEN_SHARE", "SPLIT_NAMES", "HouseStats", "RoomContents", "count_rooms", "ovon_splits", "shipped_stats",
           "split_of"]
