"""Value objects shared across semnav.

Frames used throughout:

* **World frame** (simulator only): floor plan in the x-y plane, z up, metres; yaw in radians,
  counter-clockwise from +x (so a left turn increases yaw). Agents never see it.
* **Episode frame** (what the agent maps in): origin at the episode start, x forward, y to the
  left, z up, metres; yaw in radians, positive to the left. It is Habitat's GPS/compass frame with
  the second axis flipped: ``x = gps[0]`` (forward), ``y = -gps[1]`` (gps[1] is to the right),
  ``yaw = compass``.
* **Camera frame**: OpenCV convention, x right, y down, z forward along the optical axis, metres.
"""

from __future__ import annotations

import enum
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.camera import MAX_CAMERA_SIDE, CameraSpec  # noqa: F401 - re-exported: datatypes is their old home
from semnav.pose import Pose2D, wrap_angle  # noqa: F401 - re-exported: datatypes is their old home


class Action(enum.IntEnum):
    """Discrete ObjectNav actions with habitat-lab's ``HabitatSimActions`` numbering."""

    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3


@dataclass(frozen=True, eq=False)
class Observation:
    """One egocentric ObjectNav observation, with Habitat's keys, shapes and dtypes.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W, 1) float32, normalised to [0, 1] over [min_depth, max_depth] metres.
        gps: (2,) float32, [forward, right] metres in the episode-start frame.
        compass: (1,) float32, heading in radians relative to the start, positive to the left.
        objectgoal: (1,) int64 HM3D goal id.
    """

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    gps: NDArray[np.float32]
    compass: NDArray[np.float32]
    objectgoal: NDArray[np.int64]

    @staticmethod
    def from_dict(obs: dict[str, Any]) -> Observation:
        """Build from a Habitat-style observation dict (extra keys ignored)."""
        missing = [k for k in ("rgb", "depth", "gps", "compass", "objectgoal") if k not in obs]
        if missing:
            raise KeyError(f"observation lacks keys {missing}")
        return Observation(obs["rgb"], obs["depth"], obs["gps"], obs["compass"], obs["objectgoal"])

    def to_dict(self) -> dict[str, Any]:
        """The Habitat-style dict form."""
        return {
            "rgb": self.rgb,
            "depth": self.depth,
            "gps": self.gps,
            "compass": self.compass,
            "objectgoal": self.objectgoal,
        }

    @property
    def pose(self) -> Pose2D:
        """Agent pose in the episode frame (x forward, y left)."""
        return Pose2D.from_gps_compass(self.gps, self.compass)


@dataclass(frozen=True, eq=False)
class Detection:
    """A detected target instance in one image.

    Attributes:
        category: target category name.
        score: detector confidence in [0, 1].
        mask: (H, W) bool pixel mask.
        box: (x0, y0, x1, y1) pixel box, inclusive-exclusive.
    """

    category: str
    score: float
    mask: NDArray[np.bool_]
    box: tuple[int, int, int, int]


class Fallback(float):
    """A score that is a scorer's fallback, not an answer: no usable answer came (a failure, a timeout,
    an answer without a likelihood, no labels for the simulator stand-in). It is the float itself, in
    [0, 1] (the neutral prior), so callers that only want the value need not know; the agent counts it
    apart from real answers (:mod:`semnav.scoring.schedule`).

    >>> s = Fallback(0.5)
    >>> s == 0.5, isinstance(s, Fallback), isinstance(float(s), Fallback)
    (True, True, False)
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return f"Fallback({float(self)!r})"


@dataclass(frozen=True, eq=False)
class Frontier:
    """A frontier segment between explored free space and unknown space.

    Attributes:
        id: stable id; a frontier that persists across steps keeps it.
        waypoint: (x, y) navigation target in metres, episode frame (arc-length midpoint of
            the boundary, snapped to a navigable cell).
        length_m: boundary length in metres.
        cells: (K, 2) int (row, col) grid cells of the boundary, ordered along it.
    """

    id: int
    waypoint: tuple[float, float]
    length_m: float
    cells: NDArray[np.int64] = field(repr=False)


@dataclass(frozen=True, eq=False)
class LabelFrames:
    """Simulator ground-truth label frames aligned with an RGB frame (for stand-ins and plots).

    Only simulator-side components (``GroundTruthDetector``, ``SimSemanticScorer``, viz) read these;
    they describe exactly what the camera sees and nothing more.

    Attributes:
        semantic: (H, W) int32 semantic id per pixel (see :mod:`semnav.categories`), -1 = nothing.
        instance: (H, W) int32 object instance id per pixel, 0 = structure (walls, floor), -1 = nothing.
        room: (H, W) int32 index into ``room_types`` of the room the surface belongs to, -1 = none.
        room_types: room type name per room index.
        depth_m: (H, W) float32 metric z-depth in metres (np.inf where nothing was hit), if given.
    """

    semantic: NDArray[np.int32]
    instance: NDArray[np.int32]
    room: NDArray[np.int32]
    room_types: tuple[str, ...]
    depth_m: NDArray[np.float32] | None = None


ALL_ACTIONS: tuple[Action, ...] = (Action.STOP, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)
"""The ObjectNav action set (habitat's ``look_up`` / ``look_down`` are not used)."""


AGENT_RADIUS_M = 0.18
"""The robot's radius in metres (habitat-lab ObjectNav HM3D): the default of every radius setting
(``sim.agent_radius``, from which the occupancy grid, procedural house generation and the agent's
:class:`Embodiment` take theirs)."""

SUCCESS_DISTANCE_M = 1.0
"""Metres from a target object within which its view points lie (habitat-lab ObjectNav): the default of
``sim.success_distance``, the one radius episodes are sampled for and scored against."""


@dataclass(frozen=True)
class Embodiment:
    """The robot an agent drives: owned by the environment, handed to every agent factory.

    These are the only copies of the step, turn and radius numbers: agents, controllers and the
    oracle read them from here (never assume 30 degree turns or 0.25 m steps). Defaults are
    habitat-lab's ObjectNav HM3D settings.

    Attributes:
        camera: the depth camera the map is built with (with ``rgb_camera`` None: the RGB-D camera,
            the RGB and depth images aligned pixel for pixel).
        forward_step_m: metres per MOVE_FORWARD.
        turn_rad: RADIANS per TURN_LEFT / TURN_RIGHT.
        agent_radius_m: robot radius in metres (obstacle inflation, collision checks).
        max_steps: episode step limit (STOP counts as a step).
        actions: the actions the environment accepts.
        rgb_camera: the RGB camera when it is another camera than ``camera`` (its own resolution,
            intrinsics and mounting: it is scored and detected, and a detection's pixels get their
            depth through the depth camera's registration); None: the images are aligned.

    >>> Embodiment(turn_rad=math.radians(15)).turns_per_circle
    24
    """

    camera: CameraSpec = field(default_factory=CameraSpec)
    forward_step_m: float = 0.25
    turn_rad: float = math.radians(30.0)
    agent_radius_m: float = AGENT_RADIUS_M
    max_steps: int = 500
    actions: tuple[Action, ...] = ALL_ACTIONS
    rgb_camera: CameraSpec | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.forward_step_m) and self.forward_step_m > 0.0):
            raise ValueError(f"forward_step_m must be > 0 metres, got {self.forward_step_m}")
        if not (math.isfinite(self.turn_rad) and 0.0 < self.turn_rad <= math.pi):
            raise ValueError(f"turn_rad must be in (0, pi] radians, got {self.turn_rad}")
        if not (math.isfinite(self.agent_radius_m) and self.agent_radius_m >= 0.0):
            raise ValueError(f"agent_radius_m must be >= 0 metres, got {self.agent_radius_m}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")
        missing = [a.name for a in (Action.STOP, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)
                   if a not in self.actions]
        if missing:
            raise ValueError(f"an ObjectNav embodiment needs the actions {missing}")

    @property
    def turn_deg(self) -> float:
        """Degrees per turn (for messages and plots)."""
        return math.degrees(self.turn_rad)

    @property
    def turns_per_circle(self) -> int:
        """Turns in one full circle, ``round(2 pi / turn_rad)`` (12 at 30 degrees)."""
        return max(1, int(round(2.0 * math.pi / self.turn_rad)))


class MoveCheck(typing.Protocol):
    """Which straight moves stay on navigable ground (:class:`~semnav.sim.occupancy.OccupancyGrid` is one)."""

    def moves_free(self, start: NDArray[np.floating[Any]], ends: NDArray[np.floating[Any]]) -> NDArray[np.bool_]:
        """Whether each move from ``start`` (2,) to ``ends[i]`` (N, 2), world-frame metres, stays navigable: (N,) bool."""
        ...


class GoalTruth(typing.Protocol):
    """Where an episode succeeds, as the measures and the task read it (:class:`~semnav.sim.geodesic.GoalField`
    and habitat's own measures, :class:`~semnav.envs.habitat.env.HabitatGoal`, are ones).

    Positions are (2,) world-frame (x, y) metres.
    """

    def distance_at(self, xy: NDArray[np.floating[Any]]) -> float:
        """Geodesic metres from ``xy`` to the success region (inf where unreachable)."""
        ...

    def is_success(self, xy: NDArray[np.floating[Any]]) -> bool:
        """Whether ``xy`` lies in the success region."""
        ...


class GoalOnGrid(GoalTruth, typing.Protocol):
    """A :class:`GoalTruth` whose field lives on a known grid: :attr:`Privileged.goal`
    (:class:`~semnav.sim.geodesic.GoalField` is one; the oracle searches its grid)."""

    @property
    def grid(self) -> MoveCheck:
        """The grid the goal's field lives on (its move check)."""
        ...


@dataclass(frozen=True, eq=False)
class Privileged:
    """Simulator truth, handed only to agents that declare they need it (``agent.privileged``).

    The runner fills exactly the declared fields and leaves the others None: a real robot or
    habitat without ground truth gives none.

    Attributes:
        labels: label frames of the current view (ground-truth detector, simulator scorer).
        goal: the simulator's goal (success region and its geodesic field; oracle).
        pose: world-frame pose of the agent (oracle).
        collided: whether the last MOVE_FORWARD was blocked (oracle).
        episode_id: the episode's id (logging, test agents).
    """

    labels: LabelFrames | None = None
    goal: GoalOnGrid | None = None
    pose: Pose2D | None = None
    collided: bool | None = None
    episode_id: str | None = None

    FIELDS: typing.ClassVar[frozenset[str]] = frozenset({"labels", "goal", "pose", "collided", "episode_id"})

    @staticmethod
    def select(keys: frozenset[str] | set[str], source: Mapping[str, Any]) -> Privileged | None:
        """The declared ``keys`` taken from an env's info mapping; None when nothing is declared.

        Raises:
            ValueError: a key that is not a :class:`Privileged` field.
        """
        if not keys:
            return None
        bad = sorted(set(keys) - Privileged.FIELDS)
        if bad:
            raise ValueError(f"unknown privileged fields {bad}; known: {sorted(Privileged.FIELDS)}")
        return Privileged(**{k: source.get(k) for k in keys})


class Mode(str, enum.Enum):
    """What an agent is doing at a step (a ``str`` so records and counts stay plain JSON)."""

    SPIN = "spin"
    EXPLORE = "explore"
    APPROACH = "approach"
    ESCAPE = "escape"
    STOP = "stop"
    ORACLE = "oracle"
    OTHER = "other"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class FrontierInfo:
    """One frontier as an agent saw it at a step (for records and pictures).

    Attributes:
        id: stable frontier id.
        waypoint: (x, y) metres, episode frame.
        p: probability of success P_S read from the value map.
        blacklisted: the agent will not choose it again.
    """

    id: int
    waypoint: tuple[float, float]
    p: float
    blacklisted: bool = False


class MapGrid(typing.Protocol):
    """The grid frame of a map's layers (:class:`~semnav.mapping.grid.GridFrame` is one; episode frame)."""

    @property
    def res(self) -> float:
        """Cell side in metres."""
        ...

    @property
    def row0(self) -> int:
        """Global row index (along y) of row 0."""
        ...

    @property
    def col0(self) -> int:
        """Global column index (along x) of column 0."""
        ...

    @property
    def rows(self) -> int:
        """Number of rows."""
        ...

    @property
    def cols(self) -> int:
        """Number of columns."""
        ...

    def pixel_affine(self) -> NDArray[np.float64]:
        """(3, 3) affine from layer pixel (col, row) to episode-frame metres."""
        ...


class MapLayers(typing.Protocol):
    """A read-only snapshot of an agent's map, :attr:`StepRecord.map`.

    :class:`~semnav.mapping.episode_map.MapSnapshot` is one (every layer but the optional ones it did
    not keep); the map rebuilt from a record (:class:`~semnav.viz.episode.RecordedMap`) has only the bool
    layers. Every layer is (frame.rows, frame.cols); a layer the map does not have is None.
    """

    @property
    def frame(self) -> MapGrid:
        """The grid frame of every layer."""
        ...

    @property
    def explored(self) -> NDArray[np.bool_]:
        """Cells seen at least once."""
        ...

    @property
    def obstacles(self) -> NDArray[np.bool_] | None:
        """Obstacle cells."""
        ...

    @property
    def value(self) -> NDArray[np.float32] | None:
        """Fused value V."""
        ...

    @property
    def confidence(self) -> NDArray[np.float32] | None:
        """Fused confidence C."""
        ...

    @property
    def navigable(self) -> NDArray[np.bool_] | None:
        """Explored cells the robot's centre may occupy."""
        ...

    @property
    def visited(self) -> NDArray[np.bool_] | None:
        """Cells along the robot centre's path."""
        ...


@dataclass(frozen=True, eq=False)
class StepRecord:
    """What an agent reports about one step, besides its action. Episode frame, metres.

    Attributes:
        mode: the agent's mode.
        reason: a short human-readable reason for the action.
        chosen_frontier: id of the frontier being pursued, if any.
        frontiers: the frontiers of the map at this step.
        path: (x, y) points of the planned path from the agent toward its goal.
        goal_point: (x, y) of the tracked target goal point, if any.
        goal_confirmed: the goal point is confirmed (the agent approaches it).
        score: the scorer's likelihood fused into the value map at this step (the answer about this
            view, or with late answers the last one that arrived; see :mod:`semnav.scoring.schedule`),
            None when none was fused.
        detections: detections of the target tracked so far (None: the agent has no detector).
        frame_detections: the detector's detections of the target in this step's image (boxes and
            (H, W) masks in that image's pixels; empty: none, or an agent that does not say).
        saw_target_step: first step at which the target was detected (None if never).
        collisions_detected: blocked moves the agent noticed so far.
        vlm_usage: the scorer's cumulative usage counters.
        map: a read-only snapshot of the agent's map (:class:`MapLayers`; pictures, records), or None.
        extra: anything else an agent wants in plots or logs (plain values).
    """

    mode: Mode = Mode.OTHER
    reason: str = ""
    chosen_frontier: int | None = None
    frontiers: tuple[FrontierInfo, ...] = ()
    path: tuple[tuple[float, float], ...] = ()
    goal_point: tuple[float, float] | None = None
    goal_confirmed: bool = False
    score: float | None = None
    detections: int | None = None
    frame_detections: tuple[Detection, ...] = ()
    saw_target_step: int | None = None
    collisions_detected: int = 0
    vlm_usage: Mapping[str, int] | None = None
    map: MapLayers | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)
