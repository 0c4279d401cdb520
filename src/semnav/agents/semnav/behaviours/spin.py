"""Turning in place: the initial full turn, and one last look around before giving up."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from semnav.agents.semnav.shared import Decision, Shared
from semnav.datatypes import Action, Mode


@dataclass
class SpinState:
    """Per-episode state of :class:`Spin`.

    Attributes:
        left: left turns still to make.
        reason: the reason recorded while turning.
        looked_from: (2,) episode-frame metres of the spots a last look was taken from.
    """

    left: int
    reason: str = "initial spin"
    looked_from: list[NDArray[np.float64]] = field(default_factory=list)


class Spin:
    """Left turns in place (mode ``spin``)."""

    def __init__(self, shared: Shared) -> None:
        self.shared = shared

    def new_state(self) -> SpinState:
        """A full turn first if ``initial_spin``, else none."""
        sh = self.shared
        return SpinState(sh.embodiment.turns_per_circle if sh.config.initial_spin else 0)

    def step(self, st: SpinState) -> Decision | None:
        """The next left turn, or None when there is none left."""
        if st.left <= 0:
            return None
        st.left -= 1
        return Decision(Action.TURN_LEFT, st.reason, Mode.SPIN)

    def last_look(self, st: SpinState, here: NDArray[np.float64], why: str) -> Decision | None:
        """Start a full turn from ``here`` ((2,) metres) before a STOP for ``why``; None when a look
        was already taken within 0.5 m or ``last_looks`` are used up.

        Views from here may clear a stale obstacle (a collision mark in a doorway) or reveal floor
        near the feet that shuts no way in fact, and so bring frontiers back.
        """
        fresh = all(float(np.linalg.norm(here - p)) > 0.5 for p in st.looked_from)
        if not (fresh and len(st.looked_from) < self.shared.config.last_looks):
            return None
        st.looked_from.append(here.copy())
        st.left = self.shared.embodiment.turns_per_circle - 1
        st.reason = f"{why}: a last look around"
        return Decision(Action.TURN_LEFT, f"{why}: a last look around", Mode.SPIN)


__all__ = ["Spin", "SpinState"]
