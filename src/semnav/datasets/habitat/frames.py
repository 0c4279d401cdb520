"""Our world frame <-> habitat's world frame (pure numpy; imports no habitat).

* **Our world frame**: floor plan in x-y, z up, metres; yaw CCW from +x (see :mod:`semnav.datatypes`).
* **Habitat's world frame**: y up, the agent looks along its local -z; positions (3,) metres,
  rotations unit quaternions, stored as coefficients ``[x, y, z, w]`` in habitat's datasets.

The map is the proper rotation ``(x, y, z) -> (x, z, -y)``: our +x is habitat's +x, our +y (to
the left of +x) is habitat's -z. An agent with our yaw ``psi`` has habitat heading ``theta = psi - pi/2``
about +y, so habitat's identity rotation (looking along -z) is our yaw pi/2.

>>> p = habitat_position((1.0, 2.0))
>>> p.tolist(), world_xy(p)
([1.0, 0.0, -2.0], (1.0, 2.0))
>>> round(world_yaw(habitat_rotation(0.3)), 12)
0.3
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray


def habitat_position(xy: Sequence[float] | NDArray[np.floating[Any]], height: float = 0.0) -> NDArray[np.float64]:
    """Habitat (3,) position of our world point ``(x, y)`` at ``height`` metres above the floor."""
    return np.array([float(xy[0]), float(height), -float(xy[1])], dtype=np.float64)


def habitat_positions(xy: NDArray[np.floating[Any]], height: float = 0.0) -> NDArray[np.float64]:
    """(N, 3) habitat positions of (N, 2) world points."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return np.stack([xy[:, 0], np.full(len(xy), float(height)), -xy[:, 1]], axis=1)


def world_xy(position: Sequence[float] | NDArray[np.floating[Any]]) -> tuple[float, float]:
    """Our world ``(x, y)`` of a habitat (3,) position (its height dropped)."""
    return float(position[0]), -float(position[2])


def habitat_rotation(yaw: float) -> list[float]:
    """Habitat rotation coefficients ``[x, y, z, w]`` of our yaw (radians): a rotation about +y."""
    half = (float(yaw) - math.pi / 2.0) / 2.0
    return [0.0, math.sin(half), 0.0, math.cos(half)]


def world_yaw(rotation: Any) -> float:
    """Our yaw (radians, in [-pi, pi)) of a habitat rotation: coefficients ``[x, y, z, w]`` or an ``np.quaternion``.

    Uses the rotated forward vector (-z), so a rotation with a small tilt still gives its heading.
    """
    if hasattr(rotation, "components"):  # numpy-quaternion: components are (w, x, y, z)
        w, x, y, z = (float(v) for v in rotation.components)
    else:
        x, y, z, w = (float(v) for v in rotation)
    # forward = R(q) @ (0, 0, -1): the third column of R, negated
    fx = -(2.0 * (x * z + w * y))
    fz = -(1.0 - 2.0 * (x * x + y * y))
    yaw = math.atan2(-fz, fx)
    return (yaw + math.pi) % (2.0 * math.pi) - math.pi


def float32_exact(values: Sequence[float] | NDArray[np.floating[Any]]) -> list[float]:
    """``values`` rounded to the nearest float32 (as Python floats).

    habitat's GPS sensor stores the episode's start position as float32; a start that float32 holds
    exactly makes habitat's GPS equal to ours bit for bit (see :mod:`semnav.datasets.habitat.objectnav`).
    """
    return [float(v) for v in np.asarray(values, dtype=np.float32)]


__all__ = ["float32_exact", "habitat_position", "habitat_positions", "habitat_rotation", "world_xy", "world_yaw"]
