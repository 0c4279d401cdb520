"""Explored area: per-column reach, wedge rasterisation, occlusion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import Box, BoxScene
from tests.unit.mapping.mapping_helpers import at, cell_centres, map_of, spin

from semnav.datatypes import Pose2D
from semnav.mapping.explored import column_ranges, footprint, visible_wedge
from semnav.mapping.grid import GridFrame
from semnav.mapping.projection import ProjectedDepth


def _projected(range_m: np.ndarray, valid: np.ndarray, height: np.ndarray) -> ProjectedDepth:
    z = np.zeros_like(range_m, dtype=np.float32)
    return ProjectedDepth(
        x=z, y=z, height=height.astype(np.float32), range_m=range_m.astype(np.float32), valid=valid,
        bearing=np.zeros(range_m.shape[1]), pose=Pose2D(0.0, 0.0, 0.0),
    )


def test_column_ranges_by_hand() -> None:
    # Three rows x four columns (rows: top to bottom).
    rng = np.array([[2.0, 3.5, 0.0, 4.0], [3.0, 3.0, 0.0, 4.5], [1.5, 2.0, 0.0, 0.0]])
    valid = np.array([[1, 1, 0, 1], [1, 1, 0, 1], [1, 1, 0, 0]], bool)
    obstacle = np.array([[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]], bool)  # column 0: obstacle at 2 m
    r = column_ranges(_projected(rng, valid, np.zeros_like(rng)), obstacle, obstacle_margin_m=0.05)
    # col 0: nearest obstacle 2.0 + margin (the floor seen at 3.0 m lies behind it... hidden);
    # col 1: farthest valid point 3.5; col 2: nothing valid -> 0; col 3: farthest valid 4.5.
    assert r.tolist() == pytest.approx([2.05, 3.5, 0.0, 4.5])


def test_wedge_is_the_polygon_of_column_end_points() -> None:
    f = GridFrame.around((0.0, 0.0), 3.0)
    bearings = np.linspace(0.3, -0.3, 7)  # left to right
    w = visible_wedge(f, Pose2D(0.0, 0.0, 0.0), bearings, np.full(7, 2.0, np.float32))
    vis = w.full_mask()
    def seen(x: float, y: float) -> bool:
        r, c = f.world_to_cell(np.array([x, y]))
        return bool(vis[r, c])
    assert seen(0.5, 0.0) and seen(1.9, 0.0) and seen(1.5, 0.4)  # bearing 0.26 rad
    assert not seen(2.2, 0.0)  # beyond the range
    assert not seen(1.0, 0.45)  # bearing 0.42 rad > 0.3
    assert not seen(-0.5, 0.0)  # behind
    # Rotating the pose by 90 deg rotates the wedge.
    w90 = visible_wedge(f, Pose2D(0.0, 0.0, math.pi / 2), bearings, np.full(7, 2.0, np.float32))
    m90 = w90.full_mask()
    r, c = f.world_to_cell(np.array([0.0, 1.5]))
    assert m90[r, c]
    r, c = f.world_to_cell(np.array([1.5, 0.0]))
    assert not m90[r, c]
    # Window and mask agree.
    assert w.mask.shape == w.window.shape and w.mask.sum() == vis.sum()


def test_zero_ranges_give_an_empty_wedge() -> None:
    f = GridFrame.around((0.0, 0.0), 3.0)
    w = visible_wedge(f, Pose2D(0.0, 0.0, 0.0), np.linspace(0.5, -0.5, 5), np.zeros(5, np.float32))
    assert w.empty and not w.full_mask().any()


def test_footprint_is_the_agent_disk() -> None:
    f = GridFrame.around((0.0, 0.0), 1.0)
    win, mask = footprint(f, Pose2D(0.01, 0.01, 0.0), 0.18)
    full = np.zeros(f.shape, bool)
    full[win.slices] = mask
    xy = f.cell_to_world(np.argwhere(full))
    assert np.all(np.hypot(xy[:, 0] - 0.01, xy[:, 1] - 0.01) <= 0.18)
    assert full.sum() > 30  # ~ pi 3.6^2 = 40 cells


def test_wall_occludes_what_is_behind_it() -> None:
    # A short wall segment 1.5 m ahead, open floor around.
    scene = BoxScene((Box(1.51, -0.5, 1.61, 0.5),))
    m = map_of(scene, Pose2D(0.0, 0.0, 0.0))
    assert at(m, m.explored, 1.0, 0.0) and at(m, m.obstacles, 1.51, 0.0)
    for x in (2.0, 3.0, 4.0):
        assert not at(m, m.explored, x, 0.0), x  # in the wall's shadow
    assert at(m, m.explored, 3.0, 2.0)  # beside the shadow (bearing 34 deg, inside the view)
    # The shadow is the wedge behind the wall: at x = 3 m it spans |y| < 0.5 * 3 / 1.51.
    assert not at(m, m.explored, 3.0, 0.9) and at(m, m.explored, 3.0, 1.2)


def test_spin_in_a_closed_room_explores_the_room_and_nothing_outside() -> None:
    # A room centred on the start, inner faces at +-2.01 m (obstacle cells centred at +-2.025),
    # walls 0.1 m thick, no door.
    walls = (
        Box(-2.11, -2.11, 2.11, -2.01), Box(-2.11, 2.01, 2.11, 2.11),
        Box(-2.11, -2.11, -2.01, 2.11), Box(2.01, -2.11, 2.11, 2.11),
    )
    m = map_of(BoxScene(walls), spin())
    exp = cell_centres(m, m.explored)
    # Nothing beyond the wall cells (one margin cell past the inner face) is explored.
    assert np.all(np.abs(exp) < 2.1)
    # Free cells keep the agent radius from the wall cells: |coordinate| <= 2.025 - 0.18.
    free = cell_centres(m, m.free)
    assert np.all(np.abs(free) < 1.85)
    # ... and the whole interior within that is free.
    cells = np.argwhere(np.ones(m.frame.shape, bool))
    xy = m.frame.cell_to_world(cells)
    interior = np.all(np.abs(xy) < 1.8, axis=1)
    assert m.free[cells[interior, 0], cells[interior, 1]].all()
    assert m.frontiers == ()  # a closed room has no frontier
