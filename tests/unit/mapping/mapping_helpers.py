"""Helpers shared by the mapping tests: build a map from a synthetic box scene."""

from __future__ import annotations

import math

import numpy as np
from tests.synthetic import BoxScene, render_depth

from semnav.datatypes import CameraSpec, Pose2D
from semnav.mapping import EpisodeMap, MapConfig

CAMERA = CameraSpec()  # Habitat ObjectNav: 640x480, hfov 79 deg, 0.88 m, 0.5-5.0 m


def map_of(
    scene: BoxScene, poses: list[Pose2D] | Pose2D, config: MapConfig | None = None, score: float | None = None
) -> EpisodeMap:
    """An EpisodeMap after integrating the scene's depth at each pose."""
    m = EpisodeMap(CAMERA, config)
    for p in [poses] if isinstance(poses, Pose2D) else poses:
        m.integrate(render_depth(scene, CAMERA, p), p, score)
    return m


def at(m: EpisodeMap, layer: np.ndarray, x: float, y: float) -> bool | float:
    """The value of a layer at the cell containing episode-frame point (x, y)."""
    r, c = m.frame.world_to_cell(np.array([x, y]))
    return layer[r, c].item()


def cell_centres(m: EpisodeMap, layer: np.ndarray) -> np.ndarray:
    """(N, 2) x, y centres of the True cells of a bool layer."""
    rc = np.argwhere(layer)
    return m.frame.cell_to_world(rc)


def spin(x: float = 0.0, y: float = 0.0, n: int = 12) -> list[Pose2D]:
    """Poses of a full in-place turn in n steps."""
    return [Pose2D(x, y, (2 * math.pi * k / n + math.pi) % (2 * math.pi) - math.pi) for k in range(n)]
