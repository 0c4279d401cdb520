"""tools/pixels_data.py and tools/pixels_train.py on a tiny dataset: one procedural house, a few frames.

Training needs torch (a tool, never a dependency): the training test skips without it. The data test
renders (egl) and runs everywhere.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def _tool(name: str):
    """tools/<name>.py as a module (tools/ is no package)."""
    key = f"semnav_tools_{name}"
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, ROOT / "tools" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[key] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pixels-data")
    assert _tool("pixels_data").main(["--out", str(out), "--procedural", "2", "--frames", "4", "--seed", "3",
                                      "--render-size", "160x120"]) == 0
    return out


@pytest.mark.egl
def test_data_frames_have_labels_depth_and_view_scores(tiny_data: Path) -> None:
    index = json.loads((tiny_data / "index.json").read_text())
    assert index["seed"] == 3 and [h["house"] for h in index["houses"]] == ["proc-7030000", "proc-7030001"]
    with np.load(tiny_data / "0000.npz") as z:
        assert z["rgb"].shape == (4, 120, 160, 3) and z["cls"].shape == (4, 120, 160) and z["score"].shape == (4, 6)
        assert z["cls"].max() <= 6 and np.isfinite(z["depth"][z["depth"] < 100]).all()
        s = z["score"][np.isfinite(z["score"])]
        assert s.size and np.all((s > 0) & (s <= 1))
        # a view score is 1 for the best of the 12 directions, so it is 1 somewhere for some target
        assert z["pose"].shape == (4, 3)
    again = tiny_data.parent / "again"
    _tool("pixels_data").main(["--out", str(again), "--procedural", "1", "--frames", "4", "--seed", "3",
                               "--render-size", "160x120"])
    with np.load(tiny_data / "0000.npz") as a, np.load(again / "0000.npz") as b:
        assert np.array_equal(a["rgb"], b["rgb"]) and np.array_equal(a["score"], b["score"], equal_nan=True)


@pytest.mark.egl
def test_training_exports_a_model_the_runtime_runs(tiny_data: Path, tmp_path: Path) -> None:
    pytest.importorskip("torch", reason="training needs torch (pip install torch==2.13.0), a tool only")
    pytest.importorskip("onnx", reason="the ONNX export needs the onnx package")
    pytest.importorskip("onnxruntime", reason="the extra 'learned' (onnxruntime) is not installed")
    from semnav.perception.learned import LearnedDetector
    from semnav.pixels import CLASSES, PixelsNet

    out = tmp_path / "model"
    state = tmp_path / "state.pt"
    assert _tool("pixels_train").main(["--data", str(tiny_data), "--out", str(out), "--epochs", "2", "--batch", "2",
                                       "--width", "4", "--holdout", "1", "--save-state", str(state)]) == 0
    again = tmp_path / "again"
    assert _tool("pixels_train").main(["--data", str(tiny_data), "--out", str(again), "--epochs", "1", "--batch", "2",
                                       "--width", "4", "--holdout", "1", "--init", str(state)]) == 0
    resumed = json.loads((again / "pixels.json").read_text())["training"]
    assert resumed["init"] == str(state)
    card = json.loads((out / "pixels.json").read_text())
    hist = card["training"]["history"]
    assert len(hist) == 2 and all(np.isfinite(h["seg_loss"]) and np.isfinite(h["check_seg_loss"]) for h in hist)
    assert card["training"]["data"][0]["check_houses"] == ["proc-7030001"]
    net = PixelsNet(out / "pixels.onnx")
    logits, scores = net.run_batch(np.zeros((3, 120, 160, 3), np.uint8))
    assert logits.shape == (3, len(CLASSES), 120, 160) and scores.shape == (3, 6)
    assert isinstance(LearnedDetector(net=net).detect(np.zeros((240, 320, 3), np.uint8), "bed"), list)


@pytest.mark.egl
def test_focus_aims_the_aimed_half_at_the_focus_category() -> None:
    import math

    from semnav.sim.env import SimConfig
    from semnav.sim.episodes import HouseTask
    from semnav.sim.houses import ProceduralHouses

    data = _tool("pixels_data")
    sim = SimConfig(width=160, height=120)
    house = ProceduralHouses.for_agent(sim.agent_radius).get("proc-7030000")
    task = HouseTask(house, sim.occupancy, sim.camera_height, sim.success_distance, sim.visibility)
    cats = {o.category for o in house.objects}
    focus = "toilet" if "toilet" in cats else sorted(cats & set(data.TARGET_CATEGORIES))[0]
    centers = [np.array(o.center[:2]) for o in house.objects if o.category == focus]
    others = [np.array(o.center[:2]) for o in house.objects
              if o.category in data.TARGET_CATEGORIES and o.category != focus]

    def aimed_at(pose, points) -> bool:  # within 5 m and 25 degrees of the line of sight of one of ``points``
        for c in points:
            d = c - np.array([pose.x, pose.y])
            off = (math.atan2(d[1], d[0]) - pose.yaw + math.pi) % (2 * math.pi) - math.pi
            if 0.6 < np.linalg.norm(d) < 5.0 and abs(math.degrees(off)) <= 25.0 + 1e-6:
                return True
        return False

    aimed = list(data.poses(task, np.random.default_rng(0), 20, (focus,)))[::2]
    assert all(aimed_at(p, centers) for p in aimed)
    if others:  # without focus some aimed pose looks at another category's instance only
        plain = list(data.poses(task, np.random.default_rng(0), 40))[::2]
        assert any(not aimed_at(p, centers) for p in plain)


def test_split_keeps_check_houses_and_folders_out_of_training(tmp_path: Path) -> None:
    train = _tool("pixels_train")
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for d, houses in ((a, ["h1", "h2", "h3"]), (b, ["h2", "h4"]), (c, ["h5"])):
        d.mkdir()
        for k in range(len(houses)):
            (d / f"{k:04d}.npz").write_bytes(b"")
        (d / "index.json").write_text(json.dumps({"seed": 0, "argv": [], "houses": [
            {"file": f"{k:04d}.npz", "house": h, "frames": 1} for k, h in enumerate(houses)]}))
    args = train.argparse.Namespace(data=[a, b], check=[c], check_house=["h2"], holdout=1)
    files, check = train.split_files(args)
    assert files == [a / "0000.npz", b / "0001.npz"]
    assert set(check) == {a / "0001.npz", a / "0002.npz", b / "0000.npz", c / "0000.npz"}
    card = train.data_card(a, check)
    assert card["train_houses"] == ["h1"] and card["check_houses"] == ["h2", "h3"]


def test_sqrt_class_weights_weigh_rarer_classes_more() -> None:
    train = _tool("pixels_train")
    cls = np.zeros((1, 100, 100), np.uint8)
    cls[0, :4] = 1      # 4 % of the pixels
    cls[0, 4:5] = 4     # 1 %
    w = train.class_weights("sqrt", cls)
    assert len(w) == len(train.CLASSES) and w[0] == pytest.approx(0.5 * 1.0)
    assert w[4] > w[1] > w[0] and w[4] == pytest.approx(0.5 * np.sqrt(0.95 / 0.01), rel=1e-3)
    assert train.class_weights("fixed", cls) == train.CLASS_WEIGHTS
    with pytest.raises(SystemExit):
        train.class_weights("1,2", cls)
