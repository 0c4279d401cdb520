"""Run one agent on one episode and return its :class:`EpisodeRecord`.

Besides the metrics, the record's ``extra`` keeps what failure analysis and pictures need:

* ``trajectory``: world poses ``[x, y, yaw]`` (metres, radians), the start included;
* ``collision_steps``: 1-based step numbers of blocked moves; ``max_collision_streak``;
* ``target_in_view_step``: first step whose camera image shows at least
  ``VIEW_MIN_FRACTION`` of its pixels on an instance of the target category within the camera's
  depth range (simulator truth; None if never);
* ``saw_target_step``: first step at which the agent's step record had ``detections > 0`` (None if
  never; absent when the agent has no detector, ``detections`` None);
* ``modes``: steps spent per agent :class:`~semnav.datatypes.Mode`, ``final_mode``,
  ``failure_hint`` (the last ``extra["failure_hint"]`` the agent gave), ``final_reason`` (the
  ``reason`` of the agent's last step record) and ``final_goal_point`` (its ``goal_point``, episode
  frame, metres, or None);
* ``agent_map``: compact snapshots of the agent's map (layers, frontiers with P_S, chosen frontier,
  goal point, planned path) at the last change of mode to approach and at the agent's last step,
  when its step records carry a map (see :mod:`semnav.outcomes.agent_map`; a few KB per record);

The agent sees a typed :class:`~semnav.datatypes.Observation` and, only for the fields it declares
in ``agent.privileged``, a :class:`~semnav.datatypes.Privileged` view of the env's info; nothing else
of the simulator reaches it.
* ``vlm_usage``: this episode's scorer usage (see :func:`run_episode`);
* ``agent_counters``: the integer counters of the agent's last ``StepRecord.extra`` (SemNav: ``plans``,
  ``defers``, ``blacklists`` of frontiers this episode);
* ``habitat``: habitat-lab's own measures at the end (``success``, ``spl``, ``soft_spl``,
  ``distance_to_goal``, ...) when the env runs habitat's task (``info["habitat_measures"]``;
  :mod:`semnav.envs.habitat.env`);
* ``seed`` (when given), ``agent_ms_per_step`` and ``wall_s`` (timings).

Step numbers count actions taken before the observation: the first observation is step 0.
"""

from __future__ import annotations

import hashlib
import logging
import random
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Mode, Observation, Privileged, StepRecord
from semnav.eval.records import append_record, to_jsonable
from semnav.interfaces import Agent
from semnav.outcomes.agent_map import AGENT_MAP_KEY, LAYER_NAMES, encode_snapshot
from semnav.outcomes.metrics import EpisodeRecord
from semnav.sim.env import ObjectNavEnv
from semnav.sim.episodes import EpisodeSpec

log = logging.getLogger(__name__)

StepHook = Callable[[dict[str, Any], dict[str, Any], Any, "StepRecord | None"], None]
"""Called after every action with (observation dict, env info, action, the agent's step record), and once
more at the end with the final observation and info, action None and record None."""

VIEW_MIN_FRACTION = 1e-3
"""Fraction of the image a target must cover to count as in view (at least one pixel)."""

TIMING_KEYS: tuple[str, ...] = ("agent_ms_per_step", "wall_s")
"""``extra`` keys that hold timings (they differ between runs of the same episode)."""


def episode_seed(run_seed: int, agent_name: str, episode_id: str) -> int:
    """A 32-bit seed that depends only on the run seed, the agent and the episode.

    >>> episode_seed(0, "oracle", "s0-00000") == episode_seed(0, "oracle", "s0-00000")
    True
    """
    h = hashlib.sha256(f"{run_seed}/{agent_name}/{episode_id}".encode()).digest()
    return int.from_bytes(h[:4], "little")


def _usage(x: Mapping[str, Any] | None) -> dict[str, int] | None:
    if x is None:
        return None
    return {str(k): int(v) for k, v in x.items() if isinstance(v, (int, float, np.integer))}


def map_snapshot(step: int, rec: StepRecord) -> dict[str, Any] | None:
    """The compact snapshot (:func:`~semnav.outcomes.agent_map.encode_snapshot`) of a step record's map.

    Returns None when the record carries no map. The map is read by duck typing: a ``frame`` with
    ``res``, ``row0``, ``col0`` (a :class:`~semnav.mapping.grid.GridFrame`) and the bool layers of
    :data:`~semnav.outcomes.agent_map.LAYER_NAMES` it has (a :class:`~semnav.mapping.episode_map.MapSnapshot`
    has ``explored`` and ``obstacles``).
    """
    amap = rec.map
    frame = getattr(amap, "frame", None)
    if amap is None or frame is None:
        return None
    shape = (int(frame.rows), int(frame.cols))
    layers = {}
    for name in LAYER_NAMES:
        a = getattr(amap, name, None)
        if a is not None:
            a = np.asarray(a)
            if a.shape == shape and a.dtype == np.bool_:
                layers[name] = a
    if not layers:
        return None
    return encode_snapshot(step, Mode(rec.mode).value, rec.reason, frame.res, frame.row0, frame.col0, layers,
                           rec.frontiers, rec.chosen_frontier, rec.goal_point, rec.goal_confirmed, rec.path)


class _StepStats:
    """Accumulates the per-step facts the record keeps."""

    def __init__(self, category: str, max_depth: float) -> None:
        self.sem_id = SEMANTIC_ID.get(category, -10)
        self.max_depth = max_depth
        self.collision_steps: list[int] = []
        self.streak = 0
        self.max_streak = 0
        self.in_view: int | None = None
        self.saw: int | None = None
        self.reports_detections = False
        self.modes: dict[str, int] = {}
        self.final_mode: str | None = None
        self.hint: str | None = None
        self.usage: dict[str, int] | None = None
        self.counters: dict[str, int] = {}
        self.final_reason: str | None = None
        self.final_goal: list[float] | None = None
        self.approach_map: dict[str, Any] | None = None
        self.last_step: int = 0
        self.last_map_record: StepRecord | None = None

    def observe(self, info: Mapping[str, Any]) -> None:
        """Facts from the env info of an observation (before the agent acts on it)."""
        step = int(info.get("steps", 0))
        if info.get("collided"):
            self.collision_steps.append(step)
            self.streak += 1
            self.max_streak = max(self.max_streak, self.streak)
        else:
            self.streak = 0
        labels = info.get("labels")
        if self.in_view is None and labels is not None:
            sem = labels.semantic
            hit = sem == self.sem_id
            if labels.depth_m is not None:
                hit &= labels.depth_m <= self.max_depth
            if int(np.count_nonzero(hit)) >= max(1, int(VIEW_MIN_FRACTION * sem.size)):
                self.in_view = step

    def agent_info(self, step: int, rec: StepRecord) -> None:
        """Facts from the agent's step record of the action taken at ``step``."""
        if rec.detections is not None:
            self.reports_detections = True
            if self.saw is None and rec.detections > 0:
                self.saw = step
        mode = Mode(rec.mode).value
        self.modes[mode] = self.modes.get(mode, 0) + 1
        if mode == Mode.APPROACH.value and self.final_mode != mode and rec.map is not None:
            self.approach_map = map_snapshot(step, rec)
        self.final_mode = mode
        self.final_reason = rec.reason
        self.final_goal = None if rec.goal_point is None else [float(rec.goal_point[0]), float(rec.goal_point[1])]
        if rec.map is not None:
            self.last_step, self.last_map_record = step, rec
        hint = rec.extra.get("failure_hint")
        if hint:
            self.hint = str(hint)
        u = _usage(rec.vlm_usage)
        if u is not None:
            self.usage = u
        counters = {k: int(v) for k, v in rec.extra.items() if isinstance(v, (int, np.integer)) and not isinstance(v, bool)}
        if counters:
            self.counters = counters

    def extra(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "collision_steps": self.collision_steps,
            "max_collision_streak": self.max_streak,
            "target_in_view_step": self.in_view,
        }
        if self.reports_detections:
            out["saw_target_step"] = self.saw
        if self.modes:
            out["modes"] = self.modes
            out["final_mode"] = self.final_mode
            out["final_reason"] = self.final_reason
            out["final_goal_point"] = None if self.final_goal is None else [round(v, 3) for v in self.final_goal]
        if self.hint is not None:
            out["failure_hint"] = self.hint
        if self.counters:
            out["agent_counters"] = self.counters
        maps: dict[str, Any] = {}
        if self.approach_map is not None:
            maps["approach"] = self.approach_map
        if self.last_map_record is not None:
            final = map_snapshot(self.last_step, self.last_map_record)
            if final is not None:
                maps["final"] = final
        if maps:
            out[AGENT_MAP_KEY] = maps
        return out


def run_episode(env: ObjectNavEnv | Any, agent: Agent, spec: EpisodeSpec, agent_name: str,
                on_step: StepHook | None = None, seed: int | None = None) -> EpisodeRecord:
    """Run one episode to the end and return its record.

    Args:
        env: the environment.
        agent: the agent (reset here with the episode's target).
        spec: the episode.
        agent_name: written into the record.
        on_step: see :data:`StepHook` (e.g. to record video frames).
        seed: if given, seeds Python's and numpy's global generators and calls ``agent.seed(seed)``
            before ``reset`` (for agents with randomness).

    VLM usage: when ``agent.usage()`` gives counters, the record keeps the difference of its counters
    after and before the episode (so cumulative counters are fine); when it gives None, the last
    ``vlm_usage`` of the agent's step records, taken as the counts of this episode. The model name of
    ``agent.episode_facts()`` goes into ``extra["vlm_model"]`` with the usage (prices are per model,
    :mod:`semnav.eval.cost`); its ``confusions_reported`` into ``extra["confusions_reported"]``.

    Raises:
        Whatever the env or the agent raises (the caller turns it into an error record).
    """
    t_start = time.perf_counter()
    if seed is not None:
        random.seed(seed)
        np.random.seed(seed)  # noqa: NPY002 - guards agents that use numpy's legacy global generator
        agent.seed(seed)
    usage0 = _usage(agent.usage())
    obs, info = env.reset(options={"episode": spec})
    agent.reset(spec.object_category)
    wants = frozenset(agent.privileged)
    stats = _StepStats(spec.object_category, env.camera.max_depth)
    stats.observe(info)
    agent_time = 0.0
    try:
        while True:
            t0 = time.perf_counter()
            action, rec = agent.act(Observation.from_dict(obs),
                                    Privileged.select(wants, {**info, "episode_id": spec.episode_id}))
            agent_time += time.perf_counter() - t0
            if not isinstance(rec, StepRecord):
                raise TypeError(f"agent {agent_name} returned {type(rec).__name__}, not a StepRecord, from act()")
            stats.agent_info(int(info["steps"]), rec)
            if on_step is not None:
                on_step(obs, info, action, rec)
            obs, _, terminated, truncated, info = env.step(action)
            stats.observe(info)
            if terminated or truncated:
                break
    except Exception as e:
        if hasattr(e, "add_note"):
            e.add_note(f"(episode {spec.episode_id}, agent {agent_name}, at step {info.get('steps')})")
        raise
    if on_step is not None:
        on_step(obs, info, None, None)
    steps = int(info["steps"])
    extra = stats.extra()
    u1 = _usage(agent.usage())
    if u1 is not None:
        extra["vlm_usage"] = {k: v - (usage0 or {}).get(k, 0) for k, v in u1.items()}
    elif stats.usage is not None:
        extra["vlm_usage"] = stats.usage
    facts = agent.episode_facts()
    confused = facts.get("confusions_reported")
    if confused:  # distractor instances the detector reported as the target (persistent confusions)
        extra["confusions_reported"] = sorted(int(i) for i in confused)
    model = facts.get("vlm_model")
    if "vlm_usage" in extra and isinstance(model, str):
        extra["vlm_model"] = model  # for the price table (semnav.eval.cost)
    if seed is not None:
        extra["seed"] = seed
    if isinstance(info.get("habitat_measures"), Mapping):  # an env behind habitat-lab: its own measures, beside ours
        extra["habitat"] = {k: info["habitat_measures"][k] for k in sorted(info["habitat_measures"])}
    extra["trajectory"] = [[round(x, 3), round(y, 3), round(t, 4)] for x, y, t in env.trajectory]
    extra["agent_ms_per_step"] = round(1000.0 * agent_time / max(1, steps), 3)
    extra["wall_s"] = round(time.perf_counter() - t_start, 3)
    return record_of(spec, agent_name, info, to_jsonable(extra))


def record_of(spec: EpisodeSpec, agent_name: str, info: Mapping[str, Any],
              extra: dict[str, Any] | None = None) -> EpisodeRecord:
    """The :class:`EpisodeRecord` of an episode as an env's ``info`` describes it (so far, or at its end)."""
    return EpisodeRecord(
        episode_id=spec.episode_id,
        house_id=spec.house_id,
        object_category=spec.object_category,
        agent=agent_name,
        geodesic_distance=spec.geodesic_distance,
        path_length=float(info["path_length"]),
        distance_to_goal=float(info["distance_to_goal"]),
        success=bool(info["success"]),
        stopped=bool(info["stopped"]),
        steps=int(info["steps"]),
        collisions=int(info["collisions"]),
        extra=extra,
    )


__all__ = ["StepHook", "TIMING_KEYS", "VIEW_MIN_FRACTION", "append_record", "episode_seed", "map_snapshot", "record_of",
           "run_episode"]
