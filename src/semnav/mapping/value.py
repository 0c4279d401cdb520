"""The value map: per-cell semantic value V and confidence C, fused across views.

Confidence of a cell in the current view. The paper says only that it is 1 on the optical axis and
falls to 0 at the edges of the field of view; the formula is VLFM's (its ``value_map.py``)::

    c = cos^2(pi * theta / hfov)   if the cell is visible and |theta| < hfov / 2,   else 0

with ``theta`` the angle between the optical axis and the bearing from the camera to the cell
centre. "Visible" is the current frame's :class:`~semnav.mapping.explored.ViewWedge` (within depth
range, not behind obstacles). Two options reproduce VLFM's and the authors' code (off by default):
``confidence_floor`` lifts the visible cells into ``[floor, 1]`` (``floor + (1 - floor) c``; their 0.25)
and ``decision_threshold`` ignores a new view's cell whose confidence is below the threshold *and*
below the stored one (their 0.35).

Fusion of a view with score ``s`` (the paper's rule; cells with ``c_cur > 0`` only, all others
unchanged)::

    v_new = (c_cur * s + c_prev * v_prev) / (c_cur + c_prev)
    c_new = (c_cur^2 + c_prev^2) / (c_cur + c_prev)

The denominator is at least ``c_cur > 0``, so there is never a 0/0.

Scores that arrive late are fused into the view they were asked about: the wedge is kept with the
request and moved onto the grown frame (:meth:`~semnav.mapping.explored.ViewWedge.on`). A third
channel, ``requested``, is the confidence C will have once every requested view is fused (fusion of
C does not depend on the score); :meth:`ValueMap.gain` measures a new view against it, so a view
already asked about (its answer still in flight) is not asked about again:

    gain = sum(max(c_new - c_req, 0)) / sum(c_cur)    over the view's cells with c_cur > 0

in [0, 1]: 1 for a view of cells never scored, 0 for a view that adds no confidence anywhere.

Reading a frontier's probability P_S (``read``), over the cells with C > 0 whose centres lie within
``read_radius_m`` of the waypoint (radius 0: the waypoint's own cell): ``"max"`` (ours) their
maximum V, ``"median_nonzero"`` (the authors' code) the median of their non-zero V; with no such cell
(never scored) the configured ``unscored_prior`` is returned, never a sentinel (the authors' -1 is a
prior of 0 once LSP clamps probabilities).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Frontier
from semnav.mapping.explored import ViewWedge
from semnav.mapping.grid import GridFrame, Padding

READ_RULES = ("max", "median_nonzero")
"""How a frontier's P_S is read from V (see the module docstring)."""


@dataclass(frozen=True)
class ValueMapConfig:
    """Value-map reading options.

    Attributes:
        read_radius_m: radius in metres around a frontier waypoint read for its P_S (0: its cell).
        unscored_prior: P_S of a frontier with no scored cell near it, in [0, 1].
        read: ``"max"`` (the maximum V near the waypoint) or ``"median_nonzero"`` (the median of the
            non-zero V near it, the authors' code).
        confidence_floor: visible cells' confidence lifted into ``[floor, 1]``, in [0, 1) (VLFM: 0.25).
        decision_threshold: a new view's cell with confidence below this and below the stored one is
            ignored, in [0, 1] (VLFM: 0.35; 0 ignores nothing).
    """

    read_radius_m: float = 0.5
    unscored_prior: float = 0.5
    read: str = "max"
    confidence_floor: float = 0.0
    decision_threshold: float = 0.0

    def __post_init__(self) -> None:
        if self.read not in READ_RULES:
            raise ValueError(f"read must be one of {READ_RULES}, got {self.read!r}")
        if not 0.0 <= self.confidence_floor < 1.0:
            raise ValueError(f"confidence_floor must lie in [0, 1), got {self.confidence_floor}")
        if not 0.0 <= self.decision_threshold <= 1.0:
            raise ValueError(f"decision_threshold must lie in [0, 1], got {self.decision_threshold}")
        if self.read_radius_m < 0.0:
            raise ValueError(f"read_radius_m must be >= 0, got {self.read_radius_m}")
        if not 0.0 <= self.unscored_prior <= 1.0:
            raise ValueError(f"unscored_prior must be in [0, 1], got {self.unscored_prior}")


def view_confidence(wedge: ViewWedge, hfov: float, floor: float = 0.0) -> NDArray[np.float32]:
    """Per-cell confidence of one view inside its window.

    Args:
        wedge: the view's visible cells (episode frame, with its pose).
        hfov: horizontal field of view in radians.
        floor: visible cells inside the field of view get ``floor + (1 - floor) cos^2(...)``.

    Returns:
        (window rows, window cols) float32 in [0, 1]; 0 outside the visible mask.
    """
    conf = np.zeros(wedge.mask.shape, dtype=np.float32)
    if wedge.empty:
        return conf
    frame, pose, win = wedge.frame, wedge.pose, wedge.window
    rr, cc = np.nonzero(wedge.mask)
    # Cell centres relative to the camera, metres.
    dx = (cc + (win.c0 + frame.col0 + 0.5)) * frame.res - pose.x
    dy = (rr + (win.r0 + frame.row0 + 0.5)) * frame.res - pose.y
    theta = np.arctan2(dy, dx) - pose.yaw
    theta = (theta + math.pi) % (2.0 * math.pi) - math.pi
    c = np.cos((math.pi / hfov) * theta) ** 2
    if floor > 0.0:
        c = floor + (1.0 - floor) * c
    c[np.abs(theta) >= hfov / 2.0] = 0.0
    conf.reshape(-1)[rr * wedge.mask.shape[1] + cc] = c  # a flat index: faster than (rr, cc)
    return conf


def _ranges(wedge: ViewWedge) -> NDArray[np.float32]:
    """(window rows, window cols) float32 distance in metres from the view's pose to each cell centre."""
    c = wedge.frame.cell_centers(wedge.window)
    return np.hypot(c[..., 0] - wedge.pose.x, c[..., 1] - wedge.pose.y).astype(np.float32)


def fuse(
    value: NDArray[np.float32], confidence: NDArray[np.float32], c_cur: NDArray[np.float32], score: float
) -> None:
    """Fuse one view into V and C in place (the paper's update, cells with ``c_cur > 0`` only).

    Args:
        value: (...) float32 V, modified in place.
        confidence: (...) float32 C, same shape, modified in place.
        c_cur: (...) float32 current-view confidence, same shape.
        score: the view's value in [0, 1].

    >>> v = np.array([0.2, 0.3], np.float32); c = np.array([0.5, 0.7], np.float32)
    >>> fuse(v, c, np.array([1.0, 0.0], np.float32), 0.8)
    >>> [round(float(x), 4) for x in v], [round(float(x), 4) for x in c]
    ([0.6, 0.3], [0.8333, 0.7])
    """
    m = c_cur > 0.0
    if not m.any():
        return
    cc = c_cur[m]
    cp = confidence[m]
    denom = cc + cp
    value[m] = (cc * np.float32(score) + cp * value[m]) / denom
    confidence[m] = (cc * cc + cp * cp) / denom


def fuse_confidence(confidence: NDArray[np.float32], c_cur: NDArray[np.float32]) -> None:
    """The confidence half of :func:`fuse` (it does not depend on the score), in place.

    >>> c = np.array([0.5, 0.7], np.float32)
    >>> fuse_confidence(c, np.array([1.0, 0.0], np.float32)); [round(float(x), 4) for x in c]
    [0.8333, 0.7]
    """
    m = c_cur > 0.0
    if m.any():
        cc, cp = c_cur[m], confidence[m]
        confidence[m] = (cc * cc + cp * cp) / (cc + cp)


class ValueMap:
    """V and C channels (float32, 0 where never seen) on a growing frame.

    Args:
        frame: the grid frame.
        hfov: camera horizontal field of view in radians.
        config: reading options.
    """

    def __init__(self, frame: GridFrame, hfov: float, config: ValueMapConfig) -> None:
        if not 0.0 < hfov < math.pi:
            raise ValueError(f"hfov must be in (0, pi) radians, got {hfov}")
        self.frame = frame
        self.hfov = hfov
        self.config = config
        self.value: NDArray[np.float32] = np.zeros(frame.shape, dtype=np.float32)
        self.confidence: NDArray[np.float32] = np.zeros(frame.shape, dtype=np.float32)
        self.requested: NDArray[np.float32] = np.zeros(frame.shape, dtype=np.float32)
        """C once every view passed to :meth:`request` is fused (see the module docstring)."""
        self.requested_range: NDArray[np.float32] = np.full(frame.shape, np.inf, dtype=np.float32)
        """The shortest distance (metres) from which each cell was asked about (inf: never)."""

    def grow(self, frame: GridFrame, padding: Padding) -> None:
        """Move every channel onto a grown ``frame``."""
        self.value = padding.apply(self.value, 0.0)
        self.confidence = padding.apply(self.confidence, 0.0)
        self.requested = padding.apply(self.requested, 0.0)
        self.requested_range = padding.apply(self.requested_range, np.inf)
        self.frame = frame

    def _view_confidence(self, wedge: ViewWedge, stored: NDArray[np.float32]) -> NDArray[np.float32]:
        """The view's confidence in its window, cells the decision threshold drops against ``stored`` at 0."""
        cfg = self.config
        c_cur = view_confidence(wedge, self.hfov, cfg.confidence_floor)
        if cfg.decision_threshold > 0.0:
            c_cur[(c_cur < cfg.decision_threshold) & (c_cur < stored)] = 0.0
        return c_cur

    def update(self, wedge: ViewWedge, score: float) -> None:
        """Fuse one scored view.

        Args:
            wedge: the view's visible cells, on this map's frame or on one it grew from (a score
                that arrives late lands in the cells of the view it was asked about).
            score: the scorer's value for the view, in [0, 1].

        Raises:
            ValueError: a score out of [0, 1], or a wedge of another lattice or episode.
        """
        if not (math.isfinite(score) and 0.0 <= score <= 1.0):
            raise ValueError(f"score must be a number in [0, 1], got {score!r}")
        wedge = wedge.on(self.frame)
        if wedge.empty:
            return
        sl = wedge.window.slices
        c = self.confidence[sl]
        fuse(self.value[sl], c, self._view_confidence(wedge, c), score)

    def request(self, wedge: ViewWedge) -> None:
        """Note that a score of this view was asked for: fuse its confidence into :attr:`requested`."""
        wedge = wedge.on(self.frame)
        if not wedge.empty:
            sl = wedge.window.slices
            req = self.requested[sl]
            c_cur = self._view_confidence(wedge, req)
            fuse_confidence(req, c_cur)
            m = c_cur > 0.0
            rng = self.requested_range[sl]
            rng[m] = np.minimum(rng[m], _ranges(wedge)[m])

    def gain(self, wedge: ViewWedge, closer: float = 0.0) -> float:
        """What scoring this view would add, in [0, 1] (formula in the module docstring), against
        the confidence of every view scored or asked about so far; 0 for an empty view.

        Args:
            wedge: the view.
            closer: in [0, 1): a cell seen from at most this share of the shortest distance it was
                asked about from counts as new (its whole ``c_cur``): a much closer look at it. 0: off.
        """
        wedge = wedge.on(self.frame)
        if wedge.empty:
            return 0.0
        sl = wedge.window.slices
        req = self.requested[sl]
        c_cur = self._view_confidence(wedge, req)
        m = c_cur > 0.0
        if not m.any():
            return 0.0
        cc, cp = c_cur[m].astype(np.float64), req[m].astype(np.float64)
        rise = np.maximum(cc * (cc - cp) / (cc + cp), 0.0)
        if closer > 0.0:
            rise = np.where(_ranges(wedge)[m] < closer * self.requested_range[sl][m], cc, rise)
        return float(rise.sum() / cc.sum())

    def probability_at(self, xy: tuple[float, float]) -> float:
        """P_S at an episode-frame point (metres), by ``config.read`` over the scored cells within the read radius.

        Returns ``config.unscored_prior`` when no cell with C > 0 lies within the radius (or, for
        ``median_nonzero``, none has a non-zero V).
        """
        f = self.frame
        rad = self.config.read_radius_m
        if rad == 0.0:
            cell = f.world_to_cell(np.array([xy[0], xy[1]]))
            r, c = int(cell[0]), int(cell[1])
            if not (0 <= r < f.rows and 0 <= c < f.cols) or self.confidence[r, c] <= 0.0:
                return self.config.unscored_prior
            return self._read(self.value[r, c:c + 1])
        lo = f.world_to_cell(np.array([xy[0] - rad, xy[1] - rad]))
        hi = f.world_to_cell(np.array([xy[0] + rad, xy[1] + rad]))
        r0, c0 = max(0, int(lo[0])), max(0, int(lo[1]))
        r1, c1 = min(f.rows, int(hi[0]) + 1), min(f.cols, int(hi[1]) + 1)
        if r1 <= r0 or c1 <= c0:
            return self.config.unscored_prior
        rr, cc = np.mgrid[r0:r1, c0:c1]
        centres = f.cell_to_world(np.stack([rr, cc], axis=-1))
        near = (centres[..., 0] - xy[0]) ** 2 + (centres[..., 1] - xy[1]) ** 2 <= rad * rad
        scored = near & (self.confidence[r0:r1, c0:c1] > 0.0)
        if not scored.any():
            return self.config.unscored_prior
        return self._read(self.value[r0:r1, c0:c1][scored])

    def _read(self, vals: NDArray[np.float32]) -> float:
        """P_S from the V of the scored cells near a point (non-empty), by ``config.read``."""
        if self.config.read == "median_nonzero":
            vals = vals[vals != 0.0]
            return float(np.median(vals)) if vals.size else self.config.unscored_prior
        return float(vals.max())

    def frontier_probability(self, frontier: Frontier) -> float:
        """P_S of a frontier, read at its waypoint (rule in the module docstring)."""
        return self.probability_at(frontier.waypoint)
