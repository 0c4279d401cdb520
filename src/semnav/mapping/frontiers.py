"""Frontiers: boundary segments between explored free space and unknown space, with stable ids.

Definitions (cells of a :class:`~semnav.mapping.grid.GridFrame`):

* **frontier cell**: a *free* cell (explored and navigable) with at least one 4-neighbour that
  is *unknown* (not explored); cells outside the frame count as unknown.
* **segment**: an 8-connected component of frontier cells.
* **spine**: the segment's longest shortest path (found with two Dijkstra sweeps over the
  8-connected segment graph, steps of 1 and sqrt(2) cells). ``length_m`` is the spine's arc
  length plus one cell (K collinear cells are K cells long). Segments shorter than
  ``min_length_m`` are dropped.
* **waypoint**: the centre of the spine cell closest to half the arc length. Frontier cells are
  free by definition, so the waypoint is already on a navigable explored cell (no further
  snapping needed).
* **cells**: all cells of the segment, ordered along the spine (each cell by its nearest spine
  cell, then by its distance from it).
* **ids**: a new segment inherits the id of the previous-step frontier it shares the most cells
  with (one-to-one, greedy by shared-cell count); a segment left without an id that way
  inherits the id of the nearest still-unclaimed previous frontier whose waypoint lies within
  ``match_distance_m`` of its own (a frontier pushed back by a cell or two). Otherwise it gets a
  fresh id; ids increase monotonically and are never reused within an episode. When a frontier
  splits, the larger share keeps the id. A segment identical to a previous one is reused as is.

Caveat: before the agent has looked around, the two sides of its first view wedge meet at the
agent, so they form one segment whose midpoint lies near the agent (as in VLFM); agents turn
around at the start, which closes it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import dijkstra

from semnav.datatypes import Frontier
from semnav.mapping.grid import GridFrame, Padding, Window, flat_view

_SQRT2 = math.sqrt(2.0)
_NEIGHBOURS = ((0, 1, 1.0), (1, 0, 1.0), (1, 1, _SQRT2), (1, -1, _SQRT2))


@dataclass(frozen=True)
class FrontierConfig:
    """Frontier extraction options.

    Attributes:
        min_length_m: segments shorter than this (metres) are dropped. The default (0.25 m) keeps
            the frontier of a 0.8 m doorway, whose free width after dilating both jambs by the
            0.18 m agent radius is only ~0.4 m.
        match_distance_m: waypoint distance (metres) under which a segment sharing no cell with
            a previous frontier still inherits its id.
    """

    min_length_m: float = 0.25
    match_distance_m: float = 0.5

    def __post_init__(self) -> None:
        if self.min_length_m < 0.0 or self.match_distance_m < 0.0:
            raise ValueError("min_length_m and match_distance_m must be >= 0")


def frontier_mask(free: NDArray[np.bool_], explored: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(rows, cols) bool: free cells with an unknown 4-neighbour (outside the grid = unknown).

    >>> explored = np.array([[1, 1, 0], [1, 1, 0]], bool)
    >>> frontier_mask(explored, explored).astype(int).tolist()
    [[1, 1, 0], [1, 1, 0]]
    """
    p = np.ones((explored.shape[0] + 2, explored.shape[1] + 2), dtype=np.bool_)  # unknown all around
    np.logical_not(explored, out=p[1:-1, 1:-1])
    nb = p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
    return free & nb


def split_segments(mask: NDArray[np.bool_]) -> list[NDArray[np.int64]]:
    """8-connected components of a bool mask, each as (K, 2) int64 (row, col) cells in raster order."""
    cells, lab = _labelled_cells(mask)
    if lab.size == 0:
        return []
    bounds = np.flatnonzero(np.diff(lab)) + 1
    return np.split(cells, bounds)


def _labelled_cells(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int32]]:
    """All True cells (K, 2) (row, col) sorted by 8-connected component, and their labels (K,)."""
    flat = np.flatnonzero(mask)
    if flat.size == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int32)
    _, labels = cv2.connectedComponents(mask.view(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    lab = labels.reshape(-1)[flat]
    order = np.argsort(lab, kind="stable")
    flat, lab = flat[order], lab[order]
    cells = np.empty((flat.size, 2), dtype=np.int64)
    cells[:, 0], cells[:, 1] = np.divmod(flat, mask.shape[1])
    return cells, lab.astype(np.int32, copy=False)


@dataclass(frozen=True, eq=False)
class OrderedSegment:
    """A segment's cells ordered along its spine.

    Attributes:
        cells: (K, 2) int64 (row, col), ordered along the spine.
        length_cells: spine arc length plus one, in cells.
        midpoint: (2,) int64 (row, col) of the spine cell at half the arc length.
    """

    cells: NDArray[np.int64]
    length_cells: float
    midpoint: NDArray[np.int64]


def _segment_graph(cells: NDArray[np.int64]) -> sp.csr_matrix:
    """The segment's 8-connected graph as a directed (K, K) CSR matrix that scipy's directed
    Dijkstra walks exactly as its undirected Dijkstra walks the one-way graph of :data:`_NEIGHBOURS`.

    Row ``u`` lists first ``u``'s forward neighbours (offsets of :data:`_NEIGHBOURS`), then its
    backward ones, each part by increasing node index: the order in which the undirected routine
    scans the one-way graph's row ``u`` and then its transpose's row ``u``. Same relaxations in the
    same order give the same distances, predecessors and tie-breaks, bit for bit, without the
    per-call transpose (two sparse constructions) of ``directed=False``; ``test_map_frontier_graph``
    checks that equivalence against the undirected call.
    """
    k = cells.shape[0]
    lo = cells.min(axis=0)
    local = cells - lo + 1
    shape = tuple(int(s) for s in local.max(axis=0) + 2)
    idx = np.full(shape, -1, dtype=np.int64)
    idx[local[:, 0], local[:, 1]] = np.arange(k)
    src, dst, wts = [], [], []
    ar = np.arange(k)
    for dr, dc, w in _NEIGHBOURS:  # the one-way edges
        nb = idx[local[:, 0] + dr, local[:, 1] + dc]
        ok = nb >= 0
        src.append(ar[ok])
        dst.append(nb[ok])
        wts.append(np.full(int(ok.sum()), w))
    fwd_src, fwd_dst, fwd_w = np.concatenate(src), np.concatenate(dst), np.concatenate(wts)
    n = fwd_src.size
    rows = np.concatenate([fwd_src, fwd_dst])  # each edge forward from its source, backward from its target
    cols = np.concatenate([fwd_dst, fwd_src])
    back = np.repeat(np.array([0, 1], dtype=np.int8), n)
    order = np.lexsort((cols, back, rows))  # by row, forward part first, then by node index
    indptr = np.zeros(k + 1, dtype=np.int32)
    np.cumsum(np.bincount(rows, minlength=k), out=indptr[1:])
    data = np.concatenate([fwd_w, fwd_w])[order]
    return sp.csr_matrix((data, cols[order].astype(np.int32), indptr), shape=(k, k))


def order_segment(cells: NDArray[np.int64]) -> OrderedSegment:
    """Order an 8-connected segment along its spine and find its arc-length midpoint.

    Args:
        cells: (K, 2) int (row, col) cells of one 8-connected segment.

    Returns:
        The ordered segment.

    >>> seg = order_segment(np.array([[0, 2], [0, 0], [0, 1], [1, 3]]))
    >>> seg.cells.tolist(), round(seg.length_cells, 3), seg.midpoint.tolist()
    ([[0, 0], [0, 1], [0, 2], [1, 3]], 4.414, [0, 2])
    """
    cells = np.asarray(cells, dtype=np.int64)
    k = cells.shape[0]
    if k == 1:
        return OrderedSegment(cells.copy(), 1.0, cells[0].copy())
    g = _segment_graph(cells)
    d0 = dijkstra(g, directed=True, indices=0)
    a = int(np.argmax(d0))
    da, pred = dijkstra(g, directed=True, indices=a, return_predecessors=True)
    b = int(np.argmax(da))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path_arr = np.array(path[::-1], dtype=np.int64)  # a -> b
    arc = float(da[b])
    mid = int(path_arr[np.argmin(np.abs(da[path_arr] - arc / 2.0))])
    if path_arr.size == k:
        ordered = cells[path_arr]
    else:
        pos = np.full(k, -1, dtype=np.int64)
        pos[path_arr] = np.arange(path_arr.size)
        dist, _, source = dijkstra(
            g, directed=True, indices=path_arr, return_predecessors=True, min_only=True
        )
        ordered = cells[np.lexsort((dist, pos[source]))]
    return OrderedSegment(ordered, arc + 1.0, cells[mid].copy())


@dataclass(frozen=True, eq=False)
class _Segments:
    """One update's segments that can reach the minimum length.

    Attributes:
        cells: (K, 2) int64 (row, col) of every mask cell, grouped by segment (raster order within).
        starts: (S,) int64 first row of ``cells`` of each kept segment.
        sizes: (S,) int64 cells of each kept segment.
        seg_of_cell: (K,) index among the kept segments of each cell's segment (meaningful where
            ``cell_keep``).
        cell_keep: (K,) bool, the cell's segment is kept.
    """

    cells: NDArray[np.int64]
    starts: NDArray[np.int64]
    sizes: NDArray[np.int64]
    seg_of_cell: NDArray[np.int64]
    cell_keep: NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class _Tracked:
    """A frontier as the tracker remembers it: global lattice cells (immune to growth) and the
    :class:`Frontier` built for the current frame."""

    cells_global: NDArray[np.int64]
    frontier: Frontier


class FrontierTracker:
    """Extracts frontiers each step and keeps their ids stable (rules in the module docstring).

    The frontier mask is kept between steps and recomputed only inside the window of cells that
    changed; segmentation runs inside the bounding window of every cell ever changed, ordering
    only for segments whose cells changed.

    Args:
        frame: the grid frame.
        config: extraction options.
    """

    def __init__(self, frame: GridFrame, config: FrontierConfig) -> None:
        self.config = config
        self.frame = frame
        self._mask: NDArray[np.bool_] = np.zeros(frame.shape, dtype=np.bool_)
        self._ids: NDArray[np.int32] = np.zeros(frame.shape, dtype=np.int32)  # 0 = none
        self._active = Window.none()  # the mask is False outside it
        self._tracked: dict[int, _Tracked] = {}
        self._next_id = 1
        self.frontiers: tuple[Frontier, ...] = ()

    def grow(self, frame: GridFrame, padding: Padding) -> None:
        """Move the tracker's layers onto a grown ``frame``."""
        self._mask = padding.apply(self._mask, False)
        self._ids = padding.apply(self._ids, 0)
        if not self._active.empty:
            a = self._active
            dr, dc = padding.rows_before, padding.cols_before
            self._active = Window(a.r0 + dr, a.r1 + dr, a.c0 + dc, a.c1 + dc)
        self.frame = frame
        self._tracked = {
            i: _Tracked(t.cells_global, dataclasses.replace(t.frontier, cells=frame.from_global(t.cells_global)))
            for i, t in self._tracked.items()
        }
        self.frontiers = tuple(t.frontier for t in self._tracked.values())

    @property
    def mask(self) -> NDArray[np.bool_]:
        """(rows, cols) bool frontier cells of the last update (before the length filter)."""
        return self._mask

    def update(
        self,
        explored: NDArray[np.bool_],
        navigable: NDArray[np.bool_],
        changed: Window | None = None,
    ) -> tuple[Frontier, ...]:
        """Recompute the frontiers after the maps changed.

        Args:
            explored: (rows, cols) bool explored cells on this tracker's frame.
            navigable: (rows, cols) bool navigable cells.
            changed: the window where ``explored`` or ``navigable`` may have changed since the
                last update; None recomputes everywhere.

        Returns:
            The current frontiers (also kept in :attr:`frontiers`), ordered by id.
        """
        if explored.shape != self.frame.shape or navigable.shape != self.frame.shape:
            raise ValueError(f"layers must have the frame's shape {self.frame.shape}")
        self._update_mask(explored, navigable, changed)
        segs = self._segments()
        assigned, claimed, identical = self._match_by_overlap(segs)
        result: dict[int, _Tracked] = {}
        fresh: list[_Tracked] = []  # segments without an overlap match
        for i in range(segs.starts.size):
            if i in identical:
                j = assigned[i]
                result[j] = self._tracked[j]
                continue
            t = self._build(segs.cells[segs.starts[i] : segs.starts[i] + segs.sizes[i]])
            if t is None:  # shorter than min_length_m along its spine
                if i in assigned:
                    claimed.discard(assigned.pop(i))
            elif i in assigned:
                j = assigned[i]
                result[j] = _Tracked(t.cells_global, dataclasses.replace(t.frontier, id=j))
            else:
                fresh.append(t)
        for t, fid in zip(fresh, self._match_by_distance(fresh, claimed)):
            if fid is None:
                fid = self._next_id
                self._next_id += 1
            result[fid] = _Tracked(t.cells_global, dataclasses.replace(t.frontier, id=fid))
        self._refresh_ids(result)
        self._tracked = dict(sorted(result.items()))
        self.frontiers = tuple(t.frontier for t in self._tracked.values())
        return self.frontiers

    def _segments(self) -> _Segments:
        """The 8-connected segments of the mask that can reach ``min_length_m``."""
        act = self._active
        if act.empty:
            cells = np.zeros((0, 2), dtype=np.int64)
            lab = np.zeros(0, dtype=np.int32)
        else:
            cells, lab = _labelled_cells(self._mask[act.slices])
            cells += np.array([act.r0, act.c0])
        # Segments: [start, stop) ranges of ``cells``; drop those that cannot reach min length.
        bounds = np.concatenate([[0], np.flatnonzero(np.diff(lab)) + 1, [lab.size]]).astype(np.int64)
        sizes = np.diff(bounds)
        keep = (sizes - 1) * _SQRT2 + 1.0 >= self.config.min_length_m / self.frame.res - 1e-9
        return _Segments(cells, bounds[:-1][keep], sizes[keep], np.repeat(np.cumsum(keep) - 1, sizes),
                         np.repeat(keep, sizes))

    def _match_by_overlap(self, segs: _Segments) -> tuple[dict[int, int], set[int], set[int]]:
        """Previous ids by shared cells, one-to-one, greedy by count: (segment -> id, claimed ids,
        segments identical to their previous frontier)."""
        cells = segs.cells
        prev = self._ids.reshape(-1)[cells[:, 0] * self.frame.cols + cells[:, 1]]
        hit = segs.cell_keep & (prev > 0)
        pairs: list[tuple[int, int, int]] = []
        if hit.any():
            key = segs.seg_of_cell[hit].astype(np.int64) * (self._next_id + 1) + prev[hit]
            uk, counts = np.unique(key, return_counts=True)
            seg_ids, ids = np.divmod(uk, self._next_id + 1)
            pairs = sorted(zip((-counts).tolist(), seg_ids.tolist(), ids.tolist()))
        assigned: dict[int, int] = {}
        claimed: set[int] = set()
        identical: set[int] = set()
        for neg_count, i, j in pairs:
            if i in assigned or j in claimed:
                continue
            assigned[i] = j
            claimed.add(j)
            if -neg_count == segs.sizes[i] == self._tracked[j].cells_global.shape[0]:
                identical.add(i)
        return assigned, claimed, identical

    def _build(self, seg_cells: NDArray[np.int64]) -> _Tracked | None:
        """The frontier (id -1) of one segment's cells, or None when its spine is too short."""
        frame, res = self.frame, self.frame.res
        seg = order_segment(seg_cells)
        if seg.length_cells * res < self.config.min_length_m - 1e-9:
            return None
        wp = frame.cell_to_world(seg.midpoint)
        f = Frontier(id=-1, waypoint=(float(wp[0]), float(wp[1])), length_m=seg.length_cells * res, cells=seg.cells)
        return _Tracked(frame.to_global(seg.cells), f)

    def _match_by_distance(self, fresh: list[_Tracked], claimed: set[int]) -> list[int | None]:
        """For each fresh segment, the nearest unclaimed previous id whose waypoint lies within
        ``match_distance_m`` (greedy by distance), or None; ``claimed`` gains the ids taken."""
        free_old = [t.frontier for j, t in self._tracked.items() if j not in claimed]
        cand: list[tuple[float, int, int]] = []
        for n, t in enumerate(fresh):
            for o in free_old:
                d = math.hypot(t.frontier.waypoint[0] - o.waypoint[0], t.frontier.waypoint[1] - o.waypoint[1])
                if d <= self.config.match_distance_m:
                    cand.append((d, n, o.id))
        cand.sort()
        by_fresh: dict[int, int] = {}
        for _, n, oid in cand:
            if n in by_fresh or oid in claimed:
                continue
            by_fresh[n] = oid
            claimed.add(oid)
        return [by_fresh.get(n) for n in range(len(fresh))]

    def _refresh_ids(self, result: dict[int, _Tracked]) -> None:
        """Rewrite the id image where the frontiers changed."""
        ids, cols = flat_view(self._ids), self.frame.cols
        for j, t in self._tracked.items():
            if result.get(j) is not t:
                rc = t.frontier.cells
                ids[rc[:, 0] * cols + rc[:, 1]] = 0
        for j, t in result.items():
            if self._tracked.get(j) is not t:
                rc = t.frontier.cells
                ids[rc[:, 0] * cols + rc[:, 1]] = j

    def _update_mask(self, explored: NDArray[np.bool_], navigable: NDArray[np.bool_], changed: Window | None) -> None:
        if changed is None:
            self._mask = frontier_mask(explored & navigable, explored)
            self._active = Window(0, self.frame.rows, 0, self.frame.cols)
            return
        if changed.empty:
            return
        inner = changed.expanded(1, self.frame)  # cells whose status may change
        outer = inner.expanded(1, self.frame)  # plus their neighbours
        sl = outer.slices
        block = frontier_mask(explored[sl] & navigable[sl], explored[sl])
        dr, dc = inner.r0 - outer.r0, inner.c0 - outer.c0
        h, w = inner.shape
        self._mask[inner.slices] = block[dr : dr + h, dc : dc + w]
        self._active = self._active.union(inner)
