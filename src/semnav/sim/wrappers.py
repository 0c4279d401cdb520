"""Env wrappers: an env in, the same env interface (:class:`semnav.interfaces.Env`) out.

* :class:`EnvWrapper`: forwards everything (subclass it and override what changes);
* :class:`PrivilegedInfo`: after every reset and step, :attr:`PrivilegedInfo.privileged` is the
  :class:`~semnav.datatypes.Privileged` view of the env's info that an agent declared (``agent.privileged``),
  and None when it declared nothing: the one place simulator truth is handed out.
* :class:`StepRecorder`: hands every step (observation, info, action, the agent's step record) to a
  :data:`StepHook`, e.g. :class:`~semnav.viz.video.EpisodeVideoRecorder` for episode videos; the
  agent's records reach it through :meth:`StepRecorder.watch`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from semnav.datatypes import Action, CameraSpec, Embodiment, Observation, Privileged, StepRecord
from semnav.interfaces import Agent, Env, HouseTruth
from semnav.spaces import BoxSpace, DiscreteSpace


class EnvWrapper:
    """An env that forwards every member to the env it wraps.

    Args:
        env: the wrapped env.
    """

    def __init__(self, env: Env) -> None:
        self.env = env

    @property
    def camera(self) -> CameraSpec:
        return self.env.camera

    @property
    def embodiment(self) -> Embodiment:
        return self.env.embodiment

    @property
    def observation_space(self) -> Mapping[str, BoxSpace]:
        return self.env.observation_space

    @property
    def action_space(self) -> DiscreteSpace:
        return self.env.action_space

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        return self.env.trajectory

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        return self.env.step(action)

    def task_for(self, spec: Any) -> HouseTruth:
        return self.env.task_for(spec)

    def record_extra(self) -> dict[str, Any]:
        return self.env.record_extra()

    def close(self) -> None:
        self.env.close()


class PrivilegedInfo(EnvWrapper):
    """The env, with the declared :class:`~semnav.datatypes.Privileged` fields of its last info.

    Args:
        env: the wrapped env (its info has ``episode`` and the fields declared).
        fields: the :class:`~semnav.datatypes.Privileged` fields to hand out (an agent's
            ``privileged``); ``episode_id`` is the id of ``info["episode"]``.

    Raises:
        ValueError: a field that is not a :class:`~semnav.datatypes.Privileged` field.
    """

    def __init__(self, env: Env, fields: frozenset[str]) -> None:
        super().__init__(env)
        self.fields = frozenset(fields)
        Privileged.select(self.fields, {})  # refuse unknown fields now
        self.privileged: Privileged | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.privileged = self._view(info)
        return obs, info

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.privileged = self._view(info)
        return obs, reward, terminated, truncated, info

    def _view(self, info: Mapping[str, Any]) -> Privileged | None:
        if not self.fields:
            return None
        return Privileged.select(self.fields, {**info, "episode_id": info["episode"].episode_id})


StepHook = Callable[[dict[str, Any], dict[str, Any], Any, "StepRecord | None"], None]
"""Called with (observation dict, env info, action, the agent's step record) for every action, before the
env applies it, and once more at the end with the final observation and info, action None and record None."""


class _RecordTap:
    """An agent that keeps the step record of its last :meth:`act` (everything else is the agent's)."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.privileged: frozenset[str] = agent.privileged
        self.last: StepRecord | None = None

    def reset(self, target: str) -> None:
        self.last = None
        self.agent.reset(target)

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        action, rec = self.agent.act(observation, privileged)
        self.last = rec
        return action, rec

    def seed(self, seed: int) -> None:
        self.agent.seed(seed)

    def usage(self) -> Mapping[str, int] | None:
        return self.agent.usage()

    def episode_facts(self) -> dict[str, Any]:
        return self.agent.episode_facts()

    def close(self, wait: bool = False) -> None:
        self.agent.close(wait)


class StepRecorder(EnvWrapper):
    """The env, handing each step to a :data:`StepHook`.

    Drive it with the agent :meth:`watch` returns, so that the hook gets the agent's record of each
    action: ``run_episode(rec, rec.watch(agent), ...)`` with ``rec = StepRecorder(env, hook)``.

    Args:
        env: the wrapped env.
        hook: called before each action reaches the env with the observation and info the agent
            acted on, the action and its step record; and once with the final observation and info
            (action and record None) when a step ends the episode.
    """

    def __init__(self, env: Env, hook: StepHook) -> None:
        super().__init__(env)
        self.hook = hook
        self._tap: _RecordTap | None = None
        self._last: tuple[dict[str, Any], dict[str, Any]] | None = None

    def watch(self, agent: Agent) -> Agent:
        """The agent, with its step records passed on to the hook."""
        self._tap = _RecordTap(agent)
        return self._tap

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._last = (obs, info)
        return obs, info

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self._last is None:
            raise RuntimeError("call reset() before step()")
        self.hook(self._last[0], self._last[1], action, None if self._tap is None else self._tap.last)
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._last = (obs, info)
        if terminated or truncated:
            self.hook(obs, info, None, None)
        return obs, reward, terminated, truncated, info


__all__ = ["EnvWrapper", "PrivilegedInfo", "StepHook", "StepRecorder"]
