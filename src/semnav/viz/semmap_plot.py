"""Top-down check of a semantic-map floor: the map's channels beside the house built from it.

Both panels are drawn in the simulator's world frame (x right, y up, metres; see :mod:`semnav.datasets.semmap`
for how habitat's frame and the map's rows and columns map into it), with the same limits, so a wall, an
object or an episode start sits at the same place in both:

* left, the map: channel 0 as stored (speckled, mid grey) and what its closing adds (light grey), the
  object channels by category (targets in :data:`~semnav.viz.house_plot.TARGET_COLOURS`, others brown), the
  cells made walls (dark) and the free band between (white); the cells of the closed channel 0 (where the
  navigation mesh's smaller agent stood) that our robot may not stand on are orange: the difference the
  clearance rule (``SemMapConfig.snap_radius``) bridges for the episode starts;
* right, the built world (:func:`~semnav.viz.house_plot.plot_house_topdown`: walls, object boxes with a
  tick towards their front) under our simulator's navigable cells (green), with the agreement (IoU)
  against the closed channel 0 in the title.

Episode starts, when given, are arrows (heading) on both panels, coloured by target; a start off our
navigable cells is an orange cross with a line to the cell it snaps to (within the snap radius, when
given), else a red cross (refused), and the right panel's title counts them. Matplotlib's object API with the Agg canvas (no pyplot state, no window).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from numpy.typing import NDArray

from semnav.datasets.semmap.build import Agreement, FloorBuild
from semnav.datasets.semmap.maps import (
    CELL_M,
    CHANNEL_CATEGORY,
    N_CHANNELS,
    SEMEXP_GOALS,
    SEMEXP_OTHERS,
    FloorMap,
)
from semnav.sim.occupancy import OccupancyGrid
from semnav.viz.house_plot import TARGET_COLOURS, plot_house_topdown

StartPose = tuple[float, float, float, str]
"""An episode start to draw: world x, y (metres), yaw (radians, CCW from +x) and our target category."""

_NAV_RAW = (0.62, 0.62, 0.62)
_NAV_CLOSED = (0.86, 0.86, 0.86)
_SOLID = (0.20, 0.20, 0.20)
_EMPTY = (1.0, 1.0, 1.0)
_OTHER = (0.55, 0.45, 0.35)
_LOST = (1.0, 0.55, 0.1)


def _rgb(hex_colour: str) -> tuple[float, float, float]:
    h = hex_colour.lstrip("#")
    return int(h[0:2], 16) / 255.0, int(h[2:4], 16) / 255.0, int(h[4:6], 16) / 255.0


def map_image(fm: FloorMap, build: FloorBuild, ours: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """(H, W, 3) RGB in [0, 1] of the map's channels, row 0 the lowest y (draw with ``origin="lower"``);
    ``ours``: (H, W) bool, our navigability at each map cell: the closed channel 0's cells off it are orange."""
    h, w = fm.shape
    img = np.empty((h, w, 3))
    img[:] = _EMPTY
    img[build.solid] = _SOLID
    img[build.navigable] = _NAV_CLOSED
    img[fm.sem_map[0]] = _NAV_RAW
    if ours is not None:
        img[build.navigable & ~ours] = _LOST
    for ch in range(1, N_CHANNELS):
        cat = CHANNEL_CATEGORY[ch]
        img[fm.sem_map[ch]] = _rgb(TARGET_COLOURS[cat]) if cat in TARGET_COLOURS else _OTHER
    return img


def _extent(fm: FloorMap) -> tuple[float, float, float, float]:
    ox, oy = fm.origin
    h, w = fm.shape
    return ox, ox + w * CELL_M, oy, oy + h * CELL_M


def _nearest_navigable(grid: OccupancyGrid, x: float, y: float, radius: float) -> NDArray[np.float64] | None:
    """The nearest navigable cell centre of ``grid`` within ``radius`` metres of (x, y), or None."""
    cell = grid.to_cell(np.array([x, y]))
    k = int(np.ceil(radius / grid.resolution)) + 1
    r0, c0 = max(int(cell[0]) - k, 0), max(int(cell[1]) - k, 0)
    cells = np.argwhere(grid.navigable[r0: int(cell[0]) + k + 1, c0: int(cell[1]) + k + 1]) + np.array([r0, c0])
    if len(cells) == 0:
        return None
    centres = grid.to_world(cells)
    d = np.hypot(centres[:, 0] - x, centres[:, 1] - y)
    i = int(np.argmin(d))
    return centres[i] if d[i] <= radius + 1e-9 else None


def _starts(ax: Axes, starts: Sequence[StartPose], grid: OccupancyGrid | None,
            snap_radius: float | None = None) -> tuple[int, int, int]:
    """Draw the starts; (on our cells, snapped, refused) counts (all on our cells without a grid)."""
    counts = [0, 0, 0]
    for x, y, yaw, cat in starts:
        ok = grid is None or bool(grid.is_navigable(np.array([x, y])))
        colour = TARGET_COLOURS.get(cat, "#000000")
        if ok:
            counts[0] += 1
            ax.arrow(x, y, 0.35 * np.cos(yaw), 0.35 * np.sin(yaw), width=0.04, head_width=0.16, head_length=0.14,
                     length_includes_head=True, fc=colour, ec="white", lw=0.5, zorder=9)
            continue
        near = _nearest_navigable(grid, x, y, snap_radius) if grid is not None and snap_radius else None
        if near is not None:
            counts[1] += 1
            ax.plot([x, near[0]], [y, near[1]], color=_LOST, lw=1.5, zorder=9)
            ax.plot([x], [y], marker="x", color=_LOST, ms=7, mew=2, zorder=9)
        else:
            counts[2] += 1
            ax.plot([x], [y], marker="x", color="#d62728", ms=7, mew=2, zorder=9)
    return counts[0], counts[1], counts[2]


def plot_semmap_floor(fm: FloorMap, build: FloorBuild, grid: OccupancyGrid, agreement: Agreement | None = None,
                      starts: Sequence[StartPose] = (), snap_radius: float | None = None) -> Figure:
    """The two-panel figure of one floor (see the module docstring).

    Args:
        fm: the floor's map.
        build: the house built from it (:func:`semnav.datasets.semmap.build.build_floor`).
        grid: our occupancy grid of ``build.house`` (its navigable cells are drawn).
        agreement: the navigable agreement to print in the title (None: not printed).
        starts: episode starts to draw (world frame).
        snap_radius: metres a start off our cells may move (``SemMapConfig.snap_radius``; None: not drawn).

    Returns:
        The figure (Agg canvas attached): ``fig.savefig(path)``.
    """
    x0, x1, y0, y1 = _extent(fm)
    bx0, by0, bx1, by1 = build.house.bounds()
    x0, x1, y0, y1 = min(x0, bx0), max(x1, bx1), min(y0, by0), max(y1, by1)
    side = max(4.0, 0.5 * (x1 - x0))
    fig = Figure(figsize=(2 * side + 2.0, max(3.5, 0.5 * (y1 - y0)) + 1.6), dpi=110)
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, sharex=True, sharey=True)
    h, w = fm.shape
    rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    ours = grid.is_navigable(fm.cell_centres(np.stack([rr, cc], axis=-1)))
    left.imshow(map_image(fm, build, ours), origin="lower", extent=_extent(fm), interpolation="nearest", zorder=1)
    _starts(left, starts, None)
    present = [ch for ch in range(1, N_CHANNELS) if fm.sem_map[ch].any()]
    names = SEMEXP_GOALS + SEMEXP_OTHERS
    handles = [Patch(fc=_NAV_RAW, label="channel 0"), Patch(fc=_NAV_CLOSED, label="closing adds"),
               Patch(fc=_EMPTY, ec="#999999", label="free, not navigable"), Patch(fc=_SOLID, label="walls"),
               Patch(fc=_LOST, label="channel 0 our robot may not stand on")]
    handles += [Patch(fc=_rgb(TARGET_COLOURS[CHANNEL_CATEGORY[ch]]) if CHANNEL_CATEGORY[ch] in TARGET_COLOURS else _OTHER,
                      label=f"{ch}: {names[ch - 1]}") for ch in present]
    left.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=4, fontsize=7, frameon=False)
    left.set_title(f"{fm.scene} floor {fm.floor}: the map ({fm.shape[0]} x {fm.shape[1]} cells of 5 cm, "
                   f"floor_height {fm.floor_height:.2f} m)", fontsize=9)
    plot_house_topdown(build.house, ax=right, labels=True)
    gx, gy = grid.origin
    gh, gw = grid.shape
    overlay = np.zeros((gh, gw, 4))
    overlay[grid.navigable] = (0.1, 0.7, 0.2, 0.35)
    right.imshow(overlay, origin="lower", extent=(gx, gx + gw * grid.resolution, gy, gy + gh * grid.resolution),
                 interpolation="nearest", zorder=8)
    kept, snapped, refused = _starts(right, starts, grid, snap_radius)
    house = build.house
    title = f"built: {len(house.walls)} wall boxes, {len(house.objects)} objects; green: our navigable cells"
    if starts and snap_radius is not None:
        title += f"\nstarts: {kept} on our cells, {snapped} snapped (<= {snap_radius:.2f} m), {refused} refused"
    if agreement is not None:
        title += f"\nIoU with the closed channel 0: {agreement.iou:.3f} (precision {agreement.precision:.3f}, " \
                 f"recall {agreement.recall:.3f})"
    right.set_title(title, fontsize=9)
    for ax in (left, right):
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m) = habitat z")
    left.set_ylabel("y (m) = habitat x")
    return fig


def save_semmap_floor(path: str | Path, fm: FloorMap, build: FloorBuild, grid: OccupancyGrid,
                      agreement: Agreement | None = None, starts: Sequence[StartPose] = (), dpi: int = 110,
                      snap_radius: float | None = None) -> Path:
    """Write :func:`plot_semmap_floor` to a PNG at ``path`` (folders are created); return the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plot_semmap_floor(fm, build, grid, agreement, starts, snap_radius)
    fig.savefig(out, dpi=dpi, bbox_inches="tight")
    return out


__all__ = ["StartPose", "map_image", "plot_semmap_floor", "save_semmap_floor"]
