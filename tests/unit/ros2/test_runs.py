"""Run folders of `semnav ros2 bench`: re-running the same command resumes (records kept, errors run again, the
middleware figures rebuilt from the records); a folder of another config is refused, its records kept."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from semnav.errors import SemNavError
from semnav.eval.run_config import RunConfig
from semnav.outcomes.metrics import EpisodeRecord
from semnav.ros2.runs import RunFolder
from semnav.ros2.simcore import TickLog
from semnav.sim.episodes import EpisodeSpec

SPECS = [EpisodeSpec(f"e{i}", "two-room", (1.0, 1.0), 0.0, "bed", 3.0) for i in range(3)]


def record(i: int, latency_ms: list[float]) -> EpisodeRecord:
    return EpisodeRecord(f"e{i}", "two-room", "bed", "semnav", 3.0, 4.0, 0.0, True, True, 10, 0,
                         {"ros2": {"decisions": 10, "latency_ms": latency_ms, "frame_cpu_ms": [5.0, 7.0],
                                   "step_cpu_ms": [2.0], "resends": 1, "idle_frames": 0},
                          "trajectory": [[1.0, 1.0, 0.0], [1.25, 1.0, 0.0]]})


def folder(out: Path, cfg: RunConfig) -> RunFolder:
    return RunFolder(out, "ros2-bench", cfg, "semnav", SPECS, {"houses": "procedural", "seed": 0},
                     {"ros2": {"mode": "discrete", "camera_hz": 5.0}})


def test_the_same_command_resumes_and_another_config_is_refused(tmp_path: Path) -> None:
    cfg = RunConfig()
    first = folder(tmp_path, cfg)
    assert first.done == set()
    first.add(record(0, [10.0, 30.0]), TickLog(latency_s=[0.01, 0.03], frame_cpu_ms=[5.0, 7.0], step_cpu_ms=[2.0]))
    first.add_error(SPECS[1], "NodeLost: gone")
    assert folder(tmp_path, cfg).done == {"e0"}

    again = folder(tmp_path, cfg)
    assert again.done == {"e0"}  # the error's episode runs again
    rows = [json.loads(x) for x in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode_id"] for r in rows] == ["e0"]
    again.add(record(1, [50.0]), TickLog(latency_s=[0.05], frame_cpu_ms=[9.0], step_cpu_ms=[3.0]))
    assert [r.episode_id for r in again.all_records([])] == ["e0"]
    figures = again.finish()
    assert figures["latency_ms"]["n"] == 3 and figures["node_cpu_ms_per_frame"]["n"] == 3
    assert figures["decisions"] == 10 and figures["resends"] == 1

    moved = [dataclasses.replace(SPECS[0], start_position=(2.0, 1.0)), *SPECS[1:]]  # another episode under that id
    assert RunFolder(tmp_path, "ros2-bench", cfg, "semnav", moved, {"houses": "procedural", "seed": 0},
                     {"ros2": {"mode": "discrete", "camera_hz": 5.0}}).done == {"e1"}

    before = (tmp_path / "episodes.jsonl").read_text()
    with pytest.raises(SemNavError, match="another command or config"):
        folder(tmp_path, dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, width=96)))
    assert (tmp_path / "episodes.jsonl").read_text() == before  # nothing lost
    assert folder(tmp_path / "new", dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, width=96))).done == set()


def test_the_driver_does_not_take_the_last_searchs_decision_for_this_ones() -> None:
    from types import SimpleNamespace

    from semnav.ros2.simcore import EpisodeDriver, SimBridgeConfig

    core = SimpleNamespace(sim=SimpleNamespace(kinematics=SimpleNamespace(control_hz=20.0)))
    driver = EpisodeDriver(core, None, SimBridgeConfig(mode="discrete"))  # type: ignore[arg-type]
    driver._search = 3
    old = {"decision": {"search": 2, "image_stamp": 1.55, "action": "STOP"}}  # sim time restarts at 0 per episode
    assert driver._new_decision(old) is None
    new = {"decision": {"search": 3, "image_stamp": 0.0, "action": "TURN_LEFT"}}
    assert driver._new_decision(new) is not None and driver.log.decisions == ["TURN_LEFT"]
    assert driver._new_decision(new) is None  # taken already


def test_a_node_that_exited_ends_the_wait_at_once() -> None:
    from types import SimpleNamespace

    from semnav.ros2.simcore import RETRIES, EpisodeDriver, NodeLost, SimBridgeConfig

    class Silent:  # a transport the node never answers on
        sent = 0

        def wait(self, done: object, timeout_s: float) -> bool:
            return False

        def send(self, outs: object) -> None:
            self.sent += 1

    core = SimpleNamespace(sim=SimpleNamespace(kinematics=SimpleNamespace(control_hz=20.0)))
    transport = Silent()
    exits = iter([None, 1])  # running at the first miss, exited (status 1) at the second
    driver = EpisodeDriver(core, transport, SimBridgeConfig(mode="discrete"),  # type: ignore[arg-type]
                           node_exit=lambda: next(exits))
    with pytest.raises(NodeLost, match=r"the node exited \(status 1\) while the sim waited for a first status"):
        driver._wait(lambda: False, "a first status", [])
    assert (driver.log.resends, transport.sent) == (1, 1)  # one resend while it ran, none after it exited
    alive = EpisodeDriver(core, Silent(), SimBridgeConfig(mode="discrete"), node_exit=lambda: None)  # type: ignore[arg-type]
    with pytest.raises(NodeLost, match="did not answer"):  # a live node that never answers: every retry, as before
        alive._wait(lambda: False, "a first status", [])
    assert alive.log.resends == RETRIES
