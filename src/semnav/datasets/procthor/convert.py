"""Load AI2 ProcTHOR house JSON into :class:`~semnav.sim.house.House` values.

ProcTHOR is built in Unity: left-handed, y up, the floor plan in the x-z plane, metres. Our world
frame is x-y floor, z up, right-handed, yaw counter-clockwise from +x. The conversion, checked
against the shared files (see ``tests/unit/sim/test_procthor.py``):

* **Points**: ``(x, y, z)_thor -> (x, y, z)_ours = (x_thor, z_thor, y_thor)``. Swapping y and z
  turns Unity's left-handed frame into a right-handed one, so a top view drawn with x to the right
  and y up is ProcTHOR's own top view (x right, z up), not a mirror image.
* **Yaw**: Unity's ``rotation.y = θ`` (degrees) turns +z towards +x (clockwise seen from above), i.e.
  maps an asset-frame vector (x, z) to (x cos θ + z sin θ, -x sin θ + z cos θ). In our frame that is
  a rotation by -radians(θ) of the asset's (x, z) plane, so the asset's forward +z points to
  (sin θ, cos θ) in our x-y plane. Dining chairs face their table with this rule; with the
  mirrored rule they do not (tested).
* **Boxes and the front axis**: the asset table gives the asset-frame bounding box
  ``bbox_xyz_m = [x, y(height), z]``. ProcTHOR assets face their own +z (Unity's forward: a
  chair's seat, a sofa's seat, a tv's screen, a bed's foot end point that way), while our mesh
  builders (:mod:`semnav.sim.object_parts`) put an object's front on its **local +x**. So an object's
  local +x is the asset's +z and its local +y the asset's -x: our size is ``(length, width, height)
  = (bbox z, bbox x, bbox y)`` and the yaw is that of the asset's forward, **yaw = pi/2 -
  radians(θ)** (the same rule as the agent's, below). The footprint is the same rectangle as with
  local x = asset x at yaw -radians(θ); only which side is the front changes. ``position`` is the
  box centre, so ``position.y`` becomes the centre height. Objects tilted about x or z (e.g. a
  baseball bat lying on the floor) keep the yaw and get the extents of their tilted box in the
  yawed frame (Unity Euler order: z, then x, then y).
* **Agent start**: Unity's forward is +z, so ``metadata.agent.rotation.y = θ`` faces (sin θ, cos θ):
  **yaw = pi/2 - radians(θ)**.
* **Walls**: each ProcTHOR wall face (``wall|ROOM|...`` once per room, ``wall|exterior|...`` on the
  outside) becomes one :class:`Wall` of thickness :attr:`ProcTHORConfig.wall_face_thickness`,
  lying on its own side of the boundary: into its room for a room face, away from every room for an
  exterior face. The two faces of a boundary thus make one wall of twice that thickness centred on
  the boundary (0.1 m by default, the size of AI2-THOR's own wall collider). ``empty`` walls (open
  room connections) produce no geometry. A wall's start and end are its two lowest polygon
  corners in polygon order (AI2-THOR's ``p0``, ``p1``).
* **Holes**: ``holePolygon`` x is the offset along ``wall0`` from its ``p0``, y the height. The hole
  is cut through both faces (``wall0`` and ``wall1``), so a door is a passage. Doors become
  :class:`Opening` ``kind="door"`` with ``rooms=(room0, room1)``; windows ``kind="window"`` with
  their sill height as ``bottom``. Door meshes (frames, leaves) are ignored: a door is an open
  passage. Doors to the outside (``room0 == room1``, ``wall1`` exterior; closed in the data) are
  not cut: the house stays closed.
* **Categories**: :data:`~semnav.datasets.procthor.categories.PROCTHOR_CATEGORY` maps every objectType of ProcTHOR's asset database;
  a type missing from it becomes ``"other"``.
* **Rooms**: ``Kitchen``/``LivingRoom``/``Bedroom``/``Bathroom`` -> ``kitchen``/``living_room``/
  ``bedroom``/``bathroom``; ``DiningRoom``/``Office``/``Hallway``/``Corridor`` -> ``dining_room``/
  ``office``/``hallway``/``hallway``; any other roomType becomes ``living_room`` with a note in
  :attr:`~semnav.datasets.procthor.load.LoadResult.problems`.

Input problems never crash a load: a malformed house is reported (file, line, field) and skipped;
an unknown assetId skips that object, with one warning per file giving the count. A bad object (a
missing or ill-typed field, a non-finite coordinate, a box reaching more than
:data:`~semnav.sim.house.FLOOR_TOLERANCE_M` below the floor) is skipped on its own, with a warning
citing its place in the source file (``objects[3].children[1]``) and its id; the house loads
without it, and its children (which carry their own world positions) are still read. A bad
``metadata.agent`` start drops the start (the sampler draws one), not the house.
"""


from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
import shapely.errors
from numpy.typing import NDArray
from shapely.geometry import Point, Polygon

from semnav.datasets.procthor.assets import AssetTable
from semnav.datasets.procthor.categories import FALLBACK_ROOM_TYPE, ROOM_TYPE, XYZ, category_of
from semnav.datatypes import Pose2D, wrap_angle
from semnav.errors import ConfigError, HouseValidationError, ProcTHORFormatError
from semnav.sim.house import FLOOR_TOLERANCE_M, House, HouseObject, Opening, Room, Wall

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ProcTHORConfig:
    """How ProcTHOR houses are converted.

    Attributes:
        wall_face_thickness: metres of each wall face, on its own side of the boundary (two faces
            make a wall twice as thick, centred on the boundary). ProcTHOR puts furniture 2.5 cm
            from the boundary, so with the default the backs of furniture reach 2.5 cm into walls.
        min_object_size: objects whose largest bounding-box side is below this (metres) are skipped.
        room_tolerance: metres; an object whose centre is this close to a room counts as in it.
        include_children: also load the objects standing on other objects (``children``).

    Raises:
        ConfigError: a non-positive wall thickness or a negative size or tolerance.
    """

    wall_face_thickness: float = 0.05
    min_object_size: float = 0.05
    room_tolerance: float = 0.05
    include_children: bool = True

    def __post_init__(self) -> None:
        if not self.wall_face_thickness > 0:
            raise ConfigError(f"wall_face_thickness must be positive, got {self.wall_face_thickness}")
        if self.min_object_size < 0 or self.room_tolerance < 0:
            raise ConfigError("min_object_size and room_tolerance must be >= 0")




# -------------------------------------------------------------------------------- field access
GEOMETRY_ERRORS: tuple[type[Exception], ...] = (shapely.errors.GEOSException, ValueError)
"""What shapely and numpy raise on geometry they cannot use while a house is converted (before
:meth:`House.validate` can name the problem); the house is reported as invalid and skipped."""


class FieldError(Exception):
    """A missing or ill-typed field inside one house (turned into a ProcTHORFormatError)."""

    def __init__(self, fld: str, problem: str) -> None:
        super().__init__(f"field {fld}: {problem}")
        self.field = fld
        self.problem = problem


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict):
        raise FieldError(where, f"expected an object, got {type(d).__name__}")
    if key not in d:
        raise FieldError(f"{where}.{key}" if where else key, "missing")
    return d[key]


def _num(d: Any, key: str, where: str) -> float:
    v = _get(d, key, where)
    try:
        ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
    except OverflowError:  # an integer too large for a float
        ok = False
    if not ok:
        raise FieldError(f"{where}.{key}" if where else key, f"expected a finite number, got {_short(v)}")
    return float(v)


def _short(v: Any, limit: int = 80) -> str:
    """``repr(v)``, cut to ``limit`` characters (messages quote values from untrusted files)."""
    r = repr(v)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _list(d: Any, key: str, where: str, default: list[Any] | None = None) -> list[Any]:
    if default is not None and (not isinstance(d, dict) or d.get(key) is None):
        return default
    v = _get(d, key, where)
    if not isinstance(v, list):
        raise FieldError(f"{where}.{key}" if where else key, f"expected a list, got {type(v).__name__}")
    return v


def _str(d: Any, key: str, where: str) -> str:
    v = _get(d, key, where)
    if not isinstance(v, str):
        raise FieldError(f"{where}.{key}" if where else key, f"expected a string, got {_short(v)}")
    return v


def _point(d: Any, where: str) -> tuple[float, float, float]:
    """A ProcTHOR {x, y, z} point in Unity coordinates."""
    return _num(d, "x", where), _num(d, "y", where), _num(d, "z", where)


# --------------------------------------------------------------------------------- geometry
def _rot_x(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def object_box(bbox: XYZ, rotation_deg: XYZ) -> tuple[XYZ, float]:
    """Our box size and yaw for an asset box under a Unity rotation, front on local +x.

    Args:
        bbox: (x, y, z) asset-frame extents in metres, Unity axes (y up); the asset faces +z.
        rotation_deg: Unity Euler angles (x, y, z) in degrees, applied z, then x, then y.

    Returns:
        ``((length, width, height), yaw)``: extents in metres along our local x (the asset's
        forward +z), local y (the asset's -x) and z, and the yaw in radians (CCW from world +x) of
        the local x axis, i.e. the direction the object faces. Without tilt the size is
        ``(bbox z, bbox x, bbox y)`` and ``yaw = pi/2 - radians(rotation y)``.

    A tv 1.2 m wide and 0.1 m deep at rotation.y 90 faces world +x, its 1.2 m along local y:

    >>> size, yaw = object_box((1.2, 0.7, 0.1), (0.0, 90.0, 0.0))
    >>> size, round(math.degrees(yaw), 6)
    ((0.1, 1.2, 0.7), 0.0)
    """
    rx, ry, rz = (math.radians(a) for a in rotation_deg)
    half = np.asarray(bbox, dtype=np.float64)
    if abs(math.sin(rx)) < 1e-9 and abs(math.sin(rz)) < 1e-9:
        ext = half  # upright (or upside down): extents unchanged, exact
    else:
        tilt = _rot_x(rx) @ _rot_z(rz)  # Unity Euler: z first, then x (the yaw comes last)
        ext = np.abs(tilt) @ half
    return (float(ext[2]), float(ext[0]), float(ext[1])), wrap_angle(math.pi / 2.0 - ry)


def agent_yaw(rotation_y_deg: float) -> float:
    """Our yaw (radians, CCW from +x) of a ProcTHOR agent whose Unity rotation.y is given.

    Unity's forward is +z, rotated towards +x by positive angles, so the agent faces
    (sin θ, cos θ) in our x-y plane.

    >>> round(agent_yaw(0.0), 6), round(agent_yaw(90.0), 6), round(agent_yaw(270.0), 6)
    (1.570796, 0.0, -3.141593)
    """
    return wrap_angle(math.pi / 2.0 - math.radians(rotation_y_deg))


def _wall_base(wall: Any, where: str) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """(p0, p1) in our x-y metres and height of a ProcTHOR wall (AI2-THOR's rule: the two lowest
    corners of the polygon, in polygon order)."""
    poly = _list(wall, "polygon", where)
    if len(poly) < 3:
        raise FieldError(f"{where}.polygon", f"needs at least 3 corners, has {len(poly)}")
    pts = [_point(q, f"{where}.polygon[{k}]") for k, q in enumerate(poly)]
    order = sorted(range(len(pts)), key=lambda k: pts[k][1])  # stable: ties keep polygon order
    a, b = pts[order[0]], pts[order[1]]
    height = max(q[1] for q in pts) - min(q[1] for q in pts)
    return np.array([a[0], a[2]]), np.array([b[0], b[2]]), height


@dataclass
class _Face:
    """One wall face while a house is built (mutable scratch, never escapes this module)."""

    id: str
    p0: NDArray[np.float64]
    p1: NDArray[np.float64]
    height: float
    room_id: str
    exterior: bool
    openings: list[Opening] = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))

    @property
    def unit(self) -> NDArray[np.float64]:
        return (self.p1 - self.p0) / max(self.length, 1e-12)

    def offset_of(self, xy: NDArray[np.float64]) -> float:
        return float((xy - self.p0) @ self.unit)


@dataclass
class Counters:
    """What one house's conversion skipped and noted (mutable scratch, read by :mod:`~.load`)."""

    unknown: list[str] = field(default_factory=list)
    small: int = 0
    notes: list[str] = field(default_factory=list)
    bad_objects: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------------- conversion
def _rooms(data: Any, counters: Counters) -> list[Room]:
    rooms: list[Room] = []
    for i, r in enumerate(_list(data, "rooms", "")):
        where = f"rooms[{i}]"
        rid = _str(r, "id", where)
        rtype = _str(r, "roomType", where)
        ours = ROOM_TYPE.get(rtype)
        if ours is None:
            ours = FALLBACK_ROOM_TYPE
            counters.notes.append(f"{where} ({rid}): unknown roomType {rtype!r} loaded as {ours!r}")
        pts = [_point(q, f"{where}.floorPolygon[{k}]") for k, q in enumerate(_list(r, "floorPolygon", where))]
        xy = [(p[0], p[2]) for p in pts]
        if len(xy) > 1 and xy[0] == xy[-1]:
            xy = xy[:-1]
        if len(xy) < 3:  # shapely cannot build the polygon the conversion uses before House.validate
            raise FieldError(f"{where}.floorPolygon", f"needs at least 3 corners, has {len(xy)}")
        rooms.append(Room(rid, ours, tuple(xy)))
    return rooms


def _faces(data: Any) -> dict[str, _Face]:
    faces: dict[str, _Face] = {}
    for i, w in enumerate(_list(data, "walls", "")):
        where = f"walls[{i}]"
        wid = _str(w, "id", where)
        if w.get("empty"):
            continue  # an open connection between rooms: no geometry
        p0, p1, height = _wall_base(w, where)
        rid = w.get("roomId") if isinstance(w.get("roomId"), str) else ""
        faces[wid] = _Face(wid, p0, p1, height, rid, wid.startswith("wall|exterior"))
    return faces


def _face_wall(face: _Face, shapes: dict[str, Polygon], thickness: float) -> Wall:
    """The face as a Wall of ``thickness`` shifted onto its own side of the boundary."""
    u = face.unit
    n = np.array([-u[1], u[0]])
    mid = (face.p0 + face.p1) / 2.0
    probe = Point(*(mid + n * 0.05))
    own = shapes.get(face.room_id)
    if face.exterior:
        inside = any(s.covers(probe) for s in shapes.values())
        side = -1.0 if inside else 1.0  # away from every room
    elif own is not None:
        side = 1.0 if own.covers(probe) else -1.0  # into its own room
    else:
        side = 1.0 if any(s.covers(probe) for s in shapes.values()) else -1.0
    shift = n * side * thickness / 2.0
    start, end = face.p0 + shift, face.p1 + shift
    return Wall(
        id=face.id,
        start=(float(start[0]), float(start[1])),
        end=(float(end[0]), float(end[1])),
        thickness=thickness,
        height=face.height if face.height > 0 else 2.5,
        openings=tuple(sorted(face.openings, key=lambda o: o.start)),
        rooms=(face.room_id,) if face.room_id else (),
    )


def _cut_holes(data: Any, faces: dict[str, _Face], counters: Counters) -> None:
    for key, kind in (("doors", "door"), ("windows", "window")):
        for i, h in enumerate(_list(data, key, "", default=[])):
            where = f"{key}[{i}]"
            hid = _str(h, "id", where)
            wall0 = _str(h, "wall0", where)
            wall1 = h.get("wall1") if isinstance(h.get("wall1"), str) else ""
            room0 = h.get("room0") if isinstance(h.get("room0"), str) else ""
            room1 = h.get("room1") if isinstance(h.get("room1"), str) else ""
            hole = _list(h, "holePolygon", where)
            if len(hole) < 2:
                raise FieldError(f"{where}.holePolygon", f"needs two corners, has {len(hole)}")
            c0 = _point(hole[0], f"{where}.holePolygon[0]")
            c1 = _point(hole[1], f"{where}.holePolygon[1]")
            x0, x1 = sorted((c0[0], c1[0]))
            y0, y1 = sorted((c0[1], c1[1]))
            if kind == "door" and (room0 == room1 or wall1.startswith("wall|exterior")):
                continue  # the front door: kept closed so that the house stays closed
            base = faces.get(wall0)
            if base is None:
                raise FieldError(f"{where}.wall0", f"no wall with id {wall0!r} (or it is an empty wall)")
            a = base.p0 + base.unit * x0
            b = base.p0 + base.unit * x1
            rooms = (room0, room1) if kind == "door" else ()
            for wid in (wall0, wall1):
                face = faces.get(wid)
                if face is None:
                    continue
                s0, s1 = sorted((face.offset_of(a), face.offset_of(b)))
                s0, s1 = max(s0, 0.0), min(s1, face.length)
                if s1 - s0 < 1e-3 or y1 - y0 < 1e-3:
                    counters.notes.append(f"{where} ({hid}): hole misses wall {wid}; not cut there")
                    continue
                face.openings.append(Opening(hid, kind, s0, s1, max(y0, 0.0), y1, rooms))  # type: ignore[arg-type]


class _ObjectReader:
    """The objects of one house, each converted or skipped and counted (scratch, one per house).

    Args:
        assets: the asset table.
        shapes: room id -> floor polygon (our x-y metres).
        config: conversion options.
        counters: where skips and notes are counted.
    """

    def __init__(self, assets: AssetTable, shapes: dict[str, Polygon], config: ProcTHORConfig,
                 counters: Counters) -> None:
        self.assets = assets
        self.room_items = list(shapes.items())
        self.config = config
        self.counters = counters
        self.out: list[HouseObject] = []

    def room_of(self, x: float, y: float) -> str | None:
        """The room covering (x, y), else the nearest within ``room_tolerance`` metres, else None."""
        p = Point(x, y)
        best, dist = None, math.inf
        for rid, s in self.room_items:
            if s.covers(p):
                return rid
            d = s.distance(p)
            if d < dist:
                best, dist = rid, d
        return best if dist <= self.config.room_tolerance else None

    def skip(self, where: str, o: Any, problem: str, what: str = "object") -> None:
        """Count a bad object (or its bad ``children``) with its place and id."""
        oid = o.get("id") if isinstance(o, dict) else None
        label = f"id {_short(oid)}" if oid is not None else "no id"
        self.counters.bad_objects.append(f"{where} ({label}): {what} skipped: {problem}")

    def convert(self, o: Any, where: str) -> HouseObject | None:
        """The object at ``where`` (None: skipped and counted); raises FieldError if malformed."""
        counters, config = self.counters, self.config
        oid = _str(o, "id", where)
        aid = _str(o, "assetId", where)
        pos = _point(_get(o, "position", where), f"{where}.position")
        rot_d = o.get("rotation")
        rot = _point(rot_d, f"{where}.rotation") if rot_d is not None else (0.0, 0.0, 0.0)
        info = self.assets.assets.get(aid)
        if info is None:
            counters.unknown.append(aid)
            return None
        if max(info.bbox) < config.min_object_size:
            counters.small += 1
            return None
        size, yaw = object_box(info.bbox, rot)
        x, y, z = pos[0], pos[2], pos[1]
        if not all(math.isfinite(v) for v in (*size, yaw)) or min(size) <= 0.0:
            raise FieldError(f"{where}.rotation", f"gives a degenerate box {size} (yaw {yaw})")
        bottom = z - size[2] / 2.0
        if bottom < -FLOOR_TOLERANCE_M:
            raise FieldError(f"{where}.position.y", f"box bottom at {bottom:.3f} m is below the floor "
                                                    f"(more than {FLOOR_TOLERANCE_M} m)")
        rid = self.room_of(x, y)
        if rid is None:
            counters.notes.append(f"{where} ({oid}, {aid}): centre ({x:.2f}, {y:.2f}) outside every room; skipped")
            return None
        return HouseObject(
            instance_id=len(self.out) + 1,
            category=category_of(info.object_type),
            center=(x, y, z),
            size=size,
            yaw=yaw,
            room_id=rid,
            name=f"{oid}/{aid}",
        )

    def visit(self, o: Any, where: str) -> None:
        """Read the object at ``where`` and (``include_children``) the objects standing on it, depth first."""
        if not isinstance(o, dict):
            self.skip(where, o, f"expected an object, got {type(o).__name__}")
            return
        try:
            obj = self.convert(o, where)
        except FieldError as e:
            self.skip(where, o, str(e))
            obj = None
        if obj is not None:
            self.out.append(obj)
        if self.config.include_children:
            try:
                children = _list(o, "children", where, default=[])
            except FieldError as e:
                self.skip(f"{where}.children", o, str(e), "children")
                return
            for k, c in enumerate(children):
                self.visit(c, f"{where}.children[{k}]")


def _objects(
    data: Any, assets: AssetTable, shapes: dict[str, Polygon], config: ProcTHORConfig, counters: Counters
) -> list[HouseObject]:
    reader = _ObjectReader(assets, shapes, config, counters)
    for i, o in enumerate(_list(data, "objects", "", default=[])):
        reader.visit(o, f"objects[{i}]")
    return reader.out


def _agent(data: Any) -> Pose2D | None:
    meta = data.get("metadata") if isinstance(data, dict) else None
    agent = meta.get("agent") if isinstance(meta, dict) else None
    if agent is None:
        return None
    pos = _point(_get(agent, "position", "metadata.agent"), "metadata.agent.position")
    rot = _get(agent, "rotation", "metadata.agent")
    return Pose2D(pos[0], pos[2], agent_yaw(_num(rot, "y", "metadata.agent.rotation")))


def convert_house(
    data: Any, assets: AssetTable, house_id: str, config: ProcTHORConfig, source: str
) -> tuple[House, Counters]:
    """One parsed house as an unvalidated :class:`House`, with its counters.

    Raises:
        FieldError: a missing or ill-typed field.
        Exception: one of :data:`GEOMETRY_ERRORS` on geometry shapely cannot use.
    """
    counters = Counters()
    if not isinstance(data, dict):
        raise FieldError("(house)", f"expected a JSON object, got {type(data).__name__}")
    rooms = _rooms(data, counters)
    shapes = {r.id: r.shape() for r in rooms}
    faces = _faces(data)
    _cut_holes(data, faces, counters)
    walls = tuple(_face_wall(f, shapes, config.wall_face_thickness) for f in faces.values())
    objects = tuple(_objects(data, assets, shapes, config, counters))
    try:
        start = _agent(data)
    except FieldError as e:
        counters.notes.append(f"metadata.agent: {e}; start dropped")
        start = None
    if start is not None and not any(s.covers(Point(start.x, start.y)) for s in shapes.values()):
        counters.notes.append(f"metadata.agent: start ({start.x:.2f}, {start.y:.2f}) outside every room; dropped")
        start = None
    house = House(id=house_id, rooms=tuple(rooms), walls=walls, objects=objects, agent_start=start, source=source)
    return house, counters


def house_from_procthor(
    data: Mapping[str, Any],
    assets: AssetTable,
    house_id: str = "procthor",
    config: ProcTHORConfig = ProcTHORConfig(),
    source: str = "",
) -> House:
    """Convert one parsed ProcTHOR house (a JSON object) into a validated :class:`House`.

    Objects with unknown assetIds are skipped silently here (:func:`~semnav.datasets.procthor.load.load_houses` counts them);
    malformed or invalid objects are skipped with a warning naming their source index and id.

    Raises:
        ProcTHORFormatError: a field is missing or ill-typed (the message names it).
        HouseValidationError: the converted house is invalid.
    """
    try:
        house, counters = convert_house(data, assets, house_id, config, source)
    except FieldError as e:
        raise ProcTHORFormatError(f"house {house_id!r}: {e}") from None
    except GEOMETRY_ERRORS as e:
        raise HouseValidationError(house_id, "(house)", f"cannot be converted ({type(e).__name__}: {e})") from None
    for msg in counters.bad_objects:
        logger.warning("house %r: %s", house_id, msg)
    return house.validate()

