"""Obstacle evidence (issue 27): with min_hits > 1 a spurious return leaves no wall and a real one stays."""

from __future__ import annotations

import numpy as np

from semnav.mapping.grid import GridFrame
from semnav.mapping.obstacle import ObstacleConfig, ObstacleMap


def _map(min_hits: int) -> ObstacleMap:
    return ObstacleMap(GridFrame.around((0.0, 0.0), 2.0, 0.05), ObstacleConfig(min_hits=min_hits, clear_after=3), 0.1)


def test_a_cell_needs_min_hits_views_and_one_view_counts_once() -> None:
    m = _map(2)
    cell = np.array([[10, 10]])
    m.add_cells(np.repeat(cell, 5, axis=0))  # five points of one view in one cell: one hit
    assert not m.obstacles[10, 10] and m.evidence[10, 10]
    m.add_cells(cell)
    assert m.obstacles[10, 10] and not m.navigable[10, 11]


def test_a_view_through_a_candidate_forgets_it_and_a_real_wall_stays() -> None:
    m = _map(2)
    phantom, wall = np.array([[5, 5]]), np.array([[20, 20]])
    m.add_cells(phantom)  # one spurious return
    m.clear_cells(phantom)  # the next view sees through it
    m.add_cells(phantom)  # another spurious return later: still only one hit since the pass
    assert not m.obstacles[5, 5]
    for k in range(4):  # a wall hit by every view, with a noisy pass through it every other view
        if k % 2:
            m.clear_cells(wall)
        m.add_cells(wall)
    assert m.obstacles[20, 20]


def test_min_hits_one_is_the_old_rule() -> None:
    a, b = _map(1), _map(1)
    cells = np.array([[3, 4], [3, 4], [7, 8]])
    a.add_cells(cells)
    b.add_cells(cells)
    assert a.obstacles[3, 4] and a.obstacles[7, 8]
    assert np.array_equal(a.evidence, a.obstacles)
    for _ in range(3):
        a.clear_cells(np.array([[3, 4]]))
    assert not a.obstacles[3, 4] and b.obstacles[3, 4]
