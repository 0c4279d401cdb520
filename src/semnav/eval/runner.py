"""Run one agent on one episode and return its :class:`EpisodeRecord`.

The runner is a loop: the env (:class:`~semnav.interfaces.Env`) gives observations and info, the
agent acts, and the step measures of :mod:`semnav.measures.steps` take in each step's facts (the
env's and the agent's step record). The record's success, SPL, distance and collisions are the env
task's measures (:mod:`semnav.measures.navigation`) as its final ``info`` reports them.

Besides the metrics, the record's ``extra`` keeps what failure analysis and pictures need:

* ``trajectory``: world poses ``[x, y, yaw]`` (metres, radians), the start included;
* ``collision_steps``: 1-based step numbers of blocked moves; ``max_collision_streak``;
* ``target_in_view_step``: first step whose camera image shows at least
  :data:`~semnav.measures.steps.VIEW_MIN_FRACTION` of its pixels on an instance of the target category within the camera's
  depth range (simulator truth; None if never);
* ``saw_target_step``: first step at which the agent's step record had ``detections > 0`` or its own
  ``saw_target_step`` (None if never; absent when the agent has no detector, ``detections`` None);
* ``modes``: steps spent per agent :class:`~semnav.datatypes.Mode`, ``final_mode``,
  ``failure_hint`` (the last ``extra["failure_hint"]`` the agent gave), ``final_reason`` (the
  ``reason`` of the agent's last step record) and ``final_goal_point`` (its ``goal_point``, episode
  frame, metres, or None);
* ``agent_map``: compact snapshots of the agent's map (layers, frontiers with P_S, chosen frontier,
  goal point, planned path) at the last change of mode to approach and at the agent's last step,
  when its step records carry a map (see :mod:`semnav.outcomes.agent_map`; a few KB per record);

* ``vlm_usage``: this episode's scorer usage (see :func:`run_episode`);
* ``agent_counters``: the integer counters of the agent's last ``StepRecord.extra`` (SemNav: ``plans``,
  ``defers``, ``blacklists`` of frontiers this episode; ``score_calls``, ``score_skips_busy``,
  ``scores_fused``, ``scores_late`` and ``scores_out``, what its value map got from the scorer);
* ``scoring_min_answered``: from ``agent.episode_facts()``, the share of answered frames below which the
  summary warns (:mod:`semnav.eval.report`);
* what the env adds at the end (:meth:`~semnav.interfaces.Env.record_extra`): ``habitat``,
  habitat-lab's own measures (``success``, ``spl``, ``soft_spl``, ``distance_to_goal``, ...) when the
  env runs habitat's task (:mod:`semnav.envs.habitat.env`);
* ``seed`` (when given), ``target_name`` (the words the agent was given, when the episode names its
  category otherwise: the ``ovon-val-synonym`` split), ``agent_ms_per_step`` and ``wall_s`` (timings).

The agent sees a typed :class:`~semnav.datatypes.Observation` and, only for the fields it declares
in ``agent.privileged``, a :class:`~semnav.datatypes.Privileged` view of the env's info (the
:class:`~semnav.sim.wrappers.PrivilegedInfo` wrapper); nothing else of the simulator reaches it.

Step numbers count actions taken before the observation: the first observation is step 0.
"""

from __future__ import annotations

import hashlib
import logging
import random
import sys
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from semnav.datatypes import Action, Observation, StepRecord
from semnav.eval.records import append_record, to_jsonable
from semnav.interfaces import Agent, Env
from semnav.measures.base import EpisodeStart, MeasureSet, StepFacts
from semnav.measures.steps import RecordedUsage, step_measures
from semnav.outcomes.metrics import EpisodeRecord, record_of
from semnav.sim.episodes import EpisodeSpec
from semnav.sim.wrappers import PrivilegedInfo, StepHook, StepRecorder

log = logging.getLogger(__name__)

TIMING_KEYS: tuple[str, ...] = ("agent_ms_per_step", "wall_s")
"""``extra`` keys that hold timings (they differ between runs of the same episode)."""


def episode_seed(run_seed: int, agent_name: str, episode_id: str) -> int:
    """A 32-bit seed that depends only on the run seed, the agent and the episode.

    >>> episode_seed(0, "oracle", "s0-00000") == episode_seed(0, "oracle", "s0-00000")
    True
    """
    h = hashlib.sha256(f"{run_seed}/{agent_name}/{episode_id}".encode()).digest()
    return int.from_bytes(h[:4], "little")


def seed_episode(agent: Agent, seed: int) -> None:
    """Seed Python's and numpy's global generators and the agent (before its ``reset``)."""
    random.seed(seed)
    np.random.seed(seed)  # noqa: NPY002 - guards agents that use numpy's legacy global generator
    agent.seed(seed)


def _usage(x: Mapping[str, Any] | None) -> dict[str, int] | None:
    if x is None:
        return None
    return {str(k): int(v) for k, v in x.items() if isinstance(v, (int, float, np.integer))}


def _facts(info: Mapping[str, Any], action: Action | None = None, record: StepRecord | None = None) -> StepFacts:
    """The step facts the runner's measures read from an env info (and the agent's record of ``action``)."""
    return StepFacts(int(info["steps"]), info["pose"], action, bool(info["collided"]), labels=info["labels"],
                     record=record)


def _drive(env: PrivilegedInfo, agent: Agent, measures: MeasureSet, agent_name: str, episode_id: str,
           first: tuple[dict[str, Any], dict[str, Any]]) -> tuple[dict[str, Any], dict[str, Any], float]:
    """Act until the episode ends; return the last observation and info, and the agent's seconds."""
    obs, info = first
    agent_time = 0.0
    try:
        while True:
            t0 = time.perf_counter()
            action, rec = agent.act(Observation.from_dict(obs), env.privileged)
            agent_time += time.perf_counter() - t0
            if not isinstance(rec, StepRecord):
                raise TypeError(f"agent {agent_name} returned {type(rec).__name__}, not a StepRecord, from act()")
            obs, _, terminated, truncated, info = env.step(action)
            measures.update(_facts(info, Action(int(action)), rec))
            if terminated or truncated:
                return obs, info, agent_time
    except Exception as e:
        if sys.version_info >= (3, 11):  # add_note is new in 3.11
            e.add_note(f"(episode {episode_id}, agent {agent_name}, at step {info['steps']})")
        raise


def run_episode(env: Env, agent: Agent, spec: EpisodeSpec, agent_name: str,
                on_step: StepHook | None = None, seed: int | None = None) -> EpisodeRecord:
    """Run one episode to the end and return its record.

    Args:
        env: the environment.
        agent: the agent (reset here with the episode's target).
        spec: the episode.
        agent_name: written into the record.
        on_step: a :data:`~semnav.sim.wrappers.StepHook` (e.g. video frames,
            :class:`~semnav.viz.video.EpisodeVideoRecorder`): the env and the agent are then driven
            through a :class:`~semnav.sim.wrappers.StepRecorder`.
        seed: if given, seeds Python's and numpy's global generators and calls ``agent.seed(seed)``
            before ``reset`` (for agents with randomness).

    VLM usage: when ``agent.usage()`` gives counters, the record keeps the difference of its counters
    after and before the episode (so cumulative counters are fine); when it gives None, the last
    ``vlm_usage`` of the agent's step records, taken as the counts of this episode. The model name of
    ``agent.episode_facts()`` goes into ``extra["vlm_model"]`` with the usage (prices are per model,
    :mod:`semnav.eval.cost`); its ``confusions_reported`` into ``extra["confusions_reported"]``, its
    ``scoring_min_answered`` into ``extra["scoring_min_answered"]``.

    Raises:
        Whatever the env or the agent raises (the caller turns it into an error record).
    """
    t_start = time.perf_counter()
    if seed is not None:
        seed_episode(agent, seed)
    usage0 = _usage(agent.usage())
    if on_step is not None:
        recorder = StepRecorder(env, on_step)
        env, agent = recorder, recorder.watch(agent)
    penv = PrivilegedInfo(env, frozenset(agent.privileged))
    obs, info = penv.reset(options={"episode": spec})
    agent.reset(spec.target)  # the category, or the words the episode names it by (target_name)
    measures = MeasureSet([*step_measures(env.camera.max_depth), RecordedUsage()])
    measures.reset(EpisodeStart(spec))
    measures.update(_facts(info))
    obs, info, agent_time = _drive(penv, agent, measures, agent_name, spec.episode_id, (obs, info))
    steps = int(info["steps"])
    extra = measures.result()  # the records' usage (RecordedUsage, last) unless the agent counts its own:
    u1 = _usage(agent.usage())
    if u1 is not None:
        extra["vlm_usage"] = {k: v - (usage0 or {}).get(k, 0) for k, v in u1.items()}
    facts = agent.episode_facts()
    confused = facts.get("confusions_reported")
    if confused:  # distractor instances the detector reported as the target (persistent confusions)
        extra["confusions_reported"] = sorted(int(i) for i in confused)
    model = facts.get("vlm_model")
    if "vlm_usage" in extra and isinstance(model, str):
        extra["vlm_model"] = model  # for the price table (semnav.eval.cost)
    share = facts.get("scoring_min_answered")
    if isinstance(share, (int, float)) and not isinstance(share, bool):
        extra["scoring_min_answered"] = float(share)  # the summary's rule (semnav.eval.report)
    loc = facts.get("localization")
    if isinstance(loc, dict):  # the pose correction's counts (agent.localization=scan_match)
        extra["localization"] = loc
    if seed is not None:
        extra["seed"] = seed
    if spec.target_name:
        extra["target_name"] = spec.target_name
    extra.update(env.record_extra())
    extra["trajectory"] = [[round(x, 3), round(y, 3), round(t, 4)] for x, y, t in env.trajectory]
    extra["agent_ms_per_step"] = round(1000.0 * agent_time / max(1, steps), 3)
    extra["wall_s"] = round(time.perf_counter() - t_start, 3)
    return record_of(spec, agent_name, info, to_jsonable(extra))


__all__ = ["TIMING_KEYS", "append_record", "episode_seed", "run_episode", "seed_episode"]
