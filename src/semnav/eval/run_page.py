"""The run page: ``semnav report DIR --html`` writes ``DIR/report/index.html``, one page to open offline.

Rebuilt from ``episodes.jsonl`` (through the summary of :mod:`semnav.eval.report`) like the other
report outputs, for any run folder. The page holds the summary with its intervals, the outcome
(failure mode), per-category and paired tables, VLM usage, the plots, a table of every episode
(agent, episode, house, target, outcome, steps, SPL, distance to goal, stop reason; sortable by a
click on a header, filtered by the words typed above it and by outcome) and, for each failed
episode, its top-down picture (:func:`semnav.eval.pictures.draw_episodes`, the drawing of
``--topdown``) and its video when the run kept one; the table links to them.

Self-contained: the style sheet and the script are inline (:mod:`semnav.eval.html_assets`), nothing
is fetched; every file the page refers to lies under ``DIR/report/`` (pictures as palette PNGs within
:data:`PICTURE_BUDGET` bytes together, plots and videos copied), so the folder can be zipped and sent.
Pictures need the houses: a folder whose ``config.json`` cannot rebuild them (a habitat run) gets a
page without pictures and a line saying why.
"""

from __future__ import annotations

import html
import json
import logging
import math
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any
from urllib.parse import quote

from semnav._compat import strict_zip
from semnav.errors import SemNavError
from semnav.eval.folder import CONFIG_JSON, run_records
from semnav.eval.html_assets import SCRIPT, STYLE
from semnav.eval.records import is_error
from semnav.eval.report import PLOTS_DIR, write_text
from semnav.outcomes.failures import FAILURE_MODES, classify_row, stop_cause
from semnav.outcomes.metrics import EpisodeRecord, spl

log = logging.getLogger(__name__)

REPORT_DIR = "report"
"""The page's folder inside the run folder."""
INDEX_HTML = "index.html"
PICTURE_COLOURS = 64
"""Top-down pictures are stored as palette PNGs of this many colours (a quarter of matplotlib's RGBA bytes)."""
PICTURE_BUDGET = 4_000_000
"""Bytes all top-down pictures of a page may take together; beyond, all are drawn smaller alike."""
VIDEO_SUFFIXES = (".mp4", ".gif")
_METRICS = (("success_rate", "SR", 3), ("spl", "SPL", 3), ("soft_spl", "SoftSPL", 3),
            ("distance_to_goal", "distance to goal (m)", 2))


@dataclass(frozen=True)
class EpisodeRow:
    """One line of the episode table.

    Attributes:
        agent, episode_id, house_id, target: as recorded.
        outcome: the failure mode (``success`` or a failure mode, ``error`` for error records).
        steps, spl, distance_to_goal: None for error records (distance in metres).
        cause: the agent's stop reason (the error's first line for error records).
        picture, video: paths relative to the page, or None.
    """

    agent: str
    episode_id: str
    house_id: str
    target: str
    outcome: str
    steps: int | None
    spl: float | None
    distance_to_goal: float | None
    cause: str
    picture: str | None = None
    video: str | None = None

    @property
    def anchor(self) -> str:
        """The id of the episode's section on the page."""
        return "ep-" + quote(f"{self.agent}-{self.episode_id}", safe="").replace("%", "_")


def episode_row(d: Mapping[str, Any]) -> EpisodeRow:
    """The table line of a record dict (episode or error record)."""
    err = is_error(d)
    dist = d.get("distance_to_goal")
    return EpisodeRow(
        agent=str(d["agent"]), episode_id=str(d["episode_id"]), house_id=str(d.get("house_id", "")),
        target=str(d.get("object_category", "")), outcome=classify_row(d),
        steps=None if err else int(d.get("steps", 0)),
        spl=None if err else spl(EpisodeRecord.from_json(d)),
        distance_to_goal=None if err or dist is None else float(dist),
        cause=str(d.get("error", "")).splitlines()[0] if err else stop_cause(d.get("extra") or {}))


def _rel(path: Path, out: Path) -> str:
    return "/".join(quote(part) for part in path.relative_to(out).parts)


def _palette_png(png: Path, scale: float = 1.0) -> int:
    """Rewrite a drawn PNG as a :data:`PICTURE_COLOURS`-colour palette PNG, scaled by ``scale``; returns its bytes."""
    from PIL import Image

    with Image.open(png) as im:
        rgb = im.convert("RGB")
    if scale < 1.0:
        rgb = rgb.resize((max(1, round(rgb.width * scale)), max(1, round(rgb.height * scale))), Image.Resampling.LANCZOS)
    rgb.quantize(colors=PICTURE_COLOURS, method=Image.Quantize.MEDIANCUT).save(png, optimize=True)
    return png.stat().st_size


def _shrink(pngs: Sequence[Path], budget: int = PICTURE_BUDGET) -> int:
    """Palette-encode the pictures; scale them all down alike while together they exceed ``budget`` bytes.

    Returns:
        Their bytes in the end (above ``budget`` only if a few tries at smaller sizes did not get below it).
    """
    keep = {p: p.read_bytes() for p in pngs}
    total = sum(_palette_png(p) for p in pngs)
    scale = 1.0
    for _ in range(4):
        if total <= budget:
            return total
        scale *= 0.95 * math.sqrt(budget / total)  # bytes grow about with the area
        for p, raw in keep.items():
            p.write_bytes(raw)
        total = sum(_palette_png(p, scale) for p in pngs)
        log.info("run page: %d pictures drawn at %.0f%% size: %.1f MB", len(pngs), 100 * scale, total / 1e6)
    if total > budget:
        log.warning("run page: the %d pictures take %.1f MB, above the %.1f MB meant for them", len(pngs),
                    total / 1e6, budget / 1e6)
    return total


def _pictures(run_dir: Path, out: Path, failed: Sequence[Mapping[str, Any]]) -> tuple[dict[tuple[str, str], str], str]:
    """Draw the failed episodes' top-down pictures under ``out/topdown``; (agent, episode) -> page path, and a
    note ('' when all were drawn)."""
    from semnav.eval.pictures import draw_episodes

    if not failed:
        return {}, ""
    pairs = [(d, out / "topdown" / str(d["agent"]) / f"{d['episode_id']}.png") for d in failed]
    try:
        draw_episodes(run_dir, pairs)
    except SemNavError as e:
        log.warning("run page without top-down pictures: %s", e)
        return {}, f"No top-down pictures: {e}"
    _shrink([png for _, png in pairs])
    return {(str(d["agent"]), str(d["episode_id"])): _rel(png, out) for d, png in pairs}, ""


def _videos(run_dir: Path, out: Path, rows: Sequence[EpisodeRow]) -> dict[tuple[str, str], str]:
    """Copy the run's videos (``videos/<agent>/<episode>.mp4|.gif``) under ``out/videos``; key -> page path."""
    from semnav.eval.evaluate import VIDEOS_DIR

    found: dict[tuple[str, str], str] = {}
    for r in rows:
        for suffix in VIDEO_SUFFIXES:
            src = run_dir / VIDEOS_DIR / r.agent / f"{r.episode_id}{suffix}"
            if src.is_file():
                dst = out / "videos" / r.agent / src.name
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(src, dst)
                found[(r.agent, r.episode_id)] = _rel(dst, out)
                break
    return found


def _plots(run_dir: Path, out: Path) -> list[str]:
    """Copy the run's plots (``plots/*.png``, a sweep's ``sweep.png``) under ``out/plots``; page paths."""
    from semnav.eval.sweep import SWEEP_PNG

    srcs = sorted((run_dir / PLOTS_DIR).glob("*.png")) + [p for p in [run_dir / SWEEP_PNG] if p.is_file()]
    dst_dir = out / "plots"
    dst_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for src in srcs:
        shutil.copyfile(src, dst_dir / src.name)
        paths.append(_rel(dst_dir / src.name, out))
    return paths


# ----------------------------------------------------------------------------- html
def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _iv(iv: Mapping[str, Any], digits: int) -> str:
    if iv.get("mean") is None:
        return "n/a"
    return (f'{iv["mean"]:.{digits}f} <span class="note">[{iv["lo"]:.{digits}f}, {iv["hi"]:.{digits}f}]</span>')


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], attrs: str = "") -> str:
    """An HTML table; cells are HTML already (escape text with :func:`_e`)."""
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table{attrs}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _summary_tables(summary: Mapping[str, Any]) -> list[str]:
    agents: Mapping[str, Any] = summary["agents"]
    b = summary["bootstrap"]
    out = [f'<p class="note">Means with {100 * b["confidence"]:.0f}% percentile bootstrap intervals '
           f'({b["resamples"]} resamples, seed {b["seed"]}). Error records are excluded from the metrics.</p>']
    marked = [(a, s["scorer_failures"]) for a, s in agents.items() if s.get("scorer_failures")]
    if marked:
        out.append('<p class="warn"><b>Scorer failures:</b> ' + "; ".join(
            f"{_e(a)}: {f['failures'] + f['parse_failures']} of {f['calls']} scorer calls fell back" for a, f in marked)
            + ". Their metrics rest partly on neutral fallback scores.</p>")
    aside = (summary.get("set_aside") or {}).get("warnings") or []
    if aside:
        out.append('<p class="warn"><b>Records set aside</b> (not of this run; left out of every figure): '
                   + "; ".join(_e(w) for w in aside) + "</p>")
    out.append(_table(["agent", "episodes", "errors"] + [lab for _, lab, _ in _METRICS],
                      [[_e(a), str(s["episodes"]), str(s["errors"])] + [_iv(s[k], d) for k, _, d in _METRICS]
                       for a, s in agents.items()], ' id="summary"'))
    out += ["<h2 id=outcomes>Outcomes</h2>", _table(["agent"] + list(FAILURE_MODES), [
        [_e(a)] + [f"{s['failure_modes'][m]['count']} ({100 * (s['failure_modes'][m]['fraction'] or 0):.0f}%)"
                   for m in FAILURE_MODES] for a, s in agents.items()])]
    out += ["<h2 id=categories>Per category</h2>", _table(
        ["agent", "category", "episodes"] + [lab for _, lab, _ in _METRICS],
        [[_e(a), _e(c), str(cs["episodes"])] + [_iv(cs[k], d) for k, _, d in _METRICS]
         for a, s in agents.items() for c, cs in s["per_category"].items()], ' class="sortable"')]
    if summary["comparisons"]:
        out += ["<h2 id=paired>Paired comparisons</h2>",
                '<p class="note">other - reference, over the episodes both completed.</p>', _table(
                    ["reference", "other", "episodes", "SR diff", "SPL diff", "only other succeeded",
                     "only reference succeeded"],
                    [[_e(c["reference"]), _e(c["other"]), str(c["episodes"]), _iv(c["success_rate_diff"], 3),
                      _iv(c["spl_diff"], 3), str(c["other_only_success"]), str(c["reference_only_success"])]
                     for c in summary["comparisons"]])]
    usage = {a: s["vlm_usage"] for a, s in agents.items() if "vlm_usage" in s}
    if usage:
        out += ["<h2 id=vlm>VLM usage</h2>", _table(
            ["agent", "episodes", "calls/episode", "tokens/episode", "cache hit rate", "failures", "parse failures"],
            [[_e(a), str(u["episodes_with_usage"]), str(u["calls_per_episode"]), str(u["tokens_per_episode"]),
              str(u["cache_hit_rate"]), str(u["totals"]["failures"]), str(u["totals"]["parse_failures"])]
             for a, u in usage.items()])]
    return out


def _num(x: float | int | None, digits: int) -> str:
    if x is None:
        return '<td class="num" data-v=""></td>'
    return f'<td class="num" data-v="{x}">{x:.{digits}f}</td>' if digits else f'<td class="num">{x}</td>'


def _episode_table(rows: Sequence[EpisodeRow]) -> list[str]:
    outcomes = sorted({r.outcome for r in rows})
    head = ["agent", "episode", "house", "target", "outcome", "steps", "SPL", "distance (m)", "stop reason", "media"]
    lines = ['<div class="controls"><label>Filter <input id="filter" type="search" placeholder="words, e.g. semnav '
             'chair stuck"></label> <label>outcome <select id="outcome"><option value="">any</option>'
             + "".join(f'<option value="{_e(o)}">{_e(o)}</option>' for o in outcomes) + "</select></label> "
             f'<span id="shown">{len(rows)}</span> of {len(rows)} episodes shown</div>',
             '<table id="episodes" class="sortable"><thead><tr>' + "".join(f"<th>{h}</th>" for h in head)
             + "</tr></thead><tbody>"]
    for r in rows:
        kind = "success" if r.outcome == "success" else "error" if r.outcome == "error" else "fail"
        media = []
        if r.picture or (r.video and r.outcome != "success"):
            media.append(f'<a href="#{r.anchor}">picture</a>')
        if r.video:
            media.append(f'<a href="{_e(r.video)}">video</a>')
        ep = f'<a href="#{r.anchor}">{_e(r.episode_id)}</a>' if media and r.outcome != "success" else _e(r.episode_id)
        lines.append(
            f'<tr class="{kind}" data-outcome="{_e(r.outcome)}"><td>{_e(r.agent)}</td><td>{ep}</td>'
            f'<td>{_e(r.house_id)}</td><td>{_e(r.target)}</td><td class="outcome">{_e(r.outcome)}</td>'
            + _num(r.steps, 0) + _num(r.spl, 3) + _num(r.distance_to_goal, 2)
            + f"<td>{_e(r.cause)}</td><td>{' '.join(media)}</td></tr>")
    lines.append("</tbody></table>")
    return lines


def _failure_sections(rows: Sequence[EpisodeRow]) -> list[str]:
    out = []
    for r in rows:
        if r.outcome in ("success", "error") or not (r.picture or r.video):
            continue
        body = [f'<section class="episode" id="{r.anchor}"><h3>{_e(r.agent)} | {_e(r.episode_id)} | '
                f'{_e(r.house_id)} | find {_e(r.target)} | {_e(r.outcome)}</h3>',
                f'<p>steps {r.steps}, distance to goal {r.distance_to_goal or 0:.2f} m; stop reason: '
                f'{_e(r.cause) or "-"}</p>']
        if r.picture:
            body.append(f'<img loading="lazy" src="{_e(r.picture)}" alt="top-down of {_e(r.episode_id)}">')
        if r.video:
            body.append(f'<video controls preload="none" src="{_e(r.video)}"></video>' if r.video.endswith(".mp4")
                        else f'<img loading="lazy" src="{_e(r.video)}" alt="video of {_e(r.episode_id)}">')
        out.append("".join(body) + "</section>")
    return out


def render_page(title: str, summary: Mapping[str, Any], rows: Sequence[EpisodeRow], plots: Sequence[str],
                note: str = "") -> str:
    """The page's HTML: summary tables, plots, the episode table and the failed episodes' sections."""
    failures = _failure_sections(rows)
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f'<link rel="icon" href="data:,"><title>{_e(title)}</title><style>{STYLE}</style></head><body>',
             f"<h1>{_e(title)}</h1>",
             '<nav><a href="#summary">summary</a><a href="#outcomes">outcomes</a><a href="#categories">per '
             'category</a><a href="#plots">plots</a><a href="#episodes-h">episodes</a>'
             '<a href="#failures">failed episodes</a></nav>', "<h2>Summary</h2>"]
    parts += _summary_tables(summary)
    parts += ['<h2 id="plots">Plots</h2><div class="plots">']
    parts += [f'<img src="{_e(p)}" alt="{_e(p)}">' for p in plots] or ['<p class="note">no plots</p>']
    parts += ["</div>", '<h2 id="episodes-h">Episodes</h2>',
              '<p class="note">Click a header to sort; type words to filter (all must occur in the row).</p>']
    parts += _episode_table(rows)
    parts += ['<h2 id="failures">Failed episodes</h2>']
    if note:
        parts.append(f'<p class="warn">{_e(note)}</p>')
    parts += failures or ['<p class="note">none with a picture or video</p>']
    parts += [f"<script>{SCRIPT}</script></body></html>"]
    return "\n".join(parts) + "\n"


def write_run_page(run_dir: Path, summary: Mapping[str, Any], pictures: bool = True) -> Path:
    """Write ``run_dir/report/index.html`` and the files it shows (replacing an older page's).

    Args:
        run_dir: the run folder (``episodes.jsonl``; ``config.json`` for the pictures).
        summary: its summary (:func:`semnav.eval.report.write_report`).
        pictures: draw the failed episodes' top-down pictures.

    Returns:
        The page's path.
    """
    run_dir = Path(run_dir)
    out = run_dir / REPORT_DIR
    for sub in ("topdown", "videos", "plots"):
        shutil.rmtree(out / sub, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    loaded = run_records(run_dir).rows
    order = {a: i for i, a in enumerate(summary["agents"])}
    records = sorted(loaded, key=lambda d: (order.get(str(d["agent"]), len(order)), str(d["episode_id"])))
    rows = [episode_row(d) for d in records]
    failed = [d for d, r in strict_zip(records, rows) if r.outcome not in ("success", "error")]
    pics, note = _pictures(run_dir, out, failed) if pictures else ({}, "")
    vids = _videos(run_dir, out, rows)
    rows = [replace(r, picture=pics.get((r.agent, r.episode_id)), video=vids.get((r.agent, r.episode_id))) for r in rows]
    title = f"semnav run: {run_dir.resolve().name}"
    cfg = run_dir / CONFIG_JSON
    if cfg.is_file():
        command = json.loads(cfg.read_text(encoding="utf-8")).get("command")
        if command:
            title += f" (semnav {command})"
    page = out / INDEX_HTML
    write_text(page, render_page(title, summary, rows, _plots(run_dir, out), note))
    return page


__all__ = ["INDEX_HTML", "PICTURE_BUDGET", "REPORT_DIR", "EpisodeRow", "episode_row", "render_page",
           "write_run_page"]
