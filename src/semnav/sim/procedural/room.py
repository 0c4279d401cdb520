"""One room being furnished: its pieces of furniture, keep-out zones and placement primitives.

All geometry is in the canonical frame, metres. A room's *inner* rectangle is its lattice rectangle
shrunk by half a wall thickness (the wall faces). Pieces are axis-aligned boxes: ``rect`` is the floor
footprint, ``size = (length, width, height)`` along the piece's local x, local y and z, local +x is
its FRONT and ``yaw`` (a multiple of pi/2) turns it from canonical +x. Pieces against a wall have
their back to it (see :data:`~semnav.sim.procedural.geometry.SIDE_YAW`). Floor pieces have
``z0 = 0``; stacked pieces (a tv on its stand, a lamp on a nightstand, ...) have ``z0`` at the top of
their ``parent`` and lie inside its footprint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from semnav.sim.procedural.catalogue import CATALOGUE, ROUND_ITEMS
from semnav.sim.procedural.config import ProceduralConfig
from semnav.sim.procedural.geometry import EPS, HALF_PI, SIDE_YAW, SIDES, Rect, overlap, rect_at
from semnav.sim.procedural.navigability import RoomRaster


@dataclass
class Piece:
    """A piece of furniture during generation (mutable, canonical frame, metres).

    ``rect`` is the floor footprint and ``z0`` the bottom above the floor. ``parent`` is the piece it
    stands on (``children``: the pieces standing on it); ``leader`` the piece it belongs to, such as a
    chair's table (``followers``: the pieces belonging to it). ``essential`` pieces define their room
    and are dropped last by the navigability repair.
    """

    name: str
    category: str
    rect: Rect
    size: tuple[float, float, float]
    yaw: float
    z0: float = 0.0
    parent: int | None = None
    children: list[int] = field(default_factory=list)
    leader: int | None = None
    followers: list[int] = field(default_factory=list)
    essential: bool = False
    detachable: bool = True  # whether it may be dropped without its leader

    @property
    def height(self) -> float:
        return self.size[2]

    @property
    def center(self) -> tuple[float, float]:
        return ((self.rect[0] + self.rect[2]) / 2.0, (self.rect[1] + self.rect[3]) / 2.0)


class RoomCtx:
    """One room being furnished: its interior rectangle, doors, keep-out zones and pieces."""

    def __init__(self, rid: str, rtype: str, rect: Rect, cfg: ProceduralConfig, rng: np.random.Generator) -> None:
        self.id = rid
        self.type = rtype
        self.rect = rect
        self.cfg = cfg
        self.rng = rng
        h = cfg.wall_thickness / 2.0
        self.inner: Rect = (rect[0] + h, rect[1] + h, rect[2] - h, rect[3] - h)
        self.doors: list[tuple[str, float, float]] = []  # (side, t0, t1) along the side's tangent
        self.zones: list[Rect] = []  # no furniture at all
        self.tall_zones: list[tuple[Rect, float]] = []  # nothing taller than the given height
        self.pieces: dict[int, Piece] = {}
        self._next_key = 0
        self._grid: RoomRaster | None = None

    # -- geometry of the sides
    def tangent_range(self, side: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.inner
        return (x0, x1) if side in ("S", "N") else (y0, y1)

    def across(self, side: str) -> float:
        x0, y0, x1, y1 = self.inner
        return (y1 - y0) if side in ("S", "N") else (x1 - x0)

    def side_length(self, side: str) -> float:
        t0, t1 = self.tangent_range(side)
        return t1 - t0

    def against(self, side: str, t: float, length: float, width: float, off: float = 0.0, gap: float = 0.02) -> tuple[Rect, float]:
        """Footprint and yaw of a box backed against ``side``, centred at tangent ``t``, ``off`` from the wall."""
        x0, y0, x1, y1 = self.inner
        d0, d1 = gap + off, gap + off + length
        hw = width / 2.0
        if side == "S":
            r = (t - hw, y0 + d0, t + hw, y0 + d1)
        elif side == "N":
            r = (t - hw, y1 - d1, t + hw, y1 - d0)
        elif side == "W":
            r = (x0 + d0, t - hw, x0 + d1, t + hw)
        else:
            r = (x1 - d1, t - hw, x1 - d0, t + hw)
        return r, SIDE_YAW[side]

    def side_zone(self, side: str, t0: float, t1: float, depth: float) -> Rect:
        """The rectangle [t0, t1] along ``side`` reaching ``depth`` into the room from the wall face."""
        x0, y0, x1, y1 = self.inner
        if side == "S":
            return (t0, y0, t1, y0 + depth)
        if side == "N":
            return (t0, y1 - depth, t1, y1)
        if side == "W":
            return (x0, t0, x0 + depth, t1)
        return (x1 - depth, t0, x1, t1)

    def sides_by_doors(self) -> list[str]:
        """All four sides in random order, those with fewer doors first."""
        order = [SIDES[i] for i in self.rng.permutation(4)]
        count = {s: sum(1 for d in self.doors if d[0] == s) for s in SIDES}
        return sorted(order, key=lambda s: count[s])

    # -- placement
    def fits(self, rect: Rect, height: float, ignore_zones: bool = False) -> bool:
        """Whether a floor footprint lies inside the room, outside keep-out zones and other pieces."""
        x0, y0, x1, y1 = self.inner
        if rect[0] < x0 - EPS or rect[1] < y0 - EPS or rect[2] > x1 + EPS or rect[3] > y1 + EPS:
            return False
        if not ignore_zones:
            if any(overlap(rect, z) for z in self.zones):
                return False
            if any(height > hmax and overlap(rect, z) for z, hmax in self.tall_zones):
                return False
        return not any(p.parent is None and overlap(rect, p.rect) for p in self.pieces.values())

    def add(self, name: str, rect: Rect, yaw: float, size: tuple[float, float, float], z0: float = 0.0,
            parent: int | None = None, leader: int | None = None, essential: bool = False, detachable: bool = True) -> int:
        """Record a piece; ``parent`` is the piece it stands on, ``leader`` the piece it belongs to (a chair's desk)."""
        key = self._next_key
        self._next_key += 1
        self.pieces[key] = Piece(name, CATALOGUE[name][0], rect, size, yaw, z0, parent, leader=leader, essential=essential,
                                  detachable=detachable)
        if parent is not None:
            self.pieces[parent].children.append(key)
        if leader is not None:
            self.pieces[leader].followers.append(key)
        return key

    def remove(self, key: int) -> list[int]:
        """Remove a piece with everything standing on it or belonging to it; returns the removed keys."""
        removed = self.with_children(key)
        for k in removed:
            p = self.pieces[k]
            if p.parent is not None and p.parent in self.pieces and k in self.pieces[p.parent].children:
                self.pieces[p.parent].children.remove(k)
            if p.leader is not None and p.leader in self.pieces and k in self.pieces[p.leader].followers:
                self.pieces[p.leader].followers.remove(k)
        for k in removed:
            del self.pieces[k]
        return removed

    def with_children(self, key: int) -> list[int]:
        """``key`` with the pieces standing on it and belonging to it, recursively (``key`` first)."""
        out = [key]
        for c in self.pieces[key].children + self.pieces[key].followers:
            out += [k for k in self.with_children(c) if k not in out]
        return out

    def nav_ok(self) -> bool:
        """Whether the room as furnished so far satisfies the navigability rule."""
        if self._grid is None:
            self._grid = RoomRaster(self)
        return self._grid.failure(self, frozenset()) is None

    def dims(self, name: str) -> tuple[float, float, float]:
        """A random (length, width, height) for catalogue item ``name``, rounded to 1 cm."""
        _, lr, wr, hr = CATALOGUE[name]
        length = round(float(self.rng.uniform(*lr)), 2)
        width = round(float(self.rng.uniform(*wr)), 2)
        height = round(float(self.rng.uniform(*hr)), 2)
        if name in ROUND_ITEMS:
            width = length
        return length, width, height

    def p(self, prob: float) -> bool:
        """A Bernoulli draw."""
        return bool(self.rng.random() < prob)

    def pd(self, prob: float) -> bool:
        """A Bernoulli draw for an optional distractor, scaled by ``clutter``."""
        return bool(self.rng.random() < min(1.0, prob * self.cfg.clutter))

    def place_wall(self, name: str, sides: list[str] | None = None, tries: int = 10, size: tuple[float, float, float] | None = None,
                   centred: bool = False, gap: float = 0.02, essential: bool = False) -> int | None:
        """Put ``name`` against a wall (back to the wall); returns the piece key or None."""
        length, width, height = size or self.dims(name)
        for side in sides or self.sides_by_doors():
            t0, t1 = self.tangent_range(side)
            lo, hi = t0 + width / 2.0 + gap, t1 - width / 2.0 - gap
            if hi < lo or self.across(side) < length + 2 * gap:
                continue
            for k in range(tries):
                if centred and k < 3:
                    t = float(np.clip((t0 + t1) / 2.0 + self.rng.uniform(-0.4, 0.4), lo, hi))
                else:
                    t = float(self.rng.uniform(lo, hi))
                rect, yaw = self.against(side, t, length, width, gap=gap)
                if self.fits(rect, height):
                    return self.add(name, rect, yaw, (length, width, height), essential=essential)
        return None

    def place_corner(self, name: str, size: tuple[float, float, float] | None = None, gap: float = 0.03) -> int | None:
        """Put ``name`` in a random free corner, facing along one of the corner's walls."""
        length, width, height = size or self.dims(name)
        x0, y0, x1, y1 = self.inner
        corners = [(x0, y0, 1, 1), (x1, y0, -1, 1), (x1, y1, -1, -1), (x0, y1, 1, -1)]
        for i in self.rng.permutation(4):
            cx0, cy0, sx, sy = corners[int(i)]
            yaw = 0.0 if sx > 0 else math.pi
            if self.p(0.5):
                yaw = HALF_PI if sy > 0 else -HALF_PI
            ex, ey = (length, width) if abs(math.cos(yaw)) > 0.5 else (width, length)
            cx = cx0 + sx * (gap + ex / 2.0)
            cy = cy0 + sy * (gap + ey / 2.0)
            rect = rect_at(cx, cy, length, width, yaw)
            if self.fits(rect, height):
                return self.add(name, rect, yaw, (length, width, height))
        return None

    def place_on(self, name: str, parent: int, back: float = 0.0, size: tuple[float, float, float] | None = None) -> int | None:
        """Stand ``name`` on top of piece ``parent``, pushed ``back`` metres towards the parent's back."""
        base = self.pieces[parent]
        length, width, height = size or self.dims(name)
        if length > base.size[0] - 0.02 or width > base.size[1] - 0.02:
            return None
        cx, cy = base.center
        shift = min(back, (base.size[0] - length) / 2.0 - 0.01)
        cx -= math.cos(base.yaw) * shift
        cy -= math.sin(base.yaw) * shift
        cx, cy = round(cx, 6), round(cy, 6)
        rect = rect_at(cx, cy, length, width, base.yaw)
        return self.add(name, rect, base.yaw, (length, width, height), z0=base.z0 + base.height, parent=parent)

    def place_plant(self) -> int | None:
        """A floor plant, usually in a corner, else against a wall."""
        if self.p(0.75):
            k = self.place_corner("plant")
            if k is not None:
                return k
        return self.place_wall("plant", gap=0.05)

    def place_plant_on_something(self) -> int | None:
        """A small plant on a low shelf, cabinet, dresser or counter already in the room."""
        bases = [k for k, p in self.pieces.items()
                 if p.parent is None and not p.children and p.category in ("shelf", "cabinet", "dresser", "counter", "nightstand")
                 and p.height <= 1.2]
        if not bases:
            return None
        return self.place_on("small_plant", bases[int(self.rng.integers(len(bases)))], back=0.05)
