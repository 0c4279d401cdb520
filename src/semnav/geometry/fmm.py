"""The one fast-marching core: geodesic distances over a (rows, cols) grid of traversable cells.

Every geodesic distance in semnav comes from here: the agent's planning fields
(:class:`semnav.planning.fields.NavGrid`), the planner benchmark's waypoint distances
(:func:`semnav.planning.geodesic.geodesic_distances`) and the simulator's ground truth (distance to
the view points, success, SPL; :func:`semnav.sim.geodesic.distance_field`).

Grid: (row, col) cells of side ``dx`` metres. Distances are scikit-fmm's first-order fast marching
over the traversable cells (4-neighbour stencils; a masked cell blocks), in metres, or travel costs in
metres when a per-cell ``speed`` (1 / cost per metre) is given.

Two ways to place the zero of a field:

* :func:`distance_from`: a region of source cells. The zero contour is the *edge* of the region
  (phi = -1 inside, +1 outside), so a cell next to the region is half a cell away; the source cells
  themselves are 0. Only the connected components (``connectivity`` 4 or 8) of ``traversable`` that
  hold a source are marched; the rest is inf.
* :func:`distance_from_cell`: the centre of one cell (phi = 0 there), so its neighbours are one cell
  away; every cell of ``domain`` is marched (the caller gives a connected domain).
"""

from __future__ import annotations

import numpy as np
import skfmm
from numpy.typing import NDArray
from scipy import ndimage

FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
"""4-connectivity structure for :func:`scipy.ndimage.label`."""

EIGHT = np.ones((3, 3), dtype=bool)
"""8-connectivity structure for :func:`scipy.ndimage.label`."""


def march(phi: NDArray[np.float64], domain: NDArray[np.bool_], dx: float,
          speed: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """scikit-fmm over ``domain``: distance (or travel cost) to the zero contour of ``phi``.

    Args:
        phi: (rows, cols) float64 level set; its zero contour is the front's start.
        domain: (rows, cols) bool cells to march over (the others are masked: they block).
        dx: cell side in metres.
        speed: optional (rows, cols) float64 in (0, 1], 1 / cost per metre of each cell.

    Returns:
        (rows, cols) float64: signed metres (negative inside the zero contour), inf off ``domain``.
    """
    masked = np.ma.MaskedArray(phi, mask=~domain)
    if speed is None:
        d = skfmm.distance(masked, dx=dx)
    else:
        d = skfmm.travel_time(masked, speed, dx=dx)
    return np.ma.filled(d, np.inf)


def distance_from(sources: NDArray[np.bool_], traversable: NDArray[np.bool_], dx: float, *,
                  speed: NDArray[np.float64] | None = None, connectivity: int = 4) -> NDArray[np.float64]:
    """Geodesic metres from a region of source cells (0 on them, the zero contour at their edge).

    Args:
        sources: (rows, cols) bool source cells; each must be ``traversable``.
        traversable: (rows, cols) bool cells a path may use.
        dx: cell side in metres.
        speed: optional (rows, cols) float64 in (0, 1]: the values are then travel costs in metres.
        connectivity: 4 or 8, the neighbourhood of the components that are marched.

    Returns:
        (rows, cols) float64 metres, >= 0; 0 on the sources, inf where no path reaches them.

    >>> free = np.ones((1, 4), dtype=bool)
    >>> np.round(distance_from(np.array([[True, False, False, False]]), free, 0.5), 6).tolist()
    [[0.0, 0.25, 0.75, 1.25]]
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity}")
    out = np.full(traversable.shape, np.inf)
    if not sources.any():
        return out
    lab, _ = ndimage.label(traversable, structure=FOUR if connectivity == 4 else EIGHT)
    region = np.isin(lab, np.unique(lab[sources]))
    if bool((region & ~sources).any()):  # else the sources fill their components: no front to march
        d = march(np.where(sources, -1.0, 1.0), region, dx, speed)
        out = np.where(region, np.maximum(d, 0.0), np.inf)
    out[sources] = 0.0
    return out


def distance_from_cell(domain: NDArray[np.bool_], cell: tuple[int, int] | NDArray[np.int64],
                       dx: float) -> NDArray[np.float64]:
    """Geodesic metres from the centre of one cell over ``domain`` (inf off it).

    Args:
        domain: (rows, cols) bool cells to march over, holding ``cell`` (connected: a cell of another
            component gets a meaningless value).
        cell: (row, col) of the source.
        dx: cell side in metres.

    Returns:
        (rows, cols) float64 metres; 0 at ``cell``.

    >>> distance_from_cell(np.ones((1, 3), dtype=bool), (0, 0), 0.5).tolist()
    [[0.0, 0.5, 1.0]]
    """
    r, c = int(cell[0]), int(cell[1])
    if int(domain.sum()) <= 1:  # FMM needs a front to march; a one-cell domain is all source
        out = np.full(domain.shape, np.inf)
        out[r, c] = 0.0
        return out
    phi = np.ones(domain.shape)
    phi[r, c] = 0.0
    return march(phi, domain, dx)


__all__ = ["EIGHT", "FOUR", "distance_from", "distance_from_cell", "march"]
