"""EpisodeMap: the whole update from observations, growth, reset, read-only accessors, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.synthetic import Box, BoxScene, grid_house, loop_poses, make_observation, render_depth
from tests.unit.mapping.mapping_helpers import CAMERA, at, cell_centres

from semnav.config import from_mapping
from semnav.datatypes import Pose2D
from semnav.errors import ConfigError
from semnav.mapping import EpisodeMap, MapConfig

WALL = BoxScene((Box(2.01, -5.0, 2.11, 5.0),))


def test_update_reads_pose_from_gps_and_compass() -> None:
    pose = Pose2D(1.0, -0.5, math.pi / 2)  # gps = [1.0, 0.5] (right is -y), compass = pi / 2
    obs = make_observation(render_depth(BoxScene((Box(-5.0, 1.51, 5.0, 1.61),)), CAMERA, pose), pose)
    assert obs.gps.tolist() == [1.0, 0.5] and obs.pose == Pose2D(1.0, -0.5, pytest.approx(math.pi / 2))
    m = EpisodeMap(CAMERA)
    m.update(obs, score=0.4)
    obs_xy = cell_centres(m, m.obstacles)
    assert np.allclose(obs_xy[:, 1], 1.525)  # the wall 2.01 m to the agent's front (+y)
    assert m.agent_cell == tuple(m.frame.world_to_cell(np.array([1.0, -0.5])).tolist())
    assert m.steps == 1 and m.pose == obs.pose
    assert at(m, m.value, 1.0, 0.5) == pytest.approx(0.4)


def test_map_grows_and_keeps_content() -> None:
    m = EpisodeMap(CAMERA, MapConfig(initial_half_size_m=2.0, growth_chunk_m=2.0))
    m.integrate(render_depth(WALL, CAMERA, Pose2D(0.0, 0.0, 0.0)), Pose2D(0.0, 0.0, 0.0), score=0.9)
    wall_cells = cell_centres(m, m.obstacles)
    shape0 = m.frame.shape
    # The first frame already holds the whole view (the view reaches ~6.5 m at the image edge).
    assert m.frame.contains_world(np.array([[6.4, 0.0], [-6.4, 0.0], [0.0, 6.4]])).all()
    far = Pose2D(-12.0, 9.0, math.pi)
    m.integrate(render_depth(BoxScene(()), CAMERA, far), far)
    assert m.frame.shape != shape0
    assert np.array_equal(cell_centres(m, m.obstacles), wall_cells)  # same world cells, none lost
    assert at(m, m.free, 1.0, 0.0) and at(m, m.value, 1.0, 0.0) == pytest.approx(0.9)
    assert at(m, m.free, -14.0, 9.0)  # the new view is mapped too
    for layer in (m.obstacles, m.explored, m.navigable, m.free, m.value, m.confidence):
        assert layer.shape == m.frame.shape
    assert all(m.frame.contains(f.cells).all() for f in m.frontiers)


def test_reset_forgets_everything() -> None:
    m = EpisodeMap(CAMERA)
    m.integrate(render_depth(WALL, CAMERA, Pose2D(0.0, 0.0, 0.0)), Pose2D(0.0, 0.0, 0.0), 0.5)
    assert m.obstacles.any() and m.frontiers
    m.reset()
    assert not m.obstacles.any() and not m.explored.any() and not m.confidence.any()
    assert m.frontiers == () and m.steps == 0 and m.pose is None and m.last_view is None
    with pytest.raises(ValueError):
        _ = m.agent_cell


def test_accessors_are_read_only() -> None:
    m = EpisodeMap(CAMERA)
    m.integrate(render_depth(WALL, CAMERA, Pose2D(0.0, 0.0, 0.0)), Pose2D(0.0, 0.0, 0.0))
    for layer in (m.obstacles, m.explored, m.value, m.confidence):
        with pytest.raises(ValueError):
            layer[0, 0] = 1


def test_bad_inputs_are_rejected() -> None:
    m = EpisodeMap(CAMERA)
    with pytest.raises(ValueError):
        m.integrate(np.zeros((240, 320, 1), np.float32), Pose2D(0.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        m.integrate(np.zeros((480, 640, 1), np.float32), Pose2D(math.nan, 0.0, 0.0))
    with pytest.raises(ValueError):
        MapConfig(depth_stride=0)


def test_invariants_along_a_walk_through_a_house() -> None:
    scene = grid_house()
    m = EpisodeMap(CAMERA)
    prev_ids: set[int] = set()
    max_id = 0
    for i, pose in enumerate(loop_poses(60)):
        m.integrate(render_depth(scene, CAMERA, pose), pose, score=(i % 5) / 4)
        free = m.free
        assert not (free & m.obstacles).any()
        assert not (free & ~m.explored).any()
        ids = [f.id for f in m.frontiers]
        assert len(ids) == len(set(ids)) and ids == sorted(ids)
        new_ids = set(ids) - prev_ids
        assert all(j > max_id for j in new_ids)  # fresh ids are never reused
        max_id = max([max_id, *ids])
        prev_ids = set(ids)
        for f in m.frontiers:
            assert free[f.cells[:, 0], f.cells[:, 1]].all()
            wr, wc = m.frame.world_to_cell(np.array(f.waypoint))
            assert free[wr, wc]
            assert f.length_m >= m.config.frontiers.min_length_m
            assert 0.0 <= m.frontier_probability(f) <= 1.0
        assert np.all((m.value >= 0.0) & (m.value <= 1.0)) and np.isfinite(m.confidence).all()
    # After a spin and a walk, the start room is explored and its walls are obstacles.
    assert at(m, m.free, 0.0, 0.0) and at(m, m.free, 2.0, 0.0)
    wall = -6.5 / 2  # the start room's low-y wall at y = -3.25 (0.1 m thick)
    assert at(m, m.obstacles, 0.0, wall + 0.05) or at(m, m.obstacles, 0.0, wall + 0.04)


def test_config_builds_from_a_mapping_and_rejects_unknown_keys() -> None:
    cfg = from_mapping(MapConfig, {"depth_stride": 2, "obstacles": {"max_height_m": 1.2}, "value": {"unscored_prior": 0.4}})
    assert cfg.depth_stride == 2 and cfg.obstacles.max_height_m == 1.2 and cfg.obstacles.min_height_m == 0.15
    assert cfg.value.unscored_prior == 0.4
    with pytest.raises(ConfigError):
        from_mapping(MapConfig, {"obstacle": {"max_height_m": 1.2}})
    with pytest.raises(ConfigError):
        from_mapping(MapConfig, {"obstacles": {"min_height_m": 1.5}})  # above max_height_m


def test_the_doorway_the_robot_walked_through_stays_passable() -> None:
    """An obstacle marked later in a doorway (a collision, a door frame) must not shut the robot in."""
    from scipy import ndimage

    door = BoxScene((Box(-0.05, 0.45, 0.05, 3.0), Box(-0.05, -3.0, 0.05, -0.45)))  # wall x=0, gap |y| < 0.45
    m = EpisodeMap(CAMERA)
    walk = [Pose2D(-1.0 + 0.25 * k, 0.0, 0.0) for k in range(9)]  # x = -1 ... 1, through the gap
    for p in walk:
        m.integrate(render_depth(door, CAMERA, p), p)
    m.mark_obstacles(np.array([[0.0, 0.15], [0.0, -0.15]]))  # inflated by 0.18 m: the gap closes
    blocked = ~m._obstacles.navigable  # the obstacle rule alone
    assert at(m, blocked, 0.0, 0.0)
    assert all(at(m, m.visited, p.x, p.y) for p in walk)
    assert all(at(m, m.navigable, p.x, p.y) for p in walk)
    lab, _ = ndimage.label(m.free)  # 4-connected
    assert at(m, lab, -0.75, 0.0) == at(m, lab, 0.75, 0.0) != 0
    assert not at(m, m.visited, 0.0, 0.3)  # the trace is a narrow band, not the doorway


def test_a_relocalisation_jump_marks_only_the_new_position() -> None:
    m = EpisodeMap(CAMERA)
    empty = BoxScene(())
    for p in (Pose2D(0.0, 0.0, 0.0), Pose2D(9.0, 0.0, 0.0)):
        m.integrate(render_depth(empty, CAMERA, p), p)
    assert at(m, m.visited, 0.0, 0.0) and at(m, m.visited, 9.0, 0.0)
    assert not at(m, m.visited, 4.5, 0.0)
