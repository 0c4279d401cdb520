"""Plug-in contracts (``typing.Protocol``). Implementations live in their own packages."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, Detection, LabelFrames, Observation, Privileged, StepRecord


@runtime_checkable
class Env(Protocol):
    """A Gymnasium-style ObjectNav environment with Habitat observation conventions."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode; return (observation dict, info)."""
        ...

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one action; return (observation, reward, terminated, truncated, info)."""
        ...


@runtime_checkable
class Agent(Protocol):
    """An ObjectNav agent: the one boundary our runner, habitat-lab and a robot all call.

    Attributes:
        privileged: the :class:`~semnav.datatypes.Privileged` fields this agent needs (empty for
            an agent that runs on a robot); the caller fills exactly these and nothing else.
    """

    privileged: frozenset[str]

    def reset(self, target: str) -> None:
        """Forget everything; the next episode looks for ``target`` (a category name)."""
        ...

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        """Choose the next action from a typed observation; return it and a typed step record.

        ``privileged`` is None unless the agent declared fields in :attr:`privileged`.
        """
        ...


@runtime_checkable
class FrontierScorer(Protocol):
    """Image + target -> likelihood in [0, 1] of finding the target by moving in this direction."""

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Score one (H, W, 3) uint8 view for a target category name. Never raises into the agent."""
        ...


@runtime_checkable
class Detector(Protocol):
    """Image -> detections of one target category."""

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detect instances of ``target`` in an (H, W, 3) uint8 image."""
        ...
