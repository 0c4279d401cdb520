"""Obstacle and navigability layers from lifted depth points.

A depth point is an obstacle when its height above the floor lies in
``[min_height_m, max_height_m]``. Defaults, for Habitat's 0.88 m camera on a 0.88 m tall,
0.18 m-radius agent:

* ``min_height_m = 0.15``: above floor-level clutter the agent drives over (rugs, thresholds;
  Habitat's navmesh lets the agent climb 0.2 m) and far above floor noise (a floor point with 2 %
  depth noise lands within about 2 cm of the floor at any range, since the height error is
  ``0.88 m * dZ/Z``), yet below low furniture (bed frames, sofa seats, coffee tables, boxes).
* ``max_height_m = 1.0``: everything up to the agent's 0.88 m height blocks it, tables (0.75 m)
  included; 12 cm of slack keeps a surface just above the agent's top from being driven under.
  Points higher than that (shelves, lamps, ceilings) never block.

Note that a pitch-0 camera with Habitat's 63 deg vertical FOV and 0.5 m minimum depth cannot see
below about 0.57 m within 0.5 m of the camera nor the floor closer than 1.43 m: obstacles must be
seen from further away.

``navigable`` is the complement of the obstacles dilated by the agent radius: a cell is not
navigable when its centre lies within ``agent_radius_m`` of the centre of an obstacle cell (a disk
structuring element). Measuring from the points themselves (a sub-cell box per obstacle cell) was
tried: it never lets a cell within the radius of a point, but it shuts doorways up to 2 r + 5 cm
wide in most grid alignments, where this rule opens most of them (80 random alignments, 5 cm
cells), and the simulator arbitrates collisions anyway.

Obstacles are cleared with hysteresis: a cell that later views see *through* (it lies in front of
the first obstacle point of its image column, far enough that the whole height band is in view)
``clear_after`` times since its last hit is free again (:meth:`ObstacleMap.clear_cells`). That is
how a collision mark in a doorway, or a point of a door leaf that moved, stops blocking a way that
is open.

Evidence (``min_hits``, for noisy depth; docs/noise.md): with ``min_hits`` > 1 a cell becomes an
obstacle only once it has been hit in ``min_hits`` views (each view counts a cell once), and a view that
sees through a cell that is not yet an obstacle takes one hit back (hits minus passes, a count form of
log-odds with equal weights). A spurious return (a late frame at the
wrong pose, a flying pixel) then leaves no wall, while a real wall, hit by every view that sees it,
stays; an obstacle is still cleared only by ``clear_after`` views through it. ``min_hits = 1`` (the
default) is the rule above exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.mapping.grid import GridFrame, Padding, Window, flat_view
from semnav.mapping.projection import ProjectedDepth


@dataclass(frozen=True)
class ObstacleConfig:
    """Obstacle height band (the agent's radius comes from its embodiment, not from here).

    Attributes:
        min_height_m: lowest obstacle point above the floor, metres.
        max_height_m: highest obstacle point above the floor, metres.
        clear_after: views that see through an obstacle cell, since its last hit, that clear it
            (module docstring); 0 never clears (a cumulative layer).
        min_hits: views that must hit a cell before it is an obstacle (module docstring; 1: the first).
    """

    min_height_m: float = 0.15
    max_height_m: float = 1.0
    clear_after: int = 3
    min_hits: int = 1

    def __post_init__(self) -> None:
        if not self.min_height_m < self.max_height_m:
            raise ValueError(f"need min_height_m < max_height_m, got {self.min_height_m}, {self.max_height_m}")
        if not 0 <= self.clear_after <= 250:
            raise ValueError(f"clear_after must be in [0, 250], got {self.clear_after}")
        if not 1 <= self.min_hits <= 250:
            raise ValueError(f"min_hits must be in [1, 250], got {self.min_hits}")


def obstacle_points(projected: ProjectedDepth, config: ObstacleConfig) -> NDArray[np.bool_]:
    """(h, w) bool: valid lifted points whose height lies in the obstacle band."""
    h = projected.height
    return projected.valid & (h >= config.min_height_m) & (h <= config.max_height_m)


def disk_kernel(radius_cells: float) -> NDArray[np.uint8]:
    """A (2k+1, 2k+1) uint8 disk, k = ceil(radius): 1 where the offset's length <= radius.

    >>> disk_kernel(1.0).tolist()
    [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
    """
    k = max(0, math.ceil(radius_cells - 1e-9))
    off = np.arange(-k, k + 1)
    d2 = off[:, None] ** 2 + off[None, :] ** 2
    return (d2 <= radius_cells * radius_cells + 1e-9).astype(np.uint8)


class ObstacleMap:
    """Obstacle cells and their dilation by the agent radius, on a growing frame.

    Args:
        frame: the grid frame the layers live on.
        config: height band and clearing.
        agent_radius_m: obstacles are dilated by this many metres for navigability.
    """

    def __init__(self, frame: GridFrame, config: ObstacleConfig, agent_radius_m: float) -> None:
        if not agent_radius_m >= 0.0:
            raise ValueError(f"agent_radius_m must be >= 0, got {agent_radius_m}")
        self.config = config
        self.frame = frame
        self.agent_radius_m = float(agent_radius_m)
        self._radius_cells = agent_radius_m / frame.res
        self._kernel = disk_kernel(self._radius_cells)
        self._k = self._kernel.shape[0] // 2
        self.obstacles: NDArray[np.bool_] = np.zeros(frame.shape, dtype=np.bool_)
        self.inflated: NDArray[np.bool_] = np.zeros(frame.shape, dtype=np.bool_)
        self._seen_through = np.zeros(frame.shape, dtype=np.uint8)  # views through each cell since its last hit
        self._hits = np.zeros(frame.shape, dtype=np.uint8) if config.min_hits > 1 else None  # views that hit it

    @property
    def navigable(self) -> NDArray[np.bool_]:
        """(rows, cols) bool: cells farther than the agent radius from every obstacle cell."""
        return ~self.inflated

    def grow(self, frame: GridFrame, padding: Padding) -> None:
        """Move the layers onto a grown ``frame`` (``padding`` from :meth:`GridFrame.ensure_contains`)."""
        self.obstacles = padding.apply(self.obstacles, False)
        self.inflated = padding.apply(self.inflated, False)
        self._seen_through = padding.apply(self._seen_through, 0)
        if self._hits is not None:
            self._hits = padding.apply(self._hits, 0)
        self.frame = frame

    @property
    def evidence(self) -> NDArray[np.bool_]:
        """(rows, cols) bool: obstacle cells and, with ``min_hits`` > 1, cells hit but not yet obstacles
        (the cells a view through can clear)."""
        if self._hits is None:
            return self.obstacles
        return self.obstacles | (self._hits > 0)

    def near(self, distance_m: float) -> NDArray[np.bool_]:
        """(rows, cols) bool: the non-navigable cells grown by ``distance_m`` metres (a disk)."""
        if distance_m <= 0:
            return self.inflated.copy()
        k = disk_kernel(distance_m / self.frame.res)
        return cv2.dilate(self.inflated.view(np.uint8), k).view(np.bool_)

    def add_points(self, projected: ProjectedDepth, band: NDArray[np.bool_] | None = None) -> Window:
        """Mark the cells of in-band points as obstacles and update the dilation.

        Args:
            projected: lifted depth points (episode frame).
            band: the (h, w) in-band mask :func:`obstacle_points` gives for ``projected`` with this
                map's config, when the caller has it already (computed here otherwise).

        Returns:
            The window of cells whose navigability may have changed (empty if none).
        """
        if band is None:
            band = obstacle_points(projected, self.config)
        xy = np.stack([projected.x[band], projected.y[band]], axis=-1)
        return self.add_cells(self.frame.world_to_cell(xy))

    def add_cells(self, rc: NDArray[np.int64]) -> Window:
        """Mark (N, 2) (row, col) cells as obstacles (cells outside the frame are ignored).

        Returns:
            The window of cells whose navigability may have changed (empty if none).
        """
        rc = rc[self.frame.contains(rc)]
        if rc.shape[0] == 0:
            return Window.none()
        flat = rc[:, 0] * self.frame.cols + rc[:, 1]  # 1-D indexing: several times faster than (rows, cols)
        flat_view(self._seen_through)[flat] = 0
        obstacles = flat_view(self.obstacles)
        if self._hits is not None:  # evidence: a cell counts once per view; obstacles from min_hits views
            flat, first = np.unique(flat, return_index=True)
            rc = rc[first]
            hits = flat_view(self._hits)
            hits[flat] = np.minimum(hits[flat].astype(np.int64) + 1, 250).astype(np.uint8)
            enough = hits[flat] >= self.config.min_hits
            flat, rc = flat[enough], rc[enough]
        new = ~obstacles[flat]
        if not new.any():
            return Window.none()
        rc = rc[new]
        obstacles[flat[new]] = True
        win = Window.around_cells(rc, self._k + 1, self.frame)
        sl = win.slices
        self.inflated[sl] |= cv2.dilate(self.obstacles[sl].view(np.uint8), self._kernel).view(np.bool_)
        return win

    def clear_cells(self, rc: NDArray[np.int64]) -> Window:
        """Count one view through the (N, 2) (row, col) cells ``rc`` (distinct, inside the frame);
        clear the obstacle cells among them seen through ``clear_after`` times since their last hit.

        Call it before :meth:`add_points` with the same view, so that a cell hit in this view keeps
        a count of 0. Returns the window whose navigability may have changed (empty if none).
        """
        n = self.config.clear_after
        if n == 0 or rc.shape[0] == 0:
            return Window.none()
        flat = rc[:, 0] * self.frame.cols + rc[:, 1]
        obstacles = flat_view(self.obstacles)
        hit = obstacles[flat]
        if self._hits is not None:  # a view through a cell not yet an obstacle takes one hit back
            hits = flat_view(self._hits)
            cand = flat[~hit]
            hits[cand] = np.maximum(hits[cand].astype(np.int64) - 1, 0).astype(np.uint8)
        if not hit.any():
            return Window.none()
        flat, rc = flat[hit], rc[hit]
        counts = flat_view(self._seen_through)
        seen = counts[flat] + np.uint8(1)  # at most clear_after <= 250: a count is reset when it clears
        counts[flat] = seen
        gone = seen >= n
        if not gone.any():
            return Window.none()
        rc = rc[gone]
        obstacles[flat[gone]] = False
        counts[flat[gone]] = 0
        if self._hits is not None:
            flat_view(self._hits)[flat[gone]] = 0
        win = Window.around_cells(rc, self._k + 1, self.frame)
        src = win.expanded(self._k + 1, self.frame)  # the obstacles that can reach into ``win``
        grown = cv2.dilate(self.obstacles[src.slices].view(np.uint8), self._kernel).view(np.bool_)
        self.inflated[win.slices] = grown[win.r0 - src.r0: win.r1 - src.r0, win.c0 - src.c0: win.c1 - src.c0]
        return win
