"""EpisodeMap input checks (issue 13, item 8): wrong depth units and pose jumps are refused loudly,
and a refused input leaves the map exactly as it was.

Before: uint16 millimetres or float metres turned every depth pixel invalid without a word (the map
kept only the robot's footprint), and one pose jump of 20 km grew the map to 2.4 GB (1000 km:
MemoryError). A property test feeds random depth (NaN, inf, negative, huge, wrong dtype or shape),
poses (non-finite, huge) and scores (NaN, out of range) to ``integrate``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from tests.synthetic import (
    Box,
    BoxScene,
    make_observation,
    render_depth,
    render_metric_depth,
)
from tests.unit.mapping.mapping_helpers import CAMERA

from semnav.config import from_mapping
from semnav.datatypes import CameraSpec, Pose2D
from semnav.errors import ConfigError
from semnav.mapping import EpisodeMap, MapConfig
from semnav.mapping.projection import DEPTH_TOLERANCE, check_depth, normalize_depth

WALL = BoxScene((Box(2.01, -5.0, 2.11, 5.0),))
START = Pose2D(0.0, 0.0, 0.0)


def _layers(m: EpisodeMap) -> dict[str, Any]:
    """Everything a refused input must leave alone."""
    return {
        "frame": m.frame, "steps": m.steps, "pose": m.pose, "view": m.last_view,
        "obstacles": m.obstacles.copy(), "navigable": m.navigable.copy(), "explored": m.explored.copy(),
        "visited": m.visited.copy(), "heights": m.heights.copy(), "value": m.value.copy(),
        "confidence": m.confidence.copy(),
        "frontiers": [(f.id, f.waypoint, f.length_m, f.cells.tolist()) for f in m.frontiers],
    }


def _assert_same(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert a[k].shape == b[k].shape and np.array_equal(a[k], b[k], equal_nan=True), k
        else:
            assert a[k] == b[k] or a[k] is b[k], k


def _mapped(camera: CameraSpec = CAMERA, config: MapConfig | None = None) -> EpisodeMap:
    m = EpisodeMap(camera, config)
    m.integrate(render_depth(WALL, camera, START), START, 0.7)
    return m


def _metric() -> np.ndarray:
    return render_metric_depth(WALL, CAMERA, START, far_m=CAMERA.max_depth)


# ----------------------------------------------------------------------------- depth units
def test_uint16_millimetres_are_refused_with_the_conversion() -> None:
    m = _mapped()
    before = _layers(m)
    mm = np.where(np.isfinite(_metric()), _metric() * 1000.0, 0).astype(np.uint16)[..., None]
    with pytest.raises(ValueError, match=r"integer dtype uint16.*normalize_depth\(depth_mm / 1000.0, camera\)"):
        m.integrate(mm, Pose2D(0.5, 0.0, 0.0))
    _assert_same(before, _layers(m))
    # the conversion the message names gives the same map as normalised depth
    conv = EpisodeMap(CAMERA)
    conv.integrate(normalize_depth(mm[..., 0].astype(np.float64) / 1000.0, CAMERA), START, 0.7)
    assert np.array_equal(conv.obstacles, m.obstacles) and np.array_equal(conv.explored, m.explored)


def test_metres_where_normalised_depth_is_expected_are_refused() -> None:
    m = _mapped()
    before = _layers(m)
    metres = np.where(np.isfinite(_metric()), _metric(), 0).astype(np.float32)[..., None]
    with pytest.raises(ValueError, match=r"depth values reach 2\.01, above 1 \(metres"):
        m.update(make_observation(metres, START))
    _assert_same(before, _layers(m))


def test_depth_checks_accept_what_the_map_always_accepted() -> None:
    check_depth(np.array([0.0, 1.0, np.nan, np.inf, -np.inf, -0.2, 0.5, 1.0 + DEPTH_TOLERANCE / 2]), CAMERA)
    check_depth(np.array([0.3], dtype=np.float16), CAMERA)
    check_depth(np.full((2, 2), np.nan), CAMERA)  # nothing finite: no reading anywhere
    for bad in (np.array([True]), np.array(["0.5"]), np.array([0.5], dtype=object), np.array([1.01])):
        with pytest.raises(ValueError):
            check_depth(bad, CAMERA)


# ---------------------------------------------------------------------------- growth bound
@pytest.mark.parametrize("jump_m", [20_000.0, 1_000_000.0, 1e300])
def test_a_pose_jump_past_max_extent_is_refused_and_the_map_is_unchanged(jump_m: float) -> None:
    m = _mapped()
    before = _layers(m)
    with pytest.raises(ValueError, match=r"beyond max_extent_m = 200 m .*agent\.map\.max_extent_m"):
        m.integrate(render_depth(BoxScene(()), CAMERA, START), Pose2D(jump_m, -3.0, 0.0))
    _assert_same(before, _layers(m))
    m.integrate(render_depth(WALL, CAMERA, START), Pose2D(0.1, 0.0, 0.0))  # and it goes on afterwards
    assert m.steps == 2


def test_the_map_grows_up_to_max_extent() -> None:
    m = _mapped(config=MapConfig(max_extent_m=60.0))
    far = Pose2D(40.0, 0.0, 0.0)  # needs about 8 + 40 + 6.4 = 54 m along x
    m.integrate(render_depth(BoxScene(()), CAMERA, far), far)
    x0, x1, _, _ = m.frame.extent_xy
    assert x1 - x0 <= 60.0 + 2 * MapConfig().growth_chunk_m and m.steps == 2
    with pytest.raises(ValueError, match="max_extent_m = 60 m"):
        m.integrate(render_depth(BoxScene(()), CAMERA, far), Pose2D(-15.0, 0.0, 0.0))


def test_max_extent_is_a_checked_setting() -> None:
    assert from_mapping(MapConfig, {"max_extent_m": 500}).max_extent_m == 500.0
    with pytest.raises(ConfigError, match=r"map\.max_extent_m: expected a finite number"):
        from_mapping(MapConfig, {"max_extent_m": math.inf}, "map")
    with pytest.raises(ConfigError, match=r"map\.initial_half_size_m must be at most max_extent_m / 2 = 5 m"):
        from_mapping(MapConfig, {"max_extent_m": 10}, "map")
    with pytest.raises(ConfigError, match=r"map\.resolution_m must be in \[0\.01, 1\.0\]"):
        from_mapping(MapConfig, {"resolution_m": 1e-4}, "map")
    with pytest.raises(ValueError, match="smaller than the first map"):
        EpisodeMap(CameraSpec(max_depth=50.0), MapConfig(max_extent_m=60.0))


# ------------------------------------------------------------------------------- scores, poses
@pytest.mark.parametrize("score", [math.nan, -0.1, 1.5, math.inf, "0.5", True])
def test_bad_scores_are_refused(score: Any) -> None:
    m = _mapped()
    before = _layers(m)
    with pytest.raises(ValueError, match="score must be a number in"):
        m.integrate(render_depth(WALL, CAMERA, START), START, score)
    _assert_same(before, _layers(m))


# ------------------------------------------------------------------------------ property test
SMALL = CameraSpec(width=32, height=24)

_DEPTH_VALUES = st.one_of(
    st.floats(0.0, 1.0, width=32),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.sampled_from([0.0, 1.0, math.nan, math.inf, -math.inf, -1.0, 2.5, float(np.float32(1e30))])  # values float32 holds exactly,
)


@st.composite
def _depths(draw: st.DrawFn) -> np.ndarray:
    kind = draw(st.sampled_from(["ok", "ok", "ok", "dtype", "shape"]))
    if kind == "shape":
        shape = draw(st.sampled_from([(24, 31), (24, 32, 2), (32, 24), (24,), ()]))
        return np.zeros(shape, dtype=np.float32)
    shape = draw(st.sampled_from([(24, 32), (24, 32, 1)]))
    if kind == "dtype":
        dtype = draw(st.sampled_from([np.uint16, np.int32, np.bool_, np.uint8]))
        return draw(hnp.arrays(dtype, shape))
    dtype = draw(st.sampled_from([np.float32, np.float64, np.float16]))
    elements = _DEPTH_VALUES if dtype != np.float16 else st.floats(0.0, 1.0, width=16)
    return draw(hnp.arrays(dtype, shape, elements=elements))


_COORD = st.one_of(st.floats(-30.0, 30.0), st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([150.0, -250.0, 2e4, 1e300]))
_SCORE = st.one_of(st.none(), st.floats(0.0, 1.0), st.floats(allow_nan=True, allow_infinity=True))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps=st.lists(st.tuples(_depths(), _COORD, _COORD, st.one_of(st.floats(-4.0, 4.0), _COORD), _SCORE),
                      min_size=1, max_size=4))
def test_integrate_integrates_or_refuses_and_a_refusal_changes_nothing(steps: list[Any]) -> None:
    m = EpisodeMap(SMALL)
    m.integrate(render_depth(WALL, SMALL, START), START, 0.5)
    for depth, x, y, yaw, score in steps:
        before = _layers(m)
        try:
            m.integrate(depth, Pose2D(x, y, yaw), score)
        except ValueError:
            _assert_same(before, _layers(m))
            continue
        assert m.steps == before["steps"] + 1
        x0, x1, y0, y1 = m.frame.extent_xy
        assert max(x1 - x0, y1 - y0) <= m.config.max_extent_m + 2 * m.config.growth_chunk_m
        for layer in (m.obstacles, m.explored, m.navigable, m.value, m.confidence, m.heights, m.visited):
            assert layer.shape == m.frame.shape
        assert np.isfinite(m.value).all() and np.isfinite(m.confidence).all() and np.isfinite(m.heights).all()
