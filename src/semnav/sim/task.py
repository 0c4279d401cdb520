"""The ObjectNav task: the episode's goal, its success region, its measures and when it ends.

:class:`ObjectNavTask` is the task half of :class:`~semnav.sim.env.ObjectNavEnv` (dm_control's
``Task``, habitat-lab's ``EmbodiedTask``): the :class:`~semnav.sim.world.World` says where the agent
is and what it sees; the task adds the goal sensor (``objectgoal``), ends the episode on STOP, and
keeps the measures (:mod:`semnav.measures`) the env's ``info`` reports. The habitat adapter
(:mod:`semnav.envs.habitat.env`) runs the same task over habitat's simulator, so both report
collisions, path length, distance to goal and success the same way.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import object_goal
from semnav.datatypes import Action, GoalTruth
from semnav.measures.base import EpisodeStart, Measure, MeasureSet, StepFacts
from semnav.measures.navigation import SPL, Collisions, DistanceToGoal, PathLength, SoftSPL, Success
from semnav.sim.episodes import EpisodeSpec


class ObjectNavTask:
    """Find an instance of a category and STOP within its success region.

    Args:
        measures: further measures, updated after the task's own (collisions, path length,
            distance to goal, success, SPL, SoftSPL).

    Attributes:
        collisions, path_length, distance, success, spl, soft_spl: the task's own measures.
        measures: all of them, in update order.
    """

    def __init__(self, measures: Iterable[Measure] = ()) -> None:
        self.collisions = Collisions()
        self.path_length = PathLength()
        self.distance = DistanceToGoal()
        self.success = Success()
        self.spl = SPL(self.success, self.path_length)
        self.soft_spl = SoftSPL(self.distance, self.path_length)
        own: list[Measure] = [self.collisions, self.path_length, self.distance, self.success, self.spl, self.soft_spl]
        self.measures = MeasureSet([*own, *measures])
        self._episode: EpisodeSpec | None = None
        self._goal: GoalTruth | None = None

    @property
    def episode(self) -> EpisodeSpec:
        """The current episode."""
        if self._episode is None:
            raise RuntimeError("no episode yet: reset the task first")
        return self._episode

    @property
    def goal(self) -> GoalTruth | None:
        """The current episode's success region (None where the env knows none)."""
        return self._goal

    def reset(self, episode: EpisodeSpec, goal: GoalTruth | None, facts: StepFacts) -> None:
        """Start ``episode`` (success region ``goal``) with the facts of its first observation."""
        self._episode, self._goal = episode, goal
        self.measures.reset(EpisodeStart(episode, goal))
        self.measures.update(facts)

    def update(self, facts: StepFacts) -> None:
        """Take in one step's facts."""
        self.measures.update(facts)

    @staticmethod
    def terminated(action: Action) -> bool:
        """Whether ``action`` ends the episode (STOP; running out of steps is the env's truncation)."""
        return action == Action.STOP

    def observation(self) -> dict[str, NDArray[np.int64]]:
        """The task's sensor: ``objectgoal``, the (1,) int64 HM3D goal id of the target (0 to 5), or for any
        other category its semantic id (:func:`semnav.categories.object_goal`: open-vocabulary episodes)."""
        return {"objectgoal": np.array([object_goal(self.episode.object_category)], dtype=np.int64)}

    def info(self) -> dict[str, Any]:
        """``collisions``, ``path_length`` (metres), ``distance_to_goal`` (metres) and ``success`` so far."""
        return {"collisions": self.collisions.value, "path_length": self.path_length.value,
                "distance_to_goal": self.distance.value, "success": self.success.value}


__all__ = ["ObjectNavTask"]
