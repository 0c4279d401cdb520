"""Value map: confidence, the paper's fusion on hand-computed cells, P_S reads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import BoxScene
from tests.unit.mapping.mapping_helpers import CAMERA, at, map_of

from semnav.datatypes import Frontier, Pose2D
from semnav.mapping import MapConfig, ValueMap, ValueMapConfig
from semnav.mapping.explored import visible_wedge
from semnav.mapping.grid import GridFrame
from semnav.mapping.value import fuse, view_confidence

HFOV = CAMERA.hfov


def test_fusion_by_hand() -> None:
    v = np.array([0.2, 0.0, 0.3, 0.0, 0.6], np.float32)
    c = np.array([0.5, 0.0, 0.7, 0.0, 0.25], np.float32)
    c_cur = np.array([1.0, 0.4, 0.0, 0.0, 0.75], np.float32)
    fuse(v, c, c_cur, 0.8)
    # cell 0: v = (1 * 0.8 + 0.5 * 0.2) / 1.5 = 0.6,  c = (1 + 0.25) / 1.5 = 0.8333
    # cell 1: never seen before -> v = score, c = c_cur^2 / c_cur = 0.4
    # cells 2, 3: not in view -> unchanged (cell 3 stays 0 / 0 = untouched, no NaN)
    # cell 4: v = (0.75 * 0.8 + 0.25 * 0.6) / 1.0 = 0.75,  c = (0.5625 + 0.0625) / 1.0 = 0.625
    assert v.tolist() == pytest.approx([0.6, 0.8, 0.3, 0.0, 0.75], abs=1e-6)
    assert c.tolist() == pytest.approx([1.25 / 1.5, 0.4, 0.7, 0.0, 0.625], abs=1e-6)
    assert np.isfinite(v).all() and np.isfinite(c).all()


def test_two_equal_confidence_views_average() -> None:
    v = np.zeros(1, np.float32)
    c = np.zeros(1, np.float32)
    fuse(v, c, np.array([1.0], np.float32), 1.0)
    fuse(v, c, np.array([1.0], np.float32), 0.0)
    assert v[0] == pytest.approx(0.5) and c[0] == pytest.approx(1.0)


def _open_floor_wedge(pose: Pose2D) -> tuple[GridFrame, object]:
    m = map_of(BoxScene(()), pose)
    assert m.last_view is not None
    return m.frame, m.last_view


def test_confidence_is_one_on_the_axis_and_vanishes_at_the_edges() -> None:
    frame, wedge = _open_floor_wedge(Pose2D(0.0, 0.0, 0.0))
    conf = np.zeros(frame.shape, np.float32)
    conf[wedge.window.slices] = view_confidence(wedge, HFOV)

    def c_at(x: float, y: float) -> float:
        r, col = frame.world_to_cell(np.array([x, y]))
        return float(conf[r, col])

    assert c_at(3.0, 0.0) > 0.999  # theta ~ 0.008 rad
    # theta = hfov / 4 -> cos^2(pi / 4) = 0.5 (up to the cell's angular size at 3 m)
    ang = HFOV / 4
    assert c_at(3.0 * math.cos(ang), 3.0 * math.sin(ang)) == pytest.approx(0.5, abs=0.03)
    # Near the edge of the view (38 deg of 39.5): cos^2(pi * 38 / 79) = 0.0036
    edge = math.radians(38.0)
    assert c_at(3.0 * math.cos(edge), -3.0 * math.sin(edge)) < 0.02
    assert c_at(-1.0, 0.0) == 0.0 and c_at(1.0, 3.0) == 0.0  # behind / outside the view
    assert conf.max() <= 1.0 and conf.min() >= 0.0
    # Never rises again past the edge: all visible cells at |theta| >= hfov / 2 have c = 0.
    rc = np.argwhere(conf > 0)
    xy = frame.cell_to_world(rc)
    assert np.all(np.abs(np.arctan2(xy[:, 1], xy[:, 0])) < HFOV / 2)


def test_value_map_update_on_open_floor() -> None:
    pose = Pose2D(0.0, 0.0, 0.0)
    frame, wedge = _open_floor_wedge(pose)
    vm = ValueMap(frame, HFOV, ValueMapConfig())
    vm.update(wedge, 0.8)
    r, c = frame.world_to_cell(np.array([3.0, 0.0]))
    assert vm.value[r, c] == pytest.approx(0.8) and vm.confidence[r, c] > 0.999
    vm.update(wedge, 0.2)  # same view again: equal confidences average
    assert vm.value[r, c] == pytest.approx(0.5) and vm.confidence[r, c] > 0.999
    r2, c2 = frame.world_to_cell(np.array([-2.0, 0.0]))
    assert vm.value[r2, c2] == 0.0 and vm.confidence[r2, c2] == 0.0  # never seen
    # A low-confidence view moves a cell little: seen on-axis with score 1, then near the edge
    # of another view (theta = 0.45 hfov, c = cos^2(0.45 pi) = 0.024) with score 0.
    ang = 0.45 * HFOV
    re, ce = frame.world_to_cell(np.array([3.0 * math.cos(ang), 3.0 * math.sin(ang)]))
    on_axis = visible_wedge(frame, Pose2D(0.0, 0.0, ang), np.linspace(HFOV / 2, -HFOV / 2, 161), np.full(161, 4.0))
    vm2 = ValueMap(frame, HFOV, ValueMapConfig())
    vm2.update(on_axis, 1.0)
    assert vm2.value[re, ce] == pytest.approx(1.0)
    vm2.update(wedge, 0.0)
    c_edge = math.cos(0.45 * math.pi) ** 2
    assert vm2.value[re, ce] == pytest.approx(1.0 / (1.0 + c_edge), abs=0.01)


def test_value_update_rejects_bad_scores_and_frames() -> None:
    frame, wedge = _open_floor_wedge(Pose2D(0.0, 0.0, 0.0))
    vm = ValueMap(frame, HFOV, ValueMapConfig())
    for bad in (-0.1, 1.5, math.nan):
        with pytest.raises(ValueError):
            vm.update(wedge, bad)
    other = ValueMap(GridFrame.around((0.0, 0.0), 2.0), HFOV, ValueMapConfig())
    with pytest.raises(ValueError):
        other.update(wedge, 0.5)


def _frontier_at(xy: tuple[float, float]) -> Frontier:
    return Frontier(id=1, waypoint=xy, length_m=1.0, cells=np.zeros((1, 2), np.int64))


def test_frontier_probability_reads_max_of_scored_cells_within_radius() -> None:
    frame = GridFrame.around((0.0, 0.0), 3.0)
    vm = ValueMap(frame, HFOV, ValueMapConfig(read_radius_m=0.5, unscored_prior=0.3))
    f = _frontier_at((1.0, 1.0))
    assert vm.frontier_probability(f) == 0.3  # never scored -> the configured prior

    def put(x: float, y: float, v: float, c: float) -> None:
        r, col = frame.world_to_cell(np.array([x, y]))
        vm.value[r, col] = v
        vm.confidence[r, col] = c

    put(1.3, 1.0, 0.6, 0.2)  # 0.3 m away, scored
    put(1.0, 1.3, 0.9, 0.8)  # 0.3 m away, scored: the max
    put(1.1, 1.0, 1.0, 0.0)  # 0.1 m away but C = 0: ignored
    put(1.7, 1.0, 0.95, 1.0)  # 0.7 m away: outside the radius
    assert vm.frontier_probability(f) == pytest.approx(0.9)
    assert vm.probability_at((1.7, 1.0)) == pytest.approx(0.95)
    assert vm.probability_at((-2.5, -2.5)) == 0.3
    assert vm.probability_at((50.0, 50.0)) == 0.3  # off the map


def test_episode_map_fuses_only_when_a_score_is_given() -> None:
    scene = BoxScene(())
    m = map_of(scene, Pose2D(0.0, 0.0, 0.0), score=None)
    assert not m.confidence.any() and not m.value.any()
    m2 = map_of(scene, [Pose2D(0.0, 0.0, 0.0), Pose2D(0.0, 0.0, math.pi / 2)], score=0.7)
    assert at(m2, m2.value, 3.0, 0.0) == pytest.approx(0.7)
    assert at(m2, m2.value, 0.0, 3.0) == pytest.approx(0.7)
    assert at(m2, m2.confidence, -3.0, 0.0) == 0.0
    assert m2.frontiers and all(m2.frontier_probability(f) == pytest.approx(0.7) for f in m2.frontiers)
    with pytest.raises(ValueError):
        m2.integrate(np.zeros((480, 640, 1), np.float32), Pose2D(0.0, 0.0, 0.0), score=2.0)
    cfg = MapConfig(value=ValueMapConfig(unscored_prior=0.25))
    m3 = map_of(scene, Pose2D(0.0, 0.0, 0.0), cfg)
    assert m3.frontiers and all(m3.frontier_probability(f) == 0.25 for f in m3.frontiers)


def test_confidence_floor_lifts_visible_cells_only() -> None:
    frame, wedge = _open_floor_wedge(Pose2D(0.0, 0.0, 0.0))
    plain = view_confidence(wedge, HFOV)
    lifted = view_confidence(wedge, HFOV, floor=0.25)
    vis = plain > 0
    assert np.allclose(lifted[vis], 0.25 + 0.75 * plain[vis], atol=1e-6)
    assert (lifted[~wedge.mask] == 0).all() and lifted[vis].min() >= 0.25 - 1e-6


def test_decision_threshold_ignores_weak_views_of_well_seen_cells() -> None:
    frame, wedge = _open_floor_wedge(Pose2D(0.0, 0.0, 0.0))
    sl = wedge.window.slices
    c_cur = view_confidence(wedge, HFOV)
    weak = (c_cur > 0) & (c_cur < 0.35)
    strong = c_cur >= 0.35
    assert weak.any() and strong.any()
    for thr, expect_weak_changed in ((0.35, False), (0.0, True)):
        vm = ValueMap(frame, HFOV, ValueMapConfig(decision_threshold=thr))
        vm.value[sl][c_cur > 0] = 0.2
        vm.confidence[sl][c_cur > 0] = 0.9  # stored confidence above every weak new one
        vm.update(wedge, 1.0)
        v = vm.value[sl]
        assert (v[strong] > 0.2).all()  # strong cells always fuse
        assert bool((v[weak] > 0.2).all()) == expect_weak_changed


def test_median_of_nonzero_and_waypoint_cell_reads() -> None:
    frame = GridFrame(0.1, 0, 0, 20, 20)
    vm = ValueMap(frame, HFOV, ValueMapConfig(read="median_nonzero", unscored_prior=0.0))
    r, c = frame.world_to_cell(np.array([1.0, 1.0]))
    vm.confidence[r - 1:r + 2, c - 1:c + 2] = 1.0
    vm.value[r - 1:r + 2, c - 1:c + 2] = np.array([[0.0, 0.1, 0.2], [0.3, 0.9, 0.0], [0.4, 0.5, 0.6]], np.float32)
    assert vm.probability_at((1.0, 1.0)) == pytest.approx(float(np.median([0.1, 0.2, 0.3, 0.9, 0.4, 0.5, 0.6])))
    assert ValueMap(frame, HFOV, ValueMapConfig()).probability_at((1.0, 1.0)) == 0.5  # nothing scored: the prior
    vm_max = ValueMap(frame, HFOV, ValueMapConfig(read_radius_m=0.0))
    vm_max.value[:], vm_max.confidence[:] = vm.value, vm.confidence
    assert vm_max.probability_at((1.0, 1.0)) == pytest.approx(0.9)  # radius 0: the waypoint's own cell
    assert vm_max.probability_at((0.15, 0.15)) == 0.5  # an unscored cell: the prior
    vm.value[:] = 0.0
    assert vm.probability_at((1.0, 1.0)) == 0.0  # scored but all zero: the prior (the authors' -1, clamped)
    with pytest.raises(ValueError, match="read"):
        ValueMapConfig(read="mean")
