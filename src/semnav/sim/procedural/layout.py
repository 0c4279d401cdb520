"""Room layout of a procedural house: room types, the hallway-spine floor plan and its boundary segments.

The plan is built on the :data:`~semnav.sim.procedural.geometry.UNIT` (5 cm) integer lattice in the
canonical frame (it is turned into the world frame only at the end):

* 3 rooms: a living room beside a column holding a bedroom and a bathroom; no hallway.
* 4 or more rooms: a hallway spine 1.2-1.6 m wide with a strip of rooms on each side (on one side,
  along the outside wall, when only one room besides bathrooms lines it). Usually a
  living room closes one end of the spine over the full house depth, and with five or more other
  rooms an end room may close the other end too.
* Room types: always a living room, a bedroom and a bathroom; a kitchen from 4 non-hallway rooms on;
  more rooms add bedrooms (most likely), offices, a dining room and bathrooms (one more per two
  bedrooms beyond the first). Room sides are at least ``min_room_side`` (2.4 m); a side of rooms is
  stretched to the hallway's length through its rooms other than bathrooms, so bathrooms stay small.

The boundaries between rooms (and between rooms and the outside) are cut into :class:`Seg` segments,
one per maximal stretch with the same room on each side; walls, doors and windows live on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from semnav._compat import strict_zip
from semnav.errors import ConfigError
from semnav.sim.procedural.config import ProceduralConfig
from semnav.sim.procedural.geometry import UNIT, IRect, units

# Room extents (metres, between wall centre lines) along a strip, by type.
_ROOM_WIDTH: dict[str, tuple[float, float]] = {
    "bedroom": (3.0, 4.4),
    "bathroom": (2.4, 3.0),
    "kitchen": (2.8, 4.0),
    "dining_room": (3.2, 4.4),
    "office": (2.6, 3.4),
    "living_room": (4.2, 5.6),
}
_STRIP_DEPTH = (3.2, 4.4)
_END_LIVING_WIDTH = (3.8, 6.0)

Plan = list[tuple[str, IRect]]
"""Room type and lattice rectangle of every room; a room's index in the list is its number."""


def _room_program(rng: np.random.Generator, n: int) -> list[str]:
    """Room types of the non-hallway rooms for a house of ``n`` rooms (hallway included when n >= 4)."""
    m = n - (1 if n >= 4 else 0)
    types = ["living_room", "bedroom", "bathroom", "kitchen"][: min(m, 4)]
    while len(types) < m:
        beds = types.count("bedroom")
        options: list[tuple[str, float]] = [("bedroom", 3.0)]
        if types.count("office") < 2:
            options.append(("office", 1.2))
        if "dining_room" not in types:
            options.append(("dining_room", 1.2))
        if types.count("bathroom") < 1 + (beds - 1) // 2:
            options.append(("bathroom", 1.0))
        w = np.array([o[1] for o in options])
        types.append(options[int(rng.choice(len(options), p=w / w.sum()))][0])
    return types


def _u(rng: np.random.Generator, lo: float, hi: float) -> int:
    """A uniform draw in [lo, hi] metres, in lattice units."""
    return units(float(rng.uniform(lo, hi)))


def _plan_three(rng: np.random.Generator, types: list[str], cfg: ProceduralConfig) -> Plan:
    a = _u(rng, *_END_LIVING_WIDTH)
    w = _u(rng, max(2.8, cfg.min_room_side), 4.0)
    stack = [t for t in types if t != "living_room"]
    if rng.random() < 0.5:
        stack.reverse()
    depths = [_u(rng, max(cfg.min_room_side, 2.4), 3.0) if t == "bathroom" else _u(rng, max(3.0, cfg.min_room_side), 4.4) for t in stack]
    d_total = sum(depths)
    out: Plan = [("living_room", (0, 0, a, d_total))]
    y = 0
    for t, d in zip(stack, depths):
        out.append((t, (a, y, a + w, y + d)))
        y += d
    return out


def _stretch(widths: list[int], types: list[str], target: int) -> list[int]:
    """Grow ``widths`` (lattice units) to sum to ``target``, bathrooms last."""
    extra = target - sum(widths)
    if extra <= 0:
        return widths
    idx = [i for i, t in enumerate(types) if t != "bathroom"] or list(range(len(types)))
    total = sum(widths[i] for i in idx)
    out = list(widths)
    given = 0
    for i in idx:
        g = extra * widths[i] // total
        out[i] += g
        given += g
    out[idx[0]] += extra - given
    return out


def _plan_hall(rng: np.random.Generator, types: list[str], cfg: ProceduralConfig) -> Plan:
    strip = list(types)
    end_a = bool(rng.random() < 0.75)
    if end_a:
        strip.remove("living_room")
    end_b: str | None = None
    cands = [t for t in ("kitchen", "dining_room", "office", "bedroom") if t in strip]
    if len(strip) >= 4 and cands and rng.random() < 0.35:
        end_b = cands[int(rng.integers(len(cands)))]
        strip.remove(end_b)
    order = [strip[int(i)] for i in rng.permutation(len(strip))]
    # Rooms other than bathrooms go first, to the shorter side, so that no side holds only bathrooms
    # (a side is stretched to the hallway's length through its other rooms); with a single such room
    # every room goes on one side and the hallway runs along the outside wall.
    order = [t for t in order if t != "bathroom"] + [t for t in order if t == "bathroom"]
    one_sided = sum(t != "bathroom" for t in order) == 1
    sides: list[list[tuple[str, int]]] = [[], []]  # bottom, top
    for t in order:
        lo, hi = _ROOM_WIDTH[t]
        w = _u(rng, max(lo, cfg.min_room_side), max(hi, cfg.min_room_side))
        tot = [sum(x[1] for x in s) for s in sides]
        sides[0 if one_sided or tot[0] <= tot[1] else 1].append((t, w))
    if not sides[1] and rng.random() < 0.5:
        sides.reverse()
    depth = [_u(rng, *_STRIP_DEPTH) if s else 0 for s in sides]
    hw = _u(rng, *cfg.hallway_width)
    length = max(sum(x[1] for x in s) for s in sides)
    a = _u(rng, *_END_LIVING_WIDTH) if end_a else 0
    b = _u(rng, *_ROOM_WIDTH[end_b]) if end_b else 0
    d_total = depth[0] + hw + depth[1]
    out: Plan = []
    if end_a:
        out.append(("living_room", (0, 0, a, d_total)))
    out.append(("hallway", (a, depth[0], a + length, depth[0] + hw)))
    for k, s in enumerate(sides):
        if not s:
            continue
        ws = _stretch([x[1] for x in s], [x[0] for x in s], length)
        y0, y1 = (0, depth[0]) if k == 0 else (depth[0] + hw, d_total)
        x = a
        for (t, _), w in strict_zip(s, ws):
            out.append((t, (x, y0, x + w, y1)))
            x += w
    if end_b:
        out.append((end_b, (a + length, 0, a + length + b, d_total)))
    return out


def plan_rooms(rng: np.random.Generator, cfg: ProceduralConfig) -> Plan:
    """Room types and lattice rectangles with a total area in the configured range.

    Raises:
        ConfigError: no plan within the area range in ``cfg.max_layout_attempts`` draws.
    """
    for attempt in range(cfg.max_layout_attempts):
        if attempt % 20 == 0:
            n = int(rng.integers(cfg.min_rooms, cfg.max_rooms + 1))
            types = _room_program(rng, n)
        plan = _plan_three(rng, types, cfg) if n == 3 else _plan_hall(rng, types, cfg)
        area = sum((r[2] - r[0]) * (r[3] - r[1]) for _, r in plan) * UNIT * UNIT
        if cfg.min_area <= area <= cfg.max_area:
            return plan
    raise ConfigError(
        f"ProceduralConfig: no floor plan of {cfg.min_rooms}-{cfg.max_rooms} rooms within "
        f"{cfg.min_area}-{cfg.max_area} m^2 in {cfg.max_layout_attempts} attempts; widen the area range"
    )


OpeningSpec = tuple[Literal["door", "window"], str, float, float, float, float, tuple[str, ...]]
"""(kind, id, start, end, bottom, top, rooms) of an opening on a :class:`Seg`: start and end in metres
along the segment's line (canonical frame, not yet relative to the wall start), bottom and top in
metres above the floor, the ids of the rooms a door joins (empty for windows)."""


@dataclass
class Seg:
    """A maximal boundary segment with the same rooms on both sides (lattice units).

    ``axis`` "v": the line x = c for y in [a, b], ``lo`` the room at x < c, ``hi`` at x > c.
    ``axis`` "h": the line y = c for x in [a, b], ``lo`` the room at y < c, ``hi`` at y > c.
    ``ext_a`` / ``ext_b``: whether no collinear segment continues the line at ``a`` / ``b`` (the
    wall is then extended there by half its thickness).
    """

    axis: str
    c: int
    a: int
    b: int
    lo: int | None
    hi: int | None
    ext_a: bool = False
    ext_b: bool = False
    openings: list[OpeningSpec] = field(default_factory=list)


def segments(rects: list[IRect]) -> list[Seg]:
    """All boundary segments of the lattice rectangles ``rects`` (vertical lines first, then horizontal)."""
    segs: list[Seg] = []
    for axis in ("v", "h"):
        edges: dict[int, list[tuple[int, int, int, str]]] = {}
        for i, (x0, y0, x1, y1) in enumerate(rects):
            if axis == "v":
                edges.setdefault(x0, []).append((y0, y1, i, "hi"))
                edges.setdefault(x1, []).append((y0, y1, i, "lo"))
            else:
                edges.setdefault(y0, []).append((x0, x1, i, "hi"))
                edges.setdefault(y1, []).append((x0, x1, i, "lo"))
        for c in sorted(edges):
            es = edges[c]
            bps = sorted({v for e in es for v in e[:2]})
            line: list[Seg] = []
            for a, b in zip(bps[:-1], bps[1:]):
                lo = next((e[2] for e in es if e[3] == "lo" and e[0] <= a and e[1] >= b), None)
                hi = next((e[2] for e in es if e[3] == "hi" and e[0] <= a and e[1] >= b), None)
                if lo is None and hi is None:
                    continue
                if line and line[-1].b == a and (line[-1].lo, line[-1].hi) == (lo, hi):
                    line[-1].b = b
                else:
                    line.append(Seg(axis, c, a, b, lo, hi))
            ends_a = [s.a for s in line]
            ends_b = [s.b for s in line]
            for s in line:
                s.ext_a = s.a not in ends_b
                s.ext_b = s.b not in ends_a
            segs += line
    return segs


def side_of(seg: Seg, room: int) -> str:
    """Which side (``"S"``, ``"E"``, ``"N"``, ``"W"``) of room number ``room`` the segment bounds."""
    if seg.axis == "v":
        return "E" if seg.lo == room else "W"
    return "N" if seg.lo == room else "S"
