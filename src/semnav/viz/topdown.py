"""Fast top-down frames of an episode: a static house image (matplotlib, drawn once) + cv2 overlays.

:class:`TopDownCanvas` draws a house once with :func:`~semnav.viz.house_plot.plot_house_topdown`
into an RGB image and owns the world -> pixel transform. :class:`EpisodeTopDown` adds, once per
episode, the success region (green) and the target instances (red outlines), and then draws each
frame into a copy: the agent's map when its step record has a snapshot (unexplored area dimmed, value map as a
heat layer where the confidence is positive, obstacles), the planned path, the frontiers coloured
by P_S (red 0 -> green 1) with the chosen one ringed, the goal point, the trajectory so far and the
agent's pose.

Frames: the world frame is the simulator's (x right, y up, metres). The agent's step record is in its
episode frame (x forward, y left from the start); ``world = start + R(start_yaw) @ (x, y)``.
Image pixels: u = column (right), v = row (down), pixel centres at integers (OpenCV's convention).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from semnav.datatypes import MapLayers, StepRecord
from semnav.sim.geodesic import GoalField
from semnav.sim.house import House
from semnav.viz.text import draw_label

Affine = NDArray[np.float64]
"""A (3, 3) homogeneous 2-D affine transform."""


@lru_cache(maxsize=4)
def colormap_lut(name: str) -> NDArray[np.uint8]:
    """(256, 3) uint8 RGB lookup table of a matplotlib colormap."""
    import matplotlib

    cmap = matplotlib.colormaps[name]
    return (np.asarray(cmap(np.linspace(0.0, 1.0, 256)))[:, :3] * 255.0 + 0.5).astype(np.uint8)


def probability_colour(p: float) -> tuple[int, int, int]:
    """RGB colour of a probability in [0, 1] on the red-yellow-green scale (nan: grey)."""
    if not math.isfinite(p):
        return (128, 128, 128)
    c = colormap_lut("RdYlGn")[int(round(min(1.0, max(0.0, p)) * 255))]
    return (int(c[0]), int(c[1]), int(c[2]))


def probability_colours(p: ArrayLike) -> NDArray[np.uint8]:
    """(N, 3) uint8 :func:`probability_colour` of (N,) probabilities, at once."""
    q = np.asarray(p, dtype=np.float64).reshape(-1)
    finite = np.isfinite(q)
    out = np.full((len(q), 3), 128, np.uint8)
    out[finite] = colormap_lut("RdYlGn")[np.rint(np.clip(q[finite], 0.0, 1.0) * 255).astype(np.intp)]
    return out


def episode_to_world_affine(start_xy: tuple[float, float], start_yaw: float) -> Affine:
    """(3, 3) affine taking episode-frame (x, y) metres to world (x, y) metres."""
    c, s = math.cos(start_yaw), math.sin(start_yaw)
    return np.array([[c, -s, start_xy[0]], [s, c, start_xy[1]], [0.0, 0.0, 1.0]])


def apply_affine(m: Affine, xy: ArrayLike) -> NDArray[np.float64]:
    """Apply a (3, 3) affine to (..., 2) points."""
    p = np.asarray(xy, dtype=np.float64)
    return p @ m[:2, :2].T + m[:2, 2]


def layer_affine(cell_to_world: Any) -> Affine:
    """(3, 3) affine from layer pixel coordinates (col, row; centres at integers) to (x, y).

    Args:
        cell_to_world: a function (..., 2) int (row, col) -> (..., 2) (x, y) metres of the cell
            centres, such as :meth:`semnav.mapping.grid.GridFrame.cell_to_world` (any affine one).
    """
    p00, p01, p10 = (np.asarray(cell_to_world(np.array(rc)), dtype=np.float64) for rc in ([0, 0], [0, 1], [1, 0]))
    m = np.eye(3)
    m[:2, 0] = p01 - p00  # d(x, y) / d col
    m[:2, 1] = p10 - p00  # d(x, y) / d row
    m[:2, 2] = p00
    return m


class TopDownCanvas:
    """A house drawn once from above, with the world -> pixel transform.

    Args:
        house: the house (world frame, metres).
        px_per_m: image scale, pixels per metre.
        labels: write room types and object categories.
        margin_m: metres around the house bounds.

    Attributes:
        image: (H, W, 3) uint8 RGB background.
        bounds: (x0, y0, x1, y1) world metres covered by the image.
    """

    def __init__(self, house: House, px_per_m: float = 40.0, labels: bool = True, margin_m: float = 0.3) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from semnav.viz.house_plot import plot_house_topdown

        x0, y0, x1, y1 = house.bounds(margin=margin_m)
        self.bounds = (x0, y0, x1, y1)
        w = max(16, int(round((x1 - x0) * px_per_m)))
        h = max(16, int(round((y1 - y0) * px_per_m)))
        dpi = 100.0
        fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        plot_house_topdown(house, ax=ax, labels=labels)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("auto")
        ax.set_axis_off()
        ax.set_title("")
        canvas.draw()
        self.image: NDArray[np.uint8] = np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
        hh, ww = self.image.shape[:2]
        sx, sy = ww / (x1 - x0), hh / (y1 - y0)
        # pixel centre (u, v) <-> world (x0 + (u + 0.5) / sx, y1 - (v + 0.5) / sy)
        self.world_to_px_affine: Affine = np.array([[sx, 0.0, -x0 * sx - 0.5], [0.0, -sy, y1 * sy - 0.5], [0.0, 0.0, 1.0]])
        self.px_per_m = 0.5 * (sx + sy)

    @staticmethod
    def fit(house: House, max_height: int, max_width: int, labels: bool = True, margin_m: float = 0.3) -> TopDownCanvas:
        """A canvas as large as fits in ``max_height x max_width`` pixels."""
        x0, y0, x1, y1 = house.bounds(margin=margin_m)
        ppm = min(max_height / (y1 - y0), max_width / (x1 - x0))
        return TopDownCanvas(house, px_per_m=ppm, labels=labels, margin_m=margin_m)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) pixels."""
        return (int(self.image.shape[0]), int(self.image.shape[1]))

    def world_to_px(self, xy: ArrayLike) -> NDArray[np.float64]:
        """World (..., 2) metres -> (..., 2) float pixel coordinates (u, v)."""
        return apply_affine(self.world_to_px_affine, xy)

    def warp(self, layer: NDArray[Any], layer_to_world: Affine, nearest: bool = True) -> NDArray[Any]:
        """Resample a 2-D (or (R, C, k)) layer into canvas pixels; outside the layer reads 0.

        Args:
            layer: (R, C) or (R, C, k) array (bool is converted to uint8).
            layer_to_world: (3, 3) affine from layer (col, row) to world (x, y), see :func:`layer_affine`.
            nearest: nearest-neighbour (masks) instead of bilinear (values).
        """
        src = layer.astype(np.uint8) if layer.dtype == np.bool_ else layer
        if src.dtype == np.float64:
            src = src.astype(np.float32)
        m = (self.world_to_px_affine @ layer_to_world)[:2]
        h, w = self.shape
        return cv2.warpAffine(src, m, (w, h), flags=cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def _blend(img: NDArray[np.uint8], mask: NDArray[np.bool_], colour: Sequence[int], alpha: float) -> None:
    """In place: ``img[mask] = (1 - alpha) * img[mask] + alpha * colour`` (RGB, alpha in [0, 1])."""
    if not mask.any():
        return
    px = img[mask].astype(np.float32)
    img[mask] = np.clip(px * (1.0 - alpha) + np.asarray(colour, dtype=np.float32) * alpha, 0, 255).astype(np.uint8)


class EpisodeTopDown:
    """Per-episode top-down frames on a :class:`TopDownCanvas` (see the module docstring).

    Args:
        canvas: the house canvas.
        house: the house (for the target instances).
        category: the target category.
        start_xy: episode start (x, y), world metres.
        start_yaw: episode start heading, world radians.
        goal: the simulator's goal field (success region); None to omit it.
    """

    def __init__(self, canvas: TopDownCanvas, house: House, category: str, start_xy: tuple[float, float],
                 start_yaw: float, goal: GoalField | None = None) -> None:
        self.canvas = canvas
        self.ep_to_world = episode_to_world_affine(start_xy, start_yaw)
        base = canvas.image.copy()
        if goal is not None:
            g = goal.grid
            cell_to_world = np.array([[g.resolution, 0.0, g.origin[0] + 0.5 * g.resolution],
                                      [0.0, g.resolution, g.origin[1] + 0.5 * g.resolution], [0.0, 0.0, 1.0]])
            region = canvas.warp(goal.success, cell_to_world).astype(bool)
            _blend(base, region, (40, 200, 60), 0.45)
        lw = max(1, int(round(canvas.px_per_m / 20)))
        for ob in house.targets(category):
            pts = np.round(canvas.world_to_px(ob.footprint())).astype(np.int32)
            cv2.polylines(base, [pts], True, (220, 0, 0), lw + 1, cv2.LINE_AA)
        self.base = base
        self.line_width = lw

    def episode_to_px(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Episode-frame (..., 2) metres -> canvas pixels (u, v)."""
        return self.canvas.world_to_px(apply_affine(self.ep_to_world, xy))

    def _draw_map(self, img: NDArray[np.uint8], amap: MapLayers) -> None:
        m = self.ep_to_world @ amap.frame.pixel_affine()
        explored = amap.explored
        if explored is not None:
            seen = self.canvas.warp(np.asarray(explored), m).astype(bool)
            dark = ~seen
            img[dark] = (img[dark].astype(np.uint16) * 3 // 5).astype(np.uint8)
        value, conf = amap.value, amap.confidence
        if value is not None and conf is not None:
            v = self.canvas.warp(np.asarray(value, dtype=np.float32), m, nearest=True)
            c = self.canvas.warp(np.asarray(conf, dtype=np.float32), m, nearest=True)
            scored = c > 0
            if scored.any():
                lut = colormap_lut("inferno")
                colours = lut[np.clip(np.round(v[scored] * 255), 0, 255).astype(np.int64)].astype(np.float32)
                a = 0.25 + 0.35 * np.clip(c[scored], 0.0, 1.0)[:, None]
                img[scored] = np.clip(img[scored].astype(np.float32) * (1.0 - a) + colours * a, 0, 255).astype(np.uint8)
        obstacles = amap.obstacles
        if obstacles is not None:
            ob = self.canvas.warp(np.asarray(obstacles), m).astype(bool)
            _blend(img, ob, (60, 20, 20), 0.55)

    def frame(self, trajectory: ArrayLike, record: StepRecord | None = None) -> NDArray[np.uint8]:
        """One (H, W, 3) uint8 RGB frame.

        Args:
            trajectory: (N, 2) or (N, 3) world poses so far (x, y[, yaw]); the last is the agent.
            record: the agent's step record (its map snapshot, path, frontiers, chosen frontier,
                goal point and mode are drawn; episode frame), or None.
        """
        img = self.base.copy()
        lw = self.line_width
        rec = record
        if rec is not None and rec.map is not None:
            self._draw_map(img, rec.map)
        path = rec.path if rec is not None else ()
        if len(path) >= 2:
            pts = np.round(self.episode_to_px(np.asarray(path, dtype=np.float64)[:, :2])).astype(np.int32)
            cv2.polylines(img, [pts], False, (0, 190, 230), lw, cv2.LINE_AA)
        chosen = rec.chosen_frontier if rec is not None else None
        r = max(3, int(round(self.canvas.px_per_m * 0.15)))
        for f in rec.frontiers if rec is not None else ():
            u, v = np.round(self.episode_to_px(np.asarray(f.waypoint, dtype=np.float64)[:2])).astype(int)
            col = probability_colour(float(f.p))
            cv2.circle(img, (int(u), int(v)), r, col, -1, cv2.LINE_AA)
            cv2.circle(img, (int(u), int(v)), r, (0, 0, 0), 1, cv2.LINE_AA)
            if chosen is not None and f.id == chosen:
                cv2.circle(img, (int(u), int(v)), r + 4, (255, 255, 255), 2, cv2.LINE_AA)
                cv2.circle(img, (int(u), int(v)), r + 6, (0, 0, 0), 1, cv2.LINE_AA)
        gp = rec.goal_point if rec is not None else None
        if gp is not None:
            u, v = np.round(self.episode_to_px(np.asarray(gp, dtype=np.float64)[:2])).astype(int)
            cv2.drawMarker(img, (int(u), int(v)), (230, 0, 230), cv2.MARKER_TILTED_CROSS, 3 * r, lw + 1, cv2.LINE_AA)
        t = np.asarray(trajectory, dtype=np.float64)
        if t.ndim == 2 and len(t):
            pts = np.round(self.canvas.world_to_px(t[:, :2])).astype(np.int32)
            if len(pts) >= 2:
                cv2.polylines(img, [pts], False, (20, 60, 220), lw + 1, cv2.LINE_AA)
            cv2.circle(img, tuple(int(a) for a in pts[0]), r, (20, 60, 220), -1, cv2.LINE_AA)
            if t.shape[1] >= 3:
                self._draw_agent(img, t[-1])
        mode = str(rec.mode) if rec is not None else None
        if mode:
            draw_label(img, mode, (6, img.shape[0] - 8), 0.5)
        return img

    def _draw_agent(self, img: NDArray[np.uint8], pose: NDArray[np.float64]) -> None:
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        s = 0.3
        tri = np.array([[x + s * math.cos(yaw), y + s * math.sin(yaw)],
                        [x + 0.6 * s * math.cos(yaw + 2.4), y + 0.6 * s * math.sin(yaw + 2.4)],
                        [x + 0.6 * s * math.cos(yaw - 2.4), y + 0.6 * s * math.sin(yaw - 2.4)]])
        pts = np.round(self.canvas.world_to_px(tri)).astype(np.int32)
        cv2.fillPoly(img, [pts], (255, 200, 0), cv2.LINE_AA)
        cv2.polylines(img, [pts], True, (0, 0, 0), 1, cv2.LINE_AA)


__all__ = ["EpisodeTopDown", "TopDownCanvas", "apply_affine", "colormap_lut", "episode_to_world_affine",
           "layer_affine", "probability_colour", "probability_colours"]
