"""The episode frame of a search and the odom frame: conversions, and what the node publishes.

The agent maps in its **episode frame**: origin at the odom pose of the first frame of a search, x
forward, y left (:mod:`semnav.datatypes`). Everything the interface hands out for publishing is in
the **odom** frame (REP 105): goals, paths, frontiers, the found object, the map's origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import MapLayers, Pose2D, StepRecord, wrap_angle


def to_odom(origin: Pose2D, x: float, y: float, yaw: float = 0.0) -> Pose2D:
    """An episode-frame pose -> the odom frame, for a search whose episode frame starts at odom ``origin``."""
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    return Pose2D(origin.x + c * x - s * y, origin.y + s * x + c * y, wrap_angle(origin.yaw + yaw))


def to_episode(origin: Pose2D, pose: Pose2D) -> Pose2D:
    """An odom pose -> the episode frame (the inverse of :func:`to_odom`)."""
    dx, dy = pose.x - origin.x, pose.y - origin.y
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    return Pose2D(dx * c + dy * s, -dx * s + dy * c, wrap_angle(pose.yaw - origin.yaw))


def gps_compass(origin: Pose2D, pose: Pose2D) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Habitat's GPS ``[forward, right]`` (metres) and compass (radians, left positive) of an odom pose,
    the same arithmetic as the simulator's (:meth:`semnav.sim.world.World.gps_compass`)."""
    dx, dy = pose.x - origin.x, pose.y - origin.y
    fwd = dx * math.cos(origin.yaw) + dy * math.sin(origin.yaw)
    right = dx * math.sin(origin.yaw) - dy * math.cos(origin.yaw)
    return (np.array([fwd, right], dtype=np.float32),
            np.array([wrap_angle(pose.yaw - origin.yaw)], dtype=np.float32))


@dataclass(frozen=True)
class FrontierMarker:
    """A frontier for a marker: its waypoint in the odom frame (metres) and P_S.

    Attributes:
        id: the frontier's stable id.
        x, y: its waypoint, odom frame, metres.
        p: P_S, the probability of success read from the value map, in [0, 1].
        chosen: the agent is heading for it.
        blacklisted: the agent will not choose it again.
    """

    id: int
    x: float
    y: float
    p: float
    chosen: bool = False
    blacklisted: bool = False


@dataclass(frozen=True, eq=False)
class MapView:
    """The agent's map layers for publishing (``nav_msgs/OccupancyGrid`` and the value map), odom frame.

    Cell ``[row, col]`` covers ``[col, col + 1) x [row, row + 1)`` cells of ``resolution`` metres from
    ``origin`` along the origin's x and y axes (``OccupancyGrid.info.origin`` is exactly ``origin``).

    Attributes:
        resolution: metres per cell.
        origin: odom pose of the corner of cell (0, 0) (its yaw: the episode frame's heading).
        obstacles: (rows, cols) bool obstacle cells.
        explored: (rows, cols) bool cells seen.
        value: (rows, cols) float32 the value map V in [0, 1] (0: never scored).
        frontiers: the frontiers with P_S.
        path: the agent's planned path, odom (x, y) metres.
        found: the found object's point (odom pose, yaw 0), or None.
    """

    resolution: float
    origin: Pose2D
    obstacles: NDArray[np.bool_]
    explored: NDArray[np.bool_]
    value: NDArray[np.float32] | None
    frontiers: tuple[FrontierMarker, ...]
    path: tuple[tuple[float, float], ...]
    found: Pose2D | None

    def occupancy(self) -> NDArray[np.int8]:
        """(rows, cols) int8 ``OccupancyGrid`` data: 100 obstacle, 0 free (explored), -1 unknown (row-major
        from cell (0, 0), as the message wants)."""
        out = np.full(self.obstacles.shape, -1, dtype=np.int8)
        out[self.explored] = 0
        out[self.obstacles] = 100
        return out


def frontier_markers(origin: Pose2D, record: StepRecord) -> tuple[FrontierMarker, ...]:
    """The record's frontiers, odom frame."""
    out = []
    for f in record.frontiers:
        p = to_odom(origin, f.waypoint[0], f.waypoint[1])
        out.append(FrontierMarker(f.id, p.x, p.y, float(f.p), f.id == record.chosen_frontier, f.blacklisted))
    return tuple(out)


def map_view(origin: Pose2D, record: StepRecord) -> MapView | None:
    """The record's map in the odom frame (None: the record carries no map)."""
    layers: MapLayers | None = record.map
    if layers is None:
        return None
    fr = layers.frame
    corner = to_odom(origin, fr.col0 * fr.res, fr.row0 * fr.res)
    obstacles = layers.obstacles if layers.obstacles is not None else np.zeros_like(layers.explored)
    path = tuple((q.x, q.y) for q in (to_odom(origin, p[0], p[1]) for p in record.path))
    found = None
    if record.goal_point is not None and record.goal_confirmed:
        found = to_odom(origin, record.goal_point[0], record.goal_point[1])
    return MapView(fr.res, Pose2D(corner.x, corner.y, origin.yaw), obstacles, layers.explored, layers.value,
                   frontier_markers(origin, record), path, found)


__all__ = ["FrontierMarker", "MapView", "frontier_markers", "gps_compass", "map_view", "to_episode", "to_odom"]
