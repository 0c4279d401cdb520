"""The oracle agent: shortest lattice path to the success region on the simulator's ground truth.

It is the check that simulator, episodes and metrics agree: it plans, by A* over the poses
reachable with the discrete actions (positions rounded to 1 cm, 360/turn headings), the path with
the fewest forward moves into the success region, using the ground-truth geodesic field as the
heuristic, and STOPs as soon as it stands in the region. It reads ``info["goal"]`` and
``info["pose"]``: simulator truth, which only stand-in agents may use.
"""

from __future__ import annotations

import heapq
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from semnav.sim.geodesic import GoalField
from semnav.datatypes import Action, Pose2D

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OracleConfig:
    """Oracle settings.

    Attributes:
        forward_step: metres per MOVE_FORWARD (must match the env).
        turn_deg: degrees per turn (must match the env).
        max_expansions: A* budget; beyond it the oracle stops (and fails the episode).
        merge_decimals: lattice positions equal to this many decimals (metres) are one state.
    """

    forward_step: float = 0.25
    turn_deg: float = 30.0
    max_expansions: int = 60_000
    merge_decimals: int = 2


class OracleAgent:
    """Ground-truth agent (see module docstring)."""

    name = "oracle"

    def __init__(self, config: OracleConfig = OracleConfig()) -> None:
        self.config = config
        self._plan: list[Action] = []
        self._target: str | None = None

    def reset(self, target: str) -> None:
        """Forget the plan; the next call plans afresh for ``target``."""
        self._plan = []
        self._target = target

    def act(self, observation: dict[str, Any], info: dict[str, Any] | None = None) -> tuple[Action, dict[str, Any]]:
        """Next action along the planned lattice path (plans on first call or after a deviation)."""
        if info is None or "goal" not in info or "pose" not in info:
            raise ValueError("OracleAgent needs the simulator's info dict (goal and pose)")
        goal: GoalField = info["goal"]
        pose: Pose2D = info["pose"]
        if goal.is_success(pose.xy):
            return Action.STOP, {"mode": "stop"}
        if not self._plan or info.get("collided"):
            self._plan = self._search(goal, pose)
        if not self._plan:
            return Action.STOP, {"mode": "stop", "reason": "no path"}
        return self._plan.pop(0), {"mode": "oracle", "plan_len": len(self._plan)}

    # ------------------------------------------------------------------
    def _search(self, goal: GoalField, pose: Pose2D) -> list[Action]:
        cfg = self.config
        nh = int(round(360.0 / cfg.turn_deg))
        turn = math.radians(cfg.turn_deg)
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
        while heap and expansions < cfg.max_expansions:
            _, g, key = heapq.heappop(heap)
            if key in closed:
                continue
            closed.add(key)
            p = pos[key]
            if goal.is_success(p):
                found = key
                break
            expansions += 1
            ends = p[None, :] + cfg.forward_step * dirs  # (nh, 2)
            ok = grid.moves_free(p, ends)
            for k in np.flatnonzero(ok):
                q = ends[k]
                qk = (round(float(q[0]), nd), round(float(q[1]), nd))
                ng = g + cfg.forward_step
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


def make_oracle(camera: object = None, overrides: dict[str, Any] | None = None) -> OracleAgent:
    """Registry factory: the oracle ignores the camera; ``overrides`` set :class:`OracleConfig`."""
    from semnav.config import from_mapping

    return OracleAgent(from_mapping(OracleConfig, overrides or {}, "agent"))
