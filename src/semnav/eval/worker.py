"""One evaluation worker: its own env (renderer, GL context) and agents; runs jobs, returns record dicts.

The same :class:`Worker` runs in the parent process (``workers=1``) and, through
:func:`init_worker` / :func:`run_job`, in each process of a spawn-context pool, so both paths
execute identical code. A job never raises: a crash inside an episode becomes an error record.
Media (video and top-down PNG) of a job are written by the worker itself under ``media_dir``,
each through a temporary file renamed into place.

A pool worker never outlives its parent: :func:`init_worker` asks the kernel to kill it when the
parent dies (Linux ``PR_SET_PDEATHSIG``) and starts a watchdog thread that exits the process once
its parent is gone (any POSIX system), so a parent killed by SIGKILL leaves no workers running (and
the multiprocessing resource tracker, whose pipe the workers hold, exits after them).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semnav.errors import DependencyNotInstalled, RendererUnavailable, SemNavError, VLMFatalError
from semnav.eval.agents import AgentFactory, build_agent
from semnav.eval.records import ErrorRecord
from semnav.eval.run_config import RunConfig
from semnav.eval.runner import episode_seed, run_episode
from semnav.interfaces import Agent
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.wrappers import StepHook

if TYPE_CHECKING:
    from semnav.viz.live_view import ViewTarget

log = logging.getLogger(__name__)

FATAL_ERRORS: tuple[type[BaseException], ...] = (RendererUnavailable, DependencyNotInstalled, VLMFatalError)
"""Errors that stop the whole evaluation instead of becoming an error record (a scorer that cannot score
stops the run: its episodes would otherwise finish on neutral scores)."""


@dataclass(frozen=True)
class WorkerSetup:
    """Everything a worker needs, picklable.

    Attributes:
        houses: the house source (a :class:`~semnav.sim.houses.HouseSource`).
        run_config: the resolved run config (its ``sim`` makes the env; passed to the agent factory).
        agent_factory: ``(name, run_config) -> Agent``.
        run_seed: the evaluation seed (episode seeds derive from it).
        media_dir: where videos and top-down PNGs go (``<media_dir>/<agent>/<episode_id>.mp4|.png``).
        video_fps: frames per second of the videos.
        video_height: minimum panel height in pixels of the videos.
        env_factory: a picklable ``() -> env`` used instead of an :class:`~semnav.sim.env.ObjectNavEnv` of
            ``houses`` (e.g. :class:`semnav.envs.habitat.env.HabitatEnvFactory`).
        view: stream every step to Rerun (:mod:`semnav.viz.live_view`; one worker only), or None.
    """

    houses: Any
    run_config: RunConfig
    agent_factory: AgentFactory = build_agent
    run_seed: int = 0
    media_dir: Path | None = None
    video_fps: int = 8
    video_height: int = 360
    env_factory: Callable[[], Any] | None = None
    view: ViewTarget | None = None


@dataclass(frozen=True)
class Job:
    """One (agent, episode) to run.

    Attributes:
        agent: agent name.
        spec: the episode.
        media: write its video and top-down PNG.
    """

    agent: str
    spec: EpisodeSpec
    media: bool = False


def error_record(job: Job, exc: BaseException | None = None, message: str | None = None) -> dict[str, Any]:
    """The error record of a job that crashed (from the exception being handled, or a message)."""
    s = job.spec
    if exc is not None:
        one = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
        tb = "".join(traceback.format_exception(exc))
    else:
        one, tb = message or "unknown error", ""
    return ErrorRecord(episode_id=s.episode_id, agent=job.agent, error=one, house_id=s.house_id,
                       object_category=s.object_category, geodesic_distance=s.geodesic_distance, traceback=tb).to_json()


class Worker:
    """Runs jobs with one env and one instance per agent name (built on first use)."""

    def __init__(self, setup: WorkerSetup) -> None:
        from semnav.sim.env import ObjectNavEnv

        self.setup = setup
        self.env: Any = (setup.env_factory() if setup.env_factory is not None
                         else ObjectNavEnv(setup.houses, setup.run_config.sim))
        self.agents: dict[str, Agent] = {}
        self._view_stream: Any = None

    def close(self, wait: bool = False) -> None:
        """Release the agents' background work (e.g. scorer threads), the renderer and the live view's stream.

        Args:
            wait: wait for the scorer calls still out (a run that ended normally: what they log comes
                before the run's last lines, and the process would wait for them at exit anyway).
        """
        for agent in self.agents.values():
            agent.close(wait)
        self.env.close()
        if self._view_stream is not None:
            stream, self._view_stream = self._view_stream, None
            stream.close()

    def _view(self, job: Job) -> StepHook | None:
        """The live view's step hook of a job (None without a view)."""
        if self.setup.view is None:
            return None
        from semnav.viz.live_view import EpisodeView, ViewStream

        if self._view_stream is None:
            self._view_stream = ViewStream(self.setup.view)
        s = job.spec
        return EpisodeView(self._view_stream, job.agent, s.episode_id, s.object_category,
                           (s.start_position[0], s.start_position[1], s.start_yaw), self.env.camera)

    def agent(self, name: str) -> Agent:
        """The agent instance for ``name``."""
        if name not in self.agents:
            self.agents[name] = self.setup.agent_factory(name, self.setup.run_config)
        return self.agents[name]

    def run(self, job: Job) -> dict[str, Any]:
        """Run one job; return its record dict (an error record if the episode raised).

        Raises:
            Exceptions that no episode can survive: building the agent fails, no GL renderer
            (:class:`~semnav.errors.RendererUnavailable`), a missing optional dependency.
        """
        agent = self.agent(job.agent)
        try:
            seed = episode_seed(self.setup.run_seed, job.agent, job.spec.episode_id)
            view = self._view(job)
            if job.media and self.setup.media_dir is not None:
                return self._run_with_media(agent, job, seed, view)
            return run_episode(self.env, agent, job.spec, job.agent, on_step=view, seed=seed).to_json()
        except FATAL_ERRORS:
            raise
        except Exception as e:  # noqa: BLE001 - recorded, the run goes on
            log.warning("episode %s (agent %s) crashed: %s", job.spec.episode_id, job.agent, e)
            return error_record(job, e)

    def _run_with_media(self, agent: Agent, job: Job, seed: int, view: StepHook | None = None) -> dict[str, Any]:
        from semnav.viz.episode import save_topdown
        from semnav.viz.topdown import EpisodeTopDown, TopDownCanvas
        from semnav.viz.video import EpisodeVideoRecorder, VideoWriter

        assert self.setup.media_dir is not None
        spec = job.spec
        task = self.env.task_for(spec)
        goal = task.goal(spec.object_category)
        cfg = self.setup.run_config.sim
        ph = max(int(cfg.height), self.setup.video_height)
        canvas = TopDownCanvas.fit(task.house, ph, 2 * ph)
        td = EpisodeTopDown(canvas, task.house, spec.object_category, spec.start_position, spec.start_yaw, goal)
        out = self.setup.media_dir / job.agent
        writer = VideoWriter(out / f"{spec.episode_id}.mp4", fps=self.setup.video_fps)
        rec_hook = EpisodeVideoRecorder(td, writer, ph, target=spec.object_category)
        try:
            rec = run_episode(self.env, agent, spec, job.agent, on_step=rec_hook if view is None else both(rec_hook, view),
                              seed=seed)
        except BaseException:
            writer.abort()
            raise
        video = writer.close()
        png = save_topdown(task.house, goal, rec, out / f"{spec.episode_id}.png", agent_record=rec_hook.final_record,
                           start=(spec.start_position[0], spec.start_position[1], spec.start_yaw))
        d = rec.to_json()
        d["extra"] = dict(d["extra"] or {}, media=[str(video.name), str(png.name)])
        return d


def both(first: StepHook, second: StepHook) -> StepHook:
    """A step hook that calls ``first`` then ``second``."""

    def hook(obs: dict[str, Any], info: dict[str, Any], action: Any, record: Any) -> None:
        first(obs, info, action, record)
        second(obs, info, action, record)

    return hook


_WORKER: Worker | None = None

PARENT_POLL_S = 0.5
"""How often the watchdog thread of a pool worker checks that its parent is alive (seconds)."""


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def die_with_parent(parent_pid: int | None = None) -> None:
    """Make this process exit when its parent (``parent_pid``, default the multiprocessing parent) dies.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``); everywhere a
    daemon thread polls ``os.getppid()`` every :data:`PARENT_POLL_S` seconds and calls ``os._exit``
    (a worker has nothing to flush: only the parent writes records). A process whose parent is already
    gone exits at once.
    """
    if parent_pid is None:
        parent = multiprocessing.parent_process()
        parent_pid = parent.pid if parent is not None else None
    if parent_pid is None:
        return
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog alone
            pass
    if _parent_gone(parent_pid):
        os._exit(1)

    def watch() -> None:
        while not _parent_gone(parent_pid):
            threading.Event().wait(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="semnav-parent-watchdog", daemon=True).start()


def init_worker(setup: WorkerSetup) -> None:
    """Pool initializer: tie this process's life to the parent's, then build its worker."""
    global _WORKER
    die_with_parent()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    _WORKER = Worker(setup)


def run_job(job: Job) -> dict[str, Any]:
    """Pool task: run one job in this process's worker.

    Raises:
        SemNavError: for a fatal error (see :meth:`Worker.run`), re-raised as a plain
            :class:`~semnav.errors.SemNavError` with the same message, which always pickles back to
            the parent (some error classes take other constructor arguments); the traceback is logged here.
            A :class:`~semnav.errors.VLMFatalError` keeps its class (its constructor takes the message).
    """
    if _WORKER is None:
        raise RuntimeError("init_worker was not called in this process")
    try:
        return _WORKER.run(job)
    except VLMFatalError as e:  # keeps its class (and the CLI's exit status 3) across the process boundary
        log.error("fatal error in a worker: %s", e)
        raise type(e)(str(e)) from None
    except SemNavError as e:
        log.error("fatal error in a worker: %s", e)
        raise SemNavError(str(e)) from None
    except Exception as e:
        log.exception("fatal error in a worker")
        raise SemNavError(f"worker process: {type(e).__name__}: {e}") from None


__all__ = ["FATAL_ERRORS", "PARENT_POLL_S", "Job", "Worker", "WorkerSetup", "die_with_parent", "error_record",
           "init_worker", "run_job"]
