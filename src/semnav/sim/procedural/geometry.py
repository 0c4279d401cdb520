"""Shared geometry of the procedural generator: the canonical frame, the layout lattice and rectangles.

Everything is generated in a *canonical frame* (metres, x east, y north, floor plan in the first
quadrant) and only turned into the world frame at the end (:mod:`semnav.sim.procedural.generate`).
Room rectangles live on a lattice of :data:`UNIT` metres. A room's four walls are named by the side
of the room they bound: ``"S"`` (low y), ``"E"`` (high x), ``"N"`` (high y) and ``"W"`` (low x).
"""

from __future__ import annotations

import math

Rect = tuple[float, float, float, float]
"""Axis-aligned rectangle (x0, y0, x1, y1) in metres, canonical frame."""
IRect = tuple[int, int, int, int]
"""Axis-aligned rectangle on the layout lattice, in units of :data:`UNIT` metres."""

UNIT = 0.05
"""Layout lattice step, metres."""
HALF_PI = math.pi / 2.0
SIDES = ("S", "E", "N", "W")
"""The four sides of a room (walls), in this fixed order."""
SIDE_YAW = {"S": HALF_PI, "N": -HALF_PI, "W": 0.0, "E": math.pi}
"""Yaw (radians, from canonical +x) of an object whose back is against the given side's wall."""
OPPOSITE = {"S": "N", "N": "S", "W": "E", "E": "W"}
EPS = 1e-9
"""Tolerance of geometric comparisons, metres."""


def overlap(a: Rect, b: Rect) -> bool:
    """Whether two rectangles share interior (touching edges do not count)."""
    return a[0] < b[2] - 1e-6 and b[0] < a[2] - 1e-6 and a[1] < b[3] - 1e-6 and b[1] < a[3] - 1e-6


def expand(r: Rect, d: float) -> Rect:
    """``r`` grown by ``d`` metres on every side."""
    return (r[0] - d, r[1] - d, r[2] + d, r[3] + d)


def rect_at(cx: float, cy: float, length: float, width: float, yaw: float) -> Rect:
    """Footprint of a box with centre (cx, cy), local size (length, width) and yaw a multiple of pi/2."""
    if abs(math.cos(yaw)) > 0.5:
        hx, hy = length / 2.0, width / 2.0
    else:
        hx, hy = width / 2.0, length / 2.0
    return (cx - hx, cy - hy, cx + hx, cy + hy)


def rect_distance(r: Rect, other: Rect) -> float:
    """Euclidean distance between two rectangles, metres (0 when they touch or overlap)."""
    dx = max(other[0] - r[2], r[0] - other[2], 0.0)
    dy = max(other[1] - r[3], r[1] - other[3], 0.0)
    return math.hypot(dx, dy)


def units(x: float) -> int:
    """Metres -> the nearest whole number of lattice units."""
    return int(round(x / UNIT))
