"""What the planners share: the current target's position among the candidates and the hysteresis rule.

The contract (:class:`~semnav.interfaces.Planner`) and its values (:mod:`semnav.plans`) live below
the planners so that the registry and the agent can name them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from semnav.plans import FrontierCandidates


def current_index(candidates: FrontierCandidates, current_target_id: int | None) -> int | None:
    """Position of the current target among the candidates; None if there is none or it vanished."""
    if current_target_id is None:
        return None
    hits = np.flatnonzero(candidates.ids == int(current_target_id))
    return int(hits[0]) if hits.shape[0] else None


def hysteresis_choice(
    values: NDArray[np.float64],
    best: int,
    current: int | None,
    margin: float,
    *,
    lower_is_better: bool,
) -> tuple[int, bool]:
    """Keep ``current`` unless ``best`` beats it by more than ``margin`` (in the units of ``values``).

    Returns:
        (chosen index, whether the current target was kept).

    >>> hysteresis_choice(np.array([10.0, 10.4]), best=0, current=1, margin=0.5, lower_is_better=True)
    (1, True)
    >>> hysteresis_choice(np.array([10.0, 10.6]), best=0, current=1, margin=0.5, lower_is_better=True)
    (0, False)
    """
    if current is None or not np.isfinite(values[current]):
        return best, False
    gain = values[current] - values[best] if lower_is_better else values[best] - values[current]
    if gain > margin:
        return best, False
    return current, True
