"""Co-occurrence priors of the simulator-semantics stand-in (:mod:`semnav.scoring.sim_semantic`).

Two hand-written tables, from common knowledge of homes (the kind of prior a VLM brings):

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

import numpy as np
from numpy.typing import NDArray

from semnav._compat import strict_zip
from semnav.categories import ALL_CATEGORIES, ROOM_TYPES, SEMANTIC_ID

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


def generic_room_prior(target: str) -> float:
    """Probability that an arbitrary unseen room holds ``target``: the mean over non-hallway rooms.

    >>> round(generic_room_prior("toilet"), 4)
    0.18
    """
    row = ROOM_PRIOR[target]
    return float(np.mean([row[r] for r in _NON_HALL]))


def room_prior_vector(target: str, room_types: tuple[str, ...]) -> NDArray[np.float64]:
    """(R,) prior per room index of a :class:`~semnav.datatypes.LabelFrames` ``room_types`` tuple."""
    row = ROOM_PRIOR[target]
    generic = generic_room_prior(target)
    out = np.empty(len(room_types), dtype=np.float64)
    for i, name in enumerate(room_types):
        canon = normalize_room_type(name)
        out[i] = row[canon] if canon is not None else generic
    return out


def object_prior_vector(target: str) -> NDArray[np.float64]:
    """(len(ALL_CATEGORIES),) co-occurrence prior per semantic id; 0 for the target itself."""
    out = np.zeros(len(ALL_CATEGORIES), dtype=np.float64)
    for cat, p in OBJECT_PRIOR[target].items():
        out[SEMANTIC_ID[cat]] = p
    return out
