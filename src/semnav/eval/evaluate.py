"""Evaluations at scale: several agents on the same fixed episodes, a process pool, resumable output.

A run folder holds:

* ``config.json``: the resolved run config, the episode source (houses, seed), the agents and the
  episode count; a resume compares the run config and the source and refuses a different one
  (unless ``force``: then the run goes on and the old identity is kept under ``previous``);
* ``episodes.json.gz``: the episode set of the latest invocation: the run's episodes (a record of
  another episode is set aside from the summary with a warning, :func:`semnav.eval.folder.run_records`);
* ``episodes.jsonl``: one record per finished (agent, episode), all agents in one file, each with
  its ``"agent"`` field (see :mod:`semnav.eval.records`);
* ``summary.json``, ``summary.md``, ``plots/``: rebuilt from ``episodes.jsonl`` at the end
  (:func:`semnav.eval.report.write_report`, also ``semnav report DIR``);
* ``videos/<agent>/<episode_id>.mp4|.png`` for the first ``save_videos`` episodes of each agent.

Folder safety: a run takes the folder's lock (``.lock``, ``flock``) before it reads or writes anything
else there, and checks everything before it writes anything: a folder that holds another run's records
(another command, e.g. a ``semnav demo`` folder, or records without a ``config.json``), a different
config, other episodes or a corrupted ``episodes.jsonl`` are refused with nothing written (``force``
overrides the first three, never the last). Errors of the file system on the folder (read-only, full,
a file in the way) are raised as one-line :class:`~semnav.errors.SemNavError`.

Resume: (agent, episode) pairs already in ``episodes.jsonl`` are skipped. **Error records are final**:
they are not retried on resume (a deterministic crash would only crash again), unless
``retry_errors``, which removes them from the file (atomic rewrite) and runs those episodes again.

Determinism: the episodes are fixed before dispatch, each episode's seed depends only on
(run seed, agent, episode id), and only the parent writes records, so results do not depend on the
number of workers, on the backend or on the order in which they finish. Workers are processes of a ``spawn``
context (each builds its own renderer; GL contexts do not survive ``fork``); a script that calls
:func:`run_eval` with ``workers > 1`` needs the usual ``if __name__ == "__main__":`` guard. When the
run stops on an exception (an interrupt, a termination signal turned into one by the CLI, a full
disk), the worker processes are terminated before it propagates; workers also exit by themselves
when the parent dies (see :mod:`semnav.eval.worker`).

Backends: ``"process"`` (the default) runs the jobs in this process (``workers=1``) or in a process
pool; ``"ray"`` runs them on the actors of a Ray cluster (:mod:`semnav.eval.ray_backend`: the same
worker code, records, resume and error records; a dead actor's episode is retried elsewhere). Either
way this process alone writes the records.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import datetime
import json
import logging
import multiprocessing
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semnav.config import to_dict
from semnav.errors import SemNavError
from semnav.eval.agents import AgentFactory, build_agent
from semnav.eval.ray_backend import RayOptions, RaySession, ray_session, require_ray
from semnav.eval.records import RECORDS_FILENAME, LoadedRecords, RecordFile, is_error, record_key
from semnav.eval.report import CONFIG_JSON, EPISODES_FILENAME, write_json, write_report
from semnav.eval.run_config import RunConfig
from semnav.eval.worker import Job, Worker, WorkerSetup, error_record, init_worker, run_job
from semnav.outcomes.metrics import EpisodeRecord, spl
from semnav.sim.episodes import EpisodeSpec, load_episodes, save_episodes
from semnav.sim.houses import HouseSource

if TYPE_CHECKING:
    from semnav.viz.live_view import ViewTarget

log = logging.getLogger(__name__)

BACKENDS: tuple[str, ...] = ("process", "ray")
"""Where the jobs run: this process or a process pool, or the actors of a Ray cluster."""
VIDEOS_DIR = "videos"
LOCK_FILENAME = ".lock"


@dataclass(frozen=True)
class EvalPlan:
    """One evaluation: who runs on what, where results go, how.

    Attributes:
        agents: agent names (order kept in tables and comparisons).
        episodes: the episodes, in order (the first ``save_videos`` get videos).
        out_dir: the run folder.
        run_config: the resolved run config (given to the agent factory; its ``sim`` makes the embedded env).
        houses: the house source the episodes refer to (picklable).
        source: identity of the episode source, e.g. ``{"houses": "procedural", "asset_sizes": None}``.
        seed: the episode sampling seed (also the root of the per-episode seeds).
        workers: worker processes; 1 runs in this process (the ``"process"`` backend; with ``"ray"`` the
            number of actors is ``ray.actors``).
        save_videos: keep a video and a top-down PNG of the first this many episodes of each agent.
        force: resume even if ``config.json`` holds a different run config or source.
        retry_errors: run episodes with error records again (their records are removed first).
        progress: show a tqdm progress bar (stderr).
        agent_factory: ``(name, run_config) -> Agent``, picklable.
        video_height: minimum video panel height in pixels.
        env_factory: a picklable ``() -> env`` the workers run instead of an embedded env of ``houses``
            (``semnav eval --env habitat``: :class:`~semnav.envs.habitat.env.HabitatEnvFactory`).
        command: the command that writes the folder (``"eval"`` or ``"demo"``), kept in ``config.json``;
            a folder written by another command is refused unless ``force``.
        extra_files: file name -> JSON-able data written into the folder (atomically) with ``config.json``:
            after the folder's checks, before any episode runs (``eval --semmap``'s ``import.json``).
        backend: ``"process"`` (this process or a process pool of ``workers``) or ``"ray"`` (actors on a Ray
            cluster, :mod:`semnav.eval.ray_backend`); results do not depend on it.
        ray: how the ``"ray"`` backend uses the cluster (address, actors, resources per episode, retries).
        view: stream every step to Rerun (``--view`` / ``--view-save``, :mod:`semnav.viz.live_view`), or None;
            results do not depend on it (one worker, the process backend).
        episode_draw: how the episodes were chosen, one line (``eval --semmap``: how many of the split, with
            which seed, over which floors); kept in ``config.json`` and said in ``summary.md``.
    """

    agents: tuple[str, ...]
    episodes: tuple[EpisodeSpec, ...]
    out_dir: Path
    run_config: RunConfig
    houses: HouseSource
    source: Mapping[str, Any] = field(default_factory=dict)
    seed: int = 0
    workers: int = 1
    save_videos: int = 0
    force: bool = False
    retry_errors: bool = False
    progress: bool = True
    agent_factory: AgentFactory = build_agent
    video_height: int = 360
    command: str = "eval"
    env_factory: Callable[[], Any] | None = None
    extra_files: Mapping[str, Any] = field(default_factory=dict)
    backend: str = "process"
    ray: RayOptions = field(default_factory=RayOptions)
    view: ViewTarget | None = None
    episode_draw: str = ""

    def __post_init__(self) -> None:
        if not self.agents:
            raise SemNavError("an evaluation needs at least one agent")
        if len(set(self.agents)) != len(self.agents):
            raise SemNavError(f"agent names repeat: {list(self.agents)}")
        if self.workers < 1:
            raise SemNavError(f"workers must be >= 1, got {self.workers}")
        if self.save_videos < 0:
            raise SemNavError(f"save_videos must be >= 0, got {self.save_videos}")
        if self.backend not in BACKENDS:
            raise SemNavError(f"unknown backend {self.backend!r}: one of {', '.join(BACKENDS)}")
        if self.view is not None and (self.workers > 1 or self.backend != "process"):
            raise SemNavError("the live view (--view, --view-save) streams from one process: use --workers 1 "
                              "and the process backend")
        ids = [e.episode_id for e in self.episodes]
        if len(set(ids)) != len(ids):
            raise SemNavError("episode ids repeat")


# ----------------------------------------------------------------------------- folder
class FolderLocked(SemNavError):
    """Another process holds the run folder's lock (an evaluation or a demo is writing there)."""


@contextlib.contextmanager
def folder_errors(out_dir: Path) -> Iterator[None]:
    """Turn an ``OSError`` of the file system (read-only, full, a file in the way) into one-line :class:`SemNavError`."""
    try:
        yield
    except OSError as e:
        what = f" ({e.filename})" if e.filename and Path(e.filename) != Path(out_dir) else ""
        raise SemNavError(f"cannot write into {out_dir}: {e.strerror or e}{what}") from e


def check_out_dir(out_dir: Path) -> None:
    """Refuse an output path that exists and is not a folder (nothing is written).

    Raises:
        SemNavError: ``out_dir`` is a file (or another non-folder).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise SemNavError(f"{out} is a file, not a folder: give --out a folder")


_HELD: dict[Path, list[int]] = {}
"""Run folders whose lock this process holds: resolved path -> [fd, depth] (the lock is re-entrant)."""


@contextlib.contextmanager
def lock_folder(out_dir: Path) -> Iterator[None]:
    """Hold the exclusive lock of a run folder (created if absent); re-entrant within one process.

    Take it before touching anything else in the folder: every command that writes a run folder
    does (``eval``, ``demo``, ``report``).

    Raises:
        FolderLocked: another process holds it.
        SemNavError: ``out_dir`` is a file, or the folder or its lock file cannot be created.
    """
    out = Path(out_dir)
    check_out_dir(out)
    with folder_errors(out):
        out.mkdir(parents=True, exist_ok=True)
    key = out.resolve()
    held = _HELD.get(key)
    if held is not None:
        held[1] += 1
        try:
            yield
        finally:
            held[1] -= 1
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        yield
        return
    with folder_errors(out):
        fd = os.open(out / LOCK_FILENAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise FolderLocked(f"{out}: another semnav run (an eval or a demo) is writing to this folder; wait for it, or use another --out") from None
        _HELD[key] = [fd, 1]
        try:
            yield
        finally:
            del _HELD[key]
    finally:
        os.close(fd)


def folder_command(out_dir: Path) -> str | None:
    """The command whose run the folder holds: ``"eval"``, ``"demo"``, ``"unknown"`` (records without a
    ``config.json``), ``"invalid"`` (a ``config.json`` that is not a JSON object) or None (no run there).

    Raises:
        SemNavError: ``config.json`` is there but cannot be read (permissions, an I/O error): the OS's reason.
    """
    out = Path(out_dir)
    cfg = out / CONFIG_JSON
    if cfg.is_file():
        try:
            old = json.loads(cfg.read_text(encoding="utf-8"))
        except OSError as e:
            raise SemNavError(f"{cfg}: cannot be read ({e.strerror or e}): whose run the folder holds is unknown; "
                              "make it readable, or use another --out") from None
        except ValueError:
            return "invalid"
        return str(old.get("command", "eval")) if isinstance(old, dict) else "invalid"
    return "unknown" if (out / RECORDS_FILENAME).exists() else None


def owner_text(owner: str) -> str:
    """What a folder holds, in words, for the owner :func:`folder_command` gave."""
    if owner == "unknown":
        return "records without a config.json"
    if owner == "invalid":
        return "a config.json that is not valid JSON"
    return f"the records of a `semnav {owner}` run"


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(d, Mapping):
        out: dict[str, Any] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: d}


UNCOMPARED: tuple[str, ...] = ("run.limits.",)
"""Prefixes of the dotted keys of a run's identity that a resume may change: the limits (``--set limits.*``)
decide what a run may read, never what it measures."""


def config_differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``"key: old -> new"`` for every dotted key whose value differs (but those of :data:`UNCOMPARED`)."""
    fo, fn = _flatten(old), _flatten(new)
    return [f"{k}: {fo.get(k, '<absent>')!r} -> {fn.get(k, '<absent>')!r}" for k in sorted(set(fo) | set(fn))
            if fo.get(k, "<absent>") != fn.get(k, "<absent>") and not k.startswith(UNCOMPARED)]


def _identity(plan: EvalPlan) -> tuple[dict[str, Any], dict[str, Any]]:
    """(identity of the run without its agents, the agents' specs by label)."""
    run = to_dict(plan.run_config)
    specs = run.pop("agents", None) if isinstance(run, dict) else None
    return {"run": run, "source": dict(plan.source, seed=plan.seed)}, dict(specs or {})


@dataclass
class _Prepared:
    """What :func:`_check_folder` decided; :func:`_write_folder` writes it."""

    config: dict[str, Any]
    records: LoadedRecords


def _check_folder(plan: EvalPlan) -> _Prepared:
    """Check a resume against the folder (command, config, episodes, records) without writing anything.

    Raises:
        SemNavError: another command's run, a different config or agent settings (unless ``force``),
            other episodes, a corrupted record file, a config that is not strict JSON.
    """
    out = plan.out_dir
    cfg_path = out / CONFIG_JSON
    ident, specs = json.loads(json.dumps(_identity(plan)))  # tuples -> lists, as read back
    previous: list[Any] = []
    agents = list(plan.agents)
    owner = folder_command(out)
    if owner is not None and owner != plan.command:
        what = owner_text(owner)
        if not plan.force:
            raise SemNavError(f"{out} holds {what}; use another --out, or --force to write there anyway")
        log.warning("%s holds %s; writing there anyway (--force)", out, what)
    if cfg_path.is_file() and owner not in ("unknown", "invalid"):
        with folder_errors(out):
            old = json.loads(cfg_path.read_text(encoding="utf-8"))
        old_specs = dict(old.get("agent_specs") or {})
        changed = [label for label in specs if label in old_specs and old_specs[label] != specs[label]]
        if changed and not plan.force:
            label = changed[0]
            raise SemNavError(f"{out} holds agent {label!r} with other settings ({old_specs[label]} -> {specs[label]}); "
                              "give this configuration another label, use another --out, or --force")
        specs = {**old_specs, **specs}
        old_ident = {"run": old.get("run"), "source": old.get("source")}
        diffs = config_differences(old_ident, ident)
        if diffs:
            shown = "; ".join(diffs[:4]) + (f"; and {len(diffs) - 4} more" if len(diffs) > 4 else "")
            if not plan.force:
                raise SemNavError(f"{out} holds a run with a different config ({shown}); use another --out, "
                                  "or --force to resume anyway")
            log.warning("resuming %s with a different config (--force): %s", out, shown)
            previous = list(old.get("previous", [])) + [old_ident]
        else:
            previous = list(old.get("previous", []))
        agents = list(dict.fromkeys([*old.get("agents", []), *plan.agents]))
    ep_path = out / EPISODES_FILENAME
    if ep_path.is_file() and not plan.force:
        saved = {e.episode_id: e for e in load_episodes(ep_path, plan.run_config.limits)}
        bad = [e.episode_id for e in plan.episodes if e.episode_id in saved and saved[e.episode_id] != e]
        if bad:
            raise SemNavError(f"{out}: episodes {bad[:3]} differ from the saved episode set; use another --out")
    with folder_errors(out):
        records = RecordFile(out / RECORDS_FILENAME).load(repair=False)  # a corrupted file: refused here
    data = {
        "command": plan.command,
        **ident,
        "agents": agents,
        "agent_specs": specs,
        "episodes": len(plan.episodes),
        "workers": plan.workers,
        "backend": plan.backend,
        "save_videos": plan.save_videos,
        "updated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    if plan.episode_draw:
        data["episode_draw"] = plan.episode_draw
    if previous:
        data["previous"] = previous
    try:
        json.dumps(data, allow_nan=False)
    except ValueError as e:
        raise SemNavError(f"the run config cannot be saved as JSON ({e}): a setting is not a finite number") from None
    return _Prepared(config=data, records=records)


def _write_folder(plan: EvalPlan, prep: _Prepared) -> None:
    """Write ``episodes.json.gz`` and ``config.json`` of this invocation; drop a torn record tail."""
    out = plan.out_dir
    with folder_errors(out):
        save_episodes(list(plan.episodes), out / EPISODES_FILENAME)
        write_json(out / CONFIG_JSON, prep.config)
        for name, data in plan.extra_files.items():
            write_json(out / name, data)
        RecordFile(out / RECORDS_FILENAME).repair(prep.records)


# ----------------------------------------------------------------------------- progress
class _Running:
    """Running SR / SPL per agent for the progress bar."""

    def __init__(self, agents: Sequence[str]) -> None:
        self.n = dict.fromkeys(agents, 0)
        self.s = dict.fromkeys(agents, 0.0)
        self.p = dict.fromkeys(agents, 0.0)
        self.errors = 0

    def add(self, d: Mapping[str, Any]) -> None:
        a = str(d["agent"])
        if is_error(d):
            self.errors += 1
            return
        if a not in self.n:
            return
        r = EpisodeRecord.from_json(d)
        self.n[a] += 1
        self.s[a] += 1.0 if r.success else 0.0
        self.p[a] += spl(r)

    def postfix(self) -> str:
        parts = []
        for a, n in self.n.items():
            if n:
                parts.append(f"{a + ' ' if len(self.n) > 1 else ''}SR {self.s[a] / n:.2f} SPL {self.p[a] / n:.2f}")
        if self.errors:
            parts.append(f"errors {self.errors}")
        return " | ".join(parts)


# ----------------------------------------------------------------------------- dispatch
def _run_serial(setup: WorkerSetup, jobs: list[Job], sink: Any) -> None:
    worker = Worker(setup)
    done = False
    try:
        for job in jobs:
            sink(worker.run(job))
        done = True
    finally:
        worker.close(wait=done)  # an interrupt or a fatal error does not wait for calls still out


def _stop_pool(pool: cf.ProcessPoolExecutor, grace_s: float = 2.0) -> None:
    """Stop a pool now: cancel what is queued and terminate its worker processes (their running jobs are lost).

    ``shutdown(wait=False)`` alone would leave the workers running their current job (and the parent
    waiting for them at exit, or orphaned by a second signal).
    """
    procs = list((getattr(pool, "_processes", None) or {}).values())  # private, stable since Python 3.3
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(grace_s)
        if proc.is_alive():
            proc.kill()
            proc.join(grace_s)


def _run_pool(setup: WorkerSetup, jobs: list[Job], sink: Any, workers: int, max_deaths_in_a_row: int = 3) -> None:
    """Run jobs on a spawn pool, at most ``2 * workers`` in flight, submitted in order.

    If the pool breaks (a worker process died: a crash in native code, the OOM killer), the jobs
    that were in flight are run again one at a time in a one-process pool: the one that kills its
    worker again gets an error record and the others their normal records; then the full pool
    resumes. ``max_deaths_in_a_row`` isolated jobs dying one after the other stop the run.
    """
    ctx = multiprocessing.get_context("spawn")
    order = {job: i for i, job in enumerate(jobs)}
    pending = list(reversed(jobs))  # pop() gives the next job in order
    isolate: list[Job] = []  # in flight when the pool broke: rerun one at a time
    deaths_in_a_row = 0
    while pending or isolate:
        isolating = bool(isolate)
        pool = cf.ProcessPoolExecutor(max_workers=1 if isolating else min(workers, len(pending)), mp_context=ctx,
                                      initializer=init_worker, initargs=(setup,))
        in_flight: dict[cf.Future[dict[str, Any]], Job] = {}
        broken = False
        try:
            while not broken and (in_flight or (isolate if isolating else pending)):
                if isolating:
                    if not in_flight:
                        job = isolate.pop()
                        in_flight[pool.submit(run_job, job)] = job
                else:
                    while pending and len(in_flight) < 2 * workers:
                        job = pending.pop()
                        in_flight[pool.submit(run_job, job)] = job
                done, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: order[in_flight[f]]):
                    if isinstance(fut.exception(), cf.process.BrokenProcessPool):
                        broken = True
                        continue
                    del in_flight[fut]
                    sink(fut.result())  # any other exception is fatal and propagates
                    if isolating:
                        deaths_in_a_row = 0
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown(wait=not broken, cancel_futures=broken)
        if not broken:
            continue
        for fut, job in sorted(in_flight.items(), key=lambda fj: order[fj[1]], reverse=True):
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                sink(fut.result())
            elif isolating:
                log.error("episode %s (agent %s) killed its worker process", job.spec.episode_id, job.agent)
                sink(error_record(job, message="the worker process died while running this episode"))
                deaths_in_a_row += 1
            else:
                isolate.append(job)
        log.error("a worker process died; %d episode(s) to re-run one at a time", len(isolate))
        if deaths_in_a_row >= max_deaths_in_a_row:
            raise SemNavError(f"worker processes died on {deaths_in_a_row} episodes in a row; giving up (see the log)")


def _dispatch(plan: EvalPlan, setup: WorkerSetup, jobs: list[Job], sink: Any, session: RaySession | None) -> None:
    """Run the jobs where the plan says: on the Ray session's actors, in this process, or in a process pool."""
    if session is not None:
        session.run(setup, jobs, sink)
    elif plan.workers == 1 or len(jobs) == 1:
        _run_serial(setup, jobs, sink)
    else:
        _run_pool(setup, jobs, sink, plan.workers)


def run_eval(plan: EvalPlan) -> dict[str, Any]:
    """Run (or resume) an evaluation and write its folder (see the module docstring).

    Returns:
        The summary (as written to ``summary.json``).

    Raises:
        SemNavError: a config mismatch on resume, a locked (:class:`FolderLocked`) or corrupted
            folder, a folder of another command, a file-system error on the folder, or a fatal
            error in a worker (no renderer, an agent that cannot be built); with the ``"ray"`` backend,
            ray not installed (:class:`~semnav.errors.DependencyNotInstalled`) or a cluster that cannot
            be reached (both before anything is written).
    """
    from tqdm import tqdm

    if plan.backend == "ray":
        require_ray()
    for name in plan.agents:  # bad names or overrides: one clear error before anything runs
        plan.agent_factory(name, plan.run_config)
    out = Path(plan.out_dir)
    with lock_folder(out), contextlib.ExitStack() as stack:
        prep = _check_folder(plan)  # everything checked before anything is written
        session = None
        if plan.backend == "ray":  # connected before anything is written; not started for a finished run
            done_before = prep.records.keys(include_errors=not plan.retry_errors)
            needed = any((a, e.episode_id) not in done_before for e in plan.episodes for a in plan.agents)
            session = stack.enter_context(ray_session(plan.ray, needed))
        _write_folder(plan, prep)
        rf = RecordFile(out / RECORDS_FILENAME)
        loaded = prep.records
        if plan.retry_errors and loaded.errors:
            log.info("retrying %d episode(s) with error records", len(loaded.errors))
            loaded.rows = [d for d in loaded.rows if not is_error(d)]
            with folder_errors(out):
                rf.rewrite(loaded.rows)
        done = loaded.keys()
        planned = {(a, e.episode_id) for e in plan.episodes for a in plan.agents}
        jobs = [Job(a, spec, media=i < plan.save_videos) for i, spec in enumerate(plan.episodes) for a in plan.agents
                if (a, spec.episode_id) not in done]
        running = _Running(plan.agents)
        for d in loaded.rows:
            if record_key(d) in planned:
                running.add(d)
        skipped = len(planned) - len(jobs)
        if skipped:
            log.info("resuming %s: %d of %d (agent, episode) pairs already done", out, skipped, len(planned))
        bar = tqdm(total=len(planned), initial=skipped, unit="ep", desc="eval", disable=not plan.progress,
                   dynamic_ncols=True, smoothing=0.05)
        bar.set_postfix_str(running.postfix())

        def sink(rec: dict[str, Any]) -> None:
            with folder_errors(out):
                rf.append(rec)
            running.add(rec)
            bar.update(1)
            bar.set_postfix_str(running.postfix())

        setup = WorkerSetup(houses=plan.houses, run_config=plan.run_config, agent_factory=plan.agent_factory,
                            run_seed=plan.seed, media_dir=out / VIDEOS_DIR, video_height=plan.video_height,
                            env_factory=plan.env_factory, view=plan.view)
        try:
            if jobs:
                _dispatch(plan, setup, jobs, sink, session)
        finally:
            bar.close()
        stack.close()  # the Ray session ends before the report is written
        with folder_errors(out):
            return write_report(out, prep.config["agents"])


__all__ = ["BACKENDS", "EPISODES_FILENAME", "LOCK_FILENAME", "UNCOMPARED", "VIDEOS_DIR", "EvalPlan", "FolderLocked",
           "check_out_dir", "config_differences", "folder_command", "folder_errors", "lock_folder", "owner_text", "run_eval"]
