"""Plug-in contracts (``typing.Protocol``). Implementations live in their own packages."""

from __future__ import annotations

from collections.abc import Mapping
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

    :class:`AgentBase` gives every member but :meth:`reset` and :meth:`act` a default.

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

    def seed(self, seed: int) -> None:
        """Seed the agent's own random generators (called before :meth:`reset` when a run is seeded)."""
        ...

    def usage(self) -> Mapping[str, int] | None:
        """The VLM usage counters so far (cumulative: the runner takes their difference over an
        episode), or None for an agent without a VLM."""
        ...

    def episode_facts(self) -> dict[str, Any]:
        """Facts about the episode so far for its record: ``confusions_reported`` (sorted ids of the
        distractor instances the detector reported as the target; only when there are any) and
        ``vlm_model`` (the frontier scorer's model name, when it has one)."""
        ...

    def close(self, wait: bool = False) -> None:
        """Stop background work (calls not started are cancelled; ``wait``: until the running ones
        end); the agent can still be reset."""
        ...


class AgentBase:
    """Defaults for the optional members of :class:`Agent`: no privileged fields, nothing to seed,
    no VLM, no facts, nothing to close. Subclasses implement ``reset`` and ``act``."""

    privileged: frozenset[str] = frozenset()

    def seed(self, seed: int) -> None:
        """Nothing to seed."""

    def usage(self) -> Mapping[str, int] | None:
        """No VLM: None."""
        return None

    def episode_facts(self) -> dict[str, Any]:
        """No facts: an empty dict."""
        return {}

    def close(self, wait: bool = False) -> None:
        """Nothing to close."""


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
