"""The resource markers are checked: at collection (a test naming ``subprocess`` unmarked) and at run time.

See tests/marking.py. The end-to-end test runs pytest on a small generated suite in a child process (the
checks patch this process's entry points, so an in-process run would mix its uses with this test's own).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from tests.marking import (
    FIXTURE_MARKS,
    HELPER_MARKS,
    RESOURCE_MARKS,
    SKIP_MARKS,
    TESTS_DIR,
    Usage,
    helpers_named,
    process_names,
)

REPO = Path(__file__).resolve().parents[1]

HELPERS = """
import os
import subprocess
from subprocess import Popen


def helper():
    subprocess.run(["true"], check=True)


def calls_the_helper():
    helper()


def uses_popen():
    return lambda: Popen


def names_nothing():
    assert os.sep


def renders():
    import pytest

    pytest.importorskip("moderngl")


def calls_what_renders():
    renders()
"""


def test_process_names_follow_the_helpers_a_test_calls() -> None:
    inside, outside = {}, {}  # the same helpers, as if defined in a tests/ module, and elsewhere
    exec(compile(HELPERS, os.path.join(TESTS_DIR, "sample_helpers.py"), "exec"), inside)
    exec(compile(HELPERS, "/elsewhere/sample_helpers.py", "exec"), outside)
    assert process_names(inside["helper"]) == ["subprocess"]
    assert process_names(inside["calls_the_helper"]) == ["helper -> subprocess"]
    assert process_names(inside["uses_popen"]) == ["Popen"]  # in a nested function too
    assert process_names(inside["names_nothing"]) == []
    assert process_names(outside["calls_the_helper"]) == ["helper -> subprocess"]  # a helper of its own file
    exec(compile("def elsewhere():\n    helper()\n", "/elsewhere/other.py", "exec"), outside)
    assert process_names(outside["elsewhere"]) == []  # not a helper of ours: not followed
    assert helpers_named(inside["calls_the_helper"]) == {"helper"}  # what HELPER_MARKS is looked up in
    assert helpers_named(outside["calls_the_helper"]) == set()
    assert helpers_named(inside["calls_what_renders"]) == {"renders", "importorskip:moderngl"}  # SKIP_MARKS
    from tests.unit.scoring.chat_server import ChatServer

    starts: dict = {"ChatServer": ChatServer}
    exec(compile("def server():\n    return ChatServer()\n", os.path.join(TESTS_DIR, "x.py"), "exec"), starts)
    assert helpers_named(starts["server"]) == {"ChatServer"}  # a class of ours counts too


@pytest.mark.network
def test_usage_counts_only_the_watched_thread_and_only_inet_sockets() -> None:
    import threading

    usage = Usage()
    bind = usage.watch_socket(socket.socket.bind)
    with socket.socket(socket.AF_UNIX) as unix:
        usage.thread = threading.get_ident()
        bind(unix, "\0semnav-marking-test-" + str(os.getpid()))
        assert usage.used == set()  # a Unix socket is not the network
        with socket.socket() as inet, socket.socket() as inet2:
            t = threading.Thread(target=bind, args=(inet, ("127.0.0.1", 0)))
            t.start()
            t.join()
            assert usage.used == set()  # another thread's use is not the test's
            bind(inet2, ("127.0.0.1", 0))
        assert usage.used == {"network"}


def test_a_library_probe_is_not_a_process_the_test_starts() -> None:
    import threading

    usage = Usage()
    usage.thread = threading.get_ident()
    start = usage.watch_process(lambda: None)
    probe: dict = {"__name__": "ctypes.util", "start": start}  # as ctypes.util.find_library runs ldconfig -p
    exec("def find_library():\n    start()\n", probe)
    probe["find_library"]()
    assert usage.used == set()
    start()
    assert usage.used == {"subprocess"}


def test_every_marker_is_registered(pytestconfig: pytest.Config) -> None:
    registered = {line.split(":")[0] for line in pytestconfig.getini("markers")}
    assert {*RESOURCE_MARKS, "slow"} <= registered
    assert {m for marks in [*FIXTURE_MARKS.values(), *HELPER_MARKS.values(), *SKIP_MARKS.values()] for m in marks} <= registered


SUITE = '''
import socket
import subprocess

import pytest


def run_cli():
    return subprocess.run(["true"]).returncode


@pytest.fixture
def chat_server():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        yield s.getsockname()[1]


{marker}
def test_cli(): assert run_cli() == 0


def test_server(chat_server): assert chat_server > 0


@pytest.mark.network
def test_marked_socket():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))


def test_unmarked_socket():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
'''


def _run_suite(tmp_path: Path, marker: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "test_suite.py").write_text(SUITE.format(marker=marker))
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    egl: x\n    subprocess: x\n    network: x\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    env.pop("SEMNAV_MARKS_REPORT", None)
    env["SEMNAV_MARKS_CHECK"] = "1"
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "tests.marking",
                           "-p", "no:cacheprovider", str(tmp_path)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.subprocess
def test_an_unmarked_process_start_fails_the_collection(tmp_path: Path) -> None:
    r = _run_suite(tmp_path, marker="")
    assert r.returncode == 4, r.stdout + r.stderr  # a usage error: nothing ran
    assert "test_suite.py::test_cli: names run_cli -> subprocess but is not marked subprocess" in r.stderr, r.stderr


@pytest.mark.subprocess
def test_an_unmarked_socket_fails_the_test_and_a_fixture_marks_its_users(tmp_path: Path) -> None:
    r = _run_suite(tmp_path, marker="@pytest.mark.subprocess")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "1 failed, 3 passed" in r.stdout, r.stdout
    assert "test_unmarked_socket used network without the marker: add @pytest.mark.network" in r.stdout, r.stdout
