"""Every caller of the fast-marching core gives, bit for bit, what it gave before the core existed.

The expected digest was computed with the three separate implementations of main 1d1c90c
(planning/fields.py, planning/geodesic.py and sim/geodesic.py each calling scikit-fmm itself), in
both venvs (numpy 2 and numpy 1.26): the planner's fields (with and without slow cells), their
distance matrices and descent paths, the waypoint distances of ``geodesic_distances`` and the
simulator's ground-truth ``distance_field``, on fixed random grids.
"""

from __future__ import annotations

import hashlib
from types import SimpleNamespace

import numpy as np
from scipy import ndimage

from semnav.mapping.grid import GridFrame
from semnav.planning.fields import NavGrid, frontier_fields, goal_disk
from semnav.planning.geodesic import COARSE_CELL_M, geodesic_distances
from semnav.sim.geodesic import distance_field

EXPECTED = "cb8e3dbd28ea4718088856eb60f92cce65b95619980d59d035791d93df8b7756"


def _digest() -> str:
    h = hashlib.sha256()
    rng = np.random.default_rng(7)
    for _ in range(6):
        free = ndimage.binary_opening(rng.random((40, 50)) > 0.3)
        cells = np.argwhere(free)
        robot, wps = cells[rng.integers(len(cells))], cells[rng.integers(0, len(cells), 3)]
        grid = SimpleNamespace(navigable=free, resolution=0.05, shape=free.shape)  # what distance_field reads
        src = np.zeros_like(free)
        src[tuple(wps.T)] = True
        h.update(distance_field(grid, src).tobytes())  # type: ignore[arg-type]
        for coarse in (0.05, COARSE_CELL_M):
            dm = geodesic_distances(free, 0.05, robot, wps, coarse)
            h.update(dm.robot_to_frontier.tobytes() + dm.frontier_to_frontier.tobytes())
        fine = GridFrame(res=0.05, rows=40, cols=50)
        rxy = fine.cell_to_world(robot[None])[0]
        for slow in (None, free & (rng.random(free.shape) > 0.6)):
            nav = NavGrid.build(fine, free, 2, keep_xy=rxy[None], slow=slow, slow_cost=3.0)
            goals = [goal_disk(nav, fine.cell_to_world(c[None])[0], 0.15) for c in wps]
            dm, fields = frontier_fields(nav, rxy, goals)
            h.update(dm.robot_to_frontier.tobytes() + dm.frontier_to_frontier.tobytes())
            for f in fields:
                h.update(f.dist.tobytes() + f.descend(rxy, 100).tobytes())
    return h.hexdigest()


def test_callers_are_bit_identical_to_the_separate_implementations():
    assert _digest() == EXPECTED
