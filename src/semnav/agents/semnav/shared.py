"""What the SemNav behaviours share: the agent's long-lived parts and map helpers, and a decision.

:class:`Shared` holds the parts built once with the agent (map, tracker, controller, planner,
selector, verifier) and the grid rule every behaviour plans on; it keeps no per-episode state
(that is :class:`~semnav.agents.semnav.state.EpisodeState`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.agents.semnav.config import SemNavConfig
from semnav.datatypes import Action, Embodiment, Mode, Pose2D
from semnav.interfaces import Planner, Verifier
from semnav.mapping.episode_map import EpisodeMap
from semnav.mapping.sight import sees_from
from semnav.navigation.controller import Controller
from semnav.perception.goal_point import GoalTracker
from semnav.planning.fields import NavGrid
from semnav.planning.selection import FrontierSelector


@dataclass(frozen=True)
class Decision:
    """A behaviour's choice for this step.

    Attributes:
        action: the action sent.
        reason: the one-line reason in the step record.
        mode: the mode the step is recorded in.
    """

    action: Action
    reason: str
    mode: Mode


def turn_toward(bearing: float) -> Action:
    """Left for a bearing >= 0 (radians, counter-clockwise from the heading), else right."""
    return Action.TURN_LEFT if bearing >= 0 else Action.TURN_RIGHT


class Shared:
    """The agent's parts and the grid rule the behaviours plan on (see module docstring).

    Attributes:
        camera: the depth camera (the map's).
        rgb_camera: the camera detections come from (``camera`` when the images are aligned): view and
            line-of-sight checks of a goal use it.

    Args:
        embodiment: the robot.
        config: agent settings.
        map: the agent's map.
        tracker: goal tracking.
        follower: the local controller (may be swapped between episodes).
        planner: the frontier planner.
        selector: the planner decision's selection rule.
        verifier: the detection verifier.
        factor: map cells per planning cell (``grid_cell_m / map.resolution_m``).
    """

    def __init__(self, embodiment: Embodiment, config: SemNavConfig, map: EpisodeMap, tracker: GoalTracker,
                 follower: Controller, planner: Planner, selector: FrontierSelector, verifier: Verifier,
                 factor: int) -> None:
        self.embodiment = embodiment
        self.camera = embodiment.camera
        self.rgb_camera = embodiment.rgb_camera if embodiment.rgb_camera is not None else embodiment.camera
        self.config = config
        self.map = map
        self.tracker = tracker
        self.follower = follower
        self.planner = planner
        self.selector = selector
        self.verifier = verifier
        self.factor = factor

    def grid(self, traversable: NDArray[np.bool_], keep: NDArray[np.bool_], pose: Pose2D) -> NavGrid:
        """The planning grid over (rows, cols) bool ``traversable`` map cells, ``keep`` cells kept
        open, with the margin cost where the config asks for one."""
        return NavGrid.build(self.map.frame, traversable, self.factor, keep=keep, keep_xy=pose.xy,
                             keep_radius_m=self.embodiment.agent_radius_m, slow=self.slow(),
                             slow_cost=self.config.margin_cost)

    def slow(self) -> NDArray[np.bool_] | None:
        """(rows, cols) bool margin cells that cost ``margin_cost`` (None: no margin)."""
        cfg = self.config
        return self.map.margin(cfg.comfort_m) if cfg.margin_cost > 1.0 and cfg.comfort_m > 0 else None

    def in_sight(self, goal: NDArray[np.float64], xy: NDArray[np.float64],
                 heights: tuple[float, float] | None = None) -> bool:
        """Whether nothing on the map stands between the (RGB) camera at ``xy`` and the (2,) goal point
        (episode frame, metres); True off the map."""
        frame = self.map.frame
        rc = frame.world_to_cell(xy)
        if not frame.contains(rc):
            return True
        return bool(sees_from(frame, self.map.heights, self.rgb_camera.height_m, goal, heights, rc[None, :],
                              self.config.sight_ignore_m)[0])


__all__ = ["Decision", "Shared", "turn_toward"]
