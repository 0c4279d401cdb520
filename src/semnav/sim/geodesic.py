"""Ground-truth goals: success regions ("view points") and geodesic distance fields.

A target instance's success region is the set of its **view points**, as Habitat's ObjectNav
datasets define them: navigable cells whose centre lies within ``success_distance`` metres of the
object's box, measured in the floor plane, from which a camera at camera height sees the object in
3D past the geometry the renderer draws (walls, and the parts of every other object, its supporting
furniture included; see :mod:`semnav.sim.visibility`). A plant on a dresser or a tv on a stand is
seen over the furniture it stands on. ``docs/success-regions.md`` compares this with habitat-lab.

The pre-3D rule (distance to the footprint cells, 2D line of sight through ``grid.view_blocker``)
is kept as :func:`footprint_success_region`: the episode sampler still draws starts with it, so
that seeded episode sets stay the same.

Geodesic distances are fast-marching distances over navigable cells
(:func:`semnav.geometry.fmm.distance_from`; 8-connected components, measured to the edge of the
view points: the nearest point from which the goal region is entered).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.errors import EpisodeSamplingError
from semnav.geometry.fmm import distance_from
from semnav.sim.house import House, HouseObject
from semnav.sim.occupancy import OccupancyGrid, object_footprint_mask
from semnav.sim.visibility import VisibilityConfig, VisibilityScene, footprint_distance


def distance_field(grid: OccupancyGrid, sources: NDArray[np.bool_], traversable: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """Geodesic distance in metres from the ``sources`` cells over ``traversable`` cells.

    Args:
        grid: the occupancy grid (for the resolution and, by default, the navigable mask).
        sources: (H, W) bool, cells at distance 0.
        traversable: (H, W) bool, cells the path may use (default: ``grid.navigable``).

    Returns:
        (H, W) float64 metres; ``np.inf`` where unreachable or not traversable.
    """
    trav = grid.navigable if traversable is None else traversable
    return distance_from(sources & trav, trav, grid.resolution, connectivity=8)


def sample_field(grid: OccupancyGrid, field: NDArray[np.float64], xy: NDArray[np.floating]) -> float:
    """Value of a distance field at a world point (metres): the cell the point falls in."""
    cell = grid.to_cell(np.asarray(xy, dtype=np.float64))
    if not bool(grid.inside(cell)):
        return math.inf
    return float(field[cell[0], cell[1]])


def line_of_sight(grid: OccupancyGrid, cells: NDArray[np.int64], targets: NDArray[np.int64], blockers: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Whether each segment from ``cells[i]`` to ``targets[i]`` ((N, 2) row/col) avoids ``blockers``.

    The two end cells themselves are not tested. Sampling every half cell.
    """
    if len(cells) == 0:
        return np.zeros(0, dtype=bool)
    a = cells.astype(np.float64) + 0.5
    b = targets.astype(np.float64) + 0.5
    n = int(np.ceil(np.max(np.linalg.norm(b - a, axis=1)) * 2.0)) + 2
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    pts = np.floor(a[:, None, :] + t * (b - a)[:, None, :]).astype(np.int64)
    h, w = blockers.shape
    pts[..., 0] = np.clip(pts[..., 0], 0, h - 1)
    pts[..., 1] = np.clip(pts[..., 1], 0, w - 1)
    hit = blockers[pts[..., 0], pts[..., 1]]
    same_a = np.all(pts == cells[:, None, :], axis=-1)
    same_b = np.all(pts == targets[:, None, :], axis=-1)
    hit &= ~(same_a | same_b)
    return ~np.any(hit, axis=1)


def footprint_success_region(grid: OccupancyGrid, obj: HouseObject, success_distance: float = 1.0) -> NDArray[np.bool_]:
    """(H, W) bool: the pre-3D rule, kept for the episode sampler's draws (and as a reference).

    Navigable cells within ``success_distance`` m of the object's footprint cells (distance between
    cell centres) whose straight 2D line to the nearest footprint cell crosses no cell of
    ``grid.view_blocker`` other than the object's own. Objects standing on furniture that spans the
    camera height get no cell at all; use :func:`success_region` for the success test.
    """
    fp = object_footprint_mask(grid, obj)
    dist, idx = ndimage.distance_transform_edt(~fp, sampling=grid.resolution, return_indices=True)
    cand = grid.navigable & (dist <= success_distance)
    cells = np.argwhere(cand)
    if len(cells) == 0:
        return cand
    near = np.stack([idx[0][cand], idx[1][cand]], axis=1)
    blockers = grid.view_blocker & ~fp
    ok = line_of_sight(grid, cells, near, blockers)
    out = np.zeros_like(cand)
    out[cells[ok, 0], cells[ok, 1]] = True
    return out


def candidate_cells(grid: OccupancyGrid, obj: HouseObject, success_distance: float = 1.0) -> NDArray[np.int64]:
    """(N, 2) (row, col) of the navigable cells whose centre lies within ``success_distance`` metres
    of ``obj``'s box in the floor plane (:func:`~semnav.sim.visibility.footprint_distance`)."""
    fp = obj.footprint()
    lo = grid.to_cell(fp.min(axis=0) - success_distance)
    hi = grid.to_cell(fp.max(axis=0) + success_distance)
    h, w = grid.shape
    r0, c0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
    r1, c1 = min(int(hi[0]) + 1, h), min(int(hi[1]) + 1, w)
    if r0 >= r1 or c0 >= c1:
        return np.zeros((0, 2), dtype=np.int64)
    cells = np.argwhere(grid.navigable[r0:r1, c0:c1]) + np.array([r0, c0])
    if len(cells) == 0:
        return cells.astype(np.int64)
    near = footprint_distance(obj, grid.to_world(cells)) <= success_distance
    return cells[near].astype(np.int64)


def success_region(grid: OccupancyGrid, obj: HouseObject, success_distance: float = 1.0,
                   scene: VisibilityScene | House | None = None) -> NDArray[np.bool_]:
    """(H, W) bool view points of one object: navigable, within ``success_distance`` m, seeing it in 3D.

    Args:
        grid: the house's occupancy grid (navigable cells).
        obj: the target instance.
        success_distance: metres from the object's box, measured in the floor plane.
        scene: the house's 3D geometry (a :class:`~semnav.sim.visibility.VisibilityScene`, built once
            per house, or the :class:`House` to build it from). Without it only the 2D footprint rule
            can be applied: :func:`footprint_success_region`, with a ``DeprecationWarning``.

    Returns:
        (H, W) bool, True on the object's view points.
    """
    if scene is None:
        warnings.warn("success_region without the house's scene falls back to the 2D footprint rule; "
                      "pass scene=house (or a VisibilityScene) for Habitat's 3D view points",
                      DeprecationWarning, stacklevel=2)
        return footprint_success_region(grid, obj, success_distance)
    if isinstance(scene, House):
        scene = VisibilityScene(scene)
    out = np.zeros(grid.shape, dtype=bool)
    cells = candidate_cells(grid, obj, success_distance)
    if len(cells) == 0:
        return out
    ok = scene.sees(grid.to_world(cells), obj)
    out[cells[ok, 0], cells[ok, 1]] = True
    return out


@dataclass(frozen=True, eq=False)
class GoalField:
    """Everything the simulator knows about one target category's goals in one house.

    Attributes:
        category: target category name.
        instance_ids: ids of the instances with a non-empty success region.
        success: (H, W) bool union of the instances' success regions (view points).
        distance: (H, W) float64 geodesic metres to the nearest view point (inf if unreachable).
        grid: the occupancy grid these live on.
        missing_ids: ids of the instances of ``category`` without any view point.
    """

    category: str
    instance_ids: tuple[int, ...]
    success: NDArray[np.bool_]
    distance: NDArray[np.float64]
    grid: OccupancyGrid
    missing_ids: tuple[int, ...] = ()

    def distance_at(self, xy: NDArray[np.floating]) -> float:
        """Geodesic distance in metres from a world point to the nearest view point."""
        return sample_field(self.grid, self.distance, xy)

    def is_success(self, xy: NDArray[np.floating]) -> bool:
        """Whether a world point lies in the success region."""
        cell = self.grid.to_cell(np.asarray(xy, dtype=np.float64))
        return bool(self.grid.inside(cell)) and bool(self.success[cell[0], cell[1]])


@dataclass(frozen=True, eq=False)
class GoalRegions:
    """The view points of one category's instances, before any distance field.

    Attributes:
        category: target category name.
        success: (H, W) bool union of the instances' view points.
        instance_ids: ids of the instances with at least one view point.
        missing_ids: ids of the instances without any.
    """

    category: str
    success: NDArray[np.bool_]
    instance_ids: tuple[int, ...]
    missing_ids: tuple[int, ...]


def goal_regions(house: House, grid: OccupancyGrid, category: str, success_distance: float = 1.0,
                 scene: VisibilityScene | None = None) -> GoalRegions:
    """The :class:`GoalRegions` of ``category`` in ``house`` (no instance: an empty region)."""
    if scene is None:
        scene = VisibilityScene(house, VisibilityConfig())
    region = np.zeros(grid.shape, dtype=bool)
    ids: list[int] = []
    missing: list[int] = []
    for ob in house.targets(category):
        r = success_region(grid, ob, success_distance, scene)
        if r.any():
            region |= r
            ids.append(ob.instance_id)
        else:
            missing.append(ob.instance_id)
    return GoalRegions(category, region, tuple(ids), tuple(missing))


def field_from_regions(house: House, grid: OccupancyGrid, regions: GoalRegions) -> GoalField:
    """The :class:`GoalField` of some :class:`GoalRegions` (computes the geodesic distance field).

    Raises:
        EpisodeSamplingError: when no instance has a view point.
    """
    if not regions.instance_ids:
        raise EpisodeSamplingError(f"house {house.id!r}: no reachable view point for category {regions.category!r}")
    return GoalField(regions.category, regions.instance_ids, regions.success, distance_field(grid, regions.success),
                     grid, regions.missing_ids)


def goal_field(house: House, grid: OccupancyGrid, category: str, success_distance: float = 1.0,
               scene: VisibilityScene | None = None) -> GoalField:
    """Build the :class:`GoalField` of ``category`` in ``house``.

    Args:
        house: the house.
        grid: its occupancy grid.
        category: the target category.
        success_distance: view points lie within this many metres of an instance's box.
        scene: the house's :class:`~semnav.sim.visibility.VisibilityScene` (built here, with the
            default camera height of 0.88 m, when not given; build it once per house).

    Raises:
        EpisodeSamplingError: when no instance of ``category`` has a view point.
    """
    return field_from_regions(house, grid, goal_regions(house, grid, category, success_distance, scene))


def footprint_goal_field(house: House, grid: OccupancyGrid, category: str, success_distance: float = 1.0) -> GoalField:
    """:func:`goal_field` under the pre-3D rule (:func:`footprint_success_region`), for the sampler's draws.

    Raises:
        EpisodeSamplingError: when no instance of ``category`` has a cell under that rule.
    """
    region = np.zeros(grid.shape, dtype=bool)
    ids: list[int] = []
    missing: list[int] = []
    for ob in house.targets(category):
        r = footprint_success_region(grid, ob, success_distance)
        if r.any():
            region |= r
            ids.append(ob.instance_id)
        else:
            missing.append(ob.instance_id)
    if not ids:
        raise EpisodeSamplingError(f"house {house.id!r}: no footprint-rule cell for category {category!r}")
    return GoalField(category, tuple(ids), region, distance_field(grid, region), grid, tuple(missing))
