"""Depth -> points -> obstacles / navigability, on synthetic depth with hand-known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import Box, BoxScene, render_depth, render_metric_depth
from tests.unit.mapping.mapping_helpers import CAMERA, at, cell_centres, map_of

from semnav.datatypes import CameraSpec, Pose2D
from semnav.mapping import DepthProjector, EpisodeMap, ExploredConfig, MapConfig, ObstacleConfig
from semnav.mapping.grid import GridFrame
from semnav.mapping.obstacle import ObstacleMap, disk_kernel
from semnav.mapping.projection import normalize_depth

NO_FOOTPRINT = MapConfig(explored=ExploredConfig(mark_footprint=False))
# A wall 2 m ahead, with a floor. Its face is at 2.01 m so that it falls robustly in the cell
# [2.00, 2.05) (centre 2.025) rather than on a cell boundary.
WALL_AT_2M = BoxScene((Box(2.01, -5.0, 2.11, 5.0),))


# ----------------------------------------------------------------------------- projection


def test_projection_of_single_pixels_by_hand() -> None:
    cam = CameraSpec(width=4, height=2, hfov=math.radians(90.0))  # fx = 2, cx = 2, cy = 1
    proj = DepthProjector(cam, stride=1)
    d = np.full((2, 4, 1), (2.0 - 0.5) / 4.5, dtype=np.float32)  # Z = 2 m everywhere
    p = proj.project(d, Pose2D(1.0, 1.0, math.pi / 2))  # facing +y
    # Pixel (v=0, u=3): X/Z = (3.5 - 2) / 2 = 0.75 (right), Y/Z = (0.5 - 1) / 2 = -0.25 (up).
    # Facing +y, the camera's right is +x: x = 1 + 0.75 * 2, y = 1 + 2.
    assert p.x[0, 3] == pytest.approx(1.0 + 0.75 * 2.0)
    assert p.y[0, 3] == pytest.approx(3.0)
    assert p.height[0, 3] == pytest.approx(0.88 + 0.25 * 2.0)
    assert p.range_m[0, 3] == pytest.approx(2.0 * math.sqrt(1 + 0.75**2))
    # Bearings are left-positive: the right-most column looks to the right (negative).
    assert p.bearing[3] == pytest.approx(-math.atan(0.75)) and p.bearing[0] == pytest.approx(math.atan(0.75))
    assert p.valid.all()


def test_projection_facing_plus_x_puts_right_of_image_at_negative_y() -> None:
    cam = CameraSpec(width=4, height=2, hfov=math.radians(90.0))
    p = DepthProjector(cam, stride=1).project(np.full((2, 4), 1.5 / 4.5, np.float32), Pose2D(0.0, 0.0, 0.0))
    assert p.x[1, 3] == pytest.approx(2.0)
    assert p.y[1, 3] == pytest.approx(-1.5)  # right is -y in the episode frame
    assert p.height[1, 3] == pytest.approx(0.88 - 0.25 * 2.0)


def test_invalid_readings_are_flagged() -> None:
    cam = CameraSpec(width=6, height=1, hfov=math.radians(90.0))
    d = np.array([[0.0, 1.0, np.nan, np.inf, -0.2, 0.5]], dtype=np.float32)
    p = DepthProjector(cam, stride=1).project(d, Pose2D(0.0, 0.0, 0.0))
    assert p.valid.tolist() == [[False, False, False, False, False, True]]
    assert np.all(p.range_m[~p.valid] == 0.0)


def test_stride_subsamples_block_centres_and_checks_shape() -> None:
    proj = DepthProjector(CAMERA, stride=4)
    d = np.zeros((480, 640, 1), np.float32)
    assert proj.sample(d).shape == (120, 160)
    with pytest.raises(ValueError):
        proj.sample(np.zeros((480, 641), np.float32))


def test_synthetic_depth_matches_the_pinhole_model() -> None:
    # The wall face 2.01 m ahead: Z-depth 2.01 m at every pixel above the floor's hit line.
    z = render_metric_depth(WALL_AT_2M, CAMERA, Pose2D(0.0, 0.0, 0.0))
    assert z[0, 0] == pytest.approx(2.01) and z[240, 320] == pytest.approx(2.01)
    # The bottom row hits the floor at Z = 0.88 / ((479.5 - 240) / fy).
    assert z[479, 320] == pytest.approx(0.88 / (239.5 / CAMERA.fy), rel=1e-5)
    n = normalize_depth(np.array([[0.3, 0.5, 2.75, 5.0, np.inf]]), CAMERA)
    assert n[0, :, 0].tolist() == pytest.approx([0.0, 0.0, 0.5, 1.0, 1.0])


# ----------------------------------------------------------------------------- obstacles


def test_flat_wall_at_2m_gives_obstacles_at_2m_ahead_and_free_space_before() -> None:
    m = map_of(WALL_AT_2M, Pose2D(0.0, 0.0, 0.0))
    obs = cell_centres(m, m.obstacles)
    # Every obstacle cell is the cell holding the face (centre 2.025): nothing before the wall.
    assert np.allclose(obs[:, 0], 2.025)
    # The wall spans the view: |y| <= 2 tan(hfov / 2) = 1.65 m.
    assert obs[:, 1].min() < -1.55 and obs[:, 1].max() > 1.55
    assert np.all(np.abs(obs[:, 1]) <= 2.0 * math.tan(CAMERA.hfov / 2) + 0.05)
    for x in (0.6, 1.0, 1.5, 1.8):
        assert at(m, m.free, x, 0.0), x
    assert not at(m, m.navigable, 1.9, 0.0)  # within the agent radius of the wall
    assert not at(m, m.free, 2.0, 0.0) and at(m, m.obstacles, 2.0, 0.0)
    assert not at(m, m.explored, 2.5, 0.0)  # behind the wall: unknown
    assert not at(m, m.explored, 1.0, 1.5)  # outside the field of view (bearing 56 deg)


def test_wall_direction_follows_the_heading() -> None:
    wall_left = BoxScene((Box(-5.0, 2.01, 5.0, 2.11),))  # 2 m to the left (+y)
    m = map_of(wall_left, Pose2D(0.0, 0.0, math.pi / 2))
    obs = cell_centres(m, m.obstacles)
    assert np.allclose(obs[:, 1], 2.025)
    assert at(m, m.free, 0.0, 1.2) and not at(m, m.explored, 0.0, -1.2)
    # Same wall seen from an offset, rotated pose: still the same world cells.
    m2 = map_of(wall_left, Pose2D(0.7, -0.5, math.pi / 2 + 0.2))
    obs2 = cell_centres(m2, m2.obstacles)
    assert np.allclose(obs2[:, 1], 2.025)


def test_box_on_the_floor() -> None:
    box = BoxScene((Box(2.0, -0.25, 2.5, 0.25, 0.0, 0.5),))
    m = map_of(box, Pose2D(0.0, 0.0, 0.0), NO_FOOTPRINT)
    obs = cell_centres(m, m.obstacles)
    assert obs.shape[0] > 0
    # Every obstacle cell lies in the box's footprint (its front face and top are seen).
    assert np.all((obs[:, 0] > 2.0) & (obs[:, 0] < 2.5) & (np.abs(obs[:, 1]) < 0.25))
    assert at(m, m.obstacles, 2.0, 0.0) and at(m, m.obstacles, 2.0, 0.2)
    # Floor before the box is free; floor right behind it is hidden; floor beside it is seen.
    assert at(m, m.free, 1.2, 0.0)
    assert not at(m, m.explored, 3.0, 0.0)
    assert at(m, m.free, 3.0, 1.0)
    # Obstacle cells reach y = 0.225 (centre); 0.375 is 0.15 m away, 0.475 is 0.25 m away.
    assert not at(m, m.navigable, 2.0, 0.35) and at(m, m.navigable, 2.0, 0.45)


def test_open_floor_has_no_obstacles_and_is_explored_below_max_range() -> None:
    m = map_of(BoxScene(()), Pose2D(0.0, 0.0, 0.0), NO_FOOTPRINT)
    assert not m.obstacles.any()
    for x in (1.0, 2.0, 4.0, 4.7):
        assert at(m, m.free, x, 0.0), x
    exp = cell_centres(m, m.explored)
    # Floor at Z-depth >= max_depth reads as max range: nothing explored at or beyond it.
    assert exp[:, 0].max() < CAMERA.max_depth
    assert not at(m, m.explored, 5.2, 0.0)


def test_objects_outside_the_height_band_are_not_obstacles() -> None:
    shelf = Box(1.5, -1.0, 2.0, 1.0, 1.2, 1.4)  # above the 1.0 m band top
    mat = Box(1.5, -1.0, 2.5, 1.0, 0.0, 0.1)  # below the 0.15 m band bottom
    m = map_of(BoxScene((shelf, mat)), Pose2D(0.0, 0.0, 0.0))
    assert not m.obstacles.any()
    assert at(m, m.free, 2.2, 0.0)
    # With a band that includes the shelf it is an obstacle.
    cfg = MapConfig(obstacles=ObstacleConfig(min_height_m=0.15, max_height_m=1.5))
    m2 = map_of(BoxScene((shelf,)), Pose2D(0.0, 0.0, 0.0), cfg)
    obs = cell_centres(m2, m2.obstacles)
    assert obs.shape[0] > 0 and np.all((obs[:, 0] > 1.5) & (obs[:, 0] < 2.0))


@pytest.mark.parametrize("value", [0.0, 1.0, np.nan, np.inf, -np.inf])
def test_frame_of_invalid_depth_marks_nothing(value: float) -> None:
    m = EpisodeMap(CAMERA, NO_FOOTPRINT)
    m.integrate(np.full((480, 640, 1), value, np.float32), Pose2D(0.0, 0.0, 0.0), score=0.9)
    assert not m.obstacles.any()
    assert not m.explored.any() and not m.free.any()
    assert not m.confidence.any() and m.frontiers == ()


def test_invalid_depth_in_part_of_the_image_reveals_nothing_there() -> None:
    depth = normalize_depth(render_metric_depth(WALL_AT_2M, CAMERA, Pose2D(0.0, 0.0, 0.0)), CAMERA)
    depth[:, :320] = 0.0  # the left half reads nothing
    m = EpisodeMap(CAMERA, NO_FOOTPRINT)
    m.integrate(depth, Pose2D(0.0, 0.0, 0.0))
    obs = cell_centres(m, m.obstacles)
    assert np.all(obs[:, 1] < 0.05)  # only the right (-y) half of the wall
    assert at(m, m.free, 1.5, -0.5) and not at(m, m.explored, 1.5, 0.5)


def test_disk_kernel_and_navigability_by_hand() -> None:
    # Radius 0.18 m on 5 cm cells = 3.6 cells: offsets with dr^2 + dc^2 <= 12.96.
    k = disk_kernel(3.6)
    assert k.shape == (9, 9) and int(k.sum()) == 37
    om = ObstacleMap(GridFrame(res=0.05, rows=21, cols=21), ObstacleConfig(), agent_radius_m=0.18)
    win = om.add_cells(np.array([[10, 10]]))
    assert om.obstacles.sum() == 1 and int((~om.navigable).sum()) == 37
    assert not om.navigable[10, 13] and not om.navigable[13, 11] and not om.navigable[12, 12]
    assert om.navigable[13, 12] and om.navigable[10, 14]  # 3^2 + 2^2 = 13 > 12.96; 4 cells away
    assert not win.empty and win.r0 <= 6 and win.r1 >= 15
    # Re-adding a known obstacle changes nothing; cells outside the frame are ignored.
    assert om.add_cells(np.array([[10, 10], [-1, 3], [50, 50]])).empty


def test_obstacles_accumulate_over_views() -> None:
    scene = BoxScene((Box(2.01, -5.0, 2.11, 5.0), Box(-2.11, -5.0, -2.01, 5.0)))
    m = map_of(scene, [Pose2D(0.0, 0.0, 0.0), Pose2D(0.0, 0.0, math.pi)])
    obs = cell_centres(m, m.obstacles)
    assert set(np.round(obs[:, 0], 3).tolist()) == {2.025, -2.025}


def test_an_obstacle_that_disappears_is_cleared_after_three_clear_views() -> None:
    box = Box(2.5, -0.1, 2.7, 0.1)  # a small box 2.5 m ahead, then gone
    wall = Box(4.0, -3.0, 4.1, 3.0)
    m = map_of(BoxScene((box, wall)), Pose2D(0.0, 0.0, 0.0))
    assert at(m, m.obstacles, 2.5, 0.0) and not at(m, m.navigable, 2.4, 0.0)
    empty = BoxScene((wall,))
    for k in range(3):
        p = Pose2D(0.0, 0.0, 0.0)
        m.integrate(render_depth(empty, CAMERA, p), p)
        assert at(m, m.obstacles, 2.5, 0.0) == (k < 2), k  # hysteresis: the third clear view clears it
    assert at(m, m.navigable, 2.4, 0.0) and at(m, m.free, 2.5, 0.0)
    assert at(m, m.obstacles, 4.0, 0.0)  # the wall stays


def test_an_obstacle_seen_again_resets_its_clear_count() -> None:
    box = Box(2.5, -0.1, 2.7, 0.1)
    wall = Box(4.0, -3.0, 4.1, 3.0)
    with_box, without = BoxScene((box, wall)), BoxScene((wall,))
    p = Pose2D(0.0, 0.0, 0.0)
    m = map_of(with_box, p)
    for scene in (without, without, with_box, without, without):
        m.integrate(render_depth(scene, CAMERA, p), p)
    assert at(m, m.obstacles, 2.5, 0.0)
