"""The agent's map of one episode: every layer, built from depth and pose only.

:class:`EpisodeMap` owns the grid frame and all layers (obstacles, navigability, explored area,
value and confidence, frontiers). One :meth:`EpisodeMap.update` per observation:

1. grow the frame (in chunks) so the whole view fits;
2. lift every ``depth_stride``-th depth pixel to the episode frame;
3. mark in-band points as obstacles and dilate the new ones by the agent radius;
4. rasterise the visible wedge from per-column ranges and add it to the explored area;
5. if a score is given, fuse it into the value map over the same wedge;
6. update the frontier mask inside the changed window and re-extract the frontiers.

Work is confined to the view's bounding window except the segmentation of the frontier mask.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, Embodiment, Frontier, Observation, Pose2D
from semnav.mapping.explored import ExploredConfig, ViewWedge, column_ranges, footprint, visible_wedge
from semnav.mapping.frontiers import FrontierConfig, FrontierTracker
from semnav.mapping.grid import GridFrame, Padding, Window, flat_view
from semnav.mapping.obstacle import ObstacleConfig, ObstacleMap, obstacle_points
from semnav.mapping.projection import DepthProjector, ProjectedDepth
from semnav.mapping.value import ValueMap, ValueMapConfig

logger = logging.getLogger(__name__)


MIN_RESOLUTION_M = 0.01
"""Finest map cell (metres): finer maps of a house take gigabytes."""
MAX_RESOLUTION_M = 1.0
"""Coarsest map cell (metres)."""


@dataclass(frozen=True)
class MapConfig:
    """Configuration of an :class:`EpisodeMap`.

    Attributes:
        resolution_m: cell side in metres.
        depth_stride: use one depth pixel in ``depth_stride`` along rows and columns.
        initial_half_size_m: the first frame covers the start +- this many metres.
        growth_chunk_m: the frame grows by multiples of this many metres per side.
        obstacles: obstacle height band and agent radius.
        explored: visibility options.
        frontiers: frontier extraction options.
        value: value-map reading options.
        height_cap_m: depth points higher than this (metres above the floor) are left out of the
            :attr:`EpisodeMap.heights` layer (the ceiling; see :mod:`semnav.mapping.sight`).
        max_extent_m: the longest side, in metres, the map may grow to (at least twice
            ``initial_half_size_m``). A view that would need a longer side (a pose jump of
            kilometres, a GPS glitch) is refused with a ValueError and the map is left as it was,
            instead of growing to gigabytes. Growth comes in chunks, so a side may end up to two
            ``growth_chunk_m`` longer. Memory is about 20 bytes per cell: 200 m at 5 cm is 16 M
            cells, about 0.3 GB.

    Raises:
        ValueError: a setting out of its range (the message starts with its name).
    """

    resolution_m: float = 0.05
    depth_stride: int = 4
    initial_half_size_m: float = 8.0
    growth_chunk_m: float = 4.0
    obstacles: ObstacleConfig = field(default_factory=ObstacleConfig)
    explored: ExploredConfig = field(default_factory=ExploredConfig)
    frontiers: FrontierConfig = field(default_factory=FrontierConfig)
    value: ValueMapConfig = field(default_factory=ValueMapConfig)
    height_cap_m: float = 2.0
    max_extent_m: float = 200.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution_m) and MIN_RESOLUTION_M <= self.resolution_m <= MAX_RESOLUTION_M):
            raise ValueError(f"resolution_m must be in [{MIN_RESOLUTION_M}, {MAX_RESOLUTION_M}] metres, "
                             f"got {self.resolution_m}")
        if self.depth_stride < 1:
            raise ValueError(f"depth_stride must be >= 1, got {self.depth_stride}")
        for name, v in (("initial_half_size_m", self.initial_half_size_m), ("growth_chunk_m", self.growth_chunk_m),
                        ("height_cap_m", self.height_cap_m)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a positive number of metres, got {v}")
        if not (math.isfinite(self.max_extent_m) and self.max_extent_m > 0.0):
            raise ValueError(f"max_extent_m must be a positive number of metres, got {self.max_extent_m}")
        if 2.0 * self.initial_half_size_m > self.max_extent_m:
            raise ValueError(f"initial_half_size_m must be at most max_extent_m / 2 = {self.max_extent_m / 2.0:g} m, "
                             f"got {self.initial_half_size_m:g}")


@dataclass(frozen=True, eq=False)
class MapSnapshot:
    """A read-only copy of an :class:`EpisodeMap`'s layers at one step (for pictures and records).

    Attributes:
        frame: the grid frame of every layer (episode frame, see :mod:`semnav.mapping.grid`).
        explored: (rows, cols) bool cells seen at least once.
        obstacles: (rows, cols) bool obstacle cells.
        value: (rows, cols) float32 fused value V.
        confidence: (rows, cols) float32 fused confidence C.
        navigable: (rows, cols) bool explored cells the robot's centre may occupy (unknown cells are
            False here, to keep records small), or None (not kept).
        visited: (rows, cols) bool cells along the robot centre's path, or None (not kept).
    """

    frame: GridFrame
    explored: NDArray[np.bool_]
    obstacles: NDArray[np.bool_]
    value: NDArray[np.float32]
    confidence: NDArray[np.float32]
    navigable: NDArray[np.bool_] | None = None
    visited: NDArray[np.bool_] | None = None


def band_in_view(camera: CameraSpec, low_m: float, high_m: float) -> tuple[float, float]:
    """(near, far) horizontal metres between which the whole height band [low_m, high_m] (above the
    floor) is inside the camera's vertical field of view (far is inf for a level camera; near > far:
    never). A tilted camera's band is judged along its optical axis' bearing (roll is ignored here)."""
    hc = camera.height_m
    if camera.is_level:
        half = math.tan(camera.vfov / 2.0)
        return max((hc - low_m) / half, (high_m - hc) / half), math.inf
    up, down = camera.fov_up - camera.pitch, camera.fov_down + camera.pitch  # elevation limits, radians
    near, far = 0.0, math.inf
    for gap, limit in ((hc - low_m, down), (high_m - hc, up)):  # metres below / above the camera
        if gap > 0.0:
            if limit <= 0.0:
                return math.inf, 0.0
            near = max(near, gap / math.tan(limit) if limit < math.pi / 2 else 0.0)
        elif gap < 0.0 and limit < 0.0:  # the band lies beyond the other edge: it leaves the view far away
            far = min(far, -gap / math.tan(-limit))
    return near, far


def _frozen_copy(a: NDArray[Any]) -> NDArray[Any]:
    c = np.array(a, copy=True)
    c.flags.writeable = False
    return c


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    v = a.view()
    v.flags.writeable = False
    return v


class EpisodeMap:
    """All map layers of one episode, in the episode frame (x forward, y left, metres).

    Args:
        camera: the depth camera (intrinsics, height, depth normalisation).
        config: map options.
        agent_radius_m: the robot's radius in metres (from its :class:`~semnav.datatypes.Embodiment`):
            obstacles are inflated by it for navigability.

    Layers are (rows, cols) arrays on :attr:`frame` (see :mod:`semnav.mapping.grid` for the axis
    convention); accessors return read-only views that are replaced when the frame grows.
    """

    def __init__(self, camera: CameraSpec, config: MapConfig | None = None,
                 agent_radius_m: float = Embodiment.agent_radius_m) -> None:
        if not (math.isfinite(agent_radius_m) and agent_radius_m >= 0):
            raise ValueError(f"agent_radius_m must be >= 0 metres, got {agent_radius_m}")
        self.camera = camera
        self.config = config or MapConfig()
        self.agent_radius_m = float(agent_radius_m)
        self._projector = DepthProjector(camera, self.config.depth_stride)
        # Every point of a view lies within this distance of the agent.
        self._reach_m = self._projector.max_range_m + self.config.explored.obstacle_margin_m + self.config.resolution_m
        first = 2.0 * max(self.config.initial_half_size_m, self._reach_m)
        if first > self.config.max_extent_m:
            raise ValueError(f"max_extent_m ({self.config.max_extent_m:g} m) is smaller than the first map "
                             f"({first:.1f} m: the camera sees {self._projector.max_range_m:.1f} m)")
        self.reset()

    def reset(self) -> None:
        """Forget everything: an empty map around the episode origin."""
        cfg = self.config
        frame = GridFrame.around((0.0, 0.0), max(cfg.initial_half_size_m, self._reach_m), cfg.resolution_m)
        self._frame = frame
        self._obstacles = ObstacleMap(frame, cfg.obstacles, self.agent_radius_m)
        self._explored = np.zeros(frame.shape, dtype=np.bool_)
        self._visited = np.zeros(frame.shape, dtype=np.bool_)
        self._heights = np.zeros(frame.shape, dtype=np.float32)
        self._value = ValueMap(frame, self.camera.hfov, cfg.value)
        self._frontiers = FrontierTracker(frame, cfg.frontiers)
        self._pose: Pose2D | None = None
        self._view: ViewWedge | None = None
        self._steps = 0
        # The last footprint and trace cells with what they were computed from (a turn in place reuses them).
        self._last_footprint: tuple[tuple[GridFrame, float, float], Window, NDArray[np.bool_]] | None = None
        self._last_trace: tuple[tuple[GridFrame, float, float, float, float], Window, NDArray[np.bool_]] | None = None

    # ------------------------------------------------------------------ update

    def update(self, observation: Observation, score: float | None = None) -> None:
        """Integrate one observation.

        Args:
            observation: Habitat-convention observation (depth (H, W, 1) normalised, gps, compass).
            score: the scorer's value in [0, 1] for this view, or None for no value update.
        """
        self.integrate(observation.depth, observation.pose, score)

    def integrate(self, depth: NDArray[np.floating[Any]], pose: Pose2D, score: float | None = None) -> None:
        """Integrate one depth image taken at ``pose``.

        Every input is checked before anything changes: a refused observation leaves every layer,
        the frame, the frontiers, :attr:`pose` and :attr:`steps` exactly as they were.

        Args:
            depth: (H, W, 1) or (H, W) float, Habitat-normalised to [0, 1] (0 invalid, 1 max range;
                NaN and infinities count as no reading).
            pose: agent pose in the episode frame (metres, radians).
            score: the view's value in [0, 1], or None for no value update.

        Raises:
            ValueError: a score outside [0, 1] or not a number; a non-finite pose; depth of the
                wrong shape or not normalised (integer millimetres, metres; see
                :func:`semnav.mapping.projection.check_depth`); a pose whose view would grow the map
                beyond :attr:`MapConfig.max_extent_m`.
        """
        if score is not None:
            try:
                ok = not isinstance(score, bool) and math.isfinite(score) and 0.0 <= score <= 1.0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"score must be a number in [0, 1] or None, got {score!r}")
        try:
            finite = math.isfinite(pose.x) and math.isfinite(pose.y) and math.isfinite(pose.yaw)
        except (TypeError, ValueError, AttributeError):
            finite = False
        if not finite:
            raise ValueError(f"pose must be a Pose2D of finite numbers, got {pose!r}")
        cfg = self.config
        self._check_extent(pose)
        projected = self._projector.project(depth, pose)  # checks the depth before anything changes
        self._ensure_contains(pose)
        frame = self._frame
        band = obstacle_points(projected, cfg.obstacles)
        ranges = column_ranges(projected, band, cfg.explored.obstacle_margin_m)
        changed = self._clear_seen_through(projected, band, ranges)
        rows, cols = frame.world_to_cell_xy(projected.x, projected.y)
        changed = changed.union(self._obstacles.add_cells(np.stack([rows[band], cols[band]], axis=-1)))
        self._mark_heights(projected, rows, cols)
        view = visible_wedge(frame, projected.pose, projected.bearing, ranges)
        if not view.empty:
            self._explored[view.window.slices] |= view.mask
            changed = changed.union(view.window)
        if cfg.explored.mark_footprint:
            key = (frame, float(pose.x), float(pose.y))
            if self._last_footprint is None or self._last_footprint[0] != key:  # a turn in place: the same cells
                self._last_footprint = (key, *footprint(frame, pose, self.agent_radius_m))
            _, win, mask = self._last_footprint
            if not win.empty:
                self._explored[win.slices] |= mask
                changed = changed.union(win)
        self._trace(pose)
        if score is not None:
            self._value.update(view, score)
        self._frontiers.update(self._explored, self._obstacles.navigable, changed)
        self._pose = pose
        self._view = view
        self._steps += 1

    def _clear_seen_through(self, projected: ProjectedDepth, band: NDArray[np.bool_],
                            ranges: NDArray[np.float32]) -> Window:
        """Count this view through the obstacle cells it sees past (see :mod:`semnav.mapping.obstacle`).

        Seen through: inside the wedge that ends two cells short of each column's first obstacle
        point (one cell short of its farthest valid point when it has none), and farther than the
        range at which the whole obstacle band is inside the vertical view.
        """
        cfg = self.config
        if cfg.obstacles.clear_after == 0:
            return Window.none()
        has_obs = band.any(axis=0)
        short = np.where(has_obs, ranges - np.float32(cfg.explored.obstacle_margin_m + 2 * cfg.resolution_m),
                         ranges - np.float32(cfg.resolution_m))
        through = visible_wedge(self._frame, projected.pose, projected.bearing, np.maximum(short, 0).astype(np.float32))
        if through.empty:
            return Window.none()
        near, far = band_in_view(self.camera, cfg.obstacles.min_height_m, cfg.obstacles.max_height_m)
        win = through.window
        # Only obstacle cells can be cleared: measure the distance of those alone.
        rc = np.argwhere(through.mask & self._obstacles.evidence[win.slices]) + np.array([win.r0, win.c0])
        if rc.shape[0] == 0:
            return Window.none()
        c = self._frame.cell_to_world(rc)
        d2 = (c[:, 0] - projected.pose.x) ** 2 + (c[:, 1] - projected.pose.y) ** 2
        seen = d2 >= near * near
        if math.isfinite(far):
            seen &= d2 <= far * far
        return self._obstacles.clear_cells(rc[seen])

    def _mark_heights(self, projected: ProjectedDepth, rows: NDArray[np.int64], cols: NDArray[np.int64]) -> None:
        """Raise the height layer to the in-band-or-higher points under ``height_cap_m``.

        Args:
            projected: the view's lifted points.
            rows, cols: (h, w) int64 frame cell of every point (:meth:`GridFrame.world_to_cell_xy`).
        """
        cfg = self.config
        frame = self._frame
        h = projected.height
        keep = projected.valid & (h >= cfg.obstacles.min_height_m) & (h <= cfg.height_cap_m)
        keep &= (rows >= 0) & (rows < frame.rows) & (cols >= 0) & (cols < frame.cols)
        flat = rows[keep] * frame.cols + cols[keep]
        np.maximum.at(flat_view(self._heights), flat, h[keep])  # on a 1-D view: numpy's fast path

    def _trace(self, pose: Pose2D) -> None:
        """Mark the cells along the robot centre's move from the last pose to ``pose`` as visited.

        The band is 0.75 cell wide on each side of the segment, so the trace stays 4-connected. A jump
        longer than the map's reach (a relocalisation, not a move) marks only the new position.
        """
        prev = self._pose
        start = pose.xy if prev is None or prev.distance_to(pose) > self._reach_m else prev.xy
        key = (self._frame, float(start[0]), float(start[1]), float(pose.x), float(pose.y))
        if self._last_trace is None or self._last_trace[0] != key:  # a turn in place: the same cells
            self._last_trace = (key, *self._frame.capsule(start, pose.xy, 0.75 * self._frame.res))
        _, win, mask = self._last_trace
        if not win.empty:
            self._visited[win.slices] |= mask

    def _check_extent(self, pose: Pose2D) -> None:
        """Refuse a pose whose view would need a side longer than ``max_extent_m`` (in metres, before
        any cell arithmetic: a pose 1e300 m away must not reach integer conversions)."""
        x0, x1, y0, y1 = self._frame.extent_xy
        r = self._reach_m
        width = max(x1, pose.x + r) - min(x0, pose.x - r)
        height = max(y1, pose.y + r) - min(y0, pose.y - r)
        limit = self.config.max_extent_m
        if max(width, height) > limit:
            raise ValueError(
                f"pose ({pose.x:.6g}, {pose.y:.6g}) m would grow the map to {width:.6g} x {height:.6g} m, beyond "
                f"max_extent_m = {limit:g} m (a pose jump? the map spans x [{x0:g}, {x1:g}], y [{y0:g}, {y1:g}] m; "
                "raise agent.map.max_extent_m for larger maps)"
            )

    def _ensure_contains(self, pose: Pose2D) -> None:
        f, r = self._frame, self._reach_m
        x, y = float(pose.x), float(pose.y)
        # GridFrame.ensure_contains's test in Python floats (the same float64 arithmetic): inside, no cell is added.
        if (math.floor((y - r) / f.res) - f.row0 >= 0 and math.floor((y + r) / f.res) - f.row0 <= f.rows - 1
                and math.floor((x - r) / f.res) - f.col0 >= 0 and math.floor((x + r) / f.res) - f.col0 <= f.cols - 1):
            return
        frame, pad = self._frame.ensure_contains(pose.xy, self._reach_m, self.config.growth_chunk_m)
        if pad.is_zero:
            return
        self._grow(frame, pad)

    def _grow(self, frame: GridFrame, pad: Padding) -> None:
        logger.debug("map grows from %s to %s", self._frame.shape, frame.shape)
        self._obstacles.grow(frame, pad)
        self._explored = pad.apply(self._explored, False)
        self._visited = pad.apply(self._visited, False)
        self._heights = pad.apply(self._heights, 0.0)
        self._value.grow(frame, pad)
        self._frontiers.grow(frame, pad)
        self._frame = frame

    # ------------------------------------------------------------------ reads

    @property
    def frame(self) -> GridFrame:
        """The current grid frame (changes when the map grows)."""
        return self._frame

    @property
    def steps(self) -> int:
        """Number of observations integrated since the last reset."""
        return self._steps

    @property
    def pose(self) -> Pose2D | None:
        """The pose of the last integrated observation (None before the first)."""
        return self._pose

    @property
    def last_view(self) -> ViewWedge | None:
        """The visible wedge of the last observation (None before the first)."""
        return self._view

    @property
    def agent_cell(self) -> tuple[int, int]:
        """(row, col) of the agent's cell; raises ValueError before the first update."""
        if self._pose is None:
            raise ValueError("no observation integrated yet")
        rc = self._frame.world_to_cell(self._pose.xy)
        return (int(rc[0]), int(rc[1]))

    @property
    def obstacles(self) -> NDArray[np.bool_]:
        """(rows, cols) bool obstacle cells (read-only)."""
        return _readonly(self._obstacles.obstacles)

    @property
    def navigable(self) -> NDArray[np.bool_]:
        """(rows, cols) bool cells the robot's centre may occupy (unknown cells included): farther
        than the agent radius from every obstacle point (see :mod:`semnav.mapping.obstacle`), or
        :attr:`visited`.

        Visited cells count because the robot stood there: an obstacle seen later (a door frame from
        a new angle, a collision mark) inflates over the doorway the robot just came through and
        would otherwise trap it in the room.
        """
        return self._obstacles.navigable | self._visited

    def margin(self, distance_m: float) -> NDArray[np.bool_]:
        """(rows, cols) bool navigable cells within ``distance_m`` metres of a non-navigable cell
        (the band along walls and furniture where planners make paths cost more)."""
        return self._obstacles.near(distance_m) & self.navigable

    @property
    def heights(self) -> NDArray[np.float32]:
        """(rows, cols) float32 metres: the highest point seen per cell, 0 where none (read-only;
        see :mod:`semnav.mapping.sight`)."""
        return _readonly(self._heights)

    @property
    def visited(self) -> NDArray[np.bool_]:
        """(rows, cols) bool cells along the path of the robot's centre (4-connected; read-only)."""
        return _readonly(self._visited)

    @property
    def explored(self) -> NDArray[np.bool_]:
        """(rows, cols) bool cells seen at least once (read-only)."""
        return _readonly(self._explored)

    @property
    def free(self) -> NDArray[np.bool_]:
        """(rows, cols) bool explored and navigable cells (visited cells included)."""
        return self._explored & self.navigable

    @property
    def value(self) -> NDArray[np.float32]:
        """(rows, cols) float32 fused value V (0 where never scored; read-only)."""
        return _readonly(self._value.value)

    @property
    def confidence(self) -> NDArray[np.float32]:
        """(rows, cols) float32 fused confidence C (0 where never scored; read-only)."""
        return _readonly(self._value.confidence)

    @property
    def value_map(self) -> ValueMap:
        """The value map (for P_S reads)."""
        return self._value

    @property
    def frontiers(self) -> tuple[Frontier, ...]:
        """The frontiers after the last update, ordered by id (cells on the current frame)."""
        return self._frontiers.frontiers

    def frontier_probability(self, frontier: Frontier) -> float:
        """P_S of a frontier from the value map (see :mod:`semnav.mapping.value`)."""
        return self._value.frontier_probability(frontier)


    def snapshot(self) -> MapSnapshot:
        """A read-only copy of the layers now (later updates do not change it)."""
        return MapSnapshot(self._frame, _frozen_copy(self._explored), _frozen_copy(self._obstacles.obstacles),
                           _frozen_copy(self._value.value), _frozen_copy(self._value.confidence),
                           _frozen_copy(self.navigable & self._explored), _frozen_copy(self._visited))

    # ------------------------------------------------------------------ edits

    def fuse_score(self, view: ViewWedge, score: float) -> None:
        """Fuse a score into the cells of the view it was asked about (:attr:`last_view` of that
        step, kept by the caller): an answer that arrives steps later lands where it belongs, on the
        grown frame (see :mod:`semnav.mapping.value`).

        Raises:
            ValueError: a score out of [0, 1], or a view of another episode's map.
        """
        self._value.update(view, score)

    def mark_obstacles(self, xy: NDArray[np.floating[Any]]) -> None:
        """Mark episode-frame points (N, 2) metres as obstacles (e.g. where the robot collided).

        Navigability and frontiers are updated around them; points outside the frame are ignored.
        """
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if pts.shape[0] == 0:
            return
        changed = self._obstacles.add_cells(self._frame.world_to_cell(pts))
        if not changed.empty:
            self._frontiers.update(self._explored, self._obstacles.navigable, changed)
