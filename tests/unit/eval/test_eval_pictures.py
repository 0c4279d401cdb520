"""Top-down frames (transforms, overlays), videos (MP4 and GIF fallback) and the top-down PNG."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from semnav.datatypes import FrontierInfo, Mode, StepRecord
from semnav.eval.metrics import EpisodeRecord
from semnav.mapping.grid import GridFrame
from semnav.sim.house import House
from semnav.viz.topdown import (
    EpisodeTopDown,
    TopDownCanvas,
    apply_affine,
    episode_to_world_affine,
    layer_affine,
    probability_colour,
)


@pytest.fixture(scope="module")
def canvas() -> TopDownCanvas:
    from tests.houses import two_room_house

    return TopDownCanvas(two_room_house(), px_per_m=40.0, labels=False)


@dataclass
class FakeMap:
    frame: GridFrame
    explored: np.ndarray
    value: np.ndarray
    confidence: np.ndarray
    obstacles: np.ndarray


def fake_map() -> FakeMap:
    f = GridFrame.around((0.0, 0.0), 2.0, 0.1)  # episode x, y in [-2, 2]
    value = np.zeros(f.shape, np.float32)
    conf = np.zeros(f.shape, np.float32)
    rc = f.world_to_cell(np.array([1.0, 0.0]))
    value[rc[0] - 1:rc[0] + 2, rc[1] - 1:rc[1] + 2] = 1.0
    conf[rc[0] - 1:rc[0] + 2, rc[1] - 1:rc[1] + 2] = 1.0
    return FakeMap(f, np.ones(f.shape, bool), value, conf, np.zeros(f.shape, bool))


def px(c: TopDownCanvas, xy: tuple[float, float]) -> tuple[int, int]:
    u, v = np.round(c.world_to_px(np.array(xy))).astype(int)
    return int(v), int(u)  # (row, col) for indexing


def test_canvas_extent_transform_and_background(canvas: TopDownCanvas) -> None:
    # two_room_house bounds (-0.05, -0.05, 8.05, 4.05) + 0.3 m margin, at 40 px/m
    assert canvas.bounds == pytest.approx((-0.35, -0.35, 8.35, 4.35))
    assert canvas.shape == (188, 348)
    assert canvas.world_to_px(np.array([-0.35, 4.35])) == pytest.approx([-0.5, -0.5])  # top-left corner
    assert canvas.world_to_px(np.array([8.35, -0.35])) == pytest.approx([347.5, 187.5])
    img = canvas.image
    assert tuple(img[px(canvas, (3.0, 3.5))]) == (0xE5, 0xF5, 0xD0)  # living room fill
    assert tuple(img[px(canvas, (6.0, 0.5))]) == (0xCF, 0xE3, 0xF7)  # bedroom fill
    assert tuple(img[px(canvas, (4.0, 0.5))]) == (0x33, 0x33, 0x33)  # the middle wall


def test_layer_affine_and_warp(canvas: TopDownCanvas) -> None:
    f = GridFrame(res=0.5, row0=-2, col0=1, rows=4, cols=6)
    m = layer_affine(f.cell_to_world)
    assert apply_affine(m, np.array([3.0, 2.0])) == pytest.approx(f.cell_to_world(np.array([2, 3])))
    layer = np.zeros((4, 6), bool)
    layer[2, 3] = True  # cell centre (2.25, 0.25), 0.5 m square
    w = canvas.warp(layer, m)
    rows, cols = np.nonzero(w)
    assert len(rows) == pytest.approx(400, abs=45)  # (0.5 m * 40 px/m)^2
    assert [cols.mean(), rows.mean()] == pytest.approx(canvas.world_to_px(np.array([2.25, 0.25])).tolist(), abs=0.6)


def test_episode_frame_overlays(canvas: TopDownCanvas) -> None:
    from tests.houses import two_room_house

    house: House = two_room_house()
    td = EpisodeTopDown(canvas, house, "bed", (2.0, 2.0), math.pi / 2, goal=None)
    # episode (x forward, y left) from a start at (2, 2) facing +y: (1, 0) -> (2, 3), (1, 1) -> (1, 3)
    assert apply_affine(episode_to_world_affine((2.0, 2.0), math.pi / 2), np.array([1.0, 1.0])) == pytest.approx([1.0, 3.0])
    bed_edge = px(canvas, (6.0, 3.0))  # the bed's west edge (footprint x in [6, 8]): outlined in red
    assert td.base[bed_edge][0] > 180 and td.base[bed_edge][1] < 60
    plain = td.frame(np.zeros((0, 3)), None)
    assert np.array_equal(plain, td.base)
    info = StepRecord(Mode.EXPLORE, map=fake_map(), frontiers=(FrontierInfo(7, (1.0, 1.0), 0.9),), chosen_frontier=7)
    img = td.frame(np.array([[2.0, 2.0, math.pi / 2], [2.0, 2.5, math.pi / 2]]), info)
    assert tuple(img[px(canvas, (1.0, 3.0))]) == probability_colour(0.9)  # frontier dot, coloured by P_S
    hot = px(canvas, (2.0, 3.0))  # the value-1 cells: inferno's bright end blended in
    assert not np.array_equal(img[hot], td.base[hot])
    assert int(img[hot][0]) > int(td.base[hot][0]) - 5 and int(img[hot][2]) < int(td.base[hot][2])
    far = px(canvas, (7.0, 1.0))  # outside the agent's map: unexplored, dimmed to 3/5
    assert np.array_equal(img[far], (td.base[far].astype(int) * 3 // 5).astype(np.uint8))
    seen = px(canvas, (3.5, 1.0))  # explored, no value: unchanged
    assert np.array_equal(img[seen], td.base[seen])
    assert probability_colour(0.0)[0] > 150 and probability_colour(1.0)[1] > 100 > probability_colour(1.0)[0]
    assert probability_colour(math.nan) == (128, 128, 128)


def test_video_writer_mp4_and_gif_fallback(tmp_path: Path, monkeypatch) -> None:
    import imageio.v2 as imageio

    from semnav.viz.video import VideoWriter

    frames = [np.full((50, 70, 3), 40 * k, np.uint8) for k in range(5)]
    w = VideoWriter(tmp_path / "v" / "a.mp4", fps=5)
    for f in frames:
        w.append(f)
    out = w.close()
    assert out == tmp_path / "v" / "a.mp4" and not list((tmp_path / "v").glob(".*tmp*"))
    got = list(imageio.get_reader(out).iter_data())
    assert len(got) == 5 and got[0].shape == (64, 80, 3)  # padded to multiples of 16
    assert abs(int(got[3][10, 10, 0]) - 120) <= 6
    with pytest.raises(ValueError, match="frame size"):
        w2 = VideoWriter(tmp_path / "b.mp4")
        w2.append(frames[0])
        w2.append(np.zeros((100, 70, 3), np.uint8))

    def broken(*a, **k):
        raise RuntimeError("no ffmpeg here")

    monkeypatch.setattr(imageio, "get_writer", broken)
    w = VideoWriter(tmp_path / "c.mp4", fps=5)
    for f in frames:
        w.append(f)
    gif = w.close()
    assert gif == tmp_path / "c.gif" and not (tmp_path / "c.mp4").exists()
    g = imageio.mimread(gif)
    assert len(g) == 5 and g[0].shape[:2] == (32, 40)


def test_recorder_composes_panels(canvas: TopDownCanvas, tmp_path: Path) -> None:
    from tests.houses import two_room_house

    from semnav.datatypes import Pose2D
    from semnav.viz.video import EpisodeVideoRecorder, VideoWriter

    td = EpisodeTopDown(canvas, two_room_house(), "bed", (2.0, 2.0), 0.0)
    w = VideoWriter(tmp_path / "r.mp4", fps=4)
    rec = EpisodeVideoRecorder(td, w, panel_height=200, target="bed", hold_last_s=1.0)
    rgb = np.zeros((48, 64, 3), np.uint8)
    info = {"pose": Pose2D(2.0, 2.0, 0.0), "steps": 0}
    step = StepRecord(Mode.EXPLORE)
    rec({"rgb": rgb}, info, 1, step)
    rec({"rgb": rgb}, dict(info, steps=1, success=True, distance_to_goal=0.0), None, None)
    assert w.frames == 1 + 4  # the last frame held for 1 s at 4 fps
    frame = rec.compose(rgb, info, None, None)
    assert frame.shape == (200, round(64 * 200 / 48) + 4 + 348, 3)  # RGB scaled to 200 rows | gap | top-down
    assert rec.last_record is step
    w.close()


def test_save_topdown_png(tmp_path: Path) -> None:
    import imageio.v2 as imageio
    from tests.houses import two_room_house

    from semnav.sim.episodes import HouseTask
    from semnav.viz.episode import save_topdown

    house = two_room_house()
    goal = HouseTask(house).goal("bed")
    traj = [[2.0 + 0.25 * i, 2.0, 0.0] for i in range(12)]
    rec = EpisodeRecord("e0", house.id, "bed", "a", 3.0, 2.75, 1.2, False, True, 12, 1,
                        {"trajectory": traj, "collision_steps": [5], "target_in_view_step": 2, "saw_target_step": 3})
    info = StepRecord(Mode.EXPLORE, map=fake_map(), frontiers=(FrontierInfo(1, (1.0, 1.0), 0.2),), chosen_frontier=1,
                      path=((0.0, 0.0), (1.0, 1.0)), goal_point=(2.0, 0.0))
    for name, ai in (("plain.png", None), ("agent.png", info)):
        p = save_topdown(house, goal, rec, tmp_path / name, agent_record=ai, start=(2.0, 2.0, 0.0))
        img = imageio.imread(p)
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 400
    # the agent picture carries two colour bars more
    assert imageio.imread(tmp_path / "agent.png").shape[1] > imageio.imread(tmp_path / "plain.png").shape[1]
