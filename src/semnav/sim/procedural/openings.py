"""Openings of a procedural house: the doors and archways that connect rooms, and the windows.

Doors (kind ``"door"``, 0.9-1.0 m wide, bottom 0, top ``door_height``) join two rooms; the door graph
holds every hallway-room edge, a random spanning tree over the other adjacencies (so every room is
reachable from every other), and a few extra doors between living, kitchen, dining and office rooms.
A door lies on the shared part of the boundary at least ``door_corner_margin`` plus half a wall
thickness from its ends. Where a hallway ends against a room (a segment as short as the hallway is
wide) the connection is an *archway* (id ``arch_<k>``, kind ``"door"``) spanning the hallway's clear
width from wall face to wall face. Windows (kind ``"window"``) sit on exterior walls.

Openings are appended to :attr:`Seg.openings <semnav.sim.procedural.layout.Seg.openings>` with their
extent in metres along the segment's line (canonical frame).
"""

from __future__ import annotations

import numpy as np
from scipy.cluster.hierarchy import DisjointSet

from semnav.sim.procedural.config import ProceduralConfig
from semnav.sim.procedural.geometry import EPS, UNIT
from semnav.sim.procedural.layout import Plan, Seg

_EXTRA_PAIRS = {
    frozenset(("living_room", "kitchen")), frozenset(("living_room", "dining_room")),
    frozenset(("kitchen", "dining_room")), frozenset(("living_room", "office")),
}


def place_doors(rng: np.random.Generator, plan: Plan, segs: list[Seg], cfg: ProceduralConfig) -> None:
    """Choose which shared segments get a door or archway and where; appends to ``seg.openings``."""
    t = cfg.wall_thickness
    types = [p[0] for p in plan]
    need = cfg.door_width[0] + 2.0 * (cfg.door_corner_margin + t / 2.0)
    cand: list[tuple[int, bool]] = []  # (segment index, archway)
    for i, s in enumerate(segs):
        if s.lo is None or s.hi is None:
            continue
        length = (s.b - s.a) * UNIT
        hall_end = "hallway" in (types[s.lo], types[s.hi]) and _is_hall_end(plan, s)
        if hall_end:
            cand.append((i, True))
        elif length >= need - EPS:
            cand.append((i, False))
    linked: DisjointSet[int] = DisjointSet(range(len(plan)))  # rooms joined by the doors chosen so far
    chosen: list[tuple[int, bool]] = []
    for i, arch in cand:  # every hallway-room edge
        s = segs[i]
        assert s.lo is not None and s.hi is not None
        if "hallway" in (types[s.lo], types[s.hi]):
            chosen.append((i, arch))
            linked.merge(s.lo, s.hi)
    rest = [c for c in cand if c not in chosen]

    def weight(c: tuple[int, bool]) -> float:
        s = segs[c[0]]
        assert s.lo is not None and s.hi is not None
        pair = (types[s.lo], types[s.hi])
        w = float(rng.random())
        if "living_room" in pair:
            w -= 0.5
        if "bathroom" in pair and "bedroom" not in pair and "living_room" not in pair:
            w += 0.5
        return w

    weights = [weight(c) for c in rest]
    for j in np.argsort(weights, kind="stable"):
        i, arch = rest[int(j)]
        s = segs[i]
        assert s.lo is not None and s.hi is not None
        if linked.merge(s.lo, s.hi):  # a spanning-tree edge: it joins two groups of rooms
            chosen.append((i, arch))
    for i, arch in rest:
        if (i, arch) in chosen:
            continue
        s = segs[i]
        assert s.lo is not None and s.hi is not None
        pair = frozenset((types[s.lo], types[s.hi]))
        p = cfg.extra_door_prob if pair in _EXTRA_PAIRS else (cfg.extra_door_prob * 0.5 if pair == frozenset(("bedroom", "bathroom")) else 0.0)
        if p > 0.0 and rng.random() < p:
            chosen.append((i, arch))
    chosen.sort()
    for k, (i, arch) in enumerate(chosen):
        s = segs[i]
        assert s.lo is not None and s.hi is not None
        rooms = (f"room_{s.lo}", f"room_{s.hi}")
        a, b = s.a * UNIT, s.b * UNIT
        if arch:
            lo, hi = a + t / 2.0, b - t / 2.0
            s.openings.append(("door", f"arch_{k}", lo, hi, 0.0, cfg.door_height, rooms))
        else:
            length = b - a
            m = cfg.door_corner_margin + t / 2.0
            w = float(rng.uniform(*cfg.door_width))
            w = round(min(w, length - 2 * m), 3)
            lo = round(a + float(rng.uniform(m, length - m - w)), 3)
            s.openings.append(("door", f"door_{k}", lo, lo + w, 0.0, cfg.door_height, rooms))


def _is_hall_end(plan: Plan, s: Seg) -> bool:
    """Whether segment ``s`` is a whole short end of a hallway."""
    assert s.lo is not None and s.hi is not None
    for i in (s.lo, s.hi):
        if plan[i][0] != "hallway":
            continue
        x0, y0, x1, y1 = plan[i][1]
        short = (y1 - y0) if (x1 - x0) >= (y1 - y0) else (x1 - x0)
        across_axis = "v" if (x1 - x0) >= (y1 - y0) else "h"
        if s.axis == across_axis and (s.b - s.a) == short:
            return True
    return False


def place_windows(rng: np.random.Generator, plan: Plan, segs: list[Seg], cfg: ProceduralConfig) -> None:
    """Put windows on exterior segments (sills 1.4 m high or more in bathrooms); appends to ``seg.openings``."""
    k = 0
    for s in segs:
        if (s.lo is None) == (s.hi is None):
            continue
        room = s.lo if s.lo is not None else s.hi
        assert room is not None
        rtype = plan[room][0]
        length = (s.b - s.a) * UNIT
        prob = cfg.window_prob * (0.4 if rtype == "hallway" else 1.0)
        if length < 1.6 or rng.random() >= prob:
            continue
        bath = rtype == "bathroom"
        bottom = max(cfg.window_bottom, 1.4) if bath else cfg.window_bottom
        top = cfg.window_top if cfg.window_top > bottom + 0.3 else min(cfg.wall_height - 0.05, bottom + 0.6)
        n = 2 if (length >= 5.0 and rng.random() < 0.5) else 1
        for j in range(n):
            a = s.a * UNIT + j * length / n
            b = a + length / n
            span = b - a - 0.8
            if span < (0.5 if bath else 0.8):
                continue
            w = float(rng.uniform(0.5, min(0.8, span))) if bath else float(rng.uniform(0.8, min(1.8, span)))
            lo = round(a + 0.4 + float(rng.uniform(0.0, span - w)), 3)
            s.openings.append(("window", f"window_{k}", lo, round(lo + w, 3), bottom, top, ()))
            k += 1
