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

Objects are drawn from :func:`semnav.sim.object_parts.object_parts` (their local frame, front at
local +x, is documented there); colours and patterns come from :mod:`semnav.sim.mesh_style`.

Labels: each vertex carries its (semantic id, instance id, room index) triple. Door-hole side faces (jambs, lintel underside) carry
``door_frame``; window-hole side faces (jambs, sill, head) carry ``window``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, Point

from semnav.categories import SEMANTIC_ID
from semnav.sim.house import House, HouseObject, Wall
from semnav.sim.mesh_style import (
    CEILING,
    DOOR_FRAME,
    EXTERIOR_WALL,
    FLOOR_STYLE,
    PATTERN_CARPET,
    PATTERN_CHECKER,
    PATTERN_PLAIN,
    PATTERN_SCREEN,
    PATTERN_TILE,
    PATTERN_UNLIT,
    PATTERN_WALL,
    PATTERN_WOOD,
    RGB,
    WALL_PAINT,
    WINDOW_FRAME,
)
from semnav.sim.object_parts import object_parts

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
