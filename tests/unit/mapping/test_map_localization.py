"""The scan matcher recovers a known pose offset on a synthetic room (issue 27)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semnav.datatypes import Pose2D
from semnav.mapping.grid import GridFrame
from semnav.mapping.localization import ScanMatchConfig, ScanMatcher, compose, invert


def _room() -> tuple[GridFrame, np.ndarray, np.ndarray]:
    """A 6 x 4 m room with a box inside, as map cells and as dense wall points (world metres)."""
    frame = GridFrame.around((0.0, 0.0), 5.0, 0.05)
    t = np.linspace(0.0, 1.0, 400)
    segs = [((-3, -2), (3, -2)), ((3, -2), (3, 2)), ((3, 2), (-3, 2)), ((-3, 2), (-3, -2)),
            ((1, 0.5), (1.6, 0.5)), ((1.6, 0.5), (1.6, 1.2)), ((-1.5, -1.0), (-1.5, 0.0))]
    pts = np.concatenate([np.stack([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t], axis=-1) for a, b in segs])
    pts += 0.025  # on cell centres: the map's cells carry no half-cell bias
    obstacles = np.zeros(frame.shape, dtype=np.bool_)
    rc = frame.world_to_cell(pts)
    ok = frame.contains(rc)
    obstacles[rc[ok, 0], rc[ok, 1]] = True
    return frame, obstacles, pts


def _scan(points_world: np.ndarray, pose: Pose2D, fov: float = math.radians(79)) -> np.ndarray:
    """The wall points in front of ``pose`` within 5 m, in its base frame."""
    inv = invert(pose)
    c, s = math.cos(inv.yaw), math.sin(inv.yaw)
    x = c * points_world[:, 0] - s * points_world[:, 1] + inv.x
    y = s * points_world[:, 0] + c * points_world[:, 1] + inv.y
    keep = (x > 0.3) & (np.abs(np.arctan2(y, x)) < fov / 2) & (np.hypot(x, y) < 5.0)
    return np.stack([x[keep], y[keep]], axis=-1)


@pytest.mark.parametrize("offset", [(0.12, -0.08, 6.0), (-0.2, 0.1, -11.0), (0.0, 0.0, 15.0)])
def test_scan_matcher_recovers_an_injected_offset(offset: tuple[float, float, float]) -> None:
    frame, obstacles, walls = _room()
    truth = Pose2D(-0.5, -0.3, math.radians(20.0))
    scan = _scan(walls, truth)
    drifted = Pose2D(truth.x + offset[0], truth.y + offset[1], truth.yaw + math.radians(offset[2]))
    m = ScanMatcher(ScanMatchConfig())
    got = m.correct(drifted, scan, obstacles, frame)
    assert m.matches == 1
    assert got.distance_to(truth) < 0.03, (got, truth)  # the map's cells are 5 cm
    assert abs(math.degrees(got.yaw - truth.yaw)) < 1.0, (got, truth)
    # the correction carries the next odometry pose too
    nxt = m.predict(compose(drifted, Pose2D(0.25, 0.0, 0.0)))
    assert nxt.distance_to(compose(truth, Pose2D(0.25, 0.0, 0.0))) < 0.06


def test_scan_matcher_keeps_the_prediction_without_a_map_or_on_a_repeated_frame() -> None:
    frame, obstacles, walls = _room()
    truth = Pose2D(0.0, 0.0, 0.0)
    scan = _scan(walls, truth)
    m = ScanMatcher(ScanMatchConfig())
    odo = Pose2D(0.1, 0.0, 0.05)
    assert m.correct(odo, scan, np.zeros_like(obstacles), frame).distance_to(odo) < 1e-9
    depth = np.ones((4, 4, 1), np.float32)
    m.correct(odo, scan, obstacles, frame, depth)
    assert m.matches == 1
    again = m.correct(odo, scan, obstacles, frame, depth)  # the same frame delivered twice: no match
    assert m.matches == 1 and again.distance_to(m.predict(odo)) < 1e-9


def test_compose_and_invert_are_inverse() -> None:
    a = Pose2D(1.0, -2.0, 0.7)
    b = compose(a, invert(a))
    assert abs(b.x) < 1e-12 and abs(b.y) < 1e-12 and abs(b.yaw) < 1e-12


def test_a_rendered_room_corrects_a_drifted_turn_through_the_map() -> None:
    """Depth of a box room -> the agent's map at the start; the next frame, after a 30 deg turn that the
    odometry reports as 36 deg and 8 cm off, is matched back to the truth."""
    from tests.synthetic import Box, BoxScene, render_depth

    from semnav.datatypes import CameraSpec
    from semnav.mapping.episode_map import EpisodeMap
    from semnav.mapping.obstacle import ObstacleConfig, obstacle_points
    from semnav.mapping.projection import DepthProjector

    cam = CameraSpec(160, 120, math.radians(79), 0.88, 0.5, 5.0)
    walls = (Box(-2.0, -2.1, 4.0, -2.0), Box(-2.0, 2.0, 4.0, 2.1), Box(4.0, -2.1, 4.1, 2.1), Box(-2.1, -2.1, -2.0, 2.1),
             Box(1.5, 0.8, 2.2, 1.3, 0.0, 0.9), Box(2.5, -1.4, 3.0, -0.6, 0.0, 0.7))
    scene = BoxScene(walls)
    emap = EpisodeMap(cam)
    start = Pose2D(0.0, 0.0, 0.0)
    for yaw in (0.0, math.radians(-40), math.radians(40)):  # look around once at the start
        emap.integrate(render_depth(scene, cam, Pose2D(0.0, 0.0, yaw)), Pose2D(0.0, 0.0, yaw))
    truth = Pose2D(0.0, 0.0, math.radians(30))
    odometry = Pose2D(0.05, -0.06, math.radians(36))
    depth = render_depth(scene, cam, truth)
    proj = DepthProjector(cam, 2).project(depth, start)
    band = obstacle_points(proj, ObstacleConfig())
    pts = np.stack([proj.x[band], proj.y[band]], axis=-1).astype(np.float64)
    got = ScanMatcher(ScanMatchConfig()).correct(odometry, pts, np.asarray(emap.obstacles), emap.frame)
    assert got.distance_to(truth) < 0.04, got
    assert abs(math.degrees(got.yaw - truth.yaw)) < 1.0, got
