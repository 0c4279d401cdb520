"""Episode pictures: a top-down PNG of one finished episode (matplotlib); videos are in :mod:`semnav.viz.video`.

:func:`save_topdown` draws, in its left panel (the ground truth), the house, the success region
(green), the target instances (red), the trajectory (blue, start dot, end star), blocked moves
(black x), where the target first came into view (cyan diamond) and where the agent first reported
it (magenta diamond), and, when given the agent's last step record with a live map, its value map
(heat layer where the confidence is positive), the frontiers coloured by P_S with the chosen one
ringed, the planned path and the goal point.

For a failed episode whose record keeps snapshots of the agent's map
(:mod:`semnav.outcomes.agent_map`), one more panel per snapshot (when the agent turned to approach,
and at its last step) shows **the agent's own map** on the same world axes: unknown cells grey,
explored free cells white, obstacle cells dark brown (cells too close to an obstacle for the robot's
centre tan, when the snapshot keeps navigability), the frontiers coloured by P_S, the chosen
frontier ringed, the goal point (magenta X), the planned path, and the trajectory up to that step;
the true targets (red dashed) and the success region (green outline) are drawn thinly for
reference. Both panels use the same marks (:func:`_draw_agent_info`, :func:`_draw_trajectory`).

Everything is drawn in the world frame (x right, y up, metres); agent data (episode frame) is
converted with the episode's start pose.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.transforms import Affine2D
from numpy.typing import NDArray

from semnav._compat import strict_zip
from semnav.datatypes import MapGrid, Mode, StepRecord
from semnav.mapping.grid import GridFrame
from semnav.outcomes.agent_map import AgentMapSnapshot, agent_maps
from semnav.outcomes.failures import classify, stop_cause
from semnav.outcomes.metrics import EpisodeRecord, spl
from semnav.sim.geodesic import GoalField
from semnav.sim.house import House
from semnav.viz.topdown import apply_affine, episode_to_world_affine

log = logging.getLogger(__name__)

UNKNOWN_RGB = (0.78, 0.78, 0.78)
"""Agent-map panel: cells the agent never saw (the axes background)."""
FREE_RGB = (1.0, 1.0, 1.0)
"""Agent-map panel: explored cells that are not obstacles."""
OBSTACLE_RGB = (0.25, 0.16, 0.12)
"""Agent-map panel: obstacle cells (dark brown, unlike the house's #333333 walls)."""
MARGIN_RGB = (0.87, 0.76, 0.55)
"""Agent-map panel: explored free cells the robot's centre may not occupy (near an obstacle)."""

SNAPSHOT_TITLES: dict[str, str] = {"approach": "when it turned to approach", "final": "at its last step"}


@dataclass(frozen=True, eq=False)
class RecordedMap:
    """The agent's map layers rebuilt from a record's snapshot (no value map: records do not keep it).

    Attributes:
        frame: the (cropped) grid frame of the layers, episode frame.
        explored: (rows, cols) bool cells seen at least once.
        obstacles: (rows, cols) bool obstacle cells, or None.
        navigable: (rows, cols) bool cells the robot's centre may occupy, or None (not kept).
        value: always None (records keep no value map); with ``confidence`` and ``visited`` it makes a
            :class:`~semnav.datatypes.MapLayers`.
        confidence: always None.
        visited: always None (not drawn).
    """

    frame: GridFrame
    explored: NDArray[np.bool_]
    obstacles: NDArray[np.bool_] | None = None
    navigable: NDArray[np.bool_] | None = None
    value: None = None
    confidence: None = None
    visited: None = None


def snapshot_step_record(snap: AgentMapSnapshot) -> StepRecord:
    """A :class:`~semnav.datatypes.StepRecord` carrying a record snapshot (map: :class:`RecordedMap`)."""
    rows, cols = snap.shape
    frame = GridFrame(res=snap.res, row0=snap.row0, col0=snap.col0, rows=rows, cols=cols)
    layers = snap.layers
    explored = layers.get("explored")
    amap = RecordedMap(frame, explored if explored is not None else np.zeros((rows, cols), bool),
                       layers.get("obstacles"), layers.get("navigable"))
    try:
        mode = Mode(snap.mode)
    except ValueError:
        mode = Mode.OTHER
    return StepRecord(mode=mode, reason=snap.reason, chosen_frontier=snap.chosen_frontier, frontiers=snap.frontiers,
                      path=snap.path, goal_point=snap.goal_point, goal_confirmed=snap.goal_confirmed, map=amap)


def map_layers_rgba(amap: Any, factor: int = 1) -> tuple[GridFrame, NDArray[np.float64]]:
    """RGBA of an agent map's layers: free white, obstacles dark, margin tan, unknown clear.

    Args:
        amap: a map with a ``frame`` (:class:`~semnav.mapping.grid.GridFrame`), ``explored`` and optionally
            ``obstacles`` / ``navigable`` (rows, cols) bool layers.
        factor: draw on cells this many times larger (:meth:`GridFrame.coarsen`, ANY rule), so that
            one-cell walls survive a picture with less than a pixel per cell.

    Returns:
        (frame of the RGBA layer, (rows', cols', 4) float RGBA in [0, 1]).
    """
    frame: GridFrame = amap.frame
    explored = np.asarray(amap.explored, dtype=bool)
    obstacles = amap.obstacles
    navigable = amap.navigable
    ob = np.zeros_like(explored) if obstacles is None else np.asarray(obstacles, dtype=bool)
    blocked = None if navigable is None else ~np.asarray(navigable, dtype=bool)
    out_frame, explored = frame.coarsen(explored, factor)
    _, ob = frame.coarsen(ob, factor)
    rgba = np.zeros(explored.shape + (4,))
    rgba[explored & ~ob] = (*FREE_RGB, 1.0)
    if blocked is not None:
        _, blocked = frame.coarsen(blocked, factor)
        rgba[explored & ~ob & blocked] = (*MARGIN_RGB, 1.0)
    rgba[ob] = (*OBSTACLE_RGB, 1.0)
    return out_frame, rgba


def _layer_transform(ax: Any, frame: MapGrid, ep_to_world: NDArray[np.float64]) -> Any:
    """Layer pixel (col, row) -> display: the layer's frame, the episode's start pose, the axes."""
    return Affine2D(matrix=ep_to_world @ frame.pixel_affine()) + ax.transData


def _draw_agent_info(ax: Any, fig: Figure, rec: StepRecord, ep_to_world: NDArray[np.float64],
                     layers: bool = False, px_per_m: float | None = None) -> None:
    """The agent's marks from one step record: (its map's layers,) value map, path, frontiers, goal point.

    Args:
        ax: world-frame axes.
        fig: the figure (for colour bars).
        rec: the step record (episode frame).
        ep_to_world: (3, 3) episode -> world affine.
        layers: also draw the map's explored / obstacle layers (:func:`map_layers_rgba`) under the marks.
        px_per_m: the picture's scale; with less than about a pixel per cell the layers are drawn on
            coarser cells (ANY), so thin walls stay visible.
    """
    amap = rec.map
    has_value = False
    if amap is not None and layers:
        factor = 1
        if px_per_m is not None and px_per_m > 0:
            factor = max(1, int(math.floor(1.0 / (px_per_m * amap.frame.res))))
        lay_frame, rgba = map_layers_rgba(amap, factor)
        r, c = rgba.shape[:2]
        ax.imshow(rgba, origin="lower", extent=(-0.5, c - 0.5, -0.5, r - 0.5), interpolation="nearest",
                  transform=_layer_transform(ax, lay_frame, ep_to_world), zorder=1.5)
    conf = None if amap is None else amap.confidence
    if amap is not None and conf is not None and bool(np.any(np.asarray(conf) > 0)):
        v = np.ma.masked_where(np.asarray(conf) <= 0, np.asarray(amap.value, dtype=np.float64))
        r, c = v.shape
        im = ax.imshow(v, origin="lower", extent=(-0.5, c - 0.5, -0.5, r - 0.5), cmap="inferno", vmin=0.0,
                       vmax=1.0, alpha=0.55, interpolation="nearest", transform=_layer_transform(ax, amap.frame, ep_to_world),
                       zorder=3.2)
        fig.colorbar(im, cax=ax.inset_axes((1.02, 0.0, 0.03, 1.0)), label="value map V")
        has_value = True
    if len(rec.path) >= 2:
        w = apply_affine(ep_to_world, np.asarray(rec.path, dtype=np.float64)[:, :2])
        ax.plot(w[:, 0], w[:, 1], color="#00bfe6", lw=1.8, ls="--", zorder=6, label="planned path")
    fr = rec.frontiers
    if fr:
        w = apply_affine(ep_to_world, np.array([f.waypoint[:2] for f in fr], dtype=np.float64))
        p = np.array([f.p for f in fr], dtype=np.float64)
        sc = ax.scatter(w[:, 0], w[:, 1], c=p, cmap="RdYlGn", vmin=0.0, vmax=1.0, s=70, edgecolor="k", zorder=7,
                        label="frontiers")
        fig.colorbar(sc, cax=ax.inset_axes((1.2 if has_value else 1.02, 0.0, 0.03, 1.0)), label="frontier P_S")
        chosen = rec.chosen_frontier
        for f, q in strict_zip(fr, w):
            if chosen is not None and f.id == chosen:
                ax.scatter([q[0]], [q[1]], s=320, facecolor="none", edgecolor="k", lw=2.0, zorder=7.5,
                           label="chosen frontier")
    gp = rec.goal_point
    if gp is not None:
        g = apply_affine(ep_to_world, np.asarray(gp, dtype=np.float64)[:2])
        ax.scatter([g[0]], [g[1]], marker="X", s=160, color="#e600e6", edgecolor="k", zorder=8, label="goal point")


def _draw_trajectory(ax: Any, traj: NDArray[np.float64], extra: Mapping[str, Any], upto: int | None = None) -> None:
    """The trajectory (world (N, 3) poses) up to step ``upto`` (all by default): line, start, end, marks."""
    if upto is not None:
        traj = traj[: max(1, upto + 1)]
    if not len(traj):
        return
    n = len(traj)
    ax.plot(traj[:, 0], traj[:, 1], color="blue", lw=2, zorder=5, label="trajectory")
    ax.scatter(traj[0, 0], traj[0, 1], marker="o", s=80, color="blue", zorder=6, label="start")
    ax.scatter(traj[-1, 0], traj[-1, 1], marker="*", s=220, color="gold", edgecolor="k", zorder=9,
               label="end" if upto is None else f"agent at step {n - 1}")
    hits = [s for s in extra.get("collision_steps") or [] if 0 <= s < n]
    if hits:
        ax.scatter(traj[hits, 0], traj[hits, 1], marker="x", s=30, color="k", zorder=6, label="blocked move")
    for key, colour, lab in (("target_in_view_step", "cyan", "target first in view"),
                             ("saw_target_step", "magenta", "agent first saw target")):
        s = extra.get(key)
        if s is not None and 0 <= s < n:
            ax.scatter([traj[s, 0]], [traj[s, 1]], marker="D", s=70, color=colour, edgecolor="k", zorder=8, label=lab)


def _draw_agent_panel(ax: Any, fig: Figure, house: House, goal: GoalField | None, record: EpisodeRecord,
                      when: str, snap: AgentMapSnapshot, ep_to_world: NDArray[np.float64],
                      traj: NDArray[np.float64], px_per_m: float | None = None) -> None:
    """One agent-map panel (see the module docstring), on world axes (``px_per_m``: the picture's scale)."""
    ax.set_facecolor(UNKNOWN_RGB)
    _draw_agent_info(ax, fig, snapshot_step_record(snap), ep_to_world, layers=True, px_per_m=px_per_m)
    if goal is not None and goal.success.any():
        g = goal.grid
        h, w = goal.success.shape
        xs = g.origin[0] + (np.arange(w) + 0.5) * g.resolution
        ys = g.origin[1] + (np.arange(h) + 0.5) * g.resolution
        ax.contour(xs, ys, goal.success.astype(np.float32), levels=[0.5], colors=["#1a9e3a"], linewidths=1.0,
                   zorder=4)
    for ob in house.targets(record.object_category):
        fp = np.vstack([ob.footprint(), ob.footprint()[:1]])
        ax.plot(fp[:, 0], fp[:, 1], color="red", lw=1.2, ls="--", zorder=4)
    _draw_trajectory(ax, traj, {k: v for k, v in (record.extra or {}).items() if k == "collision_steps"}, snap.step)
    reason = f": {snap.reason}" if snap.reason else ""
    ax.set_title(f"agent's map {SNAPSHOT_TITLES.get(when, when)} (step {snap.step})\nmode {snap.mode}{reason}",
                 fontsize=9)
    handles = [Patch(fc=FREE_RGB, ec="k", lw=0.5, label="explored free"),
               Patch(fc=OBSTACLE_RGB, label="obstacle"), Patch(fc=UNKNOWN_RGB, ec="k", lw=0.5, label="unknown")]
    if "navigable" in snap.layers:
        handles.append(Patch(fc=MARGIN_RGB, label="too close to obstacles"))
    ax.legend(handles=handles + ax.get_legend_handles_labels()[0], loc="upper center", bbox_to_anchor=(0.5, -0.07),
              ncol=4, fontsize=7, framealpha=0.85)


def save_topdown(house: House, goal: GoalField | None, record: EpisodeRecord, path: Path,
                 agent_record: StepRecord | None = None,
                 start: tuple[float, float, float] | None = None,
                 agent_map_snapshots: Mapping[str, AgentMapSnapshot] | None = None) -> Path:
    """Write the top-down PNG of one episode (see the module docstring); returns ``path``.

    Args:
        house: the house (world frame).
        goal: the goal field of the target (success region), or None.
        record: the finished episode.
        path: PNG path (folders are created).
        agent_record: the agent's last step record (map snapshot, frontiers, path, goal point), drawn
            over the ground truth.
        start: episode start (x, y, yaw) in the world frame; default: the first trajectory pose.
        agent_map_snapshots: snapshots of the agent's map, each drawn in its own panel beside the
            ground truth; default: those the record keeps (:func:`~semnav.outcomes.agent_map.agent_maps`)
            if the episode failed, none if it succeeded. Pass ``{}`` for none.
    """
    from semnav.viz.house_plot import plot_house_topdown

    extra = record.extra or {}
    snaps: Mapping[str, AgentMapSnapshot] = (agent_map_snapshots if agent_map_snapshots is not None
                                             else ({} if record.success else agent_maps(extra)))
    traj = np.asarray(extra.get("trajectory") or [], dtype=np.float64).reshape(-1, 3)
    if start is None and len(traj):
        start = (float(traj[0, 0]), float(traj[0, 1]), float(traj[0, 2]))
    if start is None:
        snaps = {}  # no start pose: agent data cannot be placed
    n = 1 + len(snaps)
    x0, y0, x1, y1 = house.bounds(margin=0.3)
    if n == 1:
        panel_w, panel_h = min(14.0, max(5.0, 0.55 * (x1 - x0)) + 2.5), min(14.0, max(5.0, 0.55 * (y1 - y0)) + 1.0)
        fig = Figure(figsize=(panel_w, panel_h), dpi=110)
    else:
        # the same scale for every panel: at most 0.55 inch per metre and 8 inches per side, at least 3.5
        w_m, h_m = x1 - x0, y1 - y0
        s = max(min(0.55, 8.0 / max(w_m, h_m)), min(3.5 / min(w_m, h_m), 0.9))
        panel_w, panel_h = s * w_m + 2.2, s * h_m + 1.8
        fig = Figure(figsize=(panel_w * n, panel_h), dpi=110)
        fig.subplots_adjust(left=0.4 / (panel_w * n), right=1.0 - 1.8 / (panel_w * n), bottom=1.2 / panel_h,
                            top=1.0 - 0.6 / panel_h, wspace=2.2 / (s * w_m))
    FigureCanvasAgg(fig)
    axes: Sequence[Any] = fig.subplots(1, n, sharex=True, sharey=True, squeeze=False)[0]
    ax = axes[0]
    plot_house_topdown(house, ax=ax, labels=True)
    if goal is not None:
        g = goal.grid
        h, w = goal.success.shape
        extent = (g.origin[0], g.origin[0] + w * g.resolution, g.origin[1], g.origin[1] + h * g.resolution)
        overlay = np.zeros((h, w, 4))
        overlay[goal.success] = (0.1, 0.8, 0.2, 0.45)
        ax.imshow(overlay, origin="lower", extent=extent, interpolation="nearest", zorder=3)
    for ob in house.targets(record.object_category):
        fp = np.vstack([ob.footprint(), ob.footprint()[:1]])
        ax.plot(fp[:, 0], fp[:, 1], color="red", lw=2.5, zorder=4)
    ep_to_world = None if start is None else episode_to_world_affine((start[0], start[1]), start[2])
    if agent_record is not None and ep_to_world is not None:
        _draw_agent_info(ax, fig, agent_record, ep_to_world)
    _draw_trajectory(ax, traj, extra)
    mode = classify(record)
    verdict = "SUCCESS" if record.success else f"FAILURE ({mode})"
    cause = stop_cause(extra)
    ax.set_title(f"{record.agent} | {record.episode_id} | {record.house_id} | find {record.object_category} | {verdict}\n"
                 f"steps {record.steps}  path {record.path_length:.1f} m  geodesic {record.geodesic_distance:.1f} m  "
                 f"final distance {record.distance_to_goal:.2f} m  SPL {spl(record):.2f}"
                 + (f"\nagent's stop reason: {cause}" if cause and not record.success else ""), fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=4, fontsize=7, framealpha=0.85)
    box = ax.get_position()  # the subplot box; the equal aspect fits the house inside it
    px_per_m = fig.dpi * min(fig.get_figwidth() * box.width / (x1 - x0), fig.get_figheight() * box.height / (y1 - y0))
    for axi, (when, snap) in strict_zip(axes[1:], snaps.items()):
        assert ep_to_world is not None
        _draw_agent_panel(axi, fig, house, goal, record, when, snap, ep_to_world, traj, px_per_m)
    for axi in axes:
        axi.set_xlim(x0, x1)
        axi.set_ylim(y0, y1)
        axi.set_aspect("equal")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    return path


__all__ = ["FREE_RGB", "MARGIN_RGB", "OBSTACLE_RGB", "UNKNOWN_RGB", "RecordedMap", "map_layers_rgba",
           "save_topdown", "snapshot_step_record"]
