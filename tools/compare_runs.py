"""Paired comparison of run folders that differ in a simulator setting (``sim.*``: one eval per value).

    python tools/compare_runs.py BASE_DIR LABEL=DIR [LABEL=DIR ...] [--agent NAME] [--md OUT.md] [--common]
        [--plot OUT.png --x LABEL=VALUE ... --xlabel TEXT]

``semnav sweep`` varies ``agent.*`` settings only (one env per evaluation); a noise multiplier is a
``sim.*`` setting, so each value is its own ``semnav eval`` folder on the same ``--episodes``/``--seed``
(docs/noise.md). This reads the folders' records as ``semnav report`` does
(:func:`semnav.eval.folder.run_records`), pairs every folder's episodes with the base folder's by
episode id (an episode missing or an error in either is left out of that pair, and counted), and writes
one row per folder: SR and SPL with their bootstrap intervals, and the paired differences (folder - base)
with the paired bootstrap intervals of :mod:`semnav.eval.stats` (the same 2000 resamples, 95 %, seed 0
as the reports). ``--plot`` draws SR and SPL against a numeric value per label (``--x``: the base's
label is ``base``), whiskers at the intervals.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import Any

import numpy as np

from semnav.errors import SemNavError
from semnav.eval.folder import run_records
from semnav.eval.records import is_error
from semnav.eval.stats import bootstrap_ci, paired_difference_ci

log = logging.getLogger("compare_runs")


def _values(run_dir: Path, agent: str | None) -> dict[str, tuple[float, float]]:
    """episode id -> (success 0/1, SPL) of the folder's agent (its first, or ``agent``)."""
    recs = run_records(run_dir, [agent] if agent else None)
    name = agent or recs.agents[0]
    out: dict[str, tuple[float, float]] = {}
    for r in recs.rows:
        if r.get("agent") != name or is_error(r):
            continue
        ok = bool(r["success"])
        geo, p = float(r["geodesic_distance"]), float(r["path_length"])
        out[str(r["episode_id"])] = (1.0 if ok else 0.0, (1.0 if geo <= 0 else geo / max(p, geo)) if ok else 0.0)
    return out


def _fmt(iv: Any, sign: bool = False) -> str:
    f = "{:+.3f}" if sign else "{:.3f}"
    return f"{f.format(iv.mean)} [{f.format(iv.lo)}, {f.format(iv.hi)}]"


def compare(base: Path, runs: list[tuple[str, Path]], agent: str | None,
            common: bool = False) -> tuple[list[str], list[dict[str, Any]]]:
    """The markdown table and one dict per folder (label, n, sr, spl, d_sr, d_spl intervals); with
    ``common``, every row on the episodes that every folder has (else each with the base's)."""
    b = _values(base, agent)
    every = set(b)
    if common:
        for _, d in runs:
            every &= set(_values(d, agent))
    lines = ["| run | episodes paired | SR | SPL | SR diff (run - base) [95% paired] | SPL diff [95% paired] "
             "| only base succeeded | only run succeeded |", "|---|---|---|---|---|---|---|---|"]
    rows = []
    for label, d in [("base", base), *runs]:
        v = _values(d, agent)
        ids = sorted(set(b) & set(v) & every)
        left = len(set(b) ^ set(v))
        if left:
            log.warning("%s: %d episodes not in both folders (left out)", label, left)
        if not ids:
            raise SemNavError(f"{label}: no episode in common with the base folder")
        bs, bp = np.array([b[i][0] for i in ids]), np.array([b[i][1] for i in ids])
        rs, rp = np.array([v[i][0] for i in ids]), np.array([v[i][1] for i in ids])
        sr, sp = bootstrap_ci(rs), bootstrap_ci(rp)
        dsr, dsp = paired_difference_ci(bs, rs), paired_difference_ci(bp, rp)
        only_b = [i for i, x, y in zip(ids, bs, rs) if x > y]
        only_r = [i for i, x, y in zip(ids, bs, rs) if y > x]
        lines.append(f"| {label} | {len(ids)} | {_fmt(sr)} | {_fmt(sp)} | {_fmt(dsr, True)} | {_fmt(dsp, True)} "
                     f"| {len(only_b)} | {len(only_r)} |")
        rows.append({"label": label, "n": len(ids), "sr": sr, "spl": sp, "d_sr": dsr, "d_spl": dsp})
    return lines, rows


def plot(rows: list[dict[str, Any]], xs: dict[str, float], out: Path, xlabel: str, title: str) -> None:
    """SR and SPL against the labels' x values (those given in ``xs``), whiskers at the intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = sorted((xs[r["label"]], r) for r in rows if r["label"] in xs)
    if not pts:
        raise SemNavError("--plot: no --x value names a label")
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for key, name in (("sr", "SR"), ("spl", "SPL")):
        x = [p[0] for p in pts]
        m = np.array([p[1][key].mean for p in pts])
        lo = np.array([p[1][key].lo for p in pts])
        hi = np.array([p[1][key].hi for p in pts])
        ax.errorbar(x, m, yerr=[m - lo, hi - m], marker="o", capsize=3, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylim(0.0, 1.02)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("base", type=Path)
    p.add_argument("runs", nargs="+", help="LABEL=DIR")
    p.add_argument("--agent", default=None, help="agent label in the folders (default: each folder's first)")
    p.add_argument("--md", type=Path, default=None, help="write the table here (default: stdout)")
    p.add_argument("--plot", type=Path, default=None)
    p.add_argument("--x", action="append", default=[], help="LABEL=VALUE: x of a label in the plot")
    p.add_argument("--xlabel", default="noise multiplier")
    p.add_argument("--title", default="")
    p.add_argument("--common", action="store_true", help="every row on the episodes all folders have")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        runs = []
        for item in a.runs:
            label, eq, d = item.partition("=")
            if not eq:
                raise SemNavError(f"{item!r}: expected LABEL=DIR")
            runs.append((label, Path(d)))
        lines, rows = compare(a.base, runs, a.agent, a.common)
        text = "\n".join(lines) + "\n"
        if a.md:
            a.md.write_text(text)
        else:
            sys.stdout.write(text)
        if a.plot:
            xs = {}
            for item in a.x:
                label, _, v = item.partition("=")
                xs[label] = float(v)
            plot(rows, xs, a.plot, a.xlabel, a.title)
    except SemNavError as e:
        log.error("%s", e)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
