"""Episode pictures: a top-down PNG of one finished episode (matplotlib); videos are in :mod:`semnav.viz.video`.

:func:`save_topdown` draws the house, the success region (green), the target instances (red), the
trajectory (blue, start dot, end star), blocked moves (black x), where the target first came into
view (cyan diamond) and where the agent first reported it (magenta diamond), and, when given the
agent's last info with a map, its value map (heat layer where the confidence is positive), the
frontiers coloured by P_S with the chosen one ringed, the planned path and the goal point.
Everything is drawn in the world frame (x right, y up, metres); agent info (episode frame) is
converted with the episode's start pose.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Affine2D
from numpy.typing import NDArray

from semnav.datatypes import StepRecord
from semnav.outcomes.failures import classify
from semnav.outcomes.metrics import EpisodeRecord, spl
from semnav.sim.geodesic import GoalField
from semnav.sim.house import House
from semnav.viz.topdown import apply_affine, episode_to_world_affine

log = logging.getLogger(__name__)


def _draw_agent_info(ax: Any, fig: Figure, rec: StepRecord, ep_to_world: NDArray[np.float64]) -> None:
    amap = rec.map
    has_value = False
    if amap is not None:
        v = np.ma.masked_where(np.asarray(amap.confidence) <= 0, np.asarray(amap.value, dtype=np.float64))
        r, c = v.shape
        tr = Affine2D(matrix=ep_to_world @ amap.frame.pixel_affine()) + ax.transData
        im = ax.imshow(v, origin="lower", extent=(-0.5, c - 0.5, -0.5, r - 0.5), cmap="inferno", vmin=0.0,
                       vmax=1.0, alpha=0.55, interpolation="nearest", transform=tr, zorder=3.2)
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
        for f, q in zip(fr, w, strict=True):
            if chosen is not None and f.id == chosen:
                ax.scatter([q[0]], [q[1]], s=320, facecolor="none", edgecolor="k", lw=2.0, zorder=7.5,
                           label="chosen frontier")
    gp = rec.goal_point
    if gp is not None:
        g = apply_affine(ep_to_world, np.asarray(gp, dtype=np.float64)[:2])
        ax.scatter([g[0]], [g[1]], marker="X", s=160, color="#e600e6", edgecolor="k", zorder=8, label="goal point")


def save_topdown(house: House, goal: GoalField | None, record: EpisodeRecord, path: Path,
                 agent_record: StepRecord | None = None,
                 start: tuple[float, float, float] | None = None) -> Path:
    """Write the top-down PNG of one episode (see the module docstring); returns ``path``.

    Args:
        house: the house (world frame).
        goal: the goal field of the target (success region), or None.
        record: the finished episode.
        path: PNG path (folders are created).
        agent_record: the agent's last step record (map snapshot, frontiers, path, goal point).
        start: episode start (x, y, yaw) in the world frame; default: the first trajectory pose.
    """
    from semnav.viz.house_plot import plot_house_topdown

    x0, y0, x1, y1 = house.bounds(margin=0.3)
    fig = Figure(figsize=(min(14.0, max(5.0, 0.55 * (x1 - x0)) + 2.5), min(14.0, max(5.0, 0.55 * (y1 - y0)) + 1.0)),
                 dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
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
    extra = record.extra or {}
    traj = np.asarray(extra.get("trajectory") or [], dtype=np.float64)
    if start is None and len(traj):
        start = (float(traj[0, 0]), float(traj[0, 1]), float(traj[0, 2]))
    if agent_record is not None and start is not None:
        _draw_agent_info(ax, fig, agent_record, episode_to_world_affine((start[0], start[1]), start[2]))
    if len(traj):
        ax.plot(traj[:, 0], traj[:, 1], color="blue", lw=2, zorder=5, label="trajectory")
        ax.scatter(traj[0, 0], traj[0, 1], marker="o", s=80, color="blue", zorder=6, label="start")
        ax.scatter(traj[-1, 0], traj[-1, 1], marker="*", s=220, color="gold", edgecolor="k", zorder=9, label="end")
        hits = [s for s in extra.get("collision_steps") or [] if 0 <= s < len(traj)]
        if hits:
            ax.scatter(traj[hits, 0], traj[hits, 1], marker="x", s=30, color="k", zorder=6, label="blocked move")
        for key, colour, lab in (("target_in_view_step", "cyan", "target first in view"),
                                 ("saw_target_step", "magenta", "agent first saw target")):
            s = extra.get(key)
            if s is not None and 0 <= s < len(traj):
                ax.scatter([traj[s, 0]], [traj[s, 1]], marker="D", s=70, color=colour, edgecolor="k", zorder=8,
                           label=lab)
    mode = classify(record)
    verdict = "SUCCESS" if record.success else f"FAILURE ({mode})"
    ax.set_title(f"{record.agent} | {record.episode_id} | {record.house_id} | find {record.object_category} | {verdict}\n"
                 f"steps {record.steps}  path {record.path_length:.1f} m  geodesic {record.geodesic_distance:.1f} m  "
                 f"final distance {record.distance_to_goal:.2f} m  SPL {spl(record):.2f}", fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=4, fontsize=7, framealpha=0.85)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    return path


__all__ = ["save_topdown"]
