"""Scores in flight: asked at one step, fused at a later one (see :mod:`semnav.scoring.schedule`).

:class:`PendingScores` wraps any :class:`~semnav.interfaces.FrontierScorer`. Each request carries
an opaque ``payload`` (the agent's view wedge: where the answer belongs) and comes back with it.

* Foreground (``background=False``): the scorer answers inside :meth:`PendingScores.submit`; the
  answer is handed out ``delay_steps`` steps later (0: by the same step's :meth:`~PendingScores.due`).
  Deterministic: this is how a latency of k steps is measured with a local scorer.
* Background: the call runs on a thread pool of ``max_workers`` threads (the scorer must be
  thread-safe, as ``OpenAIVLMScorer`` is; its own concurrency limit, cache and retries apply).
  With ``exact=False`` an answer is handed out at the first step at least ``delay_steps`` after
  its request at which it has arrived, and nothing waits; with ``exact=True`` it is handed out at
  exactly that step, waiting for it if it is late.

An exception of the scorer (e.g. :class:`~semnav.errors.VLMFatalError`) is raised from the
:meth:`~PendingScores.due` that would hand its answer out (foreground: from ``submit``).
"""

from __future__ import annotations

import copy
import logging
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Fallback, LabelFrames
from semnav.interfaces import FrontierScorer

log = logging.getLogger(__name__)

P = TypeVar("P")


@dataclass(frozen=True)
class Answer(Generic[P]):
    """A delivered score.

    Attributes:
        step: the step of the frame it is about.
        payload: what :meth:`PendingScores.submit` was given with the frame.
        score: the scorer's value in [0, 1].
        answered: False when the value is the scorer's fallback (a :class:`~semnav.datatypes.Fallback`:
            no usable answer came).
    """

    step: int
    payload: P
    score: float
    answered: bool = True


@dataclass
class _Request(Generic[P]):
    step: int
    payload: P
    future: Future[float]


class PendingScores(Generic[P]):
    """Requests to one scorer and their answers, in request order.

    Args:
        scorer: the frontier scorer.
        delay_steps: an answer is handed out at the earliest this many steps after its request.
        background: run calls on a thread pool.
        exact: background answers are handed out at exactly ``delay_steps`` (waiting if late).
        max_workers: threads of the pool (background only).
    """

    def __init__(self, scorer: FrontierScorer, delay_steps: int = 0, background: bool = False,
                 exact: bool = False, max_workers: int = 4) -> None:
        if delay_steps < 0 or max_workers < 1:
            raise ValueError(f"need delay_steps >= 0 and max_workers >= 1, got {delay_steps}, {max_workers}")
        self.scorer = scorer
        self.delay_steps = int(delay_steps)
        self.background = bool(background)
        self.exact = bool(exact)
        self.max_workers = int(max_workers)
        self._pool: ThreadPoolExecutor | None = None
        self._queue: deque[_Request[P]] = deque()
        self._dropped: list[Future[float]] = []  # calls of dropped requests that were still running

    def __len__(self) -> int:
        """Requests not yet handed out."""
        return len(self._queue)

    def running(self) -> int:
        """Calls not ended yet: of requests not handed out, and of those dropped while their call ran."""
        self._dropped = [f for f in self._dropped if not f.done()]
        return len(self._dropped) + sum(1 for r in self._queue if not r.future.done())

    def submit(self, step: int, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None,
               payload: P) -> None:
        """Ask about one frame of step ``step``; its answer comes back from :meth:`due`.

        In the background the frame and labels are copied first (renderers reuse their buffers).
        """
        fut: Future[float]
        if self.background:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=self.max_workers, thread_name_prefix="semnav-score")
            fut = self._pool.submit(self.scorer.score, np.array(rgb, copy=True), target, copy.deepcopy(labels))
        else:
            fut = Future()
            fut.set_result(self.scorer.score(rgb, target, labels))  # a Fallback stays one
        self._queue.append(_Request(int(step), payload, fut))

    def due(self, step: int) -> list[Answer[P]]:
        """The answers to hand out at ``step``, in request order (see the module docstring)."""
        out: list[Answer[P]] = []
        keep: deque[_Request[P]] = deque()
        for req in self._queue:
            ready = step >= req.step + self.delay_steps
            if ready and (req.future.done() or not self.background or self.exact):
                value = req.future.result()
                out.append(Answer(req.step, req.payload, float(value), not isinstance(value, Fallback)))
            else:
                keep.append(req)
        self._queue = keep
        return out

    def clear(self) -> int:
        """Drop every request not handed out (a new episode). Calls not started are cancelled,
        except with ``exact`` delivery: there they still run, so that their answers reach the
        scorer's cache and a re-run of the episode is answered from it without a request.

        Returns:
            How many requests were dropped (calls already running finish, their answers unused).
        """
        n = len(self._queue)
        for req in self._queue:
            if not self.exact:
                req.future.cancel()
            if not req.future.done():
                self._dropped.append(req.future)
        self._queue.clear()
        if n:
            log.debug("%d score request(s) dropped unanswered", n)
        return n

    def close(self, wait: bool = False) -> None:
        """Drop the requests and stop the thread pool; ``wait``: until every call sent has ended
        (their answers still reach the scorer's cache, and what the scorer logs about them comes now,
        not after the caller's last line)."""
        self.clear()
        running = self.running()
        if wait and running:
            log.info("waiting for %d scorer call(s) still out (their answers are not used)", running)
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=not (wait or self.exact))
            self._pool = None

    def __getstate__(self) -> dict[str, Any]:
        """Picklable (an agent sent to a worker): requests and the pool are not carried."""
        state = dict(self.__dict__)
        state["_pool"] = None
        state["_queue"] = deque()
        state["_dropped"] = []
        return state
