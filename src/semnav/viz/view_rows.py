"""The live view's rows, kept per entity and sent to Rerun in columns every few steps.

Logging one archetype per entity per step costs Rerun's Python layer about 0.3 to 0.5 ms a call (building
the archetype's arrow arrays, then handing them over), and a step of the live view has some fifteen of
them: more than the step itself at small image sizes. :class:`StepRows` keeps each entity's rows of an
episode (its step numbers and values) and sends them with one ``RecordingStream.send_columns`` call per
entity every :attr:`StepRows.every` steps, and when the episode ends or the stream closes; what a row
holds is the same as the ``log`` call it replaces, so the recording shows the same data at every step.

An image's format (width, height, channels) is sent as its own column only at the steps where it
changed (a map grows a few times per episode); the viewer resolves each component at the latest step
at or before the one shown, so every buffer has its format. Components that never change in an episode
(radii, colours, the depth image's metre) are logged once, static, by the caller.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

BATCH_STEPS = 16
"""Steps of an episode sent to Rerun together by default (``--view-batch``): the fewer batches, the fewer
calls into Rerun, and a live viewer shows a step up to this many steps late (an episode's last batch goes
out at its last step)."""

Columns = Callable[[Sequence[Any]], Iterable[Any]]
"""Values of an entity's rows (one per row, in step order) -> Rerun component columns, one row each."""


class _Rows:
    """The pending rows of one entity (or of one part of it, such as an image's format)."""

    def __init__(self, entity: str, columns: Columns) -> None:
        self.entity = entity
        self.columns = columns
        self.steps: list[int] = []
        self.values: list[Any] = []


class StepRows:
    """One episode's pending rows, on one timeline, sent in columns every ``every`` steps.

    Args:
        rr: the ``rerun`` module.
        stream: the recording stream (used by one thread only).
        timeline: the sequence timeline of the episode.
        every: steps per batch; 1 sends each step's rows at the end of the step (a live viewer then
            lags by ``every - 1`` steps).

    Rows are sent in a fixed order (entities in the order they first got a row) at fixed steps, so a
    recording does not depend on timing.
    """

    def __init__(self, rr: Any, stream: Any, timeline: str, every: int) -> None:
        if every < 1:
            raise ValueError(f"steps per batch must be at least 1, got {every}")
        self.rr = rr
        self.stream = stream
        self.timeline = timeline
        self.every = int(every)
        self.pending: dict[tuple[str, str], _Rows] = {}
        self.steps_pending = 0
        self.shapes: dict[str, tuple[tuple[int, ...], str]] = {}
        self.image_columns: dict[tuple[Any, str], Columns] = {}

    def add(self, entity: str, step: int, value: Any, columns: Columns, part: str = "") -> None:
        """Queue one row of ``entity`` at ``step``; ``columns`` turns the rows' values into columns."""
        key = (entity, part)
        rows = self.pending.get(key)
        if rows is None:
            rows = self.pending[key] = _Rows(entity, columns)
        rows.steps.append(step)
        rows.values.append(value)

    def add_image(self, entity: str, step: int, image: NDArray[Any], archetype: Any,
                  color_model: str | None = None) -> None:
        """Queue an image row: its bytes, and its format when it differs from the entity's last one.

        Args:
            image: (H, W) or (H, W, C) array, C-contiguous, of the dtype the viewer should read.
            archetype: ``rr.Image``, ``rr.DepthImage`` or ``rr.SegmentationImage``.
            color_model: ``"L"``, ``"RGB"`` (``rr.Image`` only) or None.
        """
        fmt = (image.shape, image.dtype.str)
        if self.shapes.get(entity) != fmt:
            self.shapes[entity] = fmt
            self.add(entity, step, self.rr.components.ImageFormat(
                width=image.shape[1], height=image.shape[0], color_model=color_model,
                channel_datatype=self.rr.ChannelDatatype.from_np_dtype(image.dtype)),
                self._image_columns(archetype, "format"), part="format")
        self.add(entity, step, np.ascontiguousarray(image).reshape(-1).view(np.uint8),
                 self._image_columns(archetype, "buffer"), part="buffer")

    def _image_columns(self, archetype: Any, part: str) -> Columns:
        key = (archetype, part)
        if key not in self.image_columns:
            self.image_columns[key] = ((lambda v: archetype.columns(format=list(v))) if part == "format"
                                       else (lambda v: archetype.columns(buffer=blobs(v))))
        return self.image_columns[key]

    def step_done(self, last: bool = False) -> bool:
        """Count one step's rows; send every entity's rows when ``every`` steps wait or ``last``; whether sent."""
        self.steps_pending += 1
        if last or self.steps_pending >= self.every:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Send every pending row now (one ``send_columns`` per entity part)."""
        rr = self.rr
        for rows in self.pending.values():
            self.stream.send_columns(rows.entity, [rr.TimeColumn(self.timeline, sequence=rows.steps)],
                                     rows.columns(rows.values))
        self.pending.clear()
        self.steps_pending = 0


class Slab:
    """Memory that images are written into where they are made, one slot after the other, so that a batch
    of an entity's rows lying side by side in one slab goes to Rerun without another copy (:func:`blobs`).

    Args:
        slots: images per slab (the batch's steps); a new slab starts when one is full.

    Each slot is written once, before its row is queued, and never again: Rerun reads the slab after.
    """

    def __init__(self, slots: int) -> None:
        self.slots = max(1, int(slots))
        self.buffer = np.empty(0, np.uint8)
        self.used = 0
        self.taken = 0

    def take(self, shape: tuple[int, ...], dtype: Any) -> NDArray[Any]:
        """A C-contiguous array of ``shape`` and ``dtype`` in the next free slot (call :meth:`keep` to keep it;
        an unkept slot is handed out again)."""
        dt = np.dtype(dtype)
        n = math.prod(shape) * dt.itemsize  # not np.prod: a thousand calls an episode
        if self.used + n > len(self.buffer):
            self.buffer = np.empty(n * self.slots, np.uint8)
            self.used = 0
        self.taken = n
        return self.buffer[self.used:self.used + n].view(dt).reshape(shape)

    def keep(self) -> None:
        """Keep the slot last taken."""
        self.used += self.taken
        self.taken = 0


def _owner(a: NDArray[Any]) -> NDArray[Any]:
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a


def _run_of(buffers: Sequence[NDArray[np.uint8]]) -> NDArray[np.uint8] | None:
    """The bytes of ``buffers`` as one view when they lie one after the other in one 1-D byte array (a
    :class:`Slab`'s), else None."""
    root = _owner(buffers[0])
    if root.ndim != 1 or root.dtype != np.uint8:
        return None
    start = end = buffers[0].ctypes.data
    for b in buffers:
        if b.ctypes.data != end or _owner(b) is not root:
            return None
        end += len(b)
    first = start - root.ctypes.data
    return root[first:first + end - start]


def blobs(buffers: Sequence[NDArray[np.uint8]]) -> Any:
    """Byte buffers as one arrow ``list<uint8 not null>`` array, the type of Rerun's image buffers, which Rerun
    takes as it is: no copy of the bytes for buffers side by side in a :class:`Slab`, else one (Rerun's own
    conversion of arrays makes three)."""
    import pyarrow as pa

    offsets = np.zeros(len(buffers) + 1, np.int32)
    np.cumsum([len(b) for b in buffers], out=offsets[1:])
    run = _run_of(buffers)
    values = np.concatenate(buffers) if run is None else run
    return pa.ListArray.from_arrays(pa.array(offsets), pa.array(values), type=BLOB_TYPE())


@functools.lru_cache(maxsize=1)
def BLOB_TYPE() -> Any:  # noqa: N802 - a constant, built once pyarrow is there
    """The arrow type of a Rerun blob (an image buffer): ``list<item: uint8 not null>``."""
    import pyarrow as pa

    return pa.list_(pa.field("item", pa.uint8(), nullable=False))


def points_columns(rr: Any) -> Columns:
    """Rows of ``(positions (N, 2), colours (N, 3) uint8 or None, labels (N) or None)`` -> ``Points2D`` columns."""

    def columns(values: Sequence[tuple[NDArray[np.float32], Any, Any]]) -> Iterable[Any]:
        lengths = [len(v[0]) for v in values]
        kw: dict[str, Any] = {"positions": np.concatenate([v[0] for v in values]).reshape(-1, 2)}
        if values[0][1] is not None:
            kw["colors"] = np.concatenate([v[1] for v in values]).reshape(-1, 3)
        if values[0][2] is not None:
            kw["labels"] = [s for v in values for s in v[2]]
        return rr.Points2D.columns(**kw).partition(lengths)

    return columns


def strips_columns(rr: Any) -> Columns:
    """Rows of strip lists (each strip (N, 2) float32) -> ``LineStrips2D`` columns (an empty list clears)."""

    def columns(values: Sequence[Sequence[NDArray[np.float32]]]) -> Iterable[Any]:
        return rr.LineStrips2D.columns(strips=[s for v in values for s in v]).partition([len(v) for v in values])

    return columns


def boxes_columns(rr: Any) -> Columns:
    """Rows of ``(boxes (N, 4) float32 x0, y0, x1, y1 image pixels, labels (N))`` -> ``Boxes2D`` columns (centres
    and half sizes; an empty row clears)."""

    def columns(values: Sequence[tuple[NDArray[np.float32], Sequence[str]]]) -> Iterable[Any]:
        b = np.concatenate([v[0] for v in values]).reshape(-1, 4)
        return rr.Boxes2D.columns(centers=0.5 * (b[:, :2] + b[:, 2:]), half_sizes=0.5 * (b[:, 2:] - b[:, :2]),
                                  labels=[s for v in values for s in v[1]]).partition([len(v[0]) for v in values])

    return columns


def text_columns(rr: Any) -> Columns:
    """Rows of ``(text, level)`` -> ``TextLog`` columns."""

    def columns(values: Sequence[tuple[str, str]]) -> Iterable[Any]:
        return rr.TextLog.columns(text=[v[0] for v in values], level=[v[1] for v in values])

    return columns


__all__ = ["BATCH_STEPS", "Columns", "Slab", "StepRows", "blobs", "boxes_columns", "points_columns", "strips_columns", "text_columns"]
