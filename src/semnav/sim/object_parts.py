"""The primitives that draw each object category (boxes, prisms, blobs), in the object's local frame.

Object local frame (see :class:`~semnav.sim.house.HouseObject`): local x has length ``size[0]``,
local y ``size[1]``, z goes up from the box bottom. For objects with a front (chair, sofa, bed,
toilet, tv_monitor, cabinets, appliances, desks) the **front is local +x**: a chair's backrest is
at local -x, a bed's headboard at -x, a sofa's back at -x with its arms at the +-y ends, a screen
faces +x. A sofa's long side therefore runs along local y. A house source must give its objects
in this frame: the ProcTHOR loader turns its assets' own front (+z) onto local +x
(:func:`semnav.datasets.procthor.convert.object_box`); the procedural generator builds them so.

:func:`object_parts` is what both the renderer's mesh (:func:`semnav.sim.meshes.add_object`) and
the view-point test (:mod:`semnav.sim.visibility`) draw.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Literal

from semnav.sim.house import HouseObject
from semnav.sim.mesh_style import (
    BLACK,
    BLANKET,
    BOOKS,
    CABINET_BODY,
    CEILING,
    DARK_GREY,
    DOOR_FRAME,
    FABRIC,
    FOLIAGE,
    PATTERN_CARPET,
    PATTERN_PLAIN,
    PATTERN_SCREEN,
    PATTERN_UNLIT,
    PORCELAIN,
    POT,
    RGB,
    RUG,
    SOFA_FABRIC,
    STEEL,
    STONE,
    WHITE,
    WINDOW_FRAME,
    WOOD_DARK,
    WOOD_LIGHT,
    WOOD_MID,
    pick,
    shade,
)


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
    panel = shade(body, 0.78)
    handle = shade(body, 0.45)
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
    frame = pick((WOOD_DARK, WOOD_MID, WOOD_LIGHT), key)
    cushion = pick(FABRIC, key)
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
    frame = pick((WOOD_DARK, WOOD_MID, (0.45, 0.45, 0.48)), key)
    blanket = pick(BLANKET, key)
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
    fabric = pick(SOFA_FABRIC, key)
    plinth = 0.10 * H
    seat = 0.48 * H
    back = min(0.25 * L, 0.28)
    arm = min(0.12 * W, 0.22)
    parts = [
        _box(-hx + 0.03, hx - 0.03, -hy + 0.03, hy - 0.03, 0.0, plinth, DARK_GREY),
        _box(-hx, -hx + back, -hy + arm, hy - arm, plinth, H, fabric),
        _box(-hx, hx, -hy, -hy + arm, plinth, 0.72 * H, shade(fabric, 0.95)),
        _box(-hx, hx, hy - arm, hy, plinth, 0.72 * H, shade(fabric, 0.95)),
        _box(-hx + back, hx, -hy + arm, hy - arm, plinth, seat, shade(fabric, 0.9)),
    ]
    span = W - 2 * arm
    n = max(1, round(span / 0.7))
    cw = (span - (n - 1) * 0.02) / n
    for i in range(n):
        y0 = -hy + arm + i * (cw + 0.02)
        parts.append(_box(-hx + back, hx - 0.01, y0, y0 + cw, seat, min(H, seat + 0.08 * H), shade(fabric, 1.08)))
        parts.append(_box(-hx + back, -hx + back + 0.12, y0 + 0.005, y0 + cw - 0.005, seat, 0.92 * H, shade(fabric, 1.04)))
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
    pot = pick(POT, key)
    g = pick(FOLIAGE, key)
    parts = [
        _prism(-r, r, -r, r, 0.0, pot_h, pot, sides=10),
        _prism(-0.85 * r, 0.85 * r, -0.85 * r, 0.85 * r, pot_h, pot_h + 0.01, (0.25, 0.17, 0.10), sides=10),
        _prism(-0.02, 0.02, -0.02, 0.02, pot_h, 0.6 * H, (0.30, 0.40, 0.18), sides=6),
        _blob(-0.9 * hx, 0.9 * hx, -0.9 * hy, 0.9 * hy, pot_h + 0.25 * (H - pot_h), H, g),
        _blob(-hx, 0.2 * hx, -0.2 * hy, hy, pot_h + 0.1 * (H - pot_h), pot_h + 0.7 * (H - pot_h), shade(g, 0.85)),
        _blob(-0.1 * hx, hx, -hy, 0.3 * hy, pot_h + 0.15 * (H - pot_h), pot_h + 0.75 * (H - pot_h), shade(g, 1.12)),
    ]
    return parts


def _counter(d: _Dims) -> list[Part]:
    """Kick plinth, carcass with doors on local +x, worktop."""
    W, H, hx, hy, key = d.W, d.H, d.hx, d.hy, d.key
    top = min(0.04, 0.1 * H)
    parts = [
        _box(-hx, hx - 0.08, -hy, hy, 0.0, 0.1, DARK_GREY),
        _box(-hx, hx - 0.046, -hy, hy, 0.1, H - top, WHITE),
        _box(-hx, hx, -hy, hy, H - top, H, pick((STONE, (0.25, 0.25, 0.27), WOOD_LIGHT), key)),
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
    body = pick((STEEL, WHITE), key)
    parts = [_box(-hx, hx - 0.02, -hy, hy, 0.0, H, shade(body, 0.9)),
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
    border, field = pick(RUG, key)
    m = min(0.12, 0.12 * min(L, W))
    parts = [_box(-hx, hx, -hy, hy, 0.0, 0.6 * H, border),
             _box(-hx + m, hx - m, -hy + m, hy - m, 0.0, H, field, PATTERN_CARPET)]
    return parts


def _table(d: _Dims, palette: tuple[RGB, ...], pedestal: bool, lower_shelf: bool) -> list[Part]:
    """A top on four legs; ``pedestal``: a desk's drawer pedestal at +y instead when wider than 0.9 m;
    ``lower_shelf``: a shelf between the legs when taller than 0.25 m."""
    L, W, H, hx, hy, key = d.L, d.W, d.H, d.hx, d.hy, d.key
    wood = pick(palette, key)
    thick = min(0.05, 0.15 * H)
    leg = max(0.035, 0.05 * min(L, W))
    parts = [_box(-hx, hx, -hy, hy, H - thick, H, wood)]
    if pedestal and W > 0.9:
        ped = min(0.42, 0.35 * W)
        parts += [_box(-hx + 0.02, -hx + 0.02 + leg, -hy + 0.02, -hy + 0.02 + leg, 0.0, H - thick, shade(wood, 0.8)),
                  _box(hx - 0.02 - leg, hx - 0.02, -hy + 0.02, -hy + 0.02 + leg, 0.0, H - thick, shade(wood, 0.8)),
                  _box(-hx + 0.02, hx - 0.016, hy - ped, hy - 0.01, 0.0, H - thick, shade(wood, 0.92))]
        parts += _front_panels(hx, hy - ped, hy - 0.01, 0.0, H - thick, 1, 3, shade(wood, 0.92))
    else:
        parts += _legs(hx, hy, H - thick, leg, 0.03, shade(wood, 0.8))
        if lower_shelf and H > 0.25:
            parts.append(_box(-hx + 0.05, hx - 0.05, -hy + 0.05, hy - 0.05, 0.08, 0.11, shade(wood, 0.9)))
    return parts


def _shelf(d: _Dims, wood: RGB) -> list[Part]:
    """Open shelving facing local +x: sides, top, back, boards about 0.36 m apart with rows of books."""
    W, H, hx, hy, key = d.W, d.H, d.hx, d.hy, d.key
    t = min(0.025, 0.1 * W)
    parts = [
        _box(-hx, hx, -hy, -hy + t, 0.0, H, wood),
        _box(-hx, hx, hy - t, hy, 0.0, H, wood),
        _box(-hx, hx, -hy + t, hy - t, H - t, H, wood),
        _box(-hx, -hx + 0.015, -hy + t, hy - t, 0.0, H - t, shade(wood, 0.6)),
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
    body = pick(palette, key)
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


