"""The oracle agent: shortest lattice path to the success region on the simulator's ground truth.

It is the check that simulator, episodes and metrics agree: it plans, by A* over the poses
reachable with the embodiment's discrete actions (its forward step; positions rounded to 1 cm;
``turns_per_circle`` headings of its turn angle), the path with the fewest forward moves into the
success region, using the ground-truth geodesic field as the heuristic, and STOPs as soon as it
stands in the region. It declares the privileged fields ``goal``, ``pose`` (world frame) and
``collided``: simulator truth, which only stand-in agents may use.
"""

from __future__ import annotations

import heapq
import logging
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from semnav.datatypes import Action, Embodiment, GoalOnGrid, Mode, Observation, Pose2D, Privileged, StepRecord
from semnav.interfaces import AgentBase

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OracleConfig:
    """Oracle settings.

    Step and turn come from the :class:`~semnav.datatypes.Embodiment`, not from here.

    Attributes:
        max_expansions: A* budget at a 0.25 m step, scaled by ``(0.25 / step)^2`` for other steps
            (the lattice is that much denser); beyond it the oracle stops (and fails the episode).
        merge_decimals: lattice positions equal to this many decimals (metres) are one state.
    """

    max_expansions: int = 60_000
    merge_decimals: int = 2

    def __post_init__(self) -> None:
        if self.max_expansions < 1 or self.merge_decimals < 0:
            raise ValueError("max_expansions must be >= 1 and merge_decimals >= 0")


class OracleAgent(AgentBase):
    """Ground-truth agent (see module docstring)."""

    name = "oracle"
    privileged: frozenset[str] = frozenset({"goal", "pose", "collided"})

    config_cls: ClassVar[type[OracleConfig]] = OracleConfig

    @classmethod
    def from_config(cls, config: OracleConfig, embodiment: Embodiment, name: str = "oracle") -> OracleAgent:
        """The registry's constructor (:func:`semnav.registry.build`): the oracle of ``config`` for ``embodiment``."""
        agent = cls(embodiment, config)
        agent.name = name
        return agent

    def __init__(self, embodiment: Embodiment | None = None, config: OracleConfig = OracleConfig()) -> None:
        self.embodiment = embodiment if embodiment is not None else Embodiment()
        self.config = config
        self._plan: list[Action] = []
        self._target: str | None = None

    def reset(self, target: str) -> None:
        """Forget the plan; the next call plans afresh for ``target``."""
        self._plan = []
        self._target = target

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        """Next action along the planned lattice path (plans on first call or after a deviation)."""
        if privileged is None or privileged.goal is None or privileged.pose is None:
            raise ValueError("OracleAgent needs the simulator's privileged goal and pose")
        goal: GoalOnGrid = privileged.goal
        pose: Pose2D = privileged.pose
        if goal.is_success(pose.xy):
            return Action.STOP, StepRecord(Mode.STOP, "in the success region")
        if not self._plan or privileged.collided:
            self._plan = self._search(goal, pose)
        if not self._plan:
            return Action.STOP, StepRecord(Mode.STOP, "no path", extra={"failure_hint": "oracle found no path"})
        return self._plan.pop(0), StepRecord(Mode.ORACLE, "lattice path", extra={"plan_len": len(self._plan)})

    # ------------------------------------------------------------------
    def _search(self, goal: GoalOnGrid, pose: Pose2D) -> list[Action]:
        cfg = self.config
        emb = self.embodiment
        nh = emb.turns_per_circle
        turn = emb.turn_rad
        step = emb.forward_step_m
        budget = int(cfg.max_expansions * max(1.0, (0.25 / step) ** 2))
        h0 = 0
        # headings are relative to the current yaw, in steps of `turn`
        dirs = np.array([[math.cos(pose.yaw + k * turn), math.sin(pose.yaw + k * turn)] for k in range(nh)])
        grid = goal.grid
        nd = cfg.merge_decimals
        start = (round(pose.x, nd), round(pose.y, nd))
        pos = {start: np.array([pose.x, pose.y])}
        g_cost = {start: 0.0}
        parent: dict[tuple[float, float], tuple[tuple[float, float], int]] = {}
        heap: list[tuple[float, float, tuple[float, float]]] = [(goal.distance_at(pose.xy), 0.0, start)]
        closed: set[tuple[float, float]] = set()
        found: tuple[float, float] | None = None
        expansions = 0
        while heap and expansions < budget:
            _, g, key = heapq.heappop(heap)
            if key in closed:
                continue
            closed.add(key)
            p = pos[key]
            if goal.is_success(p):
                found = key
                break
            expansions += 1
            ends = p[None, :] + step * dirs  # (nh, 2)
            ok = grid.moves_free(p, ends)
            for k in np.flatnonzero(ok):
                q = ends[k]
                qk = (round(float(q[0]), nd), round(float(q[1]), nd))
                ng = g + step
                if qk in closed or ng >= g_cost.get(qk, math.inf):
                    continue
                h = goal.distance_at(q)
                if not math.isfinite(h):
                    continue
                g_cost[qk] = ng
                pos[qk] = q
                parent[qk] = (key, int(k))
                heapq.heappush(heap, (ng + h, ng, qk))
        if found is None:
            log.debug("oracle A* found no path after %d expansions", expansions)
            return []
        headings: list[int] = []
        key = found
        while key != start:
            key, step_heading = parent[key]
            headings.append(step_heading)
        headings.reverse()
        actions: list[Action] = []
        cur = h0
        for heading in headings:
            diff = (heading - cur) % nh
            if diff <= nh // 2:
                actions += [Action.TURN_LEFT] * diff
            else:
                actions += [Action.TURN_RIGHT] * (nh - diff)
            actions.append(Action.MOVE_FORWARD)
            cur = heading
        return actions
