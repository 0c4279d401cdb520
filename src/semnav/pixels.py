"""The pixels network: one small ONNX encoder-decoder shipped in the package, run with onnxruntime.

One forward pass of an RGB frame resized to the network's input (160 x 120 by default) gives

* ``logits`` (1, K, h, w): per-pixel class scores over :data:`CLASSES` (background and the six
  ObjectNav targets), read by :class:`~semnav.perception.learned.LearnedDetector`;
* ``scores`` (1, 6): per target a value in [0, 1], how good this view's direction is for finding the
  target (the training target is defined in ``tools/pixels_data.py``), read by
  :class:`~semnav.scoring.learned.LearnedScorer`.

Both parts share one :class:`PixelsNet` per model file and process (:func:`shared_net`), and a
one-frame cache: the detector and the scorer of one agent see the same frame and the network runs
once for both. The weights (``semnav/data/pixels/pixels.onnx``) were trained with torch as a tool
(``tools/pixels_train.py``); the card next to them (``pixels.json``) records the training command,
the data seed and the validation figures. Using them needs only ``onnxruntime`` (extra ``learned``).
"""

from __future__ import annotations

import hashlib
import json
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID, TARGET_CATEGORIES
from semnav.errors import DependencyNotInstalled

CLASSES: tuple[str, ...] = ("background", *TARGET_CATEGORIES)
"""The network's classes: index 0 is background, index ``1 + i`` the i-th ObjectNav target."""

INPUT_SIZE: tuple[int, int] = (160, 120)
"""(width, height) of the network's input frame, pixels."""

DEFAULT_MODEL = Path(__file__).resolve().parent / "data" / "pixels" / "pixels.onnx"
"""The shipped weights (their card: the same name with ``.json``)."""

MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32) * 255.0
STD = np.array([0.229, 0.224, 0.225], dtype=np.float32) * 255.0


def classes_of_semantic(semantic: NDArray[np.integer]) -> NDArray[np.uint8]:
    """Class index per pixel (:data:`CLASSES`) of a simulator semantic frame (H, W): 0 for all but the targets."""
    sem = np.asarray(semantic)
    out = np.zeros(sem.shape, dtype=np.uint8)
    for i, name in enumerate(TARGET_CATEGORIES):
        out[sem == SEMANTIC_ID[name]] = i + 1
    return out


def resize_rgb(rgb: NDArray[np.uint8], size: tuple[int, int] = INPUT_SIZE) -> NDArray[np.uint8]:
    """``rgb`` (H, W, 3) uint8 resized to ``size`` (width, height) by area averaging (the training path)."""
    import cv2

    if rgb.shape[1] == size[0] and rgb.shape[0] == size[1]:
        return np.ascontiguousarray(rgb)
    return np.ascontiguousarray(cv2.resize(rgb, size, interpolation=cv2.INTER_AREA))


def to_input(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """Network input (N, 3, h, w) float32 from frames (h, w, 3) or (N, h, w, 3) uint8 already at the input size."""
    x = np.asarray(rgb, dtype=np.float32)
    if x.ndim == 3:
        x = x[None]
    x = (x - MEAN) / STD
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


@dataclass(frozen=True, eq=False)
class PixelsOutput:
    """One frame through the network.

    Attributes:
        probs: (K, h, w) float32 class probabilities at the input size (softmax over :data:`CLASSES`).
        scores: (6,) float32 per ObjectNav target, in [0, 1].
    """

    probs: NDArray[np.float32]
    scores: NDArray[np.float32]


class PixelsNet:
    """The ONNX model in an onnxruntime session on one thread.

    Args:
        path: the ``.onnx`` file (default: the shipped weights).
        threads: intra-op threads (1: one core).

    Raises:
        DependencyNotInstalled: without onnxruntime (``pip install 'semnav[learned]'``).
        FileNotFoundError: no such model file.
    """

    def __init__(self, path: str | Path | None = None, threads: int = 1) -> None:
        try:
            import onnxruntime as ort
        except ImportError as e:
            raise DependencyNotInstalled("the learned detector and scorer", "learned", "onnxruntime") from e
        self.path = Path(path) if path is not None else DEFAULT_MODEL
        if not self.path.is_file():
            raise FileNotFoundError(f"no pixels model at {self.path}")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        self._session = ort.InferenceSession(str(self.path), sess_options=opts, providers=["CPUExecutionProvider"])
        self._lock = threading.Lock()
        self._last: tuple[bytes, PixelsOutput] | None = None

    @property
    def card(self) -> dict[str, Any]:
        """The model card next to the weights (``{}`` if none)."""
        card = self.path.with_suffix(".json")
        return json.loads(card.read_text()) if card.is_file() else {}

    def run_batch(self, frames: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Logits (N, K, h, w) and scores (N, 6) of frames (N, h, w, 3) uint8 at the input size."""
        logits, scores = self._session.run(["logits", "scores"], {"rgb": to_input(frames)})
        return np.asarray(logits, dtype=np.float32), np.asarray(scores, dtype=np.float32)

    def __call__(self, rgb: NDArray[np.uint8]) -> PixelsOutput:
        """The network's output for one frame (H, W, 3) uint8 of any size (resized to the input size)."""
        small = resize_rgb(rgb)
        key = hashlib.blake2b(small.tobytes(), digest_size=16).digest()
        with self._lock:
            if self._last is not None and self._last[0] == key:
                return self._last[1]
        logits, scores = self.run_batch(small)
        z = logits[0] - logits[0].max(axis=0, keepdims=True)
        e = np.exp(z)
        out = PixelsOutput((e / e.sum(axis=0, keepdims=True)).astype(np.float32), scores[0])
        with self._lock:
            self._last = (key, out)
        return out


_SHARED: dict[str, PixelsNet] = {}
_SHARED_LOCK = threading.Lock()


def shared_net(path: str | Path | None = None) -> PixelsNet:
    """The process's one :class:`PixelsNet` of ``path`` (default: the shipped weights)."""
    key = str(Path(path).resolve() if path else DEFAULT_MODEL)
    with _SHARED_LOCK:
        if key not in _SHARED:
            _SHARED[key] = PixelsNet(key)
        return _SHARED[key]


__all__ = ["CLASSES", "DEFAULT_MODEL", "INPUT_SIZE", "PixelsNet", "PixelsOutput", "classes_of_semantic",
           "resize_rgb", "shared_net", "to_input"]
