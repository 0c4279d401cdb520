"""Triangle geometry of a :class:`~semnav.sim.house.House` for the renderer.

Everything is built once per house into a single flat vertex array (one VBO, one draw call):

* floors: room polygons triangulated by ear clipping (non-convex polygons are fine) at z = 0;
* ceilings: the same triangles at the room's wall height, facing down;
* walls: boxes split around their openings (:meth:`Wall.solid_pieces`); each long face is split
  where it passes from one room to the next so it carries the room on the side it faces;
* objects: a few boxes, prisms and low-poly blobs per category, all inside the object's box.

Coordinates are the simulator's world frame (x-y floor plane, z up, metres). Every triangle is
wound counter-clockwise seen from outside (the side its normal points to), so back faces can be
culled.

Object local frame (see :class:`~semnav.sim.house.HouseObject`): local x has length ``size[0]``,
local y ``size[1]``, z goes up from the box bottom. For objects with a front (chair, sofa, bed,
toilet, tv_monitor, cabinets, appliances, desks) the **front is local +x**: a chair's backrest is
at local -x, a bed's headboard at -x, a sofa's back at -x with its arms at the +-y ends, a screen
faces +x. A sofa's long side therefore runs along local y. A house source must give its objects
in this frame: the ProcTHOR loader turns its assets' own front (+z) onto local +x
(:func:`semnav.datasets.procthor.convert.object_box`); the procedural generator builds them so.

Labels: each vertex carries its (semantic id, instance id, room index) triple. Door-hole side faces (jambs, lintel underside) carry
``door_frame``; window-hole side faces (jambs, sill, head) carry ``window``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Literal, TypeVar

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, Point

from semnav.categories import SEMANTIC_ID
from semnav.sim.house import House, HouseObject, Wall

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

VERTEX_DTYPE = np.dtype(
    [("pos", "<f4", (3,)), ("normal", "<f4", (3,)), ("color", "<f4", (3,)), ("pattern", "<i4"), ("label", "<i4", (3,))]
)
"""One vertex: position (m, world), flat face normal, albedo RGB in [0, 1], pattern id and the
(semantic id, instance id, room index) label."""

VERTEX_ATTRIBUTES = ("in_pos", "in_normal", "in_color", "in_pattern", "in_label")
"""Shader attribute names of the :data:`VERTEX_DTYPE` fields, in order."""

DRAW_ORDER = (PATTERN_PLAIN, PATTERN_SCREEN, PATTERN_UNLIT, PATTERN_WALL, PATTERN_WOOD, PATTERN_TILE,
              PATTERN_CHECKER, PATTERN_CARPET)
"""Vertices are grouped by pattern in this order (objects first helps early depth rejection)."""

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


def _pick(palette: Sequence[T], key: int) -> T:
    """A deterministic palette entry for an integer key (instance id, room index)."""
    return palette[((key * 2654435761) & 0xFFFFFFFF) % len(palette)]


def _shade(c: RGB, k: float) -> RGB:
    return (min(c[0] * k, 1.0), min(c[1] * k, 1.0), min(c[2] * k, 1.0))


# ----------------------------------------------------------------------------- parts
@dataclass(frozen=True)
class Part:
    """One primitive of an object, in the object's local frame (metres).

    Local frame: x in [-size[0]/2, size[0]/2], y in [-size[1]/2, size[1]/2], z in [0, size[2]]
    from the box bottom. ``kind`` "box" fills the axis-aligned box [lo, hi]; "prism" is an
    n-sided prism inscribed in it (axis along z, or along x when ``axis == "x"``); "blob" is a
    low-poly ellipsoid inscribed in it.
    """

    kind: Literal["box", "prism", "blob"]
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    color: RGB
    pattern: int = PATTERN_PLAIN
    sides: int = 10
    axis: Literal["z", "x"] = "z"


def _box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, color: RGB, pattern: int = PATTERN_PLAIN) -> Part:
    return Part("box", (x0, y0, z0), (x1, y1, z1), color, pattern)


def _prism(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, color: RGB, sides: int = 10,
           axis: Literal["z", "x"] = "z", pattern: int = PATTERN_PLAIN) -> Part:
    return Part("prism", (x0, y0, z0), (x1, y1, z1), color, pattern, sides, axis)


def _blob(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, color: RGB) -> Part:
    return Part("blob", (x0, y0, z0), (x1, y1, z1), color)


def _legs(hx: float, hy: float, z1: float, side: float, inset: float, color: RGB) -> list[Part]:
    out = []
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            cx = sx * (hx - inset - side / 2)
            cy = sy * (hy - inset - side / 2)
            out.append(_box(cx - side / 2, cx + side / 2, cy - side / 2, cy + side / 2, 0.0, z1, color))
    return out


def _front_panels(hx: float, y0: float, y1: float, z0: float, z1: float, cols: int, rows: int,
                  body: RGB, depth: float = 0.012, margin: float = 0.03) -> list[Part]:
    """Door/drawer panels on the +x face: raised darker panels in a grid with a margin and gaps."""
    out: list[Part] = []
    panel = _shade(body, 0.78)
    handle = _shade(body, 0.45)
    gap = 0.012
    w = (y1 - y0 - 2 * margin - (cols - 1) * gap) / cols
    h = (z1 - z0 - 2 * margin - (rows - 1) * gap) / rows
    if w <= 0.02 or h <= 0.02:
        return out
    for c in range(cols):
        for r in range(rows):
            ya = y0 + margin + c * (w + gap)
            za = z0 + margin + r * (h + gap)
            out.append(_box(hx - depth - 0.004, hx - 0.004, ya, ya + w, za, za + h, panel))
            # a small handle near the top (drawers) or the inner edge (doors), flush with the box face
            if rows > 1 or cols == 1:
                hy0, hy1, hz0, hz1 = ya + 0.35 * w, ya + 0.65 * w, za + 0.75 * h, za + 0.75 * h + 0.015
            else:
                edge = ya + w - 0.04 if c == 0 else ya + 0.025
                hy0, hy1, hz0, hz1 = edge, edge + 0.015, za + 0.4 * h, za + 0.6 * h
            out.append(_box(hx - 0.004, hx, hy0, hy1, hz0, hz1, handle))
    return out


@dataclass(frozen=True)
class _Dims:
    """What a part builder knows of its object: category, palette key and box (metres, local frame).

    ``L``, ``W``, ``H``: size along local x, local y and z; ``hx``, ``hy``: half of ``L`` and ``W``;
    ``key``: the instance id (picks palette entries); ``z_min``: the box bottom above the floor.
    """

    category: str
    key: int
    L: float
    W: float
    H: float
    hx: float
    hy: float
    z_min: float


_CATEGORY_FALLBACK: dict[str, RGB] = {
    "other": (0.62, 0.60, 0.57),
    "wall": (0.85, 0.84, 0.80),
    "floor": (0.60, 0.50, 0.40),
    "ceiling": CEILING,
    "door_frame": DOOR_FRAME,
    "window": WINDOW_FRAME,
}
"""Colour of the plain box drawn for categories without a part builder (others: a neutral grey)."""


# ----------------------------------------------------------------------------- part builders (one per category)
def _chair(d: _Dims) -> list[Part]:
    """Legs, a seat cushion and a back at local -x."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    frame = _pick((WOOD_DARK, WOOD_MID, WOOD_LIGHT), key)
    cushion = _pick(FABRIC, key)
    seat = min(0.47, 0.52 * H)
    thick = min(0.05, 0.12 * seat)
    leg = max(0.03, 0.07 * min(L, W))
    parts = _legs(hx, hy, seat - thick, leg, 0.01, frame)
    parts.append(_box(-hx, hx, -hy, hy, seat - thick, seat, cushion))
    # back posts continue the rear legs; a back panel between them in the upper part
    for sy in (-1.0, 1.0):
        cy = sy * (hy - 0.01 - leg / 2)
        parts.append(_box(-hx + 0.01, -hx + 0.01 + leg, cy - leg / 2, cy + leg / 2, seat, H, frame))
    parts.append(_box(-hx + 0.015, -hx + 0.015 + 0.025, -hy + 0.01 + leg, hy - 0.01 - leg,
                      seat + 0.45 * (H - seat), H - 0.02, frame))
    parts.append(_box(-hx + 0.015, -hx + 0.015 + 0.02, -hy + 0.01 + leg, hy - 0.01 - leg,
                      seat + 0.12 * (H - seat), seat + 0.22 * (H - seat), frame))
    return parts


def _bed(d: _Dims) -> list[Part]:
    """Headboard at local -x, mattress, sheet, a blanket over the foot end and one or two pillows."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    top = min(0.6 * H, 0.62) if H > 0.75 else 0.85 * H
    frame = _pick((WOOD_DARK, WOOD_MID, (0.45, 0.45, 0.48)), key)
    blanket = _pick(BLANKET, key)
    head = max(0.05, 0.04 * L)
    parts = [
        _box(-hx, -hx + head, -hy, hy, 0.0, H, frame),
        _box(-hx + head, hx - 0.02, -hy + 0.02, hy - 0.02, 0.0, 0.45 * top, frame),  # under the blanket's edge
        _box(-hx + head + 0.02, hx - 0.02, -hy + 0.02, hy - 0.02, 0.45 * top, 0.85 * top, WHITE),
        _box(-hx + head + 0.35 * L, hx, -hy, hy, 0.40 * top, top, blanket),
    ]
    px0, px1 = -hx + head + 0.04, -hx + head + 0.04 + min(0.45, 0.22 * L)
    pz1 = min(H, top + 0.12)
    if W > 1.1:
        parts += [_box(px0, px1, -hy + 0.06, -0.03, 0.85 * top, pz1, (0.97, 0.97, 0.95)),
                  _box(px0, px1, 0.03, hy - 0.06, 0.85 * top, pz1, (0.97, 0.97, 0.95))]
    else:
        parts.append(_box(px0, px1, -hy + 0.06, hy - 0.06, 0.85 * top, pz1, (0.97, 0.97, 0.95)))
    return parts


def _sofa(d: _Dims) -> list[Part]:
    """Plinth, a back at local -x, arms at the +-y ends, seat and back cushions."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    fabric = _pick(SOFA_FABRIC, key)
    plinth = 0.10 * H
    seat = 0.48 * H
    back = min(0.25 * L, 0.28)
    arm = min(0.12 * W, 0.22)
    parts = [
        _box(-hx + 0.03, hx - 0.03, -hy + 0.03, hy - 0.03, 0.0, plinth, DARK_GREY),
        _box(-hx, -hx + back, -hy + arm, hy - arm, plinth, H, fabric),
        _box(-hx, hx, -hy, -hy + arm, plinth, 0.72 * H, _shade(fabric, 0.95)),
        _box(-hx, hx, hy - arm, hy, plinth, 0.72 * H, _shade(fabric, 0.95)),
        _box(-hx + back, hx, -hy + arm, hy - arm, plinth, seat, _shade(fabric, 0.9)),
    ]
    span = W - 2 * arm
    n = max(1, round(span / 0.7))
    cw = (span - (n - 1) * 0.02) / n
    for i in range(n):
        y0 = -hy + arm + i * (cw + 0.02)
        parts.append(_box(-hx + back, hx - 0.01, y0, y0 + cw, seat, min(H, seat + 0.08 * H), _shade(fabric, 1.08)))
        parts.append(_box(-hx + back, -hx + back + 0.12, y0 + 0.005, y0 + cw - 0.005, seat, 0.92 * H, _shade(fabric, 1.04)))
    return parts


def _toilet(d: _Dims) -> list[Part]:
    """Tank at local -x, pedestal, bowl and seat."""
    L, W, H, hx, hy = d.L, d.W, d.H, d.hx, d.hy
    tank = min(0.3 * L, 0.22)
    parts = [
        _box(-hx, -hx + tank, -hy + 0.08 * W, hy - 0.08 * W, 0.45 * H, H, PORCELAIN),
        _box(-hx + tank - 0.02, -hx + tank, -hy + 0.2 * W, hy - 0.2 * W, 0.0, 0.45 * H, PORCELAIN),
        _prism(-hx + 0.25 * L, hx - 0.1 * L, -0.3 * W, 0.3 * W, 0.0, 0.32 * H, PORCELAIN),
        _prism(-hx + 0.12 * L, hx, -hy, hy, 0.30 * H, 0.52 * H, PORCELAIN, sides=12),
        _prism(-hx + 0.12 * L, hx, -hy, hy, 0.52 * H, 0.56 * H, (0.88, 0.88, 0.90), sides=12),
    ]
    return parts


def _tv_monitor(d: _Dims) -> list[Part]:
    """A screen facing local +x; standing on the floor and taller than 0.9 m it gets a foot and a post."""
    L, W, H, hx, hy = d.L, d.W, d.H, d.hx, d.hy
    on_floor = d.z_min < 0.05 and H > 0.9
    panel_h = min(H, max(0.25, 0.6 * W)) if on_floor else H
    depth = min(L, 0.06)
    p0 = H - panel_h
    parts: list[Part] = []
    if on_floor:
        parts += [_box(-hx, hx, -min(hy, 0.25), min(hy, 0.25), 0.0, 0.03, DARK_GREY),
                  _box(-0.025, 0.025, -0.04, 0.04, 0.03, p0 + 0.05, DARK_GREY)]
    parts += [_box(-depth / 2, depth / 2 - 0.005, -hy, hy, p0, H, (0.12, 0.12, 0.13)),
              _box(depth / 2 - 0.005, depth / 2, -hy + 0.025, hy - 0.025, p0 + 0.025, H - 0.025, (0.06, 0.08, 0.12), PATTERN_SCREEN)]
    return parts


def _plant(d: _Dims) -> list[Part]:
    """Pot, soil, stem and three foliage blobs."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    r = 0.55 * min(L, W) / 2
    pot_h = 0.3 * H
    pot = _pick(POT, key)
    g = _pick(FOLIAGE, key)
    parts = [
        _prism(-r, r, -r, r, 0.0, pot_h, pot, sides=10),
        _prism(-0.85 * r, 0.85 * r, -0.85 * r, 0.85 * r, pot_h, pot_h + 0.01, (0.25, 0.17, 0.10), sides=10),
        _prism(-0.02, 0.02, -0.02, 0.02, pot_h, 0.6 * H, (0.30, 0.40, 0.18), sides=6),
        _blob(-0.9 * hx, 0.9 * hx, -0.9 * hy, 0.9 * hy, pot_h + 0.25 * (H - pot_h), H, g),
        _blob(-hx, 0.2 * hx, -0.2 * hy, hy, pot_h + 0.1 * (H - pot_h), pot_h + 0.7 * (H - pot_h), _shade(g, 0.85)),
        _blob(-0.1 * hx, hx, -hy, 0.3 * hy, pot_h + 0.15 * (H - pot_h), pot_h + 0.75 * (H - pot_h), _shade(g, 1.12)),
    ]
    return parts


def _counter(d: _Dims) -> list[Part]:
    """Kick plinth, carcass with doors on local +x, worktop."""
    W, H, hx, hy, key = d.W, d.H, d.hx, d.hy, d.key
    top = min(0.04, 0.1 * H)
    parts = [
        _box(-hx, hx - 0.08, -hy, hy, 0.0, 0.1, DARK_GREY),
        _box(-hx, hx - 0.046, -hy, hy, 0.1, H - top, WHITE),
        _box(-hx, hx, -hy, hy, H - top, H, _pick((STONE, (0.25, 0.25, 0.27), WOOD_LIGHT), key)),
    ]
    parts += _front_panels(hx - 0.03, -hy, hy, 0.1, H - top, max(1, round(W / 0.5)), 1, WHITE)
    return parts


def _sink(d: _Dims) -> list[Part]:
    """Vanity / kitchen unit with doors, a basin in the top and a tap at local -x."""
    L, W, H, hx, hy = d.L, d.W, d.H, d.hx, d.hy
    tap = min(0.15, 0.2 * H)
    top = H - tap
    rim = min(0.06, 0.15 * min(L, W))
    parts = [_box(-hx, hx - 0.016, -hy + 0.01, hy - 0.01, 0.0, top - 0.05, WHITE)]
    parts += _front_panels(hx, -hy + 0.01, hy - 0.01, 0.0, top - 0.05, 2 if W > 0.6 else 1, 1, WHITE)
    parts += [
        _box(-hx, hx, -hy, hy, top - 0.05, top - 0.02, STONE),
        _box(-hx + rim, hx - rim, -hy + rim, hy - rim, top - 0.02, top - 0.015, (0.55, 0.60, 0.64)),
        _box(-hx, -hx + rim, -hy, hy, top - 0.02, top, STONE),
        _box(hx - rim, hx, -hy, hy, top - 0.02, top, STONE),
        _box(-hx + rim, hx - rim, -hy, -hy + rim, top - 0.02, top, STONE),
        _box(-hx + rim, hx - rim, hy - rim, hy, top - 0.02, top, STONE),
        _prism(-hx + 0.01, -hx + 0.05, -0.02, 0.02, top, H, STEEL, sides=6),
        _box(-hx + 0.02, -hx + min(0.16, L / 2), -0.012, 0.012, H - 0.03, H, STEEL),
    ]
    return parts


def _refrigerator(d: _Dims) -> list[Part]:
    """Body with a freezer and a fridge door on local +x, handles."""
    H, hx, hy, key = d.H, d.hx, d.hy, d.key
    body = _pick((STEEL, WHITE), key)
    parts = [_box(-hx, hx - 0.02, -hy, hy, 0.0, H, _shade(body, 0.9)),
             _box(hx - 0.02, hx - 0.006, -hy + 0.01, hy - 0.01, 0.66 * H + 0.008, H - 0.01, body),
             _box(hx - 0.02, hx - 0.006, -hy + 0.01, hy - 0.01, 0.01, 0.66 * H - 0.008, body),
             _box(hx - 0.006, hx, hy - 0.07, hy - 0.045, 0.72 * H, 0.9 * H, DARK_GREY),
             _box(hx - 0.006, hx, hy - 0.07, hy - 0.045, 0.4 * H, 0.62 * H, DARK_GREY)]
    return parts


def _stove(d: _Dims) -> list[Part]:
    """Body, black hob with four rings, oven door and control strip on local +x."""
    H, hx, hy = d.H, d.hx, d.hy
    parts = [_box(-hx, hx - 0.012, -hy, hy, 0.0, H - 0.03, WHITE),
             _box(-hx, hx, -hy, hy, H - 0.03, H - 0.01, BLACK),
             _box(hx - 0.012, hx - 0.004, -hy + 0.04, hy - 0.04, 0.10 * H, 0.70 * H, STEEL),
             _box(hx - 0.004, hx, -hy + 0.08, hy - 0.08, 0.16 * H, 0.58 * H, (0.16, 0.16, 0.18)),
             _box(hx - 0.004, hx, -hy + 0.08, hy - 0.08, 0.62 * H, 0.65 * H, DARK_GREY),
             _box(hx - 0.012, hx, -hy + 0.04, hy - 0.04, 0.78 * H, 0.9 * H, DARK_GREY)]
    for sx in (-0.5, 0.5):
        for sy in (-0.5, 0.5):
            cx, cy, rr = sx * hx, sy * hy, 0.3 * min(hx, hy)
            parts.append(_prism(cx - rr, cx + rr, cy - rr, cy + rr, H - 0.01, H, (0.30, 0.30, 0.32), sides=10))
    return parts


def _bathtub(d: _Dims) -> list[Part]:
    """A porcelain tub: floor, four walls and water."""
    L, W, H, hx, hy = d.L, d.W, d.H, d.hx, d.hy
    wall = min(0.08, 0.15 * min(L, W))
    parts = [_box(-hx, hx, -hy, hy, 0.0, 0.3 * H, PORCELAIN),
             _box(-hx, -hx + wall, -hy, hy, 0.3 * H, H, PORCELAIN),
             _box(hx - wall, hx, -hy, hy, 0.3 * H, H, PORCELAIN),
             _box(-hx + wall, hx - wall, -hy, -hy + wall, 0.3 * H, H, PORCELAIN),
             _box(-hx + wall, hx - wall, hy - wall, hy, 0.3 * H, H, PORCELAIN),
             _box(-hx + wall, hx - wall, -hy + wall, hy - wall, 0.3 * H, 0.3 * H + 0.01, (0.80, 0.88, 0.92))]
    return parts


def _washing_machine(d: _Dims) -> list[Part]:
    """Body with a round door on local +x and a control strip."""
    W, H, hx, hy = d.W, d.H, d.hx, d.hy
    dm = 0.7 * min(W, H)
    zc = 0.45 * H
    parts = [_box(-hx, hx - 0.012, -hy, hy, 0.0, H, WHITE),
             _prism(hx - 0.012, hx - 0.004, -dm / 2, dm / 2, zc - dm / 2, zc + dm / 2, STEEL, sides=16, axis="x"),
             _prism(hx - 0.004, hx, -0.38 * dm, 0.38 * dm, zc - 0.38 * dm, zc + 0.38 * dm, (0.15, 0.18, 0.22), sides=16, axis="x"),
             _box(hx - 0.006, hx, -hy + 0.03, hy - 0.03, 0.85 * H, 0.95 * H, (0.80, 0.80, 0.82))]
    return parts


def _lamp(d: _Dims) -> list[Part]:
    """Base, stem and a glowing shade."""
    H, hx, hy = d.H, d.hx, d.hy
    r = min(hx, hy)
    parts = [_prism(-0.6 * r, 0.6 * r, -0.6 * r, 0.6 * r, 0.0, 0.03, DARK_GREY, sides=10),
             _prism(-0.02, 0.02, -0.02, 0.02, 0.03, 0.72 * H, DARK_GREY, sides=6),
             _prism(-r, r, -r, r, 0.7 * H, H, (0.98, 0.90, 0.72), sides=12, pattern=PATTERN_UNLIT)]
    return parts


def _rug(d: _Dims) -> list[Part]:
    """Border and a carpet-patterned field."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    border, field = _pick(RUG, key)
    m = min(0.12, 0.12 * min(L, W))
    parts = [_box(-hx, hx, -hy, hy, 0.0, 0.6 * H, border),
             _box(-hx + m, hx - m, -hy + m, hy - m, 0.0, H, field, PATTERN_CARPET)]
    return parts


def _table(d: _Dims, palette: tuple[RGB, ...], pedestal: bool, lower_shelf: bool) -> list[Part]:
    """A top on four legs; ``pedestal``: a desk's drawer pedestal at +y instead when wider than 0.9 m;
    ``lower_shelf``: a shelf between the legs when taller than 0.25 m."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    wood = _pick(palette, key)
    thick = min(0.05, 0.15 * H)
    leg = max(0.035, 0.05 * min(L, W))
    parts = [_box(-hx, hx, -hy, hy, H - thick, H, wood)]
    if pedestal and W > 0.9:
        ped = min(0.42, 0.35 * W)
        parts += [_box(-hx + 0.02, -hx + 0.02 + leg, -hy + 0.02, -hy + 0.02 + leg, 0.0, H - thick, _shade(wood, 0.8)),
                  _box(hx - 0.02 - leg, hx - 0.02, -hy + 0.02, -hy + 0.02 + leg, 0.0, H - thick, _shade(wood, 0.8)),
                  _box(-hx + 0.02, hx - 0.016, hy - ped, hy - 0.01, 0.0, H - thick, _shade(wood, 0.92))]
        parts += _front_panels(hx, hy - ped, hy - 0.01, 0.0, H - thick, 1, 3, _shade(wood, 0.92))
    else:
        parts += _legs(hx, hy, H - thick, leg, 0.03, _shade(wood, 0.8))
        if lower_shelf and H > 0.25:
            parts.append(_box(-hx + 0.05, hx - 0.05, -hy + 0.05, hy - 0.05, 0.08, 0.11, _shade(wood, 0.9)))
    return parts


def _shelf(d: _Dims, wood: RGB) -> list[Part]:
    """Open shelving facing local +x: sides, top, back, boards about 0.36 m apart with rows of books."""
    W, H, hx, hy, key = d.W, d.H, d.hx, d.hy, d.key
    t = min(0.025, 0.1 * W)
    parts = [
        _box(-hx, hx, -hy, -hy + t, 0.0, H, wood),
        _box(-hx, hx, hy - t, hy, 0.0, H, wood),
        _box(-hx, hx, -hy + t, hy - t, H - t, H, wood),
        _box(-hx, -hx + 0.015, -hy + t, hy - t, 0.0, H - t, _shade(wood, 0.6)),
    ]
    n = max(1, int(H / 0.36))
    pitch = H / n
    for i in range(n):
        z0 = i * pitch
        parts.append(_box(-hx + 0.015, hx, -hy + t, hy - t, z0, z0 + t, wood))
        # a row of books
        y = -hy + t + 0.01
        j = 0
        while True:
            bw = 0.03 + 0.03 * (((key * 31 + i * 7 + j * 13) % 5) / 4)
            if y + bw > hy - t - 0.05 or pitch < 0.15:
                break
            bh = (0.55 + 0.3 * (((key + i * 3 + j * 5) % 4) / 3)) * (pitch - t)
            parts.append(_box(-hx + 0.03, hx - 0.03, y, y + bw, z0 + t, z0 + t + bh, BOOKS[(key + i * 2 + j) % len(BOOKS)]))
            y += bw + 0.004
            j += 1
            if j > 40:
                break
    return parts


def _cabinet(d: _Dims, palette: tuple[RGB, ...], panels: Callable[[float, float], tuple[int, int]]) -> list[Part]:
    """A closed body with a grid of door / drawer panels on local +x.

    Args:
        d: the object's box.
        palette: body colours (one is picked by instance id).
        panels: (width, height) in metres -> (columns, rows) of panels.
    """
    W, H, hx, hy, key = d.W, d.H, d.hx, d.hy, d.key
    body = _pick(palette, key)
    cols, rows = panels(W, H)
    return [_box(-hx, hx - 0.016, -hy, hy, 0.0, H, body)] + _front_panels(hx, -hy, hy, 0.0, H, cols, rows, body)


def _plain_box(d: _Dims) -> list[Part]:
    """The whole box in one colour (categories without a builder)."""
    return [_box(-d.hx, d.hx, -d.hy, d.hy, 0.0, d.H, _CATEGORY_FALLBACK.get(d.category, (0.60, 0.58, 0.56)))]


_PART_BUILDERS: dict[str, Callable[[_Dims], list[Part]]] = {
    "chair": _chair,
    "bed": _bed,
    "sofa": _sofa,
    "table": partial(_table, palette=(WOOD_MID, WOOD_LIGHT, WOOD_DARK), pedestal=False, lower_shelf=False),
    "coffee_table": partial(_table, palette=(WOOD_MID, WOOD_LIGHT, WOOD_DARK), pedestal=False, lower_shelf=True),
    "desk": partial(_table, palette=(WOOD_LIGHT, WHITE, WOOD_DARK), pedestal=True, lower_shelf=False),
    "toilet": _toilet,
    "tv_monitor": _tv_monitor,
    "plant": _plant,
    "shelf": partial(_shelf, wood=CABINET_BODY["shelf"]),
    "bookshelf": partial(_shelf, wood=CABINET_BODY["bookshelf"]),
    "cabinet": partial(_cabinet, palette=(WOOD_MID, WHITE, (0.55, 0.60, 0.62)), panels=lambda W, H: (2 if W > 0.6 else 1, 1)),
    "dresser": partial(_cabinet, palette=(CABINET_BODY["dresser"],), panels=lambda W, H: (2, max(2, min(4, int(H / 0.25))))),
    "nightstand": partial(_cabinet, palette=(CABINET_BODY["nightstand"],), panels=lambda W, H: (1, 2)),
    "wardrobe": partial(_cabinet, palette=(CABINET_BODY["wardrobe"],), panels=lambda W, H: (2, 1)),
    "tv_stand": partial(_cabinet, palette=(CABINET_BODY["tv_stand"],), panels=lambda W, H: (max(2, round(W / 0.5)), 1)),
    "counter": _counter,
    "sink": _sink,
    "refrigerator": _refrigerator,
    "stove": _stove,
    "bathtub": _bathtub,
    "washing_machine": _washing_machine,
    "lamp": _lamp,
    "rug": _rug,
}
"""Category -> the builder of its parts; other categories are one plain box (:data:`_CATEGORY_FALLBACK` colour)."""


def object_parts(obj: HouseObject) -> list[Part]:
    """The primitives that draw one object, in its local frame, clipped to its box.

    Args:
        obj: the object; ``size`` = (length along local x, width along local y, height), front = +x.

    Returns:
        Parts whose boxes lie inside [-L/2, L/2] x [-W/2, W/2] x [0, H] (metres).
    """
    L, W, H = (float(v) for v in obj.size)
    d = _Dims(obj.category, obj.instance_id, L, W, H, L / 2, W / 2, obj.z_min)
    parts = _PART_BUILDERS.get(obj.category, _plain_box)(d)
    return [_clip(p, d.hx, d.hy, H) for p in parts]


def _clip(p: Part, hx: float, hy: float, h: float) -> Part:
    lo = (min(max(p.lo[0], -hx), hx), min(max(p.lo[1], -hy), hy), min(max(p.lo[2], 0.0), h))
    hi = (min(max(p.hi[0], -hx), hx), min(max(p.hi[1], -hy), hy), min(max(p.hi[2], 0.0), h))
    return Part(p.kind, lo, hi, p.color, p.pattern, p.sides, p.axis)


# ----------------------------------------------------------------------------- triangulation
def triangulate_polygon(polygon: Sequence[tuple[float, float]] | NDArray[np.float64]) -> NDArray[np.int64]:
    """Ear-clipping triangulation of a simple polygon (convex or not, no holes).

    Args:
        polygon: (N, 2) vertices in metres, either orientation, not closed.

    Returns:
        (T, 3) int64 vertex indices into ``polygon``; every triangle is counter-clockwise
        (seen from +z). Collinear and repeated vertices are skipped, so T <= N - 2.

    >>> triangulate_polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]).shape
    (4, 3)
    """
    pts = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    n = len(pts)
    if n < 3:
        return np.zeros((0, 3), dtype=np.int64)
    x, y = pts[:, 0], pts[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    idx = list(range(n)) if area2 > 0 else list(range(n - 1, -1, -1))
    scale = max(float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1])), 1e-9)
    eps = 1e-12 * scale * scale
    tris: list[tuple[int, int, int]] = []

    def cross(o: int, a: int, b: int) -> float:
        return float((pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1]) - (pts[a, 1] - pts[o, 1]) * (pts[b, 0] - pts[o, 0]))

    guard = 0
    while len(idx) > 3 and guard < 10 * n * n:
        guard += 1
        m = len(idx)
        clipped = False
        for i in range(m):
            a, b, c = idx[i - 1], idx[i], idx[(i + 1) % m]
            turn = cross(a, b, c)
            if abs(turn) <= eps or np.allclose(pts[a], pts[b]) or np.allclose(pts[b], pts[c]):
                idx.pop(i)  # collinear or repeated: drop without a triangle
                clipped = True
                break
            if turn < 0:
                continue  # reflex
            inside = False
            for j in idx:
                if j in (a, b, c) or np.allclose(pts[j], pts[a]) or np.allclose(pts[j], pts[b]) or np.allclose(pts[j], pts[c]):
                    continue
                if cross(a, b, j) >= -eps and cross(b, c, j) >= -eps and cross(c, a, j) >= -eps:
                    inside = True
                    break
            if inside:
                continue
            tris.append((a, b, c))
            idx.pop(i)
            clipped = True
            break
        if not clipped:  # numerically degenerate remainder: fall back to a fan
            break
    if len(idx) >= 3:
        for k in range(1, len(idx) - 1):
            if cross(idx[0], idx[k], idx[k + 1]) > eps:
                tris.append((idx[0], idx[k], idx[k + 1]))
    return np.array(tris, dtype=np.int64).reshape(-1, 3)


# ----------------------------------------------------------------------------- builder
_CUBE_FACES = (  # (corner bits (4, 3) in a cycle, outward normal); order: -x, +x, -y, +y, -z, +z
    (((0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1)), (-1, 0, 0)),
    (((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)), (1, 0, 0)),
    (((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)), (0, -1, 0)),
    (((0, 1, 0), (1, 1, 0), (1, 1, 1), (0, 1, 1)), (0, 1, 0)),
    (((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)), (0, 0, -1)),
    (((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)), (0, 0, 1)),
)


def _orient_quad(corners: NDArray[np.float64], normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 3) corners in a cycle -> (6, 3) triangle vertices wound CCW around ``normal``."""
    if float(np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), normal)) < 0:
        corners = corners[::-1]
    return corners[[0, 1, 2, 0, 2, 3]]


_CUBE_TRIS = np.stack([_orient_quad(np.array(c, float), np.array(n, float)) for c, n in _CUBE_FACES])  # (6, 6, 3)
_CUBE_NORMALS = np.array([n for _, n in _CUBE_FACES], dtype=np.float64)  # (6, 3)


def _rot_z(yaw: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


Label = tuple[int, int, int]
"""(semantic id, instance id, room index)."""


class MeshBuilder:
    """Accumulates labelled triangles; :meth:`build` packs them into a :class:`HouseMesh`."""

    def __init__(self) -> None:
        self._chunks: list[NDArray[np.void]] = []

    @staticmethod
    def label(semantic: int, instance: int, room: int) -> Label:
        """The (semantic id, instance id, room index) triple stored on vertices."""
        return (int(semantic), int(instance), int(room))

    def add(self, pos: NDArray[np.float64], normal: NDArray[np.float64], color: RGB, pattern: int, label: Label) -> None:
        """Add triangles: ``pos`` (3T, 3) world metres, ``normal`` (3T, 3) or (3,) unit normals."""
        chunk = np.empty(len(pos), dtype=VERTEX_DTYPE)
        chunk["pos"] = pos
        chunk["normal"] = normal
        chunk["color"] = color
        chunk["pattern"] = pattern
        chunk["label"] = label
        self._chunks.append(chunk)

    def add_quad(self, corners: NDArray[np.float64], normal: NDArray[np.float64], color: RGB, pattern: int, label: Label) -> None:
        """Add a planar quad given (4, 3) corners in a cycle and its outward normal (3,)."""
        self.add(_orient_quad(np.asarray(corners, float), np.asarray(normal, float)), normal, color, pattern, label)

    def add_box(self, lo: Sequence[float] | NDArray[np.float64], hi: Sequence[float] | NDArray[np.float64], rot: NDArray[np.float64], origin: NDArray[np.float64],
                color: RGB, pattern: int, label: Label, skip_bottom: bool = False) -> None:
        """Add the box [lo, hi] (local metres) mapped to the world by ``rot @ p + origin``."""
        lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
        if np.any(hi_a - lo_a <= 1e-6):
            return
        faces = [0, 1, 2, 3, 5] if skip_bottom else [0, 1, 2, 3, 4, 5]
        local = lo_a + _CUBE_TRIS[faces] * (hi_a - lo_a)  # (F, 6, 3)
        world = local.reshape(-1, 3) @ rot.T + origin
        normals = np.repeat(_CUBE_NORMALS[faces] @ rot.T, 6, axis=0)
        self.add(world, normals, color, pattern, label)

    def add_convex(self, tris: NDArray[np.float64], center: NDArray[np.float64], rot: NDArray[np.float64],
                   origin: NDArray[np.float64], color: RGB, pattern: int, label: Label) -> None:
        """Add (T, 3, 3) local triangles of a convex solid around ``center``, flat-shaded, outward wound."""
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        norm = np.linalg.norm(n, axis=1)
        keep = norm > 1e-12
        tris, n, norm = tris[keep], n[keep], norm[keep]
        n = n / norm[:, None]
        out = np.einsum("ij,ij->i", n, tris.mean(axis=1) - center) < 0
        tris[out] = tris[out][:, ::-1]
        n[out] = -n[out]
        world = tris.reshape(-1, 3) @ rot.T + origin
        self.add(world, np.repeat(n @ rot.T, 3, axis=0), color, pattern, label)

    def build(self) -> HouseMesh:
        """Pack everything added so far, vertices grouped by pattern in :data:`DRAW_ORDER`."""
        verts = np.concatenate(self._chunks) if self._chunks else np.zeros(0, dtype=VERTEX_DTYPE)
        rank = np.full(max(DRAW_ORDER) + 1, len(DRAW_ORDER), dtype=np.int64)
        rank[list(DRAW_ORDER)] = np.arange(len(DRAW_ORDER))
        order = np.argsort(rank[verts["pattern"]], kind="stable")  # a triangle's 3 vertices stay together
        verts = verts[order]
        ranges = []
        for pat in DRAW_ORDER:
            idx = np.flatnonzero(verts["pattern"] == pat)
            if len(idx):
                ranges.append((pat, int(idx[0]), len(idx)))
        return HouseMesh(verts, tuple(ranges))


def _prism_tris(lo: NDArray[np.float64], hi: NDArray[np.float64], sides: int, axis: str) -> NDArray[np.float64]:
    """(T, 3, 3) triangles of an n-gon prism inscribed in the box [lo, hi]."""
    ang = (np.arange(sides) + 0.5) * (2 * math.pi / sides)
    u, v = np.cos(ang), np.sin(ang)
    if axis == "z":
        c = (lo + hi) / 2
        r = (hi - lo) / 2
        ring = np.stack([c[0] + r[0] * u, c[1] + r[1] * v], axis=1)
        bot = np.column_stack([ring, np.full(sides, lo[2])])
        top = np.column_stack([ring, np.full(sides, hi[2])])
    else:
        c = (lo + hi) / 2
        r = (hi - lo) / 2
        ring = np.stack([c[1] + r[1] * u, c[2] + r[2] * v], axis=1)
        bot = np.column_stack([np.full(sides, lo[0]), ring])
        top = np.column_stack([np.full(sides, hi[0]), ring])
    nxt = np.roll(np.arange(sides), -1)
    side1 = np.stack([bot, bot[nxt], top[nxt]], axis=1)
    side2 = np.stack([bot, top[nxt], top], axis=1)
    cb, ct = bot.mean(axis=0), top.mean(axis=0)
    cap_b = np.stack([np.broadcast_to(cb, bot.shape), bot[nxt], bot], axis=1)
    cap_t = np.stack([np.broadcast_to(ct, top.shape), top, top[nxt]], axis=1)
    return np.concatenate([side1, side2, cap_b, cap_t]).astype(np.float64)


def _blob_tris(lo: NDArray[np.float64], hi: NDArray[np.float64], seg: int = 9, rings: int = 6) -> NDArray[np.float64]:
    """(T, 3, 3) triangles of a low-poly ellipsoid inscribed in the box [lo, hi]."""
    c = (lo + hi) / 2
    r = (hi - lo) / 2
    th = np.linspace(0.0, math.pi, rings + 1)
    ph = np.arange(seg) * (2 * math.pi / seg)
    st, ct = np.sin(th)[:, None], np.cos(th)[:, None]
    grid = np.stack([st * np.cos(ph), st * np.sin(ph), np.broadcast_to(ct, (rings + 1, seg))], axis=-1) * r + c
    nxt = np.roll(np.arange(seg), -1)
    tris = []
    for i in range(rings):
        a, b = grid[i], grid[i + 1]
        if i > 0:
            tris.append(np.stack([a, b, a[nxt]], axis=1))
        if i < rings - 1:
            tris.append(np.stack([a[nxt], b, b[nxt]], axis=1))
    return np.concatenate(tris)


def add_object(builder: MeshBuilder, obj: HouseObject, room_index: int) -> None:
    """Add one object's parts to ``builder`` with its category, instance and room labels."""
    label = builder.label(SEMANTIC_ID[obj.category], obj.instance_id, room_index)
    rot = _rot_z(obj.yaw)
    origin = np.array([obj.center[0], obj.center[1], obj.z_min], dtype=np.float64)
    on_floor = obj.z_min <= 1e-3
    for p in object_parts(obj):
        lo, hi = np.array(p.lo, float), np.array(p.hi, float)
        if np.any(hi - lo <= 1e-6):
            continue
        if p.kind == "box":
            builder.add_box(lo, hi, rot, origin, p.color, p.pattern, label, skip_bottom=on_floor and lo[2] <= 1e-6)
        elif p.kind == "prism":
            builder.add_convex(_prism_tris(lo, hi, p.sides, p.axis), (lo + hi) / 2, rot, origin, p.color, p.pattern, label)
        else:
            builder.add_convex(_blob_tris(lo, hi), (lo + hi) / 2, rot, origin, p.color, p.pattern, label)


# ----------------------------------------------------------------------------- house
@dataclass(frozen=True, eq=False)
class HouseMesh:
    """A house's static geometry, ready for one VBO.

    Attributes:
        vertices: (3T,) structured array of :data:`VERTEX_DTYPE`, world frame, metres.
        pattern_ranges: (pattern id, first vertex, vertex count) per pattern present, in draw order.
    """

    vertices: NDArray[np.void]
    pattern_ranges: tuple[tuple[int, int, int], ...] = ()

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return len(self.vertices) // 3


class _RoomIndex:
    """Point -> room index queries with a nearest-room fallback."""

    def __init__(self, house: House) -> None:
        shapes = house.room_shapes()
        self.shapes = [shapes[r.id] for r in house.rooms]
        self.by_id = {r.id: i for i, r in enumerate(house.rooms)}
        self.types = [r.room_type for r in house.rooms]

    def at(self, x: float, y: float) -> int:
        p = Point(x, y)
        for i, s in enumerate(self.shapes):
            if s.covers(p):
                return i
        return -1

    def nearest(self, x: float, y: float) -> int:
        p = Point(x, y)
        d = [s.distance(p) for s in self.shapes]
        return int(np.argmin(d)) if d else -1


def _ceiling_heights(house: House) -> list[float]:
    default = max((w.height for w in house.walls), default=2.5)
    out = []
    for r in house.rooms:
        hs = [w.height for w in house.walls if r.id in w.rooms]
        out.append(max(hs) if hs else default)
    return out


def _opening_kind(wall: Wall, s: float, z: float) -> str | None:
    for o in wall.openings:
        if o.start < s < o.end and o.bottom < z < o.top:
            return o.kind
    return None


def _side_intervals(rooms: _RoomIndex, wall: Wall, s0: float, s1: float, offset: float) -> list[tuple[float, float, int]]:
    """Split [s0, s1] along a line parallel to the wall at ``offset`` (left positive) by room."""
    start = np.asarray(wall.start, float)
    u = wall.direction
    v = np.array([-u[1], u[0]])
    a, b = start + u * s0 + v * offset, start + u * s1 + v * offset
    line = LineString([a, b])
    cuts = {s0, s1}
    for shp in rooms.shapes:
        if not line.intersects(shp.boundary):
            continue
        inter = line.intersection(shp.boundary)
        geoms = getattr(inter, "geoms", [inter])
        for g in geoms:
            for q in np.asarray(g.coords).reshape(-1, 2):
                s = float(np.dot(q - start, u))
                if s0 + 1e-4 < s < s1 - 1e-4:
                    cuts.add(s)
    ss = sorted(cuts)
    out: list[tuple[float, float, int]] = []
    for sa, sb in zip(ss[:-1], ss[1:]):
        if sb - sa < 1e-5:
            continue
        mid = start + u * ((sa + sb) / 2) + v * offset
        ri = rooms.at(float(mid[0]), float(mid[1]))
        if out and out[-1][2] == ri:
            out[-1] = (out[-1][0], sb, ri)
        else:
            out.append((sa, sb, ri))
    return out


def _add_wall(builder: MeshBuilder, rooms: _RoomIndex, wall: Wall) -> None:
    sem_wall, sem_door, sem_window = SEMANTIC_ID["wall"], SEMANTIC_ID["door_frame"], SEMANTIC_ID["window"]
    start = np.asarray(wall.start, float)
    u = wall.direction
    v = np.array([-u[1], u[0]])
    t = wall.thickness / 2
    eps = 1e-3
    u3, v3, z3 = np.array([u[0], u[1], 0.0]), np.array([v[0], v[1], 0.0]), np.array([0.0, 0.0, 1.0])
    o3 = np.array([start[0], start[1], 0.0])

    def P(s: float, w: float, z: float) -> NDArray[np.float64]:
        return o3 + u3 * s + v3 * w + z3 * z

    def xy(s: float, w: float) -> tuple[float, float]:
        p = start + u * s + v * w
        return float(p[0]), float(p[1])

    def trim(kind: str | None, s: float, w: float) -> tuple[Label, RGB, int]:
        """Label, colour and pattern of an end/top/bottom face (opening side face or bare wall)."""
        room = rooms.nearest(*xy(s, w))
        if kind == "door":
            return builder.label(sem_door, 0, room), DOOR_FRAME, PATTERN_PLAIN
        if kind == "window":
            return builder.label(sem_window, 0, room), WINDOW_FRAME, PATTERN_PLAIN
        return builder.label(sem_wall, 0, room), EXTERIOR_WALL if room < 0 else WALL_PAINT[rooms.types[room]], PATTERN_PLAIN

    for s0, s1, z0, z1 in wall.solid_pieces():
        # long faces, split by the room each part faces
        for side in (1.0, -1.0):
            for sa, sb, ri in _side_intervals(rooms, wall, s0, s1, side * (t + 0.05)):
                if ri >= 0:
                    color, pattern, room = WALL_PAINT[rooms.types[ri]], PATTERN_WALL, ri
                else:
                    color, pattern = EXTERIOR_WALL, PATTERN_PLAIN
                    room = rooms.nearest(*xy((sa + sb) / 2, side * (t + 0.05)))
                corners = np.array([P(sa, side * t, z0), P(sb, side * t, z0), P(sb, side * t, z1), P(sa, side * t, z1)])
                builder.add_quad(corners, v3 * side, color, pattern, builder.label(sem_wall, 0, room))
        sc = (s0 + s1) / 2
        # end faces, split at the heights where an opening next to them starts or stops
        for s, sign in ((s0, -1.0), (s1, 1.0)):
            cuts = sorted({z0, z1} | {z for o in wall.openings for z in (o.bottom, o.top) if z0 < z < z1})
            for za, zb in zip(cuts[:-1], cuts[1:]):
                lab, color, pattern = trim(_opening_kind(wall, s + sign * eps, (za + zb) / 2), s, 0.0)
                corners = np.array([P(s, -t, za), P(s, t, za), P(s, t, zb), P(s, -t, zb)])
                builder.add_quad(corners, u3 * sign, color, pattern, lab)
        # top and bottom faces
        for z, sign in ((z1, 1.0), (z0, -1.0)):
            if sign < 0 and z <= 1e-6:
                continue  # stands on the floor: never visible
            lab, color, pattern = trim(_opening_kind(wall, sc, z + sign * eps), sc, 0.0)
            corners = np.array([P(s0, -t, z), P(s1, -t, z), P(s1, t, z), P(s0, t, z)])
            builder.add_quad(corners, z3 * sign, color, pattern, lab)


def build_house_mesh(house: House, ceiling: bool = True) -> HouseMesh:
    """Triangulate a whole house: floors, ceilings (optional), walls and objects.

    Args:
        house: a validated house (world frame, metres).
        ceiling: whether to add a ceiling over every room at its wall height.

    Returns:
        The packed :class:`HouseMesh`.
    """
    b = MeshBuilder()
    rooms = _RoomIndex(house)
    heights = _ceiling_heights(house)
    sem_floor, sem_ceiling = SEMANTIC_ID["floor"], SEMANTIC_ID["ceiling"]
    for i, room in enumerate(house.rooms):
        poly = np.asarray(room.polygon, dtype=np.float64)
        tris = triangulate_polygon(poly)
        if len(tris) == 0:
            continue
        color, pattern = FLOOR_STYLE[room.room_type][i % len(FLOOR_STYLE[room.room_type])]
        flat = poly[tris.reshape(-1)]
        pos = np.column_stack([flat, np.zeros(len(flat))])
        b.add(pos, np.array([0.0, 0.0, 1.0]), color, pattern, b.label(sem_floor, 0, i))
        if ceiling:
            top = pos.reshape(-1, 3, 3)[:, ::-1].reshape(-1, 3).copy()
            top[:, 2] = heights[i]
            b.add(top, np.array([0.0, 0.0, -1.0]), CEILING, PATTERN_PLAIN, b.label(sem_ceiling, 0, i))
    for w in house.walls:
        _add_wall(b, rooms, w)
    for obj in house.objects:
        ri = rooms.by_id.get(obj.room_id, -1) if obj.room_id is not None else -1
        if ri < 0:
            ri = rooms.at(obj.center[0], obj.center[1])
        if ri < 0:
            ri = rooms.nearest(obj.center[0], obj.center[1])
        add_object(b, obj, ri)
    return b.build()
