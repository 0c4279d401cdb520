"""The SemNav agent: map -> VLM-scored frontiers -> planner -> local navigation, plus detection.

Modes (:class:`~semnav.datatypes.Mode`, in every :class:`~semnav.datatypes.StepRecord`):

* ``spin``: an initial full turn in place (``embodiment.turns_per_circle`` left turns).
* ``explore``: choose a frontier with the planner (LSP, greedy or nearest) over P_S read from the
  value map and geodesic distances on the agent's own map; walk to its waypoint.
* ``approach``: a confirmed detection of the target gives a goal point; walk until it is within
  ``stop_radius_m`` and in view, re-detected in the current frame.
* ``stop``: STOP was sent (goal reached, or no frontier left and nothing detected).

Parts are chosen by name (``agent.<part>.name=...``), each from its registry with its own config:
``scorer``, ``planner``, ``detector``, ``goal_point``, ``verifier`` and ``controller`` (the tables of
:mod:`semnav.registry`). Step, turn, radius and camera come from
the :class:`~semnav.datatypes.Embodiment` the agent is built with.

One grid per planning step: the frontier planner's distances and the follower's path come from the
same :class:`~semnav.planning.fields.NavGrid` and its distance fields (``grid_cell_m`` cells, the
ANY coarsening rule, traversable = explored free cells bridged ``bridge_cells`` into navigable
unknown cells), so a frontier the planner calls reachable is one the follower can reach.

Robustness: a MOVE_FORWARD that does not move the agent (gps unchanged) is a collision: the cells
in front are marked as obstacles and the path re-planned; goals whose geodesic distance stops
shrinking (:class:`~semnav.navigation.NavStatus` STUCK) are blacklisted (frontiers) or rejected
(goal points); after repeated collisions the agent escapes by turning away. The agent reads only the
observation, except that parts that declare ``needs_labels`` (the ground-truth detector and the
simulator-semantics scorer) make it declare the privileged field ``labels``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.categories import TARGET_CATEGORIES
from semnav.config import Choice
from semnav.datatypes import (
    Action,
    Embodiment,
    FrontierInfo,
    Mode,
    Observation,
    Pose2D,
    Privileged,
    StepRecord,
    wrap_angle,
)
from semnav.errors import NoFrontiers
from semnav.interfaces import AgentBase, Detector, FrontierScorer, GoalPointExtractor, Verifier
from semnav.mapping.episode_map import EpisodeMap, MapConfig
from semnav.mapping.explored import ViewWedge
from semnav.mapping.sight import sees, sees_from
from semnav.navigation.controller import Controller, NavStatus
from semnav.perception.goal_point import GoalTracker, TrackerConfig, in_view, min_view_distance
from semnav.planning.base import FrontierCandidates, Planner
from semnav.planning.fields import NavGrid, frontier_fields, goal_disk
from semnav.planning.selection import FrontierSelector, SelectionConfig, ranking
from semnav.registry import build, choice_field
from semnav.scoring.pending import PendingScores
from semnav.scoring.schedule import ScoringConfig, decide

log = logging.getLogger(__name__)

STOP_RULES = ("confirmed", "distance")


@dataclass(frozen=True)
class SemNavConfig:
    """The SemNav agent and its parts (``--set agent.<key>=...``).

    Attributes:
        scorer: frontier scorer by name + its config (``agent.scorer.name=openai``, ``agent.scorer.model=...``).
        planner: frontier choice: ``lsp`` (SemNav), ``greedy`` (SemNav-Greedy, VLFM) or ``nearest``.
        detector: ``ground_truth`` (simulator) or ``ultralytics`` (YOLO + SAM, extra ``detect``).
        goal_point: goal-point extractor (``closest``).
        controller: local controller (``fmm``).
        verifier: detection verification (:mod:`semnav.perception.verify`): ``none``, ``sim`` (the
            simulator's stand-in for a yes/no VLM question about the crop), ``openai``. Asked when a
            goal is first confirmed and before STOP; the goal is rejected while its place has more
            "no" than "yes" answers.
        verify_bans_after: a place (within the tracker's ``associate_m``) whose "no" answers outnumber
            its "yes" answers by this many is banned for the episode (a persistent false positive is
            not walked back to); a single "no" only rejects the goal (it may come back).
        tracker: goal tracking across frames.
        map: the agent's map.
        use_values: write scores into the value map (False: every frontier has the prior, and the
            scorer is never called).
        scoring: when the scorer is asked and when its answers are fused (``agent.scoring.rule``,
            ``min_gain``, ``budget``, ``delay_steps``, ``background``; :mod:`semnav.scoring.schedule`).
        grid_cell_m: planning cell of the navigation grid, metres (a whole multiple of the map cell).
            0.2 m cells follow paths worse (paired SPL lower on 45 episodes for every SemNav
            variant), see docs/results.md.
        bridge_cells: explored free space is grown by this many map cells into navigable unknown cells
            for planning (views through doorways at an angle leave thin diagonal strips of free space
            that 4-connected fast marching cannot follow).
        comfort_m: the band of navigable cells within this many metres of a non-navigable one is the
            map's margin, where paths cost ``margin_cost`` metres per metre: paths keep this much
            clearance beyond the robot's radius where they can (fewer scrapes along walls, doors
            taken through the middle).
        margin_cost: metres of planning cost per metre through the margin; >= 1 (1, the default: no
            margin). 2.0 cut collisions by 60% on 45 procedural episodes but made paths 17% longer
            (SPL 0.707 against 0.749): on for a robot that must not scrape, off for benchmarks.
        sight_ignore_m: line-of-sight tests to a goal point (:mod:`semnav.mapping.sight`) ignore the
            map's height columns this close to it (the surface the point lies on), metres.
        last_looks: before a STOP for want of frontiers, turn once around in place to look again
            (once per spot, at most this many times an episode; 0: stop at once).
        frontier_failures: a frontier whose way failed this many times (the follower stuck, or an
            escape after collisions) is blacklisted; before that it is set aside like an unreachable one.
        mark_collisions: after a collision, also mark obstacle points in front on the map (a 0.24 m
            wide row at radius + 0.1 m; they shut a doorway barely wider than the robot). Off: the
            follower only remembers the failed move (``PathFollower.note_collision``).
        initial_spin: start with a full turn in place.
        selection: how the planner's decision becomes the pursued frontier: the planner's own
            hysteresis (ours) or VLFM's value stickiness + acyclic enforcer
            (:mod:`semnav.planning.selection`; VLFM and the authors' code).
        stop_rule: ``"confirmed"`` (ours): STOP within ``stop_radius_m`` of the goal point only with the
            goal in view, re-detected in this frame and in most of the last close views;
            ``"distance"`` (the paper, VLFM, the authors): STOP as soon as the goal point is within
            ``stop_radius_m``.
        stop_radius_m: STOP when the goal point is this close (VLFM's point-nav stop: 0.9 m).
        plan_every: re-run the planner at least every this many steps while exploring.
        waypoint_tolerance_m: a frontier waypoint counts as reached within this distance.
        approach_open_radius_m: around a goal point, unknown cells may be crossed within this radius.
        escape_after_collisions: consecutive collisions that trigger an escape turn.
        score_every: only every k-th frame may be scored (1: any; with ``scoring.rule=every``, every
            k-th frame is, and 1 is the paper's every frame).
        unreachable_retry_steps: a frontier unreachable on the current map is set aside this many steps.
    """

    scorer: Choice = choice_field("scorer", "sim")
    planner: Choice = choice_field("planner", "lsp")
    detector: Choice = choice_field("detector", "ground_truth")
    goal_point: Choice = choice_field("goal_point", "closest")
    controller: Choice = choice_field("controller", "fmm")
    verifier: Choice = choice_field("verifier", "none")
    verify_bans_after: int = 2
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    map: MapConfig = field(default_factory=MapConfig)
    use_values: bool = True
    scoring: ScoringConfig = field(default_factory=ScoringConfig)
    grid_cell_m: float = 0.1
    bridge_cells: int = 2
    comfort_m: float = 0.1
    margin_cost: float = 1.0
    sight_ignore_m: float = 0.1
    last_looks: int = 2
    frontier_failures: int = 2
    mark_collisions: bool = False
    initial_spin: bool = True
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    stop_rule: str = "confirmed"
    stop_radius_m: float = 0.9
    plan_every: int = 4
    waypoint_tolerance_m: float = 0.4
    approach_open_radius_m: float = 2.0
    escape_after_collisions: int = 3
    score_every: int = 1
    unreachable_retry_steps: int = 25

    def __post_init__(self) -> None:
        if not (self.stop_radius_m > 0 and self.grid_cell_m > 0 and self.waypoint_tolerance_m > 0):
            raise ValueError("stop_radius_m, grid_cell_m and waypoint_tolerance_m must be > 0 metres")
        if self.verify_bans_after < 1:
            raise ValueError(f"verify_bans_after must be >= 1, got {self.verify_bans_after}")
        if self.plan_every < 1 or self.score_every < 1 or self.escape_after_collisions < 1:
            raise ValueError("plan_every, score_every and escape_after_collisions must be >= 1")
        if self.last_looks < 0 or self.frontier_failures < 1:
            raise ValueError(f"need last_looks >= 0 and frontier_failures >= 1, got {self.last_looks}, {self.frontier_failures}")
        if self.bridge_cells < 0 or self.unreachable_retry_steps < 0 or self.approach_open_radius_m < 0:
            raise ValueError("bridge_cells, unreachable_retry_steps and approach_open_radius_m must be >= 0")
        if self.stop_rule not in STOP_RULES:
            raise ValueError(f"stop_rule must be one of {STOP_RULES}, got {self.stop_rule!r}")
        if not (self.margin_cost >= 1.0 and self.comfort_m >= 0):
            raise ValueError(f"need margin_cost >= 1 and comfort_m >= 0, got {self.margin_cost}, {self.comfort_m}")


class SemNavAgent(AgentBase):
    """The SemNav agent (see module docstring).

    Args:
        embodiment: the robot (camera, step, turn, radius), from the environment.
        config: agent settings.
        scorer, detector, planner: ready parts to use instead of building them from ``config``.
        name: agent name for records.
    """

    config_cls: ClassVar[type[SemNavConfig]] = SemNavConfig

    @classmethod
    def from_config(cls, config: SemNavConfig, embodiment: Embodiment, name: str = "semnav") -> SemNavAgent:
        """The registry's constructor (:func:`semnav.registry.build`): the agent of ``config`` for ``embodiment``."""
        return cls(embodiment, config, name=name)

    def __init__(self, embodiment: Embodiment, config: SemNavConfig | None = None, scorer: FrontierScorer | None = None,
                 detector: Detector | None = None, planner: Planner | None = None, name: str = "semnav") -> None:
        if not isinstance(embodiment, Embodiment):
            raise TypeError(f"SemNavAgent needs an Embodiment (env.embodiment), got {type(embodiment).__name__}")
        cfg = config if config is not None else SemNavConfig()
        self.embodiment = embodiment
        self.camera = embodiment.camera
        self.config = cfg
        self.name = name
        self.scorer: FrontierScorer = scorer if scorer is not None else build("scorer", cfg.scorer)
        self.detector: Detector = (detector if detector is not None
                                   else build("detector", cfg.detector))
        self.planner: Planner = planner if planner is not None else build("planner", cfg.planner)
        self.goal_points: GoalPointExtractor = build("goal_point", cfg.goal_point)
        self.verifier: Verifier = build("verifier", cfg.verifier)
        self.follower: Controller = build("controller", cfg.controller, embodiment)
        self.map = EpisodeMap(self.camera, cfg.map, agent_radius_m=embodiment.agent_radius_m)
        self.tracker = GoalTracker(cfg.tracker)
        self.selector = FrontierSelector(cfg.selection)
        sc = cfg.scoring
        self.background_scoring = sc.background == "on" or (sc.background == "auto" and
                                                            self.scorer.remote)
        self.pending: PendingScores[ViewWedge] = PendingScores(
            self.scorer, sc.delay_steps, self.background_scoring, exact=sc.deliver == "exact",
            max_workers=sc.max_in_flight)
        needs = any(p.needs_labels for p in (self.scorer, self.detector, self.verifier))
        self.privileged = frozenset({"labels"}) if needs else frozenset()
        factor = cfg.grid_cell_m / cfg.map.resolution_m
        if abs(factor - round(factor)) > 1e-6 or round(factor) < 1:
            raise ValueError(f"grid_cell_m ({cfg.grid_cell_m}) must be a whole multiple of map.resolution_m "
                             f"({cfg.map.resolution_m})")
        self._factor = int(round(factor))
        self.target = TARGET_CATEGORIES[0]
        self.reset(self.target)

    # ------------------------------------------------------------------ contract
    def reset(self, target: str) -> None:
        """Forget the episode; look for ``target`` next.

        ``target`` is a category name: one of the six ObjectNav targets, or any other (MP3D's 21
        categories, a robot's own): the scorer is asked about it by its natural name and the detector
        finds it if it knows the name.
        """
        if not isinstance(target, str) or not target.strip():
            raise ValueError(f"target must be a category name, got {target!r}")
        if target not in TARGET_CATEGORIES:
            log.info("target %r is not one of the six ObjectNav targets %s", target, TARGET_CATEGORIES)
        self.target = target
        self.map.reset()
        self.follower.start_episode()
        self.tracker.reset()
        self.detector.reset()
        self._steps = 0
        self.pending.clear()
        self._asked_at: Pose2D | None = None
        self._spin_left = self.embodiment.turns_per_circle if self.config.initial_spin else 0
        self._looked_from: list[NDArray[np.float64]] = []
        self._spin_reason = "initial spin"
        self._last_action: Action | None = None
        self._last_pose: Pose2D | None = None
        self._collision_streak = 0
        self._escape: list[Action] = []
        self._target_id: int | None = None
        self._since_plan = 0
        self._blacklist_ids: set[int] = set()
        self._blacklist_pts: list[NDArray[np.float64]] = []
        self._deferred: dict[int, int] = {}  # frontier id -> step until which it is not considered
        self._failures: dict[int, int] = {}  # frontier id -> failed attempts (stuck, escapes)
        self._redetect = 0  # re-detect turns at the approach's end
        self._verified: set[int] = set()  # tracker goal ids the verifier said yes (or nothing) about
        self._no_votes: list[tuple[NDArray[np.float64], int]] = []  # place, "no" minus "yes" answers about it
        self._frame_dets: list[tuple[NDArray[np.float64], Any]] = []  # this frame's (goal point, detection)
        self._frame: tuple[NDArray[np.uint8], Any] | None = None  # this frame's rgb and labels
        self._saw_target_step: int | None = None
        self._collisions = 0
        self._mode = Mode.SPIN
        self._stats = {"plans": 0, "defers": 0, "blacklists": 0, "score_calls": 0, "scores_late": 0,
                       "verify_calls": 0, "verify_rejects": 0, "verify_bans": 0}
        if self.config.selection.rule == "vlfm":
            self._stats["cyclic_skips"] = 0
        self.selector.reset()

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        """One step: update the map, detect, decide. See the module docstring."""
        obs = observation if isinstance(observation, Observation) else Observation.from_dict(observation)
        pose = obs.pose
        labels = privileged.labels if privileged is not None else None
        self._check_collision(pose)
        self.map.update(obs)
        score = self._score(obs, labels)
        depth_m = self.camera.denormalize_depth(obs.depth[..., 0])
        self.follower.observe(depth_m, pose)  # a learned controller (pointnav) acts on the depth image too
        seen = self._detect(obs, depth_m, pose, labels)
        action, hint = self._decide(pose, seen)
        self._steps += 1
        self._last_action = action
        self._last_pose = pose
        return action, self._record(score, hint)

    def close(self, wait: bool = False) -> None:
        """Stop background scoring (calls not started are cancelled; ``wait``: until the running ones
        end); the agent can still be reset."""
        self.pending.close(wait)

    def seed(self, seed: int) -> None:
        """Nothing to seed: the parts draw from their own configured seeds."""

    def usage(self) -> Mapping[str, int] | None:
        """The frontier scorer's cumulative usage counters (None: a scorer that keeps none)."""
        u = self.scorer.usage()
        return None if u is None else u.as_dict()

    def episode_facts(self) -> dict[str, Any]:
        """``confusions_reported`` by the detector (when any) and the scorer's ``vlm_model`` (when named)."""
        facts: dict[str, Any] = {}
        confused = self.detector.reported_confusions
        if confused:
            facts["confusions_reported"] = sorted(int(i) for i in confused)
        model = self.scorer.vlm_model
        if model is not None:
            facts["vlm_model"] = model
        return facts

    def _score(self, obs: Observation, labels: Any) -> float | None:
        """Ask the scorer about this frame if the rule says so; fuse every answer due now into the
        view it is about. Returns the last answer fused (None: none)."""
        cfg = self.config
        if not cfg.use_values:
            return None
        view = self.map.last_view
        assert view is not None
        sc = cfg.scoring
        vm = self.map.value_map
        moved = math.inf if self._asked_at is None else self._asked_at.distance_to(view.pose)
        d = decide(sc, self._steps, cfg.score_every, self._stats["score_calls"], len(self.pending),
                   self.tracker.confirmed, self.background_scoring, lambda: vm.gain(view, sc.closer), moved)
        if d.ask:
            self._asked_at = view.pose
            if sc.rule == "new_view":
                vm.request(view)
            self._stats["score_calls"] += 1
            self.pending.submit(self._steps, obs.rgb, self.target, labels, view)
        score = None
        for ans in self.pending.due(self._steps):
            self.map.fuse_score(ans.payload, ans.score)
            score = ans.score
            if ans.step != self._steps:
                self._stats["scores_late"] += 1
        return score

    @property
    def planning_stats(self) -> dict[str, int]:
        """Counts this episode: ``plans`` (planner runs), ``defers`` and ``blacklists`` of frontiers."""
        return dict(self._stats)

    # ------------------------------------------------------------------ pieces
    def _check_collision(self, pose: Pose2D) -> None:
        emb = self.embodiment
        if self._last_action == Action.MOVE_FORWARD and self._last_pose is not None:
            if pose.distance_to(self._last_pose) < 0.2 * emb.forward_step_m:
                self._collisions += 1
                self._collision_streak += 1
                if self.config.mark_collisions:
                    r = emb.agent_radius_m
                    d = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
                    n = np.array([-d[1], d[0]])
                    pts = [pose.xy + d * (r + 0.1) + n * o for o in np.linspace(-0.12, 0.12, 5)]
                    self.map.mark_obstacles(np.array(pts))
                self.follower.note_collision(pose)
                self.follower.invalidate()
                return
        if self._last_action == Action.MOVE_FORWARD:
            self._collision_streak = 0

    def _detect(self, obs: Observation, depth_m: NDArray[np.float32], pose: Pose2D, labels: Any) -> bool:
        """Detect the target, track its goal point (``depth_m``: (H, W) metres), and verify a new goal."""
        dets = self.detector.detect(obs.rgb, self.target, labels)
        pts, hts = [], []
        self._frame_dets = []
        self._frame = (obs.rgb, labels)
        for d in dets:
            p = self.goal_points.extract(d.mask, depth_m, self.camera, pose)
            if p is not None:
                pts.append(p)
                hts.append(self.goal_points.height_range(d.mask, depth_m, self.camera))
                self._frame_dets.append((p, d))
        seen = self.tracker.update(pts, pose, self.camera, hts, occluded=lambda p, h: not self._in_sight(p, pose.xy, h))
        if pts and self._saw_target_step is None:
            self._saw_target_step = self._steps
        goal_id = self.tracker.goal_id
        if seen and goal_id is not None and goal_id not in self._verified and not self._verify():
            return False
        return seen

    def _verify(self) -> bool:
        """Ask the verifier about the active goal's detection in this frame; False: the goal was
        rejected, because the "no" answers about its place now outnumber the "yes" ones (banned once
        they do by ``verify_bans_after``).

        Without a detection of the goal in this frame (nothing to crop) nothing is asked.
        """
        goal, goal_id = self.tracker.point, self.tracker.goal_id
        if goal is None or goal_id is None or not self.verifier.asks or self._frame is None:
            return True
        near = [(float(np.linalg.norm(p - goal)), i) for i, (p, _) in enumerate(self._frame_dets)]
        near = [x for x in near if x[0] <= self.tracker.config.associate_m]
        if not near:
            return True
        det = self._frame_dets[min(near)[1]][1]
        rgb, labels = self._frame
        self._stats["verify_calls"] += 1
        answer = self.verifier.verify(rgb, det.box, self.target, labels)
        if answer is None:
            self._verified.add(goal_id)
            return True
        radius = self.tracker.config.associate_m
        vote = -1 if answer else 1
        for k, (place, n) in enumerate(self._no_votes):
            if float(np.linalg.norm(place - goal)) < radius:
                self._no_votes[k] = (place, n + vote)
                break
        else:
            self._no_votes.append((goal.copy(), vote))
            k = len(self._no_votes) - 1
        if self._no_votes[k][1] <= 0:  # yes, or no after as many yes about the place: kept
            self._verified.add(goal_id)
            return True
        self._stats["verify_rejects"] += 1
        if self._no_votes[k][1] >= self.config.verify_bans_after:
            self._stats["verify_bans"] += 1
            log.debug("goal %s: the verifier said no again; banned", goal)
            self.tracker.ban()
        else:
            log.debug("goal %s: the verifier said no; rejected", goal)
            self.tracker.reject()
        self.follower.reset()
        return False

    def _stop(self, why: str) -> tuple[Action, str] | None:
        """STOP, after the verifier's second look (None: it said no, the goal is gone)."""
        self._verified.discard(self.tracker.goal_id or -1)
        if not self._verify():
            return None
        self._mode = Mode.STOP
        return Action.STOP, why

    def _turn_toward(self, bearing: float) -> Action:
        return Action.TURN_LEFT if bearing >= 0 else Action.TURN_RIGHT

    def _decide(self, pose: Pose2D, seen: bool) -> tuple[Action, str]:
        cfg = self.config
        if self._escape:
            self._mode = Mode.ESCAPE
            return self._escape.pop(0), "escaping after collisions"
        if self._collision_streak >= cfg.escape_after_collisions:
            self._collision_streak = 0
            quarter = max(1, int(round((math.pi / 2) / self.embodiment.turn_rad)))
            self._escape = [Action.TURN_LEFT] * quarter + [Action.MOVE_FORWARD]
            if self._mode == Mode.EXPLORE and self._target_id is not None:
                self._failed(self._target_id)
            self._mode = Mode.ESCAPE
            return self._escape.pop(0), "escape"
        if self.tracker.confirmed:
            act = self._approach(pose, seen)
            if act is not None:
                return act
        if self._spin_left > 0:
            self._spin_left -= 1
            self._mode = Mode.SPIN
            return Action.TURN_LEFT, self._spin_reason
        return self._explore(pose)

    def _grid(self, traversable: NDArray[np.bool_], keep: NDArray[np.bool_], pose: Pose2D) -> NavGrid:
        return NavGrid.build(self.map.frame, traversable, self._factor, keep=keep, keep_xy=pose.xy,
                             keep_radius_m=self.embodiment.agent_radius_m, slow=self._slow(),
                             slow_cost=self.config.margin_cost)

    def _slow(self) -> NDArray[np.bool_] | None:
        cfg = self.config
        return self.map.margin(cfg.comfort_m) if cfg.margin_cost > 1.0 and cfg.comfort_m > 0 else None

    def _approach(self, pose: Pose2D, seen: bool) -> tuple[Action, str] | None:
        cfg = self.config
        goal = self.tracker.point
        assert goal is not None
        self._mode = Mode.APPROACH
        dist = float(np.hypot(goal[0] - pose.x, goal[1] - pose.y))
        bearing = wrap_angle(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.yaw)
        heights = self.tracker.heights
        if dist <= cfg.stop_radius_m and cfg.stop_rule == "distance":  # the paper's and VLFM's stop
            return self._stop("goal within stop radius")
        if dist <= cfg.stop_radius_m:
            if in_view(goal, pose, self.camera, margin=0.0, heights=heights):
                if seen and self.tracker.ready_to_stop():
                    return self._stop("goal within stop radius and in view")
            elif (in_view(goal, pose, self.camera, margin=0.0) and self.tracker.ready_to_stop()
                  and self._in_sight(goal, pose.xy, heights)):
                # in front but above or below the view (a wall-mounted tv from under it): its last
                # close views detected it, and nothing on the map stands between
                return self._stop("goal within stop radius, out of the vertical view")
            if not in_view(goal, pose, self.camera, margin=0.05):
                return (Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT), "turn toward the goal"
        frame = self.map.frame
        nav = self.map.navigable
        key = ("goal", self.tracker.goal_id)
        if self.follower.wants_field(key):
            traversable = self.map.free | (frame.disk_mask(goal, cfg.approach_open_radius_m) & nav)
            options = self._approach_cells(goal, heights, nav)
            grid = self._grid(traversable, frame.disk_mask(goal, cfg.stop_radius_m), pose)
            for cells in options:  # the first the robot can reach; else the last (the follower says unreachable)
                fld = grid.field(grid.coarse_mask(cells))
                if math.isfinite(fld.value(pose.xy)):
                    break
            self.follower.set_field(fld, key)
        action, status = self.follower.step(frame, nav, pose)
        if action is not None:
            return action, f"approach ({dist:.2f} m)"
        if status == NavStatus.REACHED:
            if dist <= cfg.stop_radius_m + 0.3 and not in_view(goal, pose, self.camera, margin=0.05):
                return (Action.TURN_LEFT if bearing > 0 else Action.TURN_RIGHT), "turn toward the goal"
            # close but not stopped at (not re-detected, or just beyond the stop radius): look again by
            # turning, for at most a full turn's worth of steps; then a well-confirmed goal about
            # within the stop radius is stopped at, another rejected
            self._redetect += 1
            if self._redetect <= self.embodiment.turns_per_circle:
                return self._turn_toward(bearing), "re-detect"
            self._redetect = 0
            if dist <= cfg.stop_radius_m + 0.05 and self.tracker.hits >= 2 * self.tracker.config.min_hits:
                return self._stop("goal within stop radius, not re-detected after a full look")
            status = NavStatus.STUCK
        log.debug("goal %s %s: rejected", goal, status.value)
        self.tracker.reject()
        self.follower.reset()
        return None

    def _in_sight(self, goal: NDArray[np.float64], xy: NDArray[np.float64],
                  heights: tuple[float, float] | None = None) -> bool:
        frame = self.map.frame
        rc = frame.world_to_cell(xy)
        if not frame.contains(rc):
            return True
        return bool(sees_from(frame, self.map.heights, self.camera.height_m, goal, heights, rc[None, :],
                              self.config.sight_ignore_m)[0])

    def _approach_cells(self, goal: NDArray[np.float64], heights: tuple[float, float] | None,
                        nav: NDArray[np.bool_]) -> list[NDArray[np.bool_]]:
        """Cell sets ((rows, cols) bool) to approach a goal point from, best first.

        First the navigable cells near enough to stop, far enough that the object's height range is
        inside the vertical view, and with a line of sight to it on the map (the success region's
        rule on the agent's own map, :mod:`semnav.mapping.sight`); then that ring without the sight
        test, the ring out to the stop radius, and the plain disk. The first set the robot can reach
        is approached.
        """
        cfg = self.config
        frame = self.map.frame
        outer = max(cfg.stop_radius_m - 0.2, 0.3)
        inner = min_view_distance(heights, self.camera) if heights is not None else 0.0
        hole = frame.disk_mask(goal, inner) if inner > 0 else np.zeros(frame.shape, dtype=np.bool_)
        out: list[NDArray[np.bool_]] = []
        # the follower reaches a set when its coarse cell touches it: up to a coarse cell's half
        # diagonal (0.07 m at 0.1 m cells) beyond the set, so the wider ring stays a cell inside
        for r_out in (outer, cfg.stop_radius_m - cfg.grid_cell_m):
            ring = frame.disk_mask(goal, r_out) & ~hole & nav
            if ring.any():
                visible = sees(frame, self.map.heights, self.camera.height_m, goal, heights, ring, cfg.sight_ignore_m)
                out += [visible, ring] if visible.any() else [ring]
        disk = frame.disk_mask(goal, outer)
        out.append(disk & nav if (disk & nav).any() else disk)
        return out

    def _defer(self, fid: int) -> None:
        """Set aside a frontier that is unreachable on today's map; the map may open later."""
        self._deferred[fid] = self._steps + self.config.unreachable_retry_steps
        self._stats["defers"] += 1
        if self._target_id == fid:
            self._target_id = None

    def _failed(self, fid: int) -> None:
        """The way to a frontier failed (the follower was stuck, or collisions forced an escape): set
        it aside like an unreachable one, and blacklist it only after ``frontier_failures`` such
        failures (a cluttered doorway often passes on the next try, from another side)."""
        n = self._failures.get(fid, 0) + 1
        self._failures[fid] = n
        if n >= self.config.frontier_failures:
            self._blacklist(fid)
        else:
            self._defer(fid)

    def _blacklist(self, fid: int) -> None:
        """Never again: the frontier was reached without revealing anything, or could not be reached."""
        self._blacklist_ids.add(fid)
        self._stats["blacklists"] += 1
        for f in self.map.frontiers:
            if f.id == fid:
                self._blacklist_pts.append(np.array(f.waypoint))
        if self._target_id == fid:
            self._target_id = None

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
        """One planning step: one grid, one field per frontier; the planner's choice goes to the follower."""
        cfg = self.config
        frame = self.map.frame
        self._stats["plans"] += 1
        keep = np.zeros(frame.shape, dtype=np.bool_)
        for f in frontiers:
            win, m = frame.disk(f.waypoint, cfg.waypoint_tolerance_m)
            if not win.empty:
                keep[win.slices] |= m
        grid = self._grid(self._explore_traversable(), keep, pose)
        goals = [goal_disk(grid, f.waypoint, cfg.waypoint_tolerance_m) for f in frontiers]
        dm, fields = frontier_fields(grid, pose.xy, goals)
        for i in dm.dropped:
            log.debug("frontier %d unreachable on the map, deferred", frontiers[i].id)
            self._defer(frontiers[i].id)
        self._since_plan = 0
        if dm.kept.size == 0:
            self._target_id = None
            return
        ids = np.array([f.id for f in frontiers])
        probs = np.array([self.map.frontier_probability(f) for f in frontiers])
        cands = FrontierCandidates.from_reachable(ids, probs, dm)
        vlfm_rule = cfg.selection.rule == "vlfm"
        try:
            decision = self.planner.choose(cands, None if vlfm_rule else self._target_id)
        except NoFrontiers:
            self._target_id = None
            return
        chosen = decision.frontier_id
        if vlfm_rule:
            wps = np.array([frontiers[int(i)].waypoint for i in dm.kept], dtype=np.float64).reshape(-1, 2)
            straight = np.hypot(wps[:, 0] - pose.x, wps[:, 1] - pose.y)
            sel = self.selector.select(ranking(decision.values, decision.lower_is_better), cands.ids,
                                       cands.probabilities, wps, straight, (pose.x, pose.y))
            chosen = sel.frontier_id
            self._stats["cyclic_skips"] += sel.skipped
        if chosen != self._target_id:
            self.follower.reset()
        self._target_id = chosen
        k = int(np.flatnonzero(ids[dm.kept] == chosen)[0])
        self.follower.set_field(fields[k], ("frontier", chosen))

    def _explore(self, pose: Pose2D) -> tuple[Action, str]:
        cfg = self.config
        self._mode = Mode.EXPLORE
        for _ in range(4):  # a few re-plans if targets turn out unreachable
            frontiers = self._candidates()
            if not frontiers and any(self._deferred.get(f.id, -1) > self._steps for f in self.map.frontiers):
                self._deferred.clear()  # only set-aside frontiers remain: try them again
                frontiers = self._candidates()
            ids = {f.id for f in frontiers}
            if not frontiers:
                return self._give_up(pose, "no frontier left")
            self._since_plan += 1
            key = ("frontier", self._target_id)
            if self._target_id not in ids or self._since_plan >= cfg.plan_every or self.follower.wants_field(key):
                self._plan(pose, frontiers)
                if self._target_id is None:
                    continue
            fid = self._target_id
            assert fid is not None
            action, status = self.follower.step(self.map.frame, self.map.navigable, pose)
            if action is not None:
                return action, f"to frontier {fid}"
            # reached but still a frontier (nothing revealed): never again; unreachable on today's
            # map: set aside for a while; stuck: set aside, and never again after repeated failures
            log.debug("frontier %d: %s", fid, status.value)
            if status == NavStatus.UNREACHABLE:
                self._defer(fid)
            elif status == NavStatus.STUCK:
                self._failed(fid)
            else:
                self._blacklist(fid)
            self.follower.reset()
        return self._give_up(pose, "no reachable frontier")

    def _give_up(self, pose: Pose2D, why: str) -> tuple[Action, str]:
        """STOP for want of frontiers, after one last look around from here.

        A full turn in place first (once per spot, at most ``last_looks`` times an episode): views
        from here may clear a stale obstacle (a collision mark in a doorway) or reveal floor near
        the feet that shuts no way in fact, and so bring frontiers back.
        """
        cfg = self.config
        here = pose.xy
        fresh = all(float(np.linalg.norm(here - p)) > 0.5 for p in self._looked_from)
        if fresh and len(self._looked_from) < cfg.last_looks:
            self._looked_from.append(here.copy())
            self._spin_left = self.embodiment.turns_per_circle - 1
            self._spin_reason = f"{why}: a last look around"
            self._mode = Mode.SPIN
            self._deferred.clear()
            return Action.TURN_LEFT, f"{why}: a last look around"
        self._mode = Mode.STOP
        return Action.STOP, why

    def _explore_traversable(self) -> NDArray[np.bool_]:
        """Free cells, bridged ``bridge_cells`` into navigable unknown cells (see ``SemNavConfig``)."""
        free = self.map.free
        if self.config.bridge_cells == 0:
            return free
        grown = ndimage.binary_dilation(free, iterations=self.config.bridge_cells)
        return np.asarray(grown & self.map.navigable)

    def _record(self, score: float | None, hint: str) -> StepRecord:
        fr = tuple(FrontierInfo(f.id, f.waypoint, self.map.frontier_probability(f), f.id in self._blacklist_ids)
                   for f in self.map.frontiers)
        usage = self.usage()
        extra: dict[str, Any] = dict(self._stats)
        if self._mode == Mode.STOP and not hint.startswith("goal"):
            extra["failure_hint"] = hint
        return StepRecord(
            mode=self._mode,
            reason=hint,
            chosen_frontier=self._target_id,
            frontiers=fr,
            path=tuple((float(p[0]), float(p[1])) for p in self.follower.path),
            goal_point=None if self.tracker.point is None else (float(self.tracker.point[0]), float(self.tracker.point[1])),
            goal_confirmed=self.tracker.confirmed,
            score=score,
            detections=int(self.tracker.hits),
            saw_target_step=self._saw_target_step,
            collisions_detected=self._collisions,
            vlm_usage=usage,
            map=self.map.snapshot(),
            extra=extra,
        )
