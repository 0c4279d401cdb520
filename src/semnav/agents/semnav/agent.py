"""The SemNav agent's loop: sense (collisions, map, scores, detections), then one behaviour decides.

Each step of :meth:`SemNavAgent.act`, in this order: the late-frame check (a frame that repeats the last
one while the pose moved is left out of what follows, ``skip_stale_frames``), the pose correction
(``localization=scan_match``), the collision check of the last move
(:class:`~.behaviours.escape.Escape`), the map update, the scorer's schedule and the fusion of the
answers due, the controller's look at the depth image, detection and goal tracking (with the
verifier's look at a new goal), then the first behaviour that acts: escape, approach (a confirmed
goal), spin, explore. All per-episode state is one :class:`~.state.EpisodeState`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from semnav.agents.semnav.behaviours.approach import Approach
from semnav.agents.semnav.behaviours.escape import Escape
from semnav.agents.semnav.behaviours.explore import Explore
from semnav.agents.semnav.behaviours.spin import Spin
from semnav.agents.semnav.behaviours.verify import Verify
from semnav.agents.semnav.config import SemNavConfig
from semnav.agents.semnav.shared import Decision, Shared
from semnav.agents.semnav.state import Counters, EpisodeState
from semnav.categories import TARGET_CATEGORIES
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
from semnav.interfaces import AgentBase, Detector, FrontierScorer, GoalPointExtractor, Planner, Verifier
from semnav.mapping.episode_map import EpisodeMap
from semnav.mapping.explored import ViewWedge
from semnav.mapping.localization import ScanMatcher
from semnav.mapping.obstacle import obstacle_points
from semnav.mapping.projection import DepthProjector
from semnav.mapping.registration import register_depth
from semnav.navigation.controller import Controller
from semnav.perception.goal_point import GoalTracker
from semnav.planning.selection import FrontierSelector
from semnav.registry import build
from semnav.scoring.pending import PendingScores
from semnav.scoring.schedule import decide

log = logging.getLogger(__name__)


class SemNavAgent(AgentBase):
    """The SemNav agent (see :mod:`semnav.agents.semnav`).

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
        self.rgb_camera = embodiment.rgb_camera if embodiment.rgb_camera is not None else embodiment.camera
        self.config = cfg
        self.name = name
        self.scorer: FrontierScorer = scorer if scorer is not None else build("scorer", cfg.scorer)
        self.detector: Detector = detector if detector is not None else build("detector", cfg.detector)
        self.planner: Planner = planner if planner is not None else build("planner", cfg.planner)
        self.goal_points: GoalPointExtractor = build("goal_point", cfg.goal_point)
        self.verifier: Verifier = build("verifier", cfg.verifier)
        follower: Controller = build("controller", cfg.controller, embodiment)
        self.map = EpisodeMap(self.camera, cfg.map, agent_radius_m=embodiment.agent_radius_m)
        self.localizer = ScanMatcher(cfg.scan_match) if cfg.localization == "scan_match" else None
        self._scan_projector = DepthProjector(self.camera, cfg.map.depth_stride) if self.localizer else None
        self.tracker = GoalTracker(cfg.tracker)
        self.selector = FrontierSelector(cfg.selection)
        sc = cfg.scoring
        self.background_scoring = sc.background == "on" or (sc.background == "auto" and self.scorer.remote)
        self.pending: PendingScores[ViewWedge] = PendingScores(
            self.scorer, sc.delay_steps, self.background_scoring, exact=sc.deliver == "exact",
            max_workers=sc.max_in_flight)
        needs = any(p.needs_labels for p in (self.scorer, self.detector, self.verifier))
        self.privileged = frozenset({"labels"}) if needs else frozenset()
        factor = cfg.grid_cell_m / cfg.map.resolution_m
        if abs(factor - round(factor)) > 1e-6 or round(factor) < 1:
            raise ValueError(f"grid_cell_m ({cfg.grid_cell_m}) must be a whole multiple of map.resolution_m "
                             f"({cfg.map.resolution_m})")
        self.shared = Shared(embodiment, cfg, self.map, self.tracker, follower, self.planner, self.selector,
                             self.verifier, int(round(factor)))
        self.spin = Spin(self.shared)
        self.explore = Explore(self.shared, self.spin)
        self.escape = Escape(self.shared, self.explore)
        self.verify = Verify(self.shared)
        self.approach = Approach(self.shared, self.verify)
        self.reset(TARGET_CATEGORIES[0])

    @property
    def follower(self) -> Controller:
        """The local controller (settable: a stand-in controller for tests)."""
        return self.shared.follower

    @follower.setter
    def follower(self, controller: Controller) -> None:
        self.shared.follower = controller

    @property
    def target(self) -> str:
        """The category looked for this episode."""
        return self.episode.target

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
        self.map.reset()
        if self.localizer is not None:
            self.localizer.reset()
        self._loc_cpu_s = 0.0
        self._last_frame: tuple[NDArray[np.float32], Pose2D] | None = None
        self.follower.start_episode()
        self.tracker.reset()
        self.detector.reset()
        self.pending.clear()
        counters = Counters(cyclic_skips=0 if self.config.selection.rule == "vlfm" else None)
        self.episode = EpisodeState(target, counters, self.spin.new_state(), self.escape.new_state(),
                                    self.explore.new_state(), self.approach.new_state(), self.verify.new_state())
        self.selector.reset()

    def act(self, observation: Observation, privileged: Privileged | None = None) -> tuple[Action, StepRecord]:
        """One step: sense, then decide (see the module docstring)."""
        ep = self.episode
        obs = observation if isinstance(observation, Observation) else Observation.from_dict(observation)
        stale = self._stale(obs)
        if stale:
            ep.counters.stale_frames += 1
        if self.localizer is not None:
            t0 = time.thread_time()
            obs = self._localize(obs)
            self._loc_cpu_s += time.thread_time() - t0
        pose = obs.pose
        labels = privileged.labels if privileged is not None else None
        self.escape.check_collision(ep.escape, pose, ep.last_action, ep.last_pose)
        if stale:  # the image of an earlier pose: nothing of it is placed at this one
            score, seen = None, False
            ep.frame_detections, ep.verify.frame_dets = (), []
        else:
            self.map.update(obs)
            score = self._score(ep, obs, labels)
            depth_m = self.camera.denormalize_depth(obs.depth[..., 0])
            self.follower.observe(depth_m, pose)  # a learned controller (pointnav) acts on the depth image too
            seen = self._detect(ep, obs, depth_m, pose, labels)
        d = self._decide(ep, pose, seen)
        ep.mode = d.mode
        ep.steps += 1
        ep.last_action = d.action
        ep.last_pose = pose
        return d.action, self._record(ep, score, d.reason)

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
        """``confusions_reported`` by the detector (when any), the scorer's ``vlm_model`` (when named) and,
        when scores are fused, ``scoring_min_answered`` (``agent.scoring.min_answered``: the summary's
        share of answered frames below which it warns); ``target_undetectable`` when the detector has
        no class for the target (the robot interface warns); with ``localization=scan_match``,
        ``localization``: the scan matcher's tries and matches and its CPU (thread) milliseconds per step."""
        facts: dict[str, Any] = {}
        if self.config.use_values:
            facts["scoring_min_answered"] = float(self.config.scoring.min_answered)
        confused = self.detector.reported_confusions
        if confused:
            facts["confusions_reported"] = sorted(int(i) for i in confused)
        model = self.scorer.vlm_model
        if model is not None:
            facts["vlm_model"] = model
        if not self.detector.knows(self.episode.target):
            facts["target_undetectable"] = True
        if self.localizer is not None:
            facts["localization"] = {"tries": self.localizer.tries, "matches": self.localizer.matches,
                                     "cpu_ms_per_step": round(1000.0 * self._loc_cpu_s / max(1, self.episode.steps), 3)}
        return facts

    @property
    def planning_stats(self) -> dict[str, int]:
        """This episode's :class:`~.state.Counters` as a dict."""
        return self.episode.counters.as_dict()

    # ------------------------------------------------------------------ sensing
    def _stale(self, obs: Observation) -> bool:
        """True for a late frame (``skip_stale_frames``): its depth image equals the last step's, bit for
        bit and with some reading in it, while the odometry moved (more than 1 mm or 0.001 rad).

        A camera that delivers its last frame again (a driver's dropped update) gives an image of the
        earlier pose with the current pose; mapped there it draws the last view shifted by the step (a
        wall 4 m away moves 2 m sideways after a 30 degree turn), and its detections land at the wrong
        place. Without noise two steps never share a depth image with a moved pose (a blocked move,
        whose image is the same, does not move the pose), so the rule never fires there."""
        last, self._last_frame = self._last_frame, (obs.depth, obs.pose)
        if not self.config.skip_stale_frames or last is None:
            return False
        depth, pose = last
        moved = pose.distance_to(obs.pose) > 1e-3 or abs(wrap_angle(pose.yaw - obs.pose.yaw)) > 1e-3
        return moved and depth.shape == obs.depth.shape and bool(obs.depth.any()) and np.array_equal(depth, obs.depth)

    def _localize(self, obs: Observation) -> Observation:
        """The observation with its GPS and compass corrected by the scan matcher (``localization=scan_match``)."""
        assert self.localizer is not None and self._scan_projector is not None
        projected = self._scan_projector.project(obs.depth, Pose2D(0.0, 0.0, 0.0))
        band = obstacle_points(projected, self.config.map.obstacles)
        points = np.stack([projected.x[band], projected.y[band]], axis=-1).astype(np.float64)
        pose = self.localizer.correct(obs.pose, points, self.map.obstacles, self.map.frame, obs.depth)
        return dataclasses.replace(obs, gps=np.array([pose.x, -pose.y], dtype=np.float32),
                                   compass=np.array([pose.yaw], dtype=np.float32))

    def _score(self, ep: EpisodeState, obs: Observation, labels: Any) -> float | None:
        """Ask the scorer about this frame if the rule says so; fuse every answer due now into the
        view it is about. Returns the last answer fused (None: none)."""
        cfg = self.config
        if not cfg.use_values:
            return None
        view = self.map.last_view
        assert view is not None
        sc = cfg.scoring
        vm = self.map.value_map
        moved = math.inf if ep.asked_at is None else ep.asked_at.distance_to(view.pose)
        d = decide(sc, ep.steps, cfg.score_every, ep.counters.score_calls, len(self.pending),
                   self.tracker.confirmed, self.background_scoring, lambda: vm.gain(view, sc.closer), moved)
        counters = ep.counters
        if d.ask:
            ep.asked_at = view.pose
            if sc.rule == "new_view":
                vm.request(view)
            counters.score_calls += 1
            self.pending.submit(ep.steps, obs.rgb, ep.target, labels, view)
        elif d.reason == "in flight":
            counters.score_skips_busy += 1
        score = None
        for ans in self.pending.due(ep.steps):
            self.map.fuse_score(ans.payload, ans.score)
            score = ans.score
            counters.scores_fused += 1
            if not ans.answered:
                counters.scores_fallback += 1
            if ans.step != ep.steps:
                counters.scores_late += 1
        counters.scores_out = len(self.pending)
        return score

    def _detect(self, ep: EpisodeState, obs: Observation, depth_m: NDArray[np.float32], pose: Pose2D,
                labels: Any) -> bool:
        """Detect the target, track its goal point (``depth_m``: (H, W) metres of the depth camera), and
        verify a new goal. With a separate RGB camera, the masks get their depth through the depth
        camera's registration into the RGB image (:func:`~semnav.mapping.registration.register_depth`)."""
        dets = self.detector.detect(obs.rgb, ep.target, labels)
        ep.frame_detections = tuple(dets)
        cam = self.rgb_camera
        if dets and self.embodiment.rgb_camera is not None:
            depth_m = register_depth(depth_m, self.camera, cam)
        pts, hts = [], []
        ep.verify.frame_dets = []
        ep.verify.frame = (obs.rgb, labels)
        for d in dets:
            p = self.goal_points.extract(d.mask, depth_m, cam, pose)
            if p is not None:
                pts.append(p)
                hts.append(self.goal_points.height_range(d.mask, depth_m, cam))
                ep.verify.frame_dets.append((p, d))
        seen = self.tracker.update(pts, pose, cam, hts,
                                   occluded=lambda p, h: not self.shared.in_sight(p, pose.xy, h))
        if pts and ep.saw_target_step is None:
            ep.saw_target_step = ep.steps
        goal_id = self.tracker.goal_id
        if seen and goal_id is not None and goal_id not in ep.verify.verified and not self.verify.check(ep):
            return False
        return seen

    # ------------------------------------------------------------------ deciding
    def _decide(self, ep: EpisodeState, pose: Pose2D, seen: bool) -> Decision:
        """The first behaviour that acts: escape, approach (a confirmed goal), spin, explore."""
        d = self.escape.step(ep)
        if d is None and self.tracker.confirmed:
            d = self.approach.step(ep, pose, seen)
        if d is None:
            d = self.spin.step(ep.spin)
        if d is None:
            d = self.explore.step(ep, pose)
        return d

    def _record(self, ep: EpisodeState, score: float | None, hint: str) -> StepRecord:
        fr = tuple(FrontierInfo(f.id, f.waypoint, self.map.frontier_probability(f), f.id in ep.explore.blacklist_ids)
                   for f in self.map.frontiers)
        extra: dict[str, Any] = ep.counters.as_dict()
        if ep.mode == Mode.STOP and not hint.startswith("goal"):
            extra["failure_hint"] = hint
        goal = self.tracker.point
        return StepRecord(
            mode=ep.mode,
            reason=hint,
            chosen_frontier=ep.explore.target_id,
            frontiers=fr,
            path=tuple((float(p[0]), float(p[1])) for p in self.follower.path),
            goal_point=None if goal is None else (float(goal[0]), float(goal[1])),
            goal_confirmed=self.tracker.confirmed,
            score=score,
            detections=int(self.tracker.hits),
            frame_detections=ep.frame_detections,
            saw_target_step=ep.saw_target_step,
            collisions_detected=ep.escape.collisions,
            vlm_usage=self.usage(),
            map=self.map.snapshot(),
            extra=extra,
        )


__all__ = ["SemNavAgent"]
