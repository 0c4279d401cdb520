"""``HabitatAgent``: any semnav agent behind habitat-lab's ``Agent`` API (imports habitat).

>>> agent = HabitatAgent("semnav", config=habitat_config)          # doctest: +SKIP
>>> habitat.Benchmark(config_path).evaluate(agent)                   # doctest: +SKIP

What it maps, each read from the habitat config and the dataset, never assumed:

* observations ``rgb``, ``depth``, ``gps``, ``compass``, ``objectgoal`` -> :class:`~semnav.datatypes.Observation`;
* ``objectgoal`` -> a target name through the dataset's ``category_to_task_category_id`` (HM3D's six,
  MP3D's 21; the agent detects the six by name and asks its scorer about the others by natural name);
* the embodiment (step, turn, camera, depth range, radius, step limit) of
  :func:`~semnav.envs.habitat.embodiment.sim_config_from_habitat`;
* our actions -> the task's action names, found by action type (``look_up`` / ``look_down`` stay unused).

An agent that needs simulator truth (a ground-truth detector, the simulator scorer, the oracle) needs a
``privileged`` source: on ``Semnav-v0`` that is ``lambda: env.sim.semnav_info``; habitat-sim has none,
and such an agent is refused with the settings that would run instead.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from semnav.envs.habitat._require import require_habitat

habitat = require_habitat()

from semnav.categories import GOAL_ID  # noqa: E402
from semnav.datatypes import Action, Embodiment, Observation, Privileged, StepRecord  # noqa: E402
from semnav.envs.habitat.embodiment import action_names, sim_config_from_habitat  # noqa: E402
from semnav.errors import ConfigError, SemNavError  # noqa: E402
from semnav.registry import label_free_overrides  # noqa: E402

log = logging.getLogger(__name__)

PrivilegedSource = Callable[[], Mapping[str, Any]]
"""Returns the current step's simulator truth (an env ``info`` mapping: labels, pose, goal, collided)."""

DEFAULT_ACTION_NAMES: dict[str, str] = {"STOP": "stop", "MOVE_FORWARD": "move_forward", "TURN_LEFT": "turn_left",
                                        "TURN_RIGHT": "turn_right"}


def goal_names(categories: Any) -> dict[int, str]:
    """objectgoal id -> category name, from a dataset (its ``category_to_task_category_id``) or a mapping.

    Raises:
        ConfigError: two categories share an id.
    """
    table = categories.category_to_task_category_id if isinstance(categories, habitat.Dataset) else categories
    if table is None:
        table = GOAL_ID
    out: dict[int, str] = {}
    for name, gid in dict(table).items():
        if int(gid) in out:
            raise ConfigError(f"category_to_task_category_id maps both {out[int(gid)]!r} and {name!r} to {gid}")
        out[int(gid)] = str(name)
    return out


def truth_refusal(name: str, wants: frozenset[str], agent: Any) -> str:
    """The one line refusing an agent that needs simulator truth without a source, with the ``overrides`` that
    would run it on images alone (:func:`semnav.registry.label_free_overrides`: only registered parts)."""
    swap = label_free_overrides(agent)
    how = (f"pick parts that see images only (overrides {swap})" if swap
           else "pick an agent whose parts see images only (this one reads simulator truth itself)")
    return (f"agent {name!r} needs simulator truth {sorted(wants)} that habitat-sim does not give: run it on Semnav-v0 "
            f"with privileged=lambda: env.sim.semnav_info, or {how}")


class HabitatAgent(habitat.Agent):  # type: ignore[name-defined]
    """A semnav agent behind habitat-lab's ``reset()`` / ``act(observations)``.

    Args:
        agent: a registered agent name (:data:`semnav.agents.AGENTS`, e.g. ``"semnav"``) built with
            ``overrides`` and the config's embodiment, or a ready agent (:class:`semnav.interfaces.Agent`).
        config: the habitat config (``habitat.get_config(...)``): embodiment and action names. Without it,
            habitat's ObjectNav HM3D defaults (``embodiment`` if given).
        overrides: nested ``agent.*`` overrides for a named agent (``{"planner": {"name": "greedy"}}``).
        embodiment: the robot, when there is no config (a robot's own).
        categories: the dataset (``env._dataset``) or its ``category_to_task_category_id`` mapping; default HM3D's.
        privileged: where simulator truth comes from, for agents that declare they need it.

    Raises:
        ConfigError: a bad config, overrides given with a ready agent, an agent needing truth without a source.
    """

    def __init__(self, agent: Any = "semnav", *, config: Any = None, overrides: Mapping[str, Any] | None = None,
                 embodiment: Embodiment | None = None, categories: Any = None,
                 privileged: PrivilegedSource | None = None) -> None:
        if config is not None:
            sim = sim_config_from_habitat(config)
            if embodiment is not None and embodiment != sim.embodiment:
                raise ConfigError("give the embodiment through the habitat config or the embodiment argument, not both")
            embodiment = sim.embodiment
            self.action_names = action_names(config)
        else:
            self.action_names = dict(DEFAULT_ACTION_NAMES)
        self.embodiment = embodiment or Embodiment()
        if isinstance(agent, str):
            from semnav.agents import make_agent

            self.name = agent
            self.agent = make_agent(agent, self.embodiment, dict(overrides or {}))
        else:
            if overrides:
                raise ConfigError("overrides apply to a named agent; a ready agent comes configured")
            self.name = type(agent).__name__
            self.agent = agent
        self.wants: frozenset[str] = frozenset(self.agent.privileged)
        if self.wants and privileged is None:
            raise ConfigError(truth_refusal(self.name, self.wants, self.agent))
        self.privileged_source = privileged
        self.goals = goal_names(categories)
        self.target: str | None = None
        self.last_record: StepRecord | None = None
        self._pending = True

    def reset(self) -> None:
        """A new episode begins: the agent resets on its first observation (which names the target)."""
        self._pending = True
        self.target = None
        self.last_record = None

    def close(self) -> None:
        """Stop the wrapped agent's background work (a remote scorer's calls in flight), if it has any."""
        self.agent.close()

    def target_of(self, observations: Mapping[str, Any]) -> str:
        """The category name of an observation's ``objectgoal``.

        Raises:
            SemNavError: an id the dataset's categories do not name.
        """
        gid = int(np.asarray(observations["objectgoal"]).reshape(-1)[0])
        if gid not in self.goals:
            raise SemNavError(f"objectgoal {gid} is not in the dataset's categories {self.goals}")
        return self.goals[gid]

    def act(self, observations: Mapping[str, Any]) -> dict[str, Any]:
        """The next action, as habitat's ``{"action": name}``."""
        if self._pending:
            self.target = self.target_of(observations)
            self.agent.reset(self.target)
            self._pending = False
        priv = None
        if self.wants:
            assert self.privileged_source is not None
            priv = Privileged.select(self.wants, self.privileged_source())
        action, rec = self.agent.act(Observation.from_dict(dict(observations)), priv)
        self.last_record = rec
        return {"action": self.action_names[Action(int(action)).name]}


__all__ = ["DEFAULT_ACTION_NAMES", "HabitatAgent", "PrivilegedSource", "goal_names"]
