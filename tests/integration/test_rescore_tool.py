"""tools/rescore.py: re-scoring a run under the same success regions changes nothing."""

from __future__ import annotations

import json
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

from semnav._compat import strict_zip

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.egl
@pytest.mark.subprocess
@pytest.mark.slow
def test_rescoring_a_fresh_run_changes_no_record(tmp_path: Path) -> None:
    pytest.importorskip("moderngl")
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "semnav.cli", "eval", "--agent", "oracle", "--agent", "frontier", "--episodes", "2",
           "--set", "sim.width=64", "--set", "sim.height=48", "--out", str(out), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if r.returncode != 0 and "RendererUnavailable" in r.stderr:
        pytest.skip("no OpenGL")
    assert r.returncode == 0, r.stderr[-2000:]
    tool = runpy.run_path(str(ROOT / "tools" / "rescore.py"))
    dst = tmp_path / "rescored.jsonl"
    assert tool["main"]([str(out), str(dst)]) == 0
    before = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines() if x.strip()]
    after = [json.loads(x) for x in dst.read_text().splitlines() if x.strip()]
    assert len(after) == len(before) == 4
    for a, b in strict_zip(before, after):
        assert (a["agent"], a["episode_id"], a["success"]) == (b["agent"], b["episode_id"], b["success"])
        assert b["geodesic_distance"] == pytest.approx(a["geodesic_distance"])
        assert b["distance_to_goal"] == pytest.approx(a["distance_to_goal"], abs=1e-6)
