"""``agent.detector.name=ultralytics`` end to end on the embedded simulator, with stand-in models.

ultralytics (with its torchvision) cannot be installed beside the CPU torch of the test machines,
so the YOLO and SAM model objects are stand-ins: a fake ``ultralytics`` module whose ``YOLO`` and
``SAM`` build objects that "detect" the target from the simulator's label frames (read from the
env through a closure, never handed to the agent) and answer with objects shaped like
ultralytics' ``Results`` (``boxes.xyxy`` / ``boxes.cls`` / ``boxes.conf``, ``masks.data``,
``names``). Everything else is the real path: the run config's ``detector`` choice, the adapter's
weights checks and model loading (``ultralytics.YOLO(path)``, ``ultralytics.SAM(path)``), its BGR
flip, class mapping, ``Results`` parsing, box filtering and masks, then the goal point from mask +
depth, the approach and the STOP.
"""

from __future__ import annotations

import importlib.util
import math
import shutil
import sys
import types
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from tests.houses import two_room_house

from semnav.agents import make_agent
from semnav.categories import NATURAL_NAMES, SEMANTIC_ID
from semnav.datatypes import LabelFrames, Mode
from semnav.errors import ConfigError
from semnav.eval.runner import run_episode
from semnav.perception.ultralytics import COCO80_CLASS_ID, UltralyticsDetector
from semnav.sim.env import ObjectNavEnv, SimConfig
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.houses import HouseList

HAVE_ULTRALYTICS = importlib.util.find_spec("ultralytics") is not None
needs_ultralytics = pytest.mark.skipif(not HAVE_ULTRALYTICS, reason="ultralytics (extra 'detect') is not installed")

SIM = replace(SimConfig(), width=160, height=120)
LOWRES = {"map": {"depth_stride": 2}}
COCO_NAMES = {cid: name for name, cid in COCO80_CLASS_ID.items()}
"""The stand-in YOLO's class table: the six target classes at their COCO-80 ids (``model.names``)."""
CATEGORY_OF_NAME = {name: cat for cat, name in NATURAL_NAMES.items()}
"""Simulator category of a model class name ("couch" -> "sofa"); other names: spaces to ``_``."""


class LabelTap:
    """The env, keeping the last observation's label frames and RGB for the stand-in models."""

    def __init__(self, env: ObjectNavEnv) -> None:
        self.env = env
        self.labels: LabelFrames | None = None
        self.rgb: np.ndarray | None = None

    def _see(self, obs: dict[str, Any], info: dict[str, Any]) -> None:
        self.labels = info["labels"]
        self.rgb = obs["rgb"]

    def reset(self, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._see(obs, info)
        return obs, info

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        out = self.env.step(action)
        self._see(out[0], out[4])
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)


def _results(xyxy: list[list[float]], cls: list[int], conf: list[float], names: dict[int, str],
             shape: tuple[int, int], masks: np.ndarray | None = None) -> SimpleNamespace:
    """An object shaped like ultralytics' ``Results``."""
    boxes = SimpleNamespace(xyxy=np.asarray(xyxy, dtype=np.float32).reshape(-1, 4),
                            cls=np.asarray(cls, dtype=np.float32), conf=np.asarray(conf, dtype=np.float32))
    return SimpleNamespace(boxes=boxes, masks=None if masks is None else SimpleNamespace(data=masks),
                           names=dict(names), orig_shape=shape)


class StandInYOLO:
    """Boxes of every visible instance of the requested classes, from the label frames.

    Args:
        tap: where the current label frames are.
        path: the weights path ultralytics was given.
        detects: False: never detects anything.
        score: confidence of every box.
        min_pixels: smaller instances are not detected.
    """

    def __init__(self, tap: LabelTap, path: str, detects: bool = True, score: float = 0.9,
                 min_pixels: int = 30) -> None:
        self.tap, self.path, self.detects, self.score, self.min_pixels = tap, path, detects, score, min_pixels
        self.names: dict[int, str] = dict(COCO_NAMES)
        self.calls: list[dict[str, Any]] = []
        self.boxes_returned = 0

    def predict(self, source: np.ndarray, **kwargs: Any) -> list[SimpleNamespace]:
        labels, rgb = self.tap.labels, self.tap.rgb
        assert labels is not None and rgb is not None
        assert source.dtype == np.uint8 and source.shape == rgb.shape
        assert np.array_equal(source[..., ::-1], rgb)  # the adapter hands ultralytics BGR
        self.calls.append(kwargs)
        xyxy: list[list[float]] = []
        cls: list[int] = []
        conf: list[float] = []
        for cid in kwargs.get("classes") or list(self.names):
            if not self.detects or self.score < kwargs.get("conf", 0.25):
                continue
            name = self.names[int(cid)]
            sem = SEMANTIC_ID[CATEGORY_OF_NAME.get(name, name.replace(" ", "_"))]
            of_class = labels.semantic == sem
            for inst in np.unique(labels.instance[of_class]):
                m = of_class & (labels.instance == inst)
                if m.sum() < self.min_pixels:
                    continue
                ys, xs = np.nonzero(m)
                xyxy.append([float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)])
                cls.append(int(cid))
                conf.append(self.score)
        self.boxes_returned += len(xyxy)
        return [_results(xyxy, cls, conf, self.names, source.shape[:2])]


class StandInYOLOWorld(StandInYOLO):
    """An open-vocabulary stand-in: ``set_classes`` replaces its class table."""

    def __init__(self, tap: LabelTap, path: str, **kwargs: Any) -> None:
        super().__init__(tap, path, **kwargs)
        self.names = {}
        self.vocabularies: list[list[str]] = []

    def set_classes(self, classes: list[str]) -> None:
        self.vocabularies.append(list(classes))
        self.names = dict(enumerate(classes))


class StandInSAM:
    """One mask per prompt box: the object instance covering most of the box, from the label frames."""

    def __init__(self, tap: LabelTap, path: str) -> None:
        self.tap, self.path = tap, path
        self.calls = 0

    def __call__(self, source: np.ndarray, bboxes: list[list[float]], **kwargs: Any) -> list[SimpleNamespace]:
        labels = self.tap.labels
        assert labels is not None and kwargs.get("conf") == 0.0
        self.calls += 1
        h, w = source.shape[:2]
        masks = np.zeros((len(bboxes), h, w), dtype=np.float32)
        for i, (x0, y0, x1, y1) in enumerate(bboxes):
            rows = slice(int(y0), int(math.ceil(y1)))
            cols = slice(int(x0), int(math.ceil(x1)))
            win = labels.instance[rows, cols]
            ids, counts = np.unique(win[win > 0], return_counts=True)
            if len(ids):  # the part inside the box, as SAM prompted with it gives
                masks[i, rows, cols] = win == ids[np.argmax(counts)]
        return [_results([], [], [], {0: "object"}, (h, w), masks=masks)]


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("moderngl")
    from semnav.errors import RendererUnavailable

    e = ObjectNavEnv(HouseList([two_room_house()]), SIM)
    try:
        e.reset(options={"episode": EpisodeSpec("x", "two-room", (2.0, 2.0), 0.0, "bed", 4.0)})
    except RendererUnavailable as err:
        pytest.skip(str(err))
    yield e
    e.close()


@pytest.fixture
def weights(tmp_path: Path) -> dict[str, str]:
    """Local weight files with ultralytics' names (the adapter refuses names it would download)."""
    out = {}
    for key, name in (("yolo_weights", "yolov8s.pt"), ("sam_weights", "mobile_sam.pt"), ("world", "yolov8s-world.pt")):
        (tmp_path / name).write_bytes(b"\0")
        out[key] = str(tmp_path / name)
    return out


def _fake_ultralytics(monkeypatch: pytest.MonkeyPatch, tap: LabelTap, **yolo_kwargs: Any) -> dict[str, list[Any]]:
    """Install an ``ultralytics`` module whose ``YOLO(path)`` / ``SAM(path)`` build the stand-ins."""
    built: dict[str, list[Any]] = {"yolo": [], "sam": []}
    mod = types.ModuleType("ultralytics")

    def yolo(path: str) -> StandInYOLO:
        cls = StandInYOLOWorld if "-world" in Path(path).stem else StandInYOLO  # as ultralytics picks YOLO-World
        model = cls(tap, path, **yolo_kwargs)
        built["yolo"].append(model)
        return model

    def sam(path: str) -> StandInSAM:
        model = StandInSAM(tap, path)
        built["sam"].append(model)
        return model

    mod.YOLO = yolo  # type: ignore[attr-defined]
    mod.SAM = sam  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ultralytics", mod)
    return built


def _spec(env: ObjectNavEnv, xy: tuple[float, float], yaw: float, cat: str) -> EpisodeSpec:
    s = EpisodeSpec("t", "two-room", xy, yaw, cat, 0.0)
    return replace(s, geodesic_distance=env.task_for(s).goal(cat).distance_at(np.array(xy)))


def _to_world(spec: EpisodeSpec, p: tuple[float, float]) -> tuple[float, float]:
    """An episode-frame point (x forward, y left of the start pose) in the world frame."""
    (sx, sy), c, s = spec.start_position, math.cos(spec.start_yaw), math.sin(spec.start_yaw)
    return sx + c * p[0] - s * p[1], sy + s * p[0] + c * p[1]


def _run(env: ObjectNavEnv, tap: LabelTap, agent: Any, spec: EpisodeSpec) -> tuple[Any, list[Any]]:
    records: list[Any] = []
    rec = run_episode(tap, agent, spec, "semnav", on_step=lambda o, i, a, r: records.append(r) if r else None)
    return rec, records


def test_ultralytics_detector_finds_the_bed_and_stops_there(env, weights, monkeypatch: pytest.MonkeyPatch) -> None:
    tap = LabelTap(env)
    built = _fake_ultralytics(monkeypatch, tap)
    over = {**LOWRES, "detector": {"name": "ultralytics", "yolo_weights": weights["yolo_weights"],
                                   "sam_weights": weights["sam_weights"], "confidence": 0.5}}
    agent = make_agent("semnav", SIM.embodiment, over)
    assert isinstance(agent.detector, UltralyticsDetector) and not agent.detector.needs_labels
    (yolo,), (sam,) = built["yolo"], built["sam"]
    assert (yolo.path, sam.path) == (weights["yolo_weights"], weights["sam_weights"])
    spec = _spec(env, (2.0, 0.8), math.pi, "bed")
    rec, records = _run(env, tap, agent, spec)
    assert rec.success and rec.stopped, rec
    last = records[-1]
    assert last.mode == Mode.STOP and last.reason.startswith("goal within stop radius"), last.reason
    assert last.goal_confirmed and last.goal_point is not None
    gx, gy = _to_world(spec, last.goal_point)
    end = rec.extra["trajectory"][-1]  # world frame
    assert math.hypot(end[0] - gx, end[1] - gy) <= agent.config.stop_radius_m + 0.05
    assert 5.9 <= gx <= 8.0 and 2.1 <= gy <= 3.9  # on the bed: (7, 3) +- (1, 0.8), seen from the door
    assert rec.distance_to_goal < 0.5
    assert {c["classes"][0] for c in yolo.calls} == {59}  # COCO "bed"
    assert all(c["conf"] == 0.5 and c["verbose"] is False for c in yolo.calls)
    assert yolo.boxes_returned > 0 and sam.calls > 0


def test_a_detector_that_never_detects_never_stops_at_a_goal(env, weights, monkeypatch: pytest.MonkeyPatch) -> None:
    tap = LabelTap(env)
    built = _fake_ultralytics(monkeypatch, tap, detects=False)
    over = {**LOWRES, "detector": {"name": "ultralytics", "yolo_weights": weights["yolo_weights"]}}
    agent = make_agent("semnav", SIM.embodiment, over)
    rec, records = _run(env, tap, agent, _spec(env, (2.0, 2.0), 0.0, "bed"))
    assert not rec.success
    assert not any(r.goal_confirmed or r.goal_point is not None for r in records)
    assert not any(r.reason.startswith("goal") for r in records)
    if rec.stopped:  # the house explored and nothing found
        assert records[-1].reason in ("no frontier left", "no reachable frontier")
    (yolo,) = built["yolo"]
    assert len(yolo.calls) == len(records) and built["sam"] == []  # no SAM configured: boxes are the masks


def test_yolo_world_sets_the_vocabulary_to_the_target(env, weights, monkeypatch: pytest.MonkeyPatch) -> None:
    tap = LabelTap(env)
    built = _fake_ultralytics(monkeypatch, tap)
    over = {**LOWRES, "detector": {"name": "ultralytics", "yolo_weights": weights["world"], "open_vocabulary": True,
                                   "confidence": 0.4}}
    agent = make_agent("semnav", SIM.embodiment, over)
    rec, records = _run(env, tap, agent, _spec(env, (2.0, 0.8), math.pi, "bed"))
    (world,) = built["yolo"]
    assert isinstance(world, StandInYOLOWorld)
    assert world.vocabularies == [["bed"]]  # set once for the episode's target
    assert {c["classes"][0] for c in world.calls} == {0}
    assert rec.success and records[-1].reason.startswith("goal within stop radius")
    # any category by its natural name, e.g. MP3D's; a new target sets a new vocabulary
    det = agent.detector
    assert det.class_id("coffee_table") == 0 and world.vocabularies[-1] == ["coffee table"]
    assert det.class_id("tv_monitor") == 0 and world.vocabularies[-1] == ["tv"]


def test_open_vocabulary_needs_a_yolo_world_model(weights, monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_ultralytics(monkeypatch, LabelTap(None))  # type: ignore[arg-type]
    agent = make_agent("semnav", SIM.embodiment, {"detector": {"name": "ultralytics", "open_vocabulary": True,
                                                                "yolo_weights": weights["yolo_weights"]}})
    with pytest.raises(ConfigError, match="YOLO-World"):
        agent.detector.class_id("bed")


@needs_ultralytics
def test_a_real_untrained_yolo_runs_a_whole_episode(env, tmp_path: Path) -> None:
    """The real ultralytics models (an architecture from ultralytics' own YAML: random weights,
    nothing downloaded) through the whole episode; what an untrained model detects is noise, so
    only that the episode runs to its end is checked."""
    import ultralytics

    src = Path(ultralytics.__file__).parent / "cfg" / "models" / "v8" / "yolov8.yaml"
    yaml = tmp_path / "yolov8n.yaml"  # the scale ultralytics reads from the file name
    shutil.copy(src, yaml)
    over = {**LOWRES, "detector": {"name": "ultralytics", "yolo_weights": str(yaml), "imgsz": 160}}
    agent = make_agent("semnav", SIM.embodiment, over)
    sim = replace(SIM, max_steps=40)
    short = ObjectNavEnv(HouseList([two_room_house()]), sim)
    try:
        rec = run_episode(short, agent, _spec(env, (2.0, 0.8), math.pi, "bed"), "semnav")
    finally:
        short.close()
    assert 1 <= rec.steps <= 40
