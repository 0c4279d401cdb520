"""The SemNav agent's settings (``--set agent.<key>=...``): :class:`SemNavConfig`.

The named compositions over these defaults are :data:`semnav.agents.variants.VARIANTS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from semnav.config import Choice
from semnav.mapping.episode_map import MapConfig
from semnav.mapping.localization import ScanMatchConfig
from semnav.perception.goal_point import TrackerConfig
from semnav.planning.selection import SelectionConfig
from semnav.registry import choice_field
from semnav.scoring.schedule import ScoringConfig

STOP_RULES = ("confirmed", "distance")
LOCALIZATIONS = ("odometry", "scan_match")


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
        revisits: with no frontier left (after the last looks), go back to a goal hypothesis before
            the STOP: a goal dropped (the verifier said no, its approach failed, it was missed in
            view) or a detection too rare to confirm; places gone back to least often first, then
            the most detected; at most this many an episode (0: stop at once;
            :meth:`~semnav.perception.goal_point.GoalTracker.reinstate`). A stand-in verifier that
            errs 1 time in 10 says no twice to a true target about once in 100 goals.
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
        frontier_goal: the goal region of a frontier's field: ``"disk"`` (every cell within
            ``waypoint_tolerance_m``) or ``"connected"`` (the part of that disk connected to the waypoint
            through navigable cells, :func:`semnav.planning.fields.connected_goal`: a disk reaches
            through a wall next to the waypoint, and a robot sent to its far side cycles in the wall's
            inflation until the frontier is given up). ``"disk"`` by default until measured.
        approach_open_radius_m: around a goal point, unknown cells may be crossed within this radius.
        escape_after_collisions: consecutive collisions that trigger an escape turn.
        score_every: only every k-th frame may be scored (1: any; with ``scoring.rule=every``, every
            k-th frame is, and 1 is the paper's every frame).
        unreachable_retry_steps: a frontier unreachable on the current map is set aside this many steps.
        localization: where the agent's pose comes from: ``odometry`` (GPS and compass as given) or
            ``scan_match`` (each depth frame matched against the agent's own obstacle map to correct a
            drifting odometry, :mod:`semnav.mapping.localization`; docs/noise.md).
        scan_match: the scan matcher's settings (with ``localization=scan_match``).
        skip_stale_frames: a late frame (its depth image the last step's exactly, the pose moved) is left
            out of the map, the scorer and the detector (:meth:`SemNavAgent._stale`; it never fires
            without noise). False: it is used at the current pose as before.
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
    revisits: int = 3
    frontier_failures: int = 2
    mark_collisions: bool = False
    initial_spin: bool = True
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    stop_rule: str = "confirmed"
    stop_radius_m: float = 0.9
    plan_every: int = 4
    waypoint_tolerance_m: float = 0.4
    frontier_goal: str = "disk"
    approach_open_radius_m: float = 2.0
    escape_after_collisions: int = 3
    score_every: int = 1
    unreachable_retry_steps: int = 25
    localization: str = "odometry"
    scan_match: ScanMatchConfig = field(default_factory=ScanMatchConfig)
    skip_stale_frames: bool = True

    def __post_init__(self) -> None:
        if not (self.stop_radius_m > 0 and self.grid_cell_m > 0 and self.waypoint_tolerance_m > 0):
            raise ValueError("stop_radius_m, grid_cell_m and waypoint_tolerance_m must be > 0 metres")
        if self.verify_bans_after < 1:
            raise ValueError(f"verify_bans_after must be >= 1, got {self.verify_bans_after}")
        if self.plan_every < 1 or self.score_every < 1 or self.escape_after_collisions < 1:
            raise ValueError("plan_every, score_every and escape_after_collisions must be >= 1")
        if self.last_looks < 0 or self.revisits < 0 or self.frontier_failures < 1:
            raise ValueError(f"need last_looks >= 0, revisits >= 0 and frontier_failures >= 1, got {self.last_looks}, "
                             f"{self.revisits}, {self.frontier_failures}")
        if self.bridge_cells < 0 or self.unreachable_retry_steps < 0 or self.approach_open_radius_m < 0:
            raise ValueError("bridge_cells, unreachable_retry_steps and approach_open_radius_m must be >= 0")
        if self.frontier_goal not in ("disk", "connected"):
            raise ValueError(f"frontier_goal must be 'disk' or 'connected', got {self.frontier_goal!r}")
        if self.stop_rule not in STOP_RULES:
            raise ValueError(f"stop_rule must be one of {STOP_RULES}, got {self.stop_rule!r}")
        if self.localization not in LOCALIZATIONS:
            raise ValueError(f"localization must be one of {LOCALIZATIONS}, got {self.localization!r}")
        if not (self.margin_cost >= 1.0 and self.comfort_m >= 0):
            raise ValueError(f"need margin_cost >= 1 and comfort_m >= 0, got {self.margin_cost}, {self.comfort_m}")


__all__ = ["LOCALIZATIONS", "STOP_RULES", "SemNavConfig"]
