"""The map grid: the single owner of world <-> cell transforms and of the map's extent.

Axis convention (defined here and nowhere else):

* The grid lives in the agent's **episode frame** (x forward at the start, y left, metres).
* It is anchored to a fixed global lattice of square cells of side ``res`` with a corner at the
  episode origin: global cell ``(i, j)`` covers ``y in [i*res, (i+1)*res)`` and
  ``x in [j*res, (j+1)*res)``.
* A :class:`GridFrame` is a window ``rows x cols`` onto that lattice whose cell ``(0, 0)`` is global
  cell ``(row0, col0)``. So, with ``floor`` rounding towards minus infinity::

      row = floor(y / res) - row0        col = floor(x / res) - col0

  Arrays are indexed ``[row, col]``: **rows follow y (left), columns follow x (forward)**. Plot a
  layer with ``imshow(layer, origin="lower")`` to see x to the right and y up.
* Cell centres are at ``x = (col0 + col + 0.5) * res``, ``y = (row0 + row + 0.5) * res``.

Because the origin is an integer cell offset (not a float), growing the map never shifts cell
boundaries: growth pads every layer by whole cells and keeps its content exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def flat_view(layer: NDArray[Any]) -> NDArray[Any]:
    """A 1-D view of a C-contiguous layer (writes reach the layer), for flat-index reads and writes.

    Raises:
        ValueError: the layer is not C-contiguous (a reshape would copy and writes would be lost).
    """
    if not layer.flags.c_contiguous:
        raise ValueError("flat_view needs a C-contiguous layer")
    return layer.reshape(-1)


@dataclass(frozen=True)
class Padding:
    """Whole cells added on each side of a grid when it grows (all >= 0).

    Attributes:
        rows_before: rows added at low y (before row 0).
        rows_after: rows added at high y.
        cols_before: columns added at low x (before column 0).
        cols_after: columns added at high x.
    """

    rows_before: int = 0
    rows_after: int = 0
    cols_before: int = 0
    cols_after: int = 0

    @property
    def is_zero(self) -> bool:
        """True when nothing is added."""
        return not (self.rows_before or self.rows_after or self.cols_before or self.cols_after)

    def apply(self, layer: NDArray[Any], fill: Any = 0) -> NDArray[Any]:
        """Return ``layer`` (shape (rows, cols, ...)) padded with ``fill``; content keeps its cells.

        >>> Padding(1, 0, 0, 2).apply(np.ones((1, 1), dtype=np.int8)).tolist()
        [[0, 0, 0], [1, 0, 0]]
        """
        if self.is_zero:
            return layer
        widths = [(self.rows_before, self.rows_after), (self.cols_before, self.cols_after)]
        widths += [(0, 0)] * (layer.ndim - 2)
        return np.pad(layer, widths, mode="constant", constant_values=fill)


@dataclass(frozen=True)
class GridFrame:
    """A rectangular window of square cells on the episode frame's global cell lattice.

    Attributes:
        res: cell side in metres.
        row0: global row index (along y) of this frame's row 0.
        col0: global column index (along x) of this frame's column 0.
        rows: number of rows (extent along y).
        cols: number of columns (extent along x).

    >>> f = GridFrame.around((0.0, 0.0), half_size_m=1.0, res=0.5)
    >>> f.shape, f.world_to_cell(np.array([0.1, -0.1])).tolist()
    ((4, 4), [1, 2])
    >>> f.cell_to_world(np.array([1, 2])).tolist()
    [0.25, -0.25]
    """

    res: float = 0.05
    row0: int = 0
    col0: int = 0
    rows: int = 1
    cols: int = 1

    def __post_init__(self) -> None:
        if not (self.res > 0.0 and math.isfinite(self.res)):
            raise ValueError(f"cell size must be a positive number of metres, got {self.res}")
        if self.rows <= 0 or self.cols <= 0:
            raise ValueError(f"grid shape must be positive, got {self.rows}x{self.cols}")

    @staticmethod
    def around(center_xy: tuple[float, float], half_size_m: float, res: float = 0.05) -> GridFrame:
        """A square frame covering at least ``center +- half_size_m`` on both axes.

        Args:
            center_xy: (x, y) metres, episode frame.
            half_size_m: half the side of the covered square, metres.
            res: cell side in metres.
        """
        cx, cy = float(center_xy[0]), float(center_xy[1])
        c0 = math.floor((cx - half_size_m) / res)
        c1 = math.ceil((cx + half_size_m) / res) - 1
        r0 = math.floor((cy - half_size_m) / res)
        r1 = math.ceil((cy + half_size_m) / res) - 1
        return GridFrame(res=res, row0=r0, col0=c0, rows=r1 - r0 + 1, cols=c1 - c0 + 1)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of every layer on this frame."""
        return (self.rows, self.cols)

    @property
    def origin_xy(self) -> tuple[float, float]:
        """(x, y) metres of the low corner of cell (0, 0)."""
        return (self.col0 * self.res, self.row0 * self.res)

    @property
    def extent_xy(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) metres covered by the frame (e.g. for ``imshow(extent=...)``)."""
        x0, y0 = self.origin_xy
        return (x0, x0 + self.cols * self.res, y0, y0 + self.rows * self.res)

    def world_to_cell(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Episode-frame points -> the (row, col) of the cells containing them.

        Args:
            xy: (..., 2) metres, (x, y) in the episode frame.

        Returns:
            (..., 2) int64 (row, col); may lie outside the frame (see :meth:`contains`).
        """
        p = np.asarray(xy, dtype=np.float64)
        rc = np.empty(p.shape, dtype=np.int64)
        rc[..., 0] = np.floor(p[..., 1] / self.res).astype(np.int64) - self.row0
        rc[..., 1] = np.floor(p[..., 0] / self.res).astype(np.int64) - self.col0
        return rc

    def world_to_cell_xy(self, x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """:meth:`world_to_cell` of points given as separate coordinate arrays (no (..., 2) stack).

        Args:
            x, y: (...) metres, episode frame (any float dtype; computed in float64).

        Returns:
            (rows, cols), each (...) int64, the same cells :meth:`world_to_cell` gives.
        """
        rows = np.floor(np.asarray(y, dtype=np.float64) / self.res).astype(np.int64) - self.row0
        cols = np.floor(np.asarray(x, dtype=np.float64) / self.res).astype(np.int64) - self.col0
        return rows, cols

    def world_to_grid(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Episode-frame points -> continuous (row, col) coordinates, cell centres at integers.

        This is the coordinate system of OpenCV drawing calls on a layer (pixel centres at
        integers), with the point order swapped: OpenCV wants (col, row).

        Args:
            xy: (..., 2) metres, (x, y) in the episode frame.

        Returns:
            (..., 2) float64 (row, col).
        """
        p = np.asarray(xy, dtype=np.float64)
        g = np.empty(p.shape, dtype=np.float64)
        g[..., 0] = p[..., 1] / self.res - self.row0 - 0.5
        g[..., 1] = p[..., 0] / self.res - self.col0 - 0.5
        return g

    def cell_to_world(self, rc: ArrayLike) -> NDArray[np.float64]:
        """(row, col) cells -> the (x, y) metres of their centres, episode frame.

        Args:
            rc: (..., 2) integer (row, col).

        Returns:
            (..., 2) float64 (x, y).
        """
        c = np.asarray(rc)
        xy = np.empty(c.shape, dtype=np.float64)
        xy[..., 0] = (c[..., 1] + self.col0 + 0.5) * self.res
        xy[..., 1] = (c[..., 0] + self.row0 + 0.5) * self.res
        return xy

    def contains(self, rc: ArrayLike) -> NDArray[np.bool_]:
        """Whether (row, col) cells (shape (..., 2)) lie inside the frame; shape (...)."""
        c = np.asarray(rc)
        return (c[..., 0] >= 0) & (c[..., 0] < self.rows) & (c[..., 1] >= 0) & (c[..., 1] < self.cols)

    def contains_world(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether episode-frame points (shape (..., 2), metres) fall in the frame; shape (...)."""
        return self.contains(self.world_to_cell(xy))

    def cell_centers(self, window: Window | None = None) -> NDArray[np.float64]:
        """(h, w, 2) float64 (x, y) metres of the centres of the cells of ``window`` (default: all)."""
        win = window if window is not None else Window(0, self.rows, 0, self.cols)
        out = np.empty((win.r1 - win.r0, win.c1 - win.c0, 2), dtype=np.float64)
        # The expressions of cell_to_world, per column and per row (the same float64 values).
        out[..., 0] = ((np.arange(win.c0, win.c1, dtype=np.int64) + self.col0 + 0.5) * self.res)[None, :]
        out[..., 1] = ((np.arange(win.r0, win.r1, dtype=np.int64) + self.row0 + 0.5) * self.res)[:, None]
        return out

    def disk(self, center_xy: ArrayLike, radius_m: float) -> tuple[Window, NDArray[np.bool_]]:
        """The cells whose centres lie within ``radius_m`` of a point, clipped to the frame.

        Args:
            center_xy: (2,) (x, y) metres, episode frame.
            radius_m: metres (>= 0).

        Returns:
            (window, mask): ``mask`` is (h, w) bool over ``window`` (empty window if the disk misses
            the frame). ``layer[window.slices] |= mask`` paints it.

        >>> f = GridFrame(res=0.1, rows=30, cols=30)
        >>> win, m = f.disk((1.0, 1.0), 0.1)
        >>> sorted(map(tuple, f.cell_to_world(np.argwhere(m) + [win.r0, win.c0]).round(2).tolist()))
        [(0.95, 0.95), (0.95, 1.05), (1.05, 0.95), (1.05, 1.05)]
        """
        c = np.asarray(center_xy, dtype=np.float64).reshape(2)
        return self.capsule(c, c, radius_m)

    def capsule(self, a_xy: ArrayLike, b_xy: ArrayLike, radius_m: float) -> tuple[Window, NDArray[np.bool_]]:
        """The cells whose centres lie within ``radius_m`` of the segment a-b, clipped to the frame.

        Args:
            a_xy, b_xy: (2,) (x, y) metres, episode frame (equal: a disk).
            radius_m: metres (>= 0). At ``radius_m >= 0.75 * res`` the cells form a 4-connected
                band along the segment (the widest gap, at 45 degrees, is ``res / sqrt(2)``).

        Returns:
            (window, mask) as for :meth:`disk`.

        >>> f = GridFrame(res=0.1, rows=30, cols=30)
        >>> win, m = f.capsule((0.5, 0.5), (1.5, 1.5), 0.075)
        >>> from scipy import ndimage
        >>> int(m.sum()), ndimage.label(m)[1]  # one 4-connected band
        (34, 1)
        """
        a = np.asarray(a_xy, dtype=np.float64).reshape(2)
        b = np.asarray(b_xy, dtype=np.float64).reshape(2)
        r = max(0.0, float(radius_m))
        corners = self.world_to_cell(np.array([np.minimum(a, b) - r, np.maximum(a, b) + r]))
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        win = Window(max(0, int(lo[0])), min(self.rows, int(hi[0]) + 1), max(0, int(lo[1])), min(self.cols, int(hi[1]) + 1))
        if win.empty:
            return Window.none(), np.zeros((0, 0), dtype=np.bool_)
        p = self.cell_centers(win) - a
        ab = b - a
        L2 = float(ab @ ab)
        t = np.clip((p @ ab) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(p.shape[:-1])
        d = p - t[..., None] * ab
        mask = (d[..., 0] ** 2 + d[..., 1] ** 2) <= r * r + 1e-12
        return win, mask

    def disk_mask(self, center_xy: ArrayLike, radius_m: float) -> NDArray[np.bool_]:
        """(rows, cols) bool layer of :meth:`disk` (cells whose centres are within ``radius_m``)."""
        out = np.zeros(self.shape, dtype=np.bool_)
        win, m = self.disk(center_xy, radius_m)
        if not win.empty:
            out[win.slices] = m
        return out

    def window(self, win: Window) -> GridFrame:
        """The sub-frame covering ``win`` (same lattice; its cell (0, 0) is this frame's (win.r0, win.c0))."""
        if win.empty:
            raise ValueError("cannot make a frame of an empty window")
        return GridFrame(res=self.res, row0=self.row0 + win.r0, col0=self.col0 + win.c0,
                         rows=win.r1 - win.r0, cols=win.c1 - win.c0)

    def coarsen(self, layer: NDArray[np.bool_], factor: int) -> tuple[GridFrame, NDArray[np.bool_]]:
        """Block-downsample a bool layer onto the lattice of cells ``factor`` times larger.

        The one coarsening rule of semnav: **a coarse cell is True if ANY of its fine cells is**.
        Coarse cells are aligned to the global lattice (coarse global cell ``i`` covers fine global
        cells ``i * factor ... i * factor + factor - 1``), so every conversion of the coarse layer
        goes through the returned frame's own methods, and the same fine layer always gives the
        same coarse cells whatever the window.

        Why ANY: free space next to frontiers and in doorways is thin; ALL erodes it by up to
        ``factor - 1`` fine cells and cuts reachable places off. ANY can only bridge an obstacle
        band thinner than ``2 * factor - 1`` fine cells; navigable layers are obstacles inflated by
        the agent radius on both sides (>= 0.36 m thick for a 0.18 m robot), so at 0.1 m coarse
        cells nothing leaks. Moves are still checked on the fine layer.

        Args:
            layer: (rows, cols) bool on this frame.
            factor: integer >= 1.

        Returns:
            (coarse frame, (rows', cols') bool layer on it).

        >>> f = GridFrame(res=0.05, row0=-1, col0=0, rows=3, cols=4)
        >>> cf, c = f.coarsen(np.eye(3, 4, dtype=bool), 2)
        >>> (cf.res, cf.row0, cf.col0, cf.shape), c.astype(int).tolist()
        ((0.1, -1, 0, (2, 2)), [[1, 0], [1, 1]])
        """
        a = np.asarray(layer)
        if a.shape != self.shape or a.dtype != np.bool_:
            raise ValueError(f"layer must be a {self.shape} bool array, got {a.dtype} {a.shape}")
        f = int(factor)
        if f < 1:
            raise ValueError(f"factor must be >= 1, got {factor}")
        if f == 1:
            return self, a
        r0, c0 = self.row0 // f, self.col0 // f  # floor: coarse global cell of fine global row0
        r1, c1 = -((-(self.row0 + self.rows)) // f), -((-(self.col0 + self.cols)) // f)
        pad_t, pad_l = self.row0 - r0 * f, self.col0 - c0 * f
        pad_b, pad_r = r1 * f - (self.row0 + self.rows), c1 * f - (self.col0 + self.cols)
        p = np.pad(a, ((pad_t, pad_b), (pad_l, pad_r)))
        h, w = r1 - r0, c1 - c0
        coarse: NDArray[np.bool_] = np.asarray(p.reshape(h, f, w, f).any(axis=(1, 3)))
        return GridFrame(res=self.res * f, row0=r0, col0=c0, rows=h, cols=w), coarse

    def pixel_affine(self) -> NDArray[np.float64]:
        """(3, 3) affine from layer pixel coordinates (col, row; cell centres at integers) to (x, y) metres.

        >>> GridFrame(res=0.5, row0=2, col0=-1, rows=1, cols=1).pixel_affine().tolist()
        [[0.5, 0.0, -0.25], [0.0, 0.5, 1.25], [0.0, 0.0, 1.0]]
        """
        x0, y0 = self.cell_to_world(np.array([0, 0]))
        return np.array([[self.res, 0.0, x0], [0.0, self.res, y0], [0.0, 0.0, 1.0]])

    def to_global(self, rc: NDArray[np.integer[Any]]) -> NDArray[np.int64]:
        """Frame (row, col) (shape (..., 2)) -> global lattice (row, col), independent of growth."""
        return np.asarray(rc, dtype=np.int64) + np.array([self.row0, self.col0], dtype=np.int64)

    def from_global(self, grc: NDArray[np.integer[Any]]) -> NDArray[np.int64]:
        """Global lattice (row, col) (shape (..., 2)) -> this frame's (row, col)."""
        return np.asarray(grc, dtype=np.int64) - np.array([self.row0, self.col0], dtype=np.int64)

    def ensure_contains(
        self, points_xy: ArrayLike, margin_m: float, chunk_m: float = 4.0
    ) -> tuple[GridFrame, Padding]:
        """Grow the frame so that every point +- ``margin_m`` lies inside it.

        A side that is too short grows by a whole number of chunks (``chunk_m``, rounded up to
        cells), so growth is rare. Content is never dropped: the frame only grows.

        Args:
            points_xy: (N, 2) or (2,) metres, episode frame.
            margin_m: clearance in metres required around every point.
            chunk_m: growth quantum in metres.

        Returns:
            The (possibly identical) new frame and the padding to apply to every layer
            (``Padding.apply``) to move it from this frame to the new one.
        """
        p = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        if p.size == 0:
            return self, Padding()
        lo = self.world_to_cell(p.min(axis=0) - margin_m)
        hi = self.world_to_cell(p.max(axis=0) + margin_m)
        chunk = max(1, math.ceil(chunk_m / self.res))

        def grow(deficit: int) -> int:
            return 0 if deficit <= 0 else chunk * math.ceil(deficit / chunk)

        pad = Padding(
            rows_before=grow(int(-lo[0])),
            rows_after=grow(int(hi[0] - (self.rows - 1))),
            cols_before=grow(int(-lo[1])),
            cols_after=grow(int(hi[1] - (self.cols - 1))),
        )
        if pad.is_zero:
            return self, pad
        new = GridFrame(
            res=self.res,
            row0=self.row0 - pad.rows_before,
            col0=self.col0 - pad.cols_before,
            rows=self.rows + pad.rows_before + pad.rows_after,
            cols=self.cols + pad.cols_before + pad.cols_after,
        )
        return new, pad


@dataclass(frozen=True)
class Window:
    """A rectangular sub-window of a frame: rows ``r0:r1`` and columns ``c0:c1`` (half-open).

    Used to confine per-step work to the cells a view can touch.
    """

    r0: int
    r1: int
    c0: int
    c1: int

    @property
    def slices(self) -> tuple[slice, slice]:
        """``(slice(r0, r1), slice(c0, c1))`` for indexing a layer."""
        return (slice(self.r0, self.r1), slice(self.c0, self.c1))

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the window (0 when empty)."""
        return (max(0, self.r1 - self.r0), max(0, self.c1 - self.c0))

    @property
    def empty(self) -> bool:
        """True when the window covers no cell."""
        return self.r1 <= self.r0 or self.c1 <= self.c0

    def expanded(self, cells: int, frame: GridFrame) -> Window:
        """This window grown by ``cells`` on every side, clipped to ``frame``."""
        return Window(
            max(0, self.r0 - cells),
            min(frame.rows, self.r1 + cells),
            max(0, self.c0 - cells),
            min(frame.cols, self.c1 + cells),
        )

    def union(self, other: Window) -> Window:
        """The bounding window of both (an empty window is ignored)."""
        if self.empty:
            return other
        if other.empty:
            return self
        return Window(min(self.r0, other.r0), max(self.r1, other.r1), min(self.c0, other.c0), max(self.c1, other.c1))

    @staticmethod
    def none() -> Window:
        """The empty window."""
        return Window(0, 0, 0, 0)

    @staticmethod
    def around_cells(rc: NDArray[np.integer[Any]], cells: int, frame: GridFrame) -> Window:
        """Bounding window of (N, 2) (row, col) cells grown by ``cells``, clipped to ``frame``."""
        if rc.shape[0] == 0:
            return Window.none()
        return Window(
            int(rc[:, 0].min()), int(rc[:, 0].max()) + 1, int(rc[:, 1].min()), int(rc[:, 1].max()) + 1
        ).expanded(cells, frame)
