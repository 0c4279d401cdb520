"""Planar poses and angles (re-exported by :mod:`semnav.datatypes`, their first home)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


def wrap_angle(angle: float) -> float:
    """Wrap an angle in radians to [-pi, pi).

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position in metres and heading in radians (CCW positive) in some frame."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> NDArray[np.float64]:
        """Position as a (2,) float64 array in metres."""
        return np.array([self.x, self.y], dtype=np.float64)

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance in metres between the two positions."""
        return math.hypot(self.x - other.x, self.y - other.y)

    @staticmethod
    def from_gps_compass(gps: NDArray[np.floating[Any]], compass: NDArray[np.floating[Any]] | float) -> Pose2D:
        """Episode-frame pose from Habitat's GPS ``[forward, right]`` and compass (left positive).

        >>> Pose2D.from_gps_compass(np.array([1.0, 2.0]), np.array([0.5]))
        Pose2D(x=1.0, y=-2.0, yaw=0.5)
        """
        c = float(np.asarray(compass).reshape(-1)[0])
        g = np.asarray(gps, dtype=np.float64).reshape(-1)
        return Pose2D(float(g[0]), float(-g[1]), c)


__all__ = ["Pose2D", "wrap_angle"]
