"""habitat.Env episodes for our runner: ``semnav eval --env habitat`` (imports habitat).

:class:`HabitatObjectNavEnv` puts a ``habitat.Env`` behind the interface our runner drives
(:class:`~semnav.sim.env.ObjectNavEnv`'s ``reset(options={"episode": spec})`` / ``step`` / ``trajectory`` /
``camera``), so habitat episodes get our records, resume, workers, summaries and pictures. Its
:class:`~semnav.sim.task.ObjectNavTask` keeps the same measures as our own env (collisions, path length,
distance to goal, success). Each step's
``info`` carries habitat's own measures under ``habitat_measures`` (``success``, ``spl``, ``soft_spl``,
``distance_to_goal``, ...), which the runner keeps in the record's ``extra["habitat"]``, beside ours:

* on ``Semnav-v0`` ours come from the simulator's truth (success region, geodesic field), exactly as
  in our own runner, and the agents that need truth get it (labels, goal, world pose);
* on habitat-sim, ours are habitat's (success, distance to goal: :class:`HabitatGoal`) and our path
  length and SPL formula;
  agents that need truth are refused (see :class:`~semnav.envs.habitat.agent.HabitatAgent`).

World poses of the trajectory are habitat positions in our world frame (:mod:`semnav.datasets.habitat.frames`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semnav.envs.habitat._require import require_habitat

habitat = require_habitat()

from semnav.datasets.habitat.frames import world_xy, world_yaw  # noqa: E402
from semnav.datasets.habitat.objectnav import check_dataset_size, spec_of_episode  # noqa: E402
from semnav.datatypes import Action, GoalTruth, Pose2D  # noqa: E402
from semnav.envs.habitat.embodiment import action_names, gpu_device_id, habitat_node, sim_config_from_habitat  # noqa: E402
from semnav.envs.habitat.simulator import SemnavSim  # noqa: E402  (registers Semnav-v0)
from semnav.errors import SemNavError  # noqa: E402
from semnav.limits import LimitsConfig  # noqa: E402
from semnav.measures.base import StepFacts  # noqa: E402
from semnav.sim.env import SimConfig  # noqa: E402
from semnav.sim.episodes import EpisodeSpec  # noqa: E402
from semnav.sim.task import ObjectNavTask  # noqa: E402
from semnav.spaces import ACTION_SPACE, BoxSpace, DiscreteSpace, objectnav_observation_space  # noqa: E402

log = logging.getLogger(__name__)

_GPU_WORDS = ("EGL", "CUDA", "GL::Context", "WindowlessContext", "gpu_device_id", "Platform::WindowlessEglApplication")


def _one_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0]}" if text else type(e).__name__


def habitat_config(path: str | Path, overrides: Sequence[str] = ()) -> Any:
    """Load a habitat config (a file, or a path under habitat-lab's own configs) with ``key=value`` overrides.

    Raises:
        SemNavError: the file is missing or habitat/hydra cannot compose it (one line).
    """
    p = Path(path)
    target = str(p.resolve()) if p.exists() else str(path)
    if not p.exists() and not str(path).startswith(("benchmark/", "habitat/", "test/")):
        raise SemNavError(f"--habitat-config {str(path)!r}: no such file (give a YAML file, or a config of "
                          "habitat-lab's such as benchmark/nav/objectnav/objectnav_hm3d.yaml)")
    try:
        return habitat.get_config(target, overrides=list(overrides))
    except Exception as e:  # noqa: BLE001 - hydra raises many kinds; the user needs one line
        raise SemNavError(f"habitat config {str(path)!r}: {_one_line(e)}") from None


def _dataset_path(cfg: Any) -> Path:
    d = habitat_node(cfg).dataset
    return Path(str(d.data_path).format(split=d.split))


def load_episodes(cfg: Any, limits: LimitsConfig = LimitsConfig()) -> tuple[Any, list[EpisodeSpec]]:
    """The habitat dataset of a config and its episodes as our :class:`EpisodeSpec` (same order).

    habitat-lab reads each episode file whole: they are checked against ``limits.document_mb`` first
    (:func:`~semnav.datasets.habitat.objectnav.check_dataset_size`).

    Raises:
        SemNavError: the episode file is missing, empty, beyond ``limits``, or its episodes' scenes are not
            on disk (with a hint when HM3D v1 episodes meet v0.2 scenes or the other way round).
    """
    h = habitat_node(cfg)
    path = _dataset_path(cfg)
    if not path.is_file():
        raise SemNavError(f"habitat dataset {str(path)!r} (habitat.dataset.data_path, split {h.dataset.split!r}) is "
                          "not on disk; see docs/habitat.md for where the episodes go")
    try:
        check_dataset_size(path, limits)
    except (OSError, EOFError) as e:
        raise SemNavError(f"habitat dataset {str(path)!r}: cannot be read ({type(e).__name__}: {e})") from None
    try:
        dataset = habitat.make_dataset(id_dataset=h.dataset.type, config=h.dataset)
    except Exception as e:  # noqa: BLE001
        raise SemNavError(f"habitat dataset {str(path)!r}: {_one_line(e)}") from None
    if not dataset.episodes:
        raise SemNavError(f"habitat dataset {str(path)!r} holds no episode (habitat.dataset.content_scenes?)")
    check_scenes(dataset.episodes, str(h.dataset.scenes_dir))
    specs = [spec_of_episode(vars(ep)) for ep in dataset.episodes]
    seen: dict[str, int] = {}
    for s in specs:
        seen[s.episode_id] = seen.get(s.episode_id, 0) + 1
    dup = [k for k, v in seen.items() if v > 1]
    if dup:
        raise SemNavError(f"habitat dataset {str(path)!r}: episode ids {dup[:3]} repeat within a scene")
    return dataset, specs


def check_scenes(episodes: Sequence[Any], scenes_dir: str) -> None:
    """Refuse episodes whose scene files are not on disk, naming the first and the likely cause."""
    missing = sorted({str(ep.scene_id) for ep in episodes if not Path(str(ep.scene_id)).is_file()})
    if not missing:
        return
    first = missing[0]
    hint = ""
    if "hm3d" in first.lower():
        hint = (" HM3D v1 episodes (objectnav/hm3d/v1) refer to the hm3d v0.1 scenes and v2 episodes "
                "(objectnav/hm3d/v2) to hm3d_v0.2: check that the episode version matches your scenes.")
    raise SemNavError(f"{len(missing)} scene(s) of the dataset are not on disk, e.g. {first!r} "
                      f"(habitat.dataset.scenes_dir={scenes_dir!r}).{hint}")


def _make_env(cfg: Any, dataset: Any = None) -> Any:
    try:
        return habitat.Env(cfg, dataset)
    except SemNavError:
        raise
    except Exception as e:  # noqa: BLE001
        msg = str(e)
        if any(w in msg for w in _GPU_WORDS):
            gpu = gpu_device_id(cfg)
            raise SemNavError(f"habitat-sim found no EGL/GPU device to render with (gpu_device_id={gpu}): "
                              f"{_one_line(e)}; run on a machine with an NVIDIA driver and EGL, or set "
                              "habitat.simulator.habitat_sim_v0.gpu_device_id") from None
        raise SemNavError(f"habitat.Env could not start: {_one_line(e)}") from None


class HabitatGoal:
    """Habitat's own ``success`` and ``distance_to_goal`` measures as a goal (habitat-sim scenes, where we
    have no success region of our own): both read habitat's metrics of the current step.

    Args:
        metrics: returns habitat's metrics of the current step.
    """

    def __init__(self, metrics: Callable[[], Mapping[str, Any]]) -> None:
        self._metrics = metrics

    def distance_at(self, xy: Any) -> float:
        """Habitat's ``distance_to_goal`` (metres; inf when it has none), wherever ``xy`` is."""
        return float(self._metrics().get("distance_to_goal", math.inf))

    def is_success(self, xy: Any) -> bool:
        """Habitat's ``success`` measure."""
        return float(self._metrics().get("success", 0.0)) > 0.5


class HabitatObjectNavEnv:
    """A ``habitat.Env`` behind our runner's env interface (see the module docstring).

    Args:
        config: a habitat config.
        dataset: its dataset, if already loaded (else habitat loads it).

    Attributes:
        task: the :class:`~semnav.sim.task.ObjectNavTask` whose measures the ``info`` reports.
    """

    def __init__(self, config: Any, dataset: Any = None) -> None:
        self.config = config
        self.sim_config: SimConfig = sim_config_from_habitat(config)
        self.camera = self.sim_config.camera
        self.embodiment = self.sim_config.embodiment
        self.observation_space: dict[str, BoxSpace] = objectnav_observation_space(self.camera)
        self.action_space: DiscreteSpace = ACTION_SPACE
        self.actions = action_names(config)
        self.env = _make_env(config, dataset)
        self.task = ObjectNavTask()
        self._by_id = {spec_of_episode(vars(ep)).episode_id: ep for ep in self.env.episodes}
        self._spec: EpisodeSpec | None = None
        self._trajectory: list[tuple[float, float, float]] = []
        self._metrics: dict[str, Any] = {}
        self._steps = 0
        self._stopped = False
        self._done = False

    @property
    def on_semnav(self) -> bool:
        """Whether the simulator is ``Semnav-v0`` (simulator truth available)."""
        return isinstance(self.env.sim, SemnavSim)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start the episode ``options["episode"]`` (an EpisodeSpec of this dataset)."""
        spec = (options or {}).get("episode")
        if not isinstance(spec, EpisodeSpec):
            raise TypeError("HabitatObjectNavEnv.reset needs options={'episode': EpisodeSpec}")
        if spec.episode_id not in self._by_id:
            raise SemNavError(f"episode {spec.episode_id!r} is not in the habitat dataset")
        self.env.current_episode = self._by_id[spec.episode_id]
        if self.on_semnav:
            self.env.sim.category_hint = spec.object_category  # habitat-lab 0.2.x reconfigures without the episode
        obs = self.env.reset()
        self._spec = spec
        self._steps = 0
        self._stopped = self._done = False
        pose = self._pose()
        self._trajectory = [(pose.x, pose.y, pose.yaw)]
        self._metrics = self._read_metrics()
        goal: GoalTruth = self.env.sim.semnav_info["goal"] if self.on_semnav else HabitatGoal(lambda: self._metrics)
        facts = StepFacts(0, pose, labels=self._truth().get("labels"))
        self.task.reset(spec, goal, facts)
        return self._obs(obs), self._info(facts)

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one action through habitat's task; return (observation, reward, terminated, truncated, info)."""
        if self._spec is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("episode is over; call reset()")
        a = Action(int(action))
        before = self._trajectory[-1]
        obs = self.env.step({"action": self.actions[a.name]})
        self._steps += 1
        collided = a == Action.MOVE_FORWARD and bool(self.env.sim.previous_step_collided)
        pose = self._pose()
        moved = math.hypot(pose.x - before[0], pose.y - before[1])
        self._trajectory.append((pose.x, pose.y, pose.yaw))
        self._stopped = self.task.terminated(a)
        self._done = bool(self.env.episode_over) or self._stopped
        truncated = self._done and not self._stopped
        self._metrics = self._read_metrics()
        facts = StepFacts(self._steps, pose, a, collided, moved, self._stopped, self._truth().get("labels"))
        self.task.update(facts)
        return self._obs(obs), 0.0, self._stopped, truncated, self._info(facts)

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        """World poses (x, y, yaw) of this episode, the start included."""
        return list(self._trajectory)

    def task_for(self, spec: EpisodeSpec) -> Any:
        """Our ground truth of the episode's house (pictures): on Semnav-v0 only."""
        if not self.on_semnav:
            raise SemNavError("videos and top-down pictures need our own houses: on habitat-sim scenes use "
                              "--save-videos 0 (the records, summaries and agent-map pictures still work)")
        return self.env.sim.semnav_env.task_for(spec)

    def record_extra(self) -> dict[str, Any]:
        """Habitat's own measures at the end, beside ours: ``{"habitat": {name: value}}`` (sorted names)."""
        m = self._habitat_measures()
        return {"habitat": {k: m[k] for k in sorted(m)}}

    def close(self) -> None:
        """Close habitat's env (and its simulator)."""
        self.env.close()

    def __enter__(self) -> HabitatObjectNavEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ helpers
    def _pose(self) -> Pose2D:
        st = self.env.sim.get_agent_state()
        x, y = world_xy(st.position)
        return Pose2D(x, y, world_yaw(st.rotation))

    @staticmethod
    def _obs(obs: Any) -> dict[str, Any]:
        return {k: obs[k] for k in ("rgb", "depth", "gps", "compass", "objectgoal")}

    def _read_metrics(self) -> dict[str, Any]:
        return {k: _plain(v) for k, v in self.env.get_metrics().items()}

    def _habitat_measures(self) -> dict[str, Any]:
        return {k: v for k, v in self._metrics.items() if isinstance(v, (int, float, bool))}

    def _truth(self) -> Mapping[str, Any]:
        """The Semnav-v0 simulator's last info (labels, goal field, house); empty on habitat-sim."""
        return self.env.sim.semnav_info if self.on_semnav else {}

    def _info(self, facts: StepFacts) -> dict[str, Any]:
        truth = self._truth()
        return {
            "pose": facts.pose,
            "steps": self._steps,
            "collisions": self.task.collisions.value,
            "collided": facts.collided,
            "path_length": self.task.path_length.value,
            "stopped": self._stopped,
            "done": self._done,
            "episode": self._spec,
            "habitat_measures": self._habitat_measures(),
            "labels": facts.labels,
            "goal": truth.get("goal"),
            **({"house": truth.get("house")} if self.on_semnav else {}),
            "distance_to_goal": self.task.distance.value,
            "success": self.task.success.value,
        }


def _plain(v: Any) -> Any:
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


@dataclass(frozen=True)
class HabitatEnvFactory:
    """A picklable ``() -> HabitatObjectNavEnv`` for evaluation workers.

    Attributes:
        config_path: the habitat config file.
        overrides: its ``key=value`` overrides (``--habitat-set``).
    """

    config_path: str
    overrides: tuple[str, ...] = field(default_factory=tuple)

    def __call__(self) -> HabitatObjectNavEnv:
        return HabitatObjectNavEnv(habitat_config(self.config_path, self.overrides))


__all__ = ["HabitatEnvFactory", "HabitatGoal", "HabitatObjectNavEnv", "check_scenes", "habitat_config",
           "load_episodes"]
