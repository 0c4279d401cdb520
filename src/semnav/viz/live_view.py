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
``camera/depth``                     the depth observation (``DepthImage`` in millimetres, meter 1000)
``camera/target``                    the simulator's mask of the target category's pixels (truth, a
                                     segmentation image; absent on envs without label frames)
``camera/detections``                the agent's detections of the target in this frame: boxes (cyan),
                                     labelled ``category score``; none: an empty row
``camera/detections/mask``           their masks, one segmentation image (1: a detection's pixel, cyan)
``map/layers``                       the agent's map as a segmentation image (:data:`MAP_CLASSES`: unknown
                                     grey, explored white, too close to obstacles tan, obstacles brown);
                                     one image pixel per map cell, north up
``map/value``, ``map/confidence``    its value map V (a segmentation image of 256 levels, coloured by
                                     viridis, 0 dark blue .. 1 yellow, each labelled with its value) and
                                     confidence C (grey, 0 black .. 1 white); 8 bits, one channel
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
frame). Each episode also sends the viewer its layout (:func:`episode_blueprint`), so that the marks are
drawn over the map images and the detections over the camera's. An image that did not change since the episode's last step is not logged again (the viewer
shows the latest one), and a mark that disappears gets an empty row. Viewing only reads what the
runner hands its step hook, so results do not depend on it.

Steps go to Rerun in batches (:mod:`semnav.viz.view_rows`): every :attr:`ViewTarget.batch_steps`
steps of an episode (``--view-batch``, default :data:`~semnav.viz.view_rows.BATCH_STEPS`), at its last
step, and, for an episode that stopped early (an error, an interrupt), when the next one begins or the
stream closes. A live viewer shows a step up to a batch late; a recording holds the same rows whatever
the batch.
"""

from __future__ import annotations

import functools
import logging
import math
import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Action, CameraSpec, Detection, MapLayers, StepRecord
from semnav.errors import DependencyNotInstalled, SemNavError
from semnav.viz.episode import FREE_RGB, MARGIN_RGB, OBSTACLE_RGB, UNKNOWN_RGB
from semnav.viz.topdown import episode_to_world_affine, probability_colours
from semnav.viz.view_rows import (
    BATCH_STEPS,
    Columns,
    Slab,
    StepRows,
    boxes_columns,
    points_columns,
    strips_columns,
    text_columns,
)

log = logging.getLogger(__name__)

APPLICATION_ID = "semnav"
GOAL_RGB = (220, 0, 220)
PATH_RGB = (30, 120, 255)
TRAJECTORY_RGB = (0, 0, 200)
DETECTION_RGB = (0, 220, 255)


@dataclass(frozen=True)
class ViewTarget:
    """Where the live view goes.

    Attributes:
        save: an ``.rrd`` file to write; None: a Rerun viewer window started for the run.
        batch_steps: steps of an episode sent to Rerun in one batch (>= 1; :data:`~semnav.viz.view_rows.BATCH_STEPS`).
    """

    save: Path | None = None
    batch_steps: int = BATCH_STEPS

    def __post_init__(self) -> None:
        if int(self.batch_steps) < 1:
            raise SemNavError(f"--view-batch {self.batch_steps}: the live view sends at least 1 step per batch")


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
    """A Rerun recording stream writing to ``target`` (a file, or a spawned viewer); steps are its only time."""
    rr = require_rerun()
    stream = rr.RecordingStream(APPLICATION_ID)
    stream.set_log_time_enabled(False)
    stream.set_log_tick_enabled(False)
    if target.save is not None:
        stream.save(str(target.save))
    else:
        stream.spawn()
    return stream


def _rgb255(c: tuple[float, float, float]) -> tuple[int, int, int]:
    return round(255 * c[0]), round(255 * c[1]), round(255 * c[2])


MAP_CLASSES: tuple[tuple[int, str, tuple[int, int, int]], ...] = (
    (0, "unknown", _rgb255(UNKNOWN_RGB)), (1, "explored free", _rgb255(FREE_RGB)),
    (2, "too close to obstacles", _rgb255(MARGIN_RGB)), (3, "obstacle", _rgb255(OBSTACLE_RGB)),
)
"""The classes of ``map/layers`` (a segmentation image) and their colours (those of the top-down pictures)."""


def map_classes(amap: Any, out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """(rows, cols) uint8 :data:`MAP_CLASSES` of an agent map (a :class:`~semnav.mapping.episode_map.MapSnapshot`),
    row 0 at the top (north up); written into ``out`` when given (C-contiguous, of that shape)."""
    import cv2

    explored = np.asarray(amap.explored, dtype=bool)
    if amap.navigable is None:
        classes = explored.astype(np.uint8)
    else:  # explored 1, plus 1 where explored but not navigable
        classes = explored.view(np.uint8) + (explored > np.asarray(amap.navigable, dtype=bool))
    classes |= np.asarray(amap.obstacles, dtype=bool).view(np.uint8) * np.uint8(3)  # 1 | 3 == 2 | 3 == 3
    return np.asarray(cv2.flip(classes, 0, dst=out), dtype=np.uint8)


def unit_image(layer: NDArray[np.float32], out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """A [0, 1] map layer as (rows, cols) uint8 levels 0..255 (rounded; below 0 is 0, above 1 is 255), north
    up (row 0 at the top); written into ``out`` when given (C-contiguous, of that shape)."""
    import cv2

    unit = np.asarray(layer, dtype=np.float32)
    if cv2.minMaxLoc(unit)[0] < 0.0:  # V and C never are; a read is cheaper than clipping every layer
        unit = np.asarray(cv2.threshold(unit, 0.0, 0.0, cv2.THRESH_TOZERO)[1], dtype=np.float32)
    return np.asarray(cv2.flip(cv2.convertScaleAbs(unit, alpha=255.0), 0, dst=out), dtype=np.uint8)


def value_classes() -> list[tuple[int, str, tuple[int, int, int]]]:
    """The 256 classes of ``map/value`` (a segmentation image of :func:`unit_image` levels): level i is
    V = i / 255, coloured by viridis (0 dark blue .. 1 yellow) and labelled with its value.

    One channel with a palette costs a third of an RGB image per step, and the viewer still shows colours.
    """
    import cv2

    rgb = cv2.applyColorMap(np.arange(256, dtype=np.uint8).reshape(-1, 1), cv2.COLORMAP_VIRIDIS)[:, 0, ::-1]
    return [(i, f"V {i / 255:.2f}", (int(c[0]), int(c[1]), int(c[2]))) for i, c in enumerate(rgb)]


QUEUE_STEPS = 32
"""Steps the live view may hold before the run waits for it (nothing is dropped)."""

VIEW_SLABS = ("detected", "layers", "value", "confidence")
"""The images the view's thread makes, each written into its own :class:`~semnav.viz.view_rows.Slab` per batch."""


class ViewStream:
    """A Rerun stream written by a background thread, so that a step waits only for copying its images.

    Args:
        target: where the stream goes (:func:`open_stream`) and how many steps go in one batch.

    Everything is logged by the one thread in the order it was put, so a recording is the same whatever
    the timing; :meth:`close` waits for the last step and sends what episodes left pending. An error of
    the thread is raised by :meth:`close`. :attr:`cpu_seconds`: the CPU time of the thread, once closed
    (Rerun's own threads, which encode and write, are not in it).
    """

    def __init__(self, target: ViewTarget) -> None:
        self.stream = open_stream(target)
        self.batch_steps = target.batch_steps
        self.queue: queue.Queue[tuple[Callable[..., None], tuple[Any, ...]] | None] = queue.Queue(QUEUE_STEPS)
        self.error: BaseException | None = None
        self.open_episode: StepRows | None = None  # the thread's only
        self.cpu_seconds = 0.0
        self.thread = threading.Thread(target=self._run, name="semnav-live-view", daemon=True)
        self.thread.start()

    def put(self, fn: Callable[..., None], *args: Any) -> None:
        """Have the thread call ``fn(*args)`` (blocks while :data:`QUEUE_STEPS` calls wait)."""
        self.queue.put((fn, args))

    def begin(self, rows: StepRows) -> None:
        """On the thread: a new episode's rows. What earlier episodes left pending (one stopped before its
        last step) is sent first; ``rows`` is kept to be sent at :meth:`close` if its episode stops."""
        self._send_pending()
        self.open_episode = rows

    def _send_pending(self) -> None:
        if self.open_episode is not None:
            self.open_episode.flush()  # nothing to send for an episode that reached its last step
            self.open_episode = None

    def _run(self) -> None:
        t0 = time.thread_time()
        try:
            self._serve()
        finally:
            self.cpu_seconds = time.thread_time() - t0

    def _serve(self) -> None:
        while True:
            item = self.queue.get()
            last = item is None
            call = (self._send_pending, ()) if item is None else item  # at the end, what is pending goes out
            if self.error is None:
                try:
                    call[0](*call[1])
                except Exception as e:  # noqa: BLE001 - raised by close(); the run is not stopped for a view
                    log.warning("live view: %s (nothing more is logged)", e)
                    self.error = e
            if last:
                return

    def close(self) -> None:
        """Log what is queued and pending, flush and close the stream.

        Raises:
            SemNavError: the thread failed.
        """
        self.queue.put(None)
        self.thread.join()
        self.stream.flush()
        self.stream.disconnect()
        if self.error is not None:
            raise SemNavError(f"the live view failed: {self.error}") from self.error


@dataclass(frozen=True)
class _Step:
    """What the view logs of one step, copied off the run's arrays (episode frame, metres, radians)."""

    step: int
    rgb: NDArray[np.uint8]
    depth_mm: NDArray[np.uint16]
    target_mask: NDArray[np.uint8] | None
    pose: tuple[float, float, float]
    action: str
    record: StepRecord | None
    success: bool
    distance_to_goal: float


@functools.cache
def _statics(rr: Any) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    """(entity under an episode's path, archetypes) logged static once per episode; built once per process."""
    return (
        ("camera/depth", (rr.DepthImage.from_fields(meter=1000.0),)),
        ("camera/detections", (rr.Boxes2D.from_fields(colors=[DETECTION_RGB]),)),
        ("map/layers", (rr.AnnotationContext(list(MAP_CLASSES)),)),
        ("map/value", (rr.AnnotationContext(value_classes()),)),
        ("map/frontiers", (rr.Points2D.from_fields(radii=2.5),)),
        ("map/chosen", (rr.Points2D.from_fields(radii=5.0, colors=[(0, 0, 0)]),)),
        ("map/path", (rr.LineStrips2D.from_fields(colors=[PATH_RGB]),)),
        ("map/goal", (rr.Points2D.from_fields(radii=4.0, colors=[GOAL_RGB]),)),
        ("map/agent", (rr.Points2D.from_fields(radii=3.0, colors=[TRAJECTORY_RGB]),
                       rr.LineStrips2D.from_fields(colors=[TRAJECTORY_RGB]))),
        ("map/trajectory", (rr.LineStrips2D.from_fields(colors=[TRAJECTORY_RGB]),)),
    )


MARKS = ("frontiers", "chosen", "path", "goal", "agent", "trajectory")
"""The map's marks (entities under ``map/``), drawn over the map images."""


def episode_blueprint(root: str) -> Any:
    """The viewer's layout for the episode under ``root`` (``<agent>/<episode_id>``): the camera (RGB with the
    target's mask and the agent's detections), depth (with the detection boxes), the map layers and the value
    map with the marks over them, the confidence, and the text log (status, scorer answers, outcome); the
    blueprint and selection panels folded (the viewer's buttons at the top right open them)."""
    rrb = require_rerun().blueprint
    marks = [f"$origin/{m}" for m in MARKS]
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Vertical(rrb.Spatial2DView(origin=f"/{root}/camera", name="camera",
                                       contents=["$origin/rgb", "$origin/target", "$origin/detections/**"]),
                     rrb.Spatial2DView(origin=f"/{root}/camera", name="depth",
                                       contents=["$origin/depth", "$origin/detections"])),
        rrb.Vertical(rrb.Spatial2DView(origin=f"/{root}/map", name="map", contents=["$origin/layers", *marks]),
                     rrb.Horizontal(rrb.Spatial2DView(origin=f"/{root}/map", name="value",
                                                      contents=["$origin/value", *marks]),
                                    rrb.Spatial2DView(origin=f"/{root}/map", name="confidence",
                                                      contents=["$origin/confidence", "$origin/agent"])),
                     row_shares=[3, 2]),
        rrb.TextLogView(origin=f"/{root}", name="log", contents=["$origin/status", "$origin/vlm", "$origin/outcome"],
                        columns=rrb.TextLogColumns(text_log_columns=[  # the text first, its entity after
                            rrb.components.TextLogColumn(visible=True, kind="Body"),
                            rrb.components.TextLogColumn(visible=True, kind="EntityPath"),
                            rrb.components.TextLogColumn(visible=False, kind="LogLevel")])),
        column_shares=[2, 3, 2]),
        rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"), rrb.TimePanel(state="expanded"))


def _agent_columns(rr: Any) -> Columns:
    """Rows of ``(position (1, 2), heading tick (2, 2))`` -> ``Points2D`` and ``LineStrips2D`` columns."""

    def columns(values: Sequence[tuple[NDArray[np.float32], NDArray[np.float32]]]) -> Iterable[Any]:
        return [*rr.Points2D.columns(positions=np.concatenate([v[0] for v in values])),
                *rr.LineStrips2D.columns(strips=[v[1] for v in values])]

    return columns


NO_POINTS = np.zeros((0, 2), np.float32)


class EpisodeView:
    """A step hook (:data:`semnav.sim.wrappers.StepHook`) that logs one episode's steps to a :class:`ViewStream`.

    Args:
        sink: the stream.
        agent: the agent's label.
        episode_id: the episode's id.
        target: the target category.
        start: the episode's start (x, y, yaw), world frame (metres, radians).
        camera: the camera (depth range, to turn normalised depth into metres).

    Each step's rows go out with the next batch (:attr:`ViewTarget.batch_steps` steps, and the
    episode's last step; see :mod:`semnav.viz.view_rows`).
    """

    def __init__(self, sink: ViewStream, agent: str, episode_id: str, target: str,
                 start: tuple[float, float, float], camera: CameraSpec) -> None:
        rr = self.rr = require_rerun()
        self.sink = sink
        self.stream = sink.stream
        self.root = f"{agent}/{episode_id}"
        self.timeline = f"{agent}/{episode_id}"
        self.target = target
        self.camera = camera
        self.world_to_episode = np.linalg.inv(episode_to_world_affine((start[0], start[1]), start[2]))
        self.start_yaw = float(start[2])
        self.trajectory: list[tuple[float, float]] = []
        self.trajectory_px: tuple[Any, NDArray[np.float32]] = (None, NO_POINTS)  # (frame key, pixels so far)
        self.logged: dict[str, Any] = {}
        self.rows = StepRows(rr, self.stream, self.timeline, sink.batch_steps)
        self.points, self.strips, self.text = points_columns(rr), strips_columns(rr), text_columns(rr)
        self.boxes = boxes_columns(rr)
        self.agent_columns = _agent_columns(rr)
        # images go into slabs of a batch where they are made: the run's thread (rgb, depth), the view's (maps)
        self.slabs = {name: Slab(sink.batch_steps) for name in ("rgb", "depth", *VIEW_SLABS)}
        sink.put(self._begin)

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any], action: Any, record: StepRecord | None) -> None:
        c = self.camera  # depth in millimetres (uint16), metres = mm / 1000; one float32 buffer, in place
        mm = np.asarray(obs["depth"], dtype=np.float32)[..., 0] * np.float32(c.max_depth - c.min_depth)
        mm += np.float32(c.min_depth)
        mm *= np.float32(1000.0)
        depth = self.slabs["depth"].take(mm.shape, np.uint16)  # written here, sent from there (no copy)
        np.copyto(depth, np.rint(mm, out=mm), casting="unsafe")
        rgb = self.slabs["rgb"].take(np.shape(obs["rgb"]), np.uint8)
        np.copyto(rgb, obs["rgb"], casting="unsafe")
        self.slabs["depth"].keep()
        self.slabs["rgb"].keep()
        labels = info.get("labels")
        mask = None
        if labels is not None and self.target in SEMANTIC_ID:
            mask = np.equal(labels.semantic, SEMANTIC_ID[self.target]).view(np.uint8)
        pose = info["pose"]
        ex, ey = (self.world_to_episode[:2, :2] @ np.array([pose.x, pose.y]) + self.world_to_episode[:2, 2]).tolist()
        self.sink.put(self._log, _Step(
            int(info.get("steps", 0)), rgb, depth, mask,
            (ex, ey, float(pose.yaw) - self.start_yaw), "" if action is None else Action(int(action)).name, record,
            bool(info.get("success")), float(info.get("distance_to_goal", float("nan")))))

    def _begin(self) -> None:
        rr = self.rr
        self.sink.begin(self.rows)
        self.stream.log(f"{self.root}/camera/target", rr.AnnotationContext([(0, "other", (0, 0, 0, 0)),
                                                                            (1, self.target, (255, 0, 0, 140))]),
                        static=True)
        self.stream.log(f"{self.root}/camera/detections/mask", rr.AnnotationContext([
            (0, "other", (0, 0, 0, 0)), (1, f"detected {self.target}", (*DETECTION_RGB, 120))]), static=True)
        for entity, archetypes in _statics(rr):
            self.stream.log(f"{self.root}/{entity}", *archetypes, static=True)
        self.stream.send_blueprint(episode_blueprint(self.root), make_active=True, make_default=True)

    def _log(self, s: _Step) -> None:
        """Queue one step's rows (on the stream's thread); the batch goes out every few steps and at the end."""
        rr, rows, root = self.rr, self.rows, self.root
        rows.add_image(f"{root}/camera/rgb", s.step, s.rgb, rr.Image, "RGB")
        rows.add_image(f"{root}/camera/depth", s.step, s.depth_mm, rr.DepthImage)
        if s.target_mask is not None and self._changed("target", s.target_mask):
            rows.add_image(f"{root}/camera/target", s.step, s.target_mask, rr.SegmentationImage)
        ex, ey, eyaw = s.pose
        self.trajectory.append((ex, ey))
        record = s.record
        if record is not None:
            self._detections(s.step, record.frame_detections, s.rgb.shape[:2])
            if record.map is not None:
                self._map(s.step, record, record.map, s.pose)
            det = "" if record.detections is None else f"  detections {record.detections}"
            rows.add(f"{root}/status", s.step, (
                f"step {s.step}  mode {record.mode.value}  action {s.action}: {record.reason}{det}  "
                f"pose ({ex:.2f}, {ey:.2f}) m, {math.degrees(eyaw):.0f} deg", "INFO"), self.text)
            if record.score is not None:
                rows.add(f"{root}/vlm", s.step, (f"scorer answer P={record.score:.3f}", "DEBUG"), self.text)
        if not s.action:  # the end of the episode
            reason = "" if record is None else record.reason
            rows.add(f"{root}/outcome", s.step, (
                f"{'SUCCESS' if s.success else 'FAILURE'} at step {s.step}: distance to goal "
                f"{s.distance_to_goal:.2f} m{'; ' + reason if reason else ''}", "INFO" if s.success else "WARN"),
                self.text)
        if rows.step_done(last=not s.action):  # the next batch's maps start a slab (side by side again)
            for name in VIEW_SLABS:
                self.slabs[name] = Slab(self.sink.batch_steps)

    def _detections(self, step: int, dets: Sequence[Detection], shape: tuple[int, ...]) -> None:
        """The frame's detections: their boxes and the union of their masks ((H, W) of the camera image,
        ``shape``; a mask of another shape is left out of it), each queued when it changed."""
        rr, root = self.rr, f"{self.root}/camera/detections"
        if self._new("boxes", tuple((d.box, d.score) for d in dets)):
            boxes = np.array([d.box for d in dets], np.float32).reshape(-1, 4)
            self.rows.add(root, step, (boxes, [f"{d.category} {d.score:.2f}" for d in dets]), self.boxes)
        mask = self.slabs["detected"].take(tuple(shape), np.uint8)
        mask.fill(0)
        for d in dets:
            if d.mask is not None and np.shape(d.mask) == mask.shape:
                np.bitwise_or(mask, d.mask, out=mask)
        if self._changed("detected", mask):
            self.slabs["detected"].keep()
            self.rows.add_image(f"{root}/mask", step, mask, rr.SegmentationImage)

    def _changed(self, entity: str, a: NDArray[Any]) -> bool:
        """Whether ``a`` differs from what ``entity`` last showed (an unchanged layer is not logged again)."""
        import cv2

        last = self.logged.get(entity)
        if isinstance(last, np.ndarray) and last.shape == a.shape and cv2.norm(last, a, cv2.NORM_INF) == 0:
            return False
        self.logged[entity] = a
        return True

    def _new(self, entity: str, key: Any) -> bool:
        """Whether ``key`` (hashable, what ``entity`` would show now) differs from the last one logged."""
        if self.logged.get(entity) == key:
            return False
        self.logged[entity] = key
        return True

    def _px(self, frame: Any, xy: Sequence[Sequence[float]] | NDArray[np.float64]) -> NDArray[np.float32]:
        """Episode-frame points -> (N, 2) map-image pixels (x = column, y = row from the top), cell centres at +0.5."""
        rc = frame.world_to_cell(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        px = np.empty(rc.shape, np.float32)
        px[:, 0] = rc[:, 1] + 0.5
        px[:, 1] = frame.rows - rc[:, 0] - 0.5
        return px

    def _map(self, step: int, record: StepRecord, amap: MapLayers, pose: tuple[float, float, float]) -> None:
        rr, rows = self.rr, self.rows
        frame = amap.frame
        root = f"{self.root}/map"
        shape = (frame.rows, frame.cols)
        classes = map_classes(amap, out=self.slabs["layers"].take(shape, np.uint8))
        if self._changed("layers", classes):
            self.slabs["layers"].keep()
            rows.add_image(f"{root}/layers", step, classes, rr.SegmentationImage)
        for name in ("value", "confidence"):
            levels = unit_image(np.asarray(amap.value if name == "value" else amap.confidence, dtype=np.float32),
                                out=self.slabs[name].take(shape, np.uint8))
            if self._changed(name, levels):
                self.slabs[name].keep()
                if name == "value":
                    rows.add_image(f"{root}/value", step, levels, rr.SegmentationImage)
                else:
                    rows.add_image(f"{root}/confidence", step, levels, rr.Image, "L")
        self._marks(step, record, frame, pose, root)

    def _marks(self, step: int, record: StepRecord, frame: Any, pose: tuple[float, float, float], root: str) -> None:
        """The frontiers, the chosen one, the path and the goal point, each queued when it changed (an empty
        row clears it), the pose and the trajectory: all their points turned into pixels at once."""
        rows = self.rows
        where = (frame.rows, frame.cols, frame.row0, frame.col0)
        fr = record.frontiers
        chosen = [f.waypoint for f in fr if f.id == record.chosen_frontier]
        gp = record.goal_point
        x, y, yaw = pose
        xy: list[Sequence[float]] = []

        def take(points: Sequence[Sequence[float]]) -> slice:
            xy.extend(points)
            return slice(len(xy) - len(points), len(xy))

        s_fr = take([f.waypoint for f in fr]) if self._new("frontiers", (where, fr)) else None
        s_ch = take(chosen) if self._new("chosen", (where, tuple(chosen))) else None
        s_path = take(record.path) if self._new("path", (where, record.path)) else None
        s_goal = take([] if gp is None else [gp]) if self._new("goal", (where, gp, record.goal_confirmed)) else None
        s_head = take([(x, y), (x + 0.4 * math.cos(yaw), y + 0.4 * math.sin(yaw))])
        key, done = self.trajectory_px
        known = len(done) if key == where else 0  # a new frame: every point again
        s_traj = take(self.trajectory[known:])
        px = self._px(frame, xy)
        if s_fr is not None:
            rows.add(f"{root}/frontiers", step, (px[s_fr], probability_colours([f.p for f in fr]),
                                                  [f"{f.id} {f.p:.2f}" for f in fr]), self.points)
        if s_ch is not None:
            rows.add(f"{root}/chosen", step, (px[s_ch], None, None), self.points)
        if s_path is not None:
            rows.add(f"{root}/path", step, [px[s_path]] if len(record.path) > 1 else [], self.strips)
        if s_goal is not None:
            rows.add(f"{root}/goal", step, (px[s_goal], None, [] if gp is None else [
                "goal (confirmed)" if record.goal_confirmed else "goal"]), self.points)
        rows.add(f"{root}/agent", step, (px[s_head][:1], px[s_head]), self.agent_columns)
        trajectory = np.concatenate([done[:known], px[s_traj]])
        self.trajectory_px = (where, trajectory)
        rows.add(f"{root}/trajectory", step, [trajectory], self.strips)


__all__ = ["APPLICATION_ID", "BATCH_STEPS", "MAP_CLASSES", "QUEUE_STEPS", "EpisodeView", "ViewStream", "ViewTarget", "check_view_target", "has_display", "open_stream",
           "map_classes", "require_rerun"]
