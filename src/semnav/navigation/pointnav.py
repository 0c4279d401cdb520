"""``pointnav``: VLFM's learned point-goal policy as a local controller (optional extra ``pointnav``).

VLFM moves its robot with a point-goal policy trained with DD-PPO in habitat: habitat-baselines'
``PointNavResNetPolicy`` (depth-only ResNet-18 with 32 base planes and GroupNorm, a 2-layer LSTM of
512 units, 4 discrete actions), which VLFM loads from its ``data/pointnav_weights.pth`` through
``WrappedPointNavResNetPolicy`` (``vlfm/policy/utils/pointnav_policy.py``).
:mod:`semnav.navigation.pointnav_net` rebuilds that network with the same parameter names
(:func:`~semnav.navigation.pointnav_net.expected_layout`), so that file's state dict loads as it is,
and drives it one step at a time with its recurrent state (:class:`~semnav.navigation.pointnav_net.PointNavPolicy`).

What the policy sees each step (habitat's conventions, as VLFM feeds it):

* **depth**: one (``depth_height``, ``depth_width``) = (224, 224) image (VLFM's
  ``depth_image_shape``), values in [0, 1] over [``min_depth_m``, ``max_depth_m``] = [0.5, 5.0] m
  (habitat's depth sensor normalisation in VLFM's config; nearer than the minimum and invalid
  pixels are 0, farther than the maximum 1), resized from the camera's image with area
  interpolation;
* **goal**: ``(rho, phi)`` of a goal point in the robot frame: rho metres, phi radians
  counter-clockwise from the heading (positive to the left), i.e. habitat's
  ``pointgoal_with_gps_compass`` (habitat returns ``-atan2(right, forward)``) and VLFM's
  ``rho_theta``. The network embeds it as ``(rho, cos(-phi), sin(-phi))``;
* **previous action** and a mask (0 on the first step after a reset: a start token, and the
  LSTM state zeroed).

Its output is one of STOP / MOVE_FORWARD / TURN_LEFT / TURN_RIGHT (habitat's numbering, the same
as :class:`~semnav.datatypes.Action`), taken deterministically (argmax of the logits; the model in
eval mode).

The controller (:class:`PointNavController`) keeps an fmm :class:`~semnav.navigation.controller.PathFollower`
for everything but the choice of action: it takes the agent's distance fields, keeps the path,
reports REACHED / UNREACHABLE / STUCK exactly as the ``fmm`` controller does, and remembers
collisions. While MOVING, the policy is asked for the action toward a *local goal*: the point of
the field's descent path ``local_goal_m`` metres ahead along it (the path's end when the goal is
nearer). The follower's own action is used instead when

* the policy says STOP (STOP is the agent's decision: ``agent.stop_radius_m`` and its stop rule);
* the policy says MOVE_FORWARD into a move the map calls blocked, or one that already collided
  from here (``check_moves``, on by default);
* no depth image of this pose was handed over with :meth:`PointNavController.observe` (the agent
  must call it every step before deciding; a warning says when it does not).

The recurrent state is reset on a new goal (a new ``goal_key``), on :meth:`~PointNavController.reset`
and on :meth:`~PointNavController.start_episode`; the previous action it is fed is the action
actually returned (the follower's, when it stood in).

The policy was trained on HM3D with VLFM's embodiment (0.25 m steps, 30 degree turns, a 79 degree
depth camera at 0.88 m): another embodiment gets a warning, as its actions mean other moves.

``torch`` is imported only when a controller is built (``pip install "semnav[pointnav]"``);
without it building one raises :class:`~semnav.errors.DependencyNotInstalled`. Weights are read
with ``torch.load(..., weights_only=True)`` (tensors only, no code from the file).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import Action, Embodiment, Pose2D, wrap_angle
from semnav.errors import ConfigError
from semnav.mapping.grid import GridFrame
from semnav.navigation.controller import ControllerBase, ControllerConfig, NavStatus, PathFollower
from semnav.navigation.pointnav_net import (
    TRAINED_STEP_M,
    TRAINED_TURN_RAD,
    PointNavPolicy,
    final_spatial,
    import_torch,
)
from semnav.planning.fields import DistanceField

log = logging.getLogger(__name__)

def goal_polar(pose: Pose2D, goal_xy: NDArray[np.float64] | tuple[float, float]) -> tuple[float, float]:
    """``(rho, phi)`` of an episode-frame point in the robot frame (habitat's ``pointgoal_with_gps_compass``).

    Returns:
        rho in metres; phi in radians in [-pi, pi), counter-clockwise from the heading (left positive).

    >>> [round(v, 4) for v in goal_polar(Pose2D(1.0, 1.0, math.pi / 2), (0.0, 1.0))]
    [1.0, 1.5708]
    """
    dx, dy = float(goal_xy[0]) - pose.x, float(goal_xy[1]) - pose.y
    return math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - pose.yaw)


def normalize_depth(depth_m: NDArray[np.floating[Any]], min_depth_m: float, max_depth_m: float,
                    shape: tuple[int, int]) -> NDArray[np.float32]:
    """Metric depth -> the policy's input: (rows, cols) float32 in [0, 1], area-resized.

    Args:
        depth_m: (H, W) z-depth in metres; 0 (or any value <= 0, or NaN) is invalid.
        min_depth_m: depth mapped to 0, metres (nearer and invalid pixels are 0).
        max_depth_m: depth mapped to 1, metres (farther pixels are 1).
        shape: (rows, cols) of the output, pixels.
    """
    d = np.asarray(depth_m, dtype=np.float32)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[..., 0]
    if d.ndim != 2:
        raise ValueError(f"depth must be (H, W) metres, got shape {d.shape}")
    valid = np.isfinite(d) & (d > 0.0)
    x = np.where(valid, (d - min_depth_m) / (max_depth_m - min_depth_m), 0.0)
    x = np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0).astype(np.float32)
    rows, cols = int(shape[0]), int(shape[1])
    if x.shape != (rows, cols):
        x = cv2.resize(x, (cols, rows), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(x, dtype=np.float32)


# --------------------------------------------------------------------------------------------
# Config.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PointNavConfig:
    """Settings of the ``pointnav`` controller (``agent.controller.*``).

    Attributes:
        weights: path of a local policy file, e.g. VLFM's ``data/pointnav_weights.pth``
            (a state dict with :func:`~semnav.navigation.pointnav_net.expected_layout`'s keys; also accepted: a checkpoint dict with
            its ``state_dict``, keys prefixed ``actor_critic.``). Required.
        device: torch device string ("cpu", "cuda", "cuda:1", ...).
        depth_height: policy input rows, pixels (VLFM's ``depth_image_shape``: 224). VLFM's weights
            need a 4 x 4 final feature map: 194 to 257 pixels a side.
        depth_width: policy input columns, pixels (224).
        min_depth_m: depth mapped to 0 in the policy's input, metres (VLFM's habitat sensor: 0.5).
        max_depth_m: depth mapped to 1, metres (5.0).
        local_goal_m: the policy is steered to the point this many metres ahead along the field's
            descent path (the path's end when the goal is nearer), metres.
        check_moves: replace a MOVE_FORWARD the map calls blocked (or that collided from here
            before) by the fmm follower's action.
        follower: the fmm follower that keeps the field, the path and the REACHED / UNREACHABLE /
            STUCK bookkeeping (``agent.controller.follower.replan_every``, ...); its path is kept
            at least ``local_goal_m`` long.
    """

    weights: str | None = None
    device: str = "cpu"
    depth_height: int = 224
    depth_width: int = 224
    min_depth_m: float = 0.5
    max_depth_m: float = 5.0
    local_goal_m: float = 1.5
    check_moves: bool = True
    follower: ControllerConfig = field(default_factory=ControllerConfig)

    def __post_init__(self) -> None:
        if not self.weights:
            raise ConfigError("weights is required: the path of a local point-goal policy file "
                              "(VLFM ships data/pointnav_weights.pth)")
        p = Path(str(self.weights)).expanduser()
        if not p.is_file():
            raise ConfigError(f"weights: {self.weights!r} is not an existing file (a local policy file, e.g. "
                              "VLFM's data/pointnav_weights.pth)")
        if not self.device:
            raise ConfigError("device must be a non-empty torch device string, e.g. 'cpu'")
        for name, v in (("depth_height", self.depth_height), ("depth_width", self.depth_width)):
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ConfigError(f"{name} must be a positive whole number of pixels, got {v}")
        if final_spatial(self.depth_height, self.depth_width) != (4, 4):
            raise ConfigError(f"depth_height and depth_width must be 194 to 257 pixels (the weights' 4 x 4 final "
                              f"feature map), got {self.depth_height}x{self.depth_width}")
        if not 0.0 <= self.min_depth_m < self.max_depth_m:
            raise ConfigError(f"min_depth_m and max_depth_m need 0 <= min < max metres, got "
                              f"{self.min_depth_m}, {self.max_depth_m}")
        if not self.local_goal_m > 0.0:
            raise ConfigError(f"local_goal_m must be > 0 metres, got {self.local_goal_m}")


# --------------------------------------------------------------------------------------------
# The controller.
# --------------------------------------------------------------------------------------------


class PointNavController(ControllerBase):
    """A local controller that asks VLFM's point-goal policy for each action (see module docstring).

    Same interface as :class:`~semnav.navigation.controller.PathFollower` (``wants_field``,
    ``set_field``, ``step``, ``reset``, ``start_episode``, ``invalidate``, ``note_collision``,
    ``path``, ``goal_key``, ``distance_to_goal``), plus :meth:`observe`, which the agent calls
    with each frame's depth before deciding.

    Args:
        config: settings (``weights`` is loaded here unless ``policy`` is given).
        embodiment: the robot.
        policy: a ready :class:`PointNavPolicy` to use instead of loading ``config.weights``.

    Raises:
        DependencyNotInstalled: torch is not installed.
        ConfigError: the weights file does not hold the expected layout.
    """

    config_cls = PointNavConfig

    def __init__(self, config: PointNavConfig, embodiment: Embodiment | None = None,
                 policy: PointNavPolicy | None = None) -> None:
        import_torch()
        self.config = config
        self.embodiment = embodiment if embodiment is not None else Embodiment()
        fcfg = config.follower
        if fcfg.lookahead_m < config.local_goal_m:
            fcfg = dataclasses.replace(fcfg, lookahead_m=config.local_goal_m)
        self.follower = PathFollower(fcfg, self.embodiment)
        self.policy = policy if policy is not None else PointNavPolicy.from_file(
            str(config.weights), config.device, config.depth_height, config.depth_width)
        emb = self.embodiment
        if abs(emb.forward_step_m - TRAINED_STEP_M) > 1e-6 or abs(emb.turn_rad - TRAINED_TURN_RAD) > 1e-6:
            log.warning("the pointnav policy was trained with %.2f m steps and %.0f degree turns; this robot has "
                        "%.2f m and %.0f degrees", TRAINED_STEP_M, math.degrees(TRAINED_TURN_RAD),
                        emb.forward_step_m, emb.turn_deg)
        self._depth: NDArray[np.float32] | None = None
        self._depth_pose: Pose2D | None = None
        self._warned = False
        self.counts = {"policy": 0, "fallback_stop": 0, "fallback_blocked": 0, "fallback_no_depth": 0}
        """Steps this episode: actions from the policy, and the follower's in each fallback case."""

    @classmethod
    def from_config(cls, config: PointNavConfig, embodiment: Embodiment) -> PointNavController:
        """Build from its config and the robot (the registry's constructor; loads the weights)."""
        return cls(config, embodiment)

    # ----------------------------------------------------------- the follower's bookkeeping
    def start_episode(self) -> None:
        """Forget everything: the follower's failed moves, the policy's state, the last depth."""
        self.follower.start_episode()
        self.policy.reset()
        self._depth = None
        self._depth_pose = None
        self._warned = False
        self.counts = dict.fromkeys(self.counts, 0)

    def reset(self) -> None:
        """Forget the goal, the field and the policy's recurrent state (failed moves are kept)."""
        self.follower.reset()
        self.policy.reset()

    def note_collision(self, pose: Pose2D) -> None:
        """A forward move from ``pose`` did not move the robot (see ``PathFollower.note_collision``)."""
        self.follower.note_collision(pose)

    def invalidate(self) -> None:
        """Ask for a fresh field at the next step."""
        self.follower.invalidate()

    def wants_field(self, goal_key: object) -> bool:
        """Whether the agent should hand a fresh field for ``goal_key`` before :meth:`step`."""
        return self.follower.wants_field(goal_key)

    def set_field(self, field: DistanceField, goal_key: object) -> None:
        """Follow ``field`` toward ``goal_key``; a new goal resets the policy's recurrent state."""
        if goal_key != self.follower.goal_key:
            self.policy.reset()
        self.follower.set_field(field, goal_key)

    @property
    def path(self) -> NDArray[np.float64]:
        """(K, 2) episode-frame metres: the follower's path from the agent toward the goal."""
        return self.follower.path

    @property
    def goal_key(self) -> object:
        """The key of the goal being followed (None when none)."""
        return self.follower.goal_key

    def distance_to_goal(self, pose: Pose2D) -> float:
        """Geodesic metres to the goal on the current field (inf if unknown)."""
        return self.follower.distance_to_goal(pose)

    # ----------------------------------------------------------- the policy
    def observe(self, depth_m: NDArray[np.floating[Any]], pose: Pose2D) -> None:
        """This step's depth image, before :meth:`step`.

        Args:
            depth_m: (H, W) (or (H, W, 1)) z-depth in metres of the camera at ``pose``; 0 is invalid
                (what :meth:`~semnav.datatypes.CameraSpec.denormalize_depth` gives).
            pose: agent pose in the episode frame when the image was taken.
        """
        cfg = self.config
        self._depth = normalize_depth(depth_m, cfg.min_depth_m, cfg.max_depth_m, (cfg.depth_height, cfg.depth_width))
        self._depth_pose = pose

    def local_goal(self, pose: Pose2D) -> NDArray[np.float64] | None:
        """The point ``local_goal_m`` metres along the current path (its end if shorter); None without a path."""
        path = self.follower.path
        if len(path) == 0:
            return None
        pts = np.vstack([pose.xy[None, :], path])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        along = np.cumsum(seg)
        k = int(np.searchsorted(along, self.config.local_goal_m))
        return np.asarray(path[min(k, len(path) - 1)], dtype=np.float64)

    def step(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D) -> tuple[Action | None, NavStatus]:
        """One control step: the follower's status, the policy's action toward the local goal.

        Args:
            frame: the map frame ``navigable`` lives on.
            navigable: (rows, cols) bool cells the robot's centre may occupy.
            pose: agent pose, episode frame.

        Returns:
            (action, status): action None when REACHED, UNREACHABLE or STUCK (never STOP).
        """
        fallback, status = self.follower.step(frame, navigable, pose)
        if fallback is None:
            return None, status
        action = self._policy_action(frame, navigable, pose, fallback)
        self.policy.taken(int(action))
        return action, status

    def _policy_action(self, frame: GridFrame, navigable: NDArray[np.bool_], pose: Pose2D,
                       fallback: Action) -> Action:
        goal = self.local_goal(pose)
        if self._depth is None or self._depth_pose is None or not _same_pose(self._depth_pose, pose) or goal is None:
            if not self._warned and goal is not None:
                log.warning("pointnav controller: no depth image for this pose (the agent must call "
                            "controller.observe(depth_m, pose) every step); using the fmm follower's action")
                self._warned = True
            self.counts["fallback_no_depth"] += 1
            return fallback
        rho, phi = goal_polar(pose, goal)
        learned = Action(self.policy.act(self._depth, rho, phi))
        if learned == Action.STOP:
            self.counts["fallback_stop"] += 1
            return fallback
        if (learned == Action.MOVE_FORWARD and self.config.check_moves
                and not self.follower._move_free(frame, navigable, pose)):
            self.counts["fallback_blocked"] += 1
            return fallback
        self.counts["policy"] += 1
        return learned


def _same_pose(a: Pose2D, b: Pose2D) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < 1e-6 and abs(wrap_angle(a.yaw - b.yaw)) < 1e-6
