"""Late answers land in the cells of the view they belong to; the gain of a view against what was asked."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import Box, BoxScene, render_depth
from tests.unit.mapping.mapping_helpers import CAMERA

from semnav.datatypes import Pose2D
from semnav.mapping import EpisodeMap, MapConfig
from semnav.mapping.explored import ViewWedge
from semnav.mapping.grid import GridFrame
from semnav.mapping.value import view_confidence

ROOM = BoxScene((Box(-30.0, 3.0, 30.0, 3.1), Box(-30.0, -3.1, 30.0, -3.0), Box(29.0, -3.0, 29.1, 3.0)))
"""A long corridor along +x, 6 m wide: walking along it grows the map."""


def _integrate(m: EpisodeMap, pose: Pose2D) -> None:
    m.integrate(render_depth(ROOM, CAMERA, pose), pose)


def _global_cells(frame: GridFrame, mask: np.ndarray) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in frame.to_global(np.argwhere(mask))}


def _confident_cells(view: ViewWedge) -> set[tuple[int, int]]:
    """Global cells of a view with confidence > 0 (inside the field of view, not at its edge)."""
    conf = view_confidence(view, CAMERA.hfov)
    rc = np.argwhere(conf > 0) + np.array([view.window.r0, view.window.c0])
    return {(int(r), int(c)) for r, c in view.frame.to_global(rc)}


def test_a_late_answer_lands_in_the_cells_of_its_own_view_after_the_map_grew() -> None:
    m = EpisodeMap(CAMERA, MapConfig(initial_half_size_m=6.0, growth_chunk_m=2.0))
    first = Pose2D(0.0, 0.0, 0.0)
    _integrate(m, first)
    view = m.last_view
    assert view is not None and not view.empty
    asked = _confident_cells(view)
    frame0 = m.frame
    for x in np.arange(0.5, 8.01, 0.5):  # walk on; the frame grows on the way
        _integrate(m, Pose2D(float(x), 0.0, math.pi / 2))  # looking at the wall, not down the corridor
    assert m.frame != frame0 and m.frame.col0 == frame0.col0  # grown, at the far end only
    m.fuse_score(view, 0.8)
    scored = _global_cells(m.frame, m.confidence > 0)
    assert scored == asked  # the cells of the first view, where they are on the grown frame
    now = m.last_view
    assert now is not None and _confident_cells(now) - asked  # the last view saw other cells ...
    assert not (_confident_cells(now) - asked) & scored  # ... which got nothing
    assert np.allclose(m.value[m.confidence > 0], 0.8)


def test_fuse_score_moves_the_wedge_by_the_frames_offset_even_when_it_grew_before_row_and_column_zero() -> None:
    m = EpisodeMap(CAMERA, MapConfig(initial_half_size_m=6.0, growth_chunk_m=2.0))
    _integrate(m, Pose2D(0.0, 0.0, math.pi))
    view = m.last_view
    assert view is not None
    asked = _confident_cells(view)
    for x in np.arange(-0.5, -8.01, -0.5):  # grow towards -x: column 0 moves
        _integrate(m, Pose2D(float(x), 0.0, math.pi / 2))
    assert m.frame.col0 < view.frame.col0
    m.fuse_score(view, 0.3)
    assert _global_cells(m.frame, m.confidence > 0) == asked


def test_a_view_of_another_lattice_is_refused() -> None:
    m = EpisodeMap(CAMERA)
    _integrate(m, Pose2D(0.0, 0.0, 0.0))
    other = EpisodeMap(CAMERA, MapConfig(resolution_m=0.1))
    _integrate(other, Pose2D(0.0, 0.0, 0.0))
    assert other.last_view is not None
    with pytest.raises(ValueError, match="cells"):
        m.fuse_score(other.last_view, 0.5)


def test_gain_is_one_for_a_new_view_zero_once_asked_and_partial_after_a_turn() -> None:
    m = EpisodeMap(CAMERA)
    _integrate(m, Pose2D(0.0, 0.0, 0.0))
    vm, view = m.value_map, m.last_view
    assert view is not None
    assert vm.gain(view) == pytest.approx(1.0)
    vm.request(view)
    assert vm.gain(view) == pytest.approx(0.0, abs=1e-6)  # asked: its answer may be in flight
    assert (m.confidence == 0).all()  # asking changes only the requested channel
    _integrate(m, Pose2D(0.0, 0.0, math.radians(30)))
    turned = m.last_view
    assert turned is not None
    assert 0.1 < vm.gain(turned) < 0.9
    _integrate(m, Pose2D(0.0, 0.0, math.pi))
    behind = m.last_view
    assert behind is not None and vm.gain(behind) == pytest.approx(1.0)


def test_requested_confidence_equals_the_fused_one_once_the_answers_are_in() -> None:
    m = EpisodeMap(CAMERA)
    views = []
    for yaw in (0.0, 0.5, 1.0):
        _integrate(m, Pose2D(0.0, 0.0, yaw))
        assert m.last_view is not None
        views.append(m.last_view)
        m.value_map.request(m.last_view)
    for v in views:
        m.fuse_score(v, 0.5)
    assert np.allclose(m.value_map.requested, m.confidence, atol=1e-6)


def test_a_much_closer_look_counts_as_new_only_with_closer_on() -> None:
    m = EpisodeMap(CAMERA)
    _integrate(m, Pose2D(0.0, 0.0, 0.0))
    vm, far = m.value_map, m.last_view
    assert far is not None
    vm.request(far)
    _integrate(m, Pose2D(2.5, 0.0, 0.0))  # 2.5 m further down the corridor, same heading
    near = m.last_view
    assert near is not None
    plain, closer = vm.gain(near), vm.gain(near, closer=0.5)
    assert closer > plain + 0.2  # cells now at most half as far as when asked about count in full
    vm.request(near)
    assert vm.gain(near, closer=0.5) == pytest.approx(0.0, abs=1e-6)  # asked from here: nothing new
