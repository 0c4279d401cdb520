"""The camera an agent maps and detects with: :class:`CameraSpec` (re-exported by :mod:`semnav.datatypes`).

Frames:

* **Optical frame** (OpenCV, what pixels and Z-depth refer to): x right, y down, z forward, metres.
* **Camera body frame** (REP 103): x along the optical axis, y left, z up. The optical frame is the
  body frame turned by the fixed rotation :data:`OPTICAL_TO_BODY`.
* **Mount**: the body frame's pose on the robot base (base_footprint, on the floor; REP 103): ``x_m``
  forward and ``y_m`` left of the base centre, ``height_m`` above the floor, then ``yaw`` (left
  positive), ``pitch`` (positive looks **down**, REP 103's rotation about the base's y axis) and
  ``roll``, composed as ROS's fixed-axis roll-pitch-yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

The default camera is Habitat's: a symmetric pinhole (``fx = fy = (W/2) / tan(hfov/2)``, principal point
at the image centre) at the base centre, 0.88 m up, level (pitch 0, roll 0, yaw 0). Everything that
lifts pixels keeps its pitch-0 arithmetic for such a camera (records of today's runs do not change) and
takes a general path for a pitched or rolled one (:attr:`CameraSpec.is_level`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.pose import Pose2D, wrap_angle

MAX_CAMERA_SIDE = 16384
"""Largest image side (pixels) a :class:`CameraSpec` accepts (beyond any depth camera made)."""

MAX_TILT_RAD = math.radians(80.0)
"""Largest |pitch| and |roll| (radians) a camera may have: beyond it a column of pixels no longer looks
over the floor ahead and the visible wedge is undefined."""

OPTICAL_TO_BODY: NDArray[np.float64] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
"""(3, 3) rotation taking optical-frame vectors (x right, y down, z forward) to the camera body frame
(x forward, y left, z up): ``body = OPTICAL_TO_BODY @ optical``."""


def rpy_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """(3, 3) rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (ROS fixed-axis roll-pitch-yaw), radians.

    >>> bool(np.allclose(rpy_matrix(0.0, math.pi / 2, 0.0) @ [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]))
    True
    """
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera mounted on the robot (see the module docstring for its frames).

    Attributes:
        width: image width in pixels (1 to 16384).
        height: image height in pixels (1 to 16384).
        hfov: horizontal field of view in RADIANS, in (0, pi) (with explicit intrinsics: the angle
            between the image's left and right edges, :meth:`from_intrinsics` computes it).
        height_m: camera height above the floor in metres (> 0): the mount's z.
        min_depth: depth normalisation lower bound in metres (Habitat: 0.5; >= 0).
        max_depth: depth normalisation upper bound in metres (Habitat: 5.0; finite, > min_depth).
        fx_px, fy_px, cx_px, cy_px: explicit intrinsics in pixels (a CameraInfo's K: non-square pixels,
            an off-centre principal point); all four or none (None: the symmetric pinhole of ``hfov``).
        x_m, y_m: the mount's offset from the base centre, metres, forward and left.
        roll, pitch, yaw: the mount's rotation, radians (REP 103; pitch > 0 looks down); |roll| and
            |pitch| at most :data:`MAX_TILT_RAD`.

    Raises:
        ValueError: a value out of its range (NaN included).
    """

    width: int = 640
    height: int = 480
    hfov: float = math.radians(79.0)
    height_m: float = 0.88
    min_depth: float = 0.5
    max_depth: float = 5.0
    fx_px: float | None = None
    fy_px: float | None = None
    cx_px: float | None = None
    cy_px: float | None = None
    x_m: float = 0.0
    y_m: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name, v in (("width", self.width), ("height", self.height)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"camera {name} must be an integer number of pixels, got {v!r}")
        if not (0 < self.width <= MAX_CAMERA_SIDE and 0 < self.height <= MAX_CAMERA_SIDE):
            raise ValueError(f"camera size must be positive and at most {MAX_CAMERA_SIDE} pixels a side, "
                             f"got {self.width}x{self.height}")
        if not 0.0 < self.hfov < math.pi:
            raise ValueError(f"hfov must be in (0, pi) radians, got {self.hfov}")
        if not 0.0 <= self.min_depth < self.max_depth < math.inf:
            raise ValueError(f"need 0 <= min_depth < max_depth (finite metres), got {self.min_depth}, {self.max_depth}")
        if not (math.isfinite(self.height_m) and self.height_m > 0.0):
            raise ValueError(f"camera height must be > 0 metres, got {self.height_m}")
        k = (self.fx_px, self.fy_px, self.cx_px, self.cy_px)
        if any(v is not None for v in k):
            if any(v is None for v in k):
                raise ValueError(f"give all of fx_px, fy_px, cx_px, cy_px or none, got {k}")
            fx, fy, cx, cy = (float(q) for q in k if q is not None)
            if not (math.isfinite(fx) and math.isfinite(fy) and fx > 0.0 and fy > 0.0):
                raise ValueError(f"focal lengths must be > 0 pixels, got fx={fx}, fy={fy}")
            if not (math.isfinite(cx) and math.isfinite(cy)):
                raise ValueError(f"principal point must be finite pixels, got cx={cx}, cy={cy}")
        for name, x in (("x_m", self.x_m), ("y_m", self.y_m), ("yaw", self.yaw)):
            if not math.isfinite(x):
                raise ValueError(f"camera {name} must be finite, got {x}")
        for name, x in (("roll", self.roll), ("pitch", self.pitch)):
            if not (math.isfinite(x) and abs(x) <= MAX_TILT_RAD):
                raise ValueError(f"camera {name} must be within +-{math.degrees(MAX_TILT_RAD):g} degrees "
                                 f"(radians), got {x}")

    @classmethod
    def from_intrinsics(cls, width: int, height: int, fx: float, fy: float, cx: float, cy: float, *,
                        height_m: float = 0.88, min_depth: float = 0.5, max_depth: float = 5.0,
                        x_m: float = 0.0, y_m: float = 0.0, roll: float = 0.0, pitch: float = 0.0,
                        yaw: float = 0.0) -> CameraSpec:
        """A camera of explicit pinhole intrinsics (pixels; a CameraInfo's K), hfov computed from them.

        >>> c = CameraSpec.from_intrinsics(640, 480, 500.0, 520.0, 300.0, 250.0)
        >>> (c.fx, c.fy, c.cx, c.cy)
        (500.0, 520.0, 300.0, 250.0)
        """
        hfov = math.atan2(cx, fx) + math.atan2(width - cx, fx)
        return cls(int(width), int(height), hfov, height_m, min_depth, max_depth, float(fx), float(fy),
                   float(cx), float(cy), x_m, y_m, roll, pitch, yaw)

    @property
    def has_intrinsics(self) -> bool:
        """Whether the intrinsics are explicit (else derived from ``hfov``)."""
        return self.fx_px is not None

    @property
    def fx(self) -> float:
        """Focal length in pixels, horizontal."""
        if self.fx_px is not None:
            return float(self.fx_px)
        return (self.width / 2.0) / math.tan(self.hfov / 2.0)

    @property
    def fy(self) -> float:
        """Focal length in pixels, vertical (equal to fx without explicit intrinsics)."""
        if self.fy_px is not None:
            return float(self.fy_px)
        return self.fx

    @property
    def cx(self) -> float:
        """Principal point column in pixels (the image centre without explicit intrinsics)."""
        return float(self.cx_px) if self.cx_px is not None else self.width / 2.0

    @property
    def cy(self) -> float:
        """Principal point row in pixels (the image centre without explicit intrinsics)."""
        return float(self.cy_px) if self.cy_px is not None else self.height / 2.0

    @property
    def vfov(self) -> float:
        """Vertical field of view in radians (top edge to bottom edge)."""
        if self.fy_px is not None:
            return math.atan2(self.cy, self.fy) + math.atan2(self.height - self.cy, self.fy)
        return 2.0 * math.atan((self.height / 2.0) / self.fy)

    @property
    def fov_left(self) -> float:
        """Radians from the optical axis to the image's left edge (hfov / 2 when centred)."""
        return math.atan2(self.cx, self.fx) if self.has_intrinsics else self.hfov / 2.0

    @property
    def fov_right(self) -> float:
        """Radians from the optical axis to the image's right edge (hfov / 2 when centred)."""
        return math.atan2(self.width - self.cx, self.fx) if self.has_intrinsics else self.hfov / 2.0

    @property
    def fov_up(self) -> float:
        """Radians from the optical axis to the image's top edge (vfov / 2 when centred)."""
        return math.atan2(self.cy, self.fy) if self.has_intrinsics else self.vfov / 2.0

    @property
    def fov_down(self) -> float:
        """Radians from the optical axis to the image's bottom edge (vfov / 2 when centred)."""
        return math.atan2(self.height - self.cy, self.fy) if self.has_intrinsics else self.vfov / 2.0

    @property
    def is_level(self) -> bool:
        """Pitch 0 and roll 0: the optical axis is horizontal and image columns are vertical."""
        return self.pitch == 0.0 and self.roll == 0.0

    def intrinsics(self) -> NDArray[np.float64]:
        """The (3, 3) pinhole matrix K in pixels."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def tilt_matrix(self) -> NDArray[np.float64]:
        """(3, 3) rotation from the optical frame to the camera's *level* frame (x forward along the
        mount's yaw, y left, z up): ``Ry(pitch) Rx(roll) OPTICAL_TO_BODY`` (the yaw is in :meth:`view_pose`)."""
        return rpy_matrix(self.roll, self.pitch, 0.0) @ OPTICAL_TO_BODY

    def view_pose(self, pose: Pose2D) -> Pose2D:
        """The camera's planar pose (position on the floor plan, heading of its optical axis) for a base
        pose in any frame; ``pose`` itself when the camera sits at the base centre facing forward."""
        if self.x_m == 0.0 and self.y_m == 0.0 and self.yaw == 0.0:
            return pose
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        return Pose2D(pose.x + c * self.x_m - s * self.y_m, pose.y + s * self.x_m + c * self.y_m,
                      wrap_angle(pose.yaw + self.yaw))

    def denormalize_depth(self, depth: NDArray[np.floating[Any]]) -> NDArray[np.float32]:
        """Habitat-normalised depth in [0, 1] -> metres (same shape). 0 stays 0 (invalid)."""
        d = np.asarray(depth, dtype=np.float32)
        metres = self.min_depth + d * (self.max_depth - self.min_depth)
        return np.where(d > 0.0, metres, 0.0).astype(np.float32)


__all__ = ["MAX_CAMERA_SIDE", "MAX_TILT_RAD", "OPTICAL_TO_BODY", "CameraSpec", "rpy_matrix"]
