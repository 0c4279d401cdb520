"""Top-down frames (transforms, overlays), videos (MP4 and GIF fallback) and the top-down PNG."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from semnav._compat import strict_zip
from semnav.datatypes import FrontierInfo, Mode, StepRecord
from semnav.mapping.grid import GridFrame
from semnav.outcomes.metrics import EpisodeRecord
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
    navigable: np.ndarray | None = None
    visited: np.ndarray | None = None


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


def colour_mask(img: np.ndarray, colour: tuple[int, int, int], tol: int = 12) -> np.ndarray:
    """(H, W) bool: pixels within ``tol`` of ``colour`` in every channel."""
    return np.all(np.abs(img[..., :3].astype(int) - np.asarray(colour)) <= tol, axis=-1)


def has_colour_near(img: np.ndarray, rc: tuple[int, int], colour: tuple[int, int, int], radius: int = 2,
                    tol: int = 12) -> bool:
    """Whether some pixel within ``radius`` of (row, col) ``rc`` has ``colour``."""
    r, c = rc
    return bool(colour_mask(img[max(0, r - radius):r + radius + 1, max(0, c - radius):c + radius + 1], colour, tol).any())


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


TRAJECTORY_RGB = (20, 60, 220)
PLANNED_PATH_RGB = (0, 190, 230)
GOAL_POINT_RGB = (230, 0, 230)
AGENT_RGB = (255, 200, 0)


def test_episode_frame_draws_trajectory_path_and_goal_point_where_they_are(canvas: TopDownCanvas) -> None:
    from tests.houses import two_room_house

    td = EpisodeTopDown(canvas, two_room_house(), "bed", (2.0, 1.0), math.pi / 2, goal=None)
    # world: north from (2, 1) to (2, 3.5), then east to (3.5, 3.5), facing east at the end
    traj = np.array([[2.0, 1.0, math.pi / 2], [2.0, 2.0, math.pi / 2], [2.0, 3.5, math.pi / 2], [3.5, 3.5, 0.0]])
    # episode frame (x forward = world +y, y left = world -x): path (0.5, 0.5) -> (0.5, -1.5) is world
    # (1.5, 1.5) -> (3.5, 1.5); the goal point (2.0, -4.0) is world (6, 3)
    rec = StepRecord(Mode.EXPLORE, path=((0.5, 0.5), (0.5, -1.5)), goal_point=(2.0, -4.0))
    assert apply_affine(td.ep_to_world, np.array([2.0, -4.0])) == pytest.approx([6.0, 3.0])
    img = td.frame(traj, rec)
    plain = td.frame(np.zeros((0, 3)), None)
    for xy in ((2.0, 1.6), (2.0, 2.3), (2.0, 3.0), (2.6, 3.5), (3.0, 3.5)):  # along both legs
        assert has_colour_near(img, px(canvas, xy), TRAJECTORY_RGB, radius=1), xy
    assert not has_colour_near(img, px(canvas, (3.0, 2.5)), TRAJECTORY_RGB, radius=3)  # inside the corner
    assert has_colour_near(img, px(canvas, (2.6, 1.5)), PLANNED_PATH_RGB, radius=1)
    assert has_colour_near(img, px(canvas, (6.0, 3.0)), GOAL_POINT_RGB, radius=1)
    assert has_colour_near(img, px(canvas, (3.6, 3.5)), AGENT_RGB, radius=2)  # the agent at the last pose
    # where the marks are, and nowhere in a frame without them
    rows, cols = np.nonzero(colour_mask(img, GOAL_POINT_RGB, tol=0))
    assert [cols.mean(), rows.mean()] == pytest.approx(canvas.world_to_px(np.array([6.0, 3.0])).tolist(), abs=1.5)
    for colour in (TRAJECTORY_RGB, PLANNED_PATH_RGB, GOAL_POINT_RGB, AGENT_RGB):
        assert colour_mask(img, colour).any() and not colour_mask(plain, colour).any(), colour
    # the trajectory's own pixels follow the two legs (x = 2 or y = 3.5, within the line width)
    rows, cols = np.nonzero(colour_mask(img, TRAJECTORY_RGB, tol=0))
    xy = np.c_[(cols + 0.5) / canvas.px_per_m + canvas.bounds[0], canvas.bounds[3] - (rows + 0.5) / canvas.px_per_m]
    on_leg = (np.abs(xy[:, 0] - 2.0) < 0.2) | (np.abs(xy[:, 1] - 3.5) < 0.2)
    assert len(xy) > 50 and on_leg.all()


@pytest.mark.subprocess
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


@pytest.mark.subprocess
def test_recorder_composes_panels(canvas: TopDownCanvas, tmp_path: Path) -> None:
    from tests.houses import two_room_house

    from semnav.datatypes import Pose2D
    from semnav.viz.video import EpisodeVideoRecorder, VideoWriter

    td = EpisodeTopDown(canvas, two_room_house(), "bed", (2.0, 2.0), 0.0)
    w = VideoWriter(tmp_path / "r.mp4", fps=4)
    rec = EpisodeVideoRecorder(td, w, panel_height=200, target="bed", hold_last_s=1.0)
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, 32:] = (0, 200, 0)  # the camera image: left half black, right half green
    info = {"pose": Pose2D(2.0, 2.0, 0.0), "steps": 0}
    step = StepRecord(Mode.EXPLORE)
    rec({"rgb": rgb}, info, 1, step)
    rec({"rgb": rgb}, dict(info, steps=1, success=True, distance_to_goal=0.0), None, None)
    assert w.frames == 1 + 4  # the last frame held for 1 s at 4 fps
    frame = rec.compose(rgb, info, None, None)
    ego_w = round(64 * 200 / 48)
    assert frame.shape == (200, ego_w + 4 + 348, 3)  # RGB scaled to 200 rows | gap | top-down
    assert rec.last_record is step
    # the camera panel is the image scaled (below the caption), the gap white, the top-down the frame
    assert np.array_equal(frame[60:, ego_w // 2 + 2:ego_w], np.broadcast_to((0, 200, 0), (140, ego_w - ego_w // 2 - 2, 3)))
    assert not frame[60:, : ego_w // 2 - 2].any()
    assert np.all(frame[:, ego_w:ego_w + 4] == 255)
    top = td.frame(np.asarray(rec.trajectory), None)
    assert np.array_equal(frame[: top.shape[0], ego_w + 4:], top)
    assert colour_mask(top, TRAJECTORY_RGB).any()  # the recorded start is drawn
    w.close()


class PngFrame:
    """World metres -> pixels of a :func:`save_topdown` PNG of ``two_room_house``, found from its walls.

    The outer walls' outside edges are x in [-0.05, 8.05], y in [-0.05, 4.05]; their pixels
    (#333333) give the axes' scale and offset in this picture (which bbox_inches="tight" crops).
    """

    def __init__(self, img: np.ndarray) -> None:
        wall = colour_mask(img, (0x33, 0x33, 0x33), tol=0)
        rows = np.nonzero(wall.sum(axis=1) > 100)[0]  # the long north and south walls
        cols = np.nonzero(wall.sum(axis=0) > 50)[0]  # the west and east walls (and the middle one)
        self.r0, self.c0 = int(rows.min()), int(cols.min())
        self.sy = (rows.max() + 1 - rows.min()) / 4.1
        self.sx = (cols.max() + 1 - cols.min()) / 8.1
        assert self.sx == pytest.approx(self.sy, rel=0.02)  # equal aspect

    def rc(self, xy: tuple[float, float]) -> tuple[int, int]:
        x, y = xy
        return int(round(self.r0 + (4.05 - y) * self.sy - 0.5)), int(round(self.c0 + (x + 0.05) * self.sx - 0.5))

    def inside(self, img: np.ndarray) -> np.ndarray:
        """The pixels of ``img`` within the house's walls (legend and colour bars excluded)."""
        r1, c1 = self.rc((8.0, 0.0))
        r0, c0 = self.rc((0.0, 4.0))
        return img[r0:r1 + 1, c0:c1 + 1]


BLUE, GOLD, CYAN, MAGENTA = (0, 0, 255), (255, 215, 0), (0, 255, 255), (255, 0, 255)
GOAL_X = (0xE6, 0x00, 0xE6)


@pytest.mark.filterwarnings("ignore:No artists with labels found")  # the bare picture has no legend entries
def test_save_topdown_png(tmp_path: Path) -> None:
    import imageio.v2 as imageio
    from tests.houses import two_room_house

    from semnav.sim.episodes import HouseTask
    from semnav.viz.episode import save_topdown

    house = two_room_house()
    goal = HouseTask(house).goal("bed")
    traj = [[2.0 + 0.25 * i, 2.0, 0.0] for i in range(12)]  # east along y = 2, from x = 2 to 4.75
    extra = {"trajectory": traj, "collision_steps": [5], "target_in_view_step": 2, "saw_target_step": 3}
    rec = EpisodeRecord("e0", house.id, "bed", "a", 3.0, 2.75, 1.2, False, True, 12, 1, extra)
    # episode frame = world shifted by the start (2, 2), yaw 0: the goal point (2, 0) is world (4, 2)
    info = StepRecord(Mode.EXPLORE, map=fake_map(), frontiers=(FrontierInfo(1, (1.0, 1.0), 0.2),), chosen_frontier=1,
                      path=((0.0, 0.0), (1.0, 1.0)), goal_point=(2.0, 0.0))
    bare = EpisodeRecord("e1", house.id, "bed", "a", 3.0, 0.0, 3.0, False, False, 0, 0, {})
    pics = {}
    for name, g, r, ai in (("plain", goal, rec, None), ("agent", goal, rec, info), ("no_goal", None, rec, None),
                           ("bare", goal, bare, None)):
        p = save_topdown(house, g, r, tmp_path / f"{name}.png", agent_record=ai, start=(2.0, 2.0, 0.0))
        pics[name] = imageio.imread(p)[..., :3]
        assert pics[name].ndim == 3 and pics[name].shape[0] > 300 and pics[name].shape[1] > 400
    # the agent picture carries two colour bars more
    assert pics["agent"].shape[1] > pics["plain"].shape[1]

    for name in ("plain", "agent"):
        img = pics[name]
        f = PngFrame(img)
        # the frame is right: the middle wall, the two room fills
        assert has_colour_near(img, f.rc((4.0, 3.2)), (0x33, 0x33, 0x33), radius=0, tol=0)
        assert has_colour_near(img, f.rc((1.0, 3.2)), (0xE5, 0xF5, 0xD0), radius=0, tol=2)
        assert has_colour_near(img, f.rc((4.5, 0.5)), (0xCF, 0xE3, 0xF7), radius=0, tol=2)
        # the trajectory line between the marks, the start dot, the end star, the sightings
        for x in (3.5, 3.7, 4.4):
            assert has_colour_near(img, f.rc((x, 2.0)), BLUE), (name, x)
        assert has_colour_near(img, f.rc((2.0, 2.0)), BLUE)
        assert has_colour_near(img, f.rc((4.75, 2.0)), GOLD)
        assert has_colour_near(img, f.rc((2.5, 2.0)), CYAN)  # target first in view (step 2)
        assert has_colour_near(img, f.rc((2.75, 2.0)), MAGENTA)  # agent first saw it (step 3)
        assert not has_colour_near(img, f.rc((3.0, 3.0)), BLUE, radius=4)  # off the path
        # the path's blue pixels lie on the line y = 2 between x = 2 and 4.75 (start dot included)
        rows, cols = np.nonzero(colour_mask(f.inside(img), BLUE))
        r_line, _ = f.rc((0.0, 2.0))
        _, c_start = f.rc((2.0, 0.0))
        _, c_end = f.rc((4.75, 0.0))
        r_top, c_top = f.rc((0.0, 4.0))
        assert len(rows) > 100
        assert np.all(np.abs(rows + r_top - r_line) <= 0.2 * f.sy)
        assert c_start - 0.2 * f.sx <= (cols + c_top).min() and (cols + c_top).max() <= c_end + 0.2 * f.sx
    # the goal point: a magenta X at world (4, 2) in the agent picture only
    fa, fp = PngFrame(pics["agent"]), PngFrame(pics["plain"])
    assert has_colour_near(pics["agent"], fa.rc((4.0, 2.0)), GOAL_X, radius=3)
    assert not colour_mask(fp.inside(pics["plain"]), GOAL_X).any()
    # no trajectory, no marks: nothing blue, gold, cyan or magenta inside the house
    fb = PngFrame(pics["bare"])
    for colour in (BLUE, GOLD, CYAN, MAGENTA):
        assert not colour_mask(fb.inside(pics["bare"]), colour).any(), colour
    # the success region: the same picture without the goal differs only there, and is green there
    img, no_goal = pics["plain"], pics["no_goal"]
    assert img.shape == no_goal.shape
    diff = np.any(img != no_goal, axis=-1)
    g = goal.grid
    rows_s, cols_s = np.nonzero(goal.success)
    xs = g.origin[0] + (cols_s + 0.5) * g.resolution
    ys = g.origin[1] + (rows_s + 0.5) * g.resolution
    (r_hi, c_lo), (r_lo, c_hi) = fp.rc((xs.min(), ys.min())), fp.rc((xs.max(), ys.max()))
    dr, dc = np.nonzero(diff)
    assert len(dr) > 1000
    assert r_lo - 3 <= dr.min() and dr.max() <= r_hi + 3 and c_lo - 3 <= dc.min() and dc.max() <= c_hi + 3
    greener = 0
    cells = list(strict_zip(xs[::7], ys[::7]))
    for x, y in cells:
        r, c = fp.rc((float(x), float(y)))
        a, b = img[r, c].astype(int), no_goal[r, c].astype(int)
        greener += (a[1] - max(a[0], a[2]) > 30) and (b[1] - max(b[0], b[2]) < 30)
    assert greener >= 0.8 * len(cells)


# ----------------------------------------------------------------------------- agent-map panels from records
UNKNOWN_PX = tuple(int(round(255 * v)) for v in (0.78, 0.78, 0.78))
OBSTACLE_PX = tuple(int(round(255 * v)) for v in (0.25, 0.16, 0.12))
WHITE = (255, 255, 255)


def _recorded_snapshot(step: int, explored_world_x: tuple[float, float], reason: str) -> dict:
    """A record snapshot of ``two_room_house`` from a start at world (2, 2), yaw 0 (episode = world - (2, 2)).

    Explored: world y in [0.2, 3.8], x in ``explored_world_x``; obstacles: the middle wall x in [3.95, 4.05];
    one frontier at world (3.5, 3.0), P_S 0.9, chosen; the goal point at world (6, 2).
    """
    from semnav.measures.steps import map_snapshot

    frame = GridFrame.around((0.0, 0.0), 6.5, 0.05)
    xy = frame.cell_centers() + 2.0  # (rows, cols, 2) world metres
    x, y = xy[..., 0], xy[..., 1]
    explored = (y > 0.2) & (y < 3.8) & (x > explored_world_x[0]) & (x < explored_world_x[1])
    obstacles = (np.abs(x - 4.0) < 0.05) & (y > 0.0) & (y < 4.0)
    z = np.zeros(frame.shape, np.float32)
    rec = StepRecord(Mode.STOP if step > 10 else Mode.APPROACH, reason, chosen_frontier=4,
                     frontiers=(FrontierInfo(4, (1.5, 1.0), 0.9),), goal_point=(4.0, 0.0),
                     map=FakeMap(frame, explored, z, z, obstacles))
    d = map_snapshot(step, rec)
    assert d is not None
    return d


class PanelFrame:
    """World metres -> pixels of one agent-map panel, found from its grey (unknown) axes background."""

    def __init__(self, img: np.ndarray, col_lo: int, col_hi: int) -> None:
        grey = colour_mask(img[:, col_lo:col_hi], UNKNOWN_PX, tol=1)
        rows = np.nonzero(grey.sum(axis=1) > 40)[0]
        cols = np.nonzero(grey.sum(axis=0) > 40)[0]
        self.r0, self.r1 = int(rows.min()), int(rows.max()) + 1
        self.c0, self.c1 = int(cols.min()) + col_lo, int(cols.max()) + 1 + col_lo
        # axes limits: the house bounds (-0.05 .. 8.05, -0.05 .. 4.05) + 0.3 m
        self.sx = (self.c1 - self.c0) / 8.7
        self.sy = (self.r1 - self.r0) / 4.7
        assert self.sx == pytest.approx(self.sy, rel=0.03)  # equal aspect, same axes limits as the house

    def rc(self, xy: tuple[float, float]) -> tuple[int, int]:
        return int(round(self.r0 + (4.35 - xy[1]) * self.sy)), int(round(self.c0 + (xy[0] + 0.35) * self.sx))


def _grey_column_runs(img: np.ndarray) -> list[tuple[int, int]]:
    """(first, last + 1) column runs with many unknown-grey pixels: one per agent-map panel."""
    cols = colour_mask(img, UNKNOWN_PX, tol=1).sum(axis=0) > 40
    runs, start = [], None
    for c, on in enumerate(np.r_[cols, False]):
        if on and start is None:
            start = c
        elif not on and start is not None:
            runs.append((start, c))
            start = None
    merged: list[tuple[int, int]] = []
    for a, b in runs:  # the agent's walls cut a panel's grey columns short: join runs a few pixels apart
        if merged and a - merged[-1][1] < 20:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return [(a, b) for a, b in merged if b - a > 50]


@pytest.mark.filterwarnings("ignore:No artists with labels found")
def test_report_picture_draws_the_agent_map_of_a_failure(tmp_path: Path) -> None:
    import imageio.v2 as imageio
    from tests.houses import two_room_house

    from semnav.outcomes.agent_map import AGENT_MAP_KEY
    from semnav.sim.episodes import HouseTask
    from semnav.viz.episode import save_topdown

    house = two_room_house()
    goal = HouseTask(house).goal("bed")
    traj = [[2.0 + 0.25 * i, 2.0, 0.0] for i in range(20)]  # east along y = 2, from x = 2 to 6.75
    maps = {"approach": _recorded_snapshot(5, (0.2, 3.8), "approach (3.00 m)"),
            "final": _recorded_snapshot(19, (0.2, 7.8), "goal within stop radius and in view")}
    extra = {"trajectory": traj, "final_reason": "goal within stop radius and in view", "final_goal_point": [4.0, 0.0],
             AGENT_MAP_KEY: maps}
    failed = EpisodeRecord("e0", house.id, "bed", "a", 3.0, 4.75, 3.5, False, True, 20, 0, extra)
    succeeded = EpisodeRecord("e0", house.id, "bed", "a", 3.0, 4.75, 0.0, True, True, 20, 0, extra)
    old = EpisodeRecord("e0", house.id, "bed", "a", 3.0, 4.75, 3.5, False, True, 20, 0,
                        {k: v for k, v in extra.items() if k != AGENT_MAP_KEY})
    pics = {name: imageio.imread(save_topdown(house, goal, r, tmp_path / f"{name}.png"))[..., :3]
            for name, r in (("failed", failed), ("succeeded", succeeded), ("old", old))}
    # a success and an old record without snapshots: the ground truth alone, the same width (the
    # failure's title has one more line: the agent's stop reason)
    assert pics["succeeded"].shape[1] == pics["old"].shape[1]
    assert pics["old"].shape[0] > pics["succeeded"].shape[0]
    assert _grey_column_runs(pics["old"]) == []
    # the failure: two more panels, to the right of the ground truth
    img = pics["failed"]
    assert img.shape[1] > 2.5 * pics["old"].shape[1]
    runs = _grey_column_runs(img)
    assert len(runs) == 2 and runs[0][0] > img.shape[1] // 4
    approach, final = (PanelFrame(img, a, b) for a, b in runs)
    for p in (approach, final):
        panel = img[p.r0:p.r1, p.c0:p.c1]
        assert colour_mask(panel, WHITE, tol=0).mean() > 0.15  # explored free cells: not a blank panel
        assert has_colour_near(img, p.rc((1.0, 1.0)), WHITE, radius=0, tol=0)  # explored by both
        assert has_colour_near(img, p.rc((1.0, -0.2)), UNKNOWN_PX, radius=0, tol=1)  # never explored
        assert has_colour_near(img, p.rc((4.0, 1.0)), OBSTACLE_PX, radius=2, tol=8)  # the middle wall
        assert has_colour_near(img, p.rc((3.5, 3.0)), probability_colour(0.9), radius=3, tol=25)  # the frontier
        assert has_colour_near(img, p.rc((6.0, 2.0)), GOAL_X, radius=3)  # the agent's goal point
        assert not has_colour_near(img, p.rc((2.0, 1.0)), GOAL_X, radius=6)
    # the approach-time map had not seen the east room yet; the final one had
    assert has_colour_near(img, approach.rc((6.5, 3.0)), UNKNOWN_PX, radius=0, tol=1)
    assert has_colour_near(img, final.rc((6.5, 3.0)), WHITE, radius=0, tol=0)
    # the ground-truth panel is the same picture as before, with the stop reason in its title
    f = PngFrame(img[:, : runs[0][0]])
    assert has_colour_near(img, f.rc((6.75, 2.0)), GOLD) and has_colour_near(img, f.rc((4.0, 2.0)), BLUE)
    # nothing of the agent's map in the ground-truth panel
    assert not colour_mask(f.inside(img[:, : runs[0][0]]), OBSTACLE_PX, tol=4).any()
