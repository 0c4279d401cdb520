"""Value objects shared across semnav.

Frames used throughout:

* **World frame** (simulator only): floor plan in the x-y plane, z up, metres; yaw in radians,
  counter-clockwise from +x (so a left turn increases yaw). Agents never see it.
* **Episode frame** (what the agent maps in): origin at the episode start, x forward, y to the
  left, z up, metres; yaw in radians, positive to the left. It is Habitat's GPS/compass frame with
  the second axis flipped: ``x = gps[0]`` (forward), ``y = -gps[1]`` (gps[1] is to the right),
  ``yaw = compass``.
* **Camera frame**: OpenCV convention, x right, y down, z forward along the optical axis, metres.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray


class Action(enum.IntEnum):
    """Discrete ObjectNav actions with habitat-lab's ``HabitatSimActions`` numbering."""

    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3


def wrap_angle(angle: float) -> float:
    """Wrap an angle in radians to [-pi, pi).

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position in metres and heading in radians (CCW positive) in some frame."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> NDArray[np.float64]:
        """Position as a (2,) float64 array in metres."""
        return np.array([self.x, self.y], dtype=np.float64)

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance in metres between the two positions."""
        return math.hypot(self.x - other.x, self.y - other.y)

    @staticmethod
    def from_gps_compass(gps: NDArray[np.floating[Any]], compass: NDArray[np.floating[Any]] | float) -> Pose2D:
        """Episode-frame pose from Habitat's GPS ``[forward, right]`` and compass (left positive).

        >>> Pose2D.from_gps_compass(np.array([1.0, 2.0]), np.array([0.5]))
        Pose2D(x=1.0, y=-2.0, yaw=0.5)
        """
        c = float(np.asarray(compass).reshape(-1)[0])
        g = np.asarray(gps, dtype=np.float64).reshape(-1)
        return Pose2D(float(g[0]), float(-g[1]), c)


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole depth camera mounted on the agent, looking along its heading, pitch 0.

    Attributes:
        width: image width in pixels.
        height: image height in pixels.
        hfov: horizontal field of view in RADIANS.
        height_m: camera height above the floor in metres.
        min_depth: depth normalisation lower bound in metres (Habitat: 0.5).
        max_depth: depth normalisation upper bound in metres (Habitat: 5.0).
    """

    width: int = 640
    height: int = 480
    hfov: float = math.radians(79.0)
    height_m: float = 0.88
    min_depth: float = 0.5
    max_depth: float = 5.0

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if not 0.0 < self.hfov < math.pi:
            raise ValueError(f"hfov must be in (0, pi) radians, got {self.hfov}")
        if not 0.0 <= self.min_depth < self.max_depth:
            raise ValueError(f"need 0 <= min_depth < max_depth, got {self.min_depth}, {self.max_depth}")

    @property
    def fx(self) -> float:
        """Focal length in pixels, horizontal (square pixels: fy == fx)."""
        return (self.width / 2.0) / math.tan(self.hfov / 2.0)

    @property
    def fy(self) -> float:
        """Focal length in pixels, vertical (equal to fx)."""
        return self.fx

    @property
    def cx(self) -> float:
        """Principal point column (image centre) in pixels."""
        return self.width / 2.0

    @property
    def cy(self) -> float:
        """Principal point row (image centre) in pixels."""
        return self.height / 2.0

    @property
    def vfov(self) -> float:
        """Vertical field of view in radians implied by hfov and the aspect ratio."""
        return 2.0 * math.atan((self.height / 2.0) / self.fy)

    def intrinsics(self) -> NDArray[np.float64]:
        """The (3, 3) pinhole matrix K in pixels."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def denormalize_depth(self, depth: NDArray[np.floating[Any]]) -> NDArray[np.float32]:
        """Habitat-normalised depth in [0, 1] -> metres (same shape). 0 stays 0 (invalid)."""
        d = np.asarray(depth, dtype=np.float32)
        metres = self.min_depth + d * (self.max_depth - self.min_depth)
        return np.where(d > 0.0, metres, 0.0).astype(np.float32)


@dataclass(frozen=True, eq=False)
class Observation:
    """One egocentric ObjectNav observation, with Habitat's keys, shapes and dtypes.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W, 1) float32, normalised to [0, 1] over [min_depth, max_depth] metres.
        gps: (2,) float32, [forward, right] metres in the episode-start frame.
        compass: (1,) float32, heading in radians relative to the start, positive to the left.
        objectgoal: (1,) int64 HM3D goal id.
    """

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    gps: NDArray[np.float32]
    compass: NDArray[np.float32]
    objectgoal: NDArray[np.int64]

    @staticmethod
    def from_dict(obs: dict[str, Any]) -> Observation:
        """Build from a Habitat-style observation dict (extra keys ignored)."""
        missing = [k for k in ("rgb", "depth", "gps", "compass", "objectgoal") if k not in obs]
        if missing:
            raise KeyError(f"observation lacks keys {missing}")
        return Observation(obs["rgb"], obs["depth"], obs["gps"], obs["compass"], obs["objectgoal"])

    def to_dict(self) -> dict[str, Any]:
        """The Habitat-style dict form."""
        return {
            "rgb": self.rgb,
            "depth": self.depth,
            "gps": self.gps,
            "compass": self.compass,
            "objectgoal": self.objectgoal,
        }

    @property
    def pose(self) -> Pose2D:
        """Agent pose in the episode frame (x forward, y left)."""
        return Pose2D.from_gps_compass(self.gps, self.compass)


@dataclass(frozen=True, eq=False)
class Detection:
    """A detected target instance in one image.

    Attributes:
        category: target category name.
        score: detector confidence in [0, 1].
        mask: (H, W) bool pixel mask.
        box: (x0, y0, x1, y1) pixel box, inclusive-exclusive.
    """

    category: str
    score: float
    mask: NDArray[np.bool_]
    box: tuple[int, int, int, int]


@dataclass(frozen=True, eq=False)
class Frontier:
    """A frontier segment between explored free space and unknown space.

    Attributes:
        id: stable id; a frontier that persists across steps keeps it.
        waypoint: (x, y) navigation target in metres, episode frame (arc-length midpoint of
            the boundary, snapped to a navigable cell).
        length_m: boundary length in metres.
        cells: (K, 2) int (row, col) grid cells of the boundary, ordered along it.
    """

    id: int
    waypoint: tuple[float, float]
    length_m: float
    cells: NDArray[np.int64] = field(repr=False)


@dataclass(frozen=True, eq=False)
class LabelFrames:
    """Simulator ground-truth label frames aligned with an RGB frame (for stand-ins and plots).

    Only simulator-side components (``GroundTruthDetector``, ``SimSemanticScorer``, viz) read these;
    they describe exactly what the camera sees and nothing more.

    Attributes:
        semantic: (H, W) int32 semantic id per pixel (see :mod:`semnav.categories`), -1 = nothing.
        instance: (H, W) int32 object instance id per pixel, 0 = structure (walls, floor), -1 = nothing.
        room: (H, W) int32 index into ``room_types`` of the room the surface belongs to, -1 = none.
        room_types: room type name per room index.
        depth_m: (H, W) float32 metric z-depth in metres (np.inf where nothing was hit), if given.
    """

    semantic: NDArray[np.int32]
    instance: NDArray[np.int32]
    room: NDArray[np.int32]
    room_types: tuple[str, ...]
    depth_m: NDArray[np.float32] | None = None
