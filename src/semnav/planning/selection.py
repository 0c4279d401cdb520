"""VLFM's frontier-selection rule on top of any planner: value stickiness and the acyclic enforcer.

VLFM (``itm_policy.py``, ``_get_best_frontier``) and the authors' LSP fork of it choose a frontier in
three steps, which :class:`FrontierSelector` reproduces over a planner's ranking:

1. **Stickiness**: if the frontier chosen last time is still a candidate (same id, or a waypoint within
   ``match_radius_m`` of the last one) and its P_S now plus ``value_margin`` exceeds the P_S it had when
   chosen, keep it (VLFM: ``curr_value + 0.01 > self._last_value``);
2. otherwise take the planner's ranking in order (greedy: P_S descending; LSP: the expected cost of the
   best plan starting with each frontier, ascending) and skip every frontier that would repeat a
   (robot position, frontier, top-two P_S) state already chosen this episode (the **acyclic enforcer**);
3. when all are cyclic, VLFM's code takes ``max`` of the distances to the robot (its comment says "the
   closest one"): the *farthest* frontier, which this module does too (``fallback="farthest"``).

In VLFM's own code the enforcer never fires: its ``StateAction`` defines ``__hash__`` but not
``__eq__``, so a new state is never ``in`` the history set (and the history is a class attribute shared
by every instance). Here it works as intended; ``acyclic=False`` gives VLFM's effective behaviour.
States compare positions and P_S rounded to 1e-6 (VLFM hashes their printed form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

SELECTION_RULES = ("planner", "vlfm")


@dataclass(frozen=True)
class SelectionConfig:
    """How the agent turns a planner's decision into the frontier it pursues (``agent.selection.*``).

    Attributes:
        rule: ``"planner"`` (the planner's own choice and hysteresis; ours) or ``"vlfm"`` (the
            stickiness and enforcer in the module docstring; the planner's hysteresis is not used).
        value_margin: VLFM's stickiness margin on P_S (0.01).
        match_radius_m: the last frontier is matched to a candidate whose waypoint is this close (0.5 m).
        acyclic: skip frontiers that repeat an earlier (position, frontier, top-two P_S) state.
    """

    rule: str = "planner"
    value_margin: float = 0.01
    match_radius_m: float = 0.5
    acyclic: bool = True

    def __post_init__(self) -> None:
        if self.rule not in SELECTION_RULES:
            raise ValueError(f"rule must be one of {SELECTION_RULES}, got {self.rule!r}")
        if not (np.isfinite(self.value_margin) and np.isfinite(self.match_radius_m) and self.match_radius_m >= 0):
            raise ValueError("value_margin must be finite and match_radius_m a finite number >= 0")


@dataclass(frozen=True)
class Selection:
    """What :meth:`FrontierSelector.select` chose.

    Attributes:
        frontier_id: the frontier to pursue.
        reason: ``"sticky"``, ``"ranked"`` (the planner's first non-cyclic), ``"all cyclic"``.
        skipped: how many better-ranked frontiers the enforcer skipped.
    """

    frontier_id: int
    reason: str
    skipped: int = 0


def _key(x: float) -> float:
    return round(float(x), 6)


class FrontierSelector:
    """Per-episode state of VLFM's rule (see the module docstring); :meth:`reset` at each episode."""

    def __init__(self, config: SelectionConfig | None = None) -> None:
        self.config = config or SelectionConfig()
        self.reset()

    def reset(self) -> None:
        """Forget the last frontier and the enforcer's history."""
        self._last_id: int | None = None
        self._last_xy: tuple[float, float] | None = None
        self._last_value = -np.inf
        self._history: set[tuple[float, ...]] = set()

    def select(self, ranked: NDArray[np.int64], ids: NDArray[np.int64], probs: NDArray[np.float64],
               waypoints: NDArray[np.float64], distances: NDArray[np.float64],
               robot_xy: tuple[float, float]) -> Selection:
        """Choose among the candidates.

        Args:
            ranked: (m,) candidate positions, best first, by the planner's ranking.
            ids: (m,) frontier ids; ``probs``: (m,) their P_S; ``waypoints``: (m, 2) their waypoints
                (episode frame, metres); ``distances``: (m,) geodesic metres from the robot.
            robot_xy: the robot's position (episode frame, metres).

        Raises:
            ValueError: no candidates.
        """
        m = int(ids.shape[0])
        if m == 0:
            raise ValueError("no frontier candidates")
        cfg = self.config
        choice: int | None = None
        reason = "ranked"
        skipped = 0
        if self._last_id is not None:
            hits = np.flatnonzero(ids == self._last_id)
            cur = int(hits[0]) if hits.size else None
            if cur is None and self._last_xy is not None:
                d = np.hypot(waypoints[:, 0] - self._last_xy[0], waypoints[:, 1] - self._last_xy[1])
                near = int(np.argmin(d))
                cur = near if d[near] <= cfg.match_radius_m else None
            if cur is not None and probs[cur] + cfg.value_margin > self._last_value:
                choice, reason = cur, "sticky"
        top_two = tuple(_key(p) for p in np.sort(probs)[::-1][:2])
        pos = (_key(robot_xy[0]), _key(robot_xy[1]))
        if choice is None:
            for k in ranked:
                state = (*pos, _key(waypoints[k, 0]), _key(waypoints[k, 1]), *top_two)
                if cfg.acyclic and state in self._history:
                    skipped += 1
                    continue
                choice = int(k)
                break
        if choice is None:
            choice, reason = int(np.argmax(distances)), "all cyclic"
        self._history.add((*pos, _key(waypoints[choice, 0]), _key(waypoints[choice, 1]), *top_two))
        self._last_id = int(ids[choice])
        self._last_xy = (float(waypoints[choice, 0]), float(waypoints[choice, 1]))
        self._last_value = float(probs[choice])
        return Selection(int(ids[choice]), reason, skipped)


def ranking(values: NDArray[np.float64], lower_is_better: bool) -> NDArray[np.int64]:
    """Candidate positions best first by a planner's ``values`` (NaN last; ties keep their order).

    >>> ranking(np.array([3.0, np.nan, 1.0]), lower_is_better=True).tolist()
    [2, 0, 1]
    >>> ranking(np.array([0.2, 0.9, 0.5]), lower_is_better=False).tolist()
    [1, 2, 0]
    """
    v = np.asarray(values, dtype=np.float64)
    key = np.where(np.isnan(v), np.inf, v if lower_is_better else -v)
    return np.argsort(key, kind="stable").astype(np.int64)


__all__ = ["SELECTION_RULES", "FrontierSelector", "Selection", "SelectionConfig", "ranking"]
