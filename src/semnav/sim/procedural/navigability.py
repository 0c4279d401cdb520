"""The navigability rule of procedural rooms, and its repair by dropping furniture.

The agent is a cylinder of radius ``agent_radius``; walls and objects whose bottom is below
``obstacle_max_bottom`` block it. The rule, checked per room in the canonical frame:

1. no furniture inside the clearance zone ``door_clearance`` deep (and 0.1 m wider than the door on
   each side) in front of each door, on both sides of the wall; none in front of a toilet, around a
   table's chairs or between a sofa and the tv opposite it either (keep-out zones, enforced when the
   furniture is placed: :meth:`RoomCtx.fits <semnav.sim.procedural.room.RoomCtx.fits>`);
2. no two floor footprints overlap (touching is allowed); stacked objects lie inside their support
   (also enforced at placement);
3. rasterise the room at ``nav_resolution`` (cells that meet a wall or a footprint are obstacles, door
   holes are open) and threshold the distance to obstacles at clearances from ``agent_radius - 0.02``
   up to ``agent_radius + nav_margin`` plus half a cell diagonal, in 1 cm steps. At every clearance the
   free cells must form ONE 4-connected component holding the approach cells 0.3 m inside every door
   (so there are no cut-off pockets, whatever the exact clearance of a later raster); at the strictest
   one, which guarantees a true clearance of at least ``agent_radius + nav_margin``, every target's
   footprint must lie within ``target_reach`` of it (:class:`RoomRaster`);
4. furniture near the trouble is dropped until 3. holds: distractors first, then pieces carrying
   others, then targets, and the room's defining pieces (bed, toilet, vanity sink, first sofa, dining
   table, office desk, kitchen refrigerator, sink and stove) last; within a class a piece whose removal
   alone repairs the room is preferred, then the latest placed. Objects standing on a dropped piece,
   and chairs belonging to a dropped table or desk, go with it (:func:`enforce_navigability`).

Since every room is connected through its doors and door zones are free on both sides, the whole
house's free floor is one component.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.categories import TARGET_CATEGORIES
from semnav.sim.procedural.geometry import EPS, Rect, expand

if TYPE_CHECKING:
    from semnav.sim.procedural.room import RoomCtx

log = logging.getLogger(__name__)


class RoomRaster:
    """Raster of one room for the generator's navigability rule (canonical frame, cell centres on a regular
    grid). Not the agent's planning grid (:class:`semnav.planning.fields.NavGrid`): a room's clearance
    levels, door approaches and target reach, checked while furnishing."""

    def __init__(self, r: RoomCtx) -> None:
        cfg = r.cfg
        self.res = res = cfg.nav_resolution
        # Clearances checked, loosest first. The strictest (radius + margin + half a cell diagonal) is
        # conservative for this raster; doors and target reach are judged there. Pockets are looked for at
        # every level, since a nook closed at one clearance can be an enclosed island at a slightly smaller one.
        r0, m = cfg.agent_radius, cfg.nav_margin
        top = r0 + m + res * math.sqrt(0.5)
        levels = [r0 - 0.02 + 0.01 * k for k in range(int((top - r0 + 0.02) / 0.01) + 1)] + [top]
        self.clears = tuple(sorted({round(max(v, res), 4) for v in levels}))
        pad = self.clears[-1] + 3 * res
        x0, y0, x1, y1 = r.rect
        self.X0, self.Y0 = x0 - pad, y0 - pad
        nx = int(math.ceil((x1 - x0 + 2 * pad) / res))
        ny = int(math.ceil((y1 - y0 + 2 * pad) / res))
        self.xs = self.X0 + (np.arange(nx) + 0.5) * res
        self.ys = self.Y0 + (np.arange(ny) + 0.5) * res
        ix0, iy0, ix1, iy1 = r.inner
        h = res / 2.0
        inx = (self.xs - h >= ix0 - EPS) & (self.xs + h <= ix1 + EPS)
        iny = (self.ys - h >= iy0 - EPS) & (self.ys + h <= iy1 + EPS)
        free = iny[:, None] & inx[None, :]
        for side, t0, t1 in r.doors:  # door holes lead out through the wall band
            if side in ("S", "N"):
                cols = (self.xs - h >= t0 - EPS) & (self.xs + h <= t1 + EPS)
                rows = self.ys - h < iy0 + EPS if side == "S" else self.ys + h > iy1 - EPS
            else:
                rows = (self.ys - h >= t0 - EPS) & (self.ys + h <= t1 + EPS)
                cols = self.xs - h < ix0 + EPS if side == "W" else self.xs + h > ix1 - EPS
            free |= rows[:, None] & cols[None, :]
        self.base_obstacle = ~free
        self.approach: list[tuple[int, int]] = []
        for side, t0, t1 in r.doors:
            m = (t0 + t1) / 2.0
            d = 0.3
            px, py = {"S": (m, iy0 + d), "N": (m, iy1 - d), "W": (ix0 + d, m), "E": (ix1 - d, m)}[side]
            self.approach.append((int((py - self.Y0) // res), int((px - self.X0) // res)))

    def cells(self, rect: Rect) -> tuple[slice, slice]:
        """Row and column slices of every cell whose square meets ``rect``."""
        c0 = int(math.floor((rect[0] - self.X0) / self.res))
        c1 = int(math.ceil((rect[2] - self.X0) / self.res))
        r0 = int(math.floor((rect[1] - self.Y0) / self.res))
        r1 = int(math.ceil((rect[3] - self.Y0) / self.res))
        return slice(max(r0, 0), max(r1, 0)), slice(max(c0, 0), max(c1, 0))

    def failure(self, r: RoomCtx, exclude: frozenset[int]) -> NDArray[np.bool_] | None:
        """Check the navigability rule for room ``r`` without the pieces in ``exclude``.

        Returns:
            None when the rule holds, else a (rows, cols) bool mask of the trouble: free cells outside
            the doors' component (pockets, cut-off doors), blocked door approaches, unreachable targets.
        """
        obst = self.base_obstacle.copy()
        for k, p in r.pieces.items():
            if k in exclude or p.z0 >= r.cfg.obstacle_max_bottom:
                continue
            rs, cs = self.cells(p.rect)
            obst[rs, cs] = True
        dist = ndimage.distance_transform_edt(~obst) * self.res
        bad = np.zeros(obst.shape, dtype=bool)
        main: NDArray[np.bool_] | None = None
        for clear in self.clears:
            free = dist >= clear
            labels, _ = ndimage.label(free)
            ids = [int(labels[a]) for a in self.approach]
            for a, i in zip(self.approach, ids):
                if i == 0:
                    bad[max(a[0] - 4, 0) : a[0] + 5, max(a[1] - 4, 0) : a[1] + 5] = True
            good = [i for i in ids if i > 0]
            if not good:
                return bad | free
            sizes = np.bincount(labels.ravel())
            keep = max(good, key=lambda i: sizes[i])
            bad |= free & (labels != keep)
            main = labels == keep  # the last (strictest) level decides target reach
        assert main is not None
        rows, cols = np.nonzero(main)
        px, py = self.xs[cols], self.ys[rows]
        for k, p in r.pieces.items():
            if k in exclude or p.category not in TARGET_CATEGORIES:
                continue
            x0, y0, x1, y1 = p.rect
            dx = np.maximum(np.maximum(x0 - px, px - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - py, py - y1), 0.0)
            if not np.any(dx * dx + dy * dy <= r.cfg.target_reach**2):
                rs, cs = self.cells(p.rect)
                bad[rs, cs] = True
        return bad if bad.any() else None

    def near(self, rect: Rect, mask: NDArray[np.bool_], dist: float) -> bool:
        """Whether any cell of ``mask`` lies within ``dist`` of ``rect``."""
        rs, cs = self.cells(expand(rect, dist))
        return bool(mask[rs, cs].any())


def enforce_navigability(r: RoomCtx) -> None:
    """Drop pieces until the room satisfies the navigability rule.

    Each round looks at the pieces near the trouble the check reports; among them it drops the first
    whose removal alone repairs the room, else the lowest-ranked one (distractors before pieces that
    carry others, targets last; later pieces before earlier ones).
    """
    grid = RoomRaster(r)

    def rank(k: int) -> tuple[int, int]:
        group = r.with_children(k)
        if any(r.pieces[c].essential for c in group):
            return (3, -k)
        if any(r.pieces[c].category in TARGET_CATEGORIES for c in group):
            return (2, -k)
        return (1 if len(group) > 1 else 0, -k)

    bad = grid.failure(r, frozenset())
    while bad is not None:
        cands = sorted((k for k, p in r.pieces.items() if p.leader is None or p.detachable), key=rank)
        if not cands:
            raise RuntimeError(f"room {r.id}: navigability rule fails on an empty room (generator bug)")
        near = [k for k in cands if grid.near(r.pieces[k].rect, bad, grid.clears[-1] + 0.1)] or cands
        cls = rank(near[0])[0]
        near = [k for k in near if rank(k)[0] == cls]
        drop = next((k for k in near if grid.failure(r, frozenset(r.with_children(k))) is None), near[0])
        log.debug("room %s: dropping %s for navigability", r.id, [r.pieces[k].name for k in r.with_children(drop)])
        r.remove(drop)
        bad = grid.failure(r, frozenset())
