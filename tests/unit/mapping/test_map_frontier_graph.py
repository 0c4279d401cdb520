"""The frontier spine's Dijkstra runs on a directed graph built to replay the undirected one.

``frontiers._segment_graph`` lays each node's forward edges, then its backward ones, so that
scipy's directed Dijkstra relaxes edges in the order its undirected Dijkstra does on the one-way
graph (a speed-up of issue 25: no transpose per call). Equal-length paths are common on a grid,
and which one wins decides distances in the last bit, predecessors and the spine; so this test
compares every output bit for bit against the undirected call on the one-way graph, the code the
frontiers used before, over many random segments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from semnav.mapping.frontiers import _segment_graph, split_segments

_SQRT2 = math.sqrt(2.0)
_ONE_WAY = ((0, 1, 1.0), (1, 0, 1.0), (1, 1, _SQRT2), (1, -1, _SQRT2))


def _one_way_graph(cells: np.ndarray) -> sp.csr_matrix:
    """The graph the frontiers built before (each edge once, for ``directed=False``)."""
    k = cells.shape[0]
    local = cells - cells.min(axis=0) + 1
    idx = np.full(tuple(int(s) for s in local.max(axis=0) + 2), -1, dtype=np.int64)
    idx[local[:, 0], local[:, 1]] = np.arange(k)
    src, dst, wts = [], [], []
    for dr, dc, w in _ONE_WAY:
        nb = idx[local[:, 0] + dr, local[:, 1] + dc]
        ok = nb >= 0
        src.append(np.arange(k)[ok])
        dst.append(nb[ok])
        wts.append(np.full(int(ok.sum()), w))
    return sp.csr_matrix((np.concatenate(wts), (np.concatenate(src), np.concatenate(dst))), shape=(k, k))


def _segments(seed: int) -> list[np.ndarray]:
    """8-connected segments of a random thin mask (frontier-like bands, blobs and rings)."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(size=(40, 50)) < rng.uniform(0.25, 0.75)  # thin bands up to solid blobs
    m[rng.integers(0, 40), :] = True  # a long straight run
    return [s for s in split_segments(m) if s.shape[0] >= 2]


@pytest.mark.parametrize("seed", range(12))
def test_directed_graph_replays_the_undirected_dijkstra(seed: int) -> None:
    segments = _segments(seed)
    assert segments
    for cells in segments:
        new, old = _segment_graph(cells), _one_way_graph(cells)
        for start in (0, cells.shape[0] // 2, cells.shape[0] - 1):
            d_new, p_new = dijkstra(new, directed=True, indices=start, return_predecessors=True)
            d_old, p_old = dijkstra(old, directed=False, indices=start, return_predecessors=True)
            assert d_new.tobytes() == d_old.tobytes()
            assert np.array_equal(p_new, p_old)
        sources = np.arange(0, cells.shape[0], 3)
        got = dijkstra(new, directed=True, indices=sources, return_predecessors=True, min_only=True)
        want = dijkstra(old, directed=False, indices=sources, return_predecessors=True, min_only=True)
        assert got[0].tobytes() == want[0].tobytes()
        assert np.array_equal(got[1], want[1]) and np.array_equal(got[2], want[2])


def test_graph_is_the_symmetric_segment_graph() -> None:
    cells = np.array([[0, 0], [0, 1], [1, 2], [2, 2], [1, 0]])
    g = _segment_graph(cells).toarray()
    assert np.array_equal(g, g.T)
    assert g[0, 1] == 1.0 and g[1, 2] == pytest.approx(_SQRT2) and g[0, 4] == 1.0 and g[0, 2] == 0.0
