"""A digest of every EpisodeMap layer over a fixed synthetic episode.

This test guards the speed-ups of the per-step map update (issue 25): they must not change a
single bit of what the map computes. The expected digest below was produced by the map code of
main at 1d1c90c, *before* those optimisations, and was checked to be reproduced by it; any change
to a layer, a frontier (id, waypoint, length, cells in order), the value map or P_S changes it.
If a change of behaviour is intended, recompute it and say why in the commit message.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
from tests.synthetic import BoxScene, grid_house, loop_poses, render_depth

from semnav.datatypes import CameraSpec, Pose2D
from semnav.mapping import EpisodeMap, MapConfig

CAMERA = CameraSpec(width=320, height=240)
STEPS = 150
EXPECTED = "1dab8f4183d019e4e24ff8e33b7c13a20672d7c5c006528e25a69f3d29880882"


def _update_digest(h: hashlib._Hash, m: EpisodeMap) -> None:
    f = m.frame
    h.update(repr((f.res, f.row0, f.col0, f.rows, f.cols, m.steps)).encode())
    for layer in (m.explored, m.obstacles, m.navigable, m.visited, m.heights, m.value, m.confidence,
                  m.value_map.requested, m.value_map.requested_range):
        h.update(np.ascontiguousarray(layer).tobytes())
    for fr in m.frontiers:
        h.update(repr((fr.id, fr.waypoint, fr.length_m, m.frontier_probability(fr))).encode())
        h.update(np.ascontiguousarray(fr.cells, dtype=np.int64).tobytes())


def replay_digest() -> str:
    """The sha256 of the map after every step of a walk around :func:`grid_house`.

    The walk spins, then tours the ring of rooms (the frame grows); some steps have no score, a
    score arrives five steps late, views are requested and their gain read, two collision marks
    are put in a doorway (later views see through them and clear them), and half-way a piece of
    furniture disappears (its cells are seen through and cleared).
    """
    scene = grid_house(seed=0)
    gone = BoxScene(scene.boxes[:-3] + scene.boxes[-2:], scene.floor, scene.ceiling_m)
    m = EpisodeMap(CAMERA, MapConfig(depth_stride=2))
    rng = np.random.default_rng(7)
    h = hashlib.sha256()
    views = []
    for i, pose in enumerate(loop_poses(STEPS)):
        depth = render_depth(scene if i < STEPS // 2 else gone, CAMERA, pose)
        score = None if i % 7 == 3 else float(rng.uniform())
        m.integrate(depth, pose, score)
        views.append(m.last_view)
        if i >= 5 and i % 5 == 0:
            assert views[i - 5] is not None
            m.fuse_score(views[i - 5], float(rng.uniform()))
        if i % 4 == 0 and m.last_view is not None:
            m.value_map.request(m.last_view)
            h.update(repr(m.value_map.gain(m.last_view, closer=0.5)).encode())
        if i == 20:
            ahead = Pose2D(pose.x + 1.0 * math.cos(pose.yaw), pose.y + 1.0 * math.sin(pose.yaw), 0.0)
            m.mark_obstacles(np.array([[ahead.x, ahead.y], [3.25, 0.0]]))
        _update_digest(h, m)
    h.update(np.ascontiguousarray(m.margin(0.1)).tobytes())
    h.update(np.ascontiguousarray(m.snapshot().navigable).tobytes())
    return h.hexdigest()


def test_replay_digest_unchanged() -> None:
    assert replay_digest() == EXPECTED
