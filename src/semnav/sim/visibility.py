"""Line of sight in 3D against the geometry the renderer draws (simulator side only).

The scene is a set of **oriented boxes** in the world frame (x-y floor plane, z up, metres; yaw in
radians about +z, counter-clockwise from +x):

* every solid piece of every wall (:meth:`~semnav.sim.house.Wall.solid_pieces`: door and window
  holes are open, sills and lintels are solid);
* every part the renderer draws for every object (:func:`~semnav.sim.object_parts.object_parts`: a
  table is a top on four legs, not a solid block; prisms and blobs are taken as the boxes they are
  inscribed in, so they block a little more than the pixels they cover).

Floors and ceilings are not boxes: every ray used here runs between the floor and the ceiling.

A camera point **sees** an object when, for some sample point inside one of the object's parts, the
segment from the camera to the sample crosses no box of any other owner and the sample lies in the
camera's view after turning to face the object (Habitat's view-point rule: face the object's centre,
look straight, 30 degrees down and 30 degrees up). The object's own parts never block it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.errors import ConfigError
from semnav.sim.house import House, HouseObject
from semnav.sim.object_parts import object_parts

_PAIR_BUDGET = 1 << 14
"""Most (ray, box) pairs tested in one numpy pass (bounds the temporaries to a few MB)."""

# Sample points of one part, as fractions of its half-size along local (x, y, z), in the order they
# are tried: the top, the centre, the four sides, four upper and four lower corners, the bottom.
# Face points at 0.8 and corner points at 0.5 lie inside the box and inside the ellipsoid or prism
# inscribed in it (0.5^2 * 3 < 1; a six-sided prism's apothem is 0.87 of its radius).
_PART_SAMPLES = np.array(
    [[0.0, 0.0, 0.8], [0.0, 0.0, 0.0],
     [0.8, 0.0, 0.0], [-0.8, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, -0.8, 0.0],
     [0.5, 0.5, 0.5], [-0.5, 0.5, 0.5], [0.5, -0.5, 0.5], [-0.5, -0.5, 0.5],
     [0.5, 0.5, -0.5], [-0.5, 0.5, -0.5], [0.5, -0.5, -0.5], [-0.5, -0.5, -0.5],
     [0.0, 0.0, -0.8]],
    dtype=np.float64,
)


@dataclass(frozen=True)
class VisibilityConfig:
    """How view points test visibility (``--set sim.visibility.<key>=...``; the camera height is
    ``sim.camera_height``, handed to :class:`VisibilityScene` on its own).

    Attributes:
        hfov_deg: horizontal field of view, degrees (79).
        vfov_deg: vertical field of view, degrees (63.4 for 79 degrees over a 640x480 image).
        tilts_deg: camera pitches tried at each point, degrees, up positive. Habitat's view-point
            generator renders each candidate looking straight, down and up by its 30 degree tilt step.
        min_part_extent: a part carries sample points only if at least two of its three sizes reach
            this many metres (legs, stems and handles do not; a tabletop or a screen does). An
            object with no such part samples all its parts.
        max_samples: at most this many sample points per object (the first samples of every part
            come first, then the next ones).
        min_overlap: a ray is blocked by a box only if it runs at least this many metres inside it
            (grazing a face, or ending on a support's top face, does not block).
    """

    hfov_deg: float = 79.0
    vfov_deg: float = 63.4
    tilts_deg: tuple[float, ...] = (-30.0, 0.0, 30.0)
    min_part_extent: float = 0.05
    max_samples: int = 64
    min_overlap: float = 1e-3

    def __post_init__(self) -> None:
        if not (0 < self.hfov_deg < 180 and 0 < self.vfov_deg < 180):
            raise ConfigError(f"VisibilityConfig: fields of view must lie in (0, 180) degrees, got "
                              f"{self.hfov_deg}, {self.vfov_deg}")
        if not self.tilts_deg:
            raise ConfigError("VisibilityConfig.tilts_deg needs at least one pitch")
        if self.max_samples < 1:
            raise ConfigError(f"VisibilityConfig.max_samples must be >= 1, got {self.max_samples}")


@dataclass(frozen=True, eq=False)
class BoxSet:
    """Oriented boxes (rotated about +z only), world frame, metres.

    Attributes:
        center: (B, 3) box centres.
        half: (B, 3) half-sizes along the box's local x, local y and z.
        cos: (B,) cosine of each box's yaw.
        sin: (B,) sine of each box's yaw.
        owner: (B,) int64 instance id of the object the box belongs to, 0 for walls.
        lo: (B, 3) world axis-aligned bounds (min corner), for culling.
        hi: (B, 3) world axis-aligned bounds (max corner).
    """

    center: NDArray[np.float64]
    half: NDArray[np.float64]
    cos: NDArray[np.float64]
    sin: NDArray[np.float64]
    owner: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    @staticmethod
    def from_arrays(center: NDArray[np.floating], half: NDArray[np.floating], yaw: NDArray[np.floating],
                    owner: NDArray[np.integer]) -> BoxSet:
        """Boxes from (B, 3) centres, (B, 3) half-sizes, (B,) yaws in radians and (B,) owners."""
        c = np.asarray(center, dtype=np.float64).reshape(-1, 3)
        h = np.asarray(half, dtype=np.float64).reshape(-1, 3)
        y = np.asarray(yaw, dtype=np.float64).reshape(-1)
        co, si = np.cos(y), np.sin(y)
        ex = np.abs(co) * h[:, 0] + np.abs(si) * h[:, 1]
        ey = np.abs(si) * h[:, 0] + np.abs(co) * h[:, 1]
        ext = np.stack([ex, ey, h[:, 2]], axis=1)
        return BoxSet(c, h, co, si, np.asarray(owner, dtype=np.int64).reshape(-1), c - ext, c + ext)

    def __len__(self) -> int:
        return len(self.center)

    def subset(self, keep: NDArray[np.bool_] | NDArray[np.intp]) -> BoxSet:
        """The boxes selected by a (B,) mask or an index array."""
        return BoxSet(self.center[keep], self.half[keep], self.cos[keep], self.sin[keep], self.owner[keep],
                      self.lo[keep], self.hi[keep])

    def overlapping(self, lo: NDArray[np.floating], hi: NDArray[np.floating]) -> NDArray[np.bool_]:
        """(B,) whether each box's world bounds overlap the axis-aligned box [lo, hi] (3,) metres."""
        return np.all((self.lo <= np.asarray(hi)) & (self.hi >= np.asarray(lo)), axis=1)


def object_boxes(obj: HouseObject) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World centres (P, 3) and half-sizes (P, 3) of the parts the renderer draws for ``obj``.

    The parts share the object's yaw. Degenerate parts (a zero size) are left out, as the renderer does.
    """
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    centers: list[NDArray[np.float64]] = []
    halves: list[NDArray[np.float64]] = []
    for p in object_parts(obj):
        lo, hi = np.array(p.lo, dtype=np.float64), np.array(p.hi, dtype=np.float64)
        if np.any(hi - lo <= 1e-6):
            continue
        m = (lo + hi) / 2.0
        centers.append(np.array([obj.center[0] + c * m[0] - s * m[1], obj.center[1] + s * m[0] + c * m[1],
                                 obj.z_min + m[2]]))
        halves.append((hi - lo) / 2.0)
    if not centers:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.array(centers), np.array(halves)


def house_boxes(house: House) -> BoxSet:
    """Every wall piece (owner 0) and every drawn object part (owner = instance id) of ``house``."""
    centers: list[NDArray[np.float64]] = []
    halves: list[NDArray[np.float64]] = []
    yaws: list[float] = []
    owners: list[int] = []
    for w in house.walls:
        p0, u = np.asarray(w.start, dtype=np.float64), w.direction
        yaw = math.atan2(float(u[1]), float(u[0]))
        for s0, s1, z0, z1 in w.solid_pieces():
            xy = p0 + u * (s0 + s1) / 2.0
            centers.append(np.array([xy[0], xy[1], (z0 + z1) / 2.0]))
            halves.append(np.array([(s1 - s0) / 2.0, w.thickness / 2.0, (z1 - z0) / 2.0]))
            yaws.append(yaw)
            owners.append(0)
    for ob in house.objects:
        c, h = object_boxes(ob)
        centers.extend(c)
        halves.extend(h)
        yaws.extend([ob.yaw] * len(c))
        owners.extend([ob.instance_id] * len(c))
    if not centers:
        return BoxSet.from_arrays(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64))
    return BoxSet.from_arrays(np.array(centers), np.array(halves), np.array(yaws), np.array(owners))


def segments_blocked(a: NDArray[np.floating], b: NDArray[np.floating], boxes: BoxSet,
                     min_overlap: float = 1e-3) -> NDArray[np.bool_]:
    """Whether each segment ``a[i] -> b[i]`` ((R, 3) world metres) runs through some box.

    A segment is blocked when it runs more than ``min_overlap`` metres inside a box (slab test in
    each box's frame). Boxes are culled by their world bounds against each batch of segments.

    Returns:
        (R,) bool.
    """
    a = np.asarray(a, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 3)
    out = np.zeros(len(a), dtype=bool)
    if len(a) == 0 or len(boxes) == 0:
        return out
    lo_all, hi_all = np.minimum(a, b), np.maximum(a, b)
    near = boxes.subset(boxes.overlapping(lo_all.min(axis=0), hi_all.max(axis=0)))
    if len(near) == 0:
        return out
    step = max(1, _PAIR_BUDGET // len(near))
    for i in range(0, len(a), step):
        sl = slice(i, i + step)
        bx = near.subset(near.overlapping(lo_all[sl].min(axis=0), hi_all[sl].max(axis=0)))
        if len(bx) == 0:
            continue
        out[sl] = _slab_hits(a[sl], b[sl], bx, min_overlap)
    return out


def _slab_hits(a: NDArray[np.float64], b: NDArray[np.float64], bx: BoxSet, min_overlap: float) -> NDArray[np.bool_]:
    """(R,) whether segments a->b overlap some box of ``bx`` by more than ``min_overlap`` metres."""
    d = b - a
    length = np.linalg.norm(d, axis=1)
    rx = a[:, None, 0] - bx.center[None, :, 0]
    ry = a[:, None, 1] - bx.center[None, :, 1]
    ox = bx.cos * rx + bx.sin * ry
    oy = -bx.sin * rx + bx.cos * ry
    oz = a[:, None, 2] - bx.center[None, :, 2]
    dx = bx.cos * d[:, None, 0] + bx.sin * d[:, None, 1]
    dy = -bx.sin * d[:, None, 0] + bx.cos * d[:, None, 1]
    dz = np.broadcast_to(d[:, None, 2], ox.shape)
    t0 = np.zeros(ox.shape)
    t1 = np.ones(ox.shape)
    for o, dd, h in ((ox, dx, bx.half[:, 0]), (oy, dy, bx.half[:, 1]), (oz, dz, bx.half[:, 2])):
        safe = np.where(np.abs(dd) < 1e-12, 1e-12, dd)
        inv = 1.0 / safe
        ta = (-h - o) * inv
        tb = (h - o) * inv
        np.maximum(t0, np.minimum(ta, tb), out=t0)
        np.minimum(t1, np.maximum(ta, tb), out=t1)
    overlap = (t1 - t0) * length[:, None]
    return np.any(overlap > min_overlap, axis=1)


def object_samples(obj: HouseObject, config: VisibilityConfig = VisibilityConfig()) -> NDArray[np.float64]:
    """(M, 3) world points inside the parts of ``obj`` that visibility rays aim at, best first.

    Parts are taken largest first; every part's first sample (its upper face) comes before any
    part's second. Parts thinner than :attr:`VisibilityConfig.min_part_extent` in two of their three
    sizes carry no samples unless the object has no other part.
    """
    centers, halves = object_boxes(obj)
    if len(centers) == 0:  # nothing drawn: the box itself
        centers = np.array([[obj.center[0], obj.center[1], obj.center[2]]])
        halves = np.array(obj.size, dtype=np.float64).reshape(1, 3) / 2.0
    big = np.sum(2.0 * halves >= config.min_part_extent, axis=1) >= 2
    if big.any():
        centers, halves = centers[big], halves[big]
    order = np.argsort(-np.prod(halves, axis=1), kind="stable")
    centers, halves = centers[order], halves[order]
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    local = _PART_SAMPLES[:, None, :] * halves[None, :, :]  # (K, P, 3): sample-major, then parts
    wx = c * local[..., 0] - s * local[..., 1]
    wy = s * local[..., 0] + c * local[..., 1]
    pts = np.stack([wx, wy, local[..., 2]], axis=-1) + centers[None, :, :]
    return pts.reshape(-1, 3)[: config.max_samples]


def in_view(cams: NDArray[np.floating], samples: NDArray[np.floating], target_xy: NDArray[np.floating],
            config: VisibilityConfig = VisibilityConfig()) -> NDArray[np.bool_]:
    """(N, M) whether sample ``j`` lies in the view of camera ``i`` turned towards ``target_xy``.

    Each camera (N, 3) world metres yaws to face ``target_xy`` (2,) (the object's centre) and tries
    every pitch of :attr:`VisibilityConfig.tilts_deg`; a sample (M, 3) is in view if it lies in
    front of the camera within both half fields of view for one of them.
    """
    cams = np.asarray(cams, dtype=np.float64).reshape(-1, 3)
    samples = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    face = np.asarray(target_xy, dtype=np.float64)[None, :] - cams[:, :2]
    norm = np.linalg.norm(face, axis=1, keepdims=True)
    face = np.where(norm > 1e-9, face / np.maximum(norm, 1e-9), np.array([[1.0, 0.0]]))
    v = samples[None, :, :] - cams[:, None, :]
    fwd = v[..., 0] * face[:, None, 0] + v[..., 1] * face[:, None, 1]
    left = -v[..., 0] * face[:, None, 1] + v[..., 1] * face[:, None, 0]
    up = v[..., 2]
    th = math.tan(math.radians(config.hfov_deg) / 2.0)
    tv = math.tan(math.radians(config.vfov_deg) / 2.0)
    out = np.zeros(fwd.shape, dtype=bool)
    for p in config.tilts_deg:
        cp, sp = math.cos(math.radians(p)), math.sin(math.radians(p))
        f = fwd * cp + up * sp
        u = -fwd * sp + up * cp
        out |= (f > 1e-6) & (np.abs(left) <= th * f) & (np.abs(u) <= tv * f)
    return out


def sees(cams: NDArray[np.floating], samples: NDArray[np.floating], target_xy: NDArray[np.floating], boxes: BoxSet,
         config: VisibilityConfig = VisibilityConfig(), single: int = 4) -> NDArray[np.bool_]:
    """(N,) whether each camera point (N, 3) sees some sample (M, 3) past ``boxes``.

    ``boxes`` must not hold the target's own parts. Samples are tried in their order: the first
    ``single`` one at a time (most cameras see one of them), then in rounds of 2, 4, 8, ... samples;
    a camera stops being tested once it sees one.
    """
    cams = np.asarray(cams, dtype=np.float64).reshape(-1, 3)
    samples = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    seen = np.zeros(len(cams), dtype=bool)
    todo = np.arange(len(cams))
    j, size = 0, 1
    while j < len(samples) and len(todo) > 0:
        cols = np.arange(j, min(j + size, len(samples)))
        j += len(cols)
        if j >= single:
            size *= 2
        vis = in_view(cams[todo], samples[cols], target_xy, config)
        ci, sj = np.nonzero(vis)
        if len(ci) == 0:
            continue
        blocked = segments_blocked(cams[todo[ci]], samples[cols[sj]], boxes, config.min_overlap)
        hit = np.zeros(len(todo), dtype=bool)
        hit[ci[~blocked]] = True
        seen[todo[hit]] = True
        todo = todo[~hit]
    return seen


class VisibilityScene:
    """A house's occluding boxes, built once, and the view-point test of its objects.

    Args:
        house: the house (world frame, metres).
        config: visibility settings.
        camera_height: camera above the floor, metres (> 0; Habitat ObjectNav: 0.88).
    """

    def __init__(self, house: House, config: VisibilityConfig = VisibilityConfig(), camera_height: float = 0.88) -> None:
        if not camera_height > 0:
            raise ConfigError(f"camera_height must be > 0 metres, got {camera_height}")
        self.house_id = house.id
        self.config = config
        self.camera_height = camera_height
        self.boxes = house_boxes(house)

    def occluders_for(self, obj: HouseObject) -> BoxSet:
        """Every box except the parts of ``obj`` itself."""
        return self.boxes.subset(self.boxes.owner != obj.instance_id)

    def sees(self, cams_xy: NDArray[np.floating], obj: HouseObject) -> NDArray[np.bool_]:
        """(N,) whether a camera at :attr:`camera_height` above each (N, 2) world
        point (metres) sees ``obj``."""
        xy = np.asarray(cams_xy, dtype=np.float64).reshape(-1, 2)
        cams = np.column_stack([xy, np.full(len(xy), self.camera_height)])
        return sees(cams, object_samples(obj, self.config), np.array(obj.center[:2]), self.occluders_for(obj),
                    self.config)


def footprint_distance(obj: HouseObject, xy: NDArray[np.floating]) -> NDArray[np.float64]:
    """Horizontal distance in metres from world points (..., 2) to ``obj``'s footprint rectangle
    (0 inside it): the distance to its box measured in the floor plane, as Habitat measures a view
    point's distance to the object's oriented box at the box's own height."""
    p = np.asarray(xy, dtype=np.float64) - np.asarray(obj.center[:2])
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    lx = c * p[..., 0] + s * p[..., 1]
    ly = -s * p[..., 0] + c * p[..., 1]
    ex = np.maximum(np.abs(lx) - obj.size[0] / 2.0, 0.0)
    ey = np.maximum(np.abs(ly) - obj.size[1] / 2.0, 0.0)
    return np.hypot(ex, ey)


__all__ = [
    "BoxSet", "VisibilityConfig", "VisibilityScene", "footprint_distance", "house_boxes", "in_view",
    "object_boxes", "object_samples", "sees", "segments_blocked",
]
