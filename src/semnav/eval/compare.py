"""Paired comparison of run folders: a table, a curve, or one folder that ``semnav report`` pairs.

``semnav compare BASE LABEL=DIR ...`` (:func:`compare`) reads each folder's records as ``semnav report``
does (:func:`semnav.eval.folder.run_records`), pairs each folder's episodes with the base folder's by
episode id (an episode missing or an error in either is left out of that pair, and counted) and gives one
row per folder: SR and SPL with their bootstrap intervals and the paired differences (folder - base) with
the paired bootstrap intervals of :mod:`semnav.eval.stats` (2000 resamples, 95 %, seed 0, as the reports).
This is how runs that differ in a simulator setting are compared: ``semnav sweep`` varies ``agent.*``
settings only (one env per evaluation), so a ``sim.*`` value (a noise multiplier, docs/noise.md) is one
``semnav eval`` folder per value on the same ``--episodes`` / ``--seed``. :func:`plot` draws SR and SPL
against a number per label.

:func:`merge` writes the folders into one run folder instead: each agent ``A`` of the folder labelled ``L``
becomes ``A@L``, so that ``semnav report MERGED`` (summary, pictures, run page) treats them as the agents
of one run and gives every pair of them its paired intervals. That needs the folders to hold the same
episode set (``episodes.json.gz`` byte for byte).
"""

from __future__ import annotations

import json
import logging
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semnav.atomic import write_atomic
from semnav.errors import SemNavError
from semnav.eval.folder import CONFIG_JSON, EPISODES_FILENAME, run_records
from semnav.eval.records import RECORDS_FILENAME, is_error
from semnav.eval.stats import Interval, bootstrap_ci, paired_difference_ci
from semnav.outcomes.metrics import EpisodeRecord, spl, success

log = logging.getLogger(__name__)

BASE_LABEL = "base"
"""The base folder's label when it is given without one."""


@dataclass(frozen=True)
class Row:
    """One folder of a comparison, on the episodes it shares with the base.

    Attributes:
        label: the folder's label (``base`` for the base unless it was given one).
        n: episodes paired with the base.
        sr, spl: the folder's success rate and SPL on those episodes (bootstrap intervals).
        d_sr, d_spl: folder minus base, paired bootstrap intervals.
        only_base, only_run: ids of the episodes that only the base / only this folder succeeded on.
    """

    label: str
    n: int
    sr: Interval
    spl: Interval
    d_sr: Interval
    d_spl: Interval
    only_base: tuple[str, ...]
    only_run: tuple[str, ...]


def labelled(item: str, default: str | None = None) -> tuple[str, Path]:
    """``LABEL=DIR`` -> (label, path); a bare ``DIR`` gets ``default`` (an error if there is none)."""
    label, eq, d = item.partition("=")
    if eq and label and d:
        return label, Path(d)
    if not eq and default is not None:
        return default, Path(item)
    raise SemNavError(f"{item!r}: expected LABEL=DIR")


def outcomes(run_dir: Path, agent: str | None = None) -> dict[str, tuple[float, float]]:
    """Episode id -> (success 0/1, SPL) of the folder's agent ``agent`` (default: the folder's first).

    Error records are left out; success and SPL as the reports (:mod:`semnav.outcomes.metrics`).

    Raises:
        SemNavError: the folder has no records, or none of ``agent``.
    """
    if not (Path(run_dir) / RECORDS_FILENAME).is_file():
        raise SemNavError(f"{run_dir}: no {RECORDS_FILENAME} (not a run folder?)")
    recs = run_records(run_dir, [agent] if agent else None)
    names = recs.agents or sorted({str(r.get("agent")) for r in recs.rows})
    name = agent or (names[0] if names else None)
    out: dict[str, tuple[float, float]] = {}
    for r in recs.rows:
        if r.get("agent") != name or is_error(r):
            continue
        rec = EpisodeRecord.from_json(r)
        out[rec.episode_id] = (success(rec), spl(rec))
    if not out:
        raise SemNavError(f"{run_dir}: no episode record of agent {name!r}")
    return out


def compare(base: tuple[str, Path], runs: Sequence[tuple[str, Path]], agent: str | None = None,
            common: bool = False) -> list[Row]:
    """One :class:`Row` per folder, the base's first (see the module docstring).

    Args:
        base: (label, folder) of the base run.
        runs: (label, folder) of each run compared with it.
        agent: the agent label in every folder (default: each folder's first agent).
        common: every row on the episodes that every folder has (else each on those it shares with the base).

    Raises:
        SemNavError: a folder has no records, or no episode in common with the base.
    """
    b = outcomes(base[1], agent)
    vals = [(base[0], b)] + [(label, outcomes(d, agent)) for label, d in runs]
    every = set(b)
    if common:
        for _, v in vals:
            every &= set(v)
    rows = []
    for label, v in vals:
        ids = sorted(set(b) & set(v) & every)
        left = len(set(b) ^ set(v))
        if left:
            log.warning("%s: %d episodes not in both folders (left out)", label, left)
        if not ids:
            raise SemNavError(f"{label}: no episode in common with the base folder")
        bs, bp = np.array([b[i][0] for i in ids]), np.array([b[i][1] for i in ids])
        rs, rp = np.array([v[i][0] for i in ids]), np.array([v[i][1] for i in ids])
        rows.append(Row(label, len(ids), bootstrap_ci(rs), bootstrap_ci(rp), paired_difference_ci(bs, rs),
                        paired_difference_ci(bp, rp), tuple(i for i, x, y in zip(ids, bs, rs) if x > y),
                        tuple(i for i, x, y in zip(ids, bs, rs) if y > x)))
    return rows


def _fmt(iv: Interval, sign: bool = False) -> str:
    f = "{:+.3f}" if sign else "{:.3f}"
    return f"{f.format(iv.mean)} [{f.format(iv.lo)}, {f.format(iv.hi)}]"


def markdown(rows: Sequence[Row]) -> str:
    """The comparison as a markdown table (one line per row, the base's first)."""
    base = rows[0].label if rows else BASE_LABEL
    lines = [f"| run | episodes paired | SR | SPL | SR diff (run - {base}) [95% paired] | SPL diff [95% paired] "
             f"| only {base} succeeded | only run succeeded |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r.label} | {r.n} | {_fmt(r.sr)} | {_fmt(r.spl)} | {_fmt(r.d_sr, True)} "
                     f"| {_fmt(r.d_spl, True)} | {len(r.only_base)} | {len(r.only_run)} |")
    return "\n".join(lines) + "\n"


def plot(rows: Sequence[Row], xs: dict[str, float], out: Path, xlabel: str, title: str = "") -> Path:
    """Draw SR and SPL against the x value of each label in ``xs`` (whiskers at the intervals) to ``out``.

    Raises:
        SemNavError: no label of ``xs`` is a row's.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = sorted(((xs[r.label], r) for r in rows if r.label in xs), key=lambda p: p[0])
    if not pts:
        raise SemNavError("--plot: no --x value names a label")
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for key, name in (("sr", "SR"), ("spl", "SPL")):
        x = [p[0] for p in pts]
        ivs = [getattr(p[1], key) for p in pts]
        m = np.array([iv.mean for iv in ivs])
        lo, hi = np.array([iv.lo for iv in ivs]), np.array([iv.hi for iv in ivs])
        ax.errorbar(x, m, yerr=[m - lo, hi - m], marker="o", capsize=3, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylim(0.0, 1.02)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def merge(folders: Sequence[tuple[str, Path]], out: Path) -> Path:
    """Write ``folders`` (label, folder) into the run folder ``out`` (see the module docstring); return it.

    ``out`` gets the first folder's ``config.json`` (its agents replaced by the relabelled agents of every
    folder, in order) and ``episodes.json.gz``, and every folder's own records, relabelled.

    Raises:
        SemNavError: fewer than two folders, a repeated label, a folder that is not an eval folder, folders
            whose episode sets differ, or ``out`` being one of them.
    """
    if len(folders) < 2:
        raise SemNavError("merge needs at least two folders")
    labels = [label for label, _ in folders]
    if len(set(labels)) != len(labels):
        raise SemNavError(f"labels must differ, got {labels}")
    for _, p in folders:
        if not (p / CONFIG_JSON).is_file() or not (p / EPISODES_FILENAME).is_file():
            raise SemNavError(f"{p}: not an eval folder (no {CONFIG_JSON} / {EPISODES_FILENAME})")
        if p.resolve() == out.resolve():
            raise SemNavError(f"{out}: the merged folder must be a new folder, not one of the runs")
    first = folders[0][1]
    episodes = (first / EPISODES_FILENAME).read_bytes()
    for _, p in folders[1:]:
        if (p / EPISODES_FILENAME).read_bytes() != episodes:
            raise SemNavError(f"{first} and {p} do not hold the same episodes: their pairing would mean nothing")
    cfg = json.loads((first / CONFIG_JSON).read_text(encoding="utf-8"))
    agents: list[str] = []
    specs: dict = {}
    rows: list[dict] = []
    for label, p in folders:
        c = json.loads((p / CONFIG_JSON).read_text(encoding="utf-8"))
        for a in c["agents"]:
            agents.append(f"{a}@{label}")
            specs[f"{a}@{label}"] = c.get("agent_specs", {}).get(a, {"variant": a, "set": {}})
        rows += [dict(d, agent=f"{d['agent']}@{label}") for d in run_records(p).rows]
    out.mkdir(parents=True, exist_ok=True)
    cfg["agents"], cfg["agent_specs"] = agents, specs
    write_atomic(out / CONFIG_JSON, json.dumps(cfg, indent=2))
    shutil.copyfile(first / EPISODES_FILENAME, out / EPISODES_FILENAME)
    write_atomic(out / RECORDS_FILENAME, "".join(json.dumps(d) + "\n" for d in rows))
    return out
