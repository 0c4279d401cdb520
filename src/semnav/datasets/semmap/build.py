"""One floor's map as a built world: objects, walls and room (see the package docstring), and how well it matches."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.datasets.semmap.maps import (
    CELL_M,
    CHANNEL_CATEGORY,
    EDGE_PULL,
    N_CHANNELS,
    SEMEXP_GOALS,
    SEMEXP_OTHERS,
    FloorMap,
)
from semnav.datatypes import AGENT_RADIUS_M, wrap_angle
from semnav.errors import ConfigError
from semnav.sim.house import House, HouseObject, Room, Wall
from semnav.sim.occupancy import OccupancyConfig, OccupancyGrid, build_occupancy


# ---------------------------------------------------------------------------------------- conversion
@dataclass(frozen=True)
class Placement:
    """How objects of one category stand in the built world.

    Attributes:
        height: box height, metres.
        long_axis: ``"x"``: the box's longer side is its local x (bed, toilet: length from head to foot);
            ``"y"``: its local y (sofa, tv: the front is a long side); ``""``: either.
        faces_floor: the object has a front (local +x), turned towards the most open floor.
        on_top: stands on the highest object whose cells it shares (a book on a table), else on the floor.
        raised_bottom: when most of its cells are navigable in channel 0, its box bottom (metres) instead of
            the floor (a wall-mounted tv, which does not block the robot); None: never raised.
        raised_height: box height when raised, metres.
    """

    height: float
    long_axis: str = ""
    faces_floor: bool = False
    on_top: bool = False
    raised_bottom: float | None = None
    raised_height: float = 0.6


PLACEMENTS: Mapping[str, Placement] = MappingProxyType({
    "chair": Placement(0.9, "", faces_floor=True),
    "sofa": Placement(0.8, "y", faces_floor=True),
    "plant": Placement(0.9),
    "bed": Placement(0.6, "x", faces_floor=True),
    "toilet": Placement(0.7, "x", faces_floor=True),
    # a floor-standing tv: screen on a foot and post, top at 1.05 m (the renderer draws the foot and post
    # for a tv that reaches the floor); over navigable floor it hangs on the wall, 1.1 to 1.7 m
    "tv_monitor": Placement(1.05, "y", faces_floor=True, raised_bottom=1.1, raised_height=0.6),
    "table": Placement(0.75),
    "stove": Placement(0.9, faces_floor=True),
    "sink": Placement(0.9, faces_floor=True),
    "refrigerator": Placement(1.8, faces_floor=True),
    "book": Placement(0.25, on_top=True),
    "alarm_clock": Placement(0.3, on_top=True),
    "vase": Placement(0.35, on_top=True),
    "cup": Placement(0.12, on_top=True),
    "bottle": Placement(0.3, on_top=True),
})
"""Category -> :class:`Placement` (heights are typical sizes; the maps hold none)."""


@dataclass(frozen=True)
class SemMapConfig:
    """How a semantic map becomes a house, and how its episodes are imported.

    Attributes:
        agent_radius: metres; walls start where a cell centre is farther than this plus half a cell from the
            closed channel 0. Channel 0 already keeps the agent's clearance; our occupancy grid inflates
            every obstacle by ``sim.agent_radius`` again, so with the two equal the built world's navigable
            cells are channel 0's. Keep it equal to ``sim.agent_radius`` (0.18, Habitat's).
        object_clearance: metres around every object cell kept free of walls (less than ``agent_radius``,
            so that no navigable pocket opens behind an object).
        closing_cells: radius in cells of the square closing (dilation, then erosion) of channel 0's
            point sampling (2: SemExp's 2-cell dilation, followed by the matching erosion).
        min_object_cells: connected components of an object channel with fewer cells are noise, dropped.
        min_wall_cells: solid islands (8-connected) of fewer cells are not made walls (specks between
            objects and channel 0's clearance band).
        separator_dot: cosine below which the directions to the nearest floor of two neighbouring cells
            make them a separator (:func:`separators`), walled even when it lies nearer than a radius to
            channel 0 (thin walls, pillars).
        wall_height: metres; walls and the ceiling.
        margin: metres of solid border kept around the floor's cells.
        snap_start: metres; the least snap (see :attr:`snap_radius`).
        navmesh_radius: metres, the agent radius the navigation mesh was built with that drew channel 0 and
            the episode starts (habitat-sim's default ``NavMeshSettings.agent_radius``, 0.1 m, unless the
            split's meshes were recomputed for another): a start lies at least this far from every wall
            and object the mesh saw, and so at most ``agent_radius - navmesh_radius`` nearer to one than
            our robot may stand.
        floor_tolerance: metres; an episode whose start height differs from its floor's ``floor_height``
            by more is skipped.

    Raises:
        ConfigError: a negative distance, a non-positive height, an object clearance not below the radius.
    """

    agent_radius: float = AGENT_RADIUS_M
    object_clearance: float = 0.10
    closing_cells: int = 2
    min_object_cells: int = 4
    min_wall_cells: int = 4
    separator_dot: float = -0.5
    wall_height: float = 2.5
    margin: float = 0.5
    snap_start: float = 0.10
    navmesh_radius: float = 0.10
    floor_tolerance: float = 1.0

    @property
    def snap_radius(self) -> float:
        """Metres: an episode start off our navigable cells moves to the nearest navigable cell centre within
        this distance (counted in ``import.json``), else the episode is skipped. The clearance rule: the
        navigation mesh let the start lie ``navmesh_radius`` from a wall or object, our robot needs
        ``agent_radius``, so the nearest place it may stand is at most ``agent_radius - navmesh_radius``
        away, plus a cell of our grid's rounding: ``max(snap_start, agent_radius - navmesh_radius + 0.05)``
        (0.13 m with the defaults)."""
        return max(self.snap_start, self.agent_radius - self.navmesh_radius + CELL_M)

    def __post_init__(self) -> None:
        lengths = {"agent_radius": self.agent_radius, "object_clearance": self.object_clearance, "margin": self.margin,
                   "snap_start": self.snap_start, "navmesh_radius": self.navmesh_radius,
                   "floor_tolerance": self.floor_tolerance}
        for name, v in lengths.items():
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"SemMapConfig.{name} must be a finite number >= 0 metres, got {v}")
        if not (math.isfinite(self.wall_height) and self.wall_height > 0):
            raise ConfigError(f"SemMapConfig.wall_height must be positive, got {self.wall_height}")
        if self.object_clearance >= self.agent_radius + CELL_M / 2 and self.agent_radius > 0:
            raise ConfigError(f"SemMapConfig.object_clearance ({self.object_clearance} m) must be less than agent_radius "
                              f"+ half a cell ({self.agent_radius + CELL_M / 2} m), or pockets open behind objects")
        if not -1.0 <= self.separator_dot <= 0.0:
            raise ConfigError(f"SemMapConfig.separator_dot must lie in [-1, 0], got {self.separator_dot}")
        if self.closing_cells < 0 or self.min_object_cells < 1 or self.min_wall_cells < 1:
            raise ConfigError("SemMapConfig: closing_cells must be >= 0, min_object_cells and min_wall_cells >= 1")


@dataclass(frozen=True, eq=False)
class FloorBuild:
    """A built floor and what it was built from.

    Attributes:
        house: the validated house.
        navigable: (H, W) bool, the closed channel 0 (the navigable reference), map cells.
        solid: (H, W) bool, the cells made walls (map cells; off-map border cells are solid too, not shown).
        object_cells: (H, W) bool, cells of the kept object components.
        dropped_components: object components dropped as smaller than ``min_object_cells``.
        build_s: seconds the conversion took.
    """

    house: House
    navigable: NDArray[np.bool_]
    solid: NDArray[np.bool_]
    object_cells: NDArray[np.bool_]
    dropped_components: int
    build_s: float


def closed_navigable(fm: FloorMap, closing_cells: int = 2) -> NDArray[np.bool_]:
    """(H, W) bool: channel 0 closed by a square of radius ``closing_cells`` (off-map cells count as empty)."""
    nav = fm.sem_map[0]
    if closing_cells <= 0:
        return nav.copy()
    k = closing_cells
    pad = np.pad(nav, 2 * k)
    st = np.ones((2 * k + 1, 2 * k + 1), dtype=bool)
    closed = ndimage.binary_erosion(ndimage.binary_dilation(pad, st), st, border_value=0)
    return np.asarray(closed[2 * k: -2 * k, 2 * k: -2 * k] | nav)


def solid_rectangles(mask: NDArray[np.bool_], uniform_far_sides: bool = False) -> list[tuple[int, int, int, int]]:
    """Cover a boolean grid's True cells with disjoint rectangles.

    Runs of each row are merged with the identical runs of the rows below, so straight walls (either
    direction) and empty regions become one rectangle each and a staircase one per step.

    Args:
        mask: (H, W) bool.
        uniform_far_sides: also split runs where the row above changes and keep rectangles apart whose
            next column differs, so that beyond each rectangle's far sides (row ``r1``, column ``c1``) the
            cells are all True or all False.

    Returns:
        ``(r0, r1, c0, c1)`` per rectangle: rows ``r0 <= r < r1``, columns ``c0 <= c < c1``.

    >>> solid_rectangles(np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1]], dtype=bool))
    [(0, 2, 0, 2), (2, 3, 1, 3)]
    >>> solid_rectangles(np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1]], dtype=bool), uniform_far_sides=True)
    [(0, 1, 0, 2), (1, 2, 0, 1), (1, 2, 1, 2), (2, 3, 1, 3)]
    """
    m = np.asarray(mask, dtype=bool)
    h, w = m.shape
    pad = np.zeros((h, w + 2), dtype=np.int8)
    pad[:, 1:-1] = m
    edges = np.diff(pad, axis=1)
    open_rects: dict[tuple[int, int, bool], int] = {}
    out: list[tuple[int, int, int, int]] = []
    for r in range(h):
        starts = np.flatnonzero(edges[r] == 1).tolist()
        ends = np.flatnonzero(edges[r] == -1).tolist()
        pieces: set[tuple[int, int, bool]] = set()
        above = m[r + 1] if r + 1 < h else np.zeros(w, dtype=bool)
        for s0, e0 in zip(starts, ends):
            cuts = [s0, e0]
            if uniform_far_sides:
                cuts[1:1] = (s0 + 1 + np.flatnonzero(above[s0 + 1: e0] != above[s0: e0 - 1])).tolist()
            for a0, b0 in zip(cuts[:-1], cuts[1:]):
                pieces.add((a0, b0, uniform_far_sides and b0 < w and bool(m[r, b0])))
        for key in [k for k in open_rects if k not in pieces]:
            out.append((open_rects.pop(key), r, key[0], key[1]))
        for key in pieces:
            open_rects.setdefault(key, r)
    for key, r0 in open_rects.items():
        out.append((r0, h, key[0], key[1]))
    return sorted(out)


def separators(navigable: NDArray[np.bool_], max_dot: float = -0.5) -> NDArray[np.bool_]:
    """(H, W) bool: the cells along the middle of every non-navigable strip that parts navigable floor.

    A cell off ``navigable`` is on a separator when the directions to the nearest navigable cell from it
    and from one of its eight neighbours point apart (cosine below ``max_dot``): the nearest floor
    switches sides there, as across a wall between two rooms or around a pillar, not along a wall's face
    or into a room's corner (90 degrees). Both cells of each such pair are marked, so a separator is a
    line two cells thick without gaps. Walls placed one agent radius beyond channel 0 leave a strip
    narrower than two radii empty; these cells wall it, so that the robot cannot walk through it.
    """
    nav = np.asarray(navigable, dtype=bool)
    if nav.all() or not nav.any():
        return np.zeros(nav.shape, dtype=bool)
    _, (ri, ci) = ndimage.distance_transform_edt(~nav, return_indices=True)
    rows, cols = np.indices(nav.shape)
    vr, vc = (ri - rows).astype(np.float64), (ci - cols).astype(np.float64)
    norm = np.hypot(vr, vc)
    off = norm > 0
    norm[~off] = 1.0
    ur, uc = vr / norm, vc / norm
    out = np.zeros(nav.shape, dtype=bool)
    h, w = nav.shape
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, h - dr), slice(max(-dc, 0), w - max(dc, 0)))
        b = (slice(dr, h), slice(max(dc, 0), w - max(-dc, 0)))
        apart = off[a] & off[b] & (ur[a] * ur[b] + uc[a] * uc[b] < max_dot)
        out[a] |= apart
        out[b] |= apart
    return out


def _front_score(nav: NDArray[np.bool_], fm: FloorMap, centre: NDArray[np.float64], ex: NDArray[np.float64],
                 hx: float, hy: float) -> int:
    """How many navigable cells lie in a 0.6 m strip beyond the box face that local +x = ``ex`` points out of."""
    ey = np.array([-ex[1], ex[0]])
    t = np.arange(0.1, 0.65, 0.1)
    s = np.linspace(-0.9, 0.9, 7) * hy
    pts = centre + ex * (hx + t[:, None, None]) + ey * s[None, :, None]
    cells = fm.cell_of(pts.reshape(-1, 2))
    h, w = nav.shape
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
    return int(nav[cells[ok, 0], cells[ok, 1]].sum())


def _box_of_cells(cells: NDArray[np.int64], fm: FloorMap) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """Minimum-area rectangle over the cells' corners: world centre (2,), unit side directions u (2,), and
    the metres along u and along its left normal v."""
    r, c = cells[:, 0].astype(np.float32), cells[:, 1].astype(np.float32)
    corners = np.concatenate([np.stack([c + dc, r + dr], axis=1) for dr in (0, 1) for dc in (0, 1)])
    (cx, cy), (w, h), angle = cv2.minAreaRect(corners)
    ox, oy = fm.origin
    a = math.radians(angle)
    u = np.array([math.cos(a), math.sin(a)])
    return np.array([ox + cx * CELL_M, oy + cy * CELL_M]), u, float(w) * CELL_M, float(h) * CELL_M


def _place(category: str, centre: NDArray[np.float64], u: NDArray[np.float64], a: float, b: float,
           nav: NDArray[np.bool_], fm: FloorMap, place: Placement) -> tuple[float, float, float]:
    """(length, width, yaw) of an object's box whose rectangle has side ``a`` along ``u`` and ``b`` along its normal."""
    v = np.array([-u[1], u[0]])
    cands = [(u, a, b), (v, b, a), (-u, a, b), (-v, b, a)]  # (local +x, length, width)
    if place.long_axis == "x":
        cands = [k for k in cands if k[1] >= k[2] - 1e-9]
    elif place.long_axis == "y":
        cands = [k for k in cands if k[1] <= k[2] + 1e-9]
    elif not place.faces_floor:
        cands = [k for k in cands if k[1] >= k[2] - 1e-9][:1]
    if place.faces_floor and len(cands) > 1:
        scores = [_front_score(nav, fm, centre, ex, length / 2.0, width / 2.0) for ex, length, width in cands]
        ex, length, width = cands[int(np.argmax(scores))]
    else:
        ex, length, width = cands[0]
    return length, width, wrap_angle(math.atan2(float(ex[1]), float(ex[0])))


def _objects(fm: FloorMap, nav: NDArray[np.bool_], config: SemMapConfig, room_id: str
             ) -> tuple[list[HouseObject], NDArray[np.bool_], int]:
    """The objects of a floor, the mask of their cells and the number of components dropped as noise."""
    objects: list[HouseObject] = []
    top = np.zeros(fm.shape)  # metres: the highest box top placed over each cell so far
    kept = np.zeros(fm.shape, dtype=bool)
    dropped = 0
    eight = np.ones((3, 3), dtype=bool)
    order = sorted(range(1, N_CHANNELS), key=lambda ch: PLACEMENTS[CHANNEL_CATEGORY[ch]].on_top)  # supports first
    for ch in order:
        category = CHANNEL_CATEGORY[ch]
        place = PLACEMENTS[category]
        labels, n = ndimage.label(fm.sem_map[ch], structure=eight)
        if n == 0:
            continue
        slices = ndimage.find_objects(labels)
        name = (SEMEXP_GOALS + SEMEXP_OTHERS)[ch - 1]
        for k, sl in enumerate(slices):
            if sl is None:
                continue
            local = labels[sl] == k + 1
            if int(local.sum()) < config.min_object_cells:
                dropped += 1
                continue
            cells = np.argwhere(local) + np.array([sl[0].start, sl[1].start])
            centre, u, a, b = _box_of_cells(cells, fm)
            length, width, yaw = _place(category, centre, u, a - 2 * EDGE_PULL, b - 2 * EDGE_PULL, nav, fm, place)
            bottom, height = 0.0, place.height
            if place.on_top:
                bottom = float(top[sl][local].max())
            elif place.raised_bottom is not None and nav[sl][local].mean() > 0.5:
                bottom, height = place.raised_bottom, place.raised_height
            objects.append(HouseObject(instance_id=len(objects) + 1, category=category,
                                       center=(float(centre[0]), float(centre[1]), bottom + height / 2.0),
                                       size=(length, width, height), yaw=yaw, room_id=room_id, name=f"{name}#{k}"))
            top[sl] = np.where(local, np.maximum(top[sl], bottom + height), top[sl])
            kept[sl] |= local
    return objects, kept, dropped


def _wall_boxes(solid: NDArray[np.bool_]) -> list[tuple[int, int, int, int, bool, bool]]:
    """Rectangles of the solid cells and which far sides to pull in: ``(r0, r1, c0, c1, pull_right, pull_top)``.

    The occupancy grid's rasteriser (OpenCV) also fills the cells a polygon's far edges (+x, +y) touch: a
    wall ending on a cell edge would take one more column or row. A far side is pulled in by
    :data:`EDGE_PULL` where the cells beyond it are free (all of them: the rectangles are split so), and
    left touching its neighbour where they are solid, so that no crack opens between two walls. A
    rectangle whose far corner touches a free cell diagonally (an inner corner) has its corner cell split
    off and pulled in on both sides: the slits that leaves end in solid walls, 5 cm deep.
    """
    h, w = solid.shape
    out: list[tuple[int, int, int, int, bool, bool]] = []
    for ra, rb, ca, cb in solid_rectangles(solid, uniform_far_sides=True):
        right = cb < w and not solid[ra, cb]
        top = rb < h and not solid[rb, ca]
        if right or top or rb >= h or cb >= w or solid[rb, cb]:
            out.append((ra, rb, ca, cb, right, top))
            continue
        if cb - 1 > ca:
            out.append((ra, rb, ca, cb - 1, False, False))
        if rb - 1 > ra:
            out.append((ra, rb - 1, cb - 1, cb, False, False))
        out.append((rb - 1, rb, cb - 1, cb, True, True))
    return out


def build_floor(fm: FloorMap, config: SemMapConfig = SemMapConfig()) -> FloorBuild:
    """Build the house of one floor (see the module docstring for the rules).

    Raises:
        HouseValidationError: the built house is invalid (should not happen for a map that loaded).
    """
    t0 = time.perf_counter()
    h, w = fm.shape
    nav = closed_navigable(fm, config.closing_cells)
    room_id = "floor"
    objects, obj_cells, dropped = _objects(fm, nav, config, room_id)
    reach = config.agent_radius + CELL_M / 2.0
    pad = int(math.ceil((reach + config.margin) / CELL_M)) + 1
    big_nav = np.pad(nav, pad)
    big_obj = np.pad(obj_cells, pad)
    d_nav = ndimage.distance_transform_edt(~big_nav) * CELL_M
    d_obj = ndimage.distance_transform_edt(~big_obj) * CELL_M if big_obj.any() else np.full(big_nav.shape, np.inf)
    solid_big = (d_nav > reach + 1e-9) & (d_obj > config.object_clearance + 1e-9)
    if config.min_wall_cells > 1:  # specks left between objects and the floor's clearance band are no walls
        labels, n = ndimage.label(solid_big, structure=np.ones((3, 3), dtype=bool))
        if n:
            sizes = np.bincount(labels.ravel())
            small = sizes < config.min_wall_cells
            small[0] = False
            solid_big &= ~small[labels]
    sep = separators(big_nav, config.separator_dot) & ~big_obj
    if sep.any():  # only the separators of strips our grid would let the robot through (not a gap between objects)
        clear = ndimage.distance_transform_edt(~(solid_big | big_obj)) * CELL_M
        labels, n = ndimage.label(sep, structure=np.ones((3, 3), dtype=bool))
        leaky = np.zeros(n + 1, dtype=bool)
        leaky[np.unique(labels[sep & (clear > reach)])] = True
        leaky[0] = False
        solid_big |= leaky[labels]
    # the room: the floor's cells (navigable or object) grown by the walls' reach and the margin
    rows, cols = np.nonzero(big_nav | big_obj)
    r0, r1 = max(int(rows.min()) - pad + 1, 0), min(int(rows.max()) + pad, big_nav.shape[0])
    c0, c1 = max(int(cols.min()) - pad + 1, 0), min(int(cols.max()) + pad, big_nav.shape[1])
    crop = solid_big[r0:r1, c0:c1]
    ox, oy = fm.origin
    x0, y0 = ox + (c0 - pad) * CELL_M, oy + (r0 - pad) * CELL_M
    x1, y1 = ox + (c1 - pad) * CELL_M, oy + (r1 - pad) * CELL_M
    room = Room(room_id, "living_room", ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
    walls: list[Wall] = []
    ch, cw = crop.shape
    for ra, rb, ca, cb, right, top in _wall_boxes(crop):
        xa, xb = x0 + ca * CELL_M, x0 + cb * CELL_M - (EDGE_PULL if right else 0.0)
        ya, yb = y0 + ra * CELL_M, y0 + rb * CELL_M - (EDGE_PULL if top else 0.0)
        if xb - xa >= yb - ya:
            ym = (ya + yb) / 2.0
            start, end, thick = (xa, ym), (xb, ym), yb - ya
        else:
            xm = (xa + xb) / 2.0
            start, end, thick = (xm, ya), (xm, yb), xb - xa
        walls.append(Wall(f"w{len(walls)}", start, end, thickness=thick, height=config.wall_height, rooms=(room_id,)))
    house = House(id=fm.house_id, rooms=(room,), walls=tuple(walls), objects=tuple(objects), agent_start=None,
                  source=f"{fm.source}:{fm.house_id}").validate()
    solid = solid_big[pad: pad + h, pad: pad + w]
    return FloorBuild(house, nav, solid, obj_cells, dropped, time.perf_counter() - t0)


def house_from_floor(fm: FloorMap, config: SemMapConfig = SemMapConfig()) -> House:
    """The :class:`House` of one floor (:func:`build_floor` without the masks)."""
    return build_floor(fm, config).house


@dataclass(frozen=True)
class Agreement:
    """How well our navigable cells match the closed channel 0, over the map's cells.

    Attributes:
        iou: |ours & map| / |ours | map|.
        precision: fraction of our navigable cells that are navigable in the map.
        recall: fraction of the map's navigable cells navigable in ours.
        raw_recall: fraction of channel 0's own (unclosed) cells navigable in ours.
        ours: our navigable cells; reference: the map's (closed).
    """

    iou: float
    precision: float
    recall: float
    raw_recall: float
    ours: int
    reference: int


def navigable_on_map(fm: FloorMap, grid: OccupancyGrid) -> NDArray[np.bool_]:
    """(H, W) bool: our grid's navigability at the centre of every map cell."""
    h, w = fm.shape
    rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    return grid.is_navigable(fm.cell_centres(np.stack([rr, cc], axis=-1)))


def navigable_agreement(fm: FloorMap, house: House, occupancy: OccupancyConfig = OccupancyConfig(),
                        closing_cells: int = 2, grid: OccupancyGrid | None = None) -> Agreement:
    """Compare our simulator's navigable grid of ``house`` with the floor's closed channel 0."""
    g = grid if grid is not None else build_occupancy(house, occupancy)
    ours = navigable_on_map(fm, g)
    ref = closed_navigable(fm, closing_cells)
    inter, union = int((ours & ref).sum()), int((ours | ref).sum())
    raw = fm.sem_map[0]
    return Agreement(iou=inter / max(union, 1), precision=inter / max(int(ours.sum()), 1),
                     recall=inter / max(int(ref.sum()), 1), raw_recall=int((ours & raw).sum()) / max(int(raw.sum()), 1),
                     ours=int(ours.sum()), reference=int(ref.sum()))

