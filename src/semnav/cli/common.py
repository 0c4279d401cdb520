"""What the commands share: exit statuses, signals as interrupts, the run config of ``--set``, agents, plans.

Every error a user can cause ends in one clear line on stderr and exit status 2 (see :mod:`semnav.cli`).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Iterator, Mapping
from dataclasses import replace
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

from semnav.config import parse_overrides
from semnav.errors import SemNavError
from semnav.eval.run_config import RunConfig
from semnav.limits import LimitsConfig, usable_cores
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseSource

if TYPE_CHECKING:
    from semnav.eval.evaluate import EvalPlan

log = logging.getLogger("semnav")


EXIT_ALL_ERRORED = 1
"""Exit status of an ``eval`` in which every episode of an agent ended in an error record."""


EXIT_USAGE = 2
"""Exit status of a user-facing error (one line on stderr)."""


ERROR_PREFIX = "semnav: error: "
"""How an error line on stderr starts (a command's last line when it fails)."""


MOST_ERRORED_FRACTION = 0.5
"""Above this fraction of error records for an agent, ``eval`` prints a warning line."""


TERMINATION_SIGNALS: tuple[str, ...] = ("SIGTERM", "SIGHUP")
"""Signals that stop a command the way SIGINT (Ctrl-C) does (names; those absent on a platform are skipped)."""


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP so that they unwind like SIGINT (pool stopped, lock freed)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


_received: list[int] = []
"""Termination signals received inside :func:`termination_as_interrupt` (the first one decides the exit status)."""


def termination_signal(interrupt: KeyboardInterrupt) -> int | None:
    """The termination signal behind ``interrupt``, or None for a plain SIGINT.

    A library may replace our :class:`Terminated` by a plain ``KeyboardInterrupt`` on its way out (``ray.get``
    and ``ray.wait`` do when the signal lands inside them), so the handler also records the signal here.
    """
    if isinstance(interrupt, Terminated):
        return interrupt.signum
    return _received[0] if _received else None


@contextlib.contextmanager
def termination_as_interrupt() -> Iterator[None]:
    """While inside, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread (like SIGINT's KeyboardInterrupt).

    The first signal raises; the handler then goes back to the default action, so a second one ends the
    process at once (workers still exit with their parent; see :mod:`semnav.eval.worker`). A SIGINT that the
    process inherited as ignored (a background job of a script, some supervisors: Python then leaves it
    ignored) raises KeyboardInterrupt again, so ``kill -INT``, ``timeout -s INT`` and ``ros2 launch`` stop a
    command the way Ctrl-C does, with its records kept.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old_int = signal.getsignal(signal.SIGINT)
    if old_int is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def handler(signum: int, frame: FrameType | None) -> None:
        signal.signal(signum, signal.SIG_DFL)
        _received.append(signum)
        raise Terminated(signum)

    _received.clear()
    old: dict[int, Any] = {}
    for name in TERMINATION_SIGNALS:
        if name in signal.Signals.__members__:  # SIGHUP, SIGBREAK: one platform's only
            old[signal.Signals[name]] = signal.signal(signal.Signals[name], handler)
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        if old_int is signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def config_errors() -> Iterator[None]:
    """Report a ``ValueError`` of the config layer as a one-line :class:`SemNavError` (``ConfigError`` is one)."""
    try:
        yield
    except SemNavError:
        raise
    except ValueError as e:
        raise SemNavError(one_line(e)) from e


def run_config(sets: list[str]) -> RunConfig:
    """The :class:`~semnav.eval.run_config.RunConfig` of ``--set KEY=VALUE`` items (its ``agents`` section empty)."""
    with config_errors():
        return RunConfig.from_overrides(parse_overrides(sets))


def with_agents(cfg: RunConfig, agent_args: list[str] | None, agents_file: str | None,
                 default: str) -> tuple[RunConfig, list[str]]:
    """The run config with its ``agents`` section from ``--agent`` specs and ``--agents FILE``; the labels."""
    from semnav.eval.agents import AgentSpec, load_agents_file, resolve_specs

    with config_errors():
        specs = [AgentSpec.parse(a) for a in (agent_args or [])]
        if agents_file:
            specs += load_agents_file(agents_file)
    if not specs:
        specs = [AgentSpec(default, default)]
    seen: dict[str, AgentSpec] = {}
    for s in specs:
        if s.label in seen and seen[s.label] == s:
            continue  # the same --agent twice: once
        if s.label in seen:
            raise SemNavError(f"agent label {s.label!r} is given twice with different settings")
        seen[s.label] = s
    with config_errors():
        resolved = resolve_specs(list(seen.values()), cfg.agent)
    return replace(cfg, agents=resolved), list(seen)


def check_counts(episodes: int | None, workers: int | None = None, save_videos: int | None = None) -> None:
    """Refuse ``--episodes`` or ``--workers`` below 1 and ``--save-videos`` below 0 (None: not given)."""
    for flag, v, low in (("--episodes", episodes, 1), ("--workers", workers, 1), ("--save-videos", save_videos, 0)):
        if v is not None and v < low:
            raise SemNavError(f"{flag} must be >= {low}, got {v}")


def check_run_options(args: argparse.Namespace) -> None:
    """The counts and ``--ray-*`` options of ``eval`` / ``sweep`` (:func:`add_run_options`), refused before
    anything runs."""
    check_counts(args.episodes, args.workers, args.save_videos)
    ray_options(args)  # --ray-* without --backend ray, or a bad value
    if args.workers and args.backend == "process":
        check_workers(args.workers, run_config(args.set).limits)


def check_workers(workers: int, limits: LimitsConfig) -> None:
    """Refuse more process workers than ``limits.workers_per_core`` a core; warn when they are more than the cores."""
    cores = usable_cores()
    if limits.check_workers(workers, cores):
        log.warning("--workers %d is more than the %d CPU core%s this process may use: the workers share them (each "
                    "episode runs slower; the results are the same)", workers, cores, "s" if cores != 1 else "")


def seed_value(text: str) -> int:
    """The argparse type of ``--seed``: an integer >= 0 (numpy's seeds), else a one-line usage error (exit 2)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0 (a seed of numpy's generator), got {value}")
    return value


RAY_FLAGS: tuple[str, ...] = ("ray_address", "ray_cpus_per_episode", "ray_gpus_per_episode")
"""The ``--ray-*`` options of ``eval`` and ``sweep`` (argparse names); they go with ``--backend ray``."""


def ray_options(args: argparse.Namespace) -> Any:
    """The :class:`~semnav.eval.ray_backend.RayOptions` of ``--backend ray`` and its ``--ray-*`` options (``None``
    with another backend), ``--workers N`` as the number of actors (absent: as many as the cluster fits).

    Raises:
        SemNavError: a ``--ray-*`` option without ``--backend ray``, or a value Ray cannot take.
    """
    values = (args.ray_address, args.ray_cpus_per_episode, args.ray_gpus_per_episode)
    given = [name for name, v in zip(RAY_FLAGS, values) if v is not None]
    if args.backend != "ray":
        if given:
            flags = ", ".join(f"--{name.replace('_', '-')}" for name in given)
            raise SemNavError(f"{flags} go{'es' if len(given) == 1 else ''} with --backend ray")
        return None
    from semnav.eval.ray_backend import RayOptions

    kw: dict[str, Any] = {"address": args.ray_address, "actors": args.workers}
    if args.ray_cpus_per_episode is not None:
        kw["cpus_per_episode"] = args.ray_cpus_per_episode
    if args.ray_gpus_per_episode is not None:
        kw["gpus_per_episode"] = args.ray_gpus_per_episode
    return RayOptions(**kw)


def error_status(summary: Mapping[str, Any], agents: list[str]) -> tuple[int, list[str]]:
    """The exit status of a finished ``eval`` from its summary, and the lines to print on stderr.

    :data:`EXIT_ALL_ERRORED` when every episode of one of ``agents`` is an error record (nothing was
    measured for it); a warning line for an agent with more than :data:`MOST_ERRORED_FRACTION` errors,
    for one whose scorer calls fell back (``scorer_failures``) and for one whose value map got answers
    for too few frames (``scoring_shortfall``, :mod:`semnav.eval.report`). Warnings come first, errors last.
    """
    from semnav.eval.report import fallback_line, shortfall_line

    status, lines, fatal = 0, [], []
    for a in agents:
        s = (summary.get("agents") or {}).get(a) or {}
        if s.get("scorer_failures"):
            lines.append(f"semnav: warning: agent {fallback_line(a, s['scorer_failures'])} (see summary.md)")
        if s.get("scoring_shortfall"):
            lines.append(f"semnav: warning: agent {shortfall_line(a, s['scoring_shortfall'])} (see summary.md)")
        ok, errors = int(s.get("episodes", 0) or 0), int(s.get("errors", 0) or 0)
        total = ok + errors
        if not total or not errors:
            continue
        who = f"agent {a}: " if len(agents) > 1 else ""
        if not ok:
            status = EXIT_ALL_ERRORED
            fatal.append(f"{ERROR_PREFIX}{who}every episode ({errors} of {total}) ended in an error; nothing was "
                         "measured (errors in summary.md, tracebacks in episodes.jsonl)")
        elif errors > MOST_ERRORED_FRACTION * total:
            lines.append(f"semnav: warning: {who}{errors} of {total} episodes ({100 * errors / total:.0f}%) ended in an "
                         "error; the figures cover the others only (errors in summary.md, tracebacks in episodes.jsonl)")
    return status, lines + fatal


def sampled(args: argparse.Namespace, cfg: RunConfig,
            count: int) -> tuple[HouseSource, dict[str, Any], list[EpisodeSpec], dict[str, Any]]:
    """The houses of ``--houses`` / ``--asset-sizes`` (procedural ones generated with ``cfg.procedural``), their
    identity, ``count`` episodes sampled from ``--seed`` with the run's sampler and simulator settings (the
    view points of ``sim.success_distance``, which they are scored against) for ``--targets`` / ``--split``,
    and the files to write beside them (``targets.json`` for a selection other than ``hm3d``).

    Raises:
        LimitExceeded: ``count`` above ``cfg.limits.episodes``, or a house file beyond ``cfg.limits``.
    """
    from semnav.datasets.ovon import TARGETS_JSON, census_line, sample_selection, target_selection
    from semnav.datasets.sources import house_source

    cfg.limits.check_episodes(count)  # before anything is read: every episode is drawn up front
    selection = target_selection(args.targets, args.split, args.strict)
    houses, ident = house_source(args.houses or "procedural", args.asset_sizes, cfg.procedural, cfg.procthor, cfg.limits)
    sim = cfg.sim
    episodes, census = sample_selection(selection, houses, count, args.seed, cfg.sampler, sim.occupancy,
                                        sim.camera_height, sim.success_distance, sim.visibility)
    files: dict[str, Any] = {}
    if census is not None:
        files[TARGETS_JSON] = census.to_json(selection)
        print(f"semnav: {census_line(files[TARGETS_JSON])}", file=sys.stderr)
    return houses, {**ident, **selection.identity()}, episodes, files


def add_target_options(p: argparse.ArgumentParser) -> None:
    """``--targets``, ``--split`` and ``--strict`` / ``--no-strict``: what the sampled episodes ask for."""
    p.add_argument("--targets", default=None, metavar="hm3d|all|LIST",
                   help="target categories of the sampled episodes: hm3d (default: the six ObjectNav targets, "
                        "today's episodes), all (every object category of the houses), or names separated by commas "
                        "as people type them (\"couch,TV,potted plants\" is sofa, tv_monitor, plant); see "
                        "docs/open-vocabulary.md")
    p.add_argument("--split", default=None, choices=["ovon-val-seen", "ovon-val-synonym", "ovon-val-unseen"],
                   help="an OVON-style split's categories instead of --targets (seen: most homes hold them; "
                        "synonym: the same named by another word; unseen: rare ones)")
    p.add_argument("--strict", action=argparse.BooleanOptionalAction, default=True,
                   help="refuse a target name no category of the worlds matches (default); --no-strict passes any "
                        "name through (VLM-only runs on robots or habitat datasets of free-text goals)")


def sets_section(sets: list[str], section: str) -> bool:
    """Whether any ``--set KEY=VALUE`` names a key of ``section`` (``"sim"``, ``"sampler"``, ...)."""
    return any(s.split("=", 1)[0].strip().startswith(f"{section}.") for s in sets)


def eval_plan(args: argparse.Namespace, labels: list[str], episodes: Any, cfg: RunConfig, houses: HouseSource,
              ident: Mapping[str, Any], **kw: Any) -> EvalPlan:
    """The EvalPlan of ``eval`` / ``sweep`` from their shared options (:func:`add_run_options`)."""
    from semnav.eval.agents import build_agent
    from semnav.eval.cost import PRICES_JSON, load_prices
    from semnav.eval.evaluate import EvalPlan

    if args.prices:
        kw["extra_files"] = {**kw.get("extra_files", {}), PRICES_JSON: load_prices(args.prices).as_dict()}
    ray = ray_options(args)
    if ray is not None:
        kw.update(backend="ray", ray=ray)
    return EvalPlan(agents=tuple(labels), episodes=tuple(episodes), out_dir=Path(args.out), run_config=cfg,
                    houses=houses, source=ident, seed=args.seed, workers=args.workers or 1, save_videos=args.save_videos,
                    force=args.force, retry_errors=args.retry_errors, progress=not args.quiet,
                    agent_factory=build_agent, **kw)


def finish(summary: Mapping[str, Any], labels: list[str], table: Path, where: str) -> int:
    """Print a finished run's table, its warnings, where it is and, last, its error line if any; the exit
    status of :func:`error_status`."""
    print(table.read_text(encoding="utf-8"))
    status, lines = error_status(summary, labels)
    warnings = [line for line in lines if not line.startswith(ERROR_PREFIX)]
    for line in warnings:
        print(line, file=sys.stderr)
    print(where, file=sys.stderr)
    for line in lines[len(warnings):]:
        print(line, file=sys.stderr)
    return status


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``semnav: error: ...``, exit status 2), like every other error."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"semnav: error: {message} (see `{self.prog} --help`)\n")


def one_line(e: BaseException) -> str:
    """The error as one line: an ``OSError`` as ``file: reason``, anything else its first line."""
    if isinstance(e, OSError) and not isinstance(e, SemNavError) and e.strerror:
        return f"{e.filename}: {e.strerror}" if e.filename else e.strerror
    parts = [line.strip() for line in str(e).splitlines() if line.strip()]
    return "; ".join(parts) if parts else type(e).__name__
