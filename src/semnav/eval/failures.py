"""Failure modes of finished episodes: re-exported from :mod:`semnav.outcomes.failures`, their home.

Kept so ``semnav.eval.failures`` imports keep working; new code may import either.
"""

from __future__ import annotations

from semnav.outcomes.failures import (
    FAILURE_MODES,
    FailureConfig,
    classify,
    classify_row,
    is_stuck,
    saw_target,
)

__all__ = ["FAILURE_MODES", "FailureConfig", "classify", "classify_row", "is_stuck", "saw_target"]
