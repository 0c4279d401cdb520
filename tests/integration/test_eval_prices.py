"""``--prices``: the run folder keeps the table, the summary prices the calls, ``report --prices`` re-prices."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from semnav.cli import main

SMALL_SETS = ["--set", "sim.width=64", "--set", "sim.height=48", "--set", "sim.max_steps=40"]


def test_eval_and_report_price_the_scorer_calls(tmp_path: Path, capsys) -> None:
    pytest.importorskip("moderngl")
    prices = tmp_path / "p.json"
    prices.write_text(json.dumps({"currency": "USD", "*": {"per_call": 0.01}}), encoding="utf-8")
    out = tmp_path / "run"
    rc = main(["eval", "--out", str(out), "--episodes", "2", "--agent", "semnav", "--quiet", "--prices", str(prices),
               "--set", "agent.scoring.rule=new_view", *SMALL_SETS])
    assert rc == 0
    assert json.loads((out / "prices.json").read_text())["*"]["per_call"] == 0.01
    u = json.loads((out / "summary.json").read_text())["agents"]["semnav"]["vlm_usage"]
    assert u["cost"]["total"] == pytest.approx(0.01 * u["totals"]["calls"]) and u["totals"]["calls"] > 0
    assert 0 < u["calls_per_step"] < 1  # the new_view rule skips frames
    assert "Estimated cost" in capsys.readouterr().out
    dearer = tmp_path / "p.yaml"
    dearer.write_text("'*': {per_call: 0.1}\n", encoding="utf-8")
    assert main(["report", str(out), "--prices", str(dearer)]) == 0
    u = json.loads((out / "summary.json").read_text())["agents"]["semnav"]["vlm_usage"]
    assert u["cost"]["total"] == pytest.approx(0.1 * u["totals"]["calls"])
    assert main(["report", str(out)]) == 0  # the folder keeps the last table
    assert json.loads((out / "summary.json").read_text())["agents"]["semnav"]["vlm_usage"]["cost"]["total"] == \
        pytest.approx(0.1 * u["totals"]["calls"])


def test_a_bad_price_file_stops_before_any_episode(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "p.json"
    bad.write_text(json.dumps({"gpt-4o": {"prompt_per_mtok": -1}}), encoding="utf-8")
    out = tmp_path / "run"
    rc = main(["eval", "--out", str(out), "--episodes", "1", "--agent", "semnav", "--quiet", "--prices", str(bad),
               *SMALL_SETS])
    assert rc == 2
    assert "prompt_per_mtok" in capsys.readouterr().err
    assert not (out / "episodes.jsonl").exists()
