"""Frontiers on small hand-made grids: extraction, lengths, midpoints, id persistence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import Box, BoxScene, render_depth
from tests.unit.mapping.mapping_helpers import CAMERA, map_of, spin

from semnav.datatypes import Pose2D
from semnav.mapping import FrontierConfig, FrontierTracker, GridFrame
from semnav.mapping.frontiers import frontier_mask, order_segment, split_segments
from semnav.mapping.grid import Window

RES = 0.05
SQ2 = math.sqrt(2.0)


def _layers(rows: int, cols: int, explored_cols: int, explored_rows: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Explored: columns < explored_cols (and rows < explored_rows); the border ring is not navigable."""
    explored = np.zeros((rows, cols), bool)
    explored[: explored_rows if explored_rows is not None else rows, :explored_cols] = True
    nav = np.ones((rows, cols), bool)
    nav[0, :] = nav[-1, :] = nav[:, 0] = nav[:, -1] = False
    return explored, nav


def _tracker(rows: int, cols: int, **kw: float) -> FrontierTracker:
    return FrontierTracker(GridFrame(res=RES, rows=rows, cols=cols), FrontierConfig(**kw))


def test_frontier_mask_by_hand() -> None:
    explored, nav = _layers(5, 6, explored_cols=3)
    m = frontier_mask(explored & nav, explored)
    expected = np.zeros((5, 6), bool)
    expected[1:4, 2] = True  # free cells of column 2 touch the unknown column 3
    assert np.array_equal(m, expected)
    # Unexplored space outside the grid counts as unknown.
    e = np.ones((3, 3), bool)
    assert frontier_mask(e, e).sum() == 8


def test_straight_frontier_length_and_midpoint() -> None:
    explored, nav = _layers(13, 20, explored_cols=10)
    t = _tracker(13, 20)
    (f,) = t.update(explored, nav)
    # Column 9, rows 1..11: 11 cells, 10 unit steps + one cell = 0.55 m.
    assert f.length_m == pytest.approx(11 * RES)
    assert sorted(f.cells[:, 0].tolist()) == list(range(1, 12)) and set(f.cells[:, 1].tolist()) == {9}
    assert f.cells[:, 0].tolist() in (list(range(1, 12)), list(range(11, 0, -1)))  # ordered
    assert f.waypoint == pytest.approx(tuple(t.frame.cell_to_world(np.array([6, 9]))))
    assert f.id == 1


def test_l_shaped_frontier_arc_length_midpoint() -> None:
    # Explored rows < 8 and cols < 10: frontier = column 9 (rows 1..7) + row 7 (cols 1..9).
    explored, nav = _layers(13, 20, explored_cols=10, explored_rows=8)
    (f,) = _tracker(13, 20).update(explored, nav)
    assert f.cells.shape == (15, 2)
    # Spine (1,9)..(6,9) [5] -> (7,8) [sqrt 2] -> (7,1) [7]: 12 + sqrt 2 steps, plus one cell.
    assert f.length_m == pytest.approx((13 + SQ2) * RES)
    # Half the arc (6.707) falls closest to (7, 8), at 6.414 from (1, 9).
    assert f.waypoint == pytest.approx(tuple(GridFrame(res=RES, rows=13, cols=20).cell_to_world(np.array([7, 8]))))
    ends = {tuple(f.cells[0]), tuple(f.cells[-1])}
    assert ends == {(1, 9), (7, 1)}
    # The corner cell (7, 9) is off the spine but kept, next to its nearest spine cell.
    assert (7, 9) in {tuple(c) for c in f.cells}


def test_order_segment_diagonal_and_single_cell() -> None:
    diag = np.array([[i, i] for i in range(5)])[::-1]
    seg = order_segment(diag)
    assert seg.length_cells == pytest.approx(4 * SQ2 + 1)
    assert seg.midpoint.tolist() == [2, 2]
    assert seg.cells.tolist() in ([[i, i] for i in range(5)], [[i, i] for i in range(4, -1, -1)])
    one = order_segment(np.array([[3, 4]]))
    assert one.length_cells == 1.0 and one.midpoint.tolist() == [3, 4]


def test_order_segment_of_a_ring_keeps_every_cell() -> None:
    ring = np.array([[r, c] for r in range(5) for c in range(5) if r in (0, 4) or c in (0, 4)])
    seg = order_segment(ring)
    assert sorted(map(tuple, seg.cells.tolist())) == sorted(map(tuple, ring.tolist()))
    assert seg.length_cells > 4.0


def test_split_segments_is_8_connected() -> None:
    m = np.zeros((6, 6), bool)
    m[0, 0] = m[1, 1] = True  # diagonal neighbours: one segment
    m[4, 4] = m[4, 5] = True  # another
    segs = split_segments(m)
    assert sorted(s.shape[0] for s in segs) == [2, 2]
    assert split_segments(np.zeros((3, 3), bool)) == []


def test_short_segments_are_dropped() -> None:
    explored, nav = _layers(13, 20, explored_cols=10)
    nav[4, 9] = False  # splits column 9 into rows 1..3 (0.15 m) and rows 5..11 (0.35 m)
    (f,) = _tracker(13, 20, min_length_m=0.3).update(explored, nav)
    assert f.length_m == pytest.approx(7 * RES)
    assert sorted(f.cells[:, 0].tolist()) == list(range(5, 12))
    both = _tracker(13, 20, min_length_m=0.1).update(explored, nav)
    assert sorted(round(x.length_m, 3) for x in both) == [0.15, 0.35]


def test_ids_persist_and_new_ids_increase() -> None:
    explored, nav = _layers(30, 40, explored_cols=10)
    t = _tracker(30, 40, match_distance_m=0.5)
    (f1,) = t.update(explored, nav)
    (again,) = t.update(explored, nav)
    assert again.id == f1.id and again is f1  # unchanged -> the same frontier object
    # The frontier advances by 2 columns (no shared cell, waypoint 0.1 m away): same id.
    explored[:, :12] = True
    (f2,) = t.update(explored, nav, Window(0, 30, 9, 13))
    assert f2.id == f1.id and f2.waypoint[0] == pytest.approx(f1.waypoint[0] + 2 * RES)
    # It jumps 1.0 m at once: too far to match, a new id.
    explored[:, :32] = True
    (f3,) = t.update(explored, nav, Window(0, 30, 11, 33))
    assert f3.id == f1.id + 1
    # It splits in two: the part sharing more cells keeps the id, the other gets the next one.
    nav[10, 31] = False
    f4 = t.update(explored, nav, Window(9, 12, 30, 33))
    ids = {len(f.cells): f.id for f in f4}
    assert ids == {18: f3.id, 9: f3.id + 1}


def test_partly_changed_frontier_keeps_its_id_by_overlap() -> None:
    explored, nav = _layers(30, 40, explored_cols=10)
    t = _tracker(30, 40, match_distance_m=0.0)  # overlap only
    (f1,) = t.update(explored, nav)
    explored[10:20, 10:15] = True  # a bump in the middle of the frontier
    (f2,) = t.update(explored, nav, Window(9, 21, 9, 16))
    assert f2.id == f1.id and f2.length_m > f1.length_m


def test_ids_survive_frame_growth() -> None:
    explored, nav = _layers(20, 20, explored_cols=10)
    t = _tracker(20, 20)
    (f1,) = t.update(explored, nav)
    frame = t.frame
    g, pad = frame.ensure_contains(np.array([-0.5, -0.5]), margin_m=0.1, chunk_m=0.5)
    t.grow(g, pad)
    # Frontiers are re-expressed on the grown frame immediately, at the same world cells.
    (moved,) = t.frontiers
    assert np.array_equal(g.to_global(moved.cells), frame.to_global(f1.cells))
    e2, n2 = pad.apply(explored, False), pad.apply(nav, True)
    (f2,) = t.update(e2, n2, Window.none())
    assert f2.id == f1.id and f2.waypoint == pytest.approx(f1.waypoint)
    (f3,) = t.update(e2, n2)  # full recompute on the new frame
    assert f3.id == f1.id and f3.waypoint == pytest.approx(f1.waypoint)


def test_episode_map_frontier_through_a_door_keeps_its_id() -> None:
    # A 4 x 4 m room around the start with a 1 m door in the +x wall, open floor outside.
    walls = (
        Box(-2.11, -2.11, 2.11, -2.01), Box(-2.11, 2.01, 2.11, 2.11), Box(-2.11, -2.11, -2.01, 2.11),
        Box(2.01, -2.11, 2.11, -0.5), Box(2.01, 0.5, 2.11, 2.11),
    )
    scene = BoxScene(walls)
    m = map_of(scene, spin())
    assert m.frontiers
    for f in m.frontiers:
        assert f.waypoint[0] > 2.1  # only beyond the door
        assert m.free[tuple(m.frame.world_to_cell(np.array(f.waypoint)))]
        assert f.length_m >= 0.25
    before = {f.id: f.waypoint for f in m.frontiers}
    # Looking away (at the back wall) changes nothing beyond the door: same ids, same waypoints.
    back = Pose2D(0.0, 0.0, math.pi)
    m.integrate(render_depth(scene, CAMERA, back), back)
    assert {f.id: f.waypoint for f in m.frontiers} == before

