"""Fault injection: SIGKILL a random worker or the parent at random points, resume, compare (issue 13).

One seeded schedule of 3 kills over one 5-episode ``semnav eval --workers 2`` (64 x 48): each kill picks its
victim (the parent, or one of the pool workers) and the moment: the event of a random number of records written
(and, for a worker, of a full pool), never a clock, so whether a kill lands does not depend on the machine's speed. A killed worker breaks the pool: the parent re-runs its episodes and goes on. A killed parent
leaves a possibly torn last line; its workers must die with it (no process outlives the parent) and the same
command resumes. At the end every episode appears exactly once, with the record of an uninterrupted run
(timings aside).
"""

from __future__ import annotations

import functools
import os
import random
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, six_episodes, without_timing
from tests.integration.proc_helpers import (
    descendants,
    kill_all,
    record_count,
    require_proc,
    wait_gone,
    workers_of,
)
from tests.waiting import HANG_GUARD_S, wait_for

from semnav.cli import main

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]
N_EPISODES = 5
KILLS = 3
SEED = 13


def eval_args(out: Path, workers: int) -> list[str]:
    return ["eval", "--out", str(out), "--episodes", str(N_EPISODES), "--workers", str(workers), "--quiet",
            "--agent", "oracle", *SMALL_SETS]


@dataclass(frozen=True)
class Kill:
    """Kill ``target`` as soon as ``after_records`` records exist."""

    target: str  # "parent" | "worker"
    after_records: int


def schedule(rng: random.Random) -> list[Kill]:
    """KILLS kills at non-decreasing record counts, each leaving at least two episodes to run."""
    counts = sorted(rng.randint(0, N_EPISODES - 2) for _ in range(KILLS))
    return [Kill(rng.choice(("parent", "worker")), k) for k in counts]


@pytest.mark.slow
@pytest.mark.egl
@pytest.mark.subprocess
def test_random_kills_then_resumes_give_every_episode_once_with_the_uninterrupted_result(tmp_path: Path) -> None:
    six_episodes()  # skips without headless GL
    require_proc()
    ref = tmp_path / "ref"
    assert main(eval_args(ref, workers=1)) == 0  # uninterrupted (results do not depend on --workers)
    out = tmp_path / "run"
    records = out / "episodes.jsonl"
    rng = random.Random(SEED)
    kills = schedule(rng)
    proc: subprocess.Popen[str] | None = None
    seen: list[int] = []
    happened: list[str] = []
    stale: set[int] = set()

    def fresh_workers() -> list[int]:
        assert proc is not None
        return [w for w in workers_of(proc.pid) if w not in stale]

    def has_ended() -> bool:
        return proc is not None and proc.poll() is not None

    def its_moment(kill: Kill) -> bool:
        return record_count(records) >= kill.after_records and (kill.target == "parent" or len(fresh_workers()) == 2)

    try:
        for kill in kills:
            if proc is None or proc.poll() is not None:
                proc = subprocess.Popen([sys.executable, "-m", "semnav.cli", *eval_args(out, workers=2)],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, text=True,
                                        start_new_session=True)
            # A worker is killed only in a full pool: a death while the parent re-runs episodes one at a
            # time is blamed on that episode (an error record), by design. The survivors of a broken pool
            # (stale) may linger a moment beside the new pool's worker.
            wait_for(functools.partial(its_moment, kill), f"{kill}: its moment", until=has_ended)
            if proc.poll() is not None:
                happened.append(f"{kill}: the run had ended")
                continue
            kids = descendants(proc.pid)
            seen += kids
            if kill.target == "parent":
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait(timeout=HANG_GUARD_S)
                wait_gone(kids, f"{kill}: children outlived the parent")
            else:
                ws = fresh_workers()
                if len(ws) != 2:
                    happened.append(f"{kill}: not in a full pool")
                    continue
                os.kill(rng.choice(ws), signal.SIGKILL)
                stale.update(ws)
            happened.append(f"{kill}: killed at {record_count(records)} records")
        if proc is not None and proc.poll() is None:
            assert proc.wait(timeout=HANG_GUARD_S) == 0  # a run that lost only workers finishes by itself
        seen += [] if proc is None else descendants(proc.pid)
        r = subprocess.run([sys.executable, "-m", "semnav.cli", *eval_args(out, workers=2)], capture_output=True,
                           text=True, timeout=HANG_GUARD_S)
        assert r.returncode == 0, r.stderr
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        kill_all(seen)
    assert sum("killed" in h for h in happened) >= 2, happened  # the schedule did land
    rows = lines(out)
    assert sorted(d["episode_id"] for d in rows) == [f"s0-{i:05d}" for i in range(N_EPISODES)], happened
    assert [d for d in rows if "error" in d] == [], happened
    assert without_timing(rows) == without_timing(lines(ref)), happened
