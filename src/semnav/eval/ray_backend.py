"""Evaluation on a Ray cluster (``semnav eval --backend ray``): the same jobs, records and guarantees as the pool.

:func:`semnav.eval.evaluate.run_eval` builds the jobs, owns ``episodes.jsonl`` and its sink (the only
writer of records, in the driver) and hands the jobs to :meth:`RaySession.run`, beside its serial and
process-pool dispatch. Ray is an extra (``pip install "semnav[ray]"``): this module imports it only
inside :func:`require_ray` and :class:`RaySession`, so importing the module costs nothing.

Actors, not tasks. Each :class:`EvalActor` is one Ray worker process that holds one
:class:`~semnav.eval.worker.Worker` (one renderer, one GL context, one agent instance per name), built
once by :func:`~semnav.eval.worker.init_worker` and running jobs through
:func:`~semnav.eval.worker.run_job`, exactly the code a pool worker runs. A task per episode would
rebuild the renderer and the agents for every episode. The driver keeps one job in flight per
actor, gives the next job (in order) to whichever actor is free, and writes each record as it comes
back; an actor that has not started yet (the cluster has no room for it now, or an autoscaler is
adding a node) simply gets no job.

How many actors: :attr:`RayOptions.actors` (``--workers N``), or by default as many as the cluster's
resources fit at the start of the run (its CPUs divided by :attr:`RayOptions.cpus_per_episode`, and
its GPUs by :attr:`RayOptions.gpus_per_episode` when that is not 0), never more than there are jobs.

A dead actor (its process killed, its node gone, the OOM killer): its job goes back to the front of the
queue and runs on the next free actor, and a new actor replaces the dead one wherever the cluster has
room (a dead node offers none). A job whose actor died more than :attr:`RayOptions.max_retries` times
gets the pool's error record (``"the worker process died while running this episode"``); as in the
pool, :data:`MAX_EXHAUSTED_IN_A_ROW` such episodes one after the other, or
:data:`MAX_START_DEATHS_PER_ACTOR` times the actor count of actors dying before they could run
anything, stop the run with a :class:`~semnav.errors.SemNavError`. A fatal error of a worker (no
renderer, an agent that cannot be built, a scorer that gave up) stops the run with its one-line message
and class, as in the pool.

Determinism: an episode's seed depends only on (run seed, agent, episode id) and every agent is reset
at each episode, so a record does not depend on which actor or node ran it, in what order, or how
many times its actor died before; only the timing entries of ``extra`` differ between runs.

Lifetimes. Without an address, a new local Ray instance is started (``address="local"``: never one
found through ``RAY_ADDRESS``) and shut down at the end of the run; a process that already called
``ray.init`` (a test, a notebook) is used as it is and left running. The actors are killed at the end
of the run, and at once when it stops on an exception (an interrupt, a termination signal, a full
disk). A driver killed by SIGKILL takes its actors with it: Ray kills the actors of a job whose driver
is gone, and a local instance started by the driver shares its fate.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import TracebackType
from typing import Any

from semnav.errors import DependencyNotInstalled, SemNavError
from semnav.eval.worker import Job, WorkerSetup, error_record, init_worker, run_job

log = logging.getLogger(__name__)

DIED_MESSAGE = "the worker process died while running this episode"
"""The error of a job whose actor died more than ``max_retries`` times (the pool's message)."""

MAX_EXHAUSTED_IN_A_ROW = 3
"""Jobs one after the other that used up their retries (each killed its actor every time) stop the run."""

MAX_START_DEATHS_PER_ACTOR = 3
"""Actors dying before they ran anything, in a row, per actor of the run, that stop the run."""

NO_ACTOR_WARNING_S = 60.0
"""Warn when no actor has started after this many seconds (the cluster lacks the resources of one)."""

CLOSE_TIMEOUT_S = 10.0
"""How long the actors get to close their workers at the end of a run before they are killed (seconds)."""

_POLL_S = 5.0
"""Longest wait for a result before the driver looks at its actors again (seconds)."""


@dataclass(frozen=True)
class RayOptions:
    """How ``--backend ray`` uses the cluster.

    Attributes:
        address: the cluster: ``None`` starts a new local Ray instance for the run, ``"auto"`` connects to
            the one started on this machine by ``ray start --head``, ``"HOST:PORT"`` to a head node's GCS,
            ``"ray://HOST:PORT"`` through Ray Client.
        actors: number of actors (each runs one episode at a time); ``None``: as many as the cluster's
            resources fit at the start of the run.
        cpus_per_episode: CPUs reserved by each actor (fractional below 1: several actors share a CPU,
            for agents that mostly wait on a remote VLM).
        gpus_per_episode: GPUs reserved by each actor (fractional below 1: several actors share a GPU,
            e.g. a local detector or VLM in each actor); 0: none.
        max_retries: times an episode is run again after its actor died while running it; then it gets
            an error record.
    """

    address: str | None = None
    actors: int | None = None
    cpus_per_episode: float = 1.0
    gpus_per_episode: float = 0.0
    max_retries: int = 3

    def __post_init__(self) -> None:
        if self.actors is not None and self.actors < 1:
            raise SemNavError(f"the number of Ray actors must be >= 1, got {self.actors}")
        for name, v in (("cpus_per_episode", self.cpus_per_episode), ("gpus_per_episode", self.gpus_per_episode)):
            flag = f"--ray-{name.replace('_', '-')}"
            if not math.isfinite(v) or v < 0:
                raise SemNavError(f"{flag} must be a finite number >= 0, got {v}")
            if v > 1 and v != int(v):
                raise SemNavError(f"{flag} must be a fraction below 1 or a whole number (Ray's rule), got {v}")
        if self.max_retries < 0:
            raise SemNavError(f"max_retries must be >= 0, got {self.max_retries}")
        if self.address is not None and not self.address.strip():
            raise SemNavError("--ray-address must not be empty")


def require_ray() -> Any:
    """Import and return the ``ray`` module.

    Raises:
        DependencyNotInstalled: ray is not installed (``pip install "semnav[ray]"``).
    """
    try:
        import ray
    except ImportError:
        raise DependencyNotInstalled("--backend ray", "ray", "ray") from None
    return ray


class EvalActor:
    """One Ray actor: a worker process with its own :class:`~semnav.eval.worker.Worker` (renderer and agents).

    Wrapped with ``ray.remote`` by :class:`RaySession`; the same functions as a pool worker's run inside.
    """

    def start(self, setup: WorkerSetup) -> dict[str, Any]:
        """Build this process's worker; return where it runs (``pid``, ``node``: Ray's node id).

        Raises:
            SemNavError: the worker cannot be built (e.g. no renderer), with the error's one line
                (a plain SemNavError, which always unpickles in the driver).
        """
        try:
            init_worker(setup)
        except SemNavError as e:
            log.error("fatal error in a Ray actor: %s", e)
            raise SemNavError(str(e)) from None
        except Exception as e:
            log.exception("fatal error in a Ray actor")
            raise SemNavError(f"Ray actor: {type(e).__name__}: {e}") from None
        import ray

        return {"pid": os.getpid(), "node": ray.get_runtime_context().get_node_id()}

    def run(self, job: Job) -> dict[str, Any]:
        """Run one job (:func:`~semnav.eval.worker.run_job`): its record dict, an error record if it raised."""
        return run_job(job)

    def close(self) -> None:
        """Release the worker's agents and renderer (before the actor is killed)."""
        from semnav.eval import worker

        if worker._WORKER is not None:
            worker._WORKER.close()
            worker._WORKER = None


@dataclass
class _Actor:
    """The driver's view of one actor."""

    handle: Any
    started: bool = False
    where: str = ""


class RaySession:
    """A connection to a Ray cluster for one evaluation; a context manager.

    Entering connects (or starts a local instance) so that a bad address fails before the run folder is
    written; :meth:`run` runs jobs on actors; leaving kills the actors still alive and shuts Ray down if
    this session started it.

    Raises:
        DependencyNotInstalled: ray is not installed.
        SemNavError: the cluster cannot be reached.
    """

    def __init__(self, options: RayOptions) -> None:
        self.options = options
        self.ray: Any = None
        self._started_ray = False
        self._actors: dict[Any, _Actor] = {}  # handle -> state

    # ------------------------------------------------------------------ connection
    def __enter__(self) -> RaySession:
        ray = require_ray()
        self.ray = ray
        if ray.is_initialized():
            if self.options.address is not None:
                log.warning("this process is already connected to Ray: --ray-address %s is not used",
                            self.options.address)
            return self
        address = self.options.address or "local"
        _probe(address)
        with _signal_handlers_kept():
            try:
                ray.init(address=address, logging_level=logging.WARNING)
            except (ConnectionError, RuntimeError, ValueError) as e:
                if address == "local":
                    raise SemNavError(f"cannot start a local Ray instance: {_first_line(e)}") from e
                if address == "auto" and isinstance(e, ConnectionError):
                    raise SemNavError("--ray-address auto: no Ray cluster runs on this machine (start one with "
                                      "`ray start --head`, or give --ray-address HOST:PORT)") from e
                raise SemNavError(f"cannot connect to the Ray cluster at {address}: {_first_line(e)}") from e
        self._started_ray = True
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            self._kill_all()
        finally:
            if self._started_ray:
                self.ray.shutdown()
                self._started_ray = False

    # ------------------------------------------------------------------ sizing
    def actor_count(self, jobs: int) -> int:
        """How many actors a run of ``jobs`` jobs starts (see :attr:`RayOptions.actors`)."""
        o = self.options
        res = self.ray.cluster_resources()
        cpus, gpus = float(res.get("CPU", 0.0)), float(res.get("GPU", 0.0))
        fits: list[int] = []
        if o.cpus_per_episode > 0:
            fits.append(int(cpus / o.cpus_per_episode + 1e-9))
        if o.gpus_per_episode > 0:
            fits.append(int(gpus / o.gpus_per_episode + 1e-9))
        fit = min(fits) if fits else int(cpus)
        nodes = sum(1 for n in self.ray.nodes() if n.get("Alive"))
        if o.actors is None:
            n = max(1, fit)
            how = "as many as it fits"
        else:
            n = o.actors
            how = "--workers"
            if n > fit:
                log.warning("%d Ray actors asked for; the cluster fits %d now: the others wait for room", n, fit)
        if fit < 1:
            log.warning("the Ray cluster (%g CPU, %g GPU) has no room for one actor (%g CPU, %g GPU): the run waits "
                        "until it does (an autoscaler may add a node)", cpus, gpus, o.cpus_per_episode,
                        o.gpus_per_episode)
        n = min(n, jobs)
        log.info("Ray: %d actor(s) (%s; %g CPU, %g GPU each) on %d node(s) with %g CPU, %g GPU", n, how,
                 o.cpus_per_episode, o.gpus_per_episode, nodes, cpus, gpus)
        return n

    # ------------------------------------------------------------------ actors
    def _spawn(self, remote_cls: Any, setup_ref: Any, starting: dict[Any, Any]) -> None:
        o = self.options
        handle = remote_cls.options(num_cpus=o.cpus_per_episode, num_gpus=o.gpus_per_episode,
                                    max_restarts=0, max_task_retries=0).remote()
        self._actors[handle] = _Actor(handle)
        starting[handle.start.remote(setup_ref)] = handle

    def _kill(self, handle: Any) -> None:
        self._actors.pop(handle, None)
        with contextlib.suppress(Exception):
            self.ray.kill(handle, no_restart=True)

    def _kill_all(self, close_first: bool = False) -> None:
        """Kill every actor still alive; with ``close_first`` give them :data:`CLOSE_TIMEOUT_S` to close their workers."""
        if not self._actors:
            return
        if close_first:
            refs = [a.handle.close.remote() for a in self._actors.values() if a.started]
            with contextlib.suppress(Exception):
                self.ray.wait(refs, num_returns=len(refs), timeout=CLOSE_TIMEOUT_S)
        for handle in list(self._actors):
            self._kill(handle)

    def _lost_errors(self) -> tuple[type[BaseException], ...]:
        """The exceptions of ``ray.get`` that mean the actor (or its node, or the result) is gone."""
        exc = self.ray.exceptions
        names = ("RayActorError", "WorkerCrashedError", "ObjectLostError", "NodeDiedError")
        return tuple(getattr(exc, n) for n in names if isinstance(getattr(exc, n, None), type))

    def _fatal(self, e: BaseException) -> BaseException:
        """The exception to raise for a job or a start that raised in its actor (a fatal error: one line, its class)."""
        cause = getattr(e, "cause", None)
        if isinstance(cause, SemNavError):
            return cause
        what = f"{type(cause).__name__}: {cause}" if cause is not None else str(e).strip().splitlines()[0]
        return SemNavError(f"Ray actor: {what}")

    # ------------------------------------------------------------------ dispatch
    def run(self, setup: WorkerSetup, jobs: list[Job], sink: Callable[[dict[str, Any]], None]) -> None:
        """Run ``jobs`` on actors and give each record (once per job) to ``sink``, in the driver.

        Raises:
            SemNavError: a fatal error in an actor (its message and class), or actors dying over and over
                (see the module docstring).
        """
        if not jobs:
            return
        ray = self.ray
        if ray is None:
            raise RuntimeError("RaySession.run outside its `with` block")
        st = _Dispatch(jobs, sink, self._lost_errors(), ray.remote(EvalActor), self.actor_count(len(jobs)),
                       ray.put(setup))
        try:
            for _ in range(st.n):
                self._spawn(st.remote_cls, st.setup_ref, st.starting)
            while st.pending or st.running:
                while st.idle and st.pending:
                    handle = st.idle.pop()
                    job = st.pending.popleft()
                    st.running[handle.run.remote(job)] = (handle, job)
                for ref in self._ready(st):
                    if ref in st.starting:
                        self._started(st, ref)
                    else:
                        self._finished(st, ref)
        except BaseException:
            self._kill_all()  # at once: their running jobs are lost, the records so far are kept
            raise
        self._kill_all(close_first=True)

    def _ready(self, st: _Dispatch) -> list[Any]:
        """The start and run refs ready now (waiting up to :data:`_POLL_S`), starts first, then jobs in order."""
        ray = self.ray
        refs = [*st.starting, *st.running]
        ready, _ = ray.wait(refs, num_returns=1, timeout=_POLL_S)
        if ready:  # everything that is ready now, not only the first
            ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
        elif not st.warned and not any(a.started for a in self._actors.values()) \
                and time.monotonic() - st.t0 > NO_ACTOR_WARNING_S:
            st.warned = True
            log.warning("no Ray actor has started in %.0f s: does the cluster have %g CPU and %g GPU free for "
                        "one?", NO_ACTOR_WARNING_S, self.options.cpus_per_episode,
                        self.options.gpus_per_episode)
        return sorted(ready, key=lambda r: st.order[st.running[r][1]] if r in st.running else -1)

    def _respawn(self, st: _Dispatch) -> None:
        """Replace a dead actor while jobs wait and fewer than ``st.n`` are alive."""
        if st.pending and len(self._actors) < st.n:
            self._spawn(st.remote_cls, st.setup_ref, st.starting)

    def _started(self, st: _Dispatch, ref: Any) -> None:
        """An actor's start finished: idle it, or count its death and replace it."""
        handle = st.starting.pop(ref)
        try:
            where = self.ray.get(ref)
        except self.ray.exceptions.RayTaskError as e:
            raise self._fatal(e) from None
        except st.lost as e:
            self._kill(handle)
            st.start_deaths_in_a_row += 1
            log.error("a Ray actor died while starting: %s", _first_line(e))
            if st.start_deaths_in_a_row >= MAX_START_DEATHS_PER_ACTOR * st.n:
                raise SemNavError(f"{st.start_deaths_in_a_row} Ray actors in a row died before running an "
                                  "episode; giving up (see the log)") from None
            self._respawn(st)
            return
        state = self._actors[handle]
        state.started, state.where = True, f"pid {where['pid']} on node {where['node'][:8]}"
        log.debug("Ray actor started: %s", state.where)
        st.idle.append(handle)

    def _finished(self, st: _Dispatch, ref: Any) -> None:
        """A job finished: sink its record, or count its actor's death and retry it (or give it an error record)."""
        handle, job = st.running.pop(ref)
        try:
            rec = self.ray.get(ref)
        except self.ray.exceptions.RayTaskError as e:
            raise self._fatal(e) from None
        except st.lost as e:
            where = self._actors[handle].where if handle in self._actors else "?"
            self._kill(handle)
            st.deaths[job] += 1
            log.error("a Ray actor (%s) died while running episode %s (agent %s), death %d of this "
                      "episode: %s", where, job.spec.episode_id, job.agent, st.deaths[job], _first_line(e))
            if st.deaths[job] > self.options.max_retries:
                log.error("episode %s (agent %s) killed its actor %d times: error record",
                          job.spec.episode_id, job.agent, st.deaths[job])
                st.sink(error_record(job, message=DIED_MESSAGE))
                st.exhausted_in_a_row += 1
                if st.exhausted_in_a_row >= MAX_EXHAUSTED_IN_A_ROW:
                    raise SemNavError(f"Ray actors died on {st.exhausted_in_a_row} episodes in a row; giving "
                                      "up (see the log)") from None
            else:
                st.pending.appendleft(job)
            self._respawn(st)
            return
        st.start_deaths_in_a_row = st.exhausted_in_a_row = 0
        st.sink(rec)
        st.idle.append(handle)


class _Dispatch:
    """The driver's state during one :meth:`RaySession.run`.

    Args:
        jobs: the jobs, in order (records are sunk in that order among those ready at once).
        sink: where each record goes.
        lost: the ``ray.get`` exceptions that mean an actor is gone.
        remote_cls: the remote actor class.
        n: how many actors to keep alive.
        setup_ref: the object ref of the workers' setup.
    """

    def __init__(self, jobs: list[Job], sink: Callable[[dict[str, Any]], None],
                 lost: tuple[type[BaseException], ...], remote_cls: Any, n: int, setup_ref: Any) -> None:
        self.sink = sink
        self.lost = lost
        self.remote_cls = remote_cls
        self.n = n
        self.setup_ref = setup_ref
        self.order = {job: i for i, job in enumerate(jobs)}
        self.pending: collections.deque[Job] = collections.deque(jobs)
        self.deaths: dict[Job, int] = collections.Counter()
        self.starting: dict[Any, Any] = {}  # start ref -> handle
        self.running: dict[Any, tuple[Any, Job]] = {}  # run ref -> (handle, job)
        self.idle: list[Any] = []
        self.exhausted_in_a_row = 0
        self.start_deaths_in_a_row = 0
        self.t0 = time.monotonic()
        self.warned = False


PROBE_TIMEOUT_S = 10.0
"""How long a ``HOST:PORT`` address gets to accept a TCP connection before the run is refused (seconds)."""


def _probe(address: str) -> None:
    """Refuse a ``HOST:PORT`` address that accepts no TCP connection within :data:`PROBE_TIMEOUT_S`.

    ``ray.init`` itself retries an unreachable GCS for minutes; ``auto``, ``local`` and ``ray://`` addresses
    are left to Ray.

    Raises:
        SemNavError: nothing listens there (or the host cannot be resolved).
    """
    import socket

    host, sep, port = address.rpartition(":")
    if not sep or not host or "://" in address or not port.isdigit():
        return
    host = host.strip("[]")  # [IPv6]:PORT
    try:
        socket.create_connection((host, int(port)), timeout=PROBE_TIMEOUT_S).close()
    except OSError as e:
        why = e.strerror or str(e) or type(e).__name__
        raise SemNavError(f"cannot connect to the Ray cluster at {address}: {why} (is `ray start --head` running "
                          "there, and is the port open?)") from None


KEPT_SIGNALS: tuple[str, ...] = ("SIGINT", "SIGTERM", "SIGHUP")
"""Signals whose Python handlers :class:`RaySession` puts back after ``ray.init`` (names; absent ones skipped)."""


@contextlib.contextmanager
def _signal_handlers_kept() -> Iterator[None]:
    """Put this process's Python signal handlers back after the block.

    ``ray.init`` installs a native handler for SIGTERM (it logs a stack trace and ends the process) over
    Python's, so the CLI's SIGTERM would no longer stop the run the way SIGINT does (actors killed,
    exit status 143, re-run to resume); re-installing the Python handler that was there undoes that.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {}
    for name in KEPT_SIGNALS:
        if name in signal.Signals.__members__:  # a signal this platform lacks is skipped
            sig = signal.Signals[name]
            before[sig] = signal.getsignal(sig)
    try:
        yield
    finally:
        for sig, handler in before.items():
            if handler is not None:
                signal.signal(sig, handler)


def _first_line(e: BaseException) -> str:
    s = str(e).strip()
    return s.splitlines()[0] if s else type(e).__name__


@contextlib.contextmanager
def ray_session(options: RayOptions, needed: bool = True) -> Iterator[RaySession | None]:
    """A :class:`RaySession` for a run (``None`` when nothing is ``needed``: no Ray start for a finished run)."""
    if not needed:
        yield None
        return
    with RaySession(options) as session:
        yield session


__all__ = ["CLOSE_TIMEOUT_S", "DIED_MESSAGE", "KEPT_SIGNALS", "MAX_EXHAUSTED_IN_A_ROW", "MAX_START_DEATHS_PER_ACTOR",
           "NO_ACTOR_WARNING_S", "PROBE_TIMEOUT_S", "EvalActor", "RayOptions", "RaySession", "ray_session", "require_ray"]
