"""Plug-in contracts (``typing.Protocol``). Implementations live in their own packages."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import (
    Action,
    CameraSpec,
    Detection,
    Embodiment,
    GoalOnGrid,
    LabelFrames,
    Observation,
    Pose2D,
    Privileged,
    StepRecord,
)
from semnav.plans import FrontierCandidates, PlanDecision
from semnav.spaces import BoxSpace, DiscreteSpace


class HouseTruth(Protocol):
    """Ground truth of one house, for pictures (:class:`~semnav.sim.episodes.HouseTask` is one)."""

    @property
    def house(self) -> Any:
        """The :class:`~semnav.sim.house.House`."""
        ...

    def goal(self, category: str) -> GoalOnGrid:
        """The goal of a target category (a :class:`~semnav.sim.geodesic.GoalField`)."""
        ...


@runtime_checkable
class Env(Protocol):
    """A Gymnasium-style ObjectNav environment with Habitat observation conventions: what the runner
    and the wrappers use (:class:`~semnav.sim.env.ObjectNavEnv`, the habitat adapter and the wrappers
    of :mod:`semnav.sim.wrappers` are ones).

    ``info`` (of :meth:`reset` and :meth:`step`) has at least ``pose`` (world
    :class:`~semnav.datatypes.Pose2D`), ``labels`` (:class:`~semnav.datatypes.LabelFrames` or None),
    ``steps``, ``collisions``, ``collided``, ``path_length`` (metres), ``distance_to_goal`` (metres),
    ``success``, ``stopped``, ``done``, ``episode`` (the episode spec) and ``goal`` (or None).

    Attributes:
        camera: the camera agents are built with.
        embodiment: the robot agents are built with.
        observation_space: observation key -> its box (:mod:`semnav.spaces`).
        action_space: the discrete actions (:class:`~semnav.datatypes.Action` ids).
    """

    @property
    def camera(self) -> CameraSpec: ...

    @property
    def embodiment(self) -> Embodiment: ...

    @property
    def observation_space(self) -> Mapping[str, BoxSpace]: ...

    @property
    def action_space(self) -> DiscreteSpace: ...

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        """World poses (x, y, yaw) of this episode so far, the start included (metres, radians)."""
        ...

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode (``options={"episode": spec}``); return (observation dict, info)."""
        ...

    def step(self, action: Action | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one action; return (observation, reward, terminated, truncated, info)."""
        ...

    def task_for(self, spec: Any) -> HouseTruth:
        """Ground truth of an episode's house (pictures); raises where the env has none."""
        ...

    def record_extra(self) -> dict[str, Any]:
        """What this env adds to an episode record's ``extra`` at the end (e.g. habitat's own measures)."""
        ...

    def close(self) -> None:
        """Release the env's resources."""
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
        distractor instances the detector reported as the target; only when there are any),
        ``vlm_model`` (the frontier scorer's model name, when it has one) and ``scoring_min_answered``
        (the share of answered frames below which the summary warns, when the agent fuses scores)."""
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


class UsageCounts(Protocol):
    """A snapshot of a part's VLM usage (:class:`~semnav.scoring.usage.VLMUsage` is one)."""

    def as_dict(self) -> dict[str, int]:
        """The counters as a plain dict (for records)."""
        ...


@runtime_checkable
class Part(Protocol):
    """The capabilities every part declares (:class:`PartBase` gives their defaults).

    Attributes:
        needs_labels: the part reads :attr:`Privileged.labels <semnav.datatypes.Privileged>`
            (simulator truth): an agent using it declares the privileged field ``labels``.
        remote: the part calls a service over the network (its calls may run in the background).
    """

    needs_labels: bool
    remote: bool

    def usage(self) -> UsageCounts | None:
        """Cumulative VLM usage so far; None for a part that calls no VLM."""
        ...

    def reset(self) -> None:
        """A new episode begins: forget per-episode state."""
        ...

    def close(self) -> None:
        """Release background work and connections (the part may not be used after)."""
        ...


class PartBase:
    """Defaults of :class:`Part`: needs no labels, local, no VLM, nothing per episode, nothing to close."""

    needs_labels: bool = False
    remote: bool = False

    def usage(self) -> UsageCounts | None:
        """No VLM: None."""
        return None

    def reset(self) -> None:
        """Nothing per episode."""

    def close(self) -> None:
        """Nothing to release."""


@runtime_checkable
class FrontierScorer(Part, Protocol):
    """Image + target -> likelihood in [0, 1] of finding the target by moving in this direction."""

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Score one (H, W, 3) uint8 view for a target category name. Never raises into the agent.

        A value given without a usable answer (the scorer's fallback after a failure) is a
        :class:`~semnav.datatypes.Fallback`, so that the agent counts it apart from answers."""
        ...

    @property
    def vlm_model(self) -> str | None:
        """The model name its usage is priced by (:mod:`semnav.eval.cost`); None: not a priced model."""
        ...


class ScorerBase(PartBase):
    """Defaults of :class:`FrontierScorer` beyond :class:`PartBase`: no model name."""

    @property
    def vlm_model(self) -> str | None:
        """No priced model: None."""
        return None


@runtime_checkable
class Detector(Part, Protocol):
    """Image -> detections of one target category."""

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detect instances of ``target`` in an (H, W, 3) uint8 image."""
        ...

    @property
    def reported_confusions(self) -> frozenset[int]:
        """Ids of the distractor instances reported as the target this episode (known only in a simulator)."""
        ...

    def knows(self, target: str) -> bool:
        """Whether it can detect ``target`` at all (False: a model with no class for it)."""
        ...


class DetectorBase(PartBase):
    """Defaults of :class:`Detector` beyond :class:`PartBase`: no confusions known, every target known."""

    def knows(self, target: str) -> bool:
        """Whether it can detect ``target`` at all (False: a model with no class for it)."""
        return True

    @property
    def reported_confusions(self) -> frozenset[int]:
        """None known: empty."""
        return frozenset()


@runtime_checkable
class Verifier(Part, Protocol):
    """A second look at a detection: does the crop of its box show the target?

    Attributes:
        asks: whether :meth:`verify` asks anything (False: every goal is kept and the agent skips it).
    """

    asks: bool

    def verify(self, rgb: NDArray[np.uint8], box: tuple[int, int, int, int], target: str,
               labels: LabelFrames | None = None) -> bool | None:
        """Whether the crop of ``box`` (x0, y0, x1, y1 pixels, exclusive end) of an (H, W, 3) image
        shows ``target``; None: no answer (keep the goal)."""
        ...


class VerifierBase(PartBase):
    """Defaults of :class:`Verifier` beyond :class:`PartBase`: it asks."""

    asks: bool = True


@runtime_checkable
class GoalPointExtractor(Part, Protocol):
    """A detection's mask + the depth image -> the goal point on the floor."""

    def extract(self, mask: NDArray[np.bool_], depth_m: NDArray[np.floating[Any]], camera: CameraSpec,
                pose: Pose2D) -> NDArray[np.float64] | None:
        """(2,) episode-frame (x, y) metres of the goal point of an (H, W) bool mask over (H, W)
        metric depth, or None."""
        ...

    def height_range(self, mask: NDArray[np.bool_], depth_m: NDArray[np.floating[Any]],
                     camera: CameraSpec) -> tuple[float, float] | None:
        """(lowest, highest) metres above the floor of the object; None: unknown."""
        ...


class GoalPointBase(PartBase):
    """Defaults of :class:`GoalPointExtractor` beyond :class:`PartBase`: heights unknown."""

    def height_range(self, mask: NDArray[np.bool_], depth_m: NDArray[np.floating[Any]],
                     camera: CameraSpec) -> tuple[float, float] | None:
        """Unknown: None."""
        return None


@runtime_checkable
class Planner(Protocol):
    """Chooses the frontier to explore next (:mod:`semnav.planning`: LSP, greedy, nearest)."""

    def choose(self, candidates: FrontierCandidates, current_target_id: int | None = None) -> PlanDecision:
        """Pick one of ``candidates``; ``current_target_id`` is the frontier currently pursued, if any.

        Raises:
            NoFrontiers: there are no candidates.
        """
        ...
