"""The live view sends its rows in batches of steps (``--view-batch``): every step reaches the recording,
the same rows whatever the batch, the last partial batch of an episode and of a stopped run included.

Synthetic steps (no rendering): small images, a map that grows, frontiers, a path and a goal that come
and go, scorer answers every other step. Recordings are read back with Rerun's own reader.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import CameraSpec, Detection, FrontierInfo, Mode, Pose2D, StepRecord
from semnav.errors import SemNavError
from semnav.mapping.episode_map import MapSnapshot
from semnav.mapping.grid import GridFrame

rr = pytest.importorskip("rerun", reason="rerun-sdk is not installed (semnav[view])")

from semnav.viz.live_view import EpisodeView, ViewStream, ViewTarget  # noqa: E402 - after the skip

CAMERA = CameraSpec(width=16, height=12)
TARGET = next(iter(SEMANTIC_ID))
GROWS_AT = 5
EVERY_STEP = {"camera/rgb": "Image:buffer", "camera/depth": "DepthImage:buffer", "map/value": "SegmentationImage:buffer",
              "map/confidence": "Image:buffer", "map/agent": "Points2D:positions",
              "map/trajectory": "LineStrips2D:strips", "status": "TextLog:text"}
"""Entities that change at every synthetic step, and one component of each."""


def _detections(i: int) -> tuple[Detection, ...]:
    """The agent's detections at observation ``i``: none, then one box from step 3, a second at 5 and 6, none after 7."""
    out = []
    for k, (x0, y0, x1, y1) in enumerate(((2, 1, 7, 5), (9, 3, 15, 11))):
        if 3 + 2 * k <= i < 7:
            mask = np.zeros((CAMERA.height, CAMERA.width), bool)
            mask[y0 + 1:y1 - 1, x0 + 1:x1 - 1] = True
            out.append(Detection(TARGET, 0.5 + 0.1 * k, mask, (x0, y0 + (i - 3), x1, y1)))
    if i == 6:  # a detector whose mask is not of the image's size: its box is shown, the mask left out
        out.append(Detection(TARGET, 0.2, np.ones((3, 3), bool), (0, 0, 3, 3)))
    return tuple(out)


def _step(i: int, last: bool, rng: np.random.Generator) -> tuple[dict[str, Any], dict[str, Any], Any, StepRecord]:
    """The hook's arguments at observation ``i`` (``last``: the episode's final observation, no action)."""
    frame = GridFrame.around((0.0, 0.0), 1.0 if i < GROWS_AT else 1.6, res=0.1)
    shape = frame.shape
    explored = np.zeros(shape, bool)
    explored[: 2 + i, :] = True
    snap = MapSnapshot(frame, explored, np.eye(*shape, dtype=bool), rng.random(shape, np.float32),
                       np.full(shape, min(1.0, 0.1 * i), np.float32))
    frontiers = tuple(FrontierInfo(k, (0.1 * k, -0.2 * k), 0.3 * k) for k in range(1, 1 + i % 3))
    record = StepRecord(mode=Mode.EXPLORE, reason=f"reason {i}", chosen_frontier=1 if frontiers else None,
                        frontiers=frontiers, path=((0.0, 0.0), (0.3, 0.1 * i)) if i % 4 else (),
                        goal_point=(0.5, 0.4) if i >= 7 else None, goal_confirmed=i >= 9,
                        score=0.5 if i % 2 else None, detections=i // 3, frame_detections=_detections(i), map=snap)
    semantic = np.zeros((CAMERA.height, CAMERA.width), np.int32)
    semantic[: i % 5] = SEMANTIC_ID[TARGET]
    obs = {"rgb": rng.integers(0, 255, (CAMERA.height, CAMERA.width, 3), dtype=np.uint8),
           "depth": rng.random((CAMERA.height, CAMERA.width, 1), np.float32)}
    info = {"pose": Pose2D(0.05 * i, 0.02 * i, 0.1 * i), "steps": i, "labels": SimpleNamespace(semantic=semantic),
            "success": False, "distance_to_goal": 2.0}
    return obs, info, None if last else 1, record


def _record(path: Path, batch: int, episodes: list[tuple[str, int, bool]]) -> Path:
    """A recording of ``episodes`` (id, observations, whether it reached its end) sent ``batch`` steps at a time."""
    stream = ViewStream(ViewTarget(save=path, batch_steps=batch))
    for eid, n, ends in episodes:
        view = EpisodeView(stream, "agent", eid, TARGET, (1.0, 2.0, math.pi / 3), CAMERA)
        rng = np.random.default_rng(len(eid))
        for i in range(n):
            view(*_step(i, ends and i == n - 1, rng))
    stream.close()
    return path


def _rows(path: Path) -> dict[tuple[str, str], dict[Any, Any]]:
    """(entity, component) -> {step (or None: static): the row's values (a list)} of a recording (its properties, such as its
    start time, aside)."""
    from rerun.chunk import RrdReader

    out: dict[tuple[str, str], dict[Any, Any]] = defaultdict(dict)
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.startswith("/__properties"):
            continue
        rb = chunk.to_record_batch()
        timelines = list(chunk.timeline_names)
        for name in rb.schema.names:
            if ":" not in name or name in timelines:
                continue
            for i, value in enumerate(rb.column(name).to_pylist()):
                if value is not None:
                    out[(chunk.entity_path, name)][rb.column(timelines[0])[i].as_py() if timelines else None] = value
    return dict(out)


def test_the_same_rows_whatever_the_batch_and_every_step_sent(tmp_path: Path) -> None:
    n = 11  # not a multiple of the batches: the last batch is partial
    runs = {b: _rows(_record(tmp_path / f"b{b}.rrd", b, [("e1", n, True)])) for b in (1, 4, 32)}
    assert runs[1] == runs[4] == runs[32]
    rows = runs[4]
    root = "/agent/e1"
    for entity, component in EVERY_STEP.items():
        assert sorted(rows[(f"{root}/{entity}", component)]) == list(range(n)), entity
    assert sorted(rows[(f"{root}/vlm", "TextLog:text")]) == [i for i in range(n) if i % 2]
    assert list(rows[(f"{root}/outcome", "TextLog:text")]) == [n - 1]
    assert rows[(f"{root}/outcome", "TextLog:level")] == {n - 1: ["WARN"]}


def test_the_agent_s_detections_are_boxes_and_a_mask_over_the_camera(tmp_path: Path) -> None:
    rows = _rows(_record(tmp_path / "d.rrd", 4, [("e1", 9, True)]))
    root = "/agent/e1/camera/detections"
    centers, halves = rows[(root, "Boxes2D:centers")], rows[(root, "Boxes2D:half_sizes")]
    labels = rows[(root, "Boxes2D:labels")]
    # a row where the boxes changed: 0 (none yet), 3, 4 (the box moves), 5 (two), 6 (three), 7 (none again)
    assert sorted(centers) == [0, 3, 4, 5, 6, 7]
    for step in centers:
        dets = _detections(step)
        assert len(centers[step]) == len(halves[step]) == len(dets)
        for d, c, h in zip(dets, centers[step], halves[step]):
            x0, y0, x1, y1 = d.box
            assert np.allclose(c, [(x0 + x1) / 2, (y0 + y1) / 2]) and np.allclose(h, [(x1 - x0) / 2, (y1 - y0) / 2])
    assert labels[5] == [f"{TARGET} 0.50", f"{TARGET} 0.60"]
    masks = rows[(f"{root}/mask", "SegmentationImage:buffer")]
    assert sorted(masks) == [0, 3, 5, 7]  # the union changes when a detection comes or goes
    for step, (buf,) in masks.items():
        shown = [d.mask for d in _detections(step) if d.mask.shape == (CAMERA.height, CAMERA.width)]
        union = np.any(shown, axis=0) if shown else np.zeros((CAMERA.height, CAMERA.width), bool)
        assert np.array_equal(np.asarray(buf, np.uint8).reshape(CAMERA.height, CAMERA.width), union.astype(np.uint8))
    (context,) = rows[(f"{root}/mask", "AnnotationContext:context")][None]
    assert "detected" in str(context)


def test_each_episode_sends_a_layout_with_the_map_marks_over_the_map(tmp_path: Path) -> None:
    """The viewer's layout (a blueprint store beside the recording): the episode's camera and map views, the
    marks in the map's view (Rerun's own layout would give each image its own view, without the marks)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(_record(tmp_path / "b.rrd", 4, [("e1", 3, True), ("e2", 3, True)]))
    origins: list[str] = []
    queries: dict[str, str] = {}  # view -> its contents
    names: dict[str, str] = {}
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            rb = chunk.to_record_batch()
            for name, into in (("ViewBlueprint:space_origin", None), ("ViewContents:query", queries),
                               ("ViewBlueprint:display_name", names)):
                if name in rb.schema.names:
                    for v in rb.column(name).to_pylist():
                        if v is None:
                            continue
                        if into is None:
                            origins.extend(v)
                        else:
                            into[chunk.entity_path.removesuffix("/ViewContents")] = " ".join(map(str, v))
    assert {"/agent/e1/camera", "/agent/e1/map", "/agent/e2/camera", "/agent/e2/map"} <= set(origins)
    map_view = next(view for view, name in names.items() if "map" in name and "value" not in name)
    assert all(f"$origin/{m}" in queries[map_view] for m in ("layers", "frontiers", "path", "goal", "trajectory"))
    assert any("$origin/detections" in q for q in queries.values())


def test_a_map_that_grows_sends_its_format_where_it_changes(tmp_path: Path) -> None:
    rows = _rows(_record(tmp_path / "g.rrd", 4, [("e1", 9, True)]))
    formats = rows[("/agent/e1/map/value", "SegmentationImage:format")]
    assert sorted(formats) == [0, GROWS_AT]
    buffers = rows[("/agent/e1/map/value", "SegmentationImage:buffer")]
    for step, buf in buffers.items():
        (fmt,) = formats[max(s for s in formats if s <= step)]
        assert len(buf[0]) == fmt["width"] * fmt["height"]
    # the trajectory holds every pose so far, in the pixels of the map of its step (the agent's last point)
    strips = rows[("/agent/e1/map/trajectory", "LineStrips2D:strips")]
    agent = rows[("/agent/e1/map/agent", "Points2D:positions")]
    for step, strip in strips.items():
        assert len(strip[0]) == step + 1
        assert np.allclose(strip[0][-1], agent[step][0])


def test_a_stopped_episode_keeps_its_last_partial_batch(tmp_path: Path) -> None:
    # e1 stops after 6 observations (an error, an interrupt), e2 begins and the run stops after 3
    rows = _rows(_record(tmp_path / "s.rrd", 4, [("e1", 6, False), ("e2", 3, False)]))
    assert sorted(rows[("/agent/e1/camera/rgb", "Image:buffer")]) == list(range(6))
    assert sorted(rows[("/agent/e2/camera/rgb", "Image:buffer")]) == list(range(3))
    assert sorted(rows[("/agent/e2/status", "TextLog:text")]) == list(range(3))
    assert ("/agent/e1/outcome", "TextLog:text") not in rows


def test_an_episode_s_last_batch_goes_out_at_its_last_step(tmp_path: Path) -> None:
    """Not only when the stream closes: a live viewer sees the end of an episode at once."""
    stream = ViewStream(ViewTarget(save=tmp_path / "l.rrd", batch_steps=4))
    waiting: list[int] = []  # rows still pending, seen on the view's thread after the steps before

    def probe(view: EpisodeView) -> None:
        stream.put(lambda: waiting.append(sum(len(r.steps) for r in view.rows.pending.values())))

    view = EpisodeView(stream, "agent", "e1", TARGET, (0.0, 0.0, 0.0), CAMERA)
    rng = np.random.default_rng(0)
    for i in range(6):  # one batch of 4 out, 2 steps waiting
        view(*_step(i, False, rng))
    probe(view)
    view(*_step(6, True, rng))
    probe(view)
    stream.close()
    assert waiting[0] > 0 and waiting[1] == 0


def test_a_batch_below_one_step_is_refused() -> None:
    with pytest.raises(SemNavError, match="--view-batch 0"):
        ViewTarget(batch_steps=0)


def test_images_side_by_side_in_a_slab_go_out_without_a_copy() -> None:
    from semnav.viz.view_rows import Slab, blobs

    slab = Slab(3)
    images = []
    for i in range(5):  # 3 kept fit in the first slab, the 4th kept starts a new one
        a = slab.take((2, 3), np.uint16)
        a[:] = i
        if i != 1:
            images.append(a.reshape(-1).view(np.uint8))
            slab.keep()  # the 2nd slot is not kept: the 3rd image takes it again
    first = blobs(images[:2])
    assert first.values.buffers()[1].address == images[0].ctypes.data  # the slab's own bytes
    assert [bytes(b) for b in first.to_pylist()] == [bytes(b) for b in images[:2]]
    assert images[1].ctypes.data == images[0].ctypes.data + images[0].nbytes  # the unkept slot was taken again
    assert blobs(images[:3]).values.buffers()[1].address == images[0].ctypes.data
    across = blobs(images)  # two slabs: copied once, the same bytes
    assert across.values.buffers()[1].address != images[0].ctypes.data
    assert [bytes(b) for b in across.to_pylist()] == [bytes(b) for b in images]
    loose = [np.arange(6, dtype=np.uint8), np.arange(5, dtype=np.uint8)]
    assert [bytes(b) for b in blobs(loose).to_pylist()] == [bytes(b) for b in loose]
