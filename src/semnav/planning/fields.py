"""One navigation grid and its distance fields, shared by the frontier planner and the path follower.

Per planning step the agent builds one :class:`NavGrid` (where the robot's centre may go, at
planning resolution) and one :class:`DistanceField` per frontier goal region on it. The fields give
the planner its robot -> frontier and frontier -> frontier distances, and the chosen frontier's
field is the one the follower descends. So a frontier the planner calls reachable is, by
construction, one the follower has a path to: same cells, same rule, same numbers.

Grid rule (documented once, here and in :meth:`semnav.mapping.grid.GridFrame.coarsen`):

* the caller gives a fine (rows, cols) bool ``traversable`` layer on a
  :class:`~semnav.mapping.grid.GridFrame` (the agent uses its explored-and-navigable cells, bridged
  into navigable unknown cells by a couple of cells; see ``SemNavAgent``);
* the layer is cropped to the bounding box of its True cells and of the cells that must be kept
  (robot, goals) plus a margin, and block-downsampled with the ANY rule by an integer factor onto
  the global lattice (:meth:`GridFrame.coarsen`);
* the robot's cell and the goal cells are traversable by definition;
* fields are fast-marching distances (:func:`semnav.geometry.fmm.distance_from`) in metres over
  4-connected coarse cells, 0 on the goal cells, inf where the goal cannot be reached;
* optional *slow* cells (the map's margin: passable, but closer than the robot radius to an
  obstacle; see :mod:`semnav.mapping.obstacle`) cost ``slow_cost`` metres per metre: a coarse cell
  is slow when all its traversable fine cells are (the ANY rule again, for the fast ones). Paths
  then keep full clearance where they can and squeeze through a narrow door only when it is the way;
  field values are then metres of travel cost, equal to metres on paths that never squeeze.

All points are (x, y) metres in the episode frame; cells are (row, col) of the named frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from semnav.geometry.fmm import FOUR, distance_from
from semnav.mapping.grid import GridFrame, Window
from semnav.plans import DistanceMatrix

_NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
_STEP_LEN = np.hypot(_NEIGHBOURS[:, 0], _NEIGHBOURS[:, 1])


@dataclass(frozen=True, eq=False)
class NavGrid:
    """Traversable cells at planning resolution (see the module docstring).

    Attributes:
        fine: the fine frame the grid was built from (the map's frame).
        frame: the coarse frame (cropped; cells ``factor`` times larger, global lattice).
        factor: coarse cell side / fine cell side.
        free: (rows, cols) bool coarse traversable cells on ``frame``.
        speed: None (every cell costs its length) or (rows, cols) float64 in (0, 1]: 1 / cost per
            metre of each coarse cell (1 / ``slow_cost`` on slow cells).
    """

    fine: GridFrame
    frame: GridFrame
    factor: int
    free: NDArray[np.bool_]
    speed: NDArray[np.float64] | None = None

    @staticmethod
    def build(fine: GridFrame, traversable: NDArray[np.bool_], factor: int,
              keep: NDArray[np.bool_] | None = None, keep_xy: ArrayLike | None = None,
              margin_cells: int = 2, keep_radius_m: float = 0.0,
              slow: NDArray[np.bool_] | None = None, slow_cost: float = 1.0) -> NavGrid:
        """Crop, coarsen (ANY) and force the cells of ``keep_xy`` traversable.

        Args:
            fine: the fine frame.
            traversable: (rows, cols) bool on ``fine``.
            factor: integer coarsening factor >= 1.
            keep: optional (rows, cols) bool fine cells the crop must include (goal regions; they
                become traversable only in their own field, see :meth:`field`).
            keep_xy: optional (k, 2) metres, points whose cells are traversable (the robot).
            margin_cells: fine cells of margin around the cropped box.
            keep_radius_m: the cells within this many metres of each ``keep_xy`` point are
                traversable too (the robot's own footprint: where it stands is passable, even when
                a new obstacle reading inflates over it).
            slow: optional (rows, cols) bool fine cells that cost ``slow_cost`` metres per metre.
            slow_cost: >= 1.
        """
        if not (math.isfinite(slow_cost) and slow_cost >= 1.0):
            raise ValueError(f"slow_cost must be >= 1, got {slow_cost}")
        trav = np.asarray(traversable, dtype=np.bool_)
        if trav.shape != fine.shape:
            raise ValueError(f"traversable must be {fine.shape}, got {trav.shape}")
        pts = np.zeros((0, 2)) if keep_xy is None else np.asarray(keep_xy, dtype=np.float64).reshape(-1, 2)
        rc = fine.world_to_cell(pts)
        inside = fine.contains(rc)
        if not inside.all():
            raise ValueError(f"points {pts[~inside].tolist()[:3]} lie outside the map frame")
        must = np.zeros(fine.shape, dtype=np.bool_)
        must[rc[:, 0], rc[:, 1]] = True
        if keep_radius_m > 0:
            for p in pts:
                win, m = fine.disk(p, keep_radius_m)
                if not win.empty:
                    must[win.slices] |= m
        anything = trav | must
        if keep is not None:
            anything = anything | np.asarray(keep, dtype=np.bool_)
        if not anything.any():
            raise ValueError("nothing is traversable")
        rows = np.flatnonzero(anything.any(axis=1))
        cols = np.flatnonzero(anything.any(axis=0))
        win = Window(int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1).expanded(margin_cells, fine)
        sub = fine.window(win)
        frame, free = sub.coarsen(trav[win.slices], factor)
        _, must_c = sub.coarsen(must[win.slices], factor)
        free = free | must_c
        speed = None
        if slow is not None and slow_cost > 1.0:
            _, fast = sub.coarsen((trav & ~np.asarray(slow, dtype=np.bool_))[win.slices], factor)
            speed = np.where(fast | must_c, 1.0, 1.0 / slow_cost)
        return NavGrid(fine=fine, frame=frame, factor=int(factor), free=free, speed=speed)

    def cell(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Coarse (row, col) of episode-frame points (..., 2) metres (may lie outside the grid)."""
        return self.frame.world_to_cell(xy)

    def coarse_mask(self, fine_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """A fine (rows, cols) bool layer on :attr:`fine` as coarse cells of this grid (ANY rule)."""
        out = np.zeros(self.frame.shape, dtype=np.bool_)
        rc = np.argwhere(np.asarray(fine_mask, dtype=np.bool_))
        if rc.shape[0] == 0:
            return out
        c = self.cell(self.fine.cell_to_world(rc))
        ok = self.frame.contains(c)
        out[c[ok, 0], c[ok, 1]] = True
        return out

    def field(self, goal: NDArray[np.bool_]) -> DistanceField:
        """The distance field to the coarse ``goal`` cells ((rows, cols) bool on :attr:`frame`).

        Goal cells count as traversable. Cells not connected (4-neighbours) to a goal are inf.
        With :attr:`speed`, values are travel costs (metres, slow cells weighted).
        """
        gl = np.asarray(goal, dtype=np.bool_)
        if gl.shape != self.frame.shape:
            raise ValueError(f"goal must be {self.frame.shape}, got {gl.shape}")
        dist = distance_from(gl, self.free | gl, self.frame.res, speed=self.speed, connectivity=4)
        return DistanceField(self, dist)


@dataclass(frozen=True, eq=False)
class DistanceField:
    """Geodesic metres to a goal region over a :class:`NavGrid`.

    Attributes:
        grid: the grid.
        dist: (rows, cols) float64 metres on ``grid.frame``; 0 on the goal, inf where unreachable.
    """

    grid: NavGrid
    dist: NDArray[np.float64]

    def at(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Distances in metres at episode-frame points (..., 2); inf outside the grid."""
        p = np.asarray(xy, dtype=np.float64)
        c = self.grid.cell(p.reshape(-1, 2))
        ok = self.grid.frame.contains(c)
        out = np.full(ok.shape, np.inf)
        out[ok] = self.dist[c[ok, 0], c[ok, 1]]
        return out.reshape(p.shape[:-1])

    def value(self, xy: ArrayLike) -> float:
        """Distance in metres at one point (x, y) (inf outside the grid or unreachable)."""
        return float(self.at(np.asarray(xy, dtype=np.float64).reshape(2)))

    def descend(self, xy: ArrayLike, max_steps: int) -> NDArray[np.float64]:
        """(K, 2) metres: cell centres of a steepest-descent path from ``xy`` toward the goal.

        Starts at the point's cell; stops at the goal, at a local minimum or after ``max_steps``
        coarse steps (8-connected).
        """
        fr = self.grid.frame
        cur = fr.world_to_cell(np.asarray(xy, dtype=np.float64).reshape(2))
        if not fr.contains(cur) or not math.isfinite(self.dist[cur[0], cur[1]]):
            return np.zeros((0, 2))
        h, w = self.dist.shape
        steps = [cur.copy()]
        for _ in range(max_steps):
            here = self.dist[cur[0], cur[1]]
            if here <= 0.0:
                break
            nb = cur[None, :] + _NEIGHBOURS
            ok = (nb[:, 0] >= 0) & (nb[:, 0] < h) & (nb[:, 1] >= 0) & (nb[:, 1] < w)
            vals = np.full(len(nb), np.inf)
            vals[ok] = self.dist[nb[ok, 0], nb[ok, 1]]
            slope = (here - vals) / _STEP_LEN
            k = int(np.argmax(slope))
            if not slope[k] > 0:
                break
            cur = nb[k]
            steps.append(cur.copy())
        return fr.cell_to_world(np.array(steps))




def goal_disk(grid: NavGrid, center_xy: ArrayLike, radius_m: float) -> NDArray[np.bool_]:
    """Coarse cells of ``grid`` holding any fine cell whose centre is within ``radius_m`` of a point.

    At least the point's own coarse cell (when it lies on the grid), so a goal always exists.
    """
    win, m = grid.fine.disk(center_xy, radius_m)
    return _coarse_goal(grid, win, m, center_xy)


def _coarse_goal(grid: NavGrid, win: Window, fine_mask: NDArray[np.bool_], center_xy: ArrayLike) -> NDArray[np.bool_]:
    """The coarse cells of ``grid`` holding a fine cell of ``fine_mask`` (a window ``win`` of ``grid.fine``), and
    the coarse cell of ``center_xy`` (when it lies on the grid)."""
    out = np.zeros(grid.frame.shape, dtype=np.bool_)
    if not win.empty and fine_mask.any():
        rc = np.argwhere(fine_mask) + np.array([win.r0, win.c0])
        c = grid.cell(grid.fine.cell_to_world(rc))
        ok = grid.frame.contains(c)
        out[c[ok, 0], c[ok, 1]] = True
    c0 = grid.cell(np.asarray(center_xy, dtype=np.float64).reshape(2))
    if grid.frame.contains(c0):
        out[c0[0], c0[1]] = True
    return out


def connected_goal(grid: NavGrid, center_xy: ArrayLike, radius_m: float, passable: NDArray[np.bool_]
                   ) -> NDArray[np.bool_]:
    """:func:`goal_disk` cut to the part of the disk reachable from its centre without leaving ``passable``.

    ``passable`` is a (rows, cols) bool layer on ``grid.fine`` (the map's navigable cells: free and unknown
    cells, not the inflated obstacles): the fine cells of the disk 8-connected to the centre's cell through
    it, as coarse cells, and the centre's own coarse cell. So a frontier's goal region never reaches
    through a wall to cells on its other side, which the robot may then walk to (the field says they are
    the goal) and never stand on (they lie in the wall's inflation). With the centre's cell not passable,
    the plain disk.
    """
    fine = grid.fine
    win, m = fine.disk(center_xy, radius_m)
    c = fine.world_to_cell(np.asarray(center_xy, dtype=np.float64).reshape(2))
    if win.empty or not fine.contains(c) or not passable[c[0], c[1]]:
        return goal_disk(grid, center_xy, radius_m)
    part = m & np.asarray(passable[win.slices], dtype=np.bool_)
    lab, _ = ndimage.label(part, structure=np.ones((3, 3), dtype=bool))
    return _coarse_goal(grid, win, lab == lab[c[0] - win.r0, c[1] - win.c0], center_xy)


def frontier_fields(grid: NavGrid, robot_xy: ArrayLike, goals: list[NDArray[np.bool_]],
                    symmetrize: bool = True) -> tuple[DistanceMatrix, list[DistanceField]]:
    """Robot -> goal and goal -> goal distances from one field per goal region.

    Args:
        grid: the navigation grid of this planning step.
        robot_xy: (2,) metres, episode frame.
        goals: n coarse (rows, cols) bool goal regions on ``grid.frame`` (e.g. :func:`goal_disk`).
        symmetrize: average the goal -> goal matrix with its transpose (FMM is not exactly symmetric).

    Returns:
        (distances over the reachable goals, their fields in the same order). ``[i, j]`` of the
        goal -> goal matrix is the walk from (the nearest cell of) region i into region j.
    """
    fields = [grid.field(g) for g in goals]
    n = len(goals)
    robot = np.array([f.value(robot_xy) for f in fields]) if n else np.zeros(0)
    reachable = np.isfinite(robot)
    kept = np.flatnonzero(reachable).astype(np.int64)
    m = kept.shape[0]
    between = np.zeros((m, m))
    cells = {int(i): np.flatnonzero(goals[i]) for i in kept}  # flat indices of each kept region
    rims: dict[int, NDArray[np.intp]] = {}
    for b, j in enumerate(kept):
        d = fields[j].dist.reshape(-1)  # distance to region j ...
        for a, i in enumerate(kept):
            if a == b:
                continue
            v = float(d[cells[int(i)]].min())  # ... from region i
            if not math.isfinite(v):
                # region i lies in unknown cells that only its own field may cross: start from the
                # traversable cells at its rim (finite, as i and j are both reachable from the robot)
                if int(i) not in rims:
                    rims[int(i)] = np.flatnonzero(ndimage.binary_dilation(goals[i], structure=FOUR))
                v = float(d[rims[int(i)]].min())
            between[a, b] = v
    if symmetrize and m:
        between = 0.5 * (between + between.T)
    np.fill_diagonal(between, 0.0)
    dm = DistanceMatrix(robot[kept].astype(np.float64), between, reachable, kept,
                        tuple(int(i) for i in np.flatnonzero(~reachable)))
    return dm, [fields[i] for i in kept]


__all__ = ["DistanceField", "NavGrid", "connected_goal", "frontier_fields", "goal_disk"]
