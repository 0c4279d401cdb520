"""The live view's map images: the classes of ``map/layers`` and the 8-bit levels of ``map/value`` and
``map/confidence``, north up (no rerun needed)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from semnav.viz.live_view import map_classes, unit_image


def test_map_classes_obstacles_over_margins_over_explored_north_up() -> None:
    explored = np.array([[1, 1, 0], [1, 1, 0]], bool)
    navigable = np.array([[1, 0, 0], [1, 1, 0]], bool)
    obstacles = np.array([[0, 1, 0], [0, 0, 1]], bool)
    out = map_classes(SimpleNamespace(explored=explored, navigable=navigable, obstacles=obstacles))
    # row 0 of the map (south) is the image's last row
    assert out.tolist() == [[1, 1, 3], [1, 3, 0]]
    assert out.dtype == np.uint8 and out.flags.c_contiguous
    no_nav = map_classes(SimpleNamespace(explored=explored, navigable=None, obstacles=obstacles))
    assert no_nav.tolist() == [[1, 1, 3], [1, 3, 0]]
    assert map_classes(SimpleNamespace(explored=explored, navigable=navigable, obstacles=~explored & False)).tolist() \
        == [[1, 1, 0], [1, 2, 0]]


def test_unit_image_rounds_saturates_and_flips() -> None:
    layer = np.array([[0.0, 0.5, 1.0], [-0.3, 1.7, 0.2]], np.float32)
    out = unit_image(layer)
    assert out.tolist() == [[0, 255, 51], [0, 128, 255]]
    assert out.dtype == np.uint8 and out.flags.c_contiguous
    rng = np.random.default_rng(0)
    big = rng.random((37, 53), np.float32)
    assert np.array_equal(unit_image(big), np.round(255 * big[::-1]).astype(np.uint8))


def test_frontier_colours_at_once_are_those_one_by_one() -> None:
    from semnav.viz.topdown import probability_colour, probability_colours

    ps = [0.0, 0.2, 0.5, 0.5 / 255, 1.0, 1.3, -0.1, float("nan"), float("inf")]
    assert probability_colours(ps).tolist() == [list(probability_colour(p)) for p in ps]
    assert probability_colours([]).shape == (0, 3)
