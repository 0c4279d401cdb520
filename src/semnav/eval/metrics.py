"""ObjectNav metrics: re-exported from :mod:`semnav.outcomes.metrics`, their home.

Kept so ``semnav.eval.metrics`` imports keep working; new code may import either.
"""

from __future__ import annotations

from semnav.outcomes.metrics import (
    EpisodeRecord,
    collisions,
    distance_to_goal,
    path_length,
    soft_spl,
    spl,
    steps,
    success,
    summarize,
)

__all__ = [
    "EpisodeRecord",
    "collisions",
    "distance_to_goal",
    "path_length",
    "soft_spl",
    "spl",
    "steps",
    "success",
    "summarize",
]
