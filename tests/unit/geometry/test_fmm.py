"""The one fast-marching core (semnav.geometry.fmm) against distances worked out by hand.

On a one-cell-wide corridor first-order fast marching is exact, so the values are plain arithmetic:
from a source region the zero contour is the region's edge (a neighbour is half a cell away), from a
cell centre a neighbour is one cell away, and a speed s divides every length by s. A bend in the
corridor adds nothing (the 4-neighbour stencil walks it cell by cell). On an open grid the distance
from a cell centre is the Euclidean one within a few per cent.
"""

from __future__ import annotations

import numpy as np
import pytest

from semnav.geometry.fmm import distance_from, distance_from_cell, march


def _l_corridor() -> np.ndarray:
    """(4, 4) bool: the top row and the right column (an L of 7 cells, bent at (0, 3))."""
    g = np.zeros((4, 4), dtype=bool)
    g[0, :] = True
    g[:, 3] = True
    return g


def _source(shape: tuple[int, int], *cells: tuple[int, int]) -> np.ndarray:
    s = np.zeros(shape, dtype=bool)
    for r, c in cells:
        s[r, c] = True
    return s


def test_distance_from_a_region_is_measured_to_its_edge():
    d = distance_from(_source((1, 5), (0, 0)), np.ones((1, 5), dtype=bool), 0.5)
    np.testing.assert_allclose(d, [[0.0, 0.25, 0.75, 1.25, 1.75]], rtol=0, atol=1e-12)


def test_distance_from_follows_a_bent_corridor():
    g = _l_corridor()
    d = distance_from(_source(g.shape, (0, 0)), g, 0.1)
    path = [(0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3)]  # along the L: (k - 0.5) cells of 0.1 m
    np.testing.assert_allclose([d[p] for p in path], [0.05, 0.15, 0.25, 0.35, 0.45, 0.55], atol=1e-12)
    assert d[0, 0] == 0.0
    assert np.isinf(d[~g]).all()  # off the corridor: inf


def test_speed_turns_distance_into_travel_cost():
    g = _l_corridor()
    d = distance_from(_source(g.shape, (0, 0)), g, 0.1, speed=np.full(g.shape, 0.5))
    np.testing.assert_allclose(d[0, 1:], [0.1, 0.3, 0.5], atol=1e-12)  # each metre costs 2
    np.testing.assert_allclose(d[1:, 3], [0.7, 0.9, 1.1], atol=1e-12)


def test_unconnected_cells_are_inf_and_connectivity_decides_components():
    free = np.ones((3, 5), dtype=bool)
    free[:, 2] = False  # a wall cuts the grid in two
    d = distance_from(_source(free.shape, (1, 0)), free, 1.0)
    assert np.isfinite(d[:, :2]).all() and np.isinf(d[:, 2:]).all()
    # two cells touching at a corner only: one component with 8-connectivity, two with 4
    diag = np.eye(2, dtype=bool)
    d4 = distance_from(_source((2, 2), (0, 0)), diag, 1.0, connectivity=4)
    assert d4[0, 0] == 0.0 and np.isinf(d4[1, 1])  # the source fills its component: nothing marched
    with pytest.raises(ValueError, match="zero contour"):  # 8: the corner cell is marched, but the
        distance_from(_source((2, 2), (0, 0)), diag, 1.0, connectivity=8)  # stencil cannot reach it
    with pytest.raises(ValueError, match="connectivity"):
        distance_from(_source((2, 2), (0, 0)), diag, 1.0, connectivity=6)


def test_no_source_gives_inf_and_sources_are_zero():
    free = np.ones((3, 3), dtype=bool)
    assert np.isinf(distance_from(np.zeros((3, 3), dtype=bool), free, 1.0)).all()
    src = _source((3, 3), (0, 0), (2, 2))
    d = distance_from(src, free, 1.0)
    assert (d[src] == 0.0).all() and (d[~src] > 0).all() and np.isfinite(d).all()


def test_distance_from_a_cell_centre():
    g = _l_corridor()
    d = distance_from_cell(g, (0, 0), 0.1)
    np.testing.assert_allclose(d[0, :], [0.0, 0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(d[1:, 3], [0.4, 0.5, 0.6], atol=1e-12)
    assert np.isinf(d[~g]).all()
    one = np.zeros((3, 3), dtype=bool)
    one[1, 1] = True
    d1 = distance_from_cell(one, (1, 1), 0.1)  # a one-cell domain: nothing to march
    assert d1[1, 1] == 0.0 and np.isinf(d1[~one]).all()


def test_open_grid_is_euclidean_within_a_few_percent():
    free = np.ones((41, 41), dtype=bool)
    d = distance_from_cell(free, (20, 20), 0.05)
    r, c = np.mgrid[:41, :41]
    euclid = np.hypot(r - 20, c - 20) * 0.05
    far = euclid > 0.5
    assert np.max(np.abs(d - euclid)[far] / euclid[far]) < 0.03
    np.testing.assert_allclose(d[20, 20:], np.arange(21) * 0.05, atol=1e-9)  # exact along the axes


def test_march_masks_the_cells_off_the_domain():
    phi = np.ones((1, 4))
    phi[0, 0] = -1.0
    dom = np.array([[True, True, False, True]])
    d = march(phi, dom, 1.0)
    assert d[0, 1] == pytest.approx(0.5) and np.isinf(d[0, 2])
