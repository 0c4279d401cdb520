"""Sweeps: agents over a grid of ``agent.*`` settings, all on the same episodes, in one evaluation.

``semnav sweep --agent A --agent B --grid agent.scorer.noise_sigma=0,0.1,0.2`` expands every agent
label ``L`` and every point of the grid (the cartesian product of the ``--grid`` axes) into one label
of an ordinary evaluation (:func:`semnav.eval.evaluate.run_eval`), ``L.<setting>``, whose own
overrides are ``L``'s plus the point's; ``<setting>`` joins ``NAME-VALUE`` per axis with ``.``
(``semnav.noise_sigma-0.1``, ``semnav.noise_sigma-0.1.success_cost-2``), ``NAME`` the last part of the
key (more parts, joined by ``_``, when two keys end alike). Resume, workers, error records,
``summary.md``, ``plots/`` and ``semnav report`` work as for ``eval``, and every setting sees the same
episodes, so the paired comparisons of the summary hold between the agents at each setting. (As for
any label, each label's per-episode seed derives from the label: Python's and numpy's global
generators differ between settings; the simulated scorer draws its noise from its own ``scorer.seed``.)

Only ``agent.*`` keys can be swept: a ``sim.*`` or ``sampler.*`` value changes the environment or the
episodes themselves, which one evaluation (one env, one episode set) cannot hold; run one ``eval``
per value instead (``semnav compare`` pairs the folders and plots SR and SPL against the value;
docs/noise.md shows the loop for the ``sim.noise.*`` multipliers). Every agent of a sweep must take every grid key, and neither ``--set`` nor the
agent's own overrides may set a swept key (the grid would silently win).

The folder gets, besides an evaluation's files:

* ``sweep.json``: the grid (keys and values in order), the agents, the settings and, per label, its
  agent and setting; a resume with another grid is refused unless ``force`` (which keeps the old grid
  under ``previous``); agents may be added as in ``eval``;
* ``sweep.md``: one row per agent x setting (SR and SPL with the summary's intervals, episodes,
  errors), then per setting the paired differences (other agent - first agent) of the summary;
* ``sweep.png``: SR and SPL against the grid values, one line per agent, whiskers at the intervals
  (the swept value on the x axis when there is one numeric key; one position per setting otherwise).

:func:`write_sweep_report` rebuilds ``sweep.md`` and ``sweep.png`` from the folder.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from semnav._compat import strict_zip
from semnav.atomic import atomic_open
from semnav.config import merge
from semnav.errors import ConfigError, SemNavError
from semnav.eval.agents import AgentSpec, resolve_specs
from semnav.eval.run_config import RunConfig

SWEEP_JSON = "sweep.json"
SWEEP_MD = "sweep.md"
SWEEP_PNG = "sweep.png"
FORMAT_VERSION = 1

_PART = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")
_ENV_SECTIONS = {"sim": "the simulator", "sampler": "the episodes"}


# ----------------------------------------------------------------------------- the grid
@dataclass(frozen=True)
class GridAxis:
    """One ``--grid KEY=V1,V2,...``: a dotted ``agent.*`` key and its values (parsed like ``--set``)."""

    key: str
    values: tuple[Any, ...]

    @property
    def path(self) -> tuple[str, ...]:
        """The key's parts below ``agent`` (``("scorer", "noise_sigma")``)."""
        return tuple(self.key.split(".")[1:])

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "values": list(self.values)}


def _parse_value(text: str, where: str) -> Any:
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"{where}: value {text!r} cannot be parsed ({str(e).splitlines()[0]})") from None
    if isinstance(value, (Mapping, list)):
        raise ConfigError(f"{where}: value {text!r} is not a number, boolean, null or string")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where}: value {text!r} is not a finite number")
    if not isinstance(value, (str, int, float, bool, type(None))):
        value = text  # a YAML date or the like: the text itself
    return value


def parse_grid(text: str) -> GridAxis:
    """``agent.KEY=V1,V2,...`` as a :class:`GridAxis` (values YAML-parsed like ``--set`` values).

    Raises:
        ConfigError: not ``KEY=VALUES``, a key outside ``agent.*`` (``sim.*`` / ``sampler.*`` with the
            reason), an empty or repeated value, a value that is a list or mapping or not finite.
    """
    key, eq, raw = text.partition("=")
    key = key.strip()
    where = f"--grid {text!r}"
    if not eq or not key:
        raise ConfigError(f"{where}: expected agent.KEY=V1,V2,... (e.g. agent.scorer.noise_sigma=0,0.1,0.2)")
    parts = key.split(".")
    if parts[0] in _ENV_SECTIONS:
        raise ConfigError(f"{where}: only agent.* settings can be swept; {parts[0]}.* changes "
                          f"{_ENV_SECTIONS[parts[0]]}, and a sweep runs every setting on the same episodes in the "
                          "same simulator (run one `semnav eval` per value instead; `semnav compare` pairs the folders, "
                          "docs/noise.md shows the loop)")
    if parts[0] != "agent" or len(parts) < 2:
        raise ConfigError(f"{where}: the key must be an agent setting, agent.KEY (e.g. agent.scorer.noise_sigma)")
    bad = [p for p in parts[1:] if not _PART.match(p)]
    if bad:
        raise ConfigError(f"{where}: key part {bad[0]!r} is not a setting name (letters, digits, _)")
    pieces = [p.strip() for p in raw.split(",")]
    if not raw.strip() or any(not p for p in pieces):
        raise ConfigError(f"{where}: expected one or more comma-separated values, with none empty")
    values = tuple(_parse_value(p, where) for p in pieces)
    seen: set[str] = set()
    for p, v in strict_zip(pieces, values):
        j = json.dumps(v)
        if j in seen:
            raise ConfigError(f"{where}: value {p!r} is given twice")
        seen.add(j)
    return GridAxis(key, values)


def parse_grids(texts: Sequence[str]) -> tuple[GridAxis, ...]:
    """Every ``--grid``; refuses none, a key given twice and overlapping keys (one inside the other)."""
    if not texts:
        raise ConfigError("a sweep needs at least one --grid agent.KEY=V1,V2,...")
    axes = tuple(parse_grid(t) for t in texts)
    for a, b in itertools.combinations(axes, 2):
        if a.path == b.path:
            raise ConfigError(f"--grid key {a.key} is given twice: give all its values in one --grid")
        n = min(len(a.path), len(b.path))
        if a.path[:n] == b.path[:n]:
            raise ConfigError(f"--grid keys {a.key} and {b.key} overlap (one holds the other): sweep either")
    return axes


def value_text(value: Any) -> str:
    """How a grid value is written in tables and labels: strings as they are, the rest as JSON (``true``, ``null``)."""
    return value if isinstance(value, str) else json.dumps(value)


def axis_names(axes: Sequence[GridAxis]) -> list[str]:
    """Short names of the axes in labels: a key's last part, or as many of its last parts (joined by ``_``)
    as tell it from the other keys (``scorer_noise_sigma`` beside ``detector_noise_sigma``)."""
    names = []
    for a in axes:
        others = [b.path for b in axes if b is not a]
        k = next((k for k in range(1, len(a.path) + 1) if all(o[-k:] != a.path[-k:] for o in others)), len(a.path))
        names.append("_".join(a.path[-k:]))
    return names if len(set(names)) == len(names) else ["_".join(a.path) for a in axes]


@dataclass(frozen=True)
class Setting:
    """One point of the grid: its name in labels and its value per key (in grid order)."""

    name: str
    values: Mapping[str, Any]

    def overrides(self) -> dict[str, Any]:
        """The point as nested overrides relative to ``agent.`` (``{"scorer": {"noise_sigma": 0.1}}``)."""
        out: dict[str, Any] = {}
        for key, v in self.values.items():
            node: Any = v
            for part in reversed(key.split(".")[1:]):
                node = {part: node}
            out = merge(out, node)
        return out


def grid_settings(axes: Sequence[GridAxis]) -> list[Setting]:
    """The cartesian product of the axes, the last axis varying fastest.

    Raises:
        ConfigError: two values of an axis that give the same text in labels (``a/b`` and ``a:b``).
    """
    names = axis_names(axes)
    for a in axes:
        texts = [_UNSAFE.sub("_", value_text(v)) for v in a.values]
        if len(set(texts)) != len(texts):
            raise ConfigError(f"--grid {a.key}: values {list(a.values)} give the same label text {texts}; "
                              "use values that differ in letters, digits or _ . + -")
    out = []
    for point in itertools.product(*(a.values for a in axes)):
        name = ".".join(f"{n}-{_UNSAFE.sub('_', value_text(v))}" for n, v in strict_zip(names, point))
        out.append(Setting(name, {a.key: v for a, v in strict_zip(axes, point)}))
    return out


def sweep_size(agents: int, axes: Sequence[GridAxis]) -> tuple[int, str]:
    """The number of labels of a sweep (agents x the grid's points) and how it multiplies, in words
    (``"2 agents x 3 x 4 settings"``), counted without making them.

    >>> sweep_size(2, [GridAxis("agent.a", (1, 2, 3)), GridAxis("agent.b", (1, 2, 3, 4))])
    (24, '2 agents x 3 x 4 settings')
    """
    points = math.prod(len(a.values) for a in axes)
    sizes = " x ".join(str(len(a.values)) for a in axes)
    return agents * points, f"{agents} agent{'s' if agents != 1 else ''} x {sizes} setting{'s' if points != 1 else ''}"


# ----------------------------------------------------------------------------- labels
@dataclass(frozen=True)
class Sweep:
    """A sweep: its grid, the user's agent labels, the settings, and per evaluation label its agent and setting."""

    axes: tuple[GridAxis, ...]
    agents: tuple[str, ...]
    settings: tuple[Setting, ...]
    labels: Mapping[str, tuple[str, Setting]]

    def definition(self) -> dict[str, Any]:
        """The content of ``sweep.json``."""
        return {
            "format": FORMAT_VERSION,
            "grid": [a.as_dict() for a in self.axes],
            "agents": list(self.agents),
            "settings": [{"name": s.name, "values": dict(s.values)} for s in self.settings],
            "labels": {lab: {"agent": a, "setting": s.name, "values": dict(s.values)}
                       for lab, (a, s) in self.labels.items()},
        }


def _lookup(nested: Mapping[str, Any], path: Sequence[str]) -> bool:
    node: Any = nested
    for p in path:
        if not isinstance(node, Mapping) or p not in node:
            return False
        node = node[p]
    return True


def expand(run_config: RunConfig, agents: Sequence[str], axes: Sequence[GridAxis]) -> tuple[RunConfig, Sweep]:
    """The run config whose ``agents`` section holds one label per agent x setting, and the :class:`Sweep`.

    Labels are agent-major (every setting of the first agent, then the next agent's), so in the
    summary's pairs the first agent is the reference of each comparison at a setting.

    Args:
        run_config: a :class:`~semnav.eval.run_config.RunConfig` whose ``agents`` section holds ``agents``.
        agents: the user's agent labels, in order.
        axes: the grid.

    Raises:
        ConfigError: an agent without a grid key's section, a swept key that ``--set`` or the agent
            itself also sets, a label that does not fit the label rules or repeats.
    """
    from semnav.agents import agent_keys

    specs: Mapping[str, Any] = run_config.agents
    glob: Mapping[str, Any] = run_config.agent
    settings = grid_settings(axes)
    for a in axes:
        if _lookup(glob, a.path):
            raise ConfigError(f"{a.key} is both in --set and in --grid; the grid sets it for every setting")
    out: list[AgentSpec] = []
    labels: dict[str, tuple[str, Setting]] = {}
    for label in agents:
        variant = str(specs[label]["variant"])
        own = dict(specs[label].get("set") or {})
        for a in axes:
            if a.path[0] not in agent_keys(variant):
                raise ConfigError(f"agent {label} ({variant}) has no setting agent.{a.path[0]}: every agent of a "
                                  f"sweep takes every grid key (run {label} with `semnav eval`)")
            if _lookup(own, a.path):
                raise ConfigError(f"agent {label} sets {a.key[len('agent.'):]} itself, and --grid sweeps it; "
                                  "drop one of the two")
        for s in settings:
            name = f"{label}.{s.name}"
            if name in labels or name in agents:
                raise ConfigError(f"sweep label {name!r} (agent {label}, setting {s.name}) is also another agent's "
                                  "or setting's label; rename that agent")
            out.append(AgentSpec(name, variant, merge(own, s.overrides())))  # checks the label's characters
            labels[name] = (label, s)
    resolved = resolve_specs(out, glob)
    return replace(run_config, agents=resolved), Sweep(tuple(axes), tuple(agents), tuple(settings), labels)


# ----------------------------------------------------------------------------- sweep.json
def _grid_text(grid: Sequence[Mapping[str, Any]]) -> str:
    return " ".join(f"{g['key']}={','.join(value_text(v) for v in g['values'])}" for g in grid)


def read_definition(out_dir: Path) -> dict[str, Any] | None:
    """``sweep.json`` of a folder (None when absent).

    Raises:
        SemNavError: it cannot be read or is not a sweep definition.
    """
    p = Path(out_dir) / SWEEP_JSON
    if not p.is_file():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise SemNavError(f"{p}: cannot read the sweep definition ({e})") from None
    if not isinstance(data, dict) or not all(k in data for k in ("grid", "agents", "settings", "labels")):
        raise SemNavError(f"{p}: not a sweep definition (no grid, agents, settings or labels)")
    return data


def merged_definition(out_dir: Path, sweep: Sweep, force: bool) -> dict[str, Any]:
    """What ``sweep.json`` becomes for this invocation, checked against the folder's (nothing written).

    The same grid: the agents and labels of both, the folder's first. Another grid: refused, unless
    ``force`` (then this sweep's definition, the old grid kept under ``previous``).

    Raises:
        SemNavError: another grid (without ``force``), an unreadable ``sweep.json`` (without ``force``).
    """
    new = json.loads(json.dumps(sweep.definition()))
    try:
        old = read_definition(out_dir)
    except SemNavError:
        if not force:
            raise
        old = None
    if old is None:
        return new
    if old["grid"] != new["grid"]:
        if not force:
            raise SemNavError(f"{out_dir} holds a sweep over another grid ({_grid_text(old['grid'])} -> "
                              f"{_grid_text(new['grid'])}); use another --out, or --force to sweep there anyway")
        previous = list(old.get("previous") or []) + [{"grid": old["grid"], "agents": old["agents"]}]
        return dict(new, previous=previous)
    out = dict(new)
    out["agents"] = list(dict.fromkeys([*old["agents"], *new["agents"]]))
    out["labels"] = {**old["labels"], **new["labels"]}
    order = {a: i for i, a in enumerate(out["agents"])}
    setting_order = {s["name"]: i for i, s in enumerate(new["settings"])}
    out["labels"] = dict(sorted(out["labels"].items(),
                                key=lambda kv: (order.get(kv[1]["agent"], len(order)),
                                                setting_order.get(kv[1]["setting"], len(setting_order)))))
    if old.get("previous"):
        out["previous"] = old["previous"]
    return out


def run_sweep(plan: Any, sweep: Sweep, starting: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run (or resume) the evaluation of a sweep and write ``sweep.json``, ``sweep.md``, ``sweep.png``.

    Everything is checked before anything is written: the agents are built, the folder is checked as
    :func:`~semnav.eval.evaluate.run_eval` checks it, and ``sweep.json`` against the grid, all under the
    folder's lock, which is held until the sweep's outputs are written.

    Args:
        plan: the evaluation (an :class:`~semnav.eval.evaluate.EvalPlan` of the sweep's labels).
        sweep: the grid and its labels.
        starting: called once everything is checked, just before the first write (the command says the
            sweep's size there).

    Returns:
        The evaluation's summary.
    """
    from semnav.eval.evaluate import _check_folder, folder_errors, lock_folder, run_eval
    from semnav.eval.report import write_json

    for name in plan.agents:  # bad overrides: one clear error before the folder is touched
        plan.agent_factory(name, plan.run_config)
    out = Path(plan.out_dir)
    with lock_folder(out):
        _check_folder(plan)  # the evaluation's own checks, before sweep.json is written
        definition = merged_definition(out, sweep, plan.force)
        if starting is not None:
            starting()
        with folder_errors(out):
            write_json(out / SWEEP_JSON, definition)
        summary = run_eval(plan)
        with folder_errors(out):
            write_sweep_report(out, summary)
    return summary


# ----------------------------------------------------------------------------- the report
def _negated(iv: Mapping[str, Any]) -> dict[str, Any]:
    def neg(x: Any) -> Any:
        return None if x is None else -x

    return {"mean": neg(iv.get("mean")), "lo": neg(iv.get("hi")), "hi": neg(iv.get("lo")), "n": iv.get("n")}


def paired(summary: Mapping[str, Any], reference: str, other: str) -> dict[str, Any] | None:
    """The summary's paired comparison ``other - reference`` (either order in the summary), or None."""
    for c in summary.get("comparisons") or []:
        if c["reference"] == reference and c["other"] == other:
            return dict(c)
        if c["reference"] == other and c["other"] == reference:
            return {"reference": reference, "other": other, "episodes": c["episodes"],
                    "success_rate_diff": _negated(c["success_rate_diff"]), "spl_diff": _negated(c["spl_diff"]),
                    "other_only_success": c["reference_only_success"],
                    "reference_only_success": c["other_only_success"]}
    return None


_NONE = {"mean": None, "lo": None, "hi": None, "n": 0}


def _cell(value: Any) -> str:
    return value_text(value).replace("|", "/")


def sweep_rows(summary: Mapping[str, Any], definition: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per label of the sweep, agent-major: agent, setting values, label, episodes, errors, SR and SPL."""
    agents: Mapping[str, Any] = summary.get("agents") or {}
    rows = []
    for label, entry in definition["labels"].items():
        s = agents.get(label) or {}
        rows.append({"agent": entry["agent"], "setting": entry["setting"], "values": entry["values"], "label": label,
                     "episodes": int(s.get("episodes", 0)), "errors": int(s.get("errors", 0)),
                     "success_rate": s.get("success_rate", _NONE), "spl": s.get("spl", _NONE)})
    return rows


def sweep_markdown(summary: Mapping[str, Any], definition: Mapping[str, Any]) -> str:
    """``sweep.md``: the table per agent x setting, then the paired differences against the first agent."""
    from semnav.eval.report import _fmt, _table

    keys = [g["key"] for g in definition["grid"]]
    cols = [k[len("agent."):] for k in keys]
    b = summary.get("bootstrap") or {}
    conf = 100 * float(b.get("confidence", 0.95))
    lines = ["# Sweep", "", f"Grid: `{_grid_text(definition['grid'])}`; agents: {', '.join(definition['agents'])}. "
             "Every setting ran on the same episodes. Means with "
             f"{conf:.0f}% percentile bootstrap intervals ({b.get('resamples', '?')} resamples, as in summary.md); "
             "error records are excluded from the metrics.", ""]
    rows = sweep_rows(summary, definition)
    lines += _table(["agent", *cols, "label", "episodes", "errors", "SR", "SPL"],
                    [[r["agent"], *(_cell(r["values"].get(k)) for k in keys), r["label"], r["episodes"], r["errors"],
                      _fmt(r["success_rate"]), _fmt(r["spl"])] for r in rows])
    agents = [a for a in definition["agents"] if any(r["agent"] == a for r in rows)]
    if len(agents) > 1:
        ref = agents[0]
        by = {(r["agent"], r["setting"]): r["label"] for r in rows}
        diffs = []
        for s in definition["settings"]:
            if (ref, s["name"]) not in by:
                continue
            for other in agents[1:]:
                if (other, s["name"]) not in by:
                    continue
                c = paired(summary, by[(ref, s["name"])], by[(other, s["name"])])
                if c is None:
                    continue
                diffs.append([*(_cell(s["values"].get(k)) for k in keys), other, c["episodes"],
                              _fmt(c["success_rate_diff"]), _fmt(c["spl_diff"]), c["other_only_success"],
                              c["reference_only_success"]])
        if diffs:
            lines += ["", f"## Paired differences (other - {ref}, same setting, same episodes)", ""]
            lines += _table([*cols, "other", "episodes", "SR diff", "SPL diff", "only other succeeded",
                             f"only {ref} succeeded"], diffs)
    return "\n".join(lines) + "\n"


def _numeric_axis(definition: Mapping[str, Any]) -> bool:
    grid = definition["grid"]
    return len(grid) == 1 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in grid[0]["values"])


def save_sweep_plot(summary: Mapping[str, Any], definition: Mapping[str, Any], path: Path) -> Path:
    """``sweep.png``: SR and SPL (two panels) per setting, one line per agent, whiskers at the intervals."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = sweep_rows(summary, definition)
    settings = [s["name"] for s in definition["settings"]]
    numeric = _numeric_axis(definition)
    if numeric:
        x = np.array([float(v) for v in definition["grid"][0]["values"]], dtype=np.float64)
        span = float(x.max() - x.min()) or 1.0
        step = 0.012 * span
    else:
        x = np.arange(len(settings), dtype=np.float64)
        step = 0.06
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    b = summary.get("bootstrap") or {}
    conf = 100 * float(b.get("confidence", 0.95))
    fig = Figure(figsize=(max(9.0, 4.0 + 0.9 * len(settings)), 4.2), dpi=110)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, 2, i + 1) for i in range(2)]
    for ax, (metric, title) in strict_zip(axes, (("success_rate", "SR"), ("spl", "SPL"))):
        for i, a in enumerate(agents):
            by = {r["setting"]: r[metric] for r in rows if r["agent"] == a}

            def get(k: str, name: str, by: Mapping[str, Any] = by) -> float:
                v = (by.get(name) or {}).get(k)
                return float(v) if v is not None else float("nan")

            mean = np.array([get("mean", n) for n in settings])
            lo = np.array([get("lo", n) for n in settings])
            hi = np.array([get("hi", n) for n in settings])
            err = np.vstack([np.nan_to_num(mean - lo), np.nan_to_num(hi - mean)])
            ax.errorbar(x + (i - (len(agents) - 1) / 2) * step, mean, yerr=err, marker="o", capsize=3, label=a)
        if numeric:
            ax.set_xlabel(definition["grid"][0]["key"])
        else:
            ticks = [", ".join(f"{k[len('agent.'):]}={value_text(v)}" for k, v in s["values"].items())
                     for s in definition["settings"]]
            ax.set_xticks(x)
            rot = len(settings) > 3 or max(len(t) for t in ticks) > 20
            ax.set_xticklabels(ticks, rotation=30 if rot else 0, ha="right" if rot else "center", fontsize=8)
        ax.set_ylim(-0.02, 1.05)
        ax.grid(alpha=0.3)
        ax.set_title(f"{title} ({conf:.0f}% bootstrap intervals)")
    axes[0].legend(fontsize=8)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", bbox_inches="tight")
    return path


def write_sweep_report(out_dir: Path, summary: Mapping[str, Any] | None = None) -> list[Path]:
    """Write ``sweep.md`` and ``sweep.png`` of a sweep folder from ``sweep.json`` and the summary.

    Args:
        out_dir: the sweep folder.
        summary: the evaluation's summary; default: rebuilt from ``episodes.jsonl`` (nothing else is written).

    Returns:
        The paths written.

    Raises:
        SemNavError: no ``sweep.json`` (not a sweep folder) or no records.
    """
    from semnav.eval.folder import run_records
    from semnav.eval.report import summary_of, write_text

    out = Path(out_dir)
    definition = read_definition(out)
    if definition is None:
        raise SemNavError(f"{out}: no {SWEEP_JSON} (not a sweep folder?)")
    if summary is None:
        summary = summary_of(out, run_records(out))
    write_text(out / SWEEP_MD, sweep_markdown(summary, definition))
    return [out / SWEEP_MD, save_sweep_plot(summary, definition, out / SWEEP_PNG)]


__all__ = ["SWEEP_JSON", "SWEEP_MD", "SWEEP_PNG", "GridAxis", "Setting", "Sweep", "axis_names", "expand",
           "grid_settings", "merged_definition", "paired", "parse_grid", "parse_grids", "read_definition", "run_sweep",
           "save_sweep_plot", "sweep_markdown", "sweep_rows", "sweep_size", "value_text", "write_sweep_report"]
