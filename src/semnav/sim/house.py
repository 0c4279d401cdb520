"""House layout model: rooms, walls with openings, and objects as oriented 3D boxes.

All coordinates are in the simulator's **world frame**: the floor plan is the x-y plane, z is up,
metres; yaw is in radians, counter-clockwise from +x. The floor is at z = 0.

A :class:`House` is a frozen value; :meth:`House.validate` raises
:class:`~semnav.errors.HouseValidationError` naming the house and the field at fault.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Point, Polygon

from semnav.categories import ALL_CATEGORIES, ROOM_TYPES, TARGET_CATEGORIES
from semnav.datatypes import Pose2D
from semnav.errors import HouseValidationError

XY = tuple[float, float]
XYZ = tuple[float, float, float]

FLOOR_TOLERANCE_M = 0.05
"""How far (metres) an object's box may reach below the floor (z = 0) and still be valid."""


@dataclass(frozen=True)
class Room:
    """A room: an id, a type from :data:`~semnav.categories.ROOM_TYPES` and a floor polygon.

    Attributes:
        polygon: vertices (x, y) in metres, world frame, either orientation, not closed
            (the last vertex is not a repeat of the first).
    """

    id: str
    room_type: str
    polygon: tuple[XY, ...]

    def shape(self) -> Polygon:
        """The floor polygon as a shapely Polygon."""
        return Polygon(self.polygon)


@dataclass(frozen=True)
class Opening:
    """A hole in a wall. Doors reach the floor and let the agent through; windows do not.

    Attributes:
        start: offset in metres along the wall from its start point to the hole's near edge.
        end: offset in metres to the far edge (end > start).
        bottom: height of the hole's bottom edge above the floor, metres.
        top: height of the hole's top edge, metres.
        rooms: the two room ids a door connects (empty for windows or unknown).
    """

    id: str
    kind: Literal["door", "window"]
    start: float
    end: float
    bottom: float
    top: float
    rooms: tuple[str, ...] = ()

    @property
    def passable(self) -> bool:
        """Whether the agent can walk through (a door whose hole starts at the floor)."""
        return self.kind == "door" and self.bottom <= 0.05


@dataclass(frozen=True)
class Wall:
    """A straight wall: a box of ``thickness`` centred on the segment start-end, ``height`` tall.

    Attributes:
        start: (x, y) metres, world frame.
        end: (x, y) metres, world frame.
        thickness: metres, perpendicular to the segment.
        height: metres above the floor.
        openings: holes (doors, windows) along the wall.
        rooms: ids of the rooms this wall bounds (informational; used for room labels).
    """

    id: str
    start: XY
    end: XY
    thickness: float = 0.1
    height: float = 2.5
    openings: tuple[Opening, ...] = ()
    rooms: tuple[str, ...] = ()

    @property
    def length(self) -> float:
        """Segment length in metres."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit (2,) vector from start to end."""
        d = np.subtract(self.end, self.start, dtype=np.float64)
        return d / max(float(np.linalg.norm(d)), 1e-12)

    def solid_pieces(self) -> list[tuple[float, float, float, float]]:
        """The wall split around its openings into solid boxes.

        Returns:
            A list of ``(s0, s1, z0, z1)``: an offset interval along the wall in metres and a
            height interval in metres, each a solid piece of wall of full thickness.
        """
        pieces: list[tuple[float, float, float, float]] = []
        ops = sorted(self.openings, key=lambda o: o.start)
        cursor = 0.0
        for o in ops:
            s0, s1 = max(o.start, 0.0), min(o.end, self.length)
            if s0 > cursor:
                pieces.append((cursor, s0, 0.0, self.height))
            if o.bottom > 0.0:
                pieces.append((s0, s1, 0.0, o.bottom))
            if o.top < self.height:
                pieces.append((s0, s1, o.top, self.height))
            cursor = max(cursor, s1)
        if cursor < self.length:
            pieces.append((cursor, self.length, 0.0, self.height))
        return [p for p in pieces if p[1] - p[0] > 1e-6 and p[3] - p[2] > 1e-6]


@dataclass(frozen=True)
class HouseObject:
    """A piece of furniture as an oriented box standing in the world.

    Attributes:
        instance_id: unique positive integer within the house (0 is reserved for structure).
        category: a name from :data:`~semnav.categories.ALL_CATEGORIES`.
        center: (x, y, z) of the box centre in metres, world frame (z is half-way up the box).
        size: (length, width, height) in metres along the box's local x, local y and z.
        yaw: rotation of the local x axis from world +x, radians, counter-clockwise.
        room_id: id of the room it stands in, if known.
        name: free-form source label (e.g. a ProcTHOR assetId).
    """

    instance_id: int
    category: str
    center: XYZ
    size: XYZ
    yaw: float = 0.0
    room_id: str | None = None
    name: str = ""

    @property
    def z_min(self) -> float:
        """Bottom of the box above the floor, metres."""
        return self.center[2] - self.size[2] / 2.0

    @property
    def z_max(self) -> float:
        """Top of the box above the floor, metres."""
        return self.center[2] + self.size[2] / 2.0

    def footprint(self) -> NDArray[np.float64]:
        """The (4, 2) corners of the box's floor footprint in metres, world frame, CCW."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center[:2])


@dataclass(frozen=True)
class House:
    """A whole house layout.

    Attributes:
        id: house id (used in every error message).
        rooms: the rooms; their polygons should not overlap.
        walls: walls, with door and window openings.
        objects: furniture and other objects.
        agent_start: a suggested start pose in the world frame, if the source gives one.
        source: where the layout came from (``"procedural"``, a file path, ...).
    """

    id: str
    rooms: tuple[Room, ...]
    walls: tuple[Wall, ...]
    objects: tuple[HouseObject, ...]
    agent_start: Pose2D | None = None
    source: str = ""
    _shapes: dict[str, Polygon] = field(default_factory=dict, init=False, repr=False, compare=False)

    # ----------------------------------------------------------------- queries
    def room_shapes(self) -> dict[str, Polygon]:
        """Room id -> shapely polygon (cached)."""
        if not self._shapes:
            self._shapes.update({r.id: r.shape() for r in self.rooms})
        return self._shapes

    def room_at(self, x: float, y: float, tolerance: float = 0.0) -> Room | None:
        """The room whose floor contains (x, y) metres, or None."""
        p = Point(x, y)
        for r in self.rooms:
            shp = self.room_shapes()[r.id]
            if shp.covers(p) or (tolerance > 0 and shp.distance(p) <= tolerance):
                return r
        return None

    def bounds(self, margin: float = 0.0) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in metres over rooms and walls, grown by ``margin``."""
        pts = [p for r in self.rooms for p in r.polygon]
        pts += [w.start for w in self.walls] + [w.end for w in self.walls]
        a = np.array(pts, dtype=np.float64)
        lo, hi = a.min(axis=0) - margin, a.max(axis=0) + margin
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def floor_area(self) -> float:
        """Total floor area in square metres."""
        return float(sum(s.area for s in self.room_shapes().values()))

    def targets(self, category: str) -> tuple[HouseObject, ...]:
        """Objects of one category."""
        return tuple(o for o in self.objects if o.category == category)

    def target_categories(self, among: tuple[str, ...] = TARGET_CATEGORIES) -> tuple[str, ...]:
        """The categories of ``among`` (default: the six ObjectNav targets, in goal-id order) with at least
        one instance in the house, in the order of ``among``."""
        present = {o.category for o in self.objects}
        return tuple(c for c in among if c in present)

    # -------------------------------------------------------------- validation
    def validate(self) -> House:
        """Check the layout; return self or raise :class:`HouseValidationError`."""
        hid = self.id
        if not self.rooms:
            raise HouseValidationError(hid, "rooms", "a house needs at least one room")
        seen: set[str] = set()
        for i, r in enumerate(self.rooms):
            f = f"rooms[{i}] ({r.id})"
            if r.id in seen:
                raise HouseValidationError(hid, f"{f}.id", "duplicate room id")
            seen.add(r.id)
            if r.room_type not in ROOM_TYPES:
                raise HouseValidationError(hid, f"{f}.room_type", f"unknown room type {r.room_type!r}; expected one of {ROOM_TYPES}")
            if len(r.polygon) < 3:
                raise HouseValidationError(hid, f"{f}.polygon", f"needs at least 3 vertices, has {len(r.polygon)}")
            if not np.all(np.isfinite(np.asarray(r.polygon, dtype=float))):
                raise HouseValidationError(hid, f"{f}.polygon", "has a non-finite coordinate")
            shp = r.shape()
            if not shp.is_valid:
                reason = shapely.is_valid_reason(shp)
                raise HouseValidationError(hid, f"{f}.polygon", f"is self-intersecting or degenerate ({reason})")
            if shp.area < 1e-4:
                raise HouseValidationError(hid, f"{f}.polygon", "has zero area")
        for i, w in enumerate(self.walls):
            f = f"walls[{i}] ({w.id})"
            if not np.all(np.isfinite(np.array([*w.start, *w.end], dtype=float))):
                raise HouseValidationError(hid, f, "has a non-finite endpoint")
            if w.length < 1e-6:
                raise HouseValidationError(hid, f, "has zero length")
            if w.thickness <= 0 or w.height <= 0:
                raise HouseValidationError(hid, f, f"thickness and height must be positive (got {w.thickness}, {w.height})")
            for j, o in enumerate(w.openings):
                of = f"{f}.openings[{j}] ({o.id})"
                if o.kind not in ("door", "window"):
                    raise HouseValidationError(hid, of, f"kind must be 'door' or 'window', got {o.kind!r}")
                if not (o.end > o.start):
                    raise HouseValidationError(hid, of, f"end ({o.end}) must exceed start ({o.start})")
                if o.start < -1e-6 or o.end > w.length + 1e-6:
                    raise HouseValidationError(hid, of, f"spans [{o.start:.3f}, {o.end:.3f}] m, outside the wall's length {w.length:.3f} m")
                if not (o.top > o.bottom >= 0.0):
                    raise HouseValidationError(hid, of, f"needs 0 <= bottom < top (got {o.bottom}, {o.top})")
        ids: set[int] = set()
        shapes = list(self.room_shapes().values())
        for i, ob in enumerate(self.objects):
            f = f"objects[{i}] ({ob.category} #{ob.instance_id})"
            if ob.category not in ALL_CATEGORIES:
                raise HouseValidationError(hid, f"{f}.category", f"unknown category {ob.category!r}")
            if ob.instance_id <= 0:
                raise HouseValidationError(hid, f"{f}.instance_id", "must be a positive integer (0 is structure)")
            if ob.instance_id in ids:
                raise HouseValidationError(hid, f"{f}.instance_id", "duplicate instance id")
            ids.add(ob.instance_id)
            vals = np.array([*ob.center, *ob.size, ob.yaw], dtype=float)
            if not np.all(np.isfinite(vals)):
                raise HouseValidationError(hid, f, "has a non-finite centre, size or yaw")
            if min(ob.size) <= 0:
                raise HouseValidationError(hid, f"{f}.size", f"must be positive, got {ob.size}")
            if ob.z_min < -FLOOR_TOLERANCE_M:
                raise HouseValidationError(hid, f"{f}.center", f"box bottom at {ob.z_min:.2f} m is below the floor")
            p = Point(ob.center[0], ob.center[1])
            if not any(s.distance(p) <= 0.05 for s in shapes):
                raise HouseValidationError(
                    hid, f"{f}.center", f"({ob.center[0]:.2f}, {ob.center[1]:.2f}) lies outside every room"
                )
        return self
