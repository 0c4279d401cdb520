"""Real sensor conventions -> what the agent reads: intrinsics, mounts, REP 118 depth, RGB encodings.

Plain values read from a driver's message *fields* (``sensor_msgs/CameraInfo``, ``sensor_msgs/Image``,
a tf transform), no ROS type. Frames: REP 103 (x forward, y left, z up), optical frames z forward, x
right, y down (see :mod:`semnav.camera`). Depth: REP 118, ``32FC1`` metres or ``16UC1`` millimetres,
0 and NaN no reading, +inf beyond range.

Every refusal is a :class:`RobotInputError` whose message is one line naming the input and the fix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.camera import OPTICAL_TO_BODY, CameraSpec


class RobotInputError(ValueError):
    """A sensor input the robot interface cannot use; ``str()`` is one line naming it and the fix."""


@dataclass(frozen=True)
class CameraInfo:
    """The fields of a ``sensor_msgs/CameraInfo`` the interface reads.

    Attributes:
        width, height: image size in pixels.
        k: the 3x3 intrinsic matrix, 9 values row-major ``[fx 0 cx; 0 fy cy; 0 0 1]`` (pixels).
        d: distortion coefficients (empty or all zero: none).
        distortion_model: ``plumb_bob``, ``rational_polynomial``, ``equidistant``, ... ("" when none).
        p: the 3x4 projection matrix, 12 values row-major, or () (a rectified image's intrinsics).
        frame_id: the optical frame's name.
    """

    width: int
    height: int
    k: tuple[float, ...]
    d: tuple[float, ...] = ()
    distortion_model: str = ""
    p: tuple[float, ...] = ()
    frame_id: str = ""

    @property
    def distorted(self) -> bool:
        """Whether the coefficients describe any distortion."""
        return any(float(x) != 0.0 for x in self.d)


@dataclass(frozen=True)
class Mount:
    """The fixed transform base_footprint (on the floor, REP 105) -> camera body frame (REP 103: x along
    the optical axis, y left, z up). Metres and radians; pitch > 0 looks down (composition as ROS's
    roll-pitch-yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``). Add base_link's height to ``z`` when the
    transform is from base_link.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.88
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    @classmethod
    def from_optical(cls, x: float, y: float, z: float, qx: float, qy: float, qz: float, qw: float) -> Mount:
        """The mount of a base -> *optical* frame transform (a tf lookup of ``camera_*_optical_frame``).

        >>> m = Mount.from_optical(0.1, 0.0, 1.0, -0.5, 0.5, -0.5, 0.5)  # the level optical frame
        >>> [round(v, 9) + 0.0 for v in (m.roll, m.pitch, m.yaw)]
        [0.0, 0.0, 0.0]
        """
        r_opt = quaternion_matrix(qx, qy, qz, qw)
        r = r_opt @ OPTICAL_TO_BODY.T  # base <- body
        pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
        return cls(x, y, z, math.atan2(float(r[2, 1]), float(r[2, 2])), pitch, math.atan2(float(r[1, 0]), float(r[0, 0])))


@dataclass(frozen=True)
class DepthRange:
    """The depth camera's usable range, metres: nearer readings are dropped, farther ones are max range."""

    min_m: float = 0.5
    max_m: float = 5.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_m) and math.isfinite(self.max_m) and 0.0 <= self.min_m < self.max_m):
            raise RobotInputError(f"depth range must be 0 <= min_m < max_m (finite metres), got {self.min_m}, {self.max_m}")


def quaternion_matrix(qx: float, qy: float, qz: float, qw: float) -> NDArray[np.float64]:
    """(3, 3) rotation of a unit quaternion (normalised here)."""
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not n > 0.0:
        raise RobotInputError("quaternion (0, 0, 0, 0) is not a rotation: give a unit quaternion")
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def yaw_from_quaternion(qx: float, qy: float, qz: float, qw: float) -> float:
    """Heading (radians, CCW about z) of an orientation quaternion (odometry's pose.orientation).

    >>> round(yaw_from_quaternion(0.0, 0.0, math.sin(0.25), math.cos(0.25)), 6)
    0.5
    """
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def camera_spec(info: CameraInfo, mount: Mount, depth_range: DepthRange = DepthRange(), rectified: bool = False,
                name: str = "camera") -> CameraSpec:
    """The :class:`~semnav.camera.CameraSpec` of a CameraInfo on a mount.

    Args:
        info: the camera's CameraInfo fields.
        mount: where it sits on the base.
        depth_range: the depth range (the map's range limit; only the depth camera's matters).
        rectified: the images are rectified (an ``image_rect`` topic): the distortion of ``info`` is the
            raw camera's and is ignored, and P's intrinsics (when given) are the image's.
        name: the camera's name in messages (``rgb``, ``depth``, the topic).

    Raises:
        RobotInputError: a distorted camera that is not rectified, a K with no focal length, a size
            of zero, a mount that is not finite or tilted beyond 80 degrees.
    """
    if info.distorted and not rectified:
        raise RobotInputError(
            f"{name} camera_info has {info.distortion_model or 'non-zero'} distortion {tuple(info.d)}: semnav needs "
            "rectified images; subscribe to the rectified topic (image_proc's image_rect) and set rectified=true")
    k = tuple(float(v) for v in info.k)
    if len(k) != 9:
        raise RobotInputError(f"{name} camera_info K must have 9 values, got {len(k)}")
    fx, cx, fy, cy = k[0], k[2], k[4], k[5]
    p = tuple(float(v) for v in info.p)
    if rectified and len(p) == 12 and p[0] > 0.0 and p[5] > 0.0:
        fx, cx, fy, cy = p[0], p[2], p[5], p[6]
    if not (fx > 0.0 and fy > 0.0):
        raise RobotInputError(f"{name} camera_info K has no focal length (fx={fx}, fy={fy}): is the camera calibrated?")
    try:
        return CameraSpec.from_intrinsics(int(info.width), int(info.height), fx, fy, cx, cy, height_m=mount.z,
                                          min_depth=depth_range.min_m, max_depth=depth_range.max_m, x_m=mount.x,
                                          y_m=mount.y, roll=mount.roll, pitch=mount.pitch, yaw=mount.yaw)
    except ValueError as e:
        raise RobotInputError(f"{name} camera: {e}") from None


DEPTH_METRES = frozenset({"32FC1"})
"""REP 118 encodings of float metres."""
DEPTH_MILLIMETRES = frozenset({"16UC1", "mono16"})
"""REP 118 encodings of uint16 millimetres."""


def decode_depth(image: NDArray[Any], encoding: str, depth_range: DepthRange | None = None) -> NDArray[np.float32]:
    """REP 118 depth -> (H, W) float32 metres.

    Args:
        image: (H, W) or (H, W, 1) array as received: float32 metres (``32FC1``) or uint16 millimetres
            (``16UC1``, ``mono16``).
        encoding: the image's encoding.
        depth_range: when given, readings nearer than ``min_m`` become 0 (no reading).

    Returns:
        Metres; 0 where there is no reading (0, NaN, -inf); +inf (beyond range) is kept.

    Raises:
        RobotInputError: an encoding that is not REP 118 depth, or data of another dtype than it says.
    """
    if encoding not in DEPTH_METRES and encoding not in DEPTH_MILLIMETRES:
        raise RobotInputError(f"depth image encoding {encoding!r} is not REP 118 depth: publish 32FC1 (metres) or "
                              "16UC1 (millimetres)")
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim != 2:
        raise RobotInputError(f"depth image must be (H, W), got shape {np.shape(image)} ({encoding})")
    if encoding in DEPTH_METRES:
        if a.dtype.kind != "f":
            raise RobotInputError(f"depth image says {encoding} (float metres) but holds {a.dtype}")
        m = a.astype(np.float32, copy=True)
        m[np.isnan(m) | (m == -np.inf) | (m < 0.0)] = 0.0
    else:
        if a.dtype != np.uint16:
            raise RobotInputError(f"depth image says {encoding} (uint16 millimetres) but holds {a.dtype}")
        m = a.astype(np.float32) / np.float32(1000.0)
    if depth_range is not None:
        m[m < np.float32(depth_range.min_m)] = 0.0
    return m


def normalize_depth_m(depth_m: NDArray[np.floating[Any]], camera: CameraSpec) -> NDArray[np.float32]:
    """(H, W) metres -> the agent's (H, W, 1) float32 Habitat-normalised depth over the camera's range.

    The simulator's rule, bit for bit (:meth:`semnav.sim.world.World.sense`): clipped to [min_depth,
    max_depth] and scaled to [0, 1], +inf (beyond range) is 1; then readings of 0 (none) are 0.
    """
    d = np.asarray(depth_m, dtype=np.float32)
    n = np.clip(d, camera.min_depth, camera.max_depth)
    n = ((n - camera.min_depth) / (camera.max_depth - camera.min_depth)).astype(np.float32)
    n[d <= 0.0] = 0.0
    return n[..., None]


_RGB_CHANNELS = {"rgb8": (3, (0, 1, 2)), "bgr8": (3, (2, 1, 0)), "rgba8": (4, (0, 1, 2)), "bgra8": (4, (2, 1, 0))}


def decode_rgb(image: NDArray[Any], encoding: str) -> NDArray[np.uint8]:
    """A colour image as received -> (H, W, 3) uint8 RGB.

    Raises:
        RobotInputError: an encoding other than rgb8, bgr8, rgba8, bgra8, mono8, or a shape that does not
            match it.
    """
    a = np.asarray(image)
    if encoding == "mono8":
        g = a[:, :, 0] if a.ndim == 3 else a
        if g.ndim != 2 or g.dtype != np.uint8:
            raise RobotInputError(f"mono8 image must be (H, W) uint8, got {a.shape} {a.dtype}")
        return np.repeat(g[:, :, None], 3, axis=2)
    if encoding not in _RGB_CHANNELS:
        raise RobotInputError(f"rgb image encoding {encoding!r} is not supported: publish rgb8, bgr8, rgba8, bgra8 "
                              "or mono8 (e.g. through image_proc's debayer)")
    n, order = _RGB_CHANNELS[encoding]
    if a.ndim != 3 or a.shape[2] != n or a.dtype != np.uint8:
        raise RobotInputError(f"{encoding} image must be (H, W, {n}) uint8, got {a.shape} {a.dtype}")
    return np.ascontiguousarray(a[:, :, list(order)])


_BUFFER_DTYPES = {"32FC1": (np.float32, 1), "16UC1": (np.uint16, 1), "mono16": (np.uint16, 1), "mono8": (np.uint8, 1),
                  "rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "rgba8": (np.uint8, 4), "bgra8": (np.uint8, 4)}


def image_from_buffer(data: bytes | bytearray | memoryview | NDArray[Any], height: int, width: int, step: int,
                      encoding: str, is_bigendian: bool = False) -> NDArray[Any]:
    """The (H, W) or (H, W, C) array of a ``sensor_msgs/Image``'s fields (rows padded to ``step`` bytes).

    Raises:
        RobotInputError: an unknown encoding, or fewer bytes than ``height * step``.
    """
    if encoding not in _BUFFER_DTYPES:
        raise RobotInputError(f"image encoding {encoding!r} is not supported (known: {', '.join(sorted(_BUFFER_DTYPES))})")
    dt, ch = _BUFFER_DTYPES[encoding]
    dtype = np.dtype(dt).newbyteorder(">" if is_bigendian else "<")
    raw = np.frombuffer(bytes(data) if not isinstance(data, np.ndarray) else data.tobytes(), dtype=np.uint8)
    row = width * ch * dtype.itemsize
    if step < row or raw.size < height * step - (step - row):
        raise RobotInputError(f"{encoding} image of {width}x{height} needs {height} rows of {row} bytes (step {step}), "
                              f"got {raw.size} bytes")
    rows = np.lib.stride_tricks.as_strided(raw, shape=(height, row), strides=(step, 1))
    a = np.ascontiguousarray(rows).view(dtype).reshape(height, width, ch).astype(dtype.newbyteorder("="))
    return a[:, :, 0] if ch == 1 else a


__all__ = ["DEPTH_METRES", "DEPTH_MILLIMETRES", "CameraInfo", "DepthRange", "Mount", "RobotInputError", "camera_spec",
           "decode_depth", "decode_rgb", "image_from_buffer", "normalize_depth_m", "quaternion_matrix",
           "yaw_from_quaternion"]
