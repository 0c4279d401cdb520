"""The run page in a real browser: headless Chromium, driven over the DevTools protocol on 127.0.0.1.

The page is served by an ``http.server`` started here (127.0.0.1 only); Chromium runs with every
background fetch switched off. The test clicks a column header with the mouse, types into the filter
box with the keyboard, and checks the DOM: rows sorted both ways, rows filtered and counted, every
image, video and link it refers to served (none missing), the plots drawn, a screenshot taken.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import threading
import time
import urllib.request
from collections.abc import Iterator
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
from tests.integration.run_page_helpers import make_run_with_page

from semnav.eval.run_page import EpisodeRow, episode_row

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [pytest.mark.slow, pytest.mark.egl, pytest.mark.network, pytest.mark.subprocess,
              pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (Debian: apt-get install chromium)")]
websocket = pytest.importorskip("websocket", reason="websocket-client is not installed (semnav[dev])")

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-default-apps", "--disable-extensions", "--mute-audio", "--window-size=1300,1000"]


class Served(SimpleHTTPRequestHandler):
    """Files of one folder; remembers (status, path) of every request."""

    log: list[tuple[int, str]] = []

    def log_request(self, code: int | str = "-", size: int | str = "-") -> None:
        self.log.append((int(code) if str(code).isdigit() else 0, self.path))

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base class's name
        pass


class DevTools:
    """A minimal DevTools protocol client of one page (commands answered in order; events kept)."""

    def __init__(self, ws_url: str) -> None:
        self.ws = websocket.create_connection(ws_url, timeout=30, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                assert "error" not in msg, msg
                return msg.get("result", {})
            self.events.append(msg)

    def js(self, expression: str) -> Any:
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        assert "exceptionDetails" not in r, r
        return r["result"].get("value")

    def wait(self, expression: str, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not self.js(expression):
            assert time.monotonic() < deadline, f"timed out waiting for {expression}"
            time.sleep(0.1)

    def click(self, selector: str) -> None:
        """A left click of the mouse in the middle of the element."""
        box = self.js(f"(() => {{const e = document.querySelector({json.dumps(selector)}); e.scrollIntoView();"
                      "const r = e.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2];})()")
        for kind in ("mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", type=kind, x=box[0], y=box[1], button="left", clickCount=1)


RUN_ENV = "SEMNAV_RUN_PAGE_DIR"
"""A run folder whose page (``report --html``) these tests check instead of a small run of their own."""


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, Path]]:
    given = os.environ.get(RUN_ENV)
    if given:
        out, page = Path(given), Path(given) / "report" / "index.html"
        assert page.is_file(), f"{RUN_ENV}={given}: run `semnav report {given} --html` first"
    else:
        out = tmp_path_factory.mktemp("browser") / "run"
        page = make_run_with_page(out)
    server = ThreadingHTTPServer(("127.0.0.1", 0), partial(Served, directory=str(page.parent)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/", out
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser(served: tuple[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Iterator[DevTools]:
    assert CHROMIUM is not None
    profile = tmp_path_factory.mktemp("chromium-profile")
    proc = subprocess.Popen([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 60
        while not (port_file.is_file() and port_file.read_text().strip()):
            assert proc.poll() is None and time.monotonic() < deadline, "chromium did not start its DevTools server"
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            target = next(t for t in json.load(r) if t["type"] == "page")
        tools = DevTools(target["webSocketDebuggerUrl"])
        tools.call("Page.enable")
        tools.call("Page.navigate", url=served[0] + "index.html")
        tools.wait("document.readyState === 'complete'")
        yield tools
        tools.ws.close()
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def records(run: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]


def column(browser: DevTools, i: int, visible_only: bool = False) -> list[str]:
    cond = "!r.hidden" if visible_only else "true"
    return browser.js(f"Array.from(document.querySelectorAll('#episodes tbody tr')).filter(r => {cond})"
                      f".map(r => r.cells[{i}].getAttribute('data-v') ?? r.cells[{i}].textContent.trim())")


def test_page_renders_with_every_row_and_plot(browser: DevTools, served: tuple[str, Path]) -> None:
    n = len(records(served[1]))
    assert browser.js("document.querySelectorAll('#episodes tbody tr').length") == n
    assert browser.js("document.getElementById('shown').textContent") == str(n)
    assert browser.js("document.querySelector('h1').textContent").startswith("semnav run")
    browser.wait("Array.from(document.querySelectorAll('.plots img')).every(i => i.complete && i.naturalWidth > 0)")
    assert browser.js("document.querySelectorAll('.plots img').length") == 3
    shot = browser.call("Page.captureScreenshot", format="png")["data"]
    assert len(shot) > 10_000


def test_click_on_a_header_sorts_the_rows(browser: DevTools) -> None:
    steps = 5  # the "steps" column
    browser.click(f"#episodes thead th:nth-child({steps + 1})")
    browser.wait(f"document.querySelector('#episodes thead th:nth-child({steps + 1})')"
                 ".getAttribute('aria-sort') === 'ascending'")
    up = [int(v) for v in column(browser, steps)]
    assert up == sorted(up) and up[0] < up[-1]
    browser.click(f"#episodes thead th:nth-child({steps + 1})")
    assert [int(v) for v in column(browser, steps)] == sorted(up, reverse=True)
    browser.click("#episodes thead th:nth-child(1)")  # text: the agents' names
    agents = column(browser, 0)
    assert agents == sorted(agents)


def test_typing_in_the_filter_box_filters_the_rows(browser: DevTools, served: tuple[str, Path]) -> None:
    rows = records(served[1])
    def text(r: EpisodeRow) -> str:
        return " ".join(str(x) for x in (r.agent, r.episode_id, r.house_id, r.target, r.outcome, r.cause)).lower()

    lines = [episode_row(d) for d in rows]
    agent = next(a for a in sorted({d["agent"] for d in rows if d.get("success")}, reverse=True)  # the oracle here
                 if not any(a.lower() in text(r) for r in lines if r.agent != a))
    browser.js("document.getElementById('filter').focus()")
    browser.call("Input.insertText", text=agent)
    browser.wait("document.getElementById('shown').textContent === "
                 f"'{sum(d['agent'] == agent for d in rows)}'")
    assert set(column(browser, 0, visible_only=True)) == {agent}
    browser.js("{const s = document.getElementById('outcome'); s.value = 'success';"
               "s.dispatchEvent(new Event('change'));}")
    want = sum(d["agent"] == agent and d.get("success") for d in rows)
    assert want >= 1
    assert browser.js("document.getElementById('shown').textContent") == str(want)
    assert set(column(browser, 4, visible_only=True)) == {"success"}
    browser.js("{const s = document.getElementById('outcome'); s.value = ''; s.dispatchEvent(new Event('change'));"
               "const f = document.getElementById('filter'); f.value = ''; f.dispatchEvent(new Event('input'));}")
    assert browser.js("document.getElementById('shown').textContent") == str(len(rows))


def test_no_referenced_file_is_missing(browser: DevTools, served: tuple[str, Path]) -> None:
    base = served[0]
    urls = [u for u in browser.js("Array.from(document.querySelectorAll('[src],[href]')).map(e => e.src || e.href)")
            if not u.startswith("data:")]  # inline
    anchors = [u for u in urls if "#" in u]
    files = [u for u in urls if "#" not in u]
    assert files and anchors
    assert all(u.startswith(base) for u in urls), "the page refers to nothing outside its folder"
    for u in anchors:
        assert browser.js(f"document.getElementById({json.dumps(u.split('#', 1)[1])}) !== null"), u
    for u in files:
        with urllib.request.urlopen(u, timeout=10) as r:
            assert r.status == 200, u
    assert [p for code, p in Served.log if code >= 400] == []
