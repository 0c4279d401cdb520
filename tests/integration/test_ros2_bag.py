"""Bags without ROS (semnav ros2 record / replay, the rosbags package): a recorded sim episode replayed from its bag
gives the live run's map and decisions; a bag without the named topics is one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="semnav[ros2] not installed (rosbags)")
pytest.importorskip("moderngl")

from semnav.cli import main  # noqa: E402
from semnav.errors import RendererUnavailable  # noqa: E402
from semnav.ros2 import messages as m  # noqa: E402
from semnav.ros2.bag import PARAMS_FILE, recorded, replay  # noqa: E402
from semnav.ros2.core import NodeCore  # noqa: E402
from semnav.ros2.kit import RosbagsKit  # noqa: E402
from semnav.ros2.settings import load_settings  # noqa: E402

SMALL = ["--set", "sim.width=96", "--set", "sim.height=72", "--set", "sim.max_steps=30"]


@pytest.fixture(scope="module")
def gl() -> None:
    from semnav.sim.render import create_egl_context

    try:
        ctx = create_egl_context()
    except RendererUnavailable as e:
        pytest.skip(f"no headless OpenGL: {e}")
    ctx.release()


@pytest.fixture(scope="module")
def bag(gl: None, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bags") / "episode"
    assert main(["ros2", "record", "--episodes", "1", "--out", str(path), "--mode", "discrete", *SMALL]) == 0
    return path


def test_a_replayed_bag_makes_the_live_runs_decisions_and_map(bag: Path) -> None:
    live_actions = [str(msg.data) for _, msg in recorded(bag, "/semnav/action")]
    live_maps = [m.grid_values(msg) for _, msg in recorded(bag, "/semnav/map")]
    assert len(live_actions) >= 5 and live_maps
    settings = load_settings(bag / PARAMS_FILE)
    topics = {k: getattr(settings.node.topics, k) for k in ("rgb", "depth", "rgb_info", "depth_info", "odom", "target",
                                                           "labels", "room_types")}
    node = NodeCore(settings, RosbagsKit())
    try:
        res = replay(bag, node, topics)
    finally:
        node.close()
    assert [d["action"] for d in res.decisions] == live_actions
    cells, res_m, origin = res.maps
    live_cells, live_res, live_origin = live_maps[-1]
    assert np.array_equal(cells, live_cells) and np.float32(res_m) == np.float32(live_res)
    assert np.allclose(origin, live_origin, rtol=0, atol=1e-6)


def test_replay_cli_writes_its_outputs_and_refuses_a_bag_without_the_topics(
        bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "replay"
    assert main(["ros2", "replay", str(bag), "--out", str(out)]) == 0
    decisions = [json.loads(x) for x in (out / "decisions.jsonl").read_text().splitlines()]
    assert decisions and (out / "replay.mp4").stat().st_size > 0
    assert len((out / "commands.jsonl").read_text().splitlines()) >= len(decisions)
    capsys.readouterr()
    assert main(["ros2", "replay", str(bag), "--rgb", "/camera/nothing", "--out", str(tmp_path / "r2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no messages on /camera/nothing" in err[0] and "/semnav/status" in err[0]
