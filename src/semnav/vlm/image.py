"""Encode an RGB frame as the JPEG a remote VLM receives."""

from __future__ import annotations

import base64

import cv2
import numpy as np
from numpy.typing import NDArray


def check_rgb(rgb: NDArray[np.uint8]) -> None:
    """Raise ValueError unless ``rgb`` is an (H, W, 3) uint8 array with H, W > 0."""
    a = np.asarray(rgb)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] == 0 or a.shape[1] == 0 or a.dtype != np.uint8:
        raise ValueError(f"rgb must be an (H, W, 3) uint8 array, got shape {a.shape} dtype {a.dtype}")


def resized_shape(height: int, width: int, max_side: int) -> tuple[int, int]:
    """(height, width) scaled down, aspect kept, so that the longer side is at most ``max_side`` px.

    Never scales up; each side stays at least 1 px.

    >>> resized_shape(480, 640, 512)
    (384, 512)
    >>> resized_shape(100, 50, 512)
    (100, 50)
    """
    longest = max(height, width)
    if max_side <= 0 or longest <= max_side:
        return height, width
    s = max_side / longest
    return max(1, round(height * s)), max(1, round(width * s))


def encode_jpeg(rgb: NDArray[np.uint8], max_side: int = 512, quality: int = 90) -> bytes:
    """JPEG bytes of an (H, W, 3) uint8 RGB image, shrunk (INTER_AREA) so its longer side <= ``max_side``.

    Args:
        rgb: (H, W, 3) uint8, RGB channel order.
        max_side: longest side of the encoded image in pixels; 0 or less keeps the size.
        quality: JPEG quality 1..100.

    Raises:
        ValueError: if ``rgb`` is not (H, W, 3) uint8 or encoding fails.
    """
    check_rgb(rgb)
    h, w = rgb.shape[:2]
    nh, nw = resized_shape(h, w, max_side)
    img: NDArray[np.uint8] = np.ascontiguousarray(rgb)
    if (nh, nw) != (h, w):
        img = np.asarray(cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA), dtype=np.uint8)
    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)]
    )
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def jpeg_data_url(jpeg: bytes) -> str:
    """``data:image/jpeg;base64,...`` URL of JPEG bytes (the chat-completions image_url form)."""
    return "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")
