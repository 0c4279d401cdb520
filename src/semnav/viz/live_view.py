"""The live view: every step of the episodes a run drives, streamed to Rerun (``semnav eval|demo --view``).

``--view`` sends to a Rerun viewer it starts (a window: a display is needed); ``--view-save FILE.rrd``
writes the same stream to a file instead (headless; open it later with ``rerun FILE.rrd``). The
``rerun-sdk`` package comes with the ``view`` extra and is imported only here, lazily.

Each episode gets its own timeline, named ``<agent>/<episode_id>`` (sequence: the step number, the
first observation is step 0), and its own entities under ``<agent>/<episode_id>/``:

===================================  ====================================================================
entity (under the episode's path)    what
===================================  ====================================================================
``camera/rgb``                       the RGB observation, (H, W, 3) uint8
``camera/depth``                     the depth observation in metres (``DepthImage``, meter 1)
``camera/target``                    the simulator's mask of the target category's pixels (truth; absent
                                     on envs without label frames)
``map/layers``                       the agent's map: unknown grey, explored white, obstacles brown, too
                                     close to obstacles tan; one image pixel per map cell, north up
``map/value``, ``map/confidence``    its value map V (colour map) and confidence C (grey, 0 black, 1 white)
``map/frontiers``                    the frontiers, coloured by P_S (red 0 .. green 1), labelled ``id P_S``
``map/chosen``                       the frontier being pursued (ringed)
``map/path``                         the planned path
``map/goal``                         the tracked goal point (magenta; ``confirmed`` in its label)
``map/agent``, ``map/trajectory``    the pose (with a heading tick) and the trajectory so far
``status``                           text: step, mode, action, the agent's reason, detections, pose
``vlm``                              text: the scorer's answer fused at this step (P), when there was one
``outcome``                          text at the end: success or failure, distance to goal, stop reason
===================================  ====================================================================

Map entities are in map-image pixels (column, row from the top); the map is the agent's own (episode
frame). Viewing only reads what the runner hands its step hook, so results do not depend on it.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Action, CameraSpec, StepRecord
from semnav.errors import DependencyNotInstalled, SemNavError
from semnav.viz.episode import UNKNOWN_RGB, map_layers_rgba
from semnav.viz.topdown import colormap_lut, episode_to_world_affine, probability_colour

APPLICATION_ID = "semnav"
GOAL_RGB = (220, 0, 220)
PATH_RGB = (30, 120, 255)
TRAJECTORY_RGB = (0, 0, 200)


@dataclass(frozen=True)
class ViewTarget:
    """Where the live view goes.

    Attributes:
        save: an ``.rrd`` file to write; None: a Rerun viewer window started for the run.
    """

    save: Path | None = None


def require_rerun() -> Any:
    """The ``rerun`` module, or :class:`~semnav.errors.DependencyNotInstalled` naming the ``view`` extra."""
    try:
        import rerun
    except ImportError as e:
        raise DependencyNotInstalled("the live view (--view, --view-save)", "view", "rerun-sdk") from e
    return rerun


def has_display() -> bool:
    """Whether a viewer window can open here (macOS and Windows always; elsewhere DISPLAY or WAYLAND_DISPLAY)."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def check_view_target(target: ViewTarget) -> None:
    """Refuse a view that cannot work here, before a run starts.

    Raises:
        DependencyNotInstalled: no ``rerun-sdk``.
        SemNavError: ``--view`` without a display, or a save path in a missing folder.
    """
    require_rerun()
    if target.save is None and not has_display():
        raise SemNavError("--view needs a display for the Rerun viewer and there is none here; "
                          "use --view-save FILE.rrd and open it with `rerun FILE.rrd` elsewhere")
    if target.save is not None and not Path(target.save).parent.is_dir():
        raise SemNavError(f"--view-save {target.save}: no folder {Path(target.save).parent}")


def open_stream(target: ViewTarget) -> Any:
    """A Rerun recording stream writing to ``target`` (a file, or a spawned viewer)."""
    rr = require_rerun()
    stream = rr.RecordingStream(APPLICATION_ID)
    if target.save is not None:
        stream.save(str(target.save))
    else:
        stream.spawn()
    return stream


def _map_image(amap: Any) -> NDArray[np.uint8]:
    """(rows, cols, 3) uint8 of the map's layers, row 0 at the top (north up)."""
    _, rgba = map_layers_rgba(amap)
    rgb = rgba[..., :3] * rgba[..., 3:] + np.asarray(UNKNOWN_RGB) * (1.0 - rgba[..., 3:])
    return np.ascontiguousarray(np.flipud(np.round(255 * rgb)).astype(np.uint8))


class EpisodeView:
    """A step hook (:data:`semnav.sim.wrappers.StepHook`) that logs one episode's steps to a Rerun stream.

    Args:
        stream: the Rerun recording stream (:func:`open_stream`).
        agent: the agent's label.
        episode_id: the episode's id.
        target: the target category.
        start: the episode's start (x, y, yaw), world frame (metres, radians).
        camera: the camera (depth range, to turn normalised depth into metres).
    """

    def __init__(self, stream: Any, agent: str, episode_id: str, target: str, start: tuple[float, float, float],
                 camera: CameraSpec) -> None:
        self.rr = require_rerun()
        self.stream = stream
        self.root = f"{agent}/{episode_id}"
        self.timeline = f"{agent}/{episode_id}"
        self.target = target
        self.camera = camera
        self.world_to_episode = np.linalg.inv(episode_to_world_affine((start[0], start[1]), start[2]))
        self.start_yaw = float(start[2])
        self.trajectory: list[tuple[float, float]] = []
        self.value_lut = colormap_lut("viridis")
        self.stream.log(f"{self.root}/camera/target", self.rr.AnnotationContext([(0, "other", (0, 0, 0, 0)),
                                                                                  (1, target, (255, 0, 0, 140))]),
                        static=True)

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any], action: Any, record: StepRecord | None) -> None:
        rr = self.rr
        step = int(info.get("steps", 0))
        self.stream.set_time(self.timeline, sequence=step)
        self._camera(obs, info)
        pose = info["pose"]
        ex, ey = (self.world_to_episode[:2, :2] @ np.array([pose.x, pose.y]) + self.world_to_episode[:2, 2]).tolist()
        eyaw = float(pose.yaw) - self.start_yaw
        self.trajectory.append((ex, ey))
        if record is not None:
            if record.map is not None:
                self._map(record, (ex, ey, eyaw))
            act = "" if action is None else Action(int(action)).name
            det = "" if record.detections is None else f"  detections {record.detections}"
            self.stream.log(f"{self.root}/status", rr.TextLog(
                f"step {step}  mode {record.mode.value}  action {act}: {record.reason}{det}  "
                f"pose ({ex:.2f}, {ey:.2f}) m, {math.degrees(eyaw):.0f} deg", level="INFO"))
            if record.score is not None:
                self.stream.log(f"{self.root}/vlm", rr.TextLog(f"scorer answer P={record.score:.3f}", level="DEBUG"))
        if action is None:  # the end of the episode
            ok = bool(info.get("success"))
            reason = "" if record is None else record.reason
            self.stream.log(f"{self.root}/outcome", rr.TextLog(
                f"{'SUCCESS' if ok else 'FAILURE'} at step {step}: distance to goal "
                f"{float(info.get('distance_to_goal', float('nan'))):.2f} m{'; ' + reason if reason else ''}",
                level="INFO" if ok else "WARN"))

    def _camera(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> None:
        rr = self.rr
        self.stream.log(f"{self.root}/camera/rgb", rr.Image(np.asarray(obs["rgb"])))
        c = self.camera
        depth = c.min_depth + np.asarray(obs["depth"], dtype=np.float32)[..., 0] * (c.max_depth - c.min_depth)
        self.stream.log(f"{self.root}/camera/depth", rr.DepthImage(depth, meter=1.0))
        labels = info.get("labels")
        if labels is not None and self.target in SEMANTIC_ID:
            mask = (np.asarray(labels.semantic) == SEMANTIC_ID[self.target]).astype(np.uint8)
            self.stream.log(f"{self.root}/camera/target", rr.SegmentationImage(mask))

    def _px(self, frame: Any, xy: Sequence[Sequence[float]] | NDArray[np.float64]) -> NDArray[np.float64]:
        """Episode-frame points -> map-image pixels (x = column, y = row from the top), cell centres at +0.5."""
        rc = frame.world_to_cell(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        rows = frame.shape[0]
        return np.stack([rc[:, 1] + 0.5, rows - rc[:, 0] - 0.5], axis=-1).astype(np.float64)

    def _map(self, record: StepRecord, pose: tuple[float, float, float]) -> None:
        rr = self.rr
        amap = record.map
        frame = amap.frame
        root = f"{self.root}/map"
        self.stream.log(f"{root}/layers", rr.Image(_map_image(amap)))
        value = np.clip(np.flipud(np.asarray(amap.value, dtype=np.float32)), 0.0, 1.0)
        self.stream.log(f"{root}/value", rr.Image(self.value_lut[np.round(255 * value).astype(np.uint8)]))
        conf = np.clip(np.flipud(np.asarray(amap.confidence, dtype=np.float32)), 0.0, 1.0)
        self.stream.log(f"{root}/confidence", rr.Image(np.round(255 * conf).astype(np.uint8)))
        fr = record.frontiers
        if fr:
            self.stream.log(f"{root}/frontiers", rr.Points2D(
                self._px(frame, [f.waypoint for f in fr]), radii=2.5,
                colors=[probability_colour(f.p) for f in fr], labels=[f"{f.id} {f.p:.2f}" for f in fr]))
        else:
            self.stream.log(f"{root}/frontiers", rr.Clear(recursive=False))
        chosen = [f for f in fr if f.id == record.chosen_frontier]
        self.stream.log(f"{root}/chosen", rr.Points2D(self._px(frame, [chosen[0].waypoint]), radii=5.0,
                                                      colors=[(0, 0, 0)]) if chosen else rr.Clear(recursive=False))
        self.stream.log(f"{root}/path", rr.LineStrips2D([self._px(frame, record.path)], colors=[PATH_RGB])
                        if len(record.path) > 1 else rr.Clear(recursive=False))
        gp = record.goal_point
        self.stream.log(f"{root}/goal", rr.Points2D(
            self._px(frame, [gp]), radii=4.0, colors=[GOAL_RGB],
            labels=["goal (confirmed)" if record.goal_confirmed else "goal"]) if gp is not None
            else rr.Clear(recursive=False))
        x, y, yaw = pose
        head = self._px(frame, [(x, y), (x + 0.4 * math.cos(yaw), y + 0.4 * math.sin(yaw))])
        self.stream.log(f"{root}/agent", rr.Points2D(head[:1], radii=3.0, colors=[TRAJECTORY_RGB]),
                        rr.LineStrips2D([head], colors=[TRAJECTORY_RGB]))
        self.stream.log(f"{root}/trajectory", rr.LineStrips2D([self._px(frame, self.trajectory)],
                                                              colors=[TRAJECTORY_RGB]))


__all__ = ["APPLICATION_ID", "EpisodeView", "ViewTarget", "check_view_target", "has_display", "open_stream",
           "require_rerun"]
