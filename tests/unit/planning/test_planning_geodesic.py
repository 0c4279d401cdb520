"""Geodesic distances on small hand-made grids."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.errors import NoPathFound
from semnav.planning import COARSE_CELL_M, geodesic_distances, geodesic_path
from semnav.plans import FrontierCandidates

FINE = 0.05  # coarse_cell_m: factor 1 at 5 cm cells


@pytest.mark.parametrize("coarse", [FINE, COARSE_CELL_M], ids=["fine", "default"])
def test_straight_corridor(coarse):
    free = np.zeros((20, 220), dtype=bool)
    free[8:13, 10:211] = True  # a 0.25 m wide, 10 m long corridor at 5 cm
    dm = geodesic_distances(free, 0.05, (10, 10), [(10, 210), (10, 110)], coarse)
    # 200 cells and 100 cells of 5 cm
    np.testing.assert_allclose(dm.robot_to_frontier, [10.0, 5.0], rtol=0.05)
    assert dm.frontier_to_frontier[0, 1] == pytest.approx(5.0, rel=0.05)
    assert dm.frontier_to_frontier[1, 0] == dm.frontier_to_frontier[0, 1]
    assert np.all(np.diag(dm.frontier_to_frontier) == 0.0)
    assert dm.dropped == () and dm.kept.tolist() == [0, 1]


def _wall_with_gap(cell, thickness):
    """A 4 m x 4 m room split by a vertical wall at x = 2 m with a 0.4 m gap at the top."""
    n = round(4.0 / cell)
    free = np.ones((n, n), dtype=bool)
    c0 = round(2.0 / cell) - thickness // 2
    gap = round(0.4 / cell)
    free[gap:, c0 : c0 + thickness] = False
    return free, gap, c0


def test_wall_with_gap_gives_the_detour_thin_wall_fine_grid():
    free, gap, c0 = _wall_with_gap(0.1, thickness=1)  # 40 x 40, wall cells rows 4..39 of column 20
    dm = geodesic_distances(free, 0.1, (30, 10), [(30, 30)], coarse_cell_m=0.1)
    # Around the wall end at row 3.5 (edge between the last gap row and the wall):
    # 2 * hypot(30 - 3.5, 10) cells = 2 * 28.32 = 56.65 cells = 5.665 m; straight line 2.0 m.
    want = 2 * math.hypot(30 - 3.5, 10) * 0.1
    assert dm.robot_to_frontier[0] == pytest.approx(want, rel=0.05)


def test_wall_with_gap_gives_the_detour_inflated_wall_default_grid():
    # 5 cm cells, a 0.4 m (8-cell) wall as the navigable map's inflated obstacles are; default 0.2 m coarse
    # cells must not leak through it. Around a corner the coarse grid overestimates (the corner moves to
    # a coarse cell centre and FMM is first order there): ~6.4 m measured, hence 10 %.
    free, gap, c0 = _wall_with_gap(0.05, thickness=8)
    robot, goal = (60, 20), (60, 60)
    dm = geodesic_distances(free, 0.05, robot, [goal])
    # Around the wall's near corner (row 8, col 36) and far corner (row 8, col 44):
    # hypot(52, 16) + 8 + hypot(52, 16) = 54.41 + 8 + 54.41 = 116.8 cells = 5.84 m.
    want = (2 * math.hypot(60 - gap, c0 - 20) + 8) * 0.05
    assert dm.robot_to_frontier[0] == pytest.approx(want, rel=0.10)
    fine = geodesic_distances(free, 0.05, robot, [goal], FINE)
    assert fine.robot_to_frontier[0] == pytest.approx(want, rel=0.03)
    assert dm.robot_to_frontier[0] > 2.5  # not the 2 m straight line through the wall


def test_unknown_cells_block_and_unreachable_are_dropped():
    free = np.zeros((10, 60), dtype=bool)
    free[4:7, 0:20] = True  # known corridor
    free[4:7, 40:60] = True  # a separate known region, unknown (False) in between
    waypoints = [(5, 19), (5, 21), (5, 45), (5, 30)]
    # (5, 19) is in the robot's corridor; (5, 21) is an unknown cell touching its end, traversable as
    # a waypoint; (5, 45) lies beyond the unknown strip; (5, 30) is isolated in unknown space.
    dm = geodesic_distances(free, 0.1, (5, 0), waypoints, coarse_cell_m=0.1)
    # (5, 21) touches nothing free (column 20 is unknown), so it is cut off too.
    assert dm.dropped == (1, 2, 3)
    assert dm.kept.tolist() == [0]
    assert dm.reachable.tolist() == [True, False, False, False]
    np.testing.assert_allclose(dm.robot_to_frontier, [1.9], rtol=0.05)
    cands = FrontierCandidates.from_reachable([7, 8, 9, 10], [0.1, 0.2, 0.3, 0.4], dm)
    assert cands.ids.tolist() == [7]


def test_waypoint_on_the_unknown_boundary_is_traversable():
    free = np.zeros((10, 60), dtype=bool)
    free[4:7, 0:20] = True
    dm = geodesic_distances(free, 0.1, (5, 0), [(5, 20)], coarse_cell_m=0.1)
    assert dm.dropped == ()
    assert dm.robot_to_frontier[0] == pytest.approx(2.0, rel=0.05)


def test_robot_in_unknown_cell_is_traversable():
    free = np.zeros((5, 30), dtype=bool)
    free[2, 1:30] = True
    dm = geodesic_distances(free, 0.1, (2, 0), [(2, 29)], coarse_cell_m=0.1)
    assert dm.robot_to_frontier[0] == pytest.approx(2.9, rel=0.05)


def test_matrix_is_symmetric_on_an_open_room():
    free = np.ones((60, 60), dtype=bool)
    wps = [(5, 5), (5, 55), (55, 55), (55, 5)]
    dm = geodesic_distances(free, 0.05, (30, 30), wps)
    d = dm.frontier_to_frontier
    np.testing.assert_allclose(d, d.T)
    # adjacent corners 50 cells = 2.5 m apart, opposite ones 2.5 * sqrt(2) = 3.54 m; coarse snapping
    # moves each endpoint by up to ~0.14 m
    assert d[0, 1] == pytest.approx(2.5, abs=0.3)
    assert d[0, 2] == pytest.approx(2.5 * math.sqrt(2), abs=0.3)
    np.testing.assert_allclose(dm.robot_to_frontier, 25 * math.sqrt(2) * 0.05, atol=0.3)


def test_invalid_inputs():
    free = np.ones((10, 10), dtype=bool)
    with pytest.raises(ValueError, match="bool grid"):
        geodesic_distances(free.astype(np.uint8), 0.1, (0, 0), [(1, 1)])
    with pytest.raises(ValueError, match="outside"):
        geodesic_distances(free, 0.1, (0, 0), [(10, 1)])
    with pytest.raises(ValueError, match="cell_size_m"):
        geodesic_distances(free, 0.0, (0, 0), [(1, 1)])


def test_no_waypoints_gives_empty_matrix():
    dm = geodesic_distances(np.ones((5, 5), dtype=bool), 0.1, (2, 2), np.zeros((0, 2), dtype=np.int64))
    assert dm.robot_to_frontier.shape == (0,) and dm.frontier_to_frontier.shape == (0, 0)


def test_path_goes_around_the_wall():
    free, gap, c0 = _wall_with_gap(0.1, thickness=1)
    path = geodesic_path(free, 0.1, (30, 10), (30, 30), coarse_cell_m=0.1)
    assert path[0].tolist() == [30, 10] and path[-1].tolist() == [30, 30]
    assert np.all(free[path[:, 0], path[:, 1]])
    steps = np.abs(np.diff(path, axis=0))
    assert steps.max() <= 1  # 8-connected
    assert path[:, 0].min() < gap  # through the gap
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) * 0.1
    # The shortest 8-connected path via the gap cell (3, 20): octile 2 * (17 + 10 * sqrt 2) = 62.28 cells;
    # no path is shorter than the Euclidean detour 2 * hypot(26.5, 10) = 56.65 cells.
    octile = 2 * (17 + 10 * math.sqrt(2)) * 0.1
    assert 2 * math.hypot(26.5, 10) * 0.1 <= length <= 1.03 * octile


def test_path_raises_when_unreachable():
    free = np.ones((10, 10), dtype=bool)
    free[:, 5] = False
    with pytest.raises(NoPathFound):
        geodesic_path(free, 0.1, (5, 0), (5, 9), coarse_cell_m=0.1)
