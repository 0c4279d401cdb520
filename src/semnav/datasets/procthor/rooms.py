"""Which rooms of a house open into which (any house, not only ProcTHOR ones)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.sparse import coo_array, csgraph
from shapely.geometry import LineString
from shapely.ops import unary_union

from semnav._compat import strict_zip
from semnav.sim.house import House


# --------------------------------------------------------------------------------- room graph
def room_graph(house: House, min_gap: float = 0.5) -> dict[str, set[str]]:
    """Which rooms open into which: room id -> ids of the rooms reachable through one opening.

    Two rooms are linked where their floor polygons share a stretch of boundary at least
    ``min_gap`` metres long that no floor-level solid wall piece covers: a door hole, or a
    boundary without walls (ProcTHOR's ``empty`` walls). Furniture is ignored.

    Args:
        house: any house (not only ProcTHOR ones).
        min_gap: metres of free boundary needed for a link.

    Returns:
        Adjacency sets for every room id (rooms without links map to an empty set).
    """
    shapes = house.room_shapes()
    blockers = []
    for w in house.walls:
        p0 = np.asarray(w.start, dtype=np.float64)
        d = w.direction
        for s0, s1, z0, _z1 in w.solid_pieces():
            if z0 <= 0.05:
                seg = LineString([p0 + d * s0, p0 + d * s1])
                blockers.append(seg.buffer(w.thickness / 2.0 + 0.01, cap_style="flat"))
    blocked = unary_union(blockers) if blockers else None
    graph: dict[str, set[str]] = {r.id: set() for r in house.rooms}
    ids = [r.id for r in house.rooms]
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            if shapes[a].distance(shapes[b]) > 1e-6:
                continue
            shared = shapes[a].boundary.intersection(shapes[b].boundary)
            if shared.length < min_gap:
                continue
            free = shared.difference(blocked) if blocked is not None else shared
            parts = getattr(free, "geoms", [free])
            if any(g.length >= min_gap for g in parts if not g.is_empty):
                graph[a].add(b)
                graph[b].add(a)
    return graph


def connected_components(graph: Mapping[str, set[str]]) -> list[set[str]]:
    """Connected components of a symmetric adjacency mapping (every neighbour is a key), largest first.

    Ties in size are ordered by the components' sorted members.

    >>> [sorted(c) for c in connected_components({"a": {"b"}, "b": {"a"}, "c": set()})]
    [['a', 'b'], ['c']]
    """
    names = list(graph)
    index = {n: i for i, n in enumerate(names)}
    edges = np.array([(index[a], index[b]) for a in names for b in graph[a]], dtype=np.int64).reshape(-1, 2)
    adj = coo_array((np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])), shape=(len(names), len(names)))
    _, labels = csgraph.connected_components(adj, directed=False)
    comps: dict[int, set[str]] = {}
    for n, lab in strict_zip(names, labels.tolist()):
        comps.setdefault(lab, set()).add(n)
    return sorted(comps.values(), key=lambda c: (-len(c), sorted(c)))
