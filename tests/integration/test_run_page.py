"""`semnav report DIR --html`: the run page refers only to files it ships, shows every failure, is rebuilt alike."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.integration.run_page_helpers import make_run_with_page, parse_page

from semnav.cli import main
from semnav.eval.run_page import REPORT_DIR as PAGE_DIR
from semnav.eval.run_page import EpisodeRow, episode_row, render_page
from semnav.outcomes.failures import classify_row

pytestmark = [pytest.mark.slow, pytest.mark.egl, pytest.mark.subprocess]  # the small run renders; ffmpeg


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("page") / "run"
    make_run_with_page(out)
    return out


def records(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]


def test_page_refers_only_to_files_under_its_folder(run: Path) -> None:
    page = parse_page(run / PAGE_DIR / "index.html")
    files = [r for r in page.refs if not r.startswith(("#", "data:"))]
    assert files, "the page shows plots, pictures and videos"
    for ref in files:
        assert "://" not in ref and not ref.startswith("/"), ref  # offline: nothing fetched
        assert (run / PAGE_DIR / ref).is_file(), ref
    anchors = {r[1:] for r in page.refs if r.startswith("#") and r.startswith("#ep-")}
    assert anchors and anchors <= set(page.sections)
    text = (run / PAGE_DIR / "index.html").read_text()
    assert '<link rel="stylesheet"' not in text and "<script src" not in text
    size = sum(p.stat().st_size for p in (run / PAGE_DIR).rglob("*") if p.is_file() and p.suffix not in (".mp4", ".gif"))
    assert size < 5_000_000


def test_every_episode_is_a_row_and_every_failure_has_its_picture(run: Path) -> None:
    rows = records(run)
    page = parse_page(run / PAGE_DIR / "index.html")
    assert len(page.rows) == len(rows)
    assert sorted(r["data-outcome"] for r in page.rows) == sorted(classify_row(d) for d in rows)
    failed = [episode_row(d) for d in rows if classify_row(d) != "success"]
    assert failed, "the small run has failures"
    for r in failed:
        assert r.anchor in page.sections
        assert (run / PAGE_DIR / "topdown" / r.agent / f"{r.episode_id}.png").is_file()
    videos = [p for p in page.refs if p.endswith(".mp4")]
    assert "videos/frontier/s0-00000.mp4" in videos  # --save-videos 1: the first episode of each agent


def test_page_is_rebuilt_the_same(run: Path) -> None:
    before = (run / PAGE_DIR / "index.html").read_text()
    (run / PAGE_DIR / "index.html").unlink()
    assert main(["report", str(run), "--html"]) == 0
    assert (run / PAGE_DIR / "index.html").read_text() == before


def test_text_is_escaped() -> None:
    row = EpisodeRow("<b>x</b>", "e&1", "h", "chair", "stuck", 3, 0.0, 1.5, '"<script>"')
    summary = {"agents": {}, "comparisons": [], "bootstrap": {"confidence": 0.95, "resamples": 10, "seed": 0}}
    page = render_page("t", summary, [row], [])
    assert "<b>x</b>" not in page and "&lt;b&gt;x&lt;/b&gt;" in page
    assert '"<script>"' not in page and "e&amp;1" in page
