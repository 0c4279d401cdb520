"""ROS 2 in tests: every ROS 2 process on the shared-memory-only Fast DDS profile, a random domain, no UDP.

* :func:`ros_env`: the environment of a ROS 2 child process (``FASTDDS_DEFAULT_PROFILES_FILE`` = the
  repo's own profile, :data:`semnav.ros2.SHM_PROFILE`; a random ``ROS_DOMAIN_ID`` per test run);
* :func:`ros_namespace`: a namespace of its own per test, so that two test runs on one machine (several
  developers' suites share the host) never see each other's topics even in one domain;
* :func:`udp_sockets`: the UDP sockets (IPv4 and IPv6) that processes hold, from ``/proc`` — the tests
  assert that it is empty for every ROS 2 process they start (Fast DDS's default transports would open
  several for multicast discovery);
* :func:`require_ros`: skip, in one line, where rclpy cannot be imported (the ROS 2 wheels of
  ``semnav[ros2]`` are for Python 3.11 on x86-64 Linux).
"""

from __future__ import annotations

import os
import random
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

from semnav.ros2 import SHM_PROFILE

DOMAIN_IDS = range(0, 102)
"""``ROS_DOMAIN_ID`` values that are valid on every platform."""

_RUN_DOMAIN = random.SystemRandom().choice(DOMAIN_IDS)
"""This test process's domain (random per run; the namespace keeps runs apart within a domain)."""


def require_ros() -> None:
    """Skip the test in one line where rclpy and its messages cannot be imported."""
    try:
        import rclpy  # noqa: F401
        import sensor_msgs.msg  # noqa: F401
    except ImportError as e:
        pytest.skip(f"ROS 2 not installed here ({e.name}): pip install 'semnav[ros2]' (Python 3.11, x86-64 Linux)")


def ros_env(base: Mapping[str, str] | None = None, domain: int | None = None) -> dict[str, str]:
    """The environment for a ROS 2 process: the shared-memory profile and this run's domain."""
    env = dict(os.environ if base is None else base)
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(SHM_PROFILE)
    env["ROS_DOMAIN_ID"] = str(_RUN_DOMAIN if domain is None else domain)
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    for key in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
        env.pop(key, None)  # rmw_fastrtps adds a UDP transport of its own for these
    return env


def set_ros_env(monkeypatch: pytest.MonkeyPatch) -> int:
    """Put :func:`ros_env` into this process's environment (for an in-process rclpy); returns the domain."""
    for key, value in ros_env().items():
        if os.environ.get(key) != value:
            monkeypatch.setenv(key, value)
    for key in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
        monkeypatch.delenv(key, raising=False)
    return _RUN_DOMAIN


def ros_namespace() -> str:
    """A fresh ROS namespace (``/t<hex>``) for one test."""
    return f"/t{uuid.uuid4().hex[:12]}"


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    try:
        for fd in fd_dir.iterdir():
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    except OSError:  # the process has gone
        pass
    return inodes


def udp_sockets(pids: Iterable[int]) -> list[str]:
    """The UDP sockets held by ``pids``: one ``"pid <pid>: <local address:port>"`` per socket (empty: none)."""
    held = {pid: _socket_inodes(pid) for pid in pids}
    found = []
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            cols = line.split()
            if len(cols) < 10:
                continue
            for pid, inodes in held.items():
                if cols[9] in inodes:
                    found.append(f"pid {pid}: {table} {cols[1]}")
    return found


def children_of(pid: int) -> list[int]:
    """The pids of ``pid``'s descendants (from ``/proc/<pid>/task/*/children``)."""
    out: list[int] = []
    todo = [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*/children"):
            try:
                kids = [int(x) for x in task.read_text().split()]
            except OSError:
                continue
            out += kids
            todo += kids
    return out


__all__ = ["children_of", "require_ros", "ros_env", "ros_namespace", "set_ros_env", "udp_sockets"]
