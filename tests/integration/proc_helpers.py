"""Process helpers for the signal and fault-injection tests (Linux ``/proc``; no psutil).

Import as ``tests.integration.proc_helpers``. A zombie (exited, not yet reaped: the state ``Z``) counts as
gone: it runs nothing and holds no memory, and in some containers PID 1 never reaps re-parented processes.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
from tests.waiting import wait_for

if TYPE_CHECKING:
    import subprocess


def require_proc() -> None:
    """Skip the test where ``/proc/<pid>/task/<tid>/children`` is not available."""
    if not sys.platform.startswith("linux") or not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists():
        pytest.skip("needs Linux /proc/<pid>/task/<tid>/children")


def children(pid: int) -> list[int]:
    """Direct children of ``pid`` (empty if it is gone)."""
    out: list[int] = []
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return out
    for t in tasks:
        try:
            out += [int(x) for x in (t / "children").read_text().split()]
        except OSError:
            continue
    return out


def descendants(pid: int) -> list[int]:
    """Every descendant of ``pid``, children first."""
    out, todo = [], [pid]
    while todo:
        for c in children(todo.pop()):
            if c not in out:
                out.append(c)
                todo.append(c)
    return out


def cmdline(pid: int) -> str:
    """The command line of ``pid`` ('' if it is gone)."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def alive(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def workers_of(pid: int) -> list[int]:
    """The multiprocessing pool workers among the descendants of ``pid`` (not the resource tracker)."""
    return [c for c in descendants(pid) if "spawn_main" in cmdline(c) and alive(c)]


def wait_gone(pids: Iterable[int], what: str) -> None:
    """Wait until none of ``pids`` is alive (a killed process exits, and is reaped, asynchronously).

    Fails the test, naming ``what`` and the survivors, only if one is still alive after
    :data:`~tests.waiting.HANG_GUARD_S` (a process that outlived its parent never goes by itself).
    """
    pids = list(pids)
    wait_for(lambda: not any(alive(p) for p in pids), f"{what}: processes {pids} gone", poll_s=0.05)


def wait_records(path: Path, n: int, proc: subprocess.Popen[Any] | None = None) -> int:
    """Wait until ``path`` holds at least ``n >= 1`` complete records; return how many it holds.

    Fails the test if ``proc`` (the run writing them) exits first, or after the hang guard.
    """

    def enough() -> int:
        k = record_count(path)
        return k if k >= n else 0

    got = wait_for(enough, f"{n} record(s) in {path}", until=None if proc is None else (lambda: proc.poll() is not None))
    assert got, f"the run ended (status {None if proc is None else proc.poll()}) before {n} record(s) were in {path}"
    return got


def kill_all(pids: Iterable[int]) -> None:
    """SIGKILL whichever of ``pids`` is still alive (cleanup after a failed test)."""
    for p in pids:
        if alive(p):
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass


def record_count(path: Path) -> int:
    """Complete lines in a record file (0 if absent)."""
    try:
        return path.read_bytes().count(b"\n")
    except OSError:
        return 0
