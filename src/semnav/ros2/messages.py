"""ROS 2 messages <-> numpy values: images, camera info, odometry, twists, poses, maps, markers, strings.

Readers take any object with a message's fields (an rclpy message, a rosbags dataclass); builders make
messages through a :class:`~semnav.ros2.kit.MessageKit`. Frames follow REP 103 (x forward, y left, z up,
yaw counter-clockwise) and REP 105 (``map`` -> ``odom`` -> ``base_link``); camera frames are optical (z
forward, x right, y down). Times are float seconds (``stamp.sec + 1e-9 stamp.nanosec``); planar poses are
(x, y, yaw) in metres and radians.

A message the node cannot use raises :class:`BadMessage` with one line naming what is wrong (the node
turns it into a throttled warning).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.errors import SemNavError
from semnav.ros2.kit import MessageKit

COLOUR_ENCODINGS: dict[str, tuple[int, tuple[int, ...]]] = {
    "rgb8": (3, (0, 1, 2)), "bgr8": (3, (2, 1, 0)), "rgba8": (4, (0, 1, 2)), "bgra8": (4, (2, 1, 0)),
    "mono8": (1, (0, 0, 0)), "8UC3": (3, (0, 1, 2)), "8UC1": (1, (0, 0, 0)),
}
"""Colour encodings read as RGB: encoding -> (channels, source channel of R, G, B). ``8UC3`` is taken as RGB."""

DEPTH_ENCODINGS: dict[str, Any] = {"32FC1": np.float32, "16UC1": np.uint16, "mono16": np.uint16}
"""Depth encodings (REP 118): ``32FC1`` metres, ``16UC1`` (and ``mono16``) millimetres."""

LABEL_ENCODING = "32SC3"
"""The sim's label image: semantic id, instance id, room index per pixel (int32, -1 none)."""


class BadMessage(SemNavError, ValueError):
    """A message the node cannot use (unknown encoding, sizes that do not add up): one line naming it."""


# --------------------------------------------------------------------------- time, header
def stamp_s(stamp: Any) -> float:
    """``builtin_interfaces/Time`` -> float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def time_msg(kit: MessageKit, t: float) -> Any:
    """Float seconds (>= 0) -> ``builtin_interfaces/Time`` (nanoseconds rounded)."""
    ns = int(round(t * 1e9))
    return kit.msg("builtin_interfaces/msg/Time", sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(kit: MessageKit, t: float, frame_id: str) -> Any:
    """``std_msgs/Header`` at ``t`` seconds in ``frame_id``."""
    return kit.msg("std_msgs/msg/Header", stamp=time_msg(kit, t), frame_id=frame_id)


# --------------------------------------------------------------------------- images
def _pixels(msg: Any, dtype: Any, channels: int, topic: str) -> NDArray[Any]:
    """The (H, W, C) array of an Image's data (row padding and byte order handled; a copy)."""
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    item = np.dtype(dtype).itemsize
    row = w * channels * item
    data = np.frombuffer(memoryview(msg.data).cast("B") if not isinstance(msg.data, np.ndarray) else msg.data,
                         dtype=np.uint8)
    if h <= 0 or w <= 0 or step < row or data.size < step * (h - 1) + row:
        raise BadMessage(f"image on {topic}: {data.size} bytes do not hold {h}x{w} {msg.encoding} pixels "
                         f"with step {step}")
    rows = np.lib.stride_tricks.as_strided(data, shape=(h, row), strides=(step, 1))
    dt = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<") if item > 1 else np.dtype(dtype)
    out = np.ascontiguousarray(rows).view(dt).reshape(h, w, channels)
    return out.astype(np.dtype(dtype), copy=False)


def image_rgb(msg: Any, topic: str = "the rgb topic") -> NDArray[np.uint8]:
    """A colour ``sensor_msgs/Image`` -> (H, W, 3) uint8 RGB (any of :data:`COLOUR_ENCODINGS`).

    Raises:
        BadMessage: another encoding, or data that does not hold the image.
    """
    enc = str(msg.encoding)
    if enc not in COLOUR_ENCODINGS:
        raise BadMessage(f"image on {topic}: encoding {enc!r} is not a colour encoding semnav reads "
                         f"({', '.join(COLOUR_ENCODINGS)})")
    channels, order = COLOUR_ENCODINGS[enc]
    px = _pixels(msg, np.uint8, channels, topic)
    return np.ascontiguousarray(px[..., list(order)])


def image_depth(msg: Any, topic: str = "the depth topic") -> NDArray[Any]:
    """A depth ``sensor_msgs/Image`` -> (H, W) float32 metres (``32FC1``) or uint16 millimetres (``16UC1``), as sent.

    REP 118: 0 (and NaN) mean no return; converting and range-limiting is the robot layer's
    (:mod:`semnav.robot`).

    Raises:
        BadMessage: another encoding, or data that does not hold the image.
    """
    enc = str(msg.encoding)
    if enc not in DEPTH_ENCODINGS:
        raise BadMessage(f"image on {topic}: encoding {enc!r} is not a depth encoding (32FC1 metres or 16UC1 "
                         "millimetres, REP 118)")
    return _pixels(msg, DEPTH_ENCODINGS[enc], 1, topic)[..., 0]


def image_labels(msg: Any, topic: str = "the labels topic") -> NDArray[np.int32]:
    """The sim's ``32SC3`` label image -> (H, W, 3) int32 (semantic, instance, room)."""
    if str(msg.encoding) != LABEL_ENCODING:
        raise BadMessage(f"image on {topic}: encoding {msg.encoding!r}, expected {LABEL_ENCODING}")
    return _pixels(msg, np.int32, 3, topic)


_ENCODING_OF: dict[tuple[str, int], str] = {("uint8", 3): "rgb8", ("uint8", 1): "mono8", ("float32", 1): "32FC1",
                                             ("uint16", 1): "16UC1", ("int32", 3): LABEL_ENCODING}


def image_msg(kit: MessageKit, a: NDArray[Any], t: float, frame_id: str, encoding: str | None = None) -> Any:
    """A ``sensor_msgs/Image`` of (H, W) or (H, W, C) ``a``: uint8 x3 rgb8 (or ``encoding="bgr8"``: channels
    swapped here), float32 32FC1, uint16 16UC1, int32 x3 32SC3; little-endian."""
    arr = np.ascontiguousarray(a)
    if arr.ndim == 2:
        arr = arr[..., None]
    enc = _ENCODING_OF.get((arr.dtype.name, arr.shape[2]))
    if enc is None:
        raise ValueError(f"no image encoding for a {arr.dtype} array of shape {a.shape}")
    if encoding == "bgr8" and enc == "rgb8":
        arr, enc = np.ascontiguousarray(arr[..., ::-1]), "bgr8"
    arr = arr.astype(arr.dtype.newbyteorder("<"), copy=False)
    h, w, c = arr.shape
    return kit.msg("sensor_msgs/msg/Image", header=header(kit, t, frame_id), height=h, width=w, encoding=enc,
                   is_bigendian=0, step=w * c * arr.dtype.itemsize, data=kit.u8(arr))


# --------------------------------------------------------------------------- camera info
@dataclass(frozen=True)
class CameraInfoValues:
    """What a ``sensor_msgs/CameraInfo`` says (pixels; the optical frame of ``frame_id``).

    Attributes:
        width, height: image size in pixels.
        fx, fy, cx, cy: the pinhole K in pixels.
        distortion_model: e.g. ``plumb_bob`` (empty: none given).
        d: the distortion coefficients (all zero: an undistorted or rectified image).
        frame_id: the camera's optical frame.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion_model: str
    d: tuple[float, ...]
    frame_id: str

    @property
    def distorted(self) -> bool:
        """Whether any distortion coefficient is non-zero (the image is not rectified)."""
        return any(abs(x) > 0.0 for x in self.d)


def camera_info(msg: Any, topic: str = "the camera_info topic") -> CameraInfoValues:
    """``sensor_msgs/CameraInfo`` -> :class:`CameraInfoValues`.

    Raises:
        BadMessage: a K with a zero or non-finite focal length, or a zero size.
    """
    k = [float(v) for v in msg.k]
    if len(k) != 9 or not all(math.isfinite(v) for v in k) or k[0] <= 0.0 or k[4] <= 0.0:
        raise BadMessage(f"camera_info on {topic}: K {k} has no positive focal lengths (an uncalibrated camera?)")
    if int(msg.width) <= 0 or int(msg.height) <= 0:
        raise BadMessage(f"camera_info on {topic}: size {msg.width}x{msg.height}")
    return CameraInfoValues(int(msg.width), int(msg.height), k[0], k[4], k[2], k[5], str(msg.distortion_model),
                            tuple(float(v) for v in msg.d), str(msg.header.frame_id))


def camera_info_msg(kit: MessageKit, width: int, height: int, fx: float, fy: float, cx: float, cy: float,
                    t: float, frame_id: str) -> Any:
    """An undistorted ``sensor_msgs/CameraInfo`` (plumb_bob, D = 0; R = I; P = [K | 0])."""
    k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return kit.msg("sensor_msgs/msg/CameraInfo", header=header(kit, t, frame_id), height=height, width=width,
                   distortion_model="plumb_bob", d=kit.f64([0.0] * 5), k=kit.f64(k),
                   r=kit.f64([1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]), p=kit.f64(p))


# --------------------------------------------------------------------------- poses, odometry, twists
def yaw_of(q: Any) -> float:
    """Yaw (radians, about z, CCW) of a ``geometry_msgs/Quaternion`` (REP 103; roll and pitch ignored)."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion(kit: MessageKit, yaw: float) -> Any:
    """The ``geometry_msgs/Quaternion`` of a rotation by ``yaw`` radians about z."""
    return kit.msg("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def pose_msg(kit: MessageKit, x: float, y: float, yaw: float, z: float = 0.0) -> Any:
    """A planar ``geometry_msgs/Pose``."""
    return kit.msg("geometry_msgs/msg/Pose", position=kit.msg("geometry_msgs/msg/Point", x=x, y=y, z=z),
                   orientation=quaternion(kit, yaw))


@dataclass(frozen=True)
class PlanarPose:
    """A stamped planar pose: ``t`` seconds, (x, y) metres and yaw radians in ``frame_id``."""

    t: float
    x: float
    y: float
    yaw: float
    frame_id: str = ""


def odometry(msg: Any, topic: str = "the odometry topic") -> PlanarPose:
    """``nav_msgs/Odometry`` -> the base's planar pose in its ``header.frame_id`` (odom).

    Raises:
        BadMessage: a non-finite pose.
    """
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    vals = (float(p.x), float(p.y), yaw_of(q))
    if not all(math.isfinite(v) for v in vals):
        raise BadMessage(f"odometry on {topic}: non-finite pose {vals}")
    return PlanarPose(stamp_s(msg.header.stamp), *vals, str(msg.header.frame_id))


def odometry_msg(kit: MessageKit, t: float, x: float, y: float, yaw: float, v: float = 0.0, w: float = 0.0,
                 frame_id: str = "odom", child_frame_id: str = "base_link") -> Any:
    """``nav_msgs/Odometry``: pose in ``frame_id``, twist (v forward m/s, w rad/s) in ``child_frame_id``."""
    cov = kit.f64([0.0] * 36)
    return kit.msg("nav_msgs/msg/Odometry", header=header(kit, t, frame_id), child_frame_id=child_frame_id,
                   pose=kit.msg("geometry_msgs/msg/PoseWithCovariance", pose=pose_msg(kit, x, y, yaw), covariance=cov),
                   twist=kit.msg("geometry_msgs/msg/TwistWithCovariance", twist=twist_msg(kit, v, w),
                                 covariance=kit.f64([0.0] * 36)))


def twist(msg: Any) -> tuple[float, float]:
    """``geometry_msgs/Twist`` (or a ``TwistStamped``) -> (v forward m/s, w yaw rad/s)."""
    tw = msg.twist if hasattr(msg, "twist") else msg
    return float(tw.linear.x), float(tw.angular.z)


def twist_msg(kit: MessageKit, v: float, w: float) -> Any:
    """``geometry_msgs/Twist`` of forward speed ``v`` m/s and yaw rate ``w`` rad/s."""
    vec = "geometry_msgs/msg/Vector3"
    return kit.msg("geometry_msgs/msg/Twist", linear=kit.msg(vec, x=float(v), y=0.0, z=0.0),
                   angular=kit.msg(vec, x=0.0, y=0.0, z=float(w)))


def pose_stamped(msg: Any) -> PlanarPose:
    """``geometry_msgs/PoseStamped`` -> :class:`PlanarPose`."""
    p = msg.pose.position
    return PlanarPose(stamp_s(msg.header.stamp), float(p.x), float(p.y), yaw_of(msg.pose.orientation),
                      str(msg.header.frame_id))


def pose_stamped_msg(kit: MessageKit, t: float, frame_id: str, x: float, y: float, yaw: float, z: float = 0.0) -> Any:
    """``geometry_msgs/PoseStamped`` of a planar pose."""
    return kit.msg("geometry_msgs/msg/PoseStamped", header=header(kit, t, frame_id), pose=pose_msg(kit, x, y, yaw, z))


def string_msg(kit: MessageKit, text: str) -> Any:
    """``std_msgs/String``."""
    return kit.msg("std_msgs/msg/String", data=text)


def json_msg(kit: MessageKit, value: Mapping[str, Any]) -> Any:
    """``std_msgs/String`` holding ``value`` as compact JSON (the status topic)."""
    return string_msg(kit, json.dumps(value, separators=(",", ":"), sort_keys=True))


# --------------------------------------------------------------------------- maps and markers
def grid_msg(kit: MessageKit, cells: NDArray[np.int8], res: float, origin: tuple[float, float, float], t: float,
             frame_id: str) -> Any:
    """``nav_msgs/OccupancyGrid`` of (rows, cols) int8 ``cells`` (-1 unknown, 0..100), rows along the grid's y.

    ``origin`` is the (x, y, yaw) of cell (0, 0)'s outer corner in ``frame_id``.
    """
    rows, cols = cells.shape
    info = kit.msg("nav_msgs/msg/MapMetaData", map_load_time=time_msg(kit, t), resolution=float(res), width=cols,
                   height=rows, origin=pose_msg(kit, *origin))
    return kit.msg("nav_msgs/msg/OccupancyGrid", header=header(kit, t, frame_id), info=info, data=kit.i8(cells))


def grid_values(msg: Any) -> tuple[NDArray[np.int8], float, tuple[float, float, float]]:
    """``nav_msgs/OccupancyGrid`` -> (rows, cols) int8 cells, resolution (m) and origin (x, y, yaw)."""
    info = msg.info
    data = np.frombuffer(memoryview(msg.data).cast("B") if not isinstance(msg.data, np.ndarray) else msg.data,
                         dtype=np.int8)
    cells = data.reshape(int(info.height), int(info.width)).copy()
    o = info.origin
    return cells, float(info.resolution), (float(o.position.x), float(o.position.y), yaw_of(o.orientation))


def p_colour(kit: MessageKit, p: float, alpha: float = 0.9) -> Any:
    """``std_msgs/ColorRGBA`` of a probability: red (0) through yellow to green (1)."""
    q = min(1.0, max(0.0, float(p)))
    return kit.msg("std_msgs/msg/ColorRGBA", r=min(1.0, 2.0 * (1.0 - q)), g=min(1.0, 2.0 * q), b=0.0, a=alpha)


MARKER_SPHERE, MARKER_LINE_STRIP, MARKER_DELETEALL = 2, 4, 3
"""``visualization_msgs/Marker`` type and action constants used here."""


def marker_msg(kit: MessageKit, t: float, frame_id: str, ns: str, ident: int, kind: int, scale: float,
               colour: Any, x: float = 0.0, y: float = 0.0, points: Iterable[tuple[float, float]] = (),
               action: int = 0, text: str = "") -> Any:
    """One ``visualization_msgs/Marker`` (a sphere at (x, y), or a line strip through ``points``)."""
    pts = [kit.msg("geometry_msgs/msg/Point", x=float(px), y=float(py), z=0.05) for px, py in points]
    vec = kit.msg("geometry_msgs/msg/Vector3", x=scale, y=scale, z=scale)
    return kit.msg("visualization_msgs/msg/Marker", header=header(kit, t, frame_id), ns=ns, id=ident, type=kind,
                   action=action, pose=pose_msg(kit, x, y, 0.0), scale=vec, color=colour, points=pts, text=text)


def marker_array_msg(kit: MessageKit, markers: Sequence[Any]) -> Any:
    """``visualization_msgs/MarkerArray``."""
    return kit.msg("visualization_msgs/msg/MarkerArray", markers=list(markers))


__all__ = ["COLOUR_ENCODINGS", "DEPTH_ENCODINGS", "LABEL_ENCODING", "BadMessage", "CameraInfoValues", "PlanarPose",
           "camera_info", "camera_info_msg", "grid_msg", "grid_values", "header", "image_depth", "image_labels",
           "image_msg", "image_rgb", "json_msg", "marker_array_msg", "marker_msg", "odometry", "odometry_msg",
           "p_colour", "pose_msg", "pose_stamped", "pose_stamped_msg", "quaternion", "stamp_s", "string_msg",
           "time_msg", "twist", "twist_msg", "yaw_of"]
