"""The SemNav agent: map -> VLM-scored frontiers -> planner -> local navigation, plus detection.

Modes, explicit in ``info["mode"]``:

* ``spin``: an initial full turn in place (360 / turn_deg left turns) to map and score around.
* ``explore``: choose a frontier with the planner (LSP, greedy or nearest) over P_S read from the
  value map and geodesic distances on the agent's own map; walk to its waypoint.
* ``approach``: a confirmed detection of the target gives a goal point; walk until it is within
  ``stop_radius_m`` and in view, re-detected in the current frame.
* ``stop``: STOP was sent (goal reached, or no frontier left and nothing detected).

Robustness: a MOVE_FORWARD that does not move the agent (gps unchanged) is a collision: the cells
in front are marked as obstacles and the path re-planned; goals whose geodesic distance stops
shrinking (:class:`~semnav.navigation.NavStatus` STUCK) or that become unreachable are
blacklisted (frontiers) or rejected (goal points); after repeated collisions the agent escapes by
turning away. The agent reads only the observation, except that simulator stand-ins (the
ground-truth detector and the simulator-semantics scorer) receive ``info["labels"]``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from semnav.categories import TARGET_CATEGORIES
from semnav.errors import NoFrontiers
from semnav.interfaces import Detector, FrontierScorer
from semnav.mapping.episode_map import EpisodeMap, MapConfig
from semnav.navigation.controller import ControllerConfig, NavStatus, PathFollower
from semnav.perception.goal_point import GoalPointConfig, GoalTracker, goal_point, in_view
from semnav.perception.oracle import GroundTruthDetector, GroundTruthDetectorConfig
from semnav.planning.base import FrontierCandidates, PlanDecision, Planner
from semnav.planning.geodesic import GeodesicConfig, geodesic_distances
from semnav.planning.greedy import GreedyConfig
from semnav.planning.lsp import LSPConfig
from semnav.planning.nearest import NearestConfig
from semnav.registry import check_name, lookup
from semnav.scoring.constant import ConstantConfig
from semnav.scoring.openai_vlm import OpenAIVLMConfig
from semnav.scoring.sim_semantic import SimSemanticConfig
from semnav.datatypes import Action, CameraSpec, LabelFrames, Observation, Pose2D, wrap_angle

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SemNavConfig:
    """The SemNav agent and its components (``--set agent.<key>=...``).

    Attributes:
        planner: frontier choice: ``"lsp"`` (SemNav), ``"greedy"`` (SemNav-Greedy, VLFM) or ``"nearest"``.
        lsp, greedy, nearest: the planners' own configs.
        scorer: frontier scorer name (see :data:`semnav.scoring.SCORERS`): ``"sim"`` by default.
        sim, openai, constant: the scorers' own configs.
        use_values: write scores into the value map (False: every frontier has the prior).
        detector: ground-truth detector config (simulator).
        map: the agent's map.
        nav: local navigation.
        goal: goal-point extraction and tracking.
        geodesic: frontier distance computation.
        initial_spin: start with a full turn in place.
        stop_radius_m: STOP when the goal point is this close (VLFM's point-nav stop: 0.9 m).
        plan_every: re-run the planner at least every this many steps while exploring.
        waypoint_tolerance_m: a frontier waypoint counts as reached within this distance.
        approach_open_radius_m: around a goal point, unknown cells may be crossed within this radius.
        escape_after_collisions: consecutive collisions that trigger an escape turn.
        score_every: score every k-th frame (1: every frame, as the paper).
        unreachable_retry_steps: a frontier unreachable on the current map is set aside this many steps.
    """

    planner: Literal["lsp", "greedy", "nearest"] = "lsp"
    lsp: LSPConfig = field(default_factory=LSPConfig)
    greedy: GreedyConfig = field(default_factory=GreedyConfig)
    nearest: NearestConfig = field(default_factory=NearestConfig)
    scorer: str = "sim"
    sim: SimSemanticConfig = field(default_factory=SimSemanticConfig)
    openai: OpenAIVLMConfig = field(default_factory=OpenAIVLMConfig)
    constant: ConstantConfig = field(default_factory=ConstantConfig)
    use_values: bool = True
    detector: GroundTruthDetectorConfig = field(default_factory=GroundTruthDetectorConfig)
    map: MapConfig = field(default_factory=MapConfig)
    nav: ControllerConfig = field(default_factory=ControllerConfig)
    goal: GoalPointConfig = field(default_factory=GoalPointConfig)
    geodesic: GeodesicConfig = field(default_factory=GeodesicConfig)
    initial_spin: bool = True
    stop_radius_m: float = 0.9
    plan_every: int = 4
    waypoint_tolerance_m: float = 0.4
    approach_open_radius_m: float = 2.0
    escape_after_collisions: int = 3
    score_every: int = 1
    unreachable_retry_steps: int = 25

    def __post_init__(self) -> None:
        if self.stop_radius_m <= 0 or self.plan_every < 1 or self.score_every < 1:
            raise ValueError("stop_radius_m must be > 0; plan_every and score_every >= 1")


VARIANTS: dict[str, dict[str, Any]] = {
    "semnav": {"planner": "lsp"},
    "semnav-greedy": {"planner": "greedy", "greedy": {"hysteresis": 0.0}},
    "vlfm": {"planner": "greedy", "greedy": {"hysteresis": 0.05}},
    "frontier": {"planner": "nearest", "use_values": False, "scorer": "constant"},
}
"""Named compositions (see the README): overrides applied to :class:`SemNavConfig` defaults.

* ``semnav``: LSP over the value map (the paper's method).
* ``semnav-greedy``: highest P_S on the same value map, no stickiness (the paper's ablation).
* ``vlfm``: VLFM's rule: highest value, kept unless another beats it by 0.05 (its stickiness).
* ``frontier``: nearest frontier, no semantics (classical frontier exploration).
"""


def _make_planner(cfg: SemNavConfig) -> Planner:
    """The planner named by ``cfg.planner``, with its own config section (``cfg.lsp``, ...)."""
    from semnav.planning.registry import PLANNERS

    planner: Planner = lookup(PLANNERS, cfg.planner, "planner")(getattr(cfg, cfg.planner))
    return planner


def _make_scorer(cfg: SemNavConfig) -> FrontierScorer:
    from semnav.scoring.registry import scorer_class

    cls = scorer_class(cfg.scorer)
    section = getattr(cfg, cfg.scorer, None)
    return cls.from_config(section) if section is not None else cls()


def _disk(frame_shape: tuple[int, int], center_rc: NDArray[np.floating], radius_cells: float) -> tuple[slice, slice, NDArray[np.bool_]]:
    r = int(math.ceil(radius_cells))
    r0, c0 = int(math.floor(center_rc[0])) - r, int(math.floor(center_rc[1])) - r
    r1, c1 = r0 + 2 * r + 2, c0 + 2 * r + 2
    rr, cc = np.mgrid[r0:r1, c0:c1]
    m = (rr + 0.5 - center_rc[0]) ** 2 + (cc + 0.5 - center_rc[1]) ** 2 <= radius_cells**2
    # clip to the frame
    h, w = frame_shape
    a0, b0, a1, b1 = max(r0, 0), max(c0, 0), min(r1, h), min(c1, w)
    return slice(a0, a1), slice(b0, b1), m[a0 - r0 : a1 - r0, b0 - c0 : b1 - c0]


class SemNavAgent:
    """The SemNav agent (see module docstring).

    Args:
        camera: the camera the observations come from.
        config: agent settings.
        scorer, detector, planner: components; built from ``config`` when None.
        name: agent name for records.
    """

    def __init__(self, camera: CameraSpec, config: SemNavConfig = SemNavConfig(), scorer: FrontierScorer | None = None,
                 detector: Detector | None = None, planner: Planner | None = None, name: str = "semnav") -> None:
        self.camera = camera
        self.config = config
        self.name = name
        self.scorer = scorer if scorer is not None else _make_scorer(config)
        self.detector = detector if detector is not None else GroundTruthDetector(config.detector)
        self.planner = planner if planner is not None else _make_planner(config)
        self.map = EpisodeMap(camera, config.map)
        self.follower = PathFollower(replace(config.nav))
        self.tracker = GoalTracker(config.goal)
        self.target = TARGET_CATEGORIES[0]
        self.reset(self.target)

    # ------------------------------------------------------------------ contract
    def reset(self, target: str) -> None:
        """Forget the episode; look for ``target`` next."""
        if target not in TARGET_CATEGORIES:
            raise ValueError(f"unknown target {target!r}; expected one of {TARGET_CATEGORIES}")
        self.target = target
        self.map.reset()
        self.follower.reset()
        self.tracker.reset()
        if hasattr(self.detector, "reset"):
            self.detector.reset()
        self._steps = 0
        self._spin_left = int(round(2 * math.pi / math.radians(30.0))) if self.config.initial_spin else 0
        self._last_action: Action | None = None
        self._last_pose: Pose2D | None = None
        self._collision_streak = 0
        self._escape: list[Action] = []
        self._target_id: int | None = None
        self._target_waypoint: NDArray[np.float64] | None = None
        self._since_plan = 0
        self._decision: PlanDecision | None = None
        self._blacklist_ids: set[int] = set()
        self._blacklist_pts: list[NDArray[np.float64]] = []
        self._deferred: dict[int, int] = {}  # frontier id -> step until which it is not considered
        self._saw_target_step: int | None = None
        self._collisions = 0
        self._mode = "spin"

    def act(self, observation: dict[str, Any], info: dict[str, Any] | None = None) -> tuple[Action, dict[str, Any]]:
        """One step: update the map, detect, decide. See the module docstring."""
        obs = Observation.from_dict(observation)
        pose = obs.pose
        labels: LabelFrames | None = (info or {}).get("labels")
        self._check_collision(pose)
        cfg = self.config
        score: float | None = None
        if cfg.use_values and self._steps % cfg.score_every == 0:
            score = float(self.scorer.score(obs.rgb, self.target, labels))
        self.map.update(obs, score)
        seen = self._detect(obs, pose, labels)
        action, hint = self._decide(pose, seen)
        self._steps += 1
        self._last_action = action
        self._last_pose = pose
        return action, self._info(pose, score, hint)

    # ------------------------------------------------------------------ pieces
    def _check_collision(self, pose: Pose2D) -> None:
        if self._last_action == Action.MOVE_FORWARD and self._last_pose is not None:
            if pose.distance_to(self._last_pose) < 0.05:
                self._collisions += 1
                self._collision_streak += 1
                r = self.config.map.obstacles.agent_radius_m
                d = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
                n = np.array([-d[1], d[0]])
                pts = [pose.xy + d * (r + 0.1) + n * o for o in np.linspace(-0.12, 0.12, 5)]
                self.map.mark_obstacles(np.array(pts))
                self.follower.invalidate()
                return
        if self._last_action == Action.MOVE_FORWARD:
            self._collision_streak = 0

    def _detect(self, obs: Observation, pose: Pose2D, labels: LabelFrames | None) -> bool:
        dets = self.detector.detect(obs.rgb, self.target, labels)
        depth_m = self.camera.denormalize_depth(obs.depth[..., 0])
        pts = [p for p in (goal_point(d.mask, depth_m, self.camera, pose, self.config.goal) for d in dets) if p is not None]
        seen = self.tracker.update(pts, pose, self.camera)
        if pts and self._saw_target_step is None:
            self._saw_target_step = self._steps
        return seen

    def _decide(self, pose: Pose2D, seen: bool) -> tuple[Action, str]:
        cfg = self.config
        if self._escape:
            self._mode = "escape"
            return self._escape.pop(0), "escaping after collisions"
        if self._collision_streak >= cfg.escape_after_collisions:
            self._collision_streak = 0
            self._escape = [Action.TURN_LEFT] * 3 + [Action.MOVE_FORWARD]
            if self._mode == "explore" and self._target_id is not None:
                self._blacklist(self._target_id)
            self._mode = "escape"
            return self._escape.pop(0), "escape"
        if self.tracker.confirmed:
            act = self._approach(pose, seen)
            if act is not None:
                return act
        if self._spin_left > 0:
            self._spin_left -= 1
            self._mode = "spin"
            return Action.TURN_LEFT, "initial spin"
        return self._explore(pose)

    def _approach(self, pose: Pose2D, seen: bool) -> tuple[Action, str] | None:
        cfg = self.config
        goal = self.tracker.point
        assert goal is not None
        self._mode = "approach"
        dist = float(np.hypot(goal[0] - pose.x, goal[1] - pose.y))
        if dist <= cfg.stop_radius_m:
            if seen and self.tracker.ready_to_stop() and in_view(goal, pose, self.camera, margin=0.0):
                self._mode = "stop"
                return Action.STOP, "goal within stop radius and in view"
            bearing = wrap_angle(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.yaw)
            if not in_view(goal, pose, self.camera, margin=0.05):
                return (Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT), "turn toward the goal"
        frame = self.map.frame
        res = frame.res
        center = frame.world_to_grid(goal)
        nav = self.map.navigable
        traversable = self.map.free.copy()
        rs, cs, m = _disk(frame.shape, center, cfg.approach_open_radius_m / res)
        traversable[rs, cs] |= m & nav[rs, cs]
        goal_cells = np.zeros(frame.shape, dtype=bool)
        rs, cs, m = _disk(frame.shape, center, max(cfg.stop_radius_m - 0.2, 0.3) / res)
        goal_cells[rs, cs] = m & nav[rs, cs]
        if not goal_cells.any():
            goal_cells[rs, cs] = m
        key = ("goal", self.tracker.goal_id)
        action, status = self.follower.step(frame, traversable, nav, goal_cells, pose, key)
        if action is not None:
            return action, f"approach ({dist:.2f} m)"
        if status == NavStatus.REACHED:
            bearing = wrap_angle(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.yaw)
            if dist <= cfg.stop_radius_m + 0.3 and not in_view(goal, pose, self.camera, margin=0.05):
                return (Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT), "turn toward the goal"
            # close but not re-detected: look again by turning; the tracker sheds it after misses
            return (Action.TURN_LEFT if bearing >= 0 else Action.TURN_RIGHT), "re-detect"
        log.debug("goal %s %s: rejected", goal, status.value)
        self.tracker.reject()
        self.follower.reset()
        return None

    def _defer(self, fid: int) -> None:
        """Set aside a frontier that is unreachable on today's map; the map may open later."""
        self._deferred[fid] = self._steps + self.config.unreachable_retry_steps
        if self._target_id == fid:
            self._target_id = None
            self._decision = None

    def _blacklist(self, fid: int) -> None:
        """Never again: the frontier was reached without revealing anything, or could not be reached."""
        self._blacklist_ids.add(fid)
        for f in self.map.frontiers:
            if f.id == fid:
                self._blacklist_pts.append(np.array(f.waypoint))
        if self._target_id == fid:
            self._target_id = None
            self._decision = None

    def _candidates(self) -> list[Any]:
        out = []
        for f in self.map.frontiers:
            if f.id in self._blacklist_ids or self._deferred.get(f.id, -1) > self._steps:
                continue
            wp = np.array(f.waypoint)
            if any(np.linalg.norm(wp - p) < 0.5 for p in self._blacklist_pts):
                continue
            out.append(f)
        return out

    def _plan(self, pose: Pose2D, frontiers: list[Any]) -> None:
        frame = self.map.frame
        wps = frame.world_to_cell(np.array([f.waypoint for f in frontiers]))
        robot = frame.world_to_cell(pose.xy)
        dm = geodesic_distances(self.map.free, frame.res, robot, wps, self.config.geodesic)
        for i in dm.dropped:
            log.debug("frontier %d unreachable on the map, deferred", frontiers[i].id)
            self._defer(frontiers[i].id)
        if dm.kept.size == 0:
            self._decision = None
            self._target_id = None
            return
        ids = np.array([f.id for f in frontiers])
        probs = np.array([self.map.frontier_probability(f) for f in frontiers])
        cands = FrontierCandidates.from_reachable(ids, probs, dm)
        try:
            decision = self.planner.choose(cands, self._target_id)
        except NoFrontiers:
            self._decision = None
            self._target_id = None
            return
        if decision.frontier_id != self._target_id:
            self.follower.reset()
        self._decision = decision
        self._target_id = decision.frontier_id
        self._since_plan = 0

    def _explore(self, pose: Pose2D) -> tuple[Action, str]:
        cfg = self.config
        self._mode = "explore"
        for _ in range(4):  # a few re-plans if targets turn out unreachable
            frontiers = self._candidates()
            if not frontiers and any(self._deferred.get(f.id, -1) > self._steps for f in self.map.frontiers):
                self._deferred.clear()  # only set-aside frontiers remain: try them again
                frontiers = self._candidates()
            ids = {f.id for f in frontiers}
            if not frontiers:
                self._mode = "stop"
                return Action.STOP, "no frontier left"
            self._since_plan += 1
            if self._target_id not in ids or self._since_plan >= cfg.plan_every:
                self._plan(pose, frontiers)
                if self._target_id is None:
                    continue
            f = next(fr for fr in frontiers if fr.id == self._target_id)
            frame = self.map.frame
            goal_cells = np.zeros(frame.shape, dtype=bool)
            rs, cs, m = _disk(frame.shape, frame.world_to_grid(np.array(f.waypoint)), cfg.waypoint_tolerance_m / frame.res)
            goal_cells[rs, cs] = m
            action, status = self.follower.step(frame, self._explore_traversable(), self.map.navigable, goal_cells,
                                                pose, ("frontier", f.id))
            self._target_waypoint = np.array(f.waypoint)
            if action is not None:
                return action, f"to frontier {f.id}"
            # reached but still a frontier (nothing revealed) or stuck: never again; unreachable on
            # today's map: set aside for a while
            log.debug("frontier %d at %s: %s", f.id, np.round(f.waypoint, 2), status.value)
            if status == NavStatus.UNREACHABLE:
                self._defer(f.id)
            else:
                self._blacklist(f.id)
            self.follower.reset()
        self._mode = "stop"
        return Action.STOP, "no reachable frontier"

    def _explore_traversable(self) -> NDArray[np.bool_]:
        """Free cells, grown by two cells into unknown navigable space.

        Views through doorways at an angle leave thin diagonal strips of free space that fast
        marching (4-connected) cannot follow; the margin reconnects them without trusting much of
        the unknown.
        """
        from scipy import ndimage

        grown = ndimage.binary_dilation(self.map.free, iterations=2)
        return grown & self.map.navigable

    def _info(self, pose: Pose2D, score: float | None, hint: str) -> dict[str, Any]:
        fr = []
        for f in self.map.frontiers:
            fr.append({"id": f.id, "waypoint": f.waypoint, "p": self.map.frontier_probability(f),
                       "blacklisted": f.id in self._blacklist_ids})
        return {
            "mode": self._mode,
            "reason": hint,
            "frontiers": fr,
            "chosen_frontier": self._target_id,
            "path": [tuple(p) for p in self.follower.path],
            "goal_point": None if self.tracker.point is None else tuple(self.tracker.point),
            "goal_confirmed": self.tracker.confirmed,
            "map": self.map,
            "score": score,
            "detections": int(self.tracker.hits),
            "saw_target_step": self._saw_target_step,
            "collisions_detected": self._collisions,
            "vlm_usage": self.scorer.usage().as_dict() if hasattr(self.scorer, "usage") else None,
        }


def make_variant(name: str, camera: CameraSpec, overrides: dict[str, Any] | None = None) -> SemNavAgent:
    """Build a named variant (see :data:`VARIANTS`) with extra ``overrides`` on top."""
    from semnav.config import from_mapping, merge

    check_name(VARIANTS, name, "agent variant")
    cfg = from_mapping(SemNavConfig, merge(VARIANTS[name], overrides or {}), "agent")
    return SemNavAgent(camera, cfg, name=name)


def make_semnav(camera: CameraSpec, overrides: dict[str, Any] | None = None) -> SemNavAgent:
    """SemNav: LSP over the value map."""
    return make_variant("semnav", camera, overrides)


def make_semnav_greedy(camera: CameraSpec, overrides: dict[str, Any] | None = None) -> SemNavAgent:
    """SemNav-Greedy: highest P_S on the same value map."""
    return make_variant("semnav-greedy", camera, overrides)


def make_vlfm(camera: CameraSpec, overrides: dict[str, Any] | None = None) -> SemNavAgent:
    """VLFM's rule: greedy on value with its stickiness."""
    return make_variant("vlfm", camera, overrides)


def make_frontier(camera: CameraSpec, overrides: dict[str, Any] | None = None) -> SemNavAgent:
    """Classical nearest-frontier exploration, no semantics."""
    return make_variant("frontier", camera, overrides)
