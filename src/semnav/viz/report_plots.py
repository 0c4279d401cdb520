"""Bar charts of a run summary (see :func:`semnav.eval.report.build_summary`), written as PNG.

* ``metrics.png``: SR, SPL and SoftSPL per agent, bars at the mean, whiskers at the bootstrap interval.
* ``categories.png``: SR and SPL per target category and agent, with intervals.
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


def _figure(w: float, h: float, ncols: int = 1) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    return fig, axes


def save_report_plots(summary: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write the three charts into ``out_dir`` (created); returns their paths."""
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
    fig.savefig(written[-1], bbox_inches="tight")

    cats = sorted({c for a in names for c in agents[a]["per_category"]})
    if cats:
        fig, axes = _figure(3.0 + 1.2 * len(cats), 4.0, ncols=2)
        for ax, (k, lab) in strict_zip(axes, (("success_rate", "SR"), ("spl", "SPL"))):
            nan = {"mean": None, "lo": None, "hi": None}
            _bars(ax, cats, [(a, [agents[a]["per_category"].get(c, {}).get(k, nan) for c in cats]) for a in names])
            ax.set_title(f"{lab} per category")
        axes[0].legend(fontsize=8)
        written.append(out_dir / "categories.png")
        fig.savefig(written[-1], bbox_inches="tight")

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
    fig.savefig(written[-1], bbox_inches="tight")
    return written


__all__ = ["MODE_COLOURS", "save_report_plots"]
