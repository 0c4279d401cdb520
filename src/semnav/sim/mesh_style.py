"""Colours and surface patterns of the rendered houses: the shader's pattern ids and the palettes.

Used by the object part builders (:mod:`semnav.sim.object_parts`) and the house mesh
(:mod:`semnav.sim.meshes`). Colours are albedo RGB in [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

RGB = tuple[float, float, float]
T = TypeVar("T")

# Fragment-shader patterns (kept in sync with render.py's shader).
PATTERN_PLAIN = 0
PATTERN_WOOD = 1
PATTERN_TILE = 2
PATTERN_CARPET = 3
PATTERN_WALL = 4
PATTERN_CHECKER = 5
PATTERN_UNLIT = 6
PATTERN_SCREEN = 7

# ----------------------------------------------------------------------------- palettes
FLOOR_STYLE: dict[str, tuple[tuple[RGB, int], ...]] = {
    "bedroom": (((0.70, 0.63, 0.54), PATTERN_CARPET), ((0.56, 0.60, 0.66), PATTERN_CARPET)),
    "bathroom": (((0.84, 0.87, 0.89), PATTERN_TILE), ((0.78, 0.84, 0.86), PATTERN_TILE)),
    "kitchen": (((0.86, 0.84, 0.78), PATTERN_CHECKER), ((0.80, 0.78, 0.72), PATTERN_TILE)),
    "living_room": (((0.62, 0.44, 0.29), PATTERN_WOOD), ((0.70, 0.52, 0.34), PATTERN_WOOD)),
    "dining_room": (((0.50, 0.34, 0.22), PATTERN_WOOD), ((0.58, 0.40, 0.26), PATTERN_WOOD)),
    "office": (((0.48, 0.50, 0.53), PATTERN_CARPET), ((0.62, 0.48, 0.34), PATTERN_WOOD)),
    "hallway": (((0.74, 0.60, 0.42), PATTERN_WOOD), ((0.66, 0.64, 0.60), PATTERN_TILE)),
}
"""Floor albedo and pattern options per room type (chosen by room index)."""

WALL_PAINT: dict[str, RGB] = {
    "bedroom": (0.80, 0.77, 0.86),
    "bathroom": (0.78, 0.88, 0.88),
    "kitchen": (0.94, 0.90, 0.76),
    "living_room": (0.90, 0.85, 0.76),
    "dining_room": (0.88, 0.78, 0.70),
    "office": (0.80, 0.86, 0.78),
    "hallway": (0.91, 0.90, 0.87),
}
"""Wall paint per room type (the face a room sees gets that room's paint)."""

EXTERIOR_WALL: RGB = (0.78, 0.74, 0.66)
CEILING: RGB = (0.96, 0.96, 0.95)
DOOR_FRAME: RGB = (0.95, 0.94, 0.91)
WINDOW_FRAME: RGB = (0.93, 0.93, 0.93)

# furniture colours
WOOD_DARK: RGB = (0.36, 0.24, 0.15)
WOOD_MID: RGB = (0.55, 0.38, 0.23)
WOOD_LIGHT: RGB = (0.74, 0.58, 0.40)
WHITE: RGB = (0.93, 0.93, 0.92)
PORCELAIN: RGB = (0.96, 0.96, 0.97)
STEEL: RGB = (0.72, 0.74, 0.76)
BLACK: RGB = (0.08, 0.08, 0.09)
DARK_GREY: RGB = (0.20, 0.20, 0.22)
STONE: RGB = (0.80, 0.78, 0.74)

FABRIC = ((0.55, 0.20, 0.18), (0.22, 0.35, 0.55), (0.35, 0.45, 0.30), (0.60, 0.52, 0.40), (0.42, 0.42, 0.46))
SOFA_FABRIC = ((0.30, 0.38, 0.52), (0.52, 0.28, 0.22), (0.46, 0.44, 0.40), (0.28, 0.42, 0.36), (0.62, 0.56, 0.46))
BLANKET = ((0.26, 0.42, 0.66), (0.70, 0.36, 0.34), (0.46, 0.58, 0.42), (0.80, 0.70, 0.50), (0.50, 0.40, 0.60))
FOLIAGE = ((0.20, 0.50, 0.18), (0.26, 0.56, 0.22), (0.16, 0.42, 0.20))
POT = ((0.70, 0.38, 0.24), (0.86, 0.84, 0.80), (0.30, 0.30, 0.32))
BOOKS = ((0.62, 0.16, 0.14), (0.16, 0.30, 0.55), (0.85, 0.75, 0.35), (0.20, 0.48, 0.30), (0.88, 0.86, 0.80), (0.35, 0.22, 0.40))
RUG = (((0.55, 0.16, 0.14), (0.80, 0.68, 0.48)), ((0.20, 0.28, 0.45), (0.72, 0.72, 0.66)), ((0.35, 0.40, 0.30), (0.85, 0.80, 0.65)))
CABINET_BODY = {
    "cabinet": WOOD_MID,
    "dresser": WOOD_MID,
    "nightstand": WOOD_LIGHT,
    "wardrobe": WOOD_LIGHT,
    "tv_stand": DARK_GREY,
    "counter": WHITE,
    "shelf": WOOD_LIGHT,
    "bookshelf": WOOD_DARK,
}


def pick(palette: Sequence[T], key: int) -> T:
    """A deterministic palette entry for an integer key (instance id, room index)."""
    return palette[((key * 2654435761) & 0xFFFFFFFF) % len(palette)]


def shade(c: RGB, k: float) -> RGB:
    """``c`` scaled by ``k`` (each channel capped at 1)."""
    return (min(c[0] * k, 1.0), min(c[1] * k, 1.0), min(c[2] * k, 1.0))


