"""The suite's resource markers: applied from fixtures, checked at collection and at run time.

Loaded by ``tests/conftest.py`` (``pytest_plugins``); the markers themselves are registered in
pyproject.toml (``[tool.pytest.ini_options] markers``):

* ``egl``: renders with the embedded simulator (OpenGL over EGL, moderngl), in this process or a child;
* ``subprocess``: starts a process (the CLI through ``subprocess``, a worker pool, Ray, ffmpeg);
* ``network``: starts or talks to a server on this machine over TCP (the chat server on 127.0.0.1, a local
  Ray cluster); nothing leaves the machine;
* ``slow``: a long end-to-end run.

How a test gets them:

1. At collection, from the fixtures it uses (:data:`FIXTURE_MARKS`), the helpers it or they call
   (:data:`HELPER_MARKS`) and the modules it or they skip without (:data:`SKIP_MARKS`).
2. Explicitly (``@pytest.mark.egl``, a module's ``pytestmark``) elsewhere.

How they are kept truthful:

* At collection, a test whose code (its own, its nested functions', and that of the helpers it names that
  are defined in its file or under ``tests/``, transitively) names a process-starting object (:data:`STARTS_A_PROCESS`) without the
  ``subprocess`` marker is an error of the collection, naming the test and the object.
* At run time, the test's own thread is watched while the test is set up and run: an EGL context made
  (``moderngl.create_standalone_context``), a process started (``subprocess.Popen``, a multiprocessing
  ``spawn`` or ``fork``; not the system probes of :data:`PROBE_CALLERS`) or an AF_INET socket bound or
  connected. A test that passes but used one
  of these without its marker fails, naming the marker to add. Only the test's thread counts: a thread left
  by an earlier test cannot fail a later one. (Children are not watched: a test whose child renders must be
  marked ``egl`` by hand.)

Set ``SEMNAV_MARKS_REPORT=<file>`` to append one line ``<nodeid>\\t<used markers>`` per test instead of
failing (to survey a suite).
"""

from __future__ import annotations

import functools
import inspect
import os
import socket
import sys
import threading
import types
from collections.abc import Callable, Iterator
from typing import Any

import pytest

TESTS_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep
"""Helpers defined under this folder are followed by the collection check."""

CHECK_AT_RUN_TIME = False
"""Fail a passing test that used a resource unmarked (``SEMNAV_MARKS_CHECK=1``/``0`` overrides)."""

RESOURCE_MARKS = ("egl", "subprocess", "network")
"""The markers checked at run time (``slow`` is a judgement, not a resource)."""

FIXTURE_MARKS: dict[str, tuple[str, ...]] = {
    "chat_server": ("network",),
    "chat_server_factory": ("network",),
    "ray_cluster": ("subprocess", "network", "slow"),  # a local Ray instance takes its time to start
    "gl": ("egl",),
}
"""Markers implied by a fixture: a test that uses the fixture (directly or through another fixture) gets them."""

HELPER_MARKS: dict[str, tuple[str, ...]] = {
    "six_episodes": ("egl",),
    "make_run_with_page": ("egl", "subprocess"),
    "ChatServer": ("network",),
}
"""Markers implied by a helper of ours (a function or class defined under tests/): a test that names it, or
uses a fixture that does, gets them (``six_episodes`` skips without EGL and is called only before rendering;
``make_run_with_page`` evaluates a run with videos (ffmpeg); a ``ChatServer`` listens on 127.0.0.1)."""

SKIP_MARKS: dict[str, tuple[str, ...]] = {
    "moderngl": ("egl",),
}
"""Markers implied by ``pytest.importorskip(<module>)`` in a test, a fixture it uses or a helper they call: the
suite's idiom for "this renders" is skipping without moderngl."""

PROBE_CALLERS = frozenset({"ctypes.util", "platform"})
"""Modules whose own short-lived system probes (``ldconfig -p`` to find libEGL, ``uname -p``) are not a test
starting a process: glcontext and the openai client run them inside the calls a test makes."""

STARTS_A_PROCESS: tuple[str, ...] = ("subprocess", "multiprocessing", "concurrent.futures.process")
"""Modules whose naming (the module, or an object defined in it) in a test's code means it starts a process."""


# ----------------------------------------------------------------------------- collection
def _code_names(code: types.CodeType) -> Iterator[str]:
    """Global and attribute names of ``code`` and of the code objects nested in it."""
    yield from code.co_names
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_names(const)


def _unwrapped(obj: object) -> object:
    """A helper under its decorators (``functools.cache`` and the like keep it as ``__wrapped__``)."""
    if not callable(obj) or isinstance(obj, type):
        return obj
    try:
        return inspect.unwrap(obj)
    except ValueError:  # a __wrapped__ cycle
        return obj


def _module_of(obj: object) -> str:
    if isinstance(obj, types.ModuleType):
        return obj.__name__
    return str(getattr(obj, "__module__", "") or "")


def process_names(func: Callable[..., Any], _seen: set[int] | None = None, _home: str = "") -> list[str]:
    """The process-starting objects ``func`` names, directly or through the helpers it names.

    The helpers followed are the functions defined under :data:`TESTS_DIR` or in ``func``'s own file.

    Args:
        func: a test function (or a helper of one).

    Returns:
        Names such as ``"subprocess"`` or ``"run_cli -> subprocess"``; empty if none.
    """
    seen = set() if _seen is None else _seen
    code = getattr(func, "__code__", None)
    if code is None or id(code) in seen:
        return []
    seen.add(id(code))
    home = _home or code.co_filename
    namespace = getattr(func, "__globals__", {})
    found: list[str] = []
    for name in dict.fromkeys(_code_names(code)):
        if name not in namespace:
            continue
        obj = _unwrapped(namespace[name])
        module = _module_of(obj)
        if any(module == m or module.startswith(m + ".") for m in STARTS_A_PROCESS):
            found.append(name)
        elif isinstance(obj, types.FunctionType) and (obj.__code__.co_filename.startswith(TESTS_DIR)
                                                      or obj.__code__.co_filename == home):
            found += [f"{name} -> {sub}" for sub in process_names(obj, seen, home)]
    return found


def _code_consts(code: types.CodeType) -> Iterator[object]:
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_consts(const)
        else:
            yield const


def helpers_named(func: Callable[..., Any], _seen: set[int] | None = None) -> set[str]:
    """The names of the helpers of ours (functions and classes defined under :data:`TESTS_DIR`) that ``func``
    reaches (through the functions), and
    ``"importorskip:<module>"`` for each module ``func`` or those helpers skip without."""
    seen = set() if _seen is None else _seen
    code = getattr(func, "__code__", None)
    if code is None or id(code) in seen:
        return set()
    seen.add(id(code))
    namespace = getattr(func, "__globals__", {})
    names = list(dict.fromkeys(_code_names(code)))
    found: set[str] = set()
    if "importorskip" in names:
        found |= {f"importorskip:{c}" for c in _code_consts(code) if isinstance(c, str) and c in SKIP_MARKS}
    for name in names:
        obj = _unwrapped(namespace.get(name))
        if isinstance(obj, types.FunctionType) and obj.__code__.co_filename.startswith(TESTS_DIR):
            found |= {name} | helpers_named(obj, seen)
        elif isinstance(obj, type) and _defined_in_tests(obj):
            found.add(name)
    return found


def _defined_in_tests(cls: type) -> bool:
    module = sys.modules.get(cls.__module__)
    return str(getattr(module, "__file__", "") or "").startswith(TESTS_DIR)


def _fixture_functions(item: pytest.Item) -> list[Callable[..., Any]]:
    """The functions of the fixtures ``item`` uses (pytest keeps them in its private fixture info)."""
    info = getattr(item, "_fixtureinfo", None)
    defs = getattr(info, "name2fixturedefs", {}) or {}
    return [d[-1].func for d in defs.values() if d]


def apply_fixture_marks(item: pytest.Item) -> None:
    """Add the markers of :data:`FIXTURE_MARKS` for the fixtures ``item`` uses, of :data:`HELPER_MARKS` for
    the helpers it or its fixtures call and of :data:`SKIP_MARKS` for the modules they skip without."""
    used = set(getattr(item, "fixturenames", ()))
    marks = [m for fixture, ms in FIXTURE_MARKS.items() if fixture in used for m in ms]
    func = getattr(item, "function", None)
    helpers: set[str] = set()
    for f in [func, *_fixture_functions(item)] if func is not None else []:
        helpers |= helpers_named(f)
    marks += [m for helper, ms in HELPER_MARKS.items() if helper in helpers for m in ms]
    marks += [m for module, ms in SKIP_MARKS.items() if f"importorskip:{module}" in helpers for m in ms]
    for mark in dict.fromkeys(marks):
        if item.get_closest_marker(mark) is None:
            item.add_marker(mark)


def unmarked_process_starts(item: pytest.Item) -> list[str]:
    """What ``item`` names that starts a process, if it lacks the ``subprocess`` marker (else empty)."""
    func = getattr(item, "function", None)
    if func is None or item.get_closest_marker("subprocess") is not None:
        return []
    return process_names(func)


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    problems = []
    for item in items:
        apply_fixture_marks(item)
        names = unmarked_process_starts(item)
        if names:
            problems.append(f"{item.nodeid}: names {', '.join(names)} but is not marked subprocess")
    if problems:
        raise pytest.UsageError("tests that start a process must be marked @pytest.mark.subprocess:\n  "
                                + "\n  ".join(problems))


# ----------------------------------------------------------------------------- run time
class Usage:
    """The resources used by the thread under watch (one test at a time)."""

    def __init__(self) -> None:
        self.thread: int | None = None
        self.used: set[str] = set()

    def note(self, what: str) -> None:
        if self.thread is not None and threading.get_ident() == self.thread:
            self.used.add(what)

    def watch(self, what: str, func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            self.note(what)
            return func(*args, **kwargs)

        return wrapper

    def watch_process(self, func: Callable[..., Any]) -> Callable[..., Any]:
        """``func`` (a process start) noted as ``subprocess`` unless a :data:`PROBE_CALLERS` module calls it."""

        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            frame = sys._getframe(1)
            while frame is not None and frame.f_globals.get("__name__") not in PROBE_CALLERS:
                frame = frame.f_back  # type: ignore[assignment]
            if frame is None:
                self.note("subprocess")
            return func(*args, **kwargs)

        return wrapper

    def watch_socket(self, func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(sock: socket.socket, *args: Any, **kwargs: Any) -> Any:
            if sock.family in (socket.AF_INET, socket.AF_INET6):
                self.note("network")
            return func(sock, *args, **kwargs)

        return wrapper


USAGE = Usage()


def _install(usage: Usage) -> None:
    """Wrap the entry points of the three resources (once per process)."""
    import _posixsubprocess
    import multiprocessing.util
    import subprocess

    subprocess.Popen._execute_child = usage.watch_process(subprocess.Popen._execute_child)  # type: ignore[attr-defined]
    _posixsubprocess.fork_exec = usage.watch_process(_posixsubprocess.fork_exec)  # type: ignore[attr-defined]
    multiprocessing.util.spawnv_passfds = usage.watch_process(multiprocessing.util.spawnv_passfds)
    if hasattr(os, "fork"):
        os.fork = usage.watch_process(os.fork)
    for name in ("bind", "connect", "connect_ex"):
        setattr(socket.socket, name, usage.watch_socket(getattr(socket.socket, name)))
    try:
        import moderngl
    except ImportError:
        return
    for name in ("create_standalone_context", "create_context"):
        setattr(moderngl, name, usage.watch("egl", getattr(moderngl, name)))


_INSTALLED: list[bool] = []


def pytest_configure(config: pytest.Config) -> None:
    if not _INSTALLED:
        _install(USAGE)
        _INSTALLED.append(True)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    USAGE.thread, USAGE.used = threading.get_ident(), set()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item: pytest.Item) -> Iterator[None]:
    USAGE.thread = None  # teardown (e.g. of a module's fixtures after its last test) is not the test's use
    yield


def missing_marks(item: pytest.Item, used: set[str]) -> list[str]:
    """The resource markers ``item`` used without carrying them."""
    return [m for m in RESOURCE_MARKS if m in used and item.get_closest_marker(m) is None]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    outcome = yield
    report = outcome.get_result()
    if report.when != "call":
        return
    used = set(USAGE.used)
    path = os.environ.get("SEMNAV_MARKS_REPORT")
    if path:
        with open(path, "a", encoding="utf-8") as f:
            f.write(f"{item.nodeid}\t{' '.join(sorted(used))}\n")
        return
    missing = missing_marks(item, used)
    check = os.environ.get("SEMNAV_MARKS_CHECK", "1" if CHECK_AT_RUN_TIME else "0") != "0"
    if check and report.passed and missing:
        report.outcome = "failed"
        report.longrepr = (f"{item.nodeid} used {', '.join(missing)} without the marker: add "
                           + " ".join(f"@pytest.mark.{m}" for m in missing)
                           + " (or use a fixture that implies it; see tests/marking.py)")
