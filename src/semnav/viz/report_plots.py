"""Bar charts of a run summary (see :func:`semnav.eval.report.build_summary`), written as PNG.

* ``metrics.png``: SR, SPL and SoftSPL per agent, bars at the mean, whiskers at the bootstrap interval.
* ``categories.png``: SR and SPL per target category and agent, with intervals (horizontal bars, best mean SR
  first, when there are more than :data:`MAX_UPRIGHT` categories: open-vocabulary runs).
* ``splits.png``: SR and SPL per OVON-style split and agent, when the summary has ``per_split``.
* ``failure_modes.png``: the share of each outcome per agent, stacked.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from semnav._compat import strict_zip
from semnav.atomic import atomic_open
from semnav.outcomes.failures import FAILURE_MODES

MODE_COLOURS: dict[str, str] = {
    "success": "#2ca02c",
    "no_frontier_left": "#9467bd",
    "stopped_too_far": "#bcbd22",
    "wrong_goal": "#d62728",
    "stopped_elsewhere": "#ff9896",
    "stuck": "#7f7f7f",
    "timeout_after_seeing": "#ff7f0e",
    "never_saw_target": "#1f77b4",
    "error": "#000000",
}
"""Colour per outcome."""


def _bars(ax: Any, groups: list[str], series: list[tuple[str, list[Mapping[str, Any]]]]) -> None:
    """Grouped bars: one group per entry of ``groups``, one bar per series (intervals as whiskers)."""
    n = max(1, len(series))
    width = 0.8 / n
    x = np.arange(len(groups), dtype=np.float64)
    for i, (label, ivs) in enumerate(series):
        mean = np.array([iv.get("mean") if iv.get("mean") is not None else np.nan for iv in ivs], dtype=np.float64)
        lo = np.array([iv.get("lo") if iv.get("lo") is not None else np.nan for iv in ivs], dtype=np.float64)
        hi = np.array([iv.get("hi") if iv.get("hi") is not None else np.nan for iv in ivs], dtype=np.float64)
        err = np.vstack([np.nan_to_num(mean - lo), np.nan_to_num(hi - mean)])
        ax.bar(x + (i - (n - 1) / 2) * width, np.nan_to_num(mean), width, yerr=err, capsize=3, label=label)
    ax.set_xticks(x)
    ax.set_xticklabels(groups, rotation=20 if len(groups) > 4 else 0, ha="right" if len(groups) > 4 else "center")
    ax.set_ylim(0.0, 1.05)
    ax.grid(axis="y", alpha=0.3)


MAX_UPRIGHT = 12
"""Up to this many categories ``categories.png`` draws upright bars; more are drawn as horizontal bars."""


def _hbars(ax: Any, groups: list[str], series: list[tuple[str, list[Mapping[str, Any]]]]) -> None:
    """:func:`_bars` lying down: one row per entry of ``groups`` (top to bottom), one bar per series."""
    n = max(1, len(series))
    height = 0.8 / n
    y = np.arange(len(groups), dtype=np.float64)
    for i, (label, ivs) in enumerate(series):
        mean = np.array([iv.get("mean") if iv.get("mean") is not None else np.nan for iv in ivs], dtype=np.float64)
        lo = np.array([iv.get("lo") if iv.get("lo") is not None else np.nan for iv in ivs], dtype=np.float64)
        hi = np.array([iv.get("hi") if iv.get("hi") is not None else np.nan for iv in ivs], dtype=np.float64)
        err = np.vstack([np.nan_to_num(mean - lo), np.nan_to_num(hi - mean)])
        ax.barh(y + (i - (n - 1) / 2) * height, np.nan_to_num(mean), height, xerr=err, capsize=2, label=label)
    ax.set_yticks(y)
    ax.set_yticklabels(groups, fontsize=7)
    ax.set_ylim(len(groups) - 0.5, -0.5)
    ax.set_xlim(0.0, 1.05)
    ax.grid(axis="x", alpha=0.3)


def _save(fig: Figure, path: Path) -> None:
    """Write ``fig`` as a PNG, atomically (:func:`semnav.atomic.atomic_open`: no partial file on a full disk)."""
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", bbox_inches="tight")


def _per_group_figure(agents: Mapping[str, Any], key: str, what: str, path: Path) -> Path | None:
    """SR and SPL per entry of each agent's ``key`` section (``per_category``, ``per_split``), or None if empty."""
    names = list(agents)
    groups = sorted({c for a in names for c in agents[a].get(key) or {}})
    if not groups:
        return None
    nan = {"mean": None, "lo": None, "hi": None}
    metrics = (("success_rate", "SR"), ("spl", "SPL"))
    if len(groups) > MAX_UPRIGHT:  # best first, by the agents' mean SR
        def mean_sr(c: str) -> float:
            return float(np.mean([((agents[a].get(key) or {}).get(c, {}).get("success_rate", nan)["mean"] or 0.0)
                                  for a in names]))

        groups.sort(key=lambda c: (-mean_sr(c), c))
        fig, axes = _figure(9.0, 1.0 + 0.16 * len(groups) * max(1, len(names)) ** 0.5, ncols=2)
        draw = _hbars
    else:
        per_group = max(1.2, 0.11 * max(len(g) for g in groups))  # room for long names ("ovon-val-unseen")
        fig, axes = _figure(3.0 + per_group * len(groups), 4.0, ncols=2)
        draw = _bars
    for ax, (k, lab) in strict_zip(axes, metrics):
        draw(ax, groups, [(a, [(agents[a].get(key) or {}).get(c, {}).get(k, nan) for c in groups]) for a in names])
        ax.set_title(f"{lab} per {what}")
    if draw is _hbars:
        axes[1].set_yticklabels([])  # the rows are the left panel's
    axes[0].legend(fontsize=8)
    _save(fig, path)
    return path


def _figure(w: float, h: float, ncols: int = 1) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    return fig, axes


def save_report_plots(summary: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write the charts into ``out_dir`` (created); returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    agents: Mapping[str, Any] = summary["agents"]
    names = list(agents)
    written: list[Path] = []

    metrics = [("success_rate", "SR"), ("spl", "SPL"), ("soft_spl", "SoftSPL")]
    fig, (ax,) = _figure(2.0 + 1.6 * len(metrics) * max(1, len(names)) ** 0.5, 4.0)
    _bars(ax, [lab for _, lab in metrics], [(a, [agents[a][k] for k, _ in metrics]) for a in names])
    ax.set_title("ObjectNav metrics (bootstrap 95% intervals)")
    ax.legend(fontsize=8)
    written.append(out_dir / "metrics.png")
    _save(fig, written[-1])

    for key, what, name in (("per_category", "category", "categories.png"), ("per_split", "split", "splits.png")):
        path = _per_group_figure(agents, key, what, out_dir / name)
        if path is not None:
            written.append(path)

    fig, (ax,) = _figure(8.0, 1.2 + 0.5 * len(names))
    left = np.zeros(len(names))
    y = np.arange(len(names))
    for m in FAILURE_MODES:
        frac = np.array([agents[a]["failure_modes"][m]["fraction"] or 0.0 for a in names])
        if frac.any():
            ax.barh(y, frac, left=left, color=MODE_COLOURS.get(m), label=m)
        left += frac
    ax.set_yticks(y)
    ax.set_yticklabels(names)
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("share of episodes")
    ax.set_title("Outcomes")
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.35 if len(names) < 3 else -0.2))
    written.append(out_dir / "failure_modes.png")
    _save(fig, written[-1])
    return written


__all__ = ["MODE_COLOURS", "save_report_plots"]
