"""Parameters of the procedural house generator (:func:`semnav.sim.procedural.generate_house`)."""

from __future__ import annotations

from dataclasses import dataclass

from semnav.datatypes import AGENT_RADIUS_M
from semnav.errors import ConfigError


@dataclass(frozen=True)
class ProceduralConfig:
    """Parameters of :func:`~semnav.sim.procedural.generate_house`. Lengths in metres, areas in square metres.

    Attributes:
        min_rooms: fewest rooms, hallway included (>= 3).
        max_rooms: most rooms, hallway included (<= 12).
        min_area: smallest total floor area.
        max_area: largest total floor area.
        wall_height: wall height.
        wall_thickness: wall thickness, centred on room boundaries.
        door_slack: (min, max) door hole width beyond the robot's diameter (``2 * agent_radius``): the
            holes are :attr:`door_width` wide, sized for the robot (0.9 to 1.0 m for the 0.18 m default).
        door_height: top of door holes above the floor.
        door_corner_margin: least distance from a door edge to the end of the shared boundary
            (beyond half a wall thickness).
        door_clearance: depth of the furniture-free zone in front of each door, both sides.
        hallway_width: (min, max) hallway width between wall centre lines.
        min_room_side: least side of a non-hallway room between wall centre lines.
        extra_door_prob: chance of a door beyond the spanning tree between two adjacent living, kitchen,
            dining or office rooms (half of it between a bedroom and a bathroom).
        window_prob: chance that an exterior wall of a room gets a window.
        window_bottom: window sill height (bathrooms: 1.4 m).
        window_top: window top height.
        clutter: multiplies the probability of every optional distractor (0 = required furniture only).
        plant_prob: base chance of a floor plant in a room.
        twin_bed_prob: chance that a bedroom gets two single beds instead of a double.
        agent_radius: robot radius for the navigability check and the door widths; in a run,
            ``sim.agent_radius`` (:meth:`~semnav.sim.houses.ProceduralHouses.for_agent`).
        nav_margin: extra clearance beyond the radius that door connections and target reach must
            keep (covers other rasterisations of the same house, e.g. the env's occupancy grid).
        nav_resolution: raster cell size of the check.
        target_reach: greatest distance from the free component to a target's footprint.
        obstacle_max_bottom: objects whose bottom is below this height are obstacles.
        max_layout_attempts: floor plans drawn before giving up on the area range.
    """

    min_rooms: int = 3
    max_rooms: int = 10
    min_area: float = 30.0
    max_area: float = 200.0
    wall_height: float = 2.5
    wall_thickness: float = 0.1
    door_slack: tuple[float, float] = (0.54, 0.64)
    door_height: float = 2.05
    door_corner_margin: float = 0.3
    door_clearance: float = 0.9
    hallway_width: tuple[float, float] = (1.2, 1.6)
    min_room_side: float = 2.4
    extra_door_prob: float = 0.3
    window_prob: float = 0.7
    window_bottom: float = 0.9
    window_top: float = 2.0
    clutter: float = 1.0
    plant_prob: float = 0.5
    twin_bed_prob: float = 0.25
    agent_radius: float = AGENT_RADIUS_M
    nav_margin: float = 0.06
    nav_resolution: float = 0.05
    target_reach: float = 0.8
    obstacle_max_bottom: float = 0.9
    max_layout_attempts: int = 200

    def __post_init__(self) -> None:
        def need(ok: bool, msg: str) -> None:
            if not ok:
                raise ConfigError(f"ProceduralConfig: {msg}")

        need(3 <= self.min_rooms <= self.max_rooms <= 12, f"need 3 <= min_rooms <= max_rooms <= 12, got {self.min_rooms}, {self.max_rooms}")
        need(0.0 < self.min_area < self.max_area, f"need 0 < min_area < max_area, got {self.min_area}, {self.max_area}")
        need(0.0 < self.wall_thickness <= 0.4, f"wall_thickness must be in (0, 0.4], got {self.wall_thickness}")
        need(self.door_slack[0] <= self.door_slack[1], f"door_slack must be (min, max), got {self.door_slack}")
        need(self.door_slack[0] >= 0.2, f"door_slack {self.door_slack} leaves under 0.2 m beside the robot in a door")
        need(self.door_width[1] <= 1.4, f"door_width max must be <= 1.4 m, got {self.door_width[1]}")
        need(0.0 < self.door_height <= self.wall_height, f"need 0 < door_height <= wall_height, got {self.door_height}")
        need(0.0 <= self.window_bottom < self.window_top <= self.wall_height, f"need 0 <= window_bottom < window_top <= wall_height, got {self.window_bottom}, {self.window_top}")
        need(self.door_corner_margin >= 0.0 and self.door_clearance >= 0.0, "door_corner_margin and door_clearance must be >= 0")
        lo, hi = self.hallway_width
        need(2.0 * self.agent_radius + self.wall_thickness + 0.3 <= lo <= hi <= 3.0, f"hallway_width must be (min, max) within [{2 * self.agent_radius + self.wall_thickness + 0.3:.2f}, 3.0], got {self.hallway_width}")
        need(2.0 <= self.min_room_side <= 4.0, f"min_room_side must be in [2.0, 4.0], got {self.min_room_side}")
        for name, v in (("extra_door_prob", self.extra_door_prob), ("window_prob", self.window_prob),
                         ("plant_prob", self.plant_prob), ("twin_bed_prob", self.twin_bed_prob)):
            need(0.0 <= v <= 1.0, f"{name} must be a probability, got {v}")
        need(self.clutter >= 0.0, f"clutter must be >= 0, got {self.clutter}")
        need(self.agent_radius > 0.0 and self.nav_margin >= 0.0, "agent_radius must be > 0 and nav_margin >= 0")
        need(0.005 <= self.nav_resolution <= 0.2, f"nav_resolution must be in [0.005, 0.2], got {self.nav_resolution}")
        need(self.target_reach > 0.0, f"target_reach must be > 0, got {self.target_reach}")
        need(self.max_layout_attempts >= 1, "max_layout_attempts must be >= 1")

    @property
    def door_width(self) -> tuple[float, float]:
        """(min, max) door hole width in metres: the robot's diameter plus :attr:`door_slack`."""
        diameter = 2.0 * self.agent_radius
        return diameter + self.door_slack[0], diameter + self.door_slack[1]
