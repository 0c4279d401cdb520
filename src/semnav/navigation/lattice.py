"""Threading clutter: a search over the robot's own moves (the lattice its body and actions allow).

The follower (:mod:`semnav.navigation.controller`) descends a distance field one greedy heading at a
time. Where a gap is barely wider than the robot, no greedy choice gets through: the robot's headings
are its start heading plus whole turns, and a 0.25 m step at 15 degrees off a doorway's axis leaves
the lane a 0.1 m gap gives the robot's centre. :func:`thread` searches the actions themselves
instead: states are exact poses ``(x, y, heading index)`` reached by the robot's moves from its pose
(a forward step of ``forward_step_m`` along the heading, a turn of ``turn_rad`` either way; no
rounding of the positions, which are the simulator's own), deduplicated on a 2 cm lattice; the
goal is a pose whose field value is at least ``progress_m`` lower than the start's (or 0: the goal
region); A* with the field value in steps as its heuristic, weighted. A move is free when every
sample along it (every half cell) lies on a free cell of the mask it is given.

:func:`clearance_mask` is the mask at the robot's true radius, the simulator's own rule: a cell is
free when its centre lies farther than ``radius + half a cell`` from every obstacle cell centre (the
surface that made an obstacle cell lies somewhere within it). The agent's navigable layer
(:mod:`semnav.mapping.obstacle`) measures ``radius`` from the obstacle cell centres, half a cell
more permissive, so that one misplaced obstacle cell never shuts a doorway on the map; moves that
the simulator will refuse are then found here, before they are tried.

All positions are (x, y) metres in the episode frame; cells are (row, col) of the map's frame.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, Embodiment, Pose2D, wrap_angle
from semnav.mapping.grid import GridFrame

LATTICE_M = 0.02
"""Poses closer than this (metres, per axis) with the same heading count as one state of the search."""


def clearance_mask(frame: GridFrame, navigable: NDArray[np.bool_], keep: NDArray[np.bool_] | None = None
                   ) -> NDArray[np.bool_]:
    """(rows, cols) bool: ``navigable`` less the cells within half a cell more of an obstacle.

    ``navigable`` is the map's rule (centre farther than the radius from every obstacle cell centre);
    the result approximates the simulator's (farther than radius + half a cell): one erosion by the
    4-neighbourhood. ``keep`` cells (where the robot has been) stay free.
    """
    nav = np.ascontiguousarray(navigable, dtype=np.uint8)
    out = cv2.erode(nav, np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=np.uint8),
                    borderType=cv2.BORDER_CONSTANT, borderValue=1).astype(bool)
    if keep is not None:
        out |= np.asarray(keep, dtype=bool) & np.asarray(navigable, dtype=bool)
    return out


class MoveCheck:
    """Whether a forward step from a pose stays on free cells (samples every half cell).

    Args:
        frame: the map frame of ``free``.
        free: (rows, cols) bool cells the robot's centre may cross.
        embodiment: the robot (its forward step).
        failed: (x, y, yaw) of forward moves that collided: a move within 5 cm and half a turn of
            one is not free.
    """

    def __init__(self, frame: GridFrame, free: NDArray[np.bool_], embodiment: Embodiment,
                 failed: Sequence[tuple[float, float, float]] = ()) -> None:
        self.frame = frame
        self.free = free
        self.embodiment = embodiment
        self.failed = list(failed)
        step = embodiment.forward_step_m
        n = max(2, int(math.ceil(step / (frame.res / 2.0))))
        self._t = np.linspace(0.0, 1.0, n + 1)[1:] * step

    def __call__(self, x: float, y: float, yaw: float) -> bool:
        """Whether the step from ``(x, y)`` along ``yaw`` (radians) is free (off the frame: not free)."""
        half = self.embodiment.turn_rad / 2.0
        for fx, fy, fyaw in self.failed:
            if math.hypot(x - fx, y - fy) < 0.05 and abs(wrap_angle(yaw - fyaw)) < half:
                return False
        fr = self.frame
        px = x + self._t * math.cos(yaw)
        py = y + self._t * math.sin(yaw)
        rows = np.floor(py / fr.res).astype(np.int64) - fr.row0
        cols = np.floor(px / fr.res).astype(np.int64) - fr.col0
        if rows.min() < 0 or cols.min() < 0 or rows.max() >= fr.rows or cols.max() >= fr.cols:
            return False
        return bool(self.free[rows, cols].all())


def thread(start: Pose2D, embodiment: Embodiment, move_free: Callable[[float, float, float], bool],
           value: Callable[[float, float], float], progress_m: float, budget: int,
           weight: float = 1.5) -> list[Action] | None:
    """Actions from ``start`` to a pose whose ``value`` is ``progress_m`` lower (or 0), or None.

    Args:
        start: the robot's pose.
        embodiment: its step and turn.
        move_free: ``(x, y, yaw) -> bool``, whether a forward step from there is free (:class:`MoveCheck`).
        value: ``(x, y) -> metres`` of the field being followed (inf where unreachable).
        progress_m: the drop in value that ends the search (the goal region, value 0, ends it too).
        budget: at most this many states are expanded.
        weight: the heuristic's weight (>= 1: faster, at most that factor longer than the shortest).

    Returns:
        The actions of the first pose found (fewest actions up to ``weight``), or None.
    """
    v0 = value(start.x, start.y)
    if not math.isfinite(v0):
        return None
    target = max(v0 - progress_m, 0.0)
    step, turn, n = embodiment.forward_step_m, embodiment.turn_rad, embodiment.turns_per_circle

    def h(v: float) -> float:
        return weight * max(v - target, 0.0) / step

    key0 = (round(start.x / LATTICE_M), round(start.y / LATTICE_M), 0)
    best: dict[tuple[int, int, int], int] = {key0: 0}
    parent: dict[tuple[int, int, int], tuple[tuple[int, int, int], Action]] = {}
    heap: list[tuple[float, int, int, float, float, int, tuple[int, int, int]]] = [(h(v0), 0, 0, start.x, start.y, 0, key0)]
    tie = 0
    for _ in range(budget):
        if not heap:
            return None
        _, _, g, x, y, k, key = heapq.heappop(heap)
        if g > best.get(key, g):
            continue
        if value(x, y) <= target + 1e-9 and key != key0:
            return _actions(parent, key)
        yaw = start.yaw + k * turn
        nexts: list[tuple[Action, float, float, int]] = [
            (Action.TURN_LEFT, x, y, (k + 1) % n), (Action.TURN_RIGHT, x, y, (k - 1) % n)]
        if move_free(x, y, yaw):
            nexts.append((Action.MOVE_FORWARD, x + step * math.cos(yaw), y + step * math.sin(yaw), k))
        for act, nx, ny, nk in nexts:
            v = value(nx, ny)
            if not math.isfinite(v):
                continue
            nkey = (round(nx / LATTICE_M), round(ny / LATTICE_M), nk)
            if best.get(nkey, g + 2) <= g + 1:
                continue
            best[nkey] = g + 1
            parent[nkey] = (key, act)
            tie += 1
            heapq.heappush(heap, (g + 1 + h(v), tie, g + 1, nx, ny, nk, nkey))
    return None


def _actions(parent: dict[tuple[int, int, int], tuple[tuple[int, int, int], Action]],
             key: tuple[int, int, int]) -> list[Action]:
    out: list[Action] = []
    while key in parent:
        key, act = parent[key]
        out.append(act)
    return out[::-1]


__all__ = ["LATTICE_M", "MoveCheck", "clearance_mask", "thread"]
