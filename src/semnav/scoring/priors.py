"""Co-occurrence priors of the simulator-semantics stand-in (:mod:`semnav.scoring.sim_semantic`).

Two sources, chosen by ``agent.scorer.priors`` (:data:`PRIOR_SOURCES`):

* ``hand`` (default): the hand-written tables below for the six ObjectNav targets, the derived ones for
  every other category (today's behaviour on the six);
* ``derived``: the derived tables for every category.

**Derived** priors are counted in house data (:mod:`semnav.house_stats`: the rooms of the ProcTHOR train
houses, each room's type and the categories in it). With ``N`` rooms in all, ``N_t`` of them holding the
target ``t`` and the base rate ``p = (N_t + 1) / (N + 2)`` (Laplace's rule of succession):

* room prior of type ``r``: ``(k + M p) / (n + M)``, ``n`` rooms of type ``r``, ``k`` of them holding ``t``
  (an m-estimate pulled towards the base rate with the weight ``M`` = :data:`PSEUDO_ROOMS` of Laplace's
  two pseudo-counts; a type never counted gets ``p``);
* object prior of a category ``c``: how much seeing ``c`` raises the chance that its room holds ``t``
  beyond the base rate, ``max(0, (q - p) / (1 - p))`` with ``q = (k + M p) / (n + M)``, ``n`` rooms holding
  ``c``, ``k`` of them also ``t`` (the certainty factor of the co-occurrence: 0 for a category that says
  nothing, 1 for one that always comes with ``t``).

The hand-written tables, from common knowledge of homes (the kind of prior a VLM brings):

* :data:`ROOM_PRIOR` ``[target][room_type]``: probability that a room of that type holds the
  target (toilet: bathroom 0.95, bedroom 0.05, ...).
* :data:`OBJECT_PRIOR` ``[target][category]``: probability that the target stands near a visible
  object of that category (bed: nightstand 0.85; tv: tv_stand 0.9; chair: table 0.8, ...).
  Absent pairs mean "no evidence" (0).

Room types are those of :data:`~semnav.categories.ROOM_TYPES`; :func:`normalize_room_type` maps
spellings such as ``"LivingRoom"`` or ``"Living Room"`` onto them. A room type outside the table
uses :func:`generic_room_prior` (the mean over the known non-hallway room types).
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from semnav._compat import strict_zip
from semnav.categories import ALL_CATEGORIES, OBJECT_CATEGORIES, ROOM_TYPES, SEMANTIC_ID
from semnav.house_stats import HouseStats, shipped_stats

PRIOR_SOURCES: tuple[str, ...] = ("hand", "derived")
"""Values of ``agent.scorer.priors``: the hand-written tables for the six targets (else derived), or derived for all."""

PSEUDO_ROOMS = 2.0
"""Weight, in rooms, of the base rate in the derived priors' m-estimates (Laplace's two pseudo-counts)."""

ROOM_PRIOR: dict[str, dict[str, float]] = {
    #           bedroom bathroom kitchen living dining office hallway
    "toilet": dict(strict_zip(ROOM_TYPES, (0.05, 0.95, 0.02, 0.02, 0.02, 0.02, 0.03))),
    "bed": dict(strict_zip(ROOM_TYPES, (0.95, 0.02, 0.02, 0.08, 0.02, 0.10, 0.02))),
    "tv_monitor": dict(strict_zip(ROOM_TYPES, (0.35, 0.02, 0.10, 0.80, 0.10, 0.60, 0.05))),
    "sofa": dict(strict_zip(ROOM_TYPES, (0.15, 0.01, 0.05, 0.90, 0.10, 0.25, 0.05))),
    "chair": dict(strict_zip(ROOM_TYPES, (0.40, 0.05, 0.60, 0.55, 0.90, 0.85, 0.15))),
    "plant": dict(strict_zip(ROOM_TYPES, (0.30, 0.20, 0.35, 0.55, 0.40, 0.35, 0.30))),
}

OBJECT_PRIOR: dict[str, dict[str, float]] = {
    "toilet": {"sink": 0.70, "bathtub": 0.75, "washing_machine": 0.15, "cabinet": 0.05},
    "bed": {"nightstand": 0.85, "dresser": 0.55, "wardrobe": 0.55, "lamp": 0.20, "rug": 0.10},
    "tv_monitor": {
        "tv_stand": 0.90,
        "sofa": 0.55,
        "coffee_table": 0.45,
        "desk": 0.45,
        "bed": 0.25,
        "bookshelf": 0.15,
        "shelf": 0.15,
        "cabinet": 0.10,
    },
    "sofa": {
        "coffee_table": 0.75,
        "tv_stand": 0.55,
        "tv_monitor": 0.45,
        "rug": 0.35,
        "lamp": 0.20,
        "bookshelf": 0.20,
        "plant": 0.15,
    },
    "chair": {
        "table": 0.80,
        "desk": 0.80,
        "counter": 0.30,
        "coffee_table": 0.20,
        "sofa": 0.20,
        "bookshelf": 0.15,
        "bed": 0.10,
    },
    "plant": {
        "window": 0.25,
        "sofa": 0.25,
        "coffee_table": 0.20,
        "shelf": 0.20,
        "bookshelf": 0.20,
        "table": 0.20,
        "counter": 0.15,
    },
}

_NON_HALL = tuple(r for r in ROOM_TYPES if r != "hallway")
_SQUASH = re.compile(r"[^a-z]")
_ROOM_LOOKUP = {_SQUASH.sub("", r): r for r in ROOM_TYPES}
_ROOM_LOOKUP.update(
    {
        "corridor": "hallway",
        "hall": "hallway",
        "study": "office",
        "restroom": "bathroom",
        "toiletroom": "bathroom",
        "lounge": "living_room",
    }
)


def normalize_room_type(name: str) -> str | None:
    """The :data:`~semnav.categories.ROOM_TYPES` name for a room-type spelling, or None if unknown.

    >>> normalize_room_type("LivingRoom"), normalize_room_type("Bathroom"), normalize_room_type("garage")
    ('living_room', 'bathroom', None)
    """
    return _ROOM_LOOKUP.get(_SQUASH.sub("", name.lower()))


def base_rate(target: str, stats: HouseStats) -> float:
    """Share of counted rooms holding ``target``, by Laplace's rule: ``(N_t + 1) / (N + 2)``."""
    return (stats.rooms_with(target) + 1.0) / (stats.total_rooms + 2.0)


def _m_estimate(k: int, n: int, p: float) -> float:
    return (k + PSEUDO_ROOMS * p) / (n + PSEUDO_ROOMS)


@lru_cache(maxsize=256)
def derived_room_prior(target: str, stats: HouseStats | None = None) -> dict[str, float]:
    """Room type -> probability that a room of that type holds ``target`` (module docstring; cached)."""
    s = stats if stats is not None else shipped_stats()
    p = base_rate(target, s)
    counts = s.room_counts.get(target, {})
    return {r: _m_estimate(counts.get(r, 0), s.rooms.get(r, 0), p) for r in ROOM_TYPES}


@lru_cache(maxsize=256)
def derived_object_prior(target: str, stats: HouseStats | None = None) -> dict[str, float]:
    """Category -> how much seeing it raises the chance of ``target`` in its room (module docstring; cached);
    categories that do not raise it are left out."""
    s = stats if stats is not None else shipped_stats()
    p = base_rate(target, s)
    pairs = s.pair_counts.get(target, {})
    out: dict[str, float] = {}
    for c in OBJECT_CATEGORIES:
        if c == target:
            continue
        q = _m_estimate(pairs.get(c, 0), s.rooms_with(c), p)
        if q > p:
            out[c] = (q - p) / (1.0 - p)
    return out


def _check(source: str) -> None:
    if source not in PRIOR_SOURCES:
        raise ValueError(f"priors must be one of {PRIOR_SOURCES}, got {source!r}")


def room_prior(target: str, source: str = "hand") -> dict[str, float]:
    """Room type -> prior of ``target`` (a category) from ``source`` (:data:`PRIOR_SOURCES`)."""
    _check(source)
    if source == "hand" and target in ROOM_PRIOR:
        return ROOM_PRIOR[target]
    return derived_room_prior(target)


def object_prior(target: str, source: str = "hand") -> dict[str, float]:
    """Category -> co-occurrence prior of ``target`` (a category) from ``source`` (:data:`PRIOR_SOURCES`)."""
    _check(source)
    if source == "hand" and target in OBJECT_PRIOR:
        return OBJECT_PRIOR[target]
    return derived_object_prior(target)


def generic_room_prior(target: str, source: str = "hand") -> float:
    """Probability that an arbitrary unseen room holds ``target``: the mean over non-hallway rooms.

    >>> round(generic_room_prior("toilet"), 4)
    0.18
    """
    row = room_prior(target, source)
    return float(np.mean([row[r] for r in _NON_HALL]))


def room_prior_vector(target: str, room_types: tuple[str, ...], source: str = "hand") -> NDArray[np.float64]:
    """(R,) prior per room index of a :class:`~semnav.datatypes.LabelFrames` ``room_types`` tuple."""
    row = room_prior(target, source)
    generic = generic_room_prior(target, source)
    out = np.empty(len(room_types), dtype=np.float64)
    for i, name in enumerate(room_types):
        canon = normalize_room_type(name)
        out[i] = row[canon] if canon is not None else generic
    return out


def object_prior_vector(target: str, source: str = "hand") -> NDArray[np.float64]:
    """(len(ALL_CATEGORIES),) co-occurrence prior per semantic id; 0 for the target itself."""
    out = np.zeros(len(ALL_CATEGORIES), dtype=np.float64)
    for cat, p in object_prior(target, source).items():
        out[SEMANTIC_ID[cat]] = p
    return out
