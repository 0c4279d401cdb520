"""tools/contact_sheet.py on a small sheet: 2 categories at 64x48 (skips without moderngl or the shared ProcTHOR data)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
PROCTHOR = ROOT / ".." / "shared" / "data" / "procthor"


def _tool():
    """tools/contact_sheet.py as a module (tools/ is no package)."""
    if "semnav_tools_contact_sheet" in sys.modules:
        return sys.modules["semnav_tools_contact_sheet"]
    spec = importlib.util.spec_from_file_location("semnav_tools_contact_sheet", ROOT / "tools" / "contact_sheet.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass looks its module up there
    spec.loader.exec_module(mod)
    return mod


def test_framing_prefers_a_whole_object_of_the_ideal_size() -> None:
    tool = _tool()
    whole = np.zeros((48, 64), bool)
    whole[15:30, 20:40] = True  # 300 px = 9.8%, inside the frame
    cut = np.zeros((48, 64), bool)
    cut[15:30, 0:20] = True  # as big, cut by the left border
    assert tool.framing_score(whole, 2.0) > tool.framing_score(cut, 2.0)
    assert tool.framing_score(whole, 2.0) > tool.framing_score(whole, 0.5)  # too near
    assert tool.framing_score(np.zeros((48, 64), bool), 2.0) == -np.inf


@pytest.mark.skipif(not (PROCTHOR / "asset_sizes.json").exists(), reason=f"no shared ProcTHOR data at {PROCTHOR}")
def test_a_small_sheet(tmp_path: Path) -> None:
    pytest.importorskip("moderngl")
    from PIL import Image

    from semnav.errors import RendererUnavailable

    tool = _tool()
    out = tmp_path / "sheet.png"
    try:
        rc = tool.main(["--out", str(out), "--categories", "bed,toilet", "--render", "64x48", "--tile", "64x48",
                        "--procthor", str(PROCTHOR / "procthor-gen-houses27.jsonl.gz"),
                        "--asset-sizes", str(PROCTHOR / "asset_sizes.json")])
    except RendererUnavailable as e:
        pytest.skip(str(e))
    assert rc == 0
    img = np.asarray(Image.open(out).convert("RGB"))
    head, cap, side = tool.strip_sizes(64)
    assert img.shape == (head + 2 * (48 + cap), side + 2 * 64, 3)
    assert tool.main(["--out", str(out), "--categories", "couch"]) == 2  # not a category name
