"""SIGTERM and SIGHUP stop ``semnav eval --workers 2`` like SIGINT: no process outlives the parent (issue 13, item 3).

Before: SIGTERM killed the parent (exit 143) and left both pool workers and the multiprocessing resource tracker
running (about 200 MB each), re-parented to init. Now the parent stops its pool, exits 128 + the signal number
with one line, every child is gone, and re-running the same command finishes the run.
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from tests.integration.eval_helpers import lines, six_episodes
from tests.integration.proc_helpers import (
    descendants,
    kill_all,
    record_count,
    require_proc,
    wait_gone,
    workers_of,
)
from tests.waiting import HANG_GUARD_S, wait_for

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48"]


def eval_cmd(out: Path, n: int, workers: int) -> list[str]:
    return [sys.executable, "-m", "semnav.cli", "eval", "--out", str(out), "--episodes", str(n), "--workers",
            str(workers), "--quiet", "--agent", "oracle", *SMALL_SETS]


@pytest.mark.egl
@pytest.mark.subprocess
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
@pytest.mark.slow
def test_a_termination_signal_stops_the_pool_and_a_resume_finishes(tmp_path: Path, sig: signal.Signals) -> None:
    six_episodes()  # skips without headless GL
    require_proc()
    out, n = tmp_path / "run", 6
    proc = subprocess.Popen(eval_cmd(out, n, workers=2), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    kids: list[int] = []
    try:
        # the event: a record written while both workers run (5 episodes to go: the signal lands mid-run)
        wait_for(lambda: record_count(out / "episodes.jsonl") >= 1 and len(workers_of(proc.pid)) == 2,
                 "a record written with both pool workers running", until=lambda: proc.poll() is not None)
        kids = descendants(proc.pid)  # the two workers and the resource tracker
        assert proc.poll() is None and len(workers_of(proc.pid)) == 2, "the signal should land mid-run"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=HANG_GUARD_S)
        assert proc.returncode == 128 + sig
        assert err.strip().splitlines()[-1] == f"semnav: terminated by {sig.name}; re-run the same command to resume"
        assert "Traceback" not in err
        wait_gone(kids, "a child outlived the parent")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        kill_all(kids)
    done = record_count(out / "episodes.jsonl")
    assert 1 <= done < n
    if sig != signal.SIGTERM:
        return  # the resume is the same after either signal: run it once
    r = subprocess.run(eval_cmd(out, n, workers=2), capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert r.returncode == 0, r.stderr
    ids = [d["episode_id"] for d in lines(out)]
    assert sorted(ids) == [f"s0-{i:05d}" for i in range(n)]  # every episode exactly once
