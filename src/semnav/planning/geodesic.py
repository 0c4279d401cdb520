"""Geodesic distances between the robot and frontier waypoints on the agent's own navigable map.

One fast-marching distance field (:func:`semnav.geometry.fmm.distance_from_cell`) per frontier
waypoint gives that waypoint's distance to the robot and to every other waypoint, so n fields give
the whole matrix (the authors' code ran one graph search per pair).

Grid: (row, col) cells of ``cell_size_m`` metres, the mapping package's grid frame. Traversable cells
are the agent's known navigable cells; unknown and obstacle cells block, except the robot cell and the
frontier waypoint cells, which are traversable by definition (a waypoint lies on the free/unknown
boundary).

Speed: the map is cropped to the bounding box of traversable cells and block-downsampled by an integer
factor ``f = round(coarse_cell_m / cell_size_m)``. A coarse cell is traversable if ANY of its fine
cells is. We pick ANY over ALL because frontier waypoints sit at the edge of free space: ALL erodes
free space by up to f - 1 fine cells there and would cut waypoints (and narrow doors) off the map,
dropping reachable frontiers, the worse failure for an explorer. ANY can only merge free space across
an obstacle band thinner than 2f - 1 fine cells (0.35 m at f = 4, 5 cm cells); the navigable map's
obstacles are inflated by the agent radius on both sides (>= 0.36 m), so they do not leak at the
default 0.2 m coarse cells. FMM on 4-neighbour stencils matches the 4-connected reachability test.
Endpoints are snapped to their coarse cell centres: each distance is within about
``f * cell_size_m`` of the fine-grid geodesic, plus the ~1-2 % FMM discretisation error.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from semnav.errors import NoPathFound
from semnav.geometry.fmm import FOUR, distance_from_cell
from semnav.mapping.grid import GridFrame, Window
from semnav.plans import DistanceMatrix

logger = logging.getLogger(__name__)

_SQRT2 = float(np.sqrt(2.0))


COARSE_CELL_M = 0.2
"""Target coarse cell side in metres of the distance computation: the downsampling factor is
``max(1, round(coarse_cell_m / cell_size_m))`` (1: work on the given grid). The waypoint -> waypoint
matrix is always symmetrised (averaged with its transpose: FMM fields are not exactly symmetric)."""


@dataclass(frozen=True, eq=False)
class _Coarse:
    """A cropped, downsampled map: coarse free mask, factor, crop origin (fine cells) and coarse cell size."""

    free: NDArray[np.bool_]
    factor: int
    origin: tuple[int, int]
    cell_m: float

    def to_coarse(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        """(k, 2) fine (row, col) -> (k, 2) coarse (row, col)."""
        return (cells - np.asarray(self.origin, dtype=np.int64)) // self.factor

    def to_fine(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        """(k, 2) coarse (row, col) -> (k, 2) fine cells at the block centres."""
        return cells * self.factor + self.factor // 2 + np.asarray(self.origin, dtype=np.int64)


def _check_cells(cells: ArrayLike, shape: tuple[int, int], what: str) -> NDArray[np.int64]:
    arr = np.asarray(cells)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    arr = arr.reshape(-1, 2)
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.all(arr == np.round(arr)):
            raise ValueError(f"{what} must be integer (row, col) cells, got {arr.tolist()[:4]}")
    arr = arr.astype(np.int64)
    inside = (arr[:, 0] >= 0) & (arr[:, 0] < shape[0]) & (arr[:, 1] >= 0) & (arr[:, 1] < shape[1])
    if not np.all(inside):
        raise ValueError(f"{what} {arr[~inside].tolist()[:4]} lie outside the {shape} grid")
    return arr


def _coarsen(free: NDArray[np.bool_], cell_size_m: float, coarse_cell_m: float) -> _Coarse:
    """Crop ``free`` to its bounding box and block-downsample it with :meth:`GridFrame.coarsen` (ANY rule)."""
    rows = np.flatnonzero(free.any(axis=1))
    cols = np.flatnonzero(free.any(axis=0))
    win = Window(int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1)
    f = max(1, int(round(coarse_cell_m / cell_size_m)))
    sub = GridFrame(res=cell_size_m, rows=free.shape[0], cols=free.shape[1]).window(win)
    cframe, coarse = sub.coarsen(free[win.slices], f)
    return _Coarse(coarse, f, (cframe.row0 * f, cframe.col0 * f), cframe.res)


def _prepare(
    traversable: ArrayLike,
    cell_size_m: float,
    robot_cell: ArrayLike,
    waypoint_cells: ArrayLike,
    coarse_cell_m: float,
) -> tuple[_Coarse, NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """Validate, coarsen and keep the robot's 4-connected component.

    Returns (coarse map whose ``free`` is the robot's component only, coarse robot cell (2,),
    coarse waypoint cells (n, 2), per-waypoint reachability (n,)).
    """
    grid = np.asarray(traversable)
    if grid.ndim != 2 or grid.dtype != np.bool_:
        raise ValueError(f"traversable must be a (H, W) bool grid, got {grid.dtype} {grid.shape}")
    if not (np.isfinite(cell_size_m) and cell_size_m > 0):
        raise ValueError(f"cell_size_m must be > 0 metres, got {cell_size_m}")
    if not (np.isfinite(coarse_cell_m) and coarse_cell_m > 0):
        raise ValueError(f"coarse_cell_m must be > 0 metres, got {coarse_cell_m}")
    shape = (int(grid.shape[0]), int(grid.shape[1]))
    robot = _check_cells(robot_cell, shape, "robot_cell")
    if robot.shape[0] != 1:
        raise ValueError(f"robot_cell must be one (row, col), got {np.asarray(robot_cell).tolist()}")
    wps = _check_cells(waypoint_cells, shape, "waypoint_cells")
    free = grid.copy()
    free[robot[0, 0], robot[0, 1]] = True
    free[wps[:, 0], wps[:, 1]] = True
    coarse = _coarsen(free, cell_size_m, coarse_cell_m)
    c_robot = coarse.to_coarse(robot)[0]
    c_wps = coarse.to_coarse(wps)
    labels, _ = ndimage.label(coarse.free, structure=FOUR)
    component = labels == labels[c_robot[0], c_robot[1]]
    reachable = component[c_wps[:, 0], c_wps[:, 1]]
    return _Coarse(component, coarse.factor, coarse.origin, coarse.cell_m), c_robot, c_wps, reachable


def geodesic_distances(
    traversable: ArrayLike,
    cell_size_m: float,
    robot_cell: ArrayLike,
    waypoint_cells: ArrayLike,
    coarse_cell_m: float = COARSE_CELL_M,
) -> DistanceMatrix:
    """Robot -> waypoint and waypoint -> waypoint geodesic distances; unreachable waypoints dropped.

    Args:
        traversable: (H, W) bool, True for known navigable cells (grid frame, (row, col)).
        cell_size_m: side of a cell in metres.
        robot_cell: (2,) int (row, col) of the robot.
        waypoint_cells: (n, 2) int (row, col) frontier waypoints.
        coarse_cell_m: coarse cell side in metres (:data:`COARSE_CELL_M`).

    Returns:
        Distances over the reachable waypoints (same order), with the dropped indices.

    Raises:
        ValueError: bad shapes or dtypes, cells outside the grid.

    >>> free = np.ones((1, 41), dtype=bool)
    >>> dm = geodesic_distances(free, 0.05, (0, 0), [(0, 40)], coarse_cell_m=0.05)
    >>> round(float(dm.robot_to_frontier[0]), 6)
    2.0
    """
    coarse, c_robot, c_wps, reachable = _prepare(traversable, cell_size_m, robot_cell, waypoint_cells, coarse_cell_m)
    kept = np.flatnonzero(reachable).astype(np.int64)
    dropped = tuple(int(i) for i in np.flatnonzero(~reachable))
    if dropped:
        logger.debug("geodesic_distances: dropped unreachable waypoints %s", list(dropped))
    m = kept.shape[0]
    robot_d = np.zeros(m)
    between = np.zeros((m, m))
    targets = c_wps[kept]
    for a, i in enumerate(kept):
        dist = distance_from_cell(coarse.free, c_wps[i], coarse.cell_m)
        robot_d[a] = dist[c_robot[0], c_robot[1]]
        between[a] = dist[targets[:, 0], targets[:, 1]]
    between = 0.5 * (between + between.T)
    np.fill_diagonal(between, 0.0)
    return DistanceMatrix(robot_d, between, reachable, kept, dropped)


def geodesic_path(
    traversable: ArrayLike,
    cell_size_m: float,
    start_cell: ArrayLike,
    goal_cell: ArrayLike,
    coarse_cell_m: float = COARSE_CELL_M,
) -> NDArray[np.int64]:
    """A shortest path from ``start_cell`` to ``goal_cell`` by steepest descent on the goal's field.

    The same map rules as :func:`geodesic_distances` (start and goal are traversable; ANY-rule
    downsampling), so the path exists exactly when that function calls the goal reachable.

    Args:
        traversable: (H, W) bool known navigable cells.
        cell_size_m: metres per cell.
        start_cell: (2,) int (row, col).
        goal_cell: (2,) int (row, col).
        coarse_cell_m: coarse cell side in metres (:data:`COARSE_CELL_M`).

    Returns:
        (K, 2) int64 fine (row, col) cells from start to goal inclusive; intermediate cells are coarse
        block centres (about ``coarse_cell_m`` apart, 8-connected steps, no corner cutting).

    Raises:
        NoPathFound: the goal is not reachable from the start.
    """
    coarse, c_start, c_goal, reachable = _prepare(traversable, cell_size_m, start_cell, goal_cell, coarse_cell_m)
    start = np.asarray(start_cell, dtype=np.int64).reshape(2)
    goal = np.asarray(goal_cell, dtype=np.int64).reshape(2)
    if not reachable[0]:
        raise NoPathFound(f"no path from cell {start.tolist()} to cell {goal.tolist()}")
    dist = distance_from_cell(coarse.free, c_goal[0], coarse.cell_m)
    h, w = dist.shape
    cur = (int(c_start[0]), int(c_start[1]))
    goal_c = (int(c_goal[0, 0]), int(c_goal[0, 1]))
    steps = [cur]
    for _ in range(h * w):
        if cur == goal_c:
            break
        best, best_slope = cur, 0.0
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r, c = cur[0] + dr, cur[1] + dc
                if (dr, dc) == (0, 0) or not (0 <= r < h and 0 <= c < w) or not coarse.free[r, c]:
                    continue
                if dr and dc and not (coarse.free[cur[0] + dr, cur[1]] and coarse.free[cur[0], cur[1] + dc]):
                    continue
                slope = (dist[cur] - dist[r, c]) / (_SQRT2 if dr and dc else 1.0)  # steepest descent
                if slope > best_slope:
                    best, best_slope = (r, c), slope
        if best == cur:  # cannot happen on an FMM field (the upwind neighbour is lower); guard anyway
            raise NoPathFound(f"descent stalled at coarse cell {cur} on the way to {goal_c}")
        cur = best
        steps.append(cur)
    fine = coarse.to_fine(np.array(steps, dtype=np.int64))
    fine = np.minimum(fine, np.asarray(np.shape(traversable), dtype=np.int64) - 1)  # padded blocks
    fine[0], fine[-1] = start, goal
    if fine.shape[0] == 1:
        fine = np.stack([start, goal]) if not np.array_equal(start, goal) else start[None]
    return fine
