"""What the current view reveals: the visible wedge of floor cells.

Per-column visibility: every sampled image column looks along one bearing. Along it, the view
reaches

* the nearest in-band **obstacle** point of the column, plus ``obstacle_margin_m`` (so the cell
  holding the obstacle's surface counts as seen), if the column has one; otherwise
* the farthest **valid** point of the column (floor or anything else seen), with no margin.

Invalid readings (0, at or beyond max range, NaN/inf) reveal nothing: a column with no valid
pixel reaches 0 m, so looking into a void or past ``max_depth`` never creates free space there,
and floor seen up to 4.8 m of a long corridor marks the floor up to 4.8 m only. The wedge is the
polygon through the camera position and the end point of every column, rasterised with
``cv2.fillPoly`` inside its bounding window only. Ranges are horizontal distances in the floor
plane (a point at Z-depth 5 m near the image edge is ~6.5 m away).

This is conservative about occlusion: the floor behind a table (in the obstacle band) is not
revealed even though the wall above it may be visible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Pose2D
from semnav.mapping.grid import GridFrame, Window
from semnav.mapping.projection import ProjectedDepth

_SHIFT = 4  # fillPoly sub-cell precision: 1/16 cell


@dataclass(frozen=True)
class ExploredConfig:
    """Visibility options.

    Attributes:
        obstacle_margin_m: how far past the nearest obstacle point a column's view reaches,
            metres (one 5 cm cell by default).
        mark_footprint: mark the cells under the agent (centres within the agent radius) as
            explored: the agent stands there, so they are known.
    """

    obstacle_margin_m: float = 0.05
    mark_footprint: bool = True

    def __post_init__(self) -> None:
        if self.obstacle_margin_m < 0.0:
            raise ValueError(f"obstacle_margin_m must be >= 0, got {self.obstacle_margin_m}")


@dataclass(frozen=True, eq=False)
class ViewWedge:
    """The floor cells one view sees, as a window and a mask inside it.

    Attributes:
        window: where the mask sits on the frame.
        mask: (window rows, window cols) bool, True for visible cells.
        pose: the agent (camera) pose of the view, episode frame.
        frame: the frame ``window`` refers to.
    """

    window: Window
    mask: NDArray[np.bool_]
    pose: Pose2D
    frame: GridFrame

    @property
    def empty(self) -> bool:
        """True when the view saw no cell."""
        return self.window.empty

    def on(self, frame: GridFrame) -> ViewWedge:
        """The same cells on ``frame``, a frame this one grew into (same cell size, same lattice).

        Frames only grow (:meth:`GridFrame.ensure_contains`), so a view computed steps ago (a score
        that arrives late) still names the same cells: its window is shifted by the frames' offset.

        Raises:
            ValueError: ``frame`` has another cell size, or does not contain the window.
        """
        if frame == self.frame:
            return self
        if frame.res != self.frame.res:
            raise ValueError(f"the view was computed on {self.frame.res} m cells, the frame has {frame.res} m cells")
        dr, dc = self.frame.row0 - frame.row0, self.frame.col0 - frame.col0
        w = self.window
        moved = Window(w.r0 + dr, w.r1 + dr, w.c0 + dc, w.c1 + dc)
        if not w.empty and (moved.r0 < 0 or moved.c0 < 0 or moved.r1 > frame.rows or moved.c1 > frame.cols):
            raise ValueError("the frame does not contain the view (frames only grow: is it another episode's?)")
        return ViewWedge(moved, self.mask, self.pose, frame)

    def full_mask(self) -> NDArray[np.bool_]:
        """(rows, cols) bool visibility on the whole frame (allocates; for tests and plots)."""
        out = np.zeros(self.frame.shape, dtype=np.bool_)
        if not self.empty:
            out[self.window.slices] = self.mask
        return out


def column_ranges(
    projected: ProjectedDepth, obstacle_mask: NDArray[np.bool_], obstacle_margin_m: float
) -> NDArray[np.float32]:
    """(w,) float32 horizontal reach in metres of every sampled column, or of every bearing bin of a
    tilted camera (:attr:`ProjectedDepth.column`; rule in module docstring).

    Args:
        projected: lifted depth points.
        obstacle_mask: (h, w) bool, in-band obstacle points.
        obstacle_margin_m: metres added past an obstacle.
    """
    r = projected.range_m
    col = projected.column
    if col is not None:  # a tilted camera: points binned by bearing
        n = projected.bearing.size
        r_obs = np.full(n, np.inf, dtype=np.float32)
        np.minimum.at(r_obs, col[obstacle_mask], r[obstacle_mask])
        r_valid = np.zeros(n, dtype=np.float32)
        np.maximum.at(r_valid, col[projected.valid], r[projected.valid])
    else:
        r_obs = np.where(obstacle_mask, r, np.float32(np.inf)).min(axis=0)
        r_valid = np.where(projected.valid, r, np.float32(0.0)).max(axis=0)
    return np.where(np.isfinite(r_obs), r_obs + np.float32(obstacle_margin_m), r_valid).astype(np.float32)


def _fill_polygon(frame: GridFrame, xy: NDArray[np.float64]) -> tuple[Window, NDArray[np.bool_]]:
    """Rasterise a simple polygon (N, 2) metres, episode frame, into a window mask."""
    g = frame.world_to_grid(xy)  # (N, 2) (row, col), centres at integers
    r0 = max(0, math.floor(g[:, 0].min()))
    r1 = min(frame.rows, math.ceil(g[:, 0].max()) + 1)
    c0 = max(0, math.floor(g[:, 1].min()))
    c1 = min(frame.cols, math.ceil(g[:, 1].max()) + 1)
    win = Window(r0, r1, c0, c1)
    if win.empty:
        return Window.none(), np.zeros((0, 0), dtype=np.bool_)
    pts = np.empty((xy.shape[0], 2), dtype=np.int32)
    pts[:, 0] = np.rint((g[:, 1] - c0) * (1 << _SHIFT))
    pts[:, 1] = np.rint((g[:, 0] - r0) * (1 << _SHIFT))
    img = np.zeros(win.shape, dtype=np.uint8)
    cv2.fillPoly(img, [pts], 1, lineType=cv2.LINE_8, shift=_SHIFT)
    return win, img.view(np.bool_)


def visible_wedge(
    frame: GridFrame, pose: Pose2D, bearings: NDArray[np.float64], ranges: NDArray[np.float32]
) -> ViewWedge:
    """Rasterise the visible polygon of one view.

    Args:
        frame: the grid frame.
        pose: camera pose (episode frame); the polygon's apex is at its position.
        bearings: (w,) radians per column relative to the heading, left positive, monotonic.
        ranges: (w,) metres per column (0 = the column sees nothing).

    Returns:
        The wedge (empty when every range is 0).
    """
    if ranges.size == 0 or not float(ranges.max()) > 0.0:
        return ViewWedge(Window.none(), np.zeros((0, 0), dtype=np.bool_), pose, frame)
    ang = pose.yaw + bearings
    r = ranges.astype(np.float64)
    xy = np.empty((r.size + 1, 2), dtype=np.float64)
    xy[0] = (pose.x, pose.y)
    xy[1:, 0] = pose.x + r * np.cos(ang)
    xy[1:, 1] = pose.y + r * np.sin(ang)
    win, mask = _fill_polygon(frame, xy)
    return ViewWedge(win, mask, pose, frame)


def footprint(frame: GridFrame, pose: Pose2D, radius_m: float) -> tuple[Window, NDArray[np.bool_]]:
    """Cells whose centres lie within ``radius_m`` of the agent position (window + local mask)."""
    rc = frame.world_to_cell(pose.xy)
    k = math.ceil(radius_m / frame.res) + 1
    win = Window(int(rc[0]) - k, int(rc[0]) + k + 1, int(rc[1]) - k, int(rc[1]) + k + 1)
    win = Window(max(0, win.r0), min(frame.rows, win.r1), max(0, win.c0), min(frame.cols, win.c1))
    if win.empty:
        return win, np.zeros((0, 0), dtype=np.bool_)
    centres = frame.cell_centers(win)
    d2 = (centres[..., 0] - pose.x) ** 2 + (centres[..., 1] - pose.y) ** 2
    return win, d2 <= radius_m * radius_m
