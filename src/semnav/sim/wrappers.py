"""Env wrappers: an env in, the same env interface (:class:`semnav.interfaces.Env`) out.

* :class:`EnvWrapper`: forwards everything (subclass it and override what changes);
* :class:`PrivilegedInfo`: after every reset and step, :attr:`PrivilegedInfo.privileged` is the
  :class:`~semnav.datatypes.Privileged` view of the env's info that an agent declared (``agent.privileged``),
  and None when it declared nothing: the one place simulator truth is handed out.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from semnav.datatypes import Action, CameraSpec, Embodiment, Privileged
from semnav.interfaces import Env, HouseTruth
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


__all__ = ["EnvWrapper", "PrivilegedInfo"]
