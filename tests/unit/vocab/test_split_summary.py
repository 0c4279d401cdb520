"""Summaries of open-vocabulary runs: per split and per category as asked (issue 29, item 4)."""

from __future__ import annotations

from semnav.eval.report import build_summary, summary_markdown
from semnav.outcomes.metrics import EpisodeRecord


def _row(i: int, cat: str, success: bool, name: str = "") -> dict:
    extra = {"target_name": name} if name else {}
    # geodesic 4 m, path 5 m, distance to goal 0 or 3 m, stopped, 20 steps, 1 collision
    return EpisodeRecord(f"e{i}", "h", cat, "semnav", 4.0, 5.0, 0.0 if success else 3.0, success, True, 20, 1,
                         extra).to_json()


def test_per_split_and_per_category_as_asked() -> None:
    rows = [_row(0, "sofa", True), _row(1, "sofa", False, "couch"), _row(2, "kettle", True),
            _row(3, "dumbbell", False), _row(4, "laptop", True)]
    s = build_summary(rows)["agents"]["semnav"]
    assert set(s["per_category"]) == {"sofa", "couch", "kettle", "dumbbell", "laptop"}
    splits = s["per_split"]
    assert splits["ovon-val-seen"]["episodes"] == 2 and splits["ovon-val-seen"]["categories"] == 2  # sofa, laptop
    assert splits["ovon-val-synonym"]["episodes"] == 1 and splits["ovon-val-synonym"]["success_rate"]["mean"] == 0.0
    assert splits["ovon-val-unseen"]["episodes"] == 2  # kettle and dumbbell are rare in the train houses
    md = summary_markdown(build_summary(rows))
    assert "## Per split" in md and "ovon-val-synonym" in md


def test_runs_on_the_six_have_no_split_table() -> None:
    rows = [_row(0, "sofa", True), _row(1, "bed", False)]
    s = build_summary(rows)["agents"]["semnav"]
    assert "per_split" not in s and set(s["per_category"]) == {"sofa", "bed"}
    assert "## Per split" not in summary_markdown(build_summary(rows))


def test_plots_of_an_open_vocabulary_run(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from semnav.viz.report_plots import MAX_UPRIGHT, save_report_plots

    cats = ["sofa", "kettle", "laptop", "pen", "mug", "bowl", "book", "pillow", "vase", "lamp", "toilet", "bed", "cart",
            "box"]
    assert len(cats) > MAX_UPRIGHT
    written = save_report_plots(build_summary([_row(i, c, i % 2 == 0) for i, c in enumerate(cats)]), tmp_path)
    assert {p.name for p in written} == {"metrics.png", "categories.png", "splits.png", "failure_modes.png"}
    assert all(p.stat().st_size > 0 for p in written)
    six = save_report_plots(build_summary([_row(0, "sofa", True)]), tmp_path / "six")
    assert "splits.png" not in {p.name for p in six}
