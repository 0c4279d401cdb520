"""Load AI2 ProcTHOR house JSON into :class:`~semnav.sim.house.House` values.

ProcTHOR is built in Unity: left-handed, y up, the floor plan in the x-z plane, metres. Our world
frame is x-y floor, z up, right-handed, yaw counter-clockwise from +x. The conversion, checked
against the shared files (see ``tests/unit/sim/test_procthor.py``):

* **Points**: ``(x, y, z)_thor -> (x, y, z)_ours = (x_thor, z_thor, y_thor)``. Swapping y and z
  turns Unity's left-handed frame into a right-handed one, so a top view drawn with x to the right
  and y up is ProcTHOR's own top view (x right, z up), not a mirror image.
* **Yaw**: Unity's ``rotation.y = θ`` (degrees) turns +z towards +x (clockwise seen from above), i.e.
  maps an asset-frame vector (x, z) to (x cos θ + z sin θ, -x sin θ + z cos θ). In our frame that is
  a rotation by -radians(θ) of the asset's (x, z) plane, so the asset's forward +z points to
  (sin θ, cos θ) in our x-y plane. Dining chairs face their table with this rule; with the
  mirrored rule they do not (tested).
* **Boxes and the front axis**: the asset table gives the asset-frame bounding box
  ``bbox_xyz_m = [x, y(height), z]``. ProcTHOR assets face their own +z (Unity's forward: a
  chair's seat, a sofa's seat, a tv's screen, a bed's foot end point that way), while our mesh
  builders (:mod:`semnav.sim.meshes`) put an object's front on its **local +x**. So an object's
  local +x is the asset's +z and its local +y the asset's -x: our size is ``(length, width, height)
  = (bbox z, bbox x, bbox y)`` and the yaw is that of the asset's forward, **yaw = pi/2 -
  radians(θ)** (the same rule as the agent's, below). The footprint is the same rectangle as with
  local x = asset x at yaw -radians(θ); only which side is the front changes. ``position`` is the
  box centre, so ``position.y`` becomes the centre height. Objects tilted about x or z (e.g. a
  baseball bat lying on the floor) keep the yaw and get the extents of their tilted box in the
  yawed frame (Unity Euler order: z, then x, then y).
* **Agent start**: Unity's forward is +z, so ``metadata.agent.rotation.y = θ`` faces (sin θ, cos θ):
  **yaw = pi/2 - radians(θ)**.
* **Walls**: each ProcTHOR wall face (``wall|ROOM|...`` once per room, ``wall|exterior|...`` on the
  outside) becomes one :class:`Wall` of thickness :attr:`ProcTHORConfig.wall_face_thickness`,
  lying on its own side of the boundary: into its room for a room face, away from every room for an
  exterior face. The two faces of a boundary thus make one wall of twice that thickness centred on
  the boundary (0.1 m by default, the size of AI2-THOR's own wall collider). ``empty`` walls (open
  room connections) produce no geometry. A wall's start and end are its two lowest polygon
  corners in polygon order (AI2-THOR's ``p0``, ``p1``).
* **Holes**: ``holePolygon`` x is the offset along ``wall0`` from its ``p0``, y the height. The hole
  is cut through both faces (``wall0`` and ``wall1``), so a door is a passage. Doors become
  :class:`Opening` ``kind="door"`` with ``rooms=(room0, room1)``; windows ``kind="window"`` with
  their sill height as ``bottom``. Door meshes (frames, leaves) are ignored: a door is an open
  passage. Doors to the outside (``room0 == room1``, ``wall1`` exterior; closed in the data) are
  not cut: the house stays closed.
* **Categories**: :data:`PROCTHOR_CATEGORY` maps every objectType of ProcTHOR's asset database;
  a type missing from it becomes ``"other"``.
* **Rooms**: ``Kitchen``/``LivingRoom``/``Bedroom``/``Bathroom`` -> ``kitchen``/``living_room``/
  ``bedroom``/``bathroom``; ``DiningRoom``/``Office``/``Hallway``/``Corridor`` -> ``dining_room``/
  ``office``/``hallway``/``hallway``; any other roomType becomes ``living_room`` with a note in
  :attr:`LoadResult.problems`.

Input problems never crash a load: a malformed house is reported (file, line, field) and skipped;
an unknown assetId skips that object, with one warning per file giving the count. A bad object (a
missing or ill-typed field, a non-finite coordinate, a box reaching more than
:data:`~semnav.sim.house.FLOOR_TOLERANCE_M` below the floor) is skipped on its own, with a warning
citing its place in the source file (``objects[3].children[1]``) and its id; the house loads
without it, and its children (which carry their own world positions) are still read. A bad
``metadata.agent`` start drops the start (the sampler draws one), not the house.
"""

from __future__ import annotations

import gzip
import json
import logging
import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
import shapely.errors
from numpy.typing import NDArray
from scipy.sparse import coo_array, csgraph
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from semnav._compat import strict_zip
from semnav.datatypes import Pose2D, wrap_angle
from semnav.errors import ConfigError, HouseValidationError, ProcTHORFormatError
from semnav.sim.house import FLOOR_TOLERANCE_M, House, HouseObject, Opening, Room, Wall

logger = logging.getLogger(__name__)

XYZ = tuple[float, float, float]


# --------------------------------------------------------------------------------------- tables
ROOM_TYPE: Mapping[str, str] = MappingProxyType(
    {
        "Kitchen": "kitchen",
        "LivingRoom": "living_room",
        "Bedroom": "bedroom",
        "Bathroom": "bathroom",
        "DiningRoom": "dining_room",
        "Office": "office",
        "Hallway": "hallway",
        "Corridor": "hallway",
    }
)
"""ProcTHOR roomType -> our room type. Others fall back to ``living_room`` (with a note)."""

FALLBACK_ROOM_TYPE = "living_room"

PROCTHOR_CATEGORY: Mapping[str, str] = MappingProxyType(
    {
        # targets
        "Bed": "bed",
        "Sofa": "sofa",
        "Chair": "chair",
        "ArmChair": "chair",
        "Toilet": "toilet",
        "Television": "tv_monitor",
        "HousePlant": "plant",
        # our older distractor and structure categories
        "DiningTable": "table",
        "SideTable": "table",
        "CoffeeTable": "coffee_table",
        "CounterTop": "counter",
        "Fridge": "refrigerator",
        "Sink": "sink",
        "SinkBasin": "sink",
        "Shelf": "shelf",
        "ShelvingUnit": "shelf",
        "Desk": "desk",
        "Dresser": "dresser",
        "Bathtub": "bathtub",
        "BathtubBasin": "bathtub",
        "StoveBurner": "stove",
        "Cabinet": "cabinet",
        "FloorLamp": "lamp",
        "DeskLamp": "lamp",
        "TVStand": "tv_stand",
        "WashingMachine": "washing_machine",
        "Doorway": "door_frame",
        "Doorframe": "door_frame",
        "Window": "window",
        # categories of their own (appended to DISTRACTOR_CATEGORIES for ProcTHOR)
        "AlarmClock": "alarm_clock",
        "AluminumFoil": "aluminum_foil",
        "Apple": "apple",
        "BaseballBat": "baseball_bat",
        "BasketBall": "basketball",
        "Blinds": "blinds",
        "Book": "book",
        "Boots": "boots",
        "Bottle": "bottle",
        "Bowl": "bowl",
        "Box": "box",
        "Bread": "bread",
        "ButterKnife": "butter_knife",
        "CD": "cd",
        "Candle": "candle",
        "Cart": "cart",
        "CellPhone": "cell_phone",
        "Cloth": "cloth",
        "ClothesDryer": "clothes_dryer",
        "CoffeeMachine": "coffee_machine",
        "CreditCard": "credit_card",
        "Cup": "cup",
        "Desktop": "desktop",
        "DishSponge": "dish_sponge",
        "DogBed": "dog_bed",
        "Dumbbell": "dumbbell",
        "Egg": "egg",
        "Faucet": "faucet",
        "Footstool": "footstool",
        "Fork": "fork",
        "GarbageBag": "garbage_bag",
        "GarbageCan": "garbage_can",
        "HandTowel": "hand_towel",
        "HandTowelHolder": "hand_towel_holder",
        "Kettle": "kettle",
        "KeyChain": "key_chain",
        "Knife": "knife",
        "Ladle": "ladle",
        "Laptop": "laptop",
        "LaundryHamper": "laundry_hamper",
        "Lettuce": "lettuce",
        "LightSwitch": "light_switch",
        "Microwave": "microwave",
        "Mug": "mug",
        "Newspaper": "newspaper",
        "Ottoman": "ottoman",
        "Painting": "painting",
        "Pan": "pan",
        "PaperTowelRoll": "paper_towel_roll",
        "Pen": "pen",
        "Pencil": "pencil",
        "PepperShaker": "pepper_shaker",
        "Pillow": "pillow",
        "Plate": "plate",
        "Plunger": "plunger",
        "Pot": "pot",
        "Potato": "potato",
        "RemoteControl": "remote_control",
        "RoomDecor": "room_decor",
        "Safe": "safe",
        "SaltShaker": "salt_shaker",
        "ScrubBrush": "scrub_brush",
        "ShowerCurtain": "shower_curtain",
        "ShowerHead": "shower_head",
        "SoapBar": "soap_bar",
        "SoapBottle": "soap_bottle",
        "Spatula": "spatula",
        "Spoon": "spoon",
        "SprayBottle": "spray_bottle",
        "Statue": "statue",
        "Stool": "stool",
        "TableTopDecor": "table_top_decor",
        "TeddyBear": "teddy_bear",
        "TennisRacket": "tennis_racket",
        "TissueBox": "tissue_box",
        "Toaster": "toaster",
        "ToiletPaper": "toilet_paper",
        "ToiletPaperHanger": "toilet_paper_hanger",
        "Tomato": "tomato",
        "Towel": "towel",
        "TowelHolder": "towel_holder",
        "VacuumCleaner": "vacuum_cleaner",
        "Vase": "vase",
        "Watch": "watch",
        "WateringCan": "watering_can",
        "WineBottle": "wine_bottle",
    }
)
"""ProcTHOR objectType -> semnav category (every objectType of ProcTHOR's asset database)."""

FALLBACK_CATEGORY = "other"


def category_of(object_type: str) -> str:
    """Our category for a ProcTHOR objectType (``"other"`` when the type is unknown).

    >>> category_of("ArmChair"), category_of("Television"), category_of("Spaceship")
    ('chair', 'tv_monitor', 'other')
    """
    return PROCTHOR_CATEGORY.get(object_type, FALLBACK_CATEGORY)


# ------------------------------------------------------------------------------------ asset table
@dataclass(frozen=True)
class AssetInfo:
    """Size and type of one ProcTHOR asset.

    Attributes:
        object_type: ProcTHOR objectType (e.g. ``"Bed"``).
        bbox: (x, y, z) extents in metres in the asset's own Unity frame (y is the height).
    """

    object_type: str
    bbox: XYZ


@dataclass(frozen=True)
class AssetTable:
    """assetId -> :class:`AssetInfo` (read-only mapping), with the file it came from."""

    assets: Mapping[str, AssetInfo]
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "assets", MappingProxyType(dict(self.assets)))

    def __len__(self) -> int:
        return len(self.assets)

    def __contains__(self, asset_id: object) -> bool:
        return asset_id in self.assets

    def __getitem__(self, asset_id: str) -> AssetInfo:
        return self.assets[asset_id]


def _open_text(path: Path) -> Any:
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="utf-8")
    return path.open("r", encoding="utf-8")


def _positive_xyz(values: Any) -> XYZ | None:
    """Three finite positive numbers as a tuple, or None if ``values`` is not that."""
    if not isinstance(values, (list, tuple)) or len(values) != 3:
        return None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return None
    xyz = (float(values[0]), float(values[1]), float(values[2]))
    if not all(math.isfinite(v) and v > 0 for v in xyz):
        return None
    return xyz


_ASSET_FORMATS = ("the reduced table {assetId: {objectType, bbox_xyz_m: [x, y, z]}} or procthor's "
                  "asset-database.json {objectType: [{assetId, boundingBox: {x, y, z}}, ...]}")


def load_asset_sizes(path: str | os.PathLike[str]) -> AssetTable:
    """Read an asset-size table.

    Two layouts are accepted (optionally gzipped):

    * the reduced table, ``{assetId: {"objectType": str, "bbox_xyz_m": [x, y, z]}}``
      (``shared/data/procthor/asset_sizes.json``);
    * ProcTHOR's own ``asset-database.json``, ``{objectType: [{"assetId": str,
      "boundingBox": {"x", "y", "z"}, ...}, ...]}``, as shipped in AI2's ``procthor`` package
      (``procthor/databases/``; found by :func:`semnav.sim.procthor_packages.default_asset_sizes`).
      Its other keys (materials, scenes, split, states, ...) are ignored.

    The layout is told by the values: all lists (asset database) or all objects (reduced table).

    Extents are metres in the asset frame, y up.

    Raises:
        ProcTHORFormatError: the file cannot be read, is in neither layout, or an entry is malformed (names
            the entry and field).
    """
    p = Path(path)
    try:
        with _open_text(p) as f:
            data = json.load(f)
    except (OSError, EOFError) as e:
        raise ProcTHORFormatError(f"{p}: cannot read the asset table ({e})") from e
    except json.JSONDecodeError as e:
        raise ProcTHORFormatError(f"{p}: line {e.lineno}: not valid JSON ({e.msg})") from e
    if not isinstance(data, dict) or not data:
        raise ProcTHORFormatError(f"{p}: not an asset table: expected a non-empty JSON object, {_ASSET_FORMATS}")
    layout = list if isinstance(next(iter(data.values())), list) else dict
    odd = next((k for k, v in data.items() if not isinstance(v, layout)), None)
    if odd is not None:
        want = "a list" if layout is list else "an object"
        raise ProcTHORFormatError(f"{p}: not an asset table: {odd!r} holds a {type(data[odd]).__name__}, not {want} "
                                  f"(expected {_ASSET_FORMATS})")
    assets: dict[str, AssetInfo] = {}
    if layout is list:  # ProcTHOR asset-database.json
        for otype, entries in data.items():
            for i, entry in enumerate(entries):
                where = f"{p}: {otype}[{i}]"
                if not isinstance(entry, dict) or not isinstance(entry.get("assetId"), str):
                    raise ProcTHORFormatError(f"{where}.assetId: missing or not a string")
                bb = entry.get("boundingBox")
                xyz = _positive_xyz([bb.get(k) for k in "xyz"]) if isinstance(bb, dict) else None
                if xyz is None:
                    raise ProcTHORFormatError(f"{where}.boundingBox: needs positive numbers x, y, z, got {bb!r}")
                assets[entry["assetId"]] = AssetInfo(str(entry.get("objectType", otype)), xyz)
    else:
        for aid, entry in data.items():
            if not isinstance(entry, dict) or not isinstance(entry.get("objectType"), str):
                raise ProcTHORFormatError(f"{p}: {aid}.objectType: missing or not a string")
            xyz = _positive_xyz(entry.get("bbox_xyz_m"))
            if xyz is None:
                raise ProcTHORFormatError(
                    f"{p}: {aid}.bbox_xyz_m: needs three positive numbers [x, y, z], got {entry.get('bbox_xyz_m')!r}"
                )
            assets[aid] = AssetInfo(entry["objectType"], xyz)
    return AssetTable(assets, source=str(p))


# ------------------------------------------------------------------------------------------ config
@dataclass(frozen=True)
class ProcTHORConfig:
    """How ProcTHOR houses are converted.

    Attributes:
        wall_face_thickness: metres of each wall face, on its own side of the boundary (two faces
            make a wall twice as thick, centred on the boundary). ProcTHOR puts furniture 2.5 cm
            from the boundary, so with the default the backs of furniture reach 2.5 cm into walls.
        min_object_size: objects whose largest bounding-box side is below this (metres) are skipped.
        room_tolerance: metres; an object whose centre is this close to a room counts as in it.
        include_children: also load the objects standing on other objects (``children``).

    Raises:
        ConfigError: a non-positive wall thickness or a negative size or tolerance.
    """

    wall_face_thickness: float = 0.05
    min_object_size: float = 0.05
    room_tolerance: float = 0.05
    include_children: bool = True

    def __post_init__(self) -> None:
        if not self.wall_face_thickness > 0:
            raise ConfigError(f"wall_face_thickness must be positive, got {self.wall_face_thickness}")
        if self.min_object_size < 0 or self.room_tolerance < 0:
            raise ConfigError("min_object_size and room_tolerance must be >= 0")


@dataclass(frozen=True)
class LoadResult:
    """What :func:`load_houses` read.

    Attributes:
        houses: the houses that loaded and validated, in file order.
        problems: readable messages ``"<file>:<line>: ..."`` for houses skipped (malformed or
            invalid) and for notes on loaded houses (objects dropped, fallbacks taken).
        skipped_unknown_assets: objects skipped because their assetId is not in the asset table.
        skipped_small: objects skipped as smaller than :attr:`ProcTHORConfig.min_object_size`.
        unknown_asset_ids: the distinct unknown assetIds, sorted.
        skipped_bad_objects: objects skipped as malformed or invalid (each also in ``problems``,
            with its source index and id, and logged as a warning).
    """

    houses: tuple[House, ...]
    problems: tuple[str, ...] = ()
    skipped_unknown_assets: int = 0
    skipped_small: int = 0
    unknown_asset_ids: tuple[str, ...] = ()
    skipped_bad_objects: int = 0


# -------------------------------------------------------------------------------- field access
_GEOMETRY_ERRORS: tuple[type[Exception], ...] = (shapely.errors.GEOSException, ValueError)
"""What shapely and numpy raise on geometry they cannot use while a house is converted (before
:meth:`House.validate` can name the problem); the house is reported as invalid and skipped."""


class _FieldError(Exception):
    """A missing or ill-typed field inside one house (turned into a ProcTHORFormatError)."""

    def __init__(self, fld: str, problem: str) -> None:
        super().__init__(f"field {fld}: {problem}")
        self.field = fld
        self.problem = problem


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict):
        raise _FieldError(where, f"expected an object, got {type(d).__name__}")
    if key not in d:
        raise _FieldError(f"{where}.{key}" if where else key, "missing")
    return d[key]


def _num(d: Any, key: str, where: str) -> float:
    v = _get(d, key, where)
    try:
        ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
    except OverflowError:  # an integer too large for a float
        ok = False
    if not ok:
        raise _FieldError(f"{where}.{key}" if where else key, f"expected a finite number, got {_short(v)}")
    return float(v)


def _short(v: Any, limit: int = 80) -> str:
    """``repr(v)``, cut to ``limit`` characters (messages quote values from untrusted files)."""
    r = repr(v)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _list(d: Any, key: str, where: str, default: list[Any] | None = None) -> list[Any]:
    if default is not None and (not isinstance(d, dict) or d.get(key) is None):
        return default
    v = _get(d, key, where)
    if not isinstance(v, list):
        raise _FieldError(f"{where}.{key}" if where else key, f"expected a list, got {type(v).__name__}")
    return v


def _str(d: Any, key: str, where: str) -> str:
    v = _get(d, key, where)
    if not isinstance(v, str):
        raise _FieldError(f"{where}.{key}" if where else key, f"expected a string, got {_short(v)}")
    return v


def _point(d: Any, where: str) -> tuple[float, float, float]:
    """A ProcTHOR {x, y, z} point in Unity coordinates."""
    return _num(d, "x", where), _num(d, "y", where), _num(d, "z", where)


# --------------------------------------------------------------------------------- geometry
def _rot_x(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(a: float) -> NDArray[np.float64]:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def object_box(bbox: XYZ, rotation_deg: XYZ) -> tuple[XYZ, float]:
    """Our box size and yaw for an asset box under a Unity rotation, front on local +x.

    Args:
        bbox: (x, y, z) asset-frame extents in metres, Unity axes (y up); the asset faces +z.
        rotation_deg: Unity Euler angles (x, y, z) in degrees, applied z, then x, then y.

    Returns:
        ``((length, width, height), yaw)``: extents in metres along our local x (the asset's
        forward +z), local y (the asset's -x) and z, and the yaw in radians (CCW from world +x) of
        the local x axis, i.e. the direction the object faces. Without tilt the size is
        ``(bbox z, bbox x, bbox y)`` and ``yaw = pi/2 - radians(rotation y)``.

    A tv 1.2 m wide and 0.1 m deep at rotation.y 90 faces world +x, its 1.2 m along local y:

    >>> size, yaw = object_box((1.2, 0.7, 0.1), (0.0, 90.0, 0.0))
    >>> size, round(math.degrees(yaw), 6)
    ((0.1, 1.2, 0.7), 0.0)
    """
    rx, ry, rz = (math.radians(a) for a in rotation_deg)
    half = np.asarray(bbox, dtype=np.float64)
    if abs(math.sin(rx)) < 1e-9 and abs(math.sin(rz)) < 1e-9:
        ext = half  # upright (or upside down): extents unchanged, exact
    else:
        tilt = _rot_x(rx) @ _rot_z(rz)  # Unity Euler: z first, then x (the yaw comes last)
        ext = np.abs(tilt) @ half
    return (float(ext[2]), float(ext[0]), float(ext[1])), wrap_angle(math.pi / 2.0 - ry)


def agent_yaw(rotation_y_deg: float) -> float:
    """Our yaw (radians, CCW from +x) of a ProcTHOR agent whose Unity rotation.y is given.

    Unity's forward is +z, rotated towards +x by positive angles, so the agent faces
    (sin θ, cos θ) in our x-y plane.

    >>> round(agent_yaw(0.0), 6), round(agent_yaw(90.0), 6), round(agent_yaw(270.0), 6)
    (1.570796, 0.0, -3.141593)
    """
    return wrap_angle(math.pi / 2.0 - math.radians(rotation_y_deg))


def _wall_base(wall: Any, where: str) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """(p0, p1) in our x-y metres and height of a ProcTHOR wall (AI2-THOR's rule: the two lowest
    corners of the polygon, in polygon order)."""
    poly = _list(wall, "polygon", where)
    if len(poly) < 3:
        raise _FieldError(f"{where}.polygon", f"needs at least 3 corners, has {len(poly)}")
    pts = [_point(q, f"{where}.polygon[{k}]") for k, q in enumerate(poly)]
    order = sorted(range(len(pts)), key=lambda k: pts[k][1])  # stable: ties keep polygon order
    a, b = pts[order[0]], pts[order[1]]
    height = max(q[1] for q in pts) - min(q[1] for q in pts)
    return np.array([a[0], a[2]]), np.array([b[0], b[2]]), height


@dataclass
class _Face:
    """One wall face while a house is built (mutable scratch, never escapes this module)."""

    id: str
    p0: NDArray[np.float64]
    p1: NDArray[np.float64]
    height: float
    room_id: str
    exterior: bool
    openings: list[Opening] = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))

    @property
    def unit(self) -> NDArray[np.float64]:
        return (self.p1 - self.p0) / max(self.length, 1e-12)

    def offset_of(self, xy: NDArray[np.float64]) -> float:
        return float((xy - self.p0) @ self.unit)


@dataclass
class _Counters:
    unknown: list[str] = field(default_factory=list)
    small: int = 0
    notes: list[str] = field(default_factory=list)
    bad_objects: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------------- conversion
def _rooms(data: Any, counters: _Counters) -> list[Room]:
    rooms: list[Room] = []
    for i, r in enumerate(_list(data, "rooms", "")):
        where = f"rooms[{i}]"
        rid = _str(r, "id", where)
        rtype = _str(r, "roomType", where)
        ours = ROOM_TYPE.get(rtype)
        if ours is None:
            ours = FALLBACK_ROOM_TYPE
            counters.notes.append(f"{where} ({rid}): unknown roomType {rtype!r} loaded as {ours!r}")
        pts = [_point(q, f"{where}.floorPolygon[{k}]") for k, q in enumerate(_list(r, "floorPolygon", where))]
        xy = [(p[0], p[2]) for p in pts]
        if len(xy) > 1 and xy[0] == xy[-1]:
            xy = xy[:-1]
        if len(xy) < 3:  # shapely cannot build the polygon the conversion uses before House.validate
            raise _FieldError(f"{where}.floorPolygon", f"needs at least 3 corners, has {len(xy)}")
        rooms.append(Room(rid, ours, tuple(xy)))
    return rooms


def _faces(data: Any) -> dict[str, _Face]:
    faces: dict[str, _Face] = {}
    for i, w in enumerate(_list(data, "walls", "")):
        where = f"walls[{i}]"
        wid = _str(w, "id", where)
        if w.get("empty"):
            continue  # an open connection between rooms: no geometry
        p0, p1, height = _wall_base(w, where)
        rid = w.get("roomId") if isinstance(w.get("roomId"), str) else ""
        faces[wid] = _Face(wid, p0, p1, height, rid, wid.startswith("wall|exterior"))
    return faces


def _face_wall(face: _Face, shapes: dict[str, Polygon], thickness: float) -> Wall:
    """The face as a Wall of ``thickness`` shifted onto its own side of the boundary."""
    u = face.unit
    n = np.array([-u[1], u[0]])
    mid = (face.p0 + face.p1) / 2.0
    probe = Point(*(mid + n * 0.05))
    own = shapes.get(face.room_id)
    if face.exterior:
        inside = any(s.covers(probe) for s in shapes.values())
        side = -1.0 if inside else 1.0  # away from every room
    elif own is not None:
        side = 1.0 if own.covers(probe) else -1.0  # into its own room
    else:
        side = 1.0 if any(s.covers(probe) for s in shapes.values()) else -1.0
    shift = n * side * thickness / 2.0
    start, end = face.p0 + shift, face.p1 + shift
    return Wall(
        id=face.id,
        start=(float(start[0]), float(start[1])),
        end=(float(end[0]), float(end[1])),
        thickness=thickness,
        height=face.height if face.height > 0 else 2.5,
        openings=tuple(sorted(face.openings, key=lambda o: o.start)),
        rooms=(face.room_id,) if face.room_id else (),
    )


def _cut_holes(data: Any, faces: dict[str, _Face], counters: _Counters) -> None:
    for key, kind in (("doors", "door"), ("windows", "window")):
        for i, h in enumerate(_list(data, key, "", default=[])):
            where = f"{key}[{i}]"
            hid = _str(h, "id", where)
            wall0 = _str(h, "wall0", where)
            wall1 = h.get("wall1") if isinstance(h.get("wall1"), str) else ""
            room0 = h.get("room0") if isinstance(h.get("room0"), str) else ""
            room1 = h.get("room1") if isinstance(h.get("room1"), str) else ""
            hole = _list(h, "holePolygon", where)
            if len(hole) < 2:
                raise _FieldError(f"{where}.holePolygon", f"needs two corners, has {len(hole)}")
            c0 = _point(hole[0], f"{where}.holePolygon[0]")
            c1 = _point(hole[1], f"{where}.holePolygon[1]")
            x0, x1 = sorted((c0[0], c1[0]))
            y0, y1 = sorted((c0[1], c1[1]))
            if kind == "door" and (room0 == room1 or wall1.startswith("wall|exterior")):
                continue  # the front door: kept closed so that the house stays closed
            base = faces.get(wall0)
            if base is None:
                raise _FieldError(f"{where}.wall0", f"no wall with id {wall0!r} (or it is an empty wall)")
            a = base.p0 + base.unit * x0
            b = base.p0 + base.unit * x1
            rooms = (room0, room1) if kind == "door" else ()
            for wid in (wall0, wall1):
                face = faces.get(wid)
                if face is None:
                    continue
                s0, s1 = sorted((face.offset_of(a), face.offset_of(b)))
                s0, s1 = max(s0, 0.0), min(s1, face.length)
                if s1 - s0 < 1e-3 or y1 - y0 < 1e-3:
                    counters.notes.append(f"{where} ({hid}): hole misses wall {wid}; not cut there")
                    continue
                face.openings.append(Opening(hid, kind, s0, s1, max(y0, 0.0), y1, rooms))  # type: ignore[arg-type]


def _objects(
    data: Any, assets: AssetTable, shapes: dict[str, Polygon], config: ProcTHORConfig, counters: _Counters
) -> list[HouseObject]:
    out: list[HouseObject] = []
    room_items = list(shapes.items())

    def room_of(x: float, y: float) -> str | None:
        p = Point(x, y)
        best, dist = None, math.inf
        for rid, s in room_items:
            if s.covers(p):
                return rid
            d = s.distance(p)
            if d < dist:
                best, dist = rid, d
        return best if dist <= config.room_tolerance else None

    def skip(where: str, o: Any, problem: str, what: str = "object") -> None:
        oid = o.get("id") if isinstance(o, dict) else None
        label = f"id {_short(oid)}" if oid is not None else "no id"
        counters.bad_objects.append(f"{where} ({label}): {what} skipped: {problem}")

    def convert(o: Any, where: str) -> HouseObject | None:
        """The object at ``where`` (None: skipped and counted); raises _FieldError if malformed."""
        oid = _str(o, "id", where)
        aid = _str(o, "assetId", where)
        pos = _point(_get(o, "position", where), f"{where}.position")
        rot_d = o.get("rotation")
        rot = _point(rot_d, f"{where}.rotation") if rot_d is not None else (0.0, 0.0, 0.0)
        info = assets.assets.get(aid)
        if info is None:
            counters.unknown.append(aid)
            return None
        if max(info.bbox) < config.min_object_size:
            counters.small += 1
            return None
        size, yaw = object_box(info.bbox, rot)
        x, y, z = pos[0], pos[2], pos[1]
        if not all(math.isfinite(v) for v in (*size, yaw)) or min(size) <= 0.0:
            raise _FieldError(f"{where}.rotation", f"gives a degenerate box {size} (yaw {yaw})")
        bottom = z - size[2] / 2.0
        if bottom < -FLOOR_TOLERANCE_M:
            raise _FieldError(f"{where}.position.y", f"box bottom at {bottom:.3f} m is below the floor "
                                                     f"(more than {FLOOR_TOLERANCE_M} m)")
        rid = room_of(x, y)
        if rid is None:
            counters.notes.append(f"{where} ({oid}, {aid}): centre ({x:.2f}, {y:.2f}) outside every room; skipped")
            return None
        return HouseObject(
            instance_id=len(out) + 1,
            category=category_of(info.object_type),
            center=(x, y, z),
            size=size,
            yaw=yaw,
            room_id=rid,
            name=f"{oid}/{aid}",
        )

    def visit(o: Any, where: str) -> None:
        if not isinstance(o, dict):
            skip(where, o, f"expected an object, got {type(o).__name__}")
            return
        try:
            obj = convert(o, where)
        except _FieldError as e:
            skip(where, o, str(e))
            obj = None
        if obj is not None:
            out.append(obj)
        if config.include_children:
            try:
                children = _list(o, "children", where, default=[])
            except _FieldError as e:
                skip(f"{where}.children", o, str(e), "children")
                return
            for k, c in enumerate(children):
                visit(c, f"{where}.children[{k}]")

    for i, o in enumerate(_list(data, "objects", "", default=[])):
        visit(o, f"objects[{i}]")
    return out


def _agent(data: Any) -> Pose2D | None:
    meta = data.get("metadata") if isinstance(data, dict) else None
    agent = meta.get("agent") if isinstance(meta, dict) else None
    if agent is None:
        return None
    pos = _point(_get(agent, "position", "metadata.agent"), "metadata.agent.position")
    rot = _get(agent, "rotation", "metadata.agent")
    return Pose2D(pos[0], pos[2], agent_yaw(_num(rot, "y", "metadata.agent.rotation")))


def _convert(
    data: Any, assets: AssetTable, house_id: str, config: ProcTHORConfig, source: str
) -> tuple[House, _Counters]:
    counters = _Counters()
    if not isinstance(data, dict):
        raise _FieldError("(house)", f"expected a JSON object, got {type(data).__name__}")
    rooms = _rooms(data, counters)
    shapes = {r.id: r.shape() for r in rooms}
    faces = _faces(data)
    _cut_holes(data, faces, counters)
    walls = tuple(_face_wall(f, shapes, config.wall_face_thickness) for f in faces.values())
    objects = tuple(_objects(data, assets, shapes, config, counters))
    try:
        start = _agent(data)
    except _FieldError as e:
        counters.notes.append(f"metadata.agent: {e}; start dropped")
        start = None
    if start is not None and not any(s.covers(Point(start.x, start.y)) for s in shapes.values()):
        counters.notes.append(f"metadata.agent: start ({start.x:.2f}, {start.y:.2f}) outside every room; dropped")
        start = None
    house = House(id=house_id, rooms=tuple(rooms), walls=walls, objects=objects, agent_start=start, source=source)
    return house, counters


def house_from_procthor(
    data: Mapping[str, Any],
    assets: AssetTable,
    house_id: str = "procthor",
    config: ProcTHORConfig = ProcTHORConfig(),
    source: str = "",
) -> House:
    """Convert one parsed ProcTHOR house (a JSON object) into a validated :class:`House`.

    Objects with unknown assetIds are skipped silently here (:func:`load_houses` counts them);
    malformed or invalid objects are skipped with a warning naming their source index and id.

    Raises:
        ProcTHORFormatError: a field is missing or ill-typed (the message names it).
        HouseValidationError: the converted house is invalid.
    """
    try:
        house, counters = _convert(data, assets, house_id, config, source)
    except _FieldError as e:
        raise ProcTHORFormatError(f"house {house_id!r}: {e}") from None
    except _GEOMETRY_ERRORS as e:
        raise HouseValidationError(house_id, "(house)", f"cannot be converted ({type(e).__name__}: {e})") from None
    for msg in counters.bad_objects:
        logger.warning("house %r: %s", house_id, msg)
    return house.validate()


# ------------------------------------------------------------------------------------- loading
def _house_lines(path: Path) -> Iterator[tuple[str, int | None, str]]:
    """(label for messages, line number or None, JSON text) per house in ``path``."""
    name = path.name
    if name.endswith((".jsonl", ".jsonl.gz")):
        with _open_text(path) as f:
            for lineno, line in enumerate(f, start=1):
                if line.strip():
                    yield f"{path}:{lineno}", lineno, line
    else:
        with _open_text(path) as f:
            yield str(path), None, f.read()


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".jsonl.gz", ".json.gz", ".jsonl", ".json", ".gz"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


def load_houses(
    path: str | os.PathLike[str],
    asset_sizes: AssetTable | str | os.PathLike[str],
    config: ProcTHORConfig = ProcTHORConfig(),
    strict: bool = False,
) -> LoadResult:
    """Load every ProcTHOR house in a file.

    Args:
        path: ``.jsonl.gz`` or ``.jsonl`` (one house per line), or ``.json`` / ``.json.gz`` holding
            one house (or a JSON list of houses).
        asset_sizes: an :class:`AssetTable` or the path of one (see :func:`load_asset_sizes`).
        config: conversion options.
        strict: raise on the first malformed or invalid house instead of skipping it.

    Returns:
        A :class:`LoadResult`. House ids are ``"<file stem>#<line>"`` for JSON-lines files (the
        1-based line number), ``"<file stem>"`` for a single house and ``"<file stem>#<index>"``
        (0-based) for a JSON list.

    Raises:
        ProcTHORFormatError: the file cannot be read; no house loaded; or (``strict``) any house
            is malformed or invalid. Messages name the file, the line and the field.
    """
    p = Path(path)
    assets = asset_sizes if isinstance(asset_sizes, AssetTable) else load_asset_sizes(asset_sizes)
    stem = _stem(p)
    houses: list[House] = []
    problems: list[str] = []
    unknown: list[str] = []
    small = 0
    bad_objects = 0

    def fail(msg: str) -> None:
        if strict:
            raise ProcTHORFormatError(msg)
        logger.warning("%s", msg)
        problems.append(msg)

    def take(label: str, hid: str, data: Any) -> None:
        nonlocal small, bad_objects
        try:
            house, counters = _convert(data, assets, hid, config, label)
            house.validate()
        except _FieldError as e:
            fail(f"{label}: {e}")
            return
        except HouseValidationError as e:
            fail(f"{label}: invalid after conversion: {e}")
            return
        except _GEOMETRY_ERRORS as e:
            fail(f"{label}: cannot be converted ({type(e).__name__}: {e})")
            return
        houses.append(house)
        unknown.extend(counters.unknown)
        small += counters.small
        bad_objects += len(counters.bad_objects)
        for msg in counters.bad_objects:
            logger.warning("%s: %s", label, msg)
        problems.extend(f"{label}: {n}" for n in counters.bad_objects)
        problems.extend(f"{label}: {n}" for n in counters.notes)

    try:
        for label, lineno, text in _house_lines(p):
            try:
                data = json.loads(text)
            except json.JSONDecodeError as e:
                fail(f"{label}: not valid JSON ({e.msg} at column {e.colno})")
                continue
            if lineno is None and isinstance(data, list):
                for k, item in enumerate(data):
                    take(f"{label}[{k}]", f"{stem}#{k}", item)
            else:
                take(label, stem if lineno is None else f"{stem}#{lineno}", data)
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise ProcTHORFormatError(f"{p}: cannot read ({e})") from e

    if unknown:
        distinct = sorted(set(unknown))
        logger.warning(
            "%s: skipped %d objects whose assetId is not in the asset table %s (%d distinct, e.g. %s)",
            p, len(unknown), assets.source or "(given)", len(distinct), ", ".join(distinct[:5]),
        )
    if not houses:
        detail = f"; first problem: {problems[0]}" if problems else ""
        raise ProcTHORFormatError(f"{p}: no house loaded ({len(problems)} problems){detail}")
    return LoadResult(
        houses=tuple(houses),
        problems=tuple(problems),
        skipped_unknown_assets=len(unknown),
        skipped_small=small,
        unknown_asset_ids=tuple(sorted(set(unknown))),
        skipped_bad_objects=bad_objects,
    )


# --------------------------------------------------------------------------------- room graph
def room_graph(house: House, min_gap: float = 0.5) -> dict[str, set[str]]:
    """Which rooms open into which: room id -> ids of the rooms reachable through one opening.

    Two rooms are linked where their floor polygons share a stretch of boundary at least
    ``min_gap`` metres long that no floor-level solid wall piece covers: a door hole, or a
    boundary without walls (ProcTHOR's ``empty`` walls). Furniture is ignored.

    Args:
        house: any house (not only ProcTHOR ones).
        min_gap: metres of free boundary needed for a link.

    Returns:
        Adjacency sets for every room id (rooms without links map to an empty set).
    """
    shapes = house.room_shapes()
    blockers = []
    for w in house.walls:
        p0 = np.asarray(w.start, dtype=np.float64)
        d = w.direction
        for s0, s1, z0, _z1 in w.solid_pieces():
            if z0 <= 0.05:
                seg = LineString([p0 + d * s0, p0 + d * s1])
                blockers.append(seg.buffer(w.thickness / 2.0 + 0.01, cap_style="flat"))
    blocked = unary_union(blockers) if blockers else None
    graph: dict[str, set[str]] = {r.id: set() for r in house.rooms}
    ids = [r.id for r in house.rooms]
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            if shapes[a].distance(shapes[b]) > 1e-6:
                continue
            shared = shapes[a].boundary.intersection(shapes[b].boundary)
            if shared.length < min_gap:
                continue
            free = shared.difference(blocked) if blocked is not None else shared
            parts = getattr(free, "geoms", [free])
            if any(g.length >= min_gap for g in parts if not g.is_empty):
                graph[a].add(b)
                graph[b].add(a)
    return graph


def connected_components(graph: Mapping[str, set[str]]) -> list[set[str]]:
    """Connected components of a symmetric adjacency mapping (every neighbour is a key), largest first.

    Ties in size are ordered by the components' sorted members.

    >>> [sorted(c) for c in connected_components({"a": {"b"}, "b": {"a"}, "c": set()})]
    [['a', 'b'], ['c']]
    """
    names = list(graph)
    index = {n: i for i, n in enumerate(names)}
    edges = np.array([(index[a], index[b]) for a in names for b in graph[a]], dtype=np.int64).reshape(-1, 2)
    adj = coo_array((np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])), shape=(len(names), len(names)))
    _, labels = csgraph.connected_components(adj, directed=False)
    comps: dict[int, set[str]] = {}
    for n, lab in strict_zip(names, labels.tolist()):
        comps.setdefault(lab, set()).add(n)
    return sorted(comps.values(), key=lambda c: (-len(c), sorted(c)))
