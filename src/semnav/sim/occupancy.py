"""Ground-truth occupancy of a house on a fine top-down grid (simulator side only).

The grid's cell (row, col) covers world x in [x0 + col*res, x0 + (col+1)*res) and y in
[y0 + row*res, y0 + (row+1)*res): rows follow +y, columns follow +x (plot with ``origin="lower"``).
The agent never sees this grid; it drives collision checks, episode sampling, the success region
and the oracle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.datatypes import AGENT_RADIUS_M
from semnav.sim.house import House, HouseObject

_SHIFT = 4  # cv2 sub-pixel bits for polygon rasterisation


GRID_MARGIN_M = 0.5
"""Metres of empty border the ground-truth grid keeps around the house."""


@dataclass(frozen=True)
class OccupancyConfig:
    """Parameters of the ground-truth occupancy grid.

    Attributes:
        resolution: cell size in metres.
        agent_radius: robot radius in metres (Habitat ObjectNav: 0.18).
        agent_height: objects whose bottom is below this height (metres) block the robot.
    """

    resolution: float = 0.05
    agent_radius: float = AGENT_RADIUS_M
    agent_height: float = 0.88


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Rasterised house: floor, obstacles, navigable cells and view blockers.

    Attributes:
        origin: (x0, y0) world coordinates in metres of the grid's lower-left corner.
        resolution: cell size in metres.
        floor: (H, W) bool, cell centre inside some room.
        obstacle: (H, W) bool, walls and objects that block the robot.
        navigable: (H, W) bool, cells where the robot's centre may be (floor, at least
            ``agent_radius`` away from every obstacle and from the floor's edge).
        view_blocker: (H, W) bool, walls and objects taller than the camera; used for line of sight.
        clearance: (H, W) float32, metres from the cell centre to the nearest non-free cell.
    """

    origin: tuple[float, float]
    resolution: float
    floor: NDArray[np.bool_]
    obstacle: NDArray[np.bool_]
    navigable: NDArray[np.bool_]
    view_blocker: NDArray[np.bool_]
    clearance: NDArray[np.float32]

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.floor.shape

    def to_cell(self, xy: NDArray[np.floating]) -> NDArray[np.int64]:
        """World (..., 2) metres -> (..., 2) int (row, col) by flooring (may lie outside the grid)."""
        a = np.asarray(xy, dtype=np.float64)
        col = np.floor((a[..., 0] - self.origin[0]) / self.resolution)
        row = np.floor((a[..., 1] - self.origin[1]) / self.resolution)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def to_world(self, cells: NDArray[np.integer]) -> NDArray[np.float64]:
        """(..., 2) int (row, col) -> (..., 2) world (x, y) metres of the cell centres."""
        c = np.asarray(cells, dtype=np.float64)
        x = self.origin[0] + (c[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (c[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def inside(self, cells: NDArray[np.integer]) -> NDArray[np.bool_]:
        """Whether (..., 2) (row, col) cells lie on the grid."""
        c = np.asarray(cells)
        h, w = self.shape
        return (c[..., 0] >= 0) & (c[..., 0] < h) & (c[..., 1] >= 0) & (c[..., 1] < w)

    def is_navigable(self, xy: NDArray[np.floating]) -> NDArray[np.bool_]:
        """Whether world points (..., 2) metres are navigable (off-grid points are not)."""
        cells = self.to_cell(xy)
        ok = self.inside(cells)
        out = np.zeros(ok.shape, dtype=bool)
        out[ok] = self.navigable[cells[ok][:, 0], cells[ok][:, 1]]
        return out

    def moves_free(self, start: NDArray[np.floating], ends: NDArray[np.floating]) -> NDArray[np.bool_]:
        """Whether each straight move from ``start`` (2,) to ``ends[i]`` (N, 2) stays navigable.

        Points are sampled every half cell along each move (the same samples for every move of
        the same length), so the env and any planner that calls this agree exactly.
        """
        a = np.asarray(start, dtype=np.float64).reshape(1, 1, 2)
        b = np.asarray(ends, dtype=np.float64).reshape(-1, 1, 2)
        length = float(np.max(np.linalg.norm(b - a, axis=-1))) if b.size else 0.0
        n = max(2, int(math.ceil(round(length / (self.resolution / 2.0), 6))) + 1)
        t = np.linspace(0.0, 1.0, n).reshape(1, -1, 1)
        return np.all(self.is_navigable(a + t * (b - a)), axis=1)

    def segment_free(self, a: NDArray[np.floating], b: NDArray[np.floating]) -> bool:
        """Whether the straight move from ``a`` to ``b`` (world metres) stays on navigable cells."""
        return bool(self.moves_free(np.asarray(a), np.asarray(b).reshape(1, 2))[0])

    def largest_component(self) -> NDArray[np.bool_]:
        """(H, W) bool mask of the largest 8-connected navigable component."""
        lab, n = ndimage.label(self.navigable, structure=np.ones((3, 3), dtype=bool))
        if n == 0:
            return np.zeros_like(self.navigable)
        counts = np.bincount(lab.ravel())
        counts[0] = 0
        return lab == int(np.argmax(counts))


def _to_px(grid_origin: tuple[float, float], res: float, pts: NDArray[np.floating]) -> NDArray[np.int32]:
    """World points -> cv2 fixed-point pixel coords (pixel centres at integers)."""
    px = (np.asarray(pts, dtype=np.float64) - np.asarray(grid_origin)) / res - 0.5
    return np.round(px * (1 << _SHIFT)).astype(np.int32)


def _fill(mask: NDArray[np.uint8], origin: tuple[float, float], res: float, poly: NDArray[np.floating]) -> None:
    cv2.fillPoly(mask, [_to_px(origin, res, poly).reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=_SHIFT)


def _rect(p0: NDArray[np.float64], p1: NDArray[np.float64], half_width: float) -> NDArray[np.float64]:
    d = p1 - p0
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    n = np.array([-d[1], d[0]]) * half_width
    return np.array([p0 + n, p1 + n, p1 - n, p0 - n])


def object_footprint_mask(grid: OccupancyGrid, obj: HouseObject) -> NDArray[np.bool_]:
    """(H, W) bool mask of the cells under an object's box footprint (at least its centre cell)."""
    m = np.zeros(grid.shape, dtype=np.uint8)
    _fill(m, grid.origin, grid.resolution, obj.footprint())
    out = m.astype(bool)
    if not out.any():
        cell = grid.to_cell(np.array(obj.center[:2]))
        if grid.inside(cell):
            out[cell[0], cell[1]] = True
    return out


def build_occupancy(house: House, config: OccupancyConfig = OccupancyConfig(), camera_height: float = 0.88) -> OccupancyGrid:
    """Rasterise ``house`` into an :class:`OccupancyGrid`.

    Walls block the robot over every solid piece that starts below ``agent_height`` (door holes
    are open, window sills are solid); objects block when their bottom is below ``agent_height``.
    View blockers are wall pieces and objects spanning ``camera_height``.
    """
    res = config.resolution
    xmin, ymin, xmax, ymax = house.bounds(margin=GRID_MARGIN_M)
    w = int(math.ceil((xmax - xmin) / res))
    h = int(math.ceil((ymax - ymin) / res))
    origin = (xmin, ymin)
    floor = np.zeros((h, w), dtype=np.uint8)
    for r in house.rooms:
        _fill(floor, origin, res, np.array(r.polygon))
    obstacle = np.zeros((h, w), dtype=np.uint8)
    blocker = np.zeros((h, w), dtype=np.uint8)
    for wall in house.walls:
        p0 = np.array(wall.start, dtype=np.float64)
        d = wall.direction
        for s0, s1, z0, z1 in wall.solid_pieces():
            rect = _rect(p0 + d * s0, p0 + d * s1, wall.thickness / 2.0)
            if z0 < config.agent_height:
                _fill(obstacle, origin, res, rect)
            if z0 <= camera_height <= z1:
                _fill(blocker, origin, res, rect)
    for ob in house.objects:
        fp = ob.footprint()
        if ob.z_min < config.agent_height:
            _fill(obstacle, origin, res, fp)
        if ob.z_min <= camera_height <= ob.z_max:
            _fill(blocker, origin, res, fp)
    free = (floor > 0) & (obstacle == 0)
    clearance = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * res
    # clearance is measured between cell centres; the obstacle's edge is half a cell nearer.
    navigable = free & (clearance - res / 2.0 > config.agent_radius)
    return OccupancyGrid(
        origin=origin,
        resolution=res,
        floor=floor > 0,
        obstacle=obstacle > 0,
        navigable=navigable,
        view_blocker=blocker > 0,
        clearance=clearance.astype(np.float32),
    )
