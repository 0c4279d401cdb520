"""Agent-map snapshots in records: packing, cropping, round trips, the runner's capture, old records."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from semnav._compat import strict_zip
from semnav.datatypes import FrontierInfo, Mode, Pose2D, StepRecord
from semnav.eval.records import RecordFile
from semnav.mapping.grid import GridFrame
from semnav.measures.base import EpisodeStart, MeasureSet, StepFacts
from semnav.measures.steps import map_snapshot, step_measures
from semnav.outcomes.agent_map import (
    AGENT_MAP_KEY,
    MAX_PATH_POINTS,
    agent_maps,
    decode_snapshot,
    encode_snapshot,
    pack_layer,
    unpack_layer,
)
from semnav.outcomes.metrics import EpisodeRecord
from semnav.sim.episodes import EpisodeSpec


@dataclass(frozen=True)
class Snap:
    """A stand-in for :class:`~semnav.mapping.episode_map.MapSnapshot` (the layers the runner reads)."""

    frame: GridFrame
    explored: np.ndarray
    obstacles: np.ndarray
    value: np.ndarray
    confidence: np.ndarray
    navigable: np.ndarray | None = None
    visited: np.ndarray | None = None


def house_like_map(frame: GridFrame, seed: int = 0) -> Snap:
    """Explored rooms and walls (with a few noisy obstacle cells) in the middle of a larger frame."""
    rng = np.random.default_rng(seed)
    explored = np.zeros(frame.shape, bool)
    obstacles = np.zeros(frame.shape, bool)
    explored[60:180, 40:230] = True
    explored[100:120, 230:300] = True  # a corridor
    obstacles[60, 40:230] = obstacles[179, 40:230] = True
    obstacles[60:180, 40] = obstacles[60:180, 229] = True
    obstacles[60:180, 130] = True
    obstacles[100:112, 130] = False  # a door
    obstacles |= explored & (rng.random(frame.shape) < 0.01)
    z = np.zeros(frame.shape, np.float32)
    return Snap(frame, explored, obstacles, z, z)


def global_cells(frame_row0: int, frame_col0: int, layer: np.ndarray) -> set[tuple[int, int]]:
    r, c = np.nonzero(layer)
    return set(strict_zip((r + frame_row0).tolist(), (c + frame_col0).tolist()))


@pytest.mark.parametrize("shape", [(1, 1), (3, 5), (7, 9), (64, 64), (101, 37)])
def test_pack_layer_round_trip(shape: tuple[int, int]) -> None:
    a = np.random.default_rng(shape[0]).random(shape) < 0.3
    text = pack_layer(a)
    assert text.isascii() and json.loads(json.dumps(text)) == text
    b = unpack_layer(text, *shape)
    assert b.dtype == np.bool_ and b.shape == shape and np.array_equal(a, b)
    with pytest.raises(ValueError, match="expected"):
        unpack_layer(text, shape[0] + 8, shape[1])


def test_snapshot_round_trip_keeps_layers_marks_and_global_cells() -> None:
    frame = GridFrame(res=0.05, row0=-150, col0=-120, rows=240, cols=320)
    m = house_like_map(frame)
    fr = (FrontierInfo(3, (1.234, -0.5), 0.71), FrontierInfo(8, (-2.0, 3.456), 0.05, blacklisted=True))
    path = tuple((0.01 * i, -0.02 * i) for i in range(300))
    rec = StepRecord(Mode.APPROACH, "approach (2.94 m)", chosen_frontier=3, frontiers=fr, path=path,
                     goal_point=(2.5, -1.25), goal_confirmed=True, map=m)
    d = map_snapshot(42, rec)
    assert d is not None
    d = json.loads(json.dumps(d))  # plain JSON all the way
    s = decode_snapshot(d)
    # cropped to the set cells: the corridor's far end and the rooms' edges
    assert s.shape == (120, 260) and (s.row0, s.col0) == (-150 + 60, -120 + 40) and s.res == 0.05
    for name in ("explored", "obstacles"):
        full = getattr(m, name)
        assert global_cells(s.row0, s.col0, s.layers[name]) == global_cells(frame.row0, frame.col0, full), name
    # the same cells in world metres: the rebuilt frame's centres are the original frame's
    back = GridFrame(res=s.res, row0=s.row0, col0=s.col0, rows=s.shape[0], cols=s.shape[1])
    np.testing.assert_allclose(back.cell_to_world(np.array([0, 0])), frame.cell_to_world(np.array([60, 40])))
    assert (s.step, s.mode, s.reason) == (42, "approach", "approach (2.94 m)")
    assert [(f.id, f.waypoint, f.p, f.blacklisted) for f in s.frontiers] == [
        (3, (1.23, -0.5), 0.71, False), (8, (-2.0, 3.46), 0.05, True)]
    assert s.chosen_frontier == 3 and s.goal_point == (2.5, -1.25) and s.goal_confirmed
    # the path is subsampled with both ends kept
    assert len(s.path) <= MAX_PATH_POINTS and s.path[0] == (0.0, 0.0) and s.path[-1] == (2.99, -5.98)


def test_snapshot_is_compact() -> None:
    """A 12 x 16 m frame of a house-like map costs a few KB, not the 38 KB of its raw bits."""
    frame = GridFrame(res=0.05, row0=-150, col0=-120, rows=240, cols=320)
    d = map_snapshot(7, StepRecord(Mode.EXPLORE, map=house_like_map(frame)))
    n = len(json.dumps(d, separators=(",", ":")))
    assert n < 4000, n
    assert n < 2 * frame.rows * frame.cols / 8 / 10  # well under a tenth of the uncompressed two layers


def test_empty_map_and_no_map() -> None:
    frame = GridFrame(res=0.1, row0=5, col0=-5, rows=10, cols=10)
    z = np.zeros(frame.shape, bool)
    f32 = np.zeros(frame.shape, np.float32)
    s = decode_snapshot(map_snapshot(0, StepRecord(Mode.SPIN, map=Snap(frame, z, z, f32, f32))))  # type: ignore[arg-type]
    assert s.shape == (1, 1) and not s.layers["explored"].any()
    assert map_snapshot(0, StepRecord(Mode.SPIN)) is None
    other = np.zeros((3, 3), bool)  # no layer has the frame's shape: nothing to record
    assert map_snapshot(0, StepRecord(Mode.SPIN, map=Snap(frame, other, other, f32, f32))) is None
    with pytest.raises(ValueError, match="share one"):
        encode_snapshot(0, "x", "", 0.1, 0, 0, {"explored": np.zeros((2, 2), bool), "obstacles": np.zeros((2, 3), bool)})


def test_decode_rejects_newer_and_malformed() -> None:
    frame = GridFrame(res=0.1, row0=0, col0=0, rows=4, cols=4)
    d = encode_snapshot(1, "stop", "", frame.res, 0, 0, {"explored": np.eye(4, dtype=bool)})
    with pytest.raises(ValueError, match="version"):
        decode_snapshot(dict(d, v=99))
    with pytest.raises(ValueError, match="malformed"):
        decode_snapshot({k: v for k, v in d.items() if k != "frame"})
    with pytest.raises(ValueError, match="malformed"):
        decode_snapshot(dict(d, layers={"explored": "not base64!"}))
    # agent_maps skips a bad snapshot and keeps the good one
    got = agent_maps({AGENT_MAP_KEY: {"approach": dict(d, v=99), "final": d}})
    assert list(got) == ["final"] and got["final"].layers["explored"].sum() == 4


def test_step_stats_keep_the_last_switch_to_approach_and_the_last_step() -> None:
    frame = GridFrame(res=0.1, row0=0, col0=0, rows=8, cols=8)
    f32 = np.zeros(frame.shape, np.float32)

    def rec(mode: Mode, k: int, reason: str = "", goal: tuple[float, float] | None = None) -> StepRecord:
        e = np.zeros(frame.shape, bool)
        e[: k + 1, : k + 1] = True  # the explored square grows with k: which step was kept is visible
        return StepRecord(mode, reason, goal_point=goal, map=Snap(frame, e, np.zeros_like(e), f32, f32))

    def stats() -> MeasureSet:
        st = MeasureSet(step_measures(5.0))
        st.reset(EpisodeStart(EpisodeSpec("e", "h", (0.0, 0.0), 0.0, "bed", 1.0)))
        return st

    def act(st: MeasureSet, k: int, r: StepRecord) -> None:  # the record of the action taken at step k
        st.update(StepFacts(k + 1, Pose2D(0.0, 0.0, 0.0), record=r))

    st = stats()
    modes = [Mode.EXPLORE, Mode.APPROACH, Mode.APPROACH, Mode.EXPLORE, Mode.APPROACH, Mode.APPROACH, Mode.STOP]
    for k, mode in enumerate(modes):
        act(st, k, rec(mode, k, "goal within stop radius" if mode == Mode.STOP else "", (1.0, 2.0)))
    ex = st.result()
    maps = agent_maps(ex)
    assert list(maps) == ["approach", "final"]
    assert maps["approach"].step == 4 and maps["approach"].layers["explored"].shape == (5, 5)
    assert maps["final"].step == 6 and maps["final"].mode == "stop" and maps["final"].layers["explored"].shape == (7, 7)
    assert ex["final_reason"] == "goal within stop radius" and ex["final_goal_point"] == [1.0, 2.0]
    # an agent without maps adds no snapshots (but its final reason and goal)
    st2 = stats()
    act(st2, 0, StepRecord(Mode.STOP, "no path"))
    assert AGENT_MAP_KEY not in st2.result() and st2.result()["final_goal_point"] is None


def test_record_file_round_trip_and_old_records(tmp_path: Path) -> None:
    frame = GridFrame(res=0.05, row0=-150, col0=-120, rows=240, cols=320)
    m = house_like_map(frame, seed=3)
    snap = map_snapshot(99, StepRecord(Mode.STOP, "no frontier left", map=m))
    new = EpisodeRecord("e1", "h", "bed", "a", 4.0, 5.0, 3.0, False, True, 100, 0,
                        {"trajectory": [[0.0, 0.0, 0.0]], "failure_hint": "no frontier left",
                         AGENT_MAP_KEY: {"final": snap}})
    old = EpisodeRecord("e0", "h", "bed", "a", 4.0, 5.0, 3.0, False, True, 100, 0,
                        {"trajectory": [[0.0, 0.0, 0.0]], "saw_target_step": 5})
    rf = RecordFile(tmp_path / "episodes.jsonl")
    rf.append(old.to_json())
    rf.append(new.to_json())
    loaded = {r.episode_id: r for r in rf.load().episodes}
    assert agent_maps(loaded["e0"].extra) == {}  # an old record: no snapshot, still loads
    got = agent_maps(loaded["e1"].extra)["final"]
    for name in ("explored", "obstacles"):
        assert global_cells(got.row0, got.col0, got.layers[name]) == global_cells(frame.row0, frame.col0,
                                                                                    getattr(m, name))
    assert got.reason == "no frontier left" and math.isclose(got.res, 0.05)
