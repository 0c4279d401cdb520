"""Agents for the evaluation tests, importable in spawned workers as ``tests.integration.eval_agents``.

* ``oracle``: :class:`~semnav.agents.oracle.OracleAgent`.
* ``raising``: the oracle, but it raises at its step 3 of every episode whose id ends in a digit in
  :data:`RAISE_ON_LAST_DIGITS` (it declares the privileged ``episode_id``).
* ``mapping``: the oracle's actions with a SemNav-like step record: a snapshot of an
  :class:`EpisodeMap` built from depth (value = target pixel share), frontiers with P_S, a chosen
  frontier, a path, a goal point, ``detections`` (ground-truth target pixels in view), ``mode`` and
  a fake ``vlm_usage``.
* ``spinner``: turns left forever (times out without moving: "stuck").
* ``dying``: the oracle, but its process exits at its step 2 of every episode whose id ends in ``1``
  (only ever run it in worker processes).
* ``broken``: cannot be built (``DependencyNotInstalled``): a fatal error for the whole run.
* ``vlm_fatal``: the oracle, but its scorer "gives up" at its step 2 of every episode
  (``VLMFailureRateExceeded``): a fatal error for the whole run, exit status 3 in the CLI.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from semnav.agents.oracle import OracleAgent
from semnav.categories import SEMANTIC_ID
from semnav.datatypes import Action, Embodiment, FrontierInfo, Mode, Observation, Privileged, StepRecord
from semnav.errors import DependencyNotInstalled, VLMFailureRateExceeded
from semnav.interfaces import Agent, AgentBase

RAISE_ON_LAST_DIGITS = frozenset("14")


class _Counting(OracleAgent):
    privileged = frozenset({"goal", "pose", "collided", "episode_id"})

    def reset(self, target: str) -> None:
        super().reset(target)
        self.steps = 0

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        self.steps += 1
        return super().act(observation, privileged)


class RaisingOracle(_Counting):
    """Raises ``RuntimeError`` at step 3 of some episodes (see the module docstring)."""

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        assert privileged is not None and privileged.episode_id is not None
        if self.steps == 3 and privileged.episode_id[-1] in RAISE_ON_LAST_DIGITS:
            raise RuntimeError(f"planned failure in {privileged.episode_id}")
        return super().act(observation, privileged)


class DyingOracle(_Counting):
    """Kills its own process (``os._exit``) at step 2 of every episode whose id ends in ``1``."""

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        assert privileged is not None and privileged.episode_id is not None
        if self.steps == 2 and privileged.episode_id.endswith("1"):
            os._exit(3)
        return super().act(observation, privileged)


class VLMFatalOracle(_Counting):
    """Raises ``VLMFailureRateExceeded`` at step 2 of every episode (a scorer that cannot score)."""

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        if self.steps == 2:
            raise VLMFailureRateExceeded("scorer openai at http://127.0.0.1:9/v1: 30 of the last 50 calls failed")
        return super().act(observation, privileged)


class MappingOracle(OracleAgent):
    """The oracle's actions with a SemNav-like step record (see the module docstring)."""

    privileged = frozenset({"goal", "pose", "collided", "labels"})

    def __init__(self) -> None:
        super().__init__()
        self._map: Any = None
        self._calls = 0

    def reset(self, target: str) -> None:
        super().reset(target)
        self._map = None
        self._calls = 0

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        from semnav.mapping import EpisodeMap
        from semnav.sim.env import SimConfig

        assert privileged is not None and privileged.labels is not None and self._target is not None
        if self._map is None:
            h, w = observation.rgb.shape[:2]
            self._map = EpisodeMap(SimConfig(width=w, height=h).camera)
        labels = privileged.labels
        target_px = int(np.count_nonzero(labels.semantic == SEMANTIC_ID[self._target]))
        score = min(1.0, 0.2 + 20.0 * target_px / labels.semantic.size)
        self._map.update(observation, score)
        self._calls += 1
        action, _ = super().act(observation, privileged)
        frontiers = tuple(FrontierInfo(f.id, f.waypoint, self._map.frontier_probability(f)) for f in self._map.frontiers)
        chosen = max(frontiers, key=lambda f: f.p).id if frontiers else None
        pose = observation.pose
        path: tuple[tuple[float, float], ...] = ()
        if chosen is not None:
            wp = next(f.waypoint for f in frontiers if f.id == chosen)
            path = ((pose.x, pose.y), wp)
        return action, StepRecord(
            mode=Mode.APPROACH if target_px else Mode.EXPLORE,
            frontiers=frontiers,
            chosen_frontier=chosen,
            path=path,
            goal_point=(pose.x + 1.0, pose.y) if target_px else None,
            map=self._map.snapshot(),
            detections=1 if target_px else 0,
            vlm_usage={"calls": self._calls, "requests": self._calls // 2, "prompt_tokens": 100 * self._calls,
                       "completion_tokens": 5 * self._calls, "cache_hits": self._calls - self._calls // 2},
        )


class Spinner(AgentBase):
    """Turns left forever."""

    def reset(self, target: str) -> None:
        pass

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        return Action.TURN_LEFT, StepRecord(Mode.SPIN, detections=0)


def factory(name: str, run_config: Any) -> Agent:
    """Agent factory for :class:`semnav.eval.evaluate.EvalPlan` (picklable: module level)."""
    if name == "broken":
        raise DependencyNotInstalled("the broken test agent", "detect", "nothing")
    table: dict[str, Any] = {"oracle": OracleAgent, "raising": RaisingOracle, "mapping": MappingOracle,
                             "spinner": Spinner, "dying": DyingOracle, "vlm_fatal": VLMFatalOracle}
    emb = getattr(getattr(run_config, "sim", None), "embodiment", None) or Embodiment()
    cls = table[name]
    return cls() if cls in (MappingOracle, Spinner) else cls(emb)  # type: ignore[no-any-return]
