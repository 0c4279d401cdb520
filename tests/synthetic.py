"""Synthetic depth: exact ray casting of axis-aligned boxes over a floor, for tests and benchmarks.

A test fixture, not part of the package: import it as ``tests.synthetic`` (the tests run with the
repository root on the path; ``benchmarks/bench_mapping.py`` puts it there).

Scenes are given directly in the agent's **episode frame** (x forward at the start, y left, z up,
metres; floor at z = 0). The camera follows :mod:`semnav.mapping.projection` exactly (pinhole,
pixel centres at ``u + 0.5``, pitch 0, ``height_m`` above the floor, Z-depth), so maps built from
these images have hand-checkable answers.

Also here: :func:`grid_house`, a 3 x 3 grid of rooms with doors and furniture, and
:func:`loop_poses`, a walk around its outer ring with Habitat's discrete actions (0.25 m steps,
30 deg turns), used by the mapping tests and by ``semnav bench mapping --source synthetic``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, Observation, Pose2D
from semnav.mapping.projection import normalize_depth


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the episode frame, metres: ``[x0, x1] x [y0, y1] x [z0, z1]``."""

    x0: float
    y0: float
    x1: float
    y1: float
    z0: float = 0.0
    z1: float = 2.5

    def __post_init__(self) -> None:
        if not (self.x0 < self.x1 and self.y0 < self.y1 and self.z0 < self.z1):
            raise ValueError(f"degenerate box {self}")


@dataclass(frozen=True)
class BoxScene:
    """Boxes over an optional floor (z = 0) and an optional ceiling.

    Attributes:
        boxes: the solid boxes (walls are tall thin boxes).
        floor: whether a floor plane at z = 0 exists.
        ceiling_m: height of a ceiling plane in metres, or None for none.
    """

    boxes: tuple[Box, ...] = ()
    floor: bool = True
    ceiling_m: float | None = None


def _interval(
    num_lo: NDArray[np.float64], num_hi: NDArray[np.float64], den: NDArray[np.floating[Any]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Solve ``num_lo <= t * den <= num_hi`` for t, elementwise: (t_min, t_max), empty if t_min > t_max."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = num_lo / den
        t2 = num_hi / den
    lo = np.minimum(t1, t2)
    hi = np.maximum(t1, t2)
    zero = den == 0.0
    inside = (num_lo <= 0.0) & (num_hi >= 0.0)
    lo = np.where(zero, np.where(inside, -np.inf, np.inf), lo)
    hi = np.where(zero, np.where(inside, np.inf, -np.inf), hi)
    return lo, hi


def render_metric_depth(
    scene: BoxScene, camera: CameraSpec, pose: Pose2D, far_m: float = math.inf
) -> NDArray[np.float32]:
    """Ray-cast a scene: (H, W) float32 metric Z-depth, ``inf`` where nothing is hit.

    Args:
        scene: boxes and planes, episode frame.
        camera: the camera (its ``height_m`` above the floor at the agent's position).
        pose: agent pose in the episode frame.
        far_m: boxes entirely beyond this Z-depth are skipped (reported as ``inf``).
    """
    w, h = camera.width, camera.height
    a = (np.arange(w) + 0.5 - camera.cx) / camera.fx  # X / Z per column
    b = (np.arange(h) + 0.5 - camera.cy) / camera.fy  # Y / Z per row (down positive)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx = c + a * s  # floor-plane displacement per unit Z-depth, per column
    dy = s - a * c
    zc = camera.height_m
    depth = np.full((h, w), np.inf, dtype=np.float64)
    if scene.floor:
        with np.errstate(divide="ignore"):
            t_floor = np.where(b > 0.0, zc / b, np.inf)
        depth = np.minimum(depth, t_floor[:, None])
    if scene.ceiling_m is not None:
        with np.errstate(divide="ignore"):
            t_ceil = np.where(b < 0.0, (scene.ceiling_m - zc) / -b, np.inf)
        depth = np.minimum(depth, t_ceil[:, None])
    for box in scene.boxes:
        xl, xh = _interval(np.full(w, box.x0 - pose.x), np.full(w, box.x1 - pose.x), dx)
        yl, yh = _interval(np.full(w, box.y0 - pose.y), np.full(w, box.y1 - pose.y), dy)
        t_in = np.maximum(np.maximum(xl, yl), 0.0)
        t_out = np.minimum(xh, yh)
        cols = np.nonzero((t_in <= t_out) & (t_in <= far_m))[0]
        if cols.size == 0:
            continue
        u0, u1 = int(cols[0]), int(cols[-1]) + 1
        # height(t) = zc - b t must lie in [z0, z1]  <=>  zc - z1 <= b t <= zc - z0
        vl, vh = _interval(np.full(h, zc - box.z1), np.full(h, zc - box.z0), b)
        lo = np.maximum(t_in[None, u0:u1], vl[:, None])
        hi = np.minimum(t_out[None, u0:u1], vh[:, None])
        hit = np.where(lo <= hi, lo, np.inf)
        depth[:, u0:u1] = np.minimum(depth[:, u0:u1], hit)
    return depth.astype(np.float32)


def render_depth(scene: BoxScene, camera: CameraSpec, pose: Pose2D) -> NDArray[np.float32]:
    """Habitat-normalised (H, W, 1) float32 depth of ``scene`` seen from ``pose``."""
    return normalize_depth(render_metric_depth(scene, camera, pose, far_m=camera.max_depth), camera)


def make_observation(depth: NDArray[np.float32], pose: Pose2D, rgb: NDArray[np.uint8] | None = None) -> Observation:
    """An :class:`Observation` carrying ``depth`` at episode-frame ``pose`` (gps = [x, -y], compass = yaw).

    ``rgb`` defaults to a black image of the depth's size.
    """
    if rgb is None:
        rgb = np.zeros((depth.shape[0], depth.shape[1], 3), dtype=np.uint8)
    return Observation(
        rgb=rgb,
        depth=depth,
        gps=np.array([pose.x, -pose.y], dtype=np.float32),
        compass=np.array([pose.yaw], dtype=np.float32),
        objectgoal=np.zeros(1, dtype=np.int64),
    )


def grid_house(
    rooms: int = 3,
    room_m: float = 6.5,
    door_m: float = 1.0,
    wall_m: float = 0.1,
    height_m: float = 2.5,
    seed: int = 0,
) -> BoxScene:
    """A square house of ``rooms x rooms`` rooms with furniture; the start (0, 0) is room (0, 0)'s centre.

    Adjacent rooms on the outer ring are joined by a ``door_m`` wide door centred on their shared
    wall; the centre room (if any) has one door. Each room gets 2-4 furniture boxes in its corners
    (0.4 - 1.8 m tall), clear of the lines joining room centres and doors.

    Args:
        rooms: rooms per side.
        room_m: room side in metres (wall centre to wall centre).
        door_m: door width in metres.
        wall_m: wall thickness in metres.
        height_m: wall height in metres.
        seed: furniture layout seed.
    """
    rng = np.random.default_rng(seed)
    off = -room_m / 2.0  # world coordinate of the house's low corner
    half = wall_m / 2.0
    cycle = ring_rooms(rooms)
    doors: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    for i, r in enumerate(cycle):
        nxt = cycle[(i + 1) % len(cycle)]
        doors.add((min(r, nxt), max(r, nxt)))
    if rooms >= 3:
        mid = (rooms // 2, rooms // 2)
        doors.add(((mid[0], mid[1] - 1), mid))
    boxes: list[Box] = []
    # Walls perpendicular to x (at x = off + k * room_m), split by doors.
    for k in range(rooms + 1):
        x = off + k * room_m
        for j in range(rooms):
            y0, y1 = off + j * room_m, off + (j + 1) * room_m
            door = 0 < k < rooms and ((k - 1, j), (k, j)) in doors
            boxes.extend(_wall_pieces(x - half, x + half, y0 - half, y1 + half, door, door_m, "y", height_m))
    for k in range(rooms + 1):
        y = off + k * room_m
        for i in range(rooms):
            x0, x1 = off + i * room_m, off + (i + 1) * room_m
            door = 0 < k < rooms and ((i, k - 1), (i, k)) in doors
            boxes.extend(_wall_pieces(x0 - half, x1 + half, y - half, y + half, door, door_m, "x", height_m))
    heights = (0.4, 0.5, 0.75, 0.9, 1.8)
    for i in range(rooms):
        for j in range(rooms):
            x0, y0 = off + i * room_m, off + j * room_m
            corners = rng.permutation(4)[: int(rng.integers(2, 5))]
            for corner in corners:
                sx, sy = rng.uniform(0.5, 1.5, size=2)
                zt = float(rng.choice(heights))
                cx0 = x0 + half + 0.3 if corner in (0, 1) else x0 + room_m - half - 0.3 - sx
                cy0 = y0 + half + 0.3 if corner in (0, 2) else y0 + room_m - half - 0.3 - sy
                boxes.append(Box(cx0, cy0, cx0 + sx, cy0 + sy, 0.0, zt))
    return BoxScene(tuple(boxes), floor=True, ceiling_m=height_m)


def _wall_pieces(
    x0: float, x1: float, y0: float, y1: float, door: bool, door_m: float, along: str, height: float
) -> list[Box]:
    if not door:
        return [Box(x0, y0, x1, y1, 0.0, height)]
    if along == "y":
        m = (y0 + y1) / 2.0
        return [Box(x0, y0, x1, m - door_m / 2, 0.0, height), Box(x0, m + door_m / 2, x1, y1, 0.0, height)]
    m = (x0 + x1) / 2.0
    return [Box(x0, y0, m - door_m / 2, y1, 0.0, height), Box(m + door_m / 2, y0, x1, y1, 0.0, height)]


def ring_rooms(rooms: int) -> list[tuple[int, int]]:
    """The outer ring of a ``rooms x rooms`` grid as (i along x, j along y), counter-clockwise from (0, 0)."""
    if rooms == 1:
        return [(0, 0)]
    out = [(i, 0) for i in range(rooms)]
    out += [(rooms - 1, j) for j in range(1, rooms)]
    out += [(i, rooms - 1) for i in range(rooms - 2, -1, -1)]
    out += [(0, j) for j in range(rooms - 2, 0, -1)]
    return out


def loop_poses(
    steps: int, rooms: int = 3, room_m: float = 6.5, step_m: float = 0.25, turn_deg: float = 30.0
) -> Iterator[Pose2D]:
    """Poses of an agent that spins once in place, then walks around the ring of :func:`grid_house`.

    The agent starts at (0, 0) facing +x, turns left 360 deg in ``turn_deg`` steps, then moves
    between room centres (through the doors) with MOVE_FORWARD of ``step_m`` and in-place turns of
    ``turn_deg``, repeating the loop. ``room_m`` must be a multiple of ``step_m``.

    Yields:
        ``steps`` poses (episode frame), one per action, starting with the initial pose.
    """
    per_room = round(room_m / step_m)
    if abs(per_room * step_m - room_m) > 1e-9:
        raise ValueError(f"room_m ({room_m}) must be a multiple of step_m ({step_m})")
    turn = math.radians(turn_deg)
    n_turn = round(2 * math.pi / turn)
    x, y, k = 0.0, 0.0, 0  # k: heading in turn units
    count = 0

    def pose() -> Pose2D:
        return Pose2D(x, y, (k * turn + math.pi) % (2 * math.pi) - math.pi)

    yield pose()
    count += 1
    for _ in range(n_turn):
        if count >= steps:
            return
        k += 1
        yield pose()
        count += 1
    cycle = ring_rooms(rooms)
    while True:
        for idx in range(len(cycle)):
            a, b = cycle[idx], cycle[(idx + 1) % len(cycle)]
            want = round(math.atan2(b[1] - a[1], b[0] - a[0]) / turn)
            while (k - want) % n_turn != 0:
                if count >= steps:
                    return
                diff = (want - k) % n_turn
                k += 1 if diff <= n_turn // 2 else -1
                yield pose()
                count += 1
            for _ in range(per_room):
                if count >= steps:
                    return
                x += step_m * round(math.cos(k * turn), 9)
                y += step_m * round(math.sin(k * turn), 9)
                yield pose()
                count += 1
