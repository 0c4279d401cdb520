"""Episode videos: the egocentric RGB beside the top-down map, streamed to MP4 (GIF fallback).

:class:`VideoWriter` streams frames to ``libx264`` through imageio-ffmpeg (no frame is kept in
memory) and writes to a temporary file renamed into place on :meth:`VideoWriter.close`, so a
killed run never leaves a truncated video under the final name. If no MP4 writer can be opened it
falls back to a GIF (frames halved in size, kept in memory until closed).

:class:`EpisodeVideoRecorder` is a :data:`~semnav.sim.wrappers.StepHook`: the hook of a
:class:`~semnav.sim.wrappers.StepRecorder` (``run_episode(..., on_step=recorder)`` wraps the env in one).
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import MapLayers, StepRecord
from semnav.viz.text import draw_label
from semnav.viz.topdown import EpisodeTopDown

log = logging.getLogger(__name__)


def _pad_to(frame: NDArray[np.uint8], multiple: int) -> NDArray[np.uint8]:
    h, w = frame.shape[:2]
    ph, pw = (-h) % multiple, (-w) % multiple
    if ph or pw:
        frame = np.asarray(cv2.copyMakeBorder(frame, 0, ph, 0, pw, cv2.BORDER_CONSTANT, value=(0, 0, 0)), np.uint8)
    return frame


class VideoWriter:
    """Stream (H, W, 3) uint8 RGB frames to ``path`` (MP4), or a GIF beside it as a fallback.

    Args:
        path: the final ``.mp4`` path (folders are created).
        fps: frames per second.
        preset: x264 speed preset.
    """

    def __init__(self, path: str | os.PathLike[str], fps: int = 8, preset: str = "veryfast") -> None:
        self.path = Path(path)
        self.fps = fps
        self.preset = preset
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.stem}.tmp{self.path.suffix}")
        self._writer: Any = None
        self._gif: list[Any] | None = None
        self._shape: tuple[int, ...] | None = None
        self.frames = 0

    def _open(self) -> None:
        import imageio.v2 as imageio

        try:
            self._writer = imageio.get_writer(self._tmp, format="FFMPEG", mode="I", fps=self.fps, codec="libx264",
                                              quality=7, macro_block_size=16, ffmpeg_log_level="error",
                                              ffmpeg_params=["-preset", self.preset])
        except Exception as e:  # noqa: BLE001 - any backend failure means: fall back to GIF
            log.warning("cannot open an MP4 writer (%s); writing a GIF instead", e)
            self._gif = []

    def append(self, frame: NDArray[np.uint8]) -> None:
        """Add one (H, W, 3) uint8 RGB frame (all frames must have the same size)."""
        f = _pad_to(np.ascontiguousarray(frame, dtype=np.uint8), 16)
        if self._shape is None:
            self._shape = f.shape
            self._open()
        elif f.shape != self._shape:
            raise ValueError(f"frame size changed from {self._shape} to {f.shape}")
        if self._gif is not None:
            self._gif.append(np.ascontiguousarray(f[::2, ::2]))
        else:
            self._writer.append_data(f)
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and move it into place; returns the path written (``.mp4`` or ``.gif``)."""
        if self._gif is not None:
            import imageio.v2 as imageio

            gif = self.path.with_suffix(".gif")
            tmp = gif.with_name(f".{gif.stem}.tmp.gif")
            imageio.mimsave(tmp, self._gif, duration=1.0 / self.fps)
            os.replace(tmp, gif)
            self._gif = None
            return gif
        if self._writer is None:
            raise ValueError(f"no frame was written to {self.path}")
        self._writer.close()
        self._writer = None
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the partial file."""
        if self._writer is not None:
            try:
                self._writer.close()
            except Exception:  # noqa: BLE001 - best effort on an already failing path
                pass
            self._writer = None
        self._tmp.unlink(missing_ok=True)
        self._gif = None


def _label(img: NDArray[np.uint8], text: str, org: tuple[int, int], scale: float) -> None:
    """White text with a one-pixel black outline in register (see :mod:`semnav.viz.text`)."""
    draw_label(img, text, org, scale)


class EpisodeVideoRecorder:
    """A step hook that writes one composed frame per step: egocentric RGB | top-down map.

    Args:
        topdown: the episode's top-down drawer (its canvas height should be ``panel_height``).
        writer: where frames go.
        panel_height: height in pixels of both panels (the RGB is scaled to it).
        target: target category shown in the header.
        hold_last_s: the last frame is repeated for this many seconds.
    """

    def __init__(self, topdown: EpisodeTopDown, writer: VideoWriter, panel_height: int, target: str = "",
                 hold_last_s: float = 1.0) -> None:
        self.topdown = topdown
        self.writer = writer
        self.panel_height = panel_height
        self.target = target
        self.hold_last_s = hold_last_s
        self.trajectory: list[tuple[float, float, float]] = []
        self.last_record: StepRecord | None = None
        self.last_map: MapLayers | None = None

    def __call__(self, obs: dict[str, Any], info: dict[str, Any], action: Any, record: StepRecord | None) -> None:
        pose = info["pose"]
        self.trajectory.append((pose.x, pose.y, pose.yaw))
        final = action is None
        if record is not None:
            self.last_record = record
            if record.map is not None:
                self.last_map = record.map
        frame = self.compose(obs["rgb"], info, action, self.final_record, final)
        reps = max(1, int(round(self.hold_last_s * self.writer.fps))) if final else 1
        for _ in range(reps):
            self.writer.append(frame)

    @property
    def final_record(self) -> StepRecord | None:
        """The latest step record, with the latest map snapshot if that record carries none."""
        rec = self.last_record
        if rec is not None and rec.map is None and self.last_map is not None:
            rec = dataclasses.replace(rec, map=self.last_map)
        return rec

    def compose(self, rgb: NDArray[np.uint8], info: Mapping[str, Any], action: Any, record: StepRecord | None,
                final: bool = False) -> NDArray[np.uint8]:
        """One video frame: (panel_height, W, 3) uint8 RGB."""
        ph = self.panel_height
        h, w = rgb.shape[:2]
        ego: NDArray[np.uint8] = (np.array(rgb, dtype=np.uint8, copy=True) if h == ph else np.ascontiguousarray(
            cv2.resize(rgb, (int(round(w * ph / h)), ph), interpolation=cv2.INTER_NEAREST if h < ph else cv2.INTER_AREA),
            np.uint8))  # a copy: the captions must not be drawn into the observation the agent sees
        top = self.topdown.frame(np.asarray(self.trajectory), record)
        th = top.shape[0]
        if th < ph:
            top = np.asarray(cv2.copyMakeBorder(top, 0, ph - th, 0, 0, cv2.BORDER_CONSTANT, value=(255, 255, 255)),
                             np.uint8)
        elif th > ph:
            top = np.asarray(cv2.resize(top, (int(round(top.shape[1] * ph / th)), ph), interpolation=cv2.INTER_AREA),
                             np.uint8)
        scale = max(0.4, ph / 800.0)
        act = "" if action is None else action.name if isinstance(action, enum.Enum) else str(action)
        _label(ego, f"step {info.get('steps', 0)}  find {self.target}", (8, int(24 * scale / 0.6)), scale)
        if act:
            _label(ego, act, (8, ph - 10), scale)
        if final:
            verdict = "SUCCESS" if info.get("success") else "FAILURE"
            _label(ego, f"{verdict}  d={float(info.get('distance_to_goal', float('nan'))):.2f} m", (8, ph // 2), scale * 1.4)
        return np.hstack([ego, np.full((ph, 4, 3), 255, np.uint8), top])


__all__ = ["EpisodeVideoRecorder", "VideoWriter"]
