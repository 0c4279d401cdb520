"""Furniture groups of the procedural generator: pieces placed together by one recipe.

Each group places related pieces in one room in the canonical frame (metres): a bed with its
nightstands, a desk with its chair, a table with chairs around it, the living room's sofa / coffee
table / tv / armchairs, a kitchen run along a wall, a toilet with its use zone, a bathtub. Groups draw
from the room's generator (:attr:`RoomCtx.rng <semnav.sim.procedural.room.RoomCtx.rng>`) in a fixed
order, so the same room and seed place the same pieces. Which groups a room type gets, and how
likely, is the table in :mod:`semnav.sim.procedural.furnishing`.
"""

from __future__ import annotations

import math

import numpy as np

from semnav.sim.procedural.geometry import EPS, HALF_PI, OPPOSITE, SIDES, Rect, expand, rect_at, rect_distance
from semnav.sim.procedural.room import RoomCtx

_KITCHEN_ESSENTIALS = ("refrigerator", "kitchen_sink", "stove")


def _pack_run(r: RoomCtx, side: str, names: list[str], from_high: bool, start_offset: float = 0.0,
              max_width: float = 1.2) -> list[int]:
    """Pack units side by side along ``side`` from one end; a unit that cannot fit is dropped.

    The first unit may slide along the wall to a free spot; later ones at most 0.3 m past the last.
    """
    t0, t1 = r.tangent_range(side)
    gap = 0.02
    cursor = t1 - gap - start_offset if from_high else t0 + gap + start_offset
    placed: list[int] = []
    for name in names:
        length, width, height = r.dims(name)
        width = min(width, max_width) if name == "counter" else width
        start = cursor
        while True:
            if from_high and cursor - width < t0 + gap - EPS:
                break
            if not from_high and cursor + width > t1 - gap + EPS:
                break
            if placed and abs(cursor - start) > 0.3 + EPS:  # keep a started run together
                cursor = start
                break
            t = cursor - width / 2.0 if from_high else cursor + width / 2.0
            rect, yaw = r.against(side, t, length, width, gap=gap)
            if r.fits(rect, height):
                placed.append(r.add(name, rect, yaw, (length, width, height), essential=name in _KITCHEN_ESSENTIALS))
                cursor = cursor - width if from_high else cursor + width
                break
            cursor = cursor - 0.05 if from_high else cursor + 0.05
    return placed


def table_group(r: RoomCtx, table: str, max_chairs: int, end_chairs: bool, essential: bool = False, relaxed: bool = True) -> bool:
    """A table in the open floor with chairs around it facing the table; reserves the floor around it.

    Placements are tried in order of preference: a free 1.05 m walkway ring around the table, then a
    0.58 m ring that fits all chairs, then (``relaxed``) just the table, with chairs only where they fit;
    the table's long side runs along the room's long side first, across it after.
    """
    length, width, height = r.dims(table)
    x0, y0, x1, y1 = r.inner
    wx, wy = x1 - x0, y1 - y0
    along = HALF_PI if wx >= wy else 0.0  # yaw putting the table's long side (local y) along the room's
    chair_ring, walkway = 0.58, 1.05
    modes = [("walkway", along), ("chairs", along)] + ([("chairs", HALF_PI - along), ("table", along), ("table", HALF_PI - along)] if relaxed else [])
    for mode, yaw in modes:
        for shrink in (0.0, 0.2, 0.4):
            w = max(width - shrink, length + 0.1)
            ex, ey = (w, length) if yaw != 0.0 else (length, w)
            ring = {"walkway": walkway, "chairs": chair_ring, "table": 0.6}[mode]
            lo_x, hi_x = x0 + ring + ex / 2.0, x1 - ring - ex / 2.0
            lo_y, hi_y = y0 + ring + ey / 2.0, y1 - ring - ey / 2.0
            if hi_x < lo_x or hi_y < lo_y:
                continue
            for k in range(8):
                if k == 0:
                    cx, cy = (lo_x + hi_x) / 2.0, (lo_y + hi_y) / 2.0
                else:
                    cx, cy = float(r.rng.uniform(lo_x, hi_x)), float(r.rng.uniform(lo_y, hi_y))
                rect = rect_at(cx, cy, length, w, yaw)
                if not r.fits(rect, height) or not r.fits(expand(rect, chair_ring if mode != "table" else 0.1), 0.0):
                    continue
                if mode == "walkway" and not r.fits(expand(rect, walkway), 0.0, ignore_zones=True):
                    continue
                tkey = r.add(table, rect, yaw, (length, w, height), essential=essential)
                _chairs_around(r, tkey, max_chairs, end_chairs)
                ix0, iy0, ix1, iy1 = expand(rect, walkway if mode == "walkway" else chair_ring)
                r.zones.append((max(ix0, x0), max(iy0, y0), min(ix1, x1), min(iy1, y1)))
                return True
    return False


def _chairs_around(r: RoomCtx, tkey: int, max_chairs: int, end_chairs: bool) -> None:
    """Up to ``max_chairs`` dining chairs along the long sides of table ``tkey`` (and its ends), facing it."""
    t = r.pieces[tkey]
    cx, cy = t.center
    length, width = t.size[0], t.size[1]
    # unit vectors of the table's local x (short axis) and local y (long axis)
    ux = (round(math.cos(t.yaw)), round(math.sin(t.yaw)))
    uy = (-ux[1], ux[0])
    cl, cw, ch = r.dims("dining_chair")
    spots: list[tuple[float, float, tuple[int, int]]] = []  # centre and facing direction
    per_side = 1 if width < 1.1 else (2 if width < 1.75 else 3)
    for sgn in (1, -1):
        d = length / 2.0 + 0.05 + cl / 2.0
        for i in range(per_side):
            s = (i + 0.5) / per_side * width - width / 2.0
            spots.append((cx + sgn * d * ux[0] + s * uy[0], cy + sgn * d * ux[1] + s * uy[1], (-sgn * ux[0], -sgn * ux[1])))
    if end_chairs:
        for sgn in (1, -1):
            d = width / 2.0 + 0.05 + cl / 2.0
            spots.append((cx + sgn * d * uy[0], cy + sgn * d * uy[1], (-sgn * uy[0], -sgn * uy[1])))
    n = 0
    for sx, sy, face in spots:
        if n >= max_chairs:
            break
        if r.p(0.15):  # an empty seat now and then
            continue
        yaw = math.atan2(face[1], face[0])
        rect = rect_at(round(sx, 6), round(sy, 6), cl, cw, yaw)
        if r.fits(rect, ch):
            r.add("dining_chair", rect, yaw, (cl, cw, ch), leader=tkey)
            n += 1


def desk_group(r: RoomCtx, monitor_prob: float, essential: bool = False) -> bool:
    """A desk against a wall with a chair facing it and maybe a monitor on it."""
    dl, dw, dh = r.dims("desk")
    cl, cw, ch = r.dims("desk_chair")
    for side in r.sides_by_doors():
        t0, t1 = r.tangent_range(side)
        lo, hi = t0 + dw / 2.0 + 0.02, t1 - dw / 2.0 - 0.02
        if hi < lo or r.across(side) < dl + cl + 0.8:
            continue
        for _ in range(6):
            t = float(r.rng.uniform(lo, hi))
            rect, yaw = r.against(side, t, dl, dw)
            crect, _ = r.against(side, t, cl, cw, off=dl + 0.08)
            if r.fits(rect, dh) and r.fits(crect, ch):
                dkey = r.add("desk", rect, yaw, (dl, dw, dh), essential=essential)
                r.add("desk_chair", crect, yaw + math.pi if yaw <= 0 else yaw - math.pi, (cl, cw, ch), leader=dkey,
                      detachable=False)
                if not r.nav_ok():
                    r.remove(dkey)
                    continue
                if r.p(monitor_prob):
                    mkey = r.place_on("monitor", dkey, back=0.1)
                    if mkey is not None and not r.nav_ok():
                        r.remove(mkey)
                return True
    return False


def living_group(r: RoomCtx) -> bool:
    """Sofa against a wall, coffee table in front, tv stand with tv facing it, armchairs at the table."""
    sl, sw, sh = r.dims("sofa")
    doors = {s: sum(d[0] == s for d in r.doors) for s in SIDES}
    for side in sorted(r.sides_by_doors(), key=lambda s: (doors[s], -round(r.side_length(s)))):
        t0, t1 = r.tangent_range(side)
        w = min(sw, t1 - t0 - 0.6)
        if w < 1.4:
            continue
        lo, hi = t0 + w / 2.0 + 0.02, t1 - w / 2.0 - 0.02
        for k in range(8):
            t = float(np.clip((t0 + t1) / 2.0 + r.rng.uniform(-0.6, 0.6), lo, hi)) if k < 4 else float(r.rng.uniform(lo, hi))
            rect, yaw = r.against(side, t, sl, w)
            if not r.fits(rect, sh):
                continue
            skey = r.add("sofa", rect, yaw, (sl, w, sh), essential=True)
            if not r.nav_ok():
                r.remove(skey)
                continue
            # coffee table
            cl, cw, ch = r.dims("coffee_table")
            cw = min(cw, w - 0.4)
            # 0.3 m from the sofa: a gap the robot clearly cannot use, so no pocket forms behind the table
            crect, _ = r.against(side, t, cl, cw, off=sl + 0.3)
            ckey: int | None = None
            if r.across(side) >= sl + cl + 2.2 and r.fits(crect, ch):
                ckey = r.add("coffee_table", crect, yaw, (cl, cw, ch))
            _tv_stand(r, side, t, r.pieces[skey].rect)
            _armchairs(r, side, ckey)
            return True
    return False


def _tv_stand(r: RoomCtx, sofa_side: str, t_sofa: float, sofa_rect: Rect) -> None:
    """A tv stand carrying a tv, opposite the sofa when it fits there (at least 1.6 m away), else on another wall."""
    tl, tw, th = r.dims("tv_stand")
    opp = OPPOSITE[sofa_side]
    sides = [opp] + [s for s in r.sides_by_doors() if s not in (opp, sofa_side)]
    for side in sides:
        t0, t1 = r.tangent_range(side)
        w = min(tw, t1 - t0 - 0.1)
        if w < 1.0:
            continue
        lo, hi = t0 + w / 2.0 + 0.02, t1 - w / 2.0 - 0.02
        for k in range(8):
            if side == opp and k < 3:
                t = float(np.clip(t_sofa + r.rng.uniform(-0.3, 0.3), lo, hi))
            else:
                t = float(r.rng.uniform(lo, hi))
            rect, yaw = r.against(side, t, tl, w)
            if r.fits(rect, th) and rect_distance(rect, sofa_rect) >= 1.6:
                key = r.add("tv_stand", rect, yaw, (tl, w, th))
                if side == opp:  # keep the view between sofa and tv free of later furniture
                    lo_t, hi_t = max(rect[0], sofa_rect[0]), min(rect[2], sofa_rect[2])
                    if side in ("W", "E"):
                        lo_t, hi_t = max(rect[1], sofa_rect[1]), min(rect[3], sofa_rect[3])
                    if hi_t > lo_t:
                        view = r.side_zone(side, lo_t, hi_t, r.across(side))
                        r.zones.append(view)
                vl, vw, vh = r.dims("tv")
                vw = min(vw, w - 0.1)
                r.place_on("tv", key, back=0.15, size=(vl, vw, vh))
                return


def _armchairs(r: RoomCtx, sofa_side: str, ckey: int | None) -> None:
    """Armchairs at the ends of the coffee table facing it (or against walls when there is no table)."""
    n = int(r.p(0.8)) + int(r.p(0.35))
    if n == 0:
        return
    if ckey is None:
        for _ in range(n):
            r.place_wall("armchair")
        return
    al, aw, ah = r.dims("armchair")
    ctab = r.pieces[ckey].rect
    cx, cy = (ctab[0] + ctab[2]) / 2.0, (ctab[1] + ctab[3]) / 2.0
    along_x = sofa_side in ("S", "N")
    half = (ctab[2] - ctab[0]) / 2.0 if along_x else (ctab[3] - ctab[1]) / 2.0
    signs = [1, -1] if r.p(0.5) else [-1, 1]
    for sgn in signs[:n]:
        d = half + 0.25 + al / 2.0
        ax, ay = (cx + sgn * d, cy) if along_x else (cx, cy + sgn * d)
        yaw = (math.pi if sgn > 0 else 0.0) if along_x else (-HALF_PI if sgn > 0 else HALF_PI)
        rect = rect_at(round(ax, 6), round(ay, 6), al, aw, yaw)
        if r.fits(rect, ah):
            r.add("armchair", rect, yaw, (al, aw, ah), leader=ckey)
        else:
            r.place_wall("armchair", size=(al, aw, ah))


def kitchen_run(r: RoomCtx, full: bool) -> None:
    """Fridge, sink and stove with counters along one wall; an L on a second wall when ``full``.

    The run goes on the first wall (fewest doors, longest first) that takes both sink and stove. In a
    kitchen (``full``) a sink or stove that fits no such wall goes anywhere along a wall; a kitchenette
    (not ``full``) that fits nowhere is left out.
    """
    doors = {s: sum(d[0] == s for d in r.doors) for s in SIDES}
    sides = sorted(r.sides_by_doors(), key=lambda s: (doors[s], -r.side_length(s)))
    fridge = r.p(0.9)
    first_high = r.p(0.5)
    side, from_high = sides[0], first_high
    placed: list[int] = []
    for side, from_high in [(s, d) for s in sides for d in (first_high, not first_high)]:
        spare = r.side_length(side) - 0.1 - (0.75 if fridge else 0.0) - 0.9 - 0.6  # beyond fridge, sink, stove
        units = (["refrigerator"] if fridge else []) + ["kitchen_sink"] + (["counter"] if spare >= 0.6 else [])
        units += ["stove"] + (["counter", "counter", "counter"] if full else ["counter"])
        placed = _pack_run(r, side, units, from_high, max_width=max(0.6, min(1.2, spare)))
        names = [r.pieces[k].name for k in placed]
        if "kitchen_sink" in names and "stove" in names:
            if fridge and "refrigerator" not in names:
                r.place_wall("refrigerator")
            break
        for k in placed:
            r.remove(k)
        placed = []
    if not placed:
        if full:
            for name in ("kitchen_sink", "stove"):
                r.place_wall(name, essential=True)
        return
    if full and r.p(0.5):
        # the perpendicular side meeting the run's starting corner, packed from that corner
        if side in ("S", "N"):
            perp = "E" if from_high else "W"
        else:
            perp = "N" if from_high else "S"
        _pack_run(r, perp, ["counter", "counter", "cabinet"], side in ("N", "E"), start_offset=0.65)


def extra_clutter(r: RoomCtx, names: tuple[str, ...]) -> None:
    """More distractors in large rooms: one try per 12 m^2 beyond the first 16 m^2."""
    x0, y0, x1, y1 = r.inner
    for _ in range(max(0, int(((x1 - x0) * (y1 - y0) - 16.0) // 12.0))):
        if r.pd(0.6):
            name = names[int(r.rng.integers(len(names)))]
            if name in ("plant", "floor_lamp", "storage_box"):
                r.place_corner(name)
            else:
                r.place_wall(name)


def _nightstands(r: RoomCtx, side: str, t: float, half: float, lamp_prob: float) -> None:
    """Nightstands beside a bed centred at tangent ``t`` on ``side`` (``half`` its half width), one maybe with a lamp."""
    nl, nw, nh = r.dims("nightstand")
    lamp_done = False
    for sgn in (-1, 1):
        if not r.p(0.85):
            continue
        rect, yaw = r.against(side, t + sgn * (half + 0.05 + nw / 2.0), nl, nw)
        if r.fits(rect, nh):
            k = r.add("nightstand", rect, yaw, (nl, nw, nh))
            if not lamp_done and r.p(lamp_prob):
                r.place_on("table_lamp", k)
                lamp_done = True


def double_bed(r: RoomCtx) -> bool:
    """A double bed against a wall with nightstands (a single bed where none fits); returns whether a bed was placed."""
    bl, bw, bh = r.dims("double_bed")
    for side in r.sides_by_doors():
        t0, t1 = r.tangent_range(side)
        lo, hi = t0 + bw / 2.0 + 0.02, t1 - bw / 2.0 - 0.02
        if hi < lo or r.across(side) < bl + 0.7:
            continue
        for k in range(8):
            t = float(np.clip((t0 + t1) / 2.0 + r.rng.uniform(-0.5, 0.5), lo, hi)) if k < 4 else float(r.rng.uniform(lo, hi))
            rect, yaw = r.against(side, t, bl, bw)
            if r.fits(rect, bh):
                key = r.add("double_bed", rect, yaw, (bl, bw, bh), essential=True)
                if not r.nav_ok():
                    r.remove(key)
                    continue
                _nightstands(r, side, t, bw / 2.0, 0.6)
                return True
    return r.place_wall("single_bed", essential=True) is not None


def twin_beds(r: RoomCtx) -> bool:
    """Two single beds side by side against one wall with a nightstand between; returns whether they were placed."""
    bl, bw, bh = r.dims("single_bed")
    nl, nw, nh = r.dims("nightstand")
    span = 2 * bw + 0.1 + nw
    for side in r.sides_by_doors():
        t0, t1 = r.tangent_range(side)
        lo, hi = t0 + span / 2.0 + 0.02, t1 - span / 2.0 - 0.02
        if hi < lo or r.across(side) < bl + 0.7:
            continue
        for _ in range(6):
            t = float(r.rng.uniform(lo, hi))
            a, yaw = r.against(side, t - span / 2.0 + bw / 2.0, bl, bw)
            b, _ = r.against(side, t + span / 2.0 - bw / 2.0, bl, bw)
            n, _ = r.against(side, t, nl, nw)
            if r.fits(a, bh) and r.fits(b, bh) and r.fits(n, nh):
                ka = r.add("single_bed", a, yaw, (bl, bw, bh), essential=True)
                kb = r.add("single_bed", b, yaw, (bl, bw, bh), essential=True)
                k = r.add("nightstand", n, yaw, (nl, nw, nh))
                if not r.nav_ok():
                    for key in (ka, kb, k):
                        r.remove(key)
                    continue
                if r.p(0.6):
                    r.place_on("table_lamp", k)
                return True
    return False


def beds(r: RoomCtx) -> None:
    """Two single beds with probability ``twin_bed_prob`` (when they fit), else a double bed (or a single)."""
    twin = r.p(r.cfg.twin_bed_prob)
    if not (twin and twin_beds(r)):
        double_bed(r)


def toilet(r: RoomCtx) -> bool:
    """A toilet against a wall, with its use zone in front kept free; returns whether it was placed."""
    tl, tw, th = r.dims("toilet")
    for side in r.sides_by_doors():
        t0, t1 = r.tangent_range(side)
        lo, hi = t0 + tw / 2.0 + 0.2, t1 - tw / 2.0 - 0.2
        if hi < lo:
            continue
        for k in range(8):
            t = (lo if k % 2 == 0 else hi) if k < 2 else float(r.rng.uniform(lo, hi))
            rect, yaw = r.against(side, t, tl, tw)
            use = r.side_zone(side, t - tw / 2.0 - 0.15, t + tw / 2.0 + 0.15, tl + 0.6)
            if r.fits(rect, th) and r.fits(use, 0.0, ignore_zones=True):
                key = r.add("toilet", rect, yaw, (tl, tw, th), essential=True)
                if not r.nav_ok():
                    r.remove(key)
                    continue
                r.zones.append(use)
                return True
    return False


def bathtub(r: RoomCtx) -> bool:
    """A bathtub against a wall in one of its corners; returns whether it was placed."""
    bl, bw, bh = r.dims("bathtub")
    for side in r.sides_by_doors():
        t0, t1 = r.tangent_range(side)
        if t1 - t0 < bw + 0.04:
            continue
        for t in (t0 + bw / 2.0 + 0.02, t1 - bw / 2.0 - 0.02):
            rect, yaw = r.against(side, t, bl, bw)
            if r.fits(rect, bh):
                r.add("bathtub", rect, yaw, (bl, bw, bh))
                return True
    return False
