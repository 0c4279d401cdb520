"""A small run folder with its run page, and a parser of the page (import as ``tests.integration.run_page_helpers``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

from semnav.cli import main

SMALL_RUN = ["--episodes", "3", "--agent", "frontier", "--agent", "oracle", "--save-videos", "1", "--quiet",
             "--set", "sim.width=64", "--set", "sim.height=48", "--set", "sim.max_steps=40"]
"""Two agents on three episodes, 40 steps at most: the frontier agent fails them all, the oracle not all."""


def make_run_with_page(out: Path) -> Path:
    """Evaluate :data:`SMALL_RUN` into ``out`` and write its run page; returns the page's path."""
    assert main(["eval", "--out", str(out), *SMALL_RUN]) == 0
    assert main(["report", str(out), "--html"]) == 0
    return out / "report" / "index.html"


@dataclass
class Page(HTMLParser):
    """What a test checks of the page: the files it refers to, the episode table's rows, the failure sections."""

    refs: list[str] = field(default_factory=list)
    rows: list[dict[str, str]] = field(default_factory=list)
    sections: list[str] = field(default_factory=list)
    scripts: int = 0

    def __post_init__(self) -> None:
        super().__init__()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])
        if tag == "tr" and "data-outcome" in a:
            self.rows.append(a)
        if tag == "section" and "id" in a:
            self.sections.append(a["id"])
        if tag == "script":
            self.scripts += 1


def parse_page(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page
