"""Assembly of a procedural house: layout, openings and furniture, then the turn into the world frame.

The plan is built in the canonical frame (:mod:`semnav.sim.procedural.geometry`), then rotated by a
multiple of 90 degrees, possibly mirrored, and translated so that the floor plan's south-west corner
is the world origin.

Walls: one :class:`~semnav.sim.house.Wall` per boundary segment
(:class:`~semnav.sim.procedural.layout.Seg`), centred on the boundary, ``wall_thickness`` thick;
exterior walls bound one room. A wall end that no collinear wall continues is extended by half the
thickness, so wall boxes overlap at corners and leave no gap.

Objects: ``size = (length, width, height)`` along the box's local x, local y and z; local +x is the
object's FRONT and ``yaw`` turns it from world +x. Objects against a wall have their back to it;
chairs at tables and desks face the table or desk. Floor objects have ``z = height / 2``; stacked
objects (a tv on its stand, a lamp on a nightstand, a monitor on a desk, a small plant on a shelf)
stand on the top of the object below and lie inside its footprint. Instance ids count from 1 in
room order, then placement order.
"""

from __future__ import annotations

import math

import numpy as np

from semnav.sim.house import House, HouseObject, Opening, Room, Wall
from semnav.sim.procedural.config import ProceduralConfig
from semnav.sim.procedural.furnishing import furnish, room_contexts
from semnav.sim.procedural.geometry import UNIT
from semnav.sim.procedural.layout import plan_rooms, segments
from semnav.sim.procedural.openings import place_doors, place_windows


class _Transform:
    """A rotation by ``k`` quarter turns after an optional mirror x -> -x, then a translation."""

    def __init__(self, k: int, mirror: bool, extent: tuple[float, float]) -> None:
        self.k, self.mirror = k, mirror
        corners = [self._lin(x, y) for x in (0.0, extent[0]) for y in (0.0, extent[1])]
        self.dx = -min(c[0] for c in corners)
        self.dy = -min(c[1] for c in corners)

    def _lin(self, x: float, y: float) -> tuple[float, float]:
        if self.mirror:
            x = -x
        for _ in range(self.k):
            x, y = -y, x
        return x, y

    def point(self, x: float, y: float) -> tuple[float, float]:
        u, v = self._lin(x, y)
        return round(u + self.dx, 6) + 0.0, round(v + self.dy, 6) + 0.0

    def yaw(self, yaw: float) -> float:
        u, v = self._lin(round(math.cos(yaw)), round(math.sin(yaw)))
        return math.atan2(v, u)


def generate_house(seed: int, config: ProceduralConfig = ProceduralConfig()) -> House:
    """Generate the procedural house for ``seed``.

    Args:
        seed: any integer; the house id is ``f"proc-{seed}"``.
        config: generator parameters.

    Returns:
        A validated :class:`House` in the world frame (metres; floor plan in x-y, origin at the
        south-west corner of the floor plan), ``source="procedural"``.

    Raises:
        ConfigError: the configuration admits no floor plan in its area range.
    """
    cfg = config
    rng = np.random.Generator(np.random.PCG64(seed))
    plan = plan_rooms(rng, cfg)
    rects = [p[1] for p in plan]
    segs = segments(rects)
    place_doors(rng, plan, segs, cfg)
    place_windows(rng, plan, segs, cfg)
    ctxs = room_contexts(rng, plan, segs, cfg)
    furnish(ctxs)

    ext = (max(r[2] for r in rects) * UNIT, max(r[3] for r in rects) * UNIT)
    tf = _Transform(int(rng.integers(4)), bool(rng.random() < 0.5), ext)
    rooms = []
    for c in ctxs:
        x0, y0, x1, y1 = c.rect
        poly = [tf.point(x0, y0), tf.point(x1, y0), tf.point(x1, y1), tf.point(x0, y1)]
        if tf.mirror:
            poly.reverse()
        rooms.append(Room(c.id, c.type, tuple(poly)))
    walls = []
    half = cfg.wall_thickness / 2.0
    for i, s in enumerate(segs):
        a = s.a * UNIT - (half if s.ext_a else 0.0)
        b = s.b * UNIT + (half if s.ext_b else 0.0)
        line = s.c * UNIT
        p0, p1 = ((line, a), (line, b)) if s.axis == "v" else ((a, line), (b, line))
        openings = tuple(
            Opening(oid, kind, round(lo - a, 6), round(hi - a, 6), bottom, top, rooms_)
            for kind, oid, lo, hi, bottom, top, rooms_ in s.openings
        )
        bounded = tuple(f"room_{r}" for r in (s.lo, s.hi) if r is not None)
        walls.append(Wall(f"wall_{i}", tf.point(*p0), tf.point(*p1), cfg.wall_thickness, cfg.wall_height, openings, bounded))
    objects: list[HouseObject] = []
    for c in ctxs:
        for p in c.pieces.values():
            cx, cy = p.center
            objects.append(HouseObject(
                instance_id=len(objects) + 1,
                category=p.category,
                center=(*tf.point(cx, cy), round(p.z0 + p.height / 2.0, 6)),
                size=p.size,
                yaw=tf.yaw(p.yaw),
                room_id=c.id,
                name=p.name,
            ))
    house = House(f"proc-{seed}", tuple(rooms), tuple(walls), tuple(objects), source="procedural")
    return house.validate()
