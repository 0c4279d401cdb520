"""Cost estimates from a price table, calls per step, and the --prices options."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests.unit.eval.test_eval_report import rows

from semnav.errors import ConfigError
from semnav.eval.cost import PRICES_JSON, Price, PriceTable, load_prices
from semnav.eval.records import RecordFile
from semnav.eval.report import build_summary, summary_markdown, write_report


def test_a_price_costs_tokens_and_uncached_calls() -> None:
    p = Price(prompt_per_mtok=2.5, completion_per_mtok=10.0, per_call=0.001)
    u = {"calls": 10, "cache_hits": 4, "prompt_tokens": 1000, "completion_tokens": 20}
    assert p.cost(u) == pytest.approx(1000 * 2.5e-6 + 20 * 10e-6 + 6 * 0.001)


def test_the_summary_prices_each_episode_by_its_model_and_counts_calls_per_step() -> None:
    rs = rows()
    rs[5]["extra"]["vlm_model"] = "gpt-4o"
    rs[6]["extra"]["vlm_model"] = "llava"
    table = PriceTable({"gpt-4o": Price(prompt_per_mtok=2.5, completion_per_mtok=10.0)}, "EUR")
    u = build_summary(rs, ["a", "b"], prices=table)["agents"]["b"]["vlm_usage"]
    assert u["calls_per_step"] == pytest.approx(40 / 40)  # 2 episodes of 20 steps, 40 calls
    c = u["cost"]
    assert c["currency"] == "EUR" and (c["episodes_priced"], c["episodes_unpriced"]) == (1, 1)
    assert c["total"] == pytest.approx(1000 * 2.5e-6 + 20 * 10e-6) and c["models"] == ["gpt-4o"]
    star = PriceTable({"*": Price(per_call=0.01)})
    c = build_summary(rs, ["a", "b"], prices=star)["agents"]["b"]["vlm_usage"]["cost"]
    assert c["total"] == pytest.approx((10 - 4 + 30) * 0.01) and c["per_episode"] == pytest.approx(0.18)
    assert "cost" not in build_summary(rs, ["a", "b"])["agents"]["b"]["vlm_usage"]  # no table: tokens only
    md = summary_markdown(build_summary(rs, ["a", "b"], prices=star))
    assert "Estimated cost" in md and "0.3600" in md and "calls/step" in md


def test_price_files_are_read_checked_and_kept_in_the_run_folder(tmp_path: Path) -> None:
    f = tmp_path / "prices.yaml"
    f.write_text("currency: USD\ngpt-4o: {prompt_per_mtok: 2.5, completion_per_mtok: 10}\n", encoding="utf-8")
    table = load_prices(f)
    assert table.price_of("gpt-4o") == Price(2.5, 10.0) and table.price_of("other") is None
    assert PriceTable.from_mapping(table.as_dict()) == table
    for text, match in (("gpt-4o: {prompt: 1}", "prompt"), ("gpt-4o: {per_call: -1}", "per_call"),
                        ("gpt-4o: 3", "mapping"), ("currency: USD", "no model"), ("[1, 2", "YAML")):
        f.write_text(text, encoding="utf-8")
        with pytest.raises(ConfigError, match=match):
            load_prices(f)
    with pytest.raises(ConfigError, match="No such file"):
        load_prices(tmp_path / "missing.json")
    run = tmp_path / "run"
    run.mkdir()
    rs = rows()
    for row in rs:
        RecordFile(run / "episodes.jsonl").append(row)
    (run / PRICES_JSON).write_text(json.dumps({"*": {"per_call": 0.01}}), encoding="utf-8")
    s = write_report(run, plots=False)
    assert s["agents"]["b"]["vlm_usage"]["cost"]["total"] == pytest.approx(0.36)
