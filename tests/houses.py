"""Small hand-made houses for tests (import as ``tests.houses``)."""

from __future__ import annotations

from semnav.sim.house import House, HouseObject, Opening, Room, Wall


def two_room_house() -> House:
    """Two 4 m x 4 m rooms side by side (x in [0, 4] and [4, 8], y in [0, 4]).

    A 1 m door at y in [1.5, 2.5] in the shared wall x = 4; a bed in the east room, a chair in
    the west room. Walls are 0.1 m thick, 2.5 m tall.
    """
    rooms = (
        Room("west", "living_room", ((0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0))),
        Room("east", "bedroom", ((4.0, 0.0), (8.0, 0.0), (8.0, 4.0), (4.0, 4.0))),
    )
    t = 0.1
    walls = (
        Wall("south", (-0.05, 0.0), (8.05, 0.0), t, 2.5, rooms=("west", "east")),
        Wall("north", (-0.05, 4.0), (8.05, 4.0), t, 2.5, rooms=("west", "east")),
        Wall("west", (0.0, -0.05), (0.0, 4.05), t, 2.5, rooms=("west",)),
        Wall("east", (8.0, -0.05), (8.0, 4.05), t, 2.5, rooms=("east",)),
        Wall("mid", (4.0, 0.0), (4.0, 4.0), t, 2.5,
             openings=(Opening("door", "door", 1.5, 2.5, 0.0, 2.05, ("west", "east")),), rooms=("west", "east")),
    )
    objects = (
        HouseObject(1, "bed", (7.0, 3.0, 0.3), (2.0, 1.6, 0.6), yaw=0.0, room_id="east"),
        HouseObject(2, "chair", (1.0, 1.0, 0.45), (0.5, 0.5, 0.9), yaw=0.0, room_id="west"),
    )
    return House("two-room", rooms, walls, objects, source="test").validate()


def dead_end_house() -> House:
    """A 5 m x 4 m living room (x in [0, 5], y in [0, 4]) with a sofa, and a 1.2 m wide, 3 m long
    dead-end hallway north of it (x in [0, 1.2], y in [4, 7]) opening onto the room through a 1 m door
    at x in [0.1, 1.1]."""
    rooms = (
        Room("room", "living_room", ((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0))),
        Room("hall", "hallway", ((0.0, 4.0), (1.2, 4.0), (1.2, 7.0), (0.0, 7.0))),
    )
    t = 0.1
    walls = (
        Wall("s", (-0.05, 0.0), (5.05, 0.0), t, 2.5, rooms=("room",)),
        Wall("e", (5.0, -0.05), (5.0, 4.05), t, 2.5, rooms=("room",)),
        Wall("n", (0.0, 4.0), (5.05, 4.0), t, 2.5,
             openings=(Opening("d", "door", 0.1, 1.1, 0.0, 2.05, ("room", "hall")),), rooms=("room", "hall")),
        Wall("w", (0.0, -0.05), (0.0, 7.05), t, 2.5, rooms=("room", "hall")),
        Wall("he", (1.2, 4.0), (1.2, 7.05), t, 2.5, rooms=("hall",)),
        Wall("hn", (-0.05, 7.0), (1.25, 7.0), t, 2.5, rooms=("hall",)),
    )
    objects = (
        HouseObject(1, "sofa", (4.4, 1.0, 0.42), (0.9, 1.8, 0.85), yaw=3.14159, room_id="room"),
        HouseObject(2, "table", (2.5, 2.0, 0.375), (1.0, 0.6, 0.75), room_id="room"),
        HouseObject(3, "chair", (3.0, 3.5, 0.45), (0.5, 0.5, 0.9), room_id="room"),
    )
    return House("dead-end", rooms, walls, objects, source="test").validate()


def narrow_door_house(door_m: float = 0.6, door_lo: float | None = None) -> House:
    """A 3 m x 3 m start room (x in [0, 3], y in [0, 3]) whose only way out is a ``door_m`` wide door
    (centred at y = 1.5 in the wall x = 3) into a 4 m x 3 m bedroom (x in [3, 7]).

    The bedroom has a bed and a tv mounted high on its east wall (bottom 1.25 m above the floor,
    above the view of a 0.88 m camera closer than about 0.6 m). In the simulator a 0.6 m door leaves
    the robot's centre (0.18 m radius) a lane about 0.15 m wide, a 0.55 m door one about 0.1 m wide.
    ``door_lo``: the door's lower edge (y, metres) instead of centring it on y = 1.5 (the simulator's
    5 cm grid passes a 0.46 m door only in some alignments: ``door_lo=1.29`` leaves a one-cell lane).
    """
    rooms = (
        Room("start", "living_room", ((0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (0.0, 3.0))),
        Room("bedroom", "bedroom", ((3.0, 0.0), (7.0, 0.0), (7.0, 3.0), (3.0, 3.0))),
    )
    t = 0.1
    lo = 1.5 - door_m / 2 if door_lo is None else door_lo
    hi = lo + door_m
    walls = (
        Wall("south", (-0.05, 0.0), (7.05, 0.0), t, 2.5, rooms=("start", "bedroom")),
        Wall("north", (-0.05, 3.0), (7.05, 3.0), t, 2.5, rooms=("start", "bedroom")),
        Wall("west", (0.0, -0.05), (0.0, 3.05), t, 2.5, rooms=("start",)),
        Wall("east", (7.0, -0.05), (7.0, 3.05), t, 2.5, rooms=("bedroom",)),
        Wall("mid", (3.0, 0.0), (3.0, 3.0), t, 2.5,
             openings=(Opening("door", "door", lo, hi, 0.0, 2.05, ("start", "bedroom")),), rooms=("start", "bedroom")),
    )
    objects = (
        HouseObject(1, "bed", (5.8, 2.0, 0.3), (2.0, 1.6, 0.6), yaw=0.0, room_id="bedroom"),
        HouseObject(2, "tv_monitor", (6.9, 0.8, 1.55), (0.08, 1.0, 0.6), yaw=0.0, room_id="bedroom"),
        HouseObject(3, "chair", (1.0, 1.0, 0.45), (0.5, 0.5, 0.9), yaw=0.0, room_id="start"),
    )
    return House("narrow-door", rooms, walls, objects, source="test").validate()
