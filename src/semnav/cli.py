"""Command line: ``semnav demo | eval | sweep | report | show-house | bench``.

Every error a user can cause (bad option, bad setting, bad file, an output folder that is read-only,
full, a file or another run's, a missing optional package, no EGL) ends in one clear line on stderr
and exit status 2, not a traceback (``--verbose`` adds the traceback), and is found before anything is
written. Exit statuses:

* 0: done;
* 1 (:data:`EXIT_ALL_ERRORED`): ``eval`` finished but every episode of an agent ended in an error
  record (nothing was measured); a line on stderr says so, and one warns when more than half did;
* 2 (:data:`EXIT_USAGE`): a user-facing error, one line;
* 3: the frontier scorer stopped the run (:class:`~semnav.errors.VLMFatalError`: the endpoint refused
  it, or too many of its calls failed), one line;
* 128 + N: stopped by signal N (SIGINT 130, SIGHUP 129, SIGTERM 143); worker processes are stopped
  first, the records written so far are kept and re-running the same command resumes.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import signal
import sys
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn

from semnav.config import from_mapping, parse_overrides
from semnav.errors import SemNavError
from semnav.sim.env import SimConfig
from semnav.sim.episodes import SamplerConfig

log = logging.getLogger("semnav")

EXIT_ALL_ERRORED = 1
"""Exit status of an ``eval`` in which every episode of an agent ended in an error record."""

EXIT_USAGE = 2
"""Exit status of a user-facing error (one line on stderr)."""

MOST_ERRORED_FRACTION = 0.5
"""Above this fraction of error records for an agent, ``eval`` prints a warning line."""

TERMINATION_SIGNALS: tuple[str, ...] = ("SIGTERM", "SIGHUP")
"""Signals that stop a command the way SIGINT (Ctrl-C) does (names; those absent on a platform are skipped)."""


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP so that they unwind like SIGINT (pool stopped, lock freed)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def termination_as_interrupt() -> Iterator[None]:
    """While inside, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread (like SIGINT's KeyboardInterrupt).

    The first signal raises; the handler then goes back to the default action, so a second one ends the
    process at once (workers still exit with their parent; see :mod:`semnav.eval.worker`).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        signal.signal(signum, signal.SIG_DFL)
        raise Terminated(signum)

    old: dict[int, Any] = {}
    for name in TERMINATION_SIGNALS:
        sig = getattr(signal, name, None)
        if sig is not None:
            old[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


@dataclass(frozen=True)
class RunConfig:
    """Everything ``--set`` can change: ``sim.*``, ``sampler.*`` and ``agent.*``, plus the run's agents.

    ``agent.*`` are overrides of the agents' own configs (e.g. ``agent.planner.name=greedy``,
    ``agent.planner.success_cost=2``, ``agent.detector.false_positive_rate=0.1``), applied to every
    agent that has the key and checked against its config class when it is built (unknown keys are
    an error naming the nearest). ``agents`` holds each label's variant and own overrides
    (``--agent VARIANT@LABEL:KEY=VALUE`` or ``--agents FILE``; see :mod:`semnav.eval.agents`).
    """

    sim: SimConfig = field(default_factory=SimConfig)
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    agent: dict[str, Any] = field(default_factory=dict)
    agents: dict[str, Any] = field(default_factory=dict)


@contextlib.contextmanager
def _config_errors() -> Iterator[None]:
    """Report a ``ValueError`` of the config layer as a one-line :class:`SemNavError` (``ConfigError`` is one)."""
    try:
        yield
    except SemNavError:
        raise
    except ValueError as e:
        raise SemNavError(_one_line(e)) from e


def _run_config(sets: list[str]) -> RunConfig:
    with _config_errors():
        over = parse_overrides(sets)
        if "agents" in over:
            raise SemNavError("--set agents.* is not a setting: give agents with --agent or --agents FILE")
        return from_mapping(RunConfig, over)


def _with_agents(cfg: RunConfig, agent_args: list[str] | None, agents_file: str | None,
                 default: str) -> tuple[RunConfig, list[str]]:
    """The run config with its ``agents`` section from ``--agent`` specs and ``--agents FILE``; the labels."""
    from dataclasses import replace

    from semnav.eval.agents import AgentSpec, load_agents_file, resolve_specs

    with _config_errors():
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
    with _config_errors():
        resolved = resolve_specs(list(seen.values()), cfg.agent)
    return replace(cfg, agents=resolved), list(seen)


from semnav.agents import DEFAULT_AGENT  # noqa: E402  (agent used by demo and by eval without --agent)


def _check_counts(args: argparse.Namespace) -> None:
    for name in ("episodes", "workers", "save_videos"):
        v = getattr(args, name, None)
        low = 0 if name == "save_videos" else 1
        if v is not None and v < low:
            raise SemNavError(f"--{name.replace('_', '-')} must be >= {low}, got {v}")
    _ray_options(args)  # --ray-* without --backend ray, or a bad value: refused before anything runs


RAY_FLAGS: tuple[str, ...] = ("ray_address", "ray_cpus_per_episode", "ray_gpus_per_episode")
"""The ``--ray-*`` options of ``eval`` and ``sweep`` (argparse names); they go with ``--backend ray``."""


def _ray_options(args: argparse.Namespace) -> Any:
    """The :class:`~semnav.eval.ray_backend.RayOptions` of ``--backend ray`` and its ``--ray-*`` options (``None``
    with another backend), ``--workers N`` as the number of actors (absent: as many as the cluster fits).

    Raises:
        SemNavError: a ``--ray-*`` option without ``--backend ray``, or a value Ray cannot take.
    """
    given = [name for name in RAY_FLAGS if getattr(args, name, None) is not None]
    if getattr(args, "backend", "process") != "ray":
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
    measured for it); a warning line for an agent with more than :data:`MOST_ERRORED_FRACTION` errors.
    """
    status, lines = 0, []
    for a in agents:
        s = (summary.get("agents") or {}).get(a) or {}
        ok, errors = int(s.get("episodes", 0) or 0), int(s.get("errors", 0) or 0)
        total = ok + errors
        if not total or not errors:
            continue
        who = f"agent {a}: " if len(agents) > 1 else ""
        if not ok:
            status = EXIT_ALL_ERRORED
            lines.append(f"semnav: error: {who}every episode ({errors} of {total}) ended in an error; nothing was "
                         "measured (errors in summary.md, tracebacks in episodes.jsonl)")
        elif errors > MOST_ERRORED_FRACTION * total:
            lines.append(f"semnav: warning: {who}{errors} of {total} episodes ({100 * errors / total:.0f}%) ended in an "
                         "error; the figures cover the others only (errors in summary.md, tracebacks in episodes.jsonl)")
    return status, lines


def cmd_eval(args: argparse.Namespace) -> int:
    from semnav.eval.evaluate import check_out_dir, run_eval
    from semnav.eval.report import SUMMARY_MD

    out = Path(args.out)
    check_out_dir(out)
    _check_counts(args)
    env_factory = None
    extra: dict[str, Any] = {}
    if args.env == "habitat":
        cfg, agents, houses, ident, episodes, env_factory = _habitat_plan(args)
    else:
        if args.habitat_config or args.habitat_set:
            raise SemNavError("--habitat-config and --habitat-set go with --env habitat")
        cfg, agents = _with_agents(_run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
        if args.semmap:
            houses, ident, episodes, imported = _semmap_plan(args, cfg)
            extra[SEMMAP_IMPORT_JSON] = imported
        else:
            houses, ident, episodes = _sampled(args, cfg, args.episodes or 10)
    plan = _plan(args, agents, episodes, cfg, houses, ident, env_factory=env_factory, extra_files=extra,
                 view=_view_target(args))
    summary = run_eval(plan)
    return _finish(summary, agents, out / SUMMARY_MD, f"results in {out.resolve()}")


def _view_target(args: argparse.Namespace) -> Any:
    """The live view of ``--view`` / ``--view-save`` (a :class:`~semnav.viz.live_view.ViewTarget`), or None;
    refused here, before anything runs, when it cannot work (no rerun-sdk, no display, two targets)."""
    if not args.view and args.view_save is None:
        return None
    if args.view and args.view_save is not None:
        raise SemNavError("--view and --view-save: choose one (a viewer window, or a file)")
    from semnav.viz.live_view import ViewTarget, check_view_target

    target = ViewTarget(save=None if args.view else Path(args.view_save))
    check_view_target(target)
    return target


def _sampled(args: argparse.Namespace, cfg: RunConfig, count: int) -> tuple[Any, dict[str, Any], list[Any]]:
    """The houses of ``--houses`` / ``--asset-sizes``, their identity, and ``count`` episodes sampled from
    ``--seed`` with the run's sampler and simulator settings."""
    from semnav.datasets.sources import house_source
    from semnav.sim.episodes import sample_episodes

    houses, ident = house_source(args.houses or "procedural", args.asset_sizes)
    episodes = sample_episodes(houses, count, args.seed, cfg.sampler, cfg.sim.occupancy, cfg.sim.camera_height)
    return houses, ident, episodes


def _sets(sets: list[str], section: str) -> bool:
    """Whether any ``--set KEY=VALUE`` names a key of ``section`` (``"sim"``, ``"sampler"``, ...)."""
    return any(s.split("=", 1)[0].strip().startswith(f"{section}.") for s in sets)


def _plan(args: argparse.Namespace, labels: list[str], episodes: Any, cfg: Any, houses: Any,
          ident: Mapping[str, Any], **kw: Any) -> Any:
    """The EvalPlan of ``eval`` / ``sweep`` from their shared options (:func:`_add_run_options`)."""
    from semnav.eval.agents import build_agent
    from semnav.eval.cost import PRICES_JSON, load_prices
    from semnav.eval.evaluate import EvalPlan

    if getattr(args, "prices", None):
        kw["extra_files"] = {**kw.get("extra_files", {}), PRICES_JSON: load_prices(args.prices).as_dict()}
    ray = _ray_options(args)
    if ray is not None:
        kw.update(backend="ray", ray=ray)
    return EvalPlan(agents=tuple(labels), episodes=tuple(episodes), out_dir=Path(args.out), run_config=cfg,
                    houses=houses, source=ident, seed=args.seed, workers=args.workers or 1, save_videos=args.save_videos,
                    force=args.force, retry_errors=args.retry_errors, progress=not args.quiet,
                    agent_factory=build_agent, **kw)


def _finish(summary: Mapping[str, Any], labels: list[str], table: Path, where: str) -> int:
    """Print a finished run's table and where it is; the exit status of :func:`error_status`."""
    print(table.read_text(encoding="utf-8"))
    print(where, file=sys.stderr)
    status, lines = error_status(summary, labels)
    for line in lines:
        print(line, file=sys.stderr)
    return status


def cmd_sweep(args: argparse.Namespace) -> int:
    """``semnav sweep``: the agents over a grid of ``agent.*`` settings in one evaluation (:mod:`semnav.eval.sweep`)."""
    from semnav.eval.evaluate import check_out_dir
    from semnav.eval.sweep import SWEEP_MD, expand, parse_grids, run_sweep

    out = Path(args.out)
    check_out_dir(out)
    _check_counts(args)
    with _config_errors():
        axes = parse_grids(args.grid)
    cfg, agents = _with_agents(_run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
    with _config_errors():
        cfg, sweep = expand(cfg, agents, axes)
    labels = list(sweep.labels)
    houses, ident, episodes = _sampled(args, cfg, args.episodes or 10)
    summary = run_sweep(_plan(args, labels, episodes, cfg, houses, ident, command="sweep"), sweep)
    return _finish(summary, labels, out / SWEEP_MD,
                   f"results in {out.resolve()} (sweep.md, sweep.png; summary.md has every label's details)")


SEMMAP_IMPORT_JSON = "import.json"
"""What ``eval --semmap`` writes beside ``config.json``: ``total``, ``imported``, ``skipped`` (each with its
scene, floor, episode id and reason) and ``run`` (the episodes this invocation runs)."""


def _semmap_plan(args: argparse.Namespace, cfg: RunConfig) -> tuple[Any, dict[str, Any], list[Any], dict[str, Any]]:
    """Houses, source identity, episodes and ``import.json`` of ``eval --semmap PATH`` (:mod:`semnav.datasets.semmap`).

    The walls are placed for the run's ``sim.agent_radius``; every episode of the split's files is imported
    (the skipped ones with their reason) and the first ``--episodes N`` of them run.
    """
    if args.houses is not None or args.asset_sizes:
        raise SemNavError("--semmap and --houses are two house sources: give one of them")
    if _sets(args.set, "sampler"):
        raise SemNavError("with --semmap the episodes come from the split's episode files: sampler.* settings do not apply")
    from semnav.datasets.semmap.build import SemMapConfig
    from semnav.datasets.semmap.episodes import import_episodes
    from semnav.datasets.semmap.source import semmap_source

    sim = cfg.sim
    houses, ident, content = semmap_source(args.semmap, SemMapConfig(agent_radius=sim.agent_radius))
    result = import_episodes(houses, content, sim.occupancy, sim.camera_height, sim.success_distance)
    if not result.episodes:
        first = f" (first: {result.skipped[0].reason})" if result.skipped else ""
        raise SemNavError(f"--semmap {args.semmap}: none of its {result.total} episodes could be imported{first}")
    episodes = list(result.episodes[: args.episodes] if args.episodes else result.episodes)
    report = {"semmap": ident["semmap"], "episodes_dir": ident["semmap_episodes"], **result.to_json(), "run": len(episodes)}
    print(f"semmap: imported {len(result.episodes)} of {result.total} episodes ({len(result.skipped)} skipped, reasons "
          f"in {SEMMAP_IMPORT_JSON}); running {len(episodes)}", file=sys.stderr)
    return houses, ident, episodes, report


def _habitat_plan(args: argparse.Namespace) -> tuple[Any, list[str], Any, dict[str, Any], list[Any], Any]:
    """Run config, agents, houses, source identity, episodes and env factory of ``eval --env habitat``."""
    from dataclasses import replace

    if not args.habitat_config:
        raise SemNavError("--env habitat needs --habitat-config CONFIG (a habitat-lab YAML; see docs/habitat.md)")
    if _sets(args.set, "sim"):
        raise SemNavError("with --env habitat the robot and camera come from the habitat config: change them with "
                          "--habitat-set habitat.simulator...=VALUE, not --set sim.*")
    if args.houses not in (None, "procedural") or args.asset_sizes or args.semmap:
        raise SemNavError("with --env habitat the scenes come from the habitat dataset, not --houses or --semmap")
    from semnav.envs.habitat.embodiment import sim_config_from_habitat
    from semnav.envs.habitat.env import HabitatEnvFactory, habitat_config, load_episodes

    hcfg = habitat_config(args.habitat_config, args.habitat_set)
    sim = sim_config_from_habitat(hcfg)
    cfg, agents = _with_agents(_run_config(args.set), args.agent, args.agents, DEFAULT_AGENT)
    cfg = replace(cfg, sim=sim)
    _, episodes = load_episodes(hcfg)
    if args.episodes:
        episodes = episodes[: args.episodes]
    path = Path(args.habitat_config)
    where = str(path.resolve()) if path.exists() else str(args.habitat_config)
    ident = {"env": "habitat", "habitat_config": where, "habitat_set": list(args.habitat_set)}
    factory = HabitatEnvFactory(where, tuple(args.habitat_set))
    return cfg, agents, None, ident, episodes, factory


def cmd_export_habitat(args: argparse.Namespace) -> int:
    from semnav.datasets.habitat.objectnav import export_dataset

    _check_counts(args)
    cfg = _run_config(args.set)
    if cfg.agent:
        raise SemNavError("export-habitat-dataset takes sim.* and sampler.* settings, not agent.*")
    houses, ident, episodes = _sampled(args, cfg, args.episodes)
    path = export_dataset(houses, ident, episodes, args.out, cfg.sim, args.split)
    print(path)
    print(f"{len(episodes)} episodes; run them with: semnav eval --env habitat --habitat-config {path} --out DIR",
          file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from semnav.eval.evaluate import FolderLocked, lock_folder
    from semnav.eval.records import RECORDS_FILENAME
    from semnav.eval.report import PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_report

    run_dir = Path(args.dir)
    if not run_dir.is_dir():
        raise SemNavError(f"{args.dir}: no such folder")
    if args.topdown < 0:
        raise SemNavError(f"--topdown must be >= 0, got {args.topdown}")
    if not (run_dir / RECORDS_FILENAME).is_file():
        raise SemNavError(f"{run_dir}: no {RECORDS_FILENAME} (not a run folder?)")
    prices = None
    if args.prices:
        from semnav.eval.cost import load_prices

        prices = load_prices(args.prices)
    try:
        with lock_folder(run_dir):
            if prices is not None:
                from semnav.eval.cost import PRICES_JSON
                from semnav.eval.report import write_json

                write_json(run_dir / PRICES_JSON, prices.as_dict())
            summary = write_report(run_dir)
            written = [run_dir / SUMMARY_JSON, run_dir / SUMMARY_MD, run_dir / PLOTS_DIR]
            from semnav.eval.sweep import SWEEP_JSON, write_sweep_report

            if (run_dir / SWEEP_JSON).is_file():  # a sweep folder: its table and plot too
                written += write_sweep_report(run_dir, summary)
            if args.topdown:
                from semnav.eval.pictures import draw_topdowns

                written += draw_topdowns(run_dir, args.topdown)
            if args.html:
                from semnav.eval.run_page import write_run_page

                written.append(write_run_page(run_dir, summary))
    except FolderLocked:
        if args.topdown or args.html:
            raise SemNavError(f"{run_dir}: another semnav run is writing to this folder; draw --topdown or --html "
                              "when it has finished") from None
        return _report_running(run_dir)
    print((run_dir / SUMMARY_MD).read_text(encoding="utf-8"))
    for p in written:
        print(f"wrote {p.resolve()}", file=sys.stderr)
    return 0


def _report_running(run_dir: Path) -> int:
    """``semnav report`` on a folder an evaluation is writing: print the summary so far, write nothing."""
    from semnav.eval.records import RECORDS_FILENAME, RecordFile
    from semnav.eval.report import build_summary, run_agents, summary_markdown

    rows = RecordFile(run_dir / RECORDS_FILENAME).load(repair=False).rows
    from semnav.eval.cost import run_prices

    print(summary_markdown(build_summary(rows, run_agents(run_dir), prices=run_prices(run_dir))))
    print(f"an evaluation is writing to {run_dir}: this is its summary so far; nothing was written "
          "(it writes its summary when it ends)", file=sys.stderr)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import shutil

    from semnav.eval.agents import build_agent
    from semnav.eval.evaluate import (
        EPISODES_FILENAME,
        VIDEOS_DIR,
        EvalPlan,
        check_out_dir,
        folder_command,
        folder_errors,
        lock_folder,
        run_eval,
    )
    from semnav.eval.records import RECORDS_FILENAME, RecordFile
    from semnav.eval.report import CONFIG_JSON, PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD
    from semnav.sim.episodes import sample_episodes
    from semnav.sim.houses import ProceduralHouses

    out = Path(args.out)
    check_out_dir(out)
    cfg, labels = _with_agents(_run_config(args.set), [args.agent] if args.agent else None, None, DEFAULT_AGENT)
    agent = labels[0]
    houses = ProceduralHouses()
    spec = sample_episodes(houses, 1, args.seed, cfg.sampler, cfg.sim.occupancy, cfg.sim.camera_height)[0]
    plan = EvalPlan(agents=(agent,), episodes=(spec,), out_dir=out, run_config=cfg, houses=houses,
                    source={"houses": "procedural", "asset_sizes": None}, seed=args.seed, workers=1, save_videos=1,
                    progress=False, agent_factory=build_agent, command="demo", view=_view_target(args))
    build_agent(agent, cfg)  # a bad agent or override: refused before the folder is touched
    with lock_folder(out):  # before anything in the folder is read, deleted or written
        owner = folder_command(out)
        if owner not in (None, "demo"):
            what = "records without a config.json" if owner == "unknown" else f"the records of a `semnav {owner}` run"
            if not args.force:
                raise SemNavError(f"{out} holds {what}; a demo would replace them: use another --out, or --force")
            log.warning("%s holds %s; replacing them with the demo's (--force)", out, what)
        with folder_errors(out):
            for name in (RECORDS_FILENAME, CONFIG_JSON, EPISODES_FILENAME, SUMMARY_JSON, SUMMARY_MD, "episode.mp4",
                         "episode.gif", "topdown.png", "episode.json"):
                (out / name).unlink(missing_ok=True)  # a demo always starts afresh
            for folder in (VIDEOS_DIR, PLOTS_DIR, "topdown"):
                if (out / folder).is_dir():
                    shutil.rmtree(out / folder)
        run_eval(plan)
        row = RecordFile(out / RECORDS_FILENAME).load().rows[0]
        if "error" in row:
            raise SemNavError(f"the demo episode crashed: {row['error']} (traceback in {out / RECORDS_FILENAME})")
        media = out / VIDEOS_DIR / agent
        written = []
        with folder_errors(out):
            for src in sorted(media.glob(f"{spec.episode_id}.*")):
                dst = out / ("topdown.png" if src.suffix == ".png" else f"episode{src.suffix}")
                src.replace(dst)
                written.append(dst)
            shutil.rmtree(out / VIDEOS_DIR, ignore_errors=True)
            _write_demo_episode(out, row, written)
    return 0


def _write_demo_episode(out: Path, row: dict[str, Any], written: list[Path]) -> None:
    """Write ``episode.json`` of the demo's record and print it and the demo's outputs."""
    from semnav.eval.records import RECORDS_FILENAME
    from semnav.eval.report import CONFIG_JSON, PLOTS_DIR, SUMMARY_JSON, SUMMARY_MD, write_json
    from semnav.outcomes.failures import classify
    from semnav.outcomes.metrics import EpisodeRecord

    rec = EpisodeRecord.from_json(row)
    extra = rec.extra or {}
    episode = {"episode_id": rec.episode_id, "house_id": rec.house_id, "target": rec.object_category,
               "agent": rec.agent, "success": rec.success, "outcome": classify(rec), "spl": row["spl"],
               "soft_spl": row["soft_spl"], "steps": rec.steps, "path_length_m": rec.path_length,
               "geodesic_distance_m": rec.geodesic_distance, "distance_to_goal_m": row["distance_to_goal"],
               "wall_time_s": extra.get("wall_s")}
    write_json(out / "episode.json", episode)
    written += [out / "episode.json", out / SUMMARY_JSON, out / SUMMARY_MD, out / CONFIG_JSON,
                out / RECORDS_FILENAME, out / PLOTS_DIR]
    print(json.dumps(episode, indent=2))
    print("demo outputs:")
    for p in written:
        print(f"  {p.resolve()}")


def cmd_show_house(args: argparse.Namespace) -> int:
    """``semnav show-house``: a top-down PNG per house, so a conversion can be checked by eye.

    With ``--semmap`` one PNG per floor (``<scene>_floor<id>.png``): the map's channels beside the built
    world, our navigable cells, the episode starts and the navigable IoU (:mod:`semnav.viz.semmap_plot`);
    with ``--houses`` the first ``--limit`` houses the source proposes for ``--seed``
    (:func:`~semnav.viz.house_plot.save_house_topdown`).
    """
    from semnav.eval.evaluate import check_out_dir, folder_errors
    from semnav.sim.occupancy import build_occupancy

    out = Path(args.out)
    check_out_dir(out)
    cfg = _run_config(args.set)
    if cfg.agent or _sets(args.set, "sampler"):
        raise SemNavError("show-house takes sim.* settings only")
    if args.limit < 1:
        raise SemNavError(f"--limit must be >= 1, got {args.limit}")
    if bool(args.semmap) == bool(args.houses):
        raise SemNavError("show-house needs one house source: --semmap PATH or --houses SOURCE")
    if args.scene and not args.semmap:
        raise SemNavError("--scene goes with --semmap")
    written: list[Path] = []
    if args.semmap:
        from semnav.datasets.semmap.build import SemMapConfig, navigable_agreement
        from semnav.datasets.semmap.episodes import floor_starts
        from semnav.datasets.semmap.source import semmap_source
        from semnav.viz.semmap_plot import save_semmap_floor

        houses, _, content = semmap_source(args.semmap, SemMapConfig(agent_radius=cfg.sim.agent_radius), args.scene)
        for hid in houses.house_ids():
            build, fm = houses.build(hid), houses.floor_map(hid)
            grid = build_occupancy(build.house, cfg.sim.occupancy, cfg.sim.camera_height)
            agreement = navigable_agreement(fm, build.house, closing_cells=houses.config.closing_cells, grid=grid)
            starts = floor_starts(content, fm) if content.is_dir() else []
            with folder_errors(out):
                written.append(save_semmap_floor(out / f"{fm.scene}_floor{fm.floor}.png", fm, build, grid, agreement,
                                                 starts))
            print(f"{hid}: {len(build.house.walls)} wall boxes, {len(build.house.objects)} objects, built in "
                  f"{build.build_s:.2f} s; navigable IoU {agreement.iou:.3f}; {len(starts)} episode starts",
                  file=sys.stderr)
    else:
        from semnav.datasets.sources import house_source
        from semnav.viz.house_plot import save_house_topdown

        source, _ = house_source(args.houses, args.asset_sizes)
        for hid in dict.fromkeys(source.sample_ids(args.limit, args.seed)):
            name = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in hid)
            with folder_errors(out):
                written.append(save_house_topdown(source.get(hid), out / f"{name}.png"))
    for p in written:
        print(p.resolve())
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``semnav bench WHAT [OPTIONS]``: ``sim`` is built in; the others run ``benchmarks/bench_WHAT.py``'s
    ``main(OPTIONS)``, so every option of the script passes through (``semnav bench mapping --help``)."""
    if args.what == "sim":
        from semnav.sim.bench import bench_sim

        sp = _Parser(prog="semnav bench sim", description="renderer and env-step throughput")
        sp.add_argument("--frames", type=int, default=args.frames, help="frames per measurement")
        try:
            opts = sp.parse_args(args.options)
        except SystemExit as e:
            return int(e.code or 0)
        for row in bench_sim(frames=opts.frames):
            print(json.dumps(row))
        return 0
    mod = _benchmark_module(args.what)
    if hasattr(mod, "main"):
        try:
            with _as_subcommand(f"semnav bench {args.what}"):
                return int(mod.main(list(args.options)) or 0)
        except SystemExit as e:  # the script's own argparse: --help, or a usage error it printed
            return e.code if isinstance(e.code, int) else (0 if e.code is None else EXIT_USAGE)
    if args.options:
        raise SemNavError(f"benchmark {args.what} takes no options, got {' '.join(args.options)}")
    print(json.dumps(getattr(mod, f"bench_{args.what}")(), indent=2))
    return 0


@contextlib.contextmanager
def _as_subcommand(prog: str) -> Iterator[None]:
    """While a benchmark script parses its options: its usage says ``prog`` and its errors are one line, exit 2."""
    old_argv0, old_error = sys.argv[0] if sys.argv else "", argparse.ArgumentParser.error

    def error(self: argparse.ArgumentParser, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"semnav: error: {message} (see `{prog} --help`)\n")

    if sys.argv:
        sys.argv[0] = prog
    setattr(argparse.ArgumentParser, "error", error)  # noqa: B010 - a method, patched for this call only
    try:
        yield
    finally:
        setattr(argparse.ArgumentParser, "error", old_error)  # noqa: B010
        if sys.argv:
            sys.argv[0] = old_argv0


def _benchmark_module(what: str) -> Any:
    """Load ``benchmarks/bench_<what>.py`` from the source checkout (benchmarks are not installed)."""
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "benchmarks" / f"bench_{what}.py"
    if not path.is_file():
        raise SemNavError(f"benchmark script {path} not found: `semnav bench {what}` runs from a source checkout")
    spec = importlib.util.spec_from_file_location(f"semnav_bench_{what}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``semnav: error: ...``, exit status 2), like every other error."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"semnav: error: {message} (see `{self.prog} --help`)\n")



def _add_run_options(p: argparse.ArgumentParser, command: str) -> None:
    """The options ``eval`` and ``sweep`` share: agents, episodes and their houses, workers, the folder."""
    sweep = command == "sweep"
    p.add_argument("--agent", action="append", default=None, metavar="SPEC",
                   help="VARIANT[@LABEL][:KEY=VALUE,...], e.g. semnav or semnav@noisy:scorer.noise_sigma=0.2 "
                        f"(repeatable: all run on the same episodes{', each at every setting' if sweep else ''}); "
                        f"default {DEFAULT_AGENT}")
    p.add_argument("--agents", default=None, metavar="FILE",
                   help="YAML file of agents: label -> {variant, set: {key: value}} (with or instead of --agent)")
    p.add_argument("--episodes", type=int, default=None,
                   help="number of episodes (default 10" + ("" if sweep else "; with --env habitat or --semmap: all of "
                                                            "the dataset's, else its first N") + ")")
    p.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    p.add_argument("--houses", default=None if not sweep else "procedural",
                   help="'procedural' (default), a ProcTHOR .jsonl.gz / .json file or folder, or prior:procthor-10k/SPLIT "
                        "(needs AI2's prior package)")
    p.add_argument("--asset-sizes", default=None,
                   help="ProcTHOR asset sizes JSON (with --houses PATH; default: the procthor package's asset database "
                        "when semnav[procthor] is installed)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default 1); with --backend ray the number of Ray actors (default: as many "
                        "as the cluster's CPUs and GPUs fit at --ray-*-per-episode); results do not depend on it")
    p.add_argument("--backend", choices=["process", "ray"], default="process",
                   help="where episodes run: this machine's processes (default), or the actors of a Ray cluster "
                        "(needs semnav[ray]; see docs/cluster.md); results do not depend on it")
    p.add_argument("--ray-address", default=None, metavar="ADDRESS",
                   help="with --backend ray: 'auto' (the cluster `ray start --head` started on this machine), "
                        "HOST:PORT or ray://HOST:PORT (default: a new local Ray instance for this run)")
    p.add_argument("--ray-cpus-per-episode", type=float, default=None, metavar="N",
                   help="with --backend ray: CPUs each actor reserves (default 1; below 1, e.g. 0.25, when the VLM "
                        "is remote and episodes mostly wait)")
    p.add_argument("--ray-gpus-per-episode", type=float, default=None, metavar="G",
                   help="with --backend ray: GPUs each actor reserves (default 0; e.g. 1 or 0.5 for a local "
                        "detector or VLM)")
    p.add_argument("--out", required=True, help="output folder; re-running the same command resumes it")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override" + (" for every setting" if sweep else "") + ", e.g. sim.width=160")
    p.add_argument("--save-videos", type=int, default=0, metavar="K",
                   help="video + top-down PNG of the first K episodes of each agent" + (" x setting" if sweep else "")
                        + " (default 0)")
    p.add_argument("--force", action="store_true",
                   help="resume into a folder whose config" + (" or grid" if sweep else "") + " differs")
    p.add_argument("--retry-errors", action="store_true",
                   help="run episodes with error records again (by default errors are final)")
    p.add_argument("--prices", default=None, metavar="FILE",
                   help="price table (JSON or YAML: model -> prompt_per_mtok, completion_per_mtok, per_call) for "
                        "the summary's cost estimate; kept in the folder as prices.json (default: tokens only)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

def _add_view_options(p: argparse.ArgumentParser) -> None:
    """``--view`` / ``--view-save`` of ``eval`` and ``demo`` (:mod:`semnav.viz.live_view`)."""
    p.add_argument("--view", action="store_true",
                   help="stream every step to a Rerun viewer window (needs semnav[view] and a display; one worker)")
    p.add_argument("--view-save", default=None, metavar="FILE.rrd",
                   help="write the same stream to a Rerun file instead (headless; open it with `rerun FILE.rrd`)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="semnav", description="Zero-shot object-goal navigation (SemNav) on an embedded simulator.")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    e = sub.add_parser("eval", help="run agents on sampled episodes; write episodes.jsonl, summary.json/.md, plots")
    _add_run_options(e, "eval")
    e.add_argument("--env", choices=["embedded", "habitat"], default="embedded",
                   help="embedded simulator (default) or habitat-lab's habitat.Env (needs semnav[habitat])")
    e.add_argument("--habitat-config", default=None, metavar="CONFIG",
                   help="habitat-lab config YAML (with --env habitat), e.g. one written by export-habitat-dataset")
    e.add_argument("--habitat-set", action="append", default=[], metavar="KEY=VALUE",
                   help="habitat config override, e.g. habitat.dataset.split=val (repeatable)")
    e.add_argument("--semmap", default=None, metavar="PATH",
                   help="SemExp / PONI semantic maps (Gibson): a split's <split>_info.pbz2, or the folder holding it and "
                        "content/<scene>_episodes.json.gz; runs the split's own episodes (instead of --houses; see "
                        "docs/semmap.md)")
    _add_view_options(e)
    e.set_defaults(func=cmd_eval)

    w = sub.add_parser("sweep", help="run agents over a grid of agent.* settings on the same episodes; writes an "
                       "eval folder plus sweep.json, sweep.md (SR, SPL per agent x setting) and sweep.png")
    w.add_argument("--grid", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="agent.* setting and its values, e.g. agent.scorer.noise_sigma=0,0.1,0.2 (repeatable: the "
                        "cartesian product; values parsed like --set values)")
    _add_run_options(w, "sweep")
    w.set_defaults(func=cmd_sweep)

    r = sub.add_parser("report", help="rebuild summary.json, summary.md and plots of a run folder from episodes.jsonl")
    r.add_argument("dir", help="run folder (written by semnav eval)")
    r.add_argument("--prices", default=None, metavar="FILE",
                   help="price table (JSON or YAML) for the cost estimate; replaces the folder's prices.json")
    r.add_argument("--topdown", type=int, default=0, metavar="N",
                   help="also draw top-down PNGs of the first N episodes of each outcome per agent")
    r.add_argument("--html", action="store_true",
                   help="also write the run page DIR/report/index.html (offline: summary, plots, a sortable table of "
                        "every episode, each failure's top-down picture and video)")
    r.set_defaults(func=cmd_report)

    d = sub.add_parser("demo", help="one episode in a procedural house; writes a video, a top-down PNG and a summary")
    d.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    d.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    d.add_argument("--agent", default=None, metavar="SPEC",
                   help=f"VARIANT[@LABEL][:KEY=VALUE,...] (default {DEFAULT_AGENT})")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. sim.width=160")
    d.add_argument("--force", action="store_true",
                   help="replace a folder that holds another run's records (an eval's); a demo folder is always replaced")
    _add_view_options(d)
    d.set_defaults(func=cmd_demo)

    x = sub.add_parser("export-habitat-dataset",
                       help="write sampled episodes as a habitat ObjectNav-v1 dataset + config for the Semnav-v0 simulator")
    x.add_argument("--out", required=True, help="dataset folder (scenes/, objectnav/SPLIT/SPLIT.json.gz, a config)")
    x.add_argument("--episodes", type=int, default=10, help="number of episodes (default 10)")
    x.add_argument("--seed", type=int, default=0, help="episode sampling seed (default 0)")
    x.add_argument("--houses", default="procedural", help="'procedural' or a ProcTHOR .jsonl.gz / .json file or folder")
    x.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    x.add_argument("--split", default="val", help="split name (default val)")
    x.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sim.* / sampler.* override, e.g. sim.width=160 (the config written carries them)")
    x.set_defaults(func=cmd_export_habitat)

    s = sub.add_parser("show-house", help="top-down PNGs of houses to check a conversion by eye: each floor of "
                       "--semmap maps beside the built world, or the houses of --houses")
    s.add_argument("--semmap", default=None, metavar="PATH",
                   help="a split's <split>_info.pbz2 or its folder (one PNG per floor, <scene>_floor<id>.png)")
    s.add_argument("--scene", action="append", default=None, metavar="SCENE", help="only this scene (repeatable)")
    s.add_argument("--houses", default=None, help="'procedural' or a ProcTHOR .jsonl.gz / .json file or folder")
    s.add_argument("--asset-sizes", default=None, help="ProcTHOR asset sizes JSON (with --houses PATH)")
    s.add_argument("--limit", type=int, default=10, help="with --houses: at most this many houses (default 10)")
    s.add_argument("--seed", type=int, default=0, help="with --houses: which houses the source proposes (default 0)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sim.* override, e.g. sim.agent_radius=0.18 (the navigable cells drawn depend on it)")
    s.add_argument("--out", required=True, help="output folder for the PNGs")
    s.set_defaults(func=cmd_show_house)

    b = sub.add_parser("bench", help="print benchmark figures as JSON lines")
    b.add_argument("what", choices=["sim", "planner", "mapping", "scoring", "habitat", "semmap", "economy"], help="what to benchmark")
    b.add_argument("--frames", type=int, default=200, help="frames per measurement (sim)")
    b.add_argument("options", nargs=argparse.REMAINDER, metavar="OPTIONS",
                   help="options of the benchmark script, e.g. `semnav bench mapping --source synthetic` "
                        "(`semnav bench WHAT --help` lists them)")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, or a usage error already printed in one line
        return int(e.code or 0)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        with termination_as_interrupt():
            return int(args.func(args))
    except (SemNavError, OSError) as e:  # OSError: the file system (a read-only or full disk, a missing file)
        log.debug("the error's traceback:", exc_info=True)
        print(f"semnav: error: {_one_line(e)}", file=sys.stderr)
        code = getattr(e, "exit_code", EXIT_USAGE)  # VLMFatalError: 3, the scorer stopped the run
        return code if isinstance(code, int) else EXIT_USAGE
    except Terminated as e:
        name = signal.Signals(e.signum).name
        print(f"semnav: terminated by {name}; re-run the same command to resume", file=sys.stderr)
        return 128 + e.signum
    except KeyboardInterrupt:
        print("semnav: interrupted", file=sys.stderr)
        return 130


def _one_line(e: BaseException) -> str:
    """The error as one line: an ``OSError`` as ``file: reason``, anything else its first line."""
    if isinstance(e, OSError) and not isinstance(e, SemNavError) and e.strerror:
        return f"{e.filename}: {e.strerror}" if e.filename else e.strerror
    parts = [line.strip() for line in str(e).splitlines() if line.strip()]
    return "; ".join(parts) if parts else type(e).__name__


if __name__ == "__main__":
    sys.exit(main())
