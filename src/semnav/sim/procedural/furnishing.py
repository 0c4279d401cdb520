"""Furniture placement of procedural houses: per-room-type rules as data, applied room by room.

:data:`FURNITURE_RULES` maps each room type to a tuple of :class:`Step` rows, applied in order; a
step may be skipped by the house's other rooms (``unless``) or by a :class:`Chance` draw, then places
one item or one furniture group (:mod:`semnav.sim.procedural.groups`). After its steps a room is made
navigable (:func:`~semnav.sim.procedural.navigability.enforce_navigability`). Every draw comes from the
house's generator in table order, so the tables ARE the furnishing: reordering rows changes houses.

Furniture priors (``*`` marks the six targets):

* bedroom: bed* (a double, or two singles with probability ``twin_bed_prob``), nightstands with a lamp,
  wardrobe, dresser (sometimes a tv_monitor* or a plant* on it), sometimes a desk with a chair*,
  an armchair (chair*), shelves, a floor lamp, plant*.
* bathroom: toilet* (always), sink (vanity unit), bathtub, washing_machine, cabinet, shelf, plant*.
* kitchen: a run of refrigerator / counter / sink / stove along one wall (sometimes an L), a table with
  chairs* when there is room, shelf, washing_machine, plant*.
* living_room: sofa* facing a tv_stand carrying a tv_monitor*, coffee_table, armchairs (chair*),
  sometimes a second sofa, bookshelf, shelf, cabinet, floor lamp, plants*; a kitchenette when the
  house has no kitchen and a table with chairs* when it has no dining room.
* dining_room: table with 2-8 chairs*, sideboard (cabinet), shelves, plants*, floor lamp.
* office: desk with chair* and a monitor (tv_monitor*), bookshelf, cabinet, armchair (chair*),
  sometimes a small sofa*, plant*.
* hallway: plant*, a shallow shelf or cabinet, a floor lamp.

Sofas appear only in living rooms and offices, beds only in bedrooms, toilets only in bathrooms.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Union

import numpy as np

from semnav.sim.procedural import groups
from semnav.sim.procedural.config import ProceduralConfig
from semnav.sim.procedural.geometry import UNIT
from semnav.sim.procedural.layout import Plan, Seg, side_of
from semnav.sim.procedural.navigability import enforce_navigability
from semnav.sim.procedural.room import RoomCtx


# ----------------------------------------------------------------------------- rule rows
@dataclass(frozen=True)
class Chance:
    """The Bernoulli draw that decides whether a :class:`Step` places anything.

    Attributes:
        prob: the probability (``per="plant"``: a factor on ``plant_prob``).
        per: ``"plain"``: ``prob`` as is; ``"clutter"``: an optional distractor, ``prob`` times
            ``clutter`` (capped at 1); ``"plant"``: ``plant_prob * prob + add`` (capped at 1).
        add: added to the plant probability (``per="plant"`` only).
    """

    prob: float
    per: Literal["plain", "clutter", "plant"] = "plain"
    add: float = 0.0

    def draw(self, r: RoomCtx) -> bool:
        """One draw from the room's generator."""
        if self.per == "clutter":
            return r.pd(self.prob)
        if self.per == "plant":
            return r.p(min(1.0, r.cfg.plant_prob * self.prob + self.add))
        return r.p(self.prob)


def _pick(r: RoomCtx, item: str, alt: str | None) -> str:
    """``item``, or ``alt`` with probability 1/2 (one draw only when there is an ``alt``)."""
    return item if alt is None or r.p(0.5) else alt


@dataclass(frozen=True)
class AtWall:
    """A catalogue item against a wall (:meth:`~semnav.sim.procedural.room.RoomCtx.place_wall`), maybe with an item on top.

    Attributes:
        item: catalogue name.
        alt: another name, taken instead of ``item`` with probability 1/2.
        length: fixed length (metres, front to back) instead of a drawn one, e.g. a shallow shelf.
        essential: whether the piece defines the room (dropped last for navigability).
        on_top: catalogue name of an item stood on it with probability ``on_top_prob`` ...
        on_top_prob: ... (drawn only when the piece was placed),
        on_top_back: ... pushed this far (metres) towards the piece's back.
    """

    item: str
    alt: str | None = None
    length: float | None = None
    essential: bool = False
    on_top: str | None = None
    on_top_prob: float = 0.0
    on_top_back: float = 0.0

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        name = _pick(r, self.item, self.alt)
        size = None
        if self.length is not None:
            _, width, height = r.dims(name)
            size = (self.length, width, height)
        key = r.place_wall(name, size=size, essential=self.essential)
        if self.on_top is not None and key is not None and r.p(self.on_top_prob):
            r.place_on(self.on_top, key, back=self.on_top_back)


@dataclass(frozen=True)
class InCorner:
    """A catalogue item in a free corner (:meth:`~semnav.sim.procedural.room.RoomCtx.place_corner`)."""

    item: str

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        r.place_corner(self.item)


@dataclass(frozen=True)
class Plant:
    """A floor plant, usually in a corner (:meth:`~semnav.sim.procedural.room.RoomCtx.place_plant`); ``on_furniture``: a small plant
    on a low piece already in the room instead (:meth:`~semnav.sim.procedural.room.RoomCtx.place_plant_on_something`)."""

    on_furniture: bool = False

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        if self.on_furniture:
            r.place_plant_on_something()
        else:
            r.place_plant()


@dataclass(frozen=True)
class Table:
    """A table with chairs around it (:func:`~semnav.sim.procedural.groups.table_group`).

    Attributes:
        item: catalogue name of the table.
        alt: another table, taken instead with probability 1/2.
        max_chairs: most chairs.
        end_chair_prob: chance of chairs at the table's ends too (0: never, and no draw).
        essential: whether the table defines the room.
        relaxed: whether the table may stand with less room than its chairs need.
    """

    item: str
    alt: str | None = None
    max_chairs: int = 4
    end_chair_prob: float = 0.0
    essential: bool = False
    relaxed: bool = True

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        name = _pick(r, self.item, self.alt)
        ends = self.end_chair_prob > 0.0 and r.p(self.end_chair_prob)
        groups.table_group(r, name, max_chairs=self.max_chairs, end_chairs=ends, essential=self.essential,
                           relaxed=self.relaxed)


@dataclass(frozen=True)
class Desk:
    """A desk against a wall with its chair and maybe a monitor (:func:`~semnav.sim.procedural.groups.desk_group`)."""

    monitor_prob: float
    essential: bool = False

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        groups.desk_group(r, monitor_prob=self.monitor_prob, essential=self.essential)


@dataclass(frozen=True)
class KitchenRun:
    """Fridge, sink, stove and counters along a wall (:func:`~semnav.sim.procedural.groups.kitchen_run`);
    ``full``: a kitchen's (longer, maybe an L), else a kitchenette."""

    full: bool

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        groups.kitchen_run(r, full=self.full)


@dataclass(frozen=True)
class Group:
    """A furniture group without parameters: ``"beds"``, ``"living"`` (sofa, coffee table, tv, armchairs),
    ``"toilet"`` or ``"bathtub"`` (see :mod:`semnav.sim.procedural.groups`)."""

    name: Literal["beds", "living", "toilet", "bathtub"]

    def apply(self, r: RoomCtx) -> None:
        """Place it in room ``r``."""
        _GROUPS[self.name](r)


_GROUPS: dict[str, Callable[[RoomCtx], object]] = {
    "beds": groups.beds, "living": groups.living_group, "toilet": groups.toilet, "bathtub": groups.bathtub,
}


@dataclass(frozen=True)
class ExtraClutter:
    """More distractors in large rooms, drawn from ``items`` (:func:`~semnav.sim.procedural.groups.extra_clutter`)."""

    items: tuple[str, ...]

    def apply(self, r: RoomCtx) -> None:
        """Place them in room ``r``."""
        groups.extra_clutter(r, self.items)


Action = Union[AtWall, InCorner, Plant, Table, Desk, KitchenRun, Group, ExtraClutter]  # not "|": Python 3.9
"""What a :class:`Step` places."""


@dataclass(frozen=True)
class Step:
    """One row of a room type's furniture rules.

    Attributes:
        place: what to place.
        chance: the draw that decides whether to place it (None: always, no draw).
        unless: a room type; the step is skipped, without a draw, when the house has such a room.
    """

    place: Action
    chance: Chance | None = None
    unless: str | None = None

    def apply(self, r: RoomCtx, house_types: Sequence[str]) -> None:
        """Apply the step to room ``r`` of a house whose rooms have types ``house_types``."""
        if self.unless is not None and self.unless in house_types:
            return
        if self.chance is not None and not self.chance.draw(r):
            return
        self.place.apply(r)


def _clutter(prob: float) -> Chance:
    return Chance(prob, "clutter")


def _plant(factor: float, add: float = 0.0) -> Chance:
    return Chance(factor, "plant", add)


# ----------------------------------------------------------------------------- the tables
FURNITURE_RULES: dict[str, tuple[Step, ...]] = {
    "bedroom": (
        Step(Group("beds")),
        Step(AtWall("wardrobe"), _clutter(0.8)),
        Step(AtWall("dresser", on_top="small_tv", on_top_prob=0.2, on_top_back=0.1), _clutter(0.6)),
        Step(Desk(monitor_prob=0.3), Chance(0.25)),
        Step(AtWall("armchair"), Chance(0.15)),
        Step(AtWall("bookshelf", alt="shelf"), _clutter(0.3)),
        Step(InCorner("floor_lamp"), _clutter(0.2)),
        Step(Plant(), _plant(0.8)),
        Step(Plant(on_furniture=True), Chance(0.15)),
        Step(InCorner("storage_box"), _clutter(0.2)),
        Step(ExtraClutter(("shelf", "cabinet", "plant", "floor_lamp", "storage_box", "bookshelf"))),
    ),
    "bathroom": (
        Step(Group("toilet")),
        Step(AtWall("vanity", essential=True)),
        Step(Group("bathtub"), Chance(0.7)),
        Step(AtWall("washing_machine"), _clutter(0.3)),
        Step(AtWall("cabinet"), _clutter(0.3)),
        Step(AtWall("shelf"), _clutter(0.3)),
        Step(Plant(), _plant(0.4)),
    ),
    "kitchen": (
        Step(KitchenRun(full=True)),
        Step(Table("kitchen_table", max_chairs=4, relaxed=False), Chance(0.65)),
        Step(AtWall("shelf"), _clutter(0.3)),
        Step(AtWall("washing_machine"), _clutter(0.25)),
        Step(InCorner("storage_box"), _clutter(0.2)),
        Step(Plant(), _plant(0.6)),
        Step(Plant(on_furniture=True), Chance(0.25)),
    ),
    "living_room": (
        Step(Group("living")),
        Step(KitchenRun(full=False), unless="kitchen"),
        Step(Table("kitchen_table", alt="dining_table", max_chairs=4, relaxed=False), Chance(0.6), unless="dining_room"),
        Step(AtWall("loveseat"), Chance(0.25)),
        Step(AtWall("bookshelf"), _clutter(0.5)),
        Step(AtWall("shelf"), _clutter(0.4)),
        Step(AtWall("cabinet"), _clutter(0.3)),
        Step(InCorner("floor_lamp"), _clutter(0.5)),
        Step(Plant(), _plant(1.0, add=0.3)),
        Step(Plant(), _plant(0.6)),
        Step(Plant(on_furniture=True), Chance(0.2)),
        Step(InCorner("storage_box"), _clutter(0.2)),
        Step(ExtraClutter(("shelf", "cabinet", "plant", "floor_lamp", "bookshelf", "armchair", "storage_box"))),
    ),
    "dining_room": (
        Step(Table("dining_table", max_chairs=8, end_chair_prob=0.5, essential=True)),
        Step(AtWall("sideboard"), _clutter(0.7)),
        Step(AtWall("shelf"), _clutter(0.3)),
        Step(AtWall("bookshelf"), _clutter(0.2)),
        Step(InCorner("floor_lamp"), _clutter(0.3)),
        Step(Plant(), _plant(1.0, add=0.1)),
        Step(Plant(), Chance(0.3)),
        Step(Plant(on_furniture=True), Chance(0.25)),
        Step(ExtraClutter(("shelf", "cabinet", "plant", "floor_lamp", "sideboard"))),
    ),
    "office": (
        Step(Desk(monitor_prob=0.8, essential=True)),
        Step(Desk(monitor_prob=0.5), Chance(0.2)),
        Step(AtWall("bookshelf"), _clutter(0.8)),
        Step(AtWall("cabinet"), _clutter(0.5)),
        Step(AtWall("shelf"), _clutter(0.3)),
        Step(AtWall("armchair"), Chance(0.3)),
        Step(AtWall("loveseat"), Chance(0.15)),
        Step(InCorner("floor_lamp"), _clutter(0.3)),
        Step(Plant(), _plant(1.0)),
        Step(Plant(on_furniture=True), Chance(0.2)),
        Step(InCorner("storage_box"), _clutter(0.3)),
        Step(ExtraClutter(("shelf", "cabinet", "plant", "bookshelf", "storage_box"))),
    ),
    "hallway": (
        Step(InCorner("plant"), _plant(1.0)),
        Step(AtWall("shelf", length=0.3), _clutter(0.35)),
        Step(InCorner("floor_lamp"), _clutter(0.15)),
    ),
}
"""Room type -> furnishing steps, applied in order (every room type the layout makes has a row)."""


# ----------------------------------------------------------------------------- applying them
def room_contexts(rng: np.random.Generator, plan: Plan, segs: list[Seg], cfg: ProceduralConfig) -> list[RoomCtx]:
    """One empty :class:`RoomCtx` per planned room, with its doors and the keep-out zones of its openings.

    Door zones are ``door_clearance`` deep and 0.1 m wider than the door on each side; in front of a
    window (0.6 m deep, 0.05 m wider each side) nothing may stand taller than 0.15 m above its sill.
    """
    ctxs = []
    for i, (rtype, (x0, y0, x1, y1)) in enumerate(plan):
        ctxs.append(RoomCtx(f"room_{i}", rtype, (x0 * UNIT, y0 * UNIT, x1 * UNIT, y1 * UNIT), cfg, rng))
    for s in segs:
        for room in (s.lo, s.hi):
            if room is None:
                continue
            r = ctxs[room]
            side = side_of(s, room)
            for kind, _oid, lo, hi, bottom, _top, _rooms in s.openings:
                if kind == "door":
                    r.doors.append((side, lo, hi))
                    r.zones.append(r.side_zone(side, lo - 0.1, hi + 0.1, cfg.door_clearance))
                else:
                    r.tall_zones.append((r.side_zone(side, lo - 0.05, hi + 0.05, 0.6), bottom + 0.15))
    return ctxs


def furnish(ctxs: list[RoomCtx]) -> None:
    """Furnish every room by :data:`FURNITURE_RULES`, in order, each made navigable before the next."""
    types = [c.type for c in ctxs]
    for r in ctxs:
        for step in FURNITURE_RULES[r.type]:
            step.apply(r, types)
        enforce_navigability(r)
