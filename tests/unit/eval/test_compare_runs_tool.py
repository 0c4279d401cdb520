"""tools/compare_runs.py: folders that differ in a sim.* setting, paired by episode id (issue 27)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

from semnav.outcomes.metrics import EpisodeRecord

ROOT = Path(__file__).resolve().parents[3]


def _tool():
    if "semnav_tools_compare_runs" in sys.modules:
        return sys.modules["semnav_tools_compare_runs"]
    spec = importlib.util.spec_from_file_location("semnav_tools_compare_runs", ROOT / "tools" / "compare_runs.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _folder(path: Path, outcomes: dict[str, tuple[bool, float]]) -> Path:
    path.mkdir()
    with (path / "episodes.jsonl").open("w") as f:
        for eid, (ok, length) in outcomes.items():
            rec = EpisodeRecord(eid, "h", "bed", "semnav", 4.0, length, 0.0 if ok else 3.0, ok, True, 40, 0)
            f.write(json.dumps(rec.to_json()) + "\n")
    return path


def test_pairs_by_episode_and_plots(tmp_path: Path) -> None:
    tool = _tool()
    base = _folder(tmp_path / "base", {f"e{i}": (True, 5.0) for i in range(6)})
    noisy = _folder(tmp_path / "noisy", {"e0": (False, 9.0), "e1": (True, 8.0), "e2": (True, 5.0), "e9": (True, 4.0)})
    lines, rows = tool.compare(base, [("noisy", noisy)], "semnav")
    by = {r["label"]: r for r in rows}
    assert by["base"]["n"] == 6 and by["noisy"]["n"] == 3  # e9 is not in the base, e3-e5 not in the run
    assert by["noisy"]["sr"].mean == 2 / 3
    assert abs(by["noisy"]["d_sr"].mean - (-1 / 3)) < 1e-12
    assert abs(by["noisy"]["d_spl"].mean - ((0.0 - 0.8) + (0.5 - 0.8) + 0.0) / 3) < 1e-12
    assert "| noisy | 3 |" in "\n".join(lines)
    _, rows_c = tool.compare(base, [("noisy", noisy)], "semnav", common=True)
    assert [r["n"] for r in rows_c] == [3, 3]  # every row on e0-e2
    out = tmp_path / "curve.png"
    tool.plot(rows_c, {"base": 0.0, "noisy": 1.0}, out, "multiplier", "t")
    assert out.stat().st_size > 1000
