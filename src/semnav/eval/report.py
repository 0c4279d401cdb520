"""Summaries of a run folder, rebuilt from ``episodes.jsonl`` alone: ``summary.json``, ``summary.md``, plots.

Per agent: SR, SPL, SoftSPL and final distance to goal (metres) as means with percentile bootstrap
intervals (:mod:`semnav.eval.stats`), the same per target category, failure modes
(:mod:`semnav.outcomes.failures`), every failed episode with its outcome and the agent's stop reason, VLM usage when records carry it, and, with several agents, paired
comparisons (per-episode differences ``other - reference`` over the episodes both completed, with
paired bootstrap intervals) for every pair in the run's agent order.

Scorer failures: an agent whose records' ``vlm_usage`` count any ``failures`` or ``parse_failures``
(scores that fell back to the neutral value) gets a ``scorer_failures`` entry, is listed in the
top-level ``scorer_failures``, and is named in a warning above the tables of ``summary.md``: its
metrics rest partly on fallback scores.

Scoring shortfall: an agent whose records count what its value map got (SemNav's ``agent_counters``:
``score_calls``, ``score_skips_busy``, ``scores_fused``, ``scores_late``, ``scores_out``) gets a
``scoring`` entry; when its answers cover less than ``scoring_min_answered`` (the records' value of
``agent.scoring.min_answered``, default :data:`~semnav.scoring.schedule.MIN_ANSWERED`) of the frames its
rule wanted scored (asked, or skipped because ``max_in_flight`` calls were out), over all its episodes, it
also gets a ``scoring_shortfall`` entry, is listed in the top-level ``scoring_shortfall`` and is named in
a warning above the tables (:func:`shortfall_line`): its metrics rest mostly on the value map's prior.

Only the run's own records count (:func:`~semnav.eval.folder.run_records`): a valid record of an agent that is not in
``config.json``'s ``agents``, or of an episode that is not in ``episodes.json.gz`` (or whose house or
target is not that episode's), is set aside: listed under ``set_aside`` in ``summary.json``, in a
warning above the tables of ``summary.md`` and in a warning line on stderr, each saying how to repair
it, and left out of every figure. A record that is not valid at all refuses the whole file
(:mod:`semnav.eval.records`).

Error records are not part of the metrics (their count and episode ids are reported, and they
appear as the ``error`` failure mode). Records are sorted by episode id before any sum, so the
summary does not depend on the order in which workers finished. Timings, which differ between runs,
live only under the top-level ``"timing"`` key.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping, Sequence
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from semnav._compat import strict_zip
from semnav.atomic import write_atomic
from semnav.categories import TARGET_CATEGORIES
from semnav.eval.cost import ANY_MODEL, PRICES_JSON, PriceTable, run_prices
from semnav.eval.folder import (
    CONFIG_JSON,
    EPISODES_FILENAME,
    RunRecords,
    config_value,
    run_agents,
    run_records,
)
from semnav.eval.records import RECORDS_FILENAME, is_error, set_aside_lines
from semnav.eval.stats import CONFIDENCE, RESAMPLES, SEED, bootstrap_ci, paired_difference_ci
from semnav.house_stats import SPLIT_NAMES, split_of
from semnav.outcomes.failures import (
    FAILURE_MODES,
    MAX_WINDOW_COLLISIONS,
    MIN_SPAN_M,
    NEAR_M,
    WINDOW_STEPS,
    classify_row,
    stop_cause,
)
from semnav.outcomes.metrics import EpisodeRecord, soft_spl, spl
from semnav.scoring.schedule import MIN_ANSWERED

log = logging.getLogger(__name__)

SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"
PLOTS_DIR = "plots"
FORMAT_VERSION = 1
MAX_FAILURE_ROWS = 100
"""``summary.md`` lists at most this many failed episodes per agent (``summary.json`` keeps them all)."""

_METRICS: tuple[tuple[str, str], ...] = (
    ("success_rate", "SR"), ("spl", "SPL"), ("soft_spl", "SoftSPL"), ("distance_to_goal", "distance to goal (m)"),
)


def _metric_values(recs: Sequence[EpisodeRecord]) -> dict[str, np.ndarray]:
    return {
        "success_rate": np.array([1.0 if r.success else 0.0 for r in recs]),
        "spl": np.array([spl(r) for r in recs]),
        "soft_spl": np.array([soft_spl(r) for r in recs]),
        "distance_to_goal": np.array([r.distance_to_goal for r in recs], dtype=np.float64),
    }


def _intervals(recs: Sequence[EpisodeRecord]) -> dict[str, Any]:
    vals = _metric_values(recs)
    return {k: bootstrap_ci(vals[k]).as_dict() for k, _ in _METRICS}


def _mean(xs: Sequence[float]) -> float | None:
    a = np.asarray(xs, dtype=np.float64)
    a = a[np.isfinite(a)]
    return round(float(a.mean()), 4) if a.size else None


_USAGE_KEYS = ("calls", "requests", "prompt_tokens", "completion_tokens", "failures", "parse_failures", "retries",
               "cache_hits")


def _vlm_usage(recs: Sequence[EpisodeRecord], prices: PriceTable | None = None) -> dict[str, Any] | None:
    with_usage = [r for r in recs if isinstance((r.extra or {}).get("vlm_usage"), Mapping)]
    if not with_usage:
        return None
    us: list[Mapping[str, Any]] = [(r.extra or {})["vlm_usage"] for r in with_usage]
    tot = {k: int(sum(int(u.get(k, 0) or 0) for u in us)) for k in _USAGE_KEYS}
    n = len(us)
    calls = tot["calls"]
    steps = sum(int(r.steps) for r in with_usage)
    out: dict[str, Any] = {
        "episodes_with_usage": n,
        "totals": tot,
        "calls_per_episode": round(calls / n, 3),
        "calls_per_step": round(calls / steps, 4) if steps else None,
        "tokens_per_episode": round((tot["prompt_tokens"] + tot["completion_tokens"]) / n, 1),
        "cache_hit_rate": round(tot["cache_hits"] / calls, 4) if calls else None,
        "failure_rate": round((tot["failures"] + tot["parse_failures"]) / calls, 4) if calls else None,
    }
    if prices is not None:
        costs, unpriced, models = [], 0, set()
        for r, u in strict_zip(with_usage, us):
            model = (r.extra or {}).get("vlm_model")
            name = model if isinstance(model, str) else None
            price = prices.price_of(name)
            if price is None:
                unpriced += 1
                continue
            models.add(name or ANY_MODEL)
            costs.append(price.cost(u))
        if costs:
            out["cost"] = {"currency": prices.currency, "total": round(sum(costs), 6),
                           "per_episode": round(sum(costs) / len(costs), 6), "episodes_priced": len(costs),
                           "episodes_unpriced": unpriced, "models": sorted(str(m) for m in models)}
    return out


def _scorer_failures(recs: Sequence[EpisodeRecord], usage: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """How many scorer calls fell back (failed or unparsable), or None when none did."""
    if usage is None:
        return None
    tot = usage["totals"]
    fallbacks = tot["failures"] + tot["parse_failures"]
    if fallbacks <= 0:
        return None
    episodes = 0
    for r in recs:
        u = (r.extra or {}).get("vlm_usage")
        if isinstance(u, Mapping) and int(u.get("failures", 0) or 0) + int(u.get("parse_failures", 0) or 0) > 0:
            episodes += 1
    calls = tot["calls"]
    return {"calls": calls, "failures": tot["failures"], "parse_failures": tot["parse_failures"],
            "fallback_rate": round(fallbacks / calls, 4) if calls else None,
            "episodes": episodes, "episodes_with_usage": usage["episodes_with_usage"]}


SCORING_KEYS = ("score_calls", "score_skips_busy", "scores_fused", "scores_fallback", "scores_late", "scores_out")
"""The ``agent_counters`` that say what an agent's value map got from its scorer (see :func:`scoring_summary`)."""


def scoring_summary(recs: Sequence[EpisodeRecord]) -> dict[str, Any] | None:
    """What the value map got from the scorer over ``recs`` (None: no record counts it).

    ``frames_wanted`` are the frames the rule wanted scored (``score_calls`` sent + ``score_skips_busy``
    skipped for want of a free slot); ``answered`` those whose answer was fused (``scores_fused``, on time
    or ``scores_late``) and was one (not ``scores_fallback``), ``answered_share`` their share;
    ``scores_out``: calls still out when an episode ended.
    """
    counted = [r for r in recs if "scores_fused" in ((r.extra or {}).get("agent_counters") or {})]
    if not counted:
        return None
    cs = [(r.extra or {})["agent_counters"] for r in counted]
    tot = {k: int(sum(int(c.get(k, 0) or 0) for c in cs)) for k in SCORING_KEYS}
    wanted = tot["score_calls"] + tot["score_skips_busy"]
    answered = tot["scores_fused"] - tot["scores_fallback"]
    steps = sum(int(r.steps) for r in counted)
    floors = [float((r.extra or {}).get("scoring_min_answered", MIN_ANSWERED)) for r in counted]
    return {"episodes": len(counted), "totals": tot, "frames_wanted": wanted, "answered": answered,
            "answered_share": round(answered / wanted, 4) if wanted else None,
            "asked_per_step": round(tot["score_calls"] / steps, 4) if steps else None,
            "answered_per_step": round(answered / steps, 4) if steps else None,
            "min_answered": max(floors)}


def _shortfall(scoring: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The ``scoring_shortfall`` entry when the answered share is below ``min_answered`` (else None)."""
    if scoring is None or scoring["answered_share"] is None or scoring["answered_share"] >= scoring["min_answered"]:
        return None
    return {"answered_share": scoring["answered_share"], "min_answered": scoring["min_answered"],
            "frames_wanted": scoring["frames_wanted"], "answered": scoring["answered"], **scoring["totals"]}


def shortfall_line(agent: str, f: Mapping[str, Any]) -> str:
    """One line on an agent's ``scoring_shortfall`` entry (``summary.md`` and the CLI's stderr say the same)."""
    return (f"{agent}: the value map got answers for {f['answered']} of the {f['frames_wanted']} frames its rule "
            f"wanted scored ({100 * f['answered_share']:.1f}%, below agent.scoring.min_answered "
            f"{100 * f['min_answered']:.0f}%): {f['score_calls']} asked, {f['score_skips_busy']} skipped while "
            f"max_in_flight calls were out, {f['scores_out']} still out when an episode ended, "
            f"{f['scores_fallback']} fallbacks (no answer), {f['scores_late']} fused late; a slow or throttled "
            "scorer: raise agent.scoring.max_in_flight (with agent.scorer.max_concurrency) or agent.scorer.timeout, "
            "or set agent.scoring.background=off (agent.scoring.min_answered=0 silences this)")


def fallback_line(agent: str, f: Mapping[str, Any]) -> str:
    """One line on an agent's ``scorer_failures`` entry (``summary.md`` and the CLI's stderr say the same)."""
    return (f"{agent}: {f['failures'] + f['parse_failures']} of {f['calls']} scorer calls "
            f"({100 * (f['fallback_rate'] or 0):.1f}%) fell back ({f['failures']} failed, "
            f"{f['parse_failures']} unparsable) in {f['episodes']} of {f['episodes_with_usage']} episodes")


def _target_name(r: EpisodeRecord) -> str:
    return str((r.extra or {}).get("target_name") or "")


def asked(r: EpisodeRecord) -> str:
    """What an episode asked for: its ``target_name`` (the synonym split's words), else its category."""
    return _target_name(r) or r.object_category


def _agent_summary(rows: Sequence[Mapping[str, Any]],
                   prices: PriceTable | None = None) -> dict[str, Any]:
    rows = sorted(rows, key=lambda d: str(d["episode_id"]))
    recs = [EpisodeRecord.from_json(d) for d in rows if not is_error(d)]
    errors = [str(d["episode_id"]) for d in rows if is_error(d)]
    out: dict[str, Any] = {"episodes": len(recs), "errors": len(errors)}
    if errors:
        out["error_episodes"] = errors
    out.update(_intervals(recs))
    out["path_length"] = _mean([r.path_length for r in recs])
    out["steps"] = _mean([float(r.steps) for r in recs])
    out["collisions"] = _mean([float(r.collisions) for r in recs])
    cats: dict[str, Any] = {}
    for c in sorted({asked(r) for r in recs}):
        sub = [r for r in recs if asked(r) == c]
        cats[c] = {"episodes": len(sub), **_intervals(sub)}
    out["per_category"] = cats
    if any(asked(r) not in TARGET_CATEGORIES for r in recs):  # open-vocabulary episodes: the OVON-style splits
        splits: dict[str, Any] = {}
        for name in (*SPLIT_NAMES, None):
            sub = [r for r in recs if split_of(r.object_category, _target_name(r)) == name]
            if sub:
                splits[name or "none"] = {"episodes": len(sub), "categories": len({asked(r) for r in sub}),
                                          **_intervals(sub)}
        out["per_split"] = splits
    modes = [classify_row(d) for d in rows]
    total = len(modes)
    out["failure_modes"] = {m: {"count": modes.count(m), "fraction": round(modes.count(m) / total, 4) if total else None}
                            for m in FAILURE_MODES}
    hints: dict[str, int] = {}
    for r in recs:
        h = (r.extra or {}).get("failure_hint")
        if h and not r.success:
            hints[str(h)] = hints.get(str(h), 0) + 1
    if hints:
        out["failure_hints"] = dict(sorted(hints.items()))
    out["failures"] = [
        {"episode_id": str(d["episode_id"]), "house_id": str(d.get("house_id", "")),
         "object_category": str(d.get("object_category", "")), "outcome": m,
         "cause": str(d.get("error", "")).splitlines()[0] if is_error(d) else stop_cause(d.get("extra") or {}),
         "distance_to_goal": None if is_error(d) or d.get("distance_to_goal") is None
         else round(float(d["distance_to_goal"]), 3),
         "steps": None if is_error(d) else int(d.get("steps", 0))}
        for d, m in strict_zip(rows, modes) if m != "success"]
    usage = _vlm_usage(recs, prices)
    if usage is not None:
        out["vlm_usage"] = usage
    scorer_failures = _scorer_failures(recs, usage)
    if scorer_failures is not None:
        out["scorer_failures"] = scorer_failures
    scoring = scoring_summary(recs)
    if scoring is not None:
        out["scoring"] = scoring
    shortfall = _shortfall(scoring)
    if shortfall is not None:
        out["scoring_shortfall"] = shortfall
    return out


def _comparison(a: str, b: str, ra: Sequence[Mapping[str, Any]], rb: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    da = {str(d["episode_id"]): EpisodeRecord.from_json(d) for d in ra if not is_error(d)}
    db = {str(d["episode_id"]): EpisodeRecord.from_json(d) for d in rb if not is_error(d)}
    common = sorted(set(da) & set(db))
    sa = np.array([1.0 if da[k].success else 0.0 for k in common])
    sb = np.array([1.0 if db[k].success else 0.0 for k in common])
    pa = np.array([spl(da[k]) for k in common])
    pb = np.array([spl(db[k]) for k in common])
    return {
        "reference": a, "other": b, "episodes": len(common),
        "success_rate_diff": paired_difference_ci(sa, sb).as_dict(),
        "spl_diff": paired_difference_ci(pa, pb).as_dict(),
        "other_only_success": int(np.sum((sb > 0) & (sa == 0))),
        "reference_only_success": int(np.sum((sa > 0) & (sb == 0))),
    }


def build_summary(rows: Sequence[Mapping[str, Any]], agents: Sequence[str] | None = None,
                  prices: PriceTable | None = None, set_aside: Sequence[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """The summary of a run's record dicts (episode and error records, any order).

    Args:
        rows: record dicts as read from ``episodes.jsonl``, the run's own (:func:`~semnav.eval.folder.run_records`).
        agents: agent order for tables and comparisons (agents without records are skipped; agents
            not listed follow in name order). Default: name order.
        prices: a price table (:mod:`semnav.eval.cost`): each agent's ``vlm_usage`` gets a ``cost``.
        set_aside: the records left out as not of the run (:attr:`~semnav.eval.folder.RunRecords.set_aside`), kept under
            ``set_aside`` with the lines that say how to repair them.
    """
    by_agent: dict[str, list[Mapping[str, Any]]] = {}
    for d in rows:
        by_agent.setdefault(str(d["agent"]), []).append(d)
    order = [a for a in (agents or []) if a in by_agent]
    order += sorted(a for a in by_agent if a not in order)
    summary: dict[str, Any] = {
        "format": FORMAT_VERSION,
        "bootstrap": {"resamples": RESAMPLES, "confidence": CONFIDENCE, "seed": SEED},
        "failure_thresholds": {"near_m": NEAR_M, "window_steps": WINDOW_STEPS, "min_span_m": MIN_SPAN_M,
                               "max_window_collisions": MAX_WINDOW_COLLISIONS},
        "agents": {a: _agent_summary(by_agent[a], prices) for a in order},
        "comparisons": [_comparison(a, b, by_agent[a], by_agent[b]) for a, b in combinations(order, 2)],
    }
    summary["scorer_failures"] = [a for a in order if "scorer_failures" in summary["agents"][a]]
    summary["scoring_shortfall"] = [a for a in order if "scoring_shortfall" in summary["agents"][a]]
    summary["set_aside"] = {"records": [dict(d) for d in set_aside], "warnings": set_aside_lines(set_aside)}
    timing: dict[str, Any] = {}
    for a in order:
        ex = [d.get("extra") or {} for d in by_agent[a] if not is_error(d)]
        timing[a] = {"agent_ms_per_step": _mean([e.get("agent_ms_per_step", math.nan) for e in ex]),
                     "wall_s_per_episode": _mean([e.get("wall_s", math.nan) for e in ex])}
    summary["timing"] = timing
    return summary


# ----------------------------------------------------------------------------- markdown
def _fmt(iv: Mapping[str, Any], digits: int = 3) -> str:
    if iv.get("mean") is None:
        return "n/a"
    return f"{iv['mean']:.{digits}f} [{iv['lo']:.{digits}f}, {iv['hi']:.{digits}f}]"


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def _warnings(summary: Mapping[str, Any]) -> list[str]:
    """The warnings above the tables of ``summary.md``: records set aside, scorer failures, few scorer answers."""
    lines: list[str] = []
    aside = (summary.get("set_aside") or {}).get("warnings") or []
    if aside:
        lines += [f"**Warning: records set aside.** {RECORDS_FILENAME} holds records that are not of this run; "
                  "they are left out of every figure below:", ""]
        lines += [f"- {w}" for w in aside] + [""]
    marked = [(a, s["scorer_failures"]) for a, s in summary["agents"].items() if s.get("scorer_failures")]
    if marked:
        lines += ["**Warning: scorer failures.** Some frontier scores fell back to the neutral value (no usable "
                  "answer from the scorer); the metrics of these agents rest partly on them:", ""]
        lines += [f"- {fallback_line(a, f)}" for a, f in marked]
        lines += [""]
    short = [(a, s["scoring_shortfall"]) for a, s in summary["agents"].items() if s.get("scoring_shortfall")]
    if short:
        lines += ["**Warning: few scorer answers.** The value map of these agents got answers for too few of the "
                  "frames their rule wanted scored; their metrics rest mostly on its prior:", ""]
        lines += [f"- {shortfall_line(a, f)}" for a, f in short]
        lines += [""]
    return lines


def _split_lines(agents: Mapping[str, Any]) -> list[str]:
    """The per-split table of open-vocabulary runs (none for runs on the six HM3D targets)."""
    rows = [[a, sp, ss["episodes"], ss["categories"]] + [_fmt(ss[k], 2 if k == "distance_to_goal" else 3)
                                                        for k, _ in _METRICS]
            for a, s in agents.items() for sp, ss in (s.get("per_split") or {}).items()]
    if not rows:
        return []
    return ["", "## Per split (OVON-style: `semnav.house_stats`)", ""] + \
        _table(["agent", "split", "episodes", "categories"] + [lab for _, lab in _METRICS], rows)


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """The summary as Markdown tables (main metrics, per category, failure modes, failed episodes with
    their causes, VLM usage, paired comparisons, timing)."""
    b = summary["bootstrap"]
    agents: Mapping[str, Any] = summary["agents"]
    lines = ["# Evaluation summary", "",
             f"Means with {100 * b['confidence']:.0f}% percentile bootstrap intervals ({b['resamples']} resamples, "
             f"seed {b['seed']}). Error records are excluded from the metrics.", ""]
    if summary.get("episode_draw"):
        lines += [f"Episodes: {summary['episode_draw']}.", ""]
    lines += _warnings(summary)
    lines += _table(["agent", "episodes", "errors"] + [lab for _, lab in _METRICS],
                    [[a, s["episodes"], s["errors"]] + [_fmt(s[k], 2 if k == "distance_to_goal" else 3) for k, _ in _METRICS]
                     for a, s in agents.items()])
    lines += _split_lines(agents) + ["", "## Per category", ""]
    lines += _table(["agent", "category", "episodes"] + [lab for _, lab in _METRICS],
                    [[a, c, cs["episodes"]] + [_fmt(cs[k], 2 if k == "distance_to_goal" else 3) for k, _ in _METRICS]
                     for a, s in agents.items() for c, cs in s["per_category"].items()])
    lines += ["", "## Outcomes (failure modes)", "", "Count (share of all episodes, errors included); rules in "
              "`semnav.outcomes.failures`.", ""]
    lines += _table(["agent"] + list(FAILURE_MODES),
                    [[a] + [f"{s['failure_modes'][m]['count']} ({100 * (s['failure_modes'][m]['fraction'] or 0):.0f}%)"
                            for m in FAILURE_MODES] for a, s in agents.items()])
    failed = [(a, f) for a, s in agents.items() for f in (s.get("failures") or [])[:MAX_FAILURE_ROWS]]
    if failed:
        lines += ["", "## Failed episodes", "", "The agent's own stop reason is the cause (its failure hint, else the "
                  f"reason of its last step); at most {MAX_FAILURE_ROWS} per agent here, all in summary.json. "
                  "`semnav report DIR --topdown N` draws them beside the agent's map.", ""]
        lines += _table(["agent", "episode", "house", "target", "outcome", "cause", "distance to goal (m)", "steps"],
                        [[a, f["episode_id"], f["house_id"], f["object_category"], f["outcome"],
                          f["cause"].replace("|", "/") or "-",
                          "n/a" if f["distance_to_goal"] is None else f"{f['distance_to_goal']:.2f}",
                          "n/a" if f["steps"] is None else f["steps"]] for a, f in failed])
        more = [(a, len(s["failures"]) - MAX_FAILURE_ROWS) for a, s in agents.items()
                if len(s.get("failures") or []) > MAX_FAILURE_ROWS]
        lines += [f"- {a}: {k} more in summary.json" for a, k in more]
    usage = {a: s["vlm_usage"] for a, s in agents.items() if "vlm_usage" in s}
    if usage:
        lines += ["", "## VLM usage", ""]
        lines += _table(["agent", "episodes", "calls/episode", "calls/step", "tokens/episode", "requests",
                         "cache hit rate", "failures", "parse failures", "retries"],
                        [[a, u["episodes_with_usage"], u["calls_per_episode"], u.get("calls_per_step"),
                          u["tokens_per_episode"], u["totals"]["requests"], u["cache_hit_rate"],
                          u["totals"]["failures"], u["totals"]["parse_failures"], u["totals"]["retries"]]
                         for a, u in usage.items()])
        costs = {a: u["cost"] for a, u in usage.items() if "cost" in u}
        if costs:
            lines += ["", f"Estimated cost from the run's price table (`{PRICES_JSON}`):", ""]
            lines += _table(["agent", "currency", "per episode", "run total", "episodes priced", "models"],
                            [[a, c["currency"], f"{c['per_episode']:.4f}", f"{c['total']:.4f}",
                              f"{c['episodes_priced']} of {c['episodes_priced'] + c['episodes_unpriced']}",
                              ", ".join(c["models"])] for a, c in costs.items()])
    lines += _scoring_table(agents)
    if summary["comparisons"]:
        lines += ["", "## Paired comparisons (other - reference, same episodes)", ""]
        lines += _table(["reference", "other", "episodes", "SR diff", "SPL diff", "only other succeeded",
                         "only reference succeeded"],
                        [[c["reference"], c["other"], c["episodes"], _fmt(c["success_rate_diff"]), _fmt(c["spl_diff"]),
                          c["other_only_success"], c["reference_only_success"]] for c in summary["comparisons"]])
    lines += _census_markdown(summary.get("targets"))
    timing = summary.get("timing") or {}
    if timing:
        lines += ["", "## Timing (differs between runs)", ""]
        lines += _table(["agent", "agent ms/step", "wall s/episode"],
                        [[a, t["agent_ms_per_step"], t["wall_s_per_episode"]] for a, t in timing.items()])
    errs = [(a, s["error_episodes"]) for a, s in agents.items() if s.get("error_episodes")]
    if errs:
        lines += ["", "## Errors", ""]
        lines += [f"- {a}: {len(ids)} episode(s) crashed: {', '.join(ids[:20])}{' ...' if len(ids) > 20 else ''} "
                  "(tracebacks in episodes.jsonl)" for a, ids in errs]
    return "\n".join(lines) + "\n"


def _scoring_table(agents: Mapping[str, Any]) -> list[str]:
    """The "what the value map got" table of the agents with a ``scoring`` entry (none: no lines)."""
    rows = []
    for a, s in agents.items():
        sc = s.get("scoring")
        if sc is None:
            continue
        t = sc["totals"]
        share = "n/a" if sc["answered_share"] is None else f"{100 * sc['answered_share']:.1f}%"
        rows.append([a, sc["episodes"], sc["frames_wanted"], t["score_calls"], t["score_skips_busy"],
                     t["scores_fused"], t["scores_fallback"], t["scores_late"], t["scores_out"], share])
    if not rows:
        return []
    return ["", "## Scorer answers", "", "What the value map got: the frames its rule wanted scored, those sent, "
            "those skipped while `max_in_flight` calls were out, the values fused (of them, fallbacks that were no "
            "answer, and late ones), the calls still out when an episode ended, and the share of the wanted frames "
            "answered (`agent.scoring.*`, docs/vlm-economy.md).", "",
            *_table(["agent", "episodes", "frames wanted", "asked", "skipped (no free slot)", "fused", "fallbacks",
                     "late", "out at episode end", "answered share"], rows)]


# ----------------------------------------------------------------------------- files
def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (:func:`semnav.atomic.write_atomic`: no temporary file is left when it fails, and
    the error names ``path``)."""
    write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_text(path: Path, text: str) -> None:
    """Write text atomically (:func:`semnav.atomic.write_atomic`)."""
    write_atomic(path, text)


def write_report(run_dir: Path, agents: Sequence[str] | None = None, plots: bool = True) -> dict[str, Any]:
    """Rebuild ``summary.json``, ``summary.md`` and (optionally) ``plots/*.png`` from ``episodes.jsonl``.

    Reads the record file without repairing it (safe while an evaluation appends to it); only the
    run's own records count (:func:`run_records`: the others are set aside with a warning). The
    folder's ``prices.json`` (:mod:`semnav.eval.cost`), if any, prices the VLM usage.

    Args:
        run_dir: the run folder.
        agents: the run's agents in order; default: those of ``config.json``, else every agent, by name.
        plots: also draw the bar charts.

    Returns:
        The summary dict.

    Raises:
        SemNavError: no record file, or it is corrupted.
    """
    run_dir = Path(run_dir)
    recs = run_records(run_dir, agents)
    recs.warn(run_dir)
    summary = summary_of(run_dir, recs)
    write_json(run_dir / SUMMARY_JSON, summary)
    write_text(run_dir / SUMMARY_MD, summary_markdown(summary))
    if plots and summary["agents"]:
        from semnav.viz.report_plots import save_report_plots

        save_report_plots(summary, run_dir / PLOTS_DIR)
    return summary


def summary_of(run_dir: Path, recs: RunRecords) -> dict[str, Any]:
    """The summary of a run folder's own records (:func:`~semnav.eval.folder.run_records`), priced with its ``prices.json``, with
    ``episode_draw`` (how the episodes were chosen) when ``config.json`` says."""
    summary = build_summary(recs.rows, recs.agents, prices=run_prices(run_dir), set_aside=recs.set_aside)
    draw = config_value(run_dir, "episode_draw")
    if isinstance(draw, str) and draw:
        summary["episode_draw"] = draw
    census = _read_census(run_dir)
    if census is not None:
        summary["targets"] = census
    return summary


def _read_census(run_dir: Path) -> dict[str, Any] | None:
    """The totals of the folder's ``targets.json`` (the census of an open-vocabulary run's targets,
    :mod:`semnav.datasets.ovon`) and its categories with small success regions (None: no such file)."""
    from semnav.datasets.ovon import TARGETS_JSON

    p = run_dir / TARGETS_JSON
    if not p.is_file():
        return None
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
        per = d["per_category"]
        small = sorted((c for c, v in per.items() if v["median_region_m2"] is not None
                        and v["median_region_m2"] < d["small_region_m2"]), key=lambda c: per[c]["median_region_m2"])
        return {k: d[k] for k in ("targets", "houses", "categories_present", "instances", "without_view_point",
                                  "unreachable", "small_region_m2")} | {
            "small_regions": {c: per[c]["median_region_m2"] for c in small}}
    except (ValueError, KeyError, TypeError) as e:
        log.warning("%s: not read (%s)", p, e)
        return None


def _census_markdown(t: Mapping[str, Any] | None) -> list[str]:
    if not t:
        return []
    lost = t["without_view_point"] + t["unreachable"]
    lines = ["", "## Targets", "", f"`--targets {t['targets']}`: {t['categories_present']} categories held by the "
             f"{t['houses']} houses sampled; {lost} of {t['instances']} instances have no reachable view point "
             f"({t['without_view_point']} none at all) and are never asked for."]
    if t["small_regions"]:
        lines += ["", f"Categories whose median success region is under {t['small_region_m2']} m² (few places to "
                  "stop from which the object is seen): " + ", ".join(f"{c} ({m:.2f} m²)"
                                                                      for c, m in t["small_regions"].items()) + "."]
    return lines


def strip_timing(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The summary without its run-dependent ``timing`` section (for comparisons)."""
    return {k: v for k, v in summary.items() if k != "timing"}


__all__ = ["CONFIG_JSON", "EPISODES_FILENAME", "PLOTS_DIR", "SCORING_KEYS", "SUMMARY_JSON", "SUMMARY_MD", "build_summary",
           "fallback_line", "run_agents", "scoring_summary", "shortfall_line", "strip_timing", "summary_markdown",
           "summary_of", "write_json", "write_report", "write_text"]
