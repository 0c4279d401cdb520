"""Real scanned layouts from top-down semantic maps in the SemExp / PONI format (Gibson ObjectNav).

SemExp (Chaplot et al., NeurIPS 2020) and the methods built on it (PONI, L3MVN, ...) ship, per split, a
bz2-compressed pickle ``<split>_info.pbz2`` of top-down semantic maps and one episode file per scene,
``content/<scene>_episodes.json.gz``, side by side in the split's folder. This module reads both and
builds, per scene and floor, a :class:`~semnav.sim.house.House` (id ``"<scene>#<floor>"``) and our
:class:`~semnav.sim.episodes.EpisodeSpec` s on it. See ``docs/semmap.md`` for the whole story.

**The format.** ``{scene: {floor_id: {"floor_height": m, "sem_map": (16, H, W) 0/1, "origin": (2,) cm}}}``.
Cells are 5 cm. Channel 0 is the navigable floor (a speckled point sampling of the navigation mesh that
already keeps the agent's clearance from walls and objects), channels 1-6 the goal categories in SemExp's
order (chair, couch, potted plant, bed, toilet, tv; an episode's ``object_id`` is channel - 1), channels
7-15 other objects. A habitat position (x, y, z) (y up) lies in cell
``row = floor((x - origin[1] / 100) * 20)``, ``col = floor((z - origin[0] / 100) * 20)``.

**Frames.** Our world frame is x-y floor plane, z up (right-handed, yaw counter-clockwise from +x). A
habitat point (x, y, z) becomes ``(x, y, z)_ours = (z, x, y - floor_height)``: a cyclic permutation of the
axes, so a proper rotation (no mirror) that also makes the map array our occupancy grid as it is (rows
along +y, columns along +x): cell (row, col) covers world x in ``[origin[0] / 100 + col * 0.05, + 0.05)``
and y in ``[origin[1] / 100 + row * 0.05, + 0.05)``. A start rotation ``[w, x, y, z]`` (numpy-quaternion
order, a rotation about habitat's +y) turns the agent's forward -z into a habitat direction whose
``(z, x)`` components give our heading: for a pure rotation by θ about +y, **yaw = θ + π**.

**The built world** (one floor):

* navigable reference: channel 0 closed morphologically (dilation then erosion, ``closing_cells``);
* objects: one oriented box (``cv2.minAreaRect`` of the cells) per 8-connected component of each object
  channel with at least ``min_object_cells`` cells; heights from :data:`PLACEMENTS`; objects with a front
  (chair, sofa, bed, toilet, tv, appliances) turn it (local +x) towards the most open floor;
* walls: every cell whose centre lies farther than ``agent_radius + 0.025`` m from the closed channel 0
  and farther than ``object_clearance`` from every object cell, and every cell of a separator
  (:func:`separators`: the middle of a non-navigable strip parting navigable floor, such as a wall
  thinner than two radii plus channel 0's own clearance, or a pillar) that the other walls and the
  objects leave open to the robot (a separator piece with a cell farther than the radius plus half a
  cell from them all), object cells excepted; islands of
  fewer than ``min_wall_cells`` cells left out; decomposed into rectangles, each a
  :class:`~semnav.sim.house.Wall` of ``wall_height``. Channel 0 already keeps the agent's clearance, and
  our occupancy grid inflates every obstacle by the agent's radius again (a cell is navigable when its
  centre's distance to the nearest obstacle cell centre, less half a cell, exceeds the radius): putting the
  walls one radius beyond channel 0 makes the built world's navigable cells channel 0 again
  (:func:`navigable_agreement` measures it), where walls on channel 0's own edge would shrink it by a
  second radius. Where channel 0 keeps less clearance than our radius, a wall between two rooms lies
  nearer than a radius to both: the separators wall it (a leak through it would be worse than the
  navigable cells lost beside it). The band around objects keeps walls off their boxes (which may reach
  past their cells) and their sides in sight; it is thinner than a radius, so no navigable pocket appears
  there;
* one room (``living_room``, the map has no rooms) covering the floor's cells plus ``margin``; the ceiling
  is the rooms' wall height.

Everything the maps do not hold is approximated: see ``docs/semmap.md``.

**Loading untrusted pickles.** The info file is read with :class:`RestrictedUnpickler`: only the globals
numpy arrays and scalars need (numpy 1.x ``numpy.core`` and numpy 2 ``numpy._core`` names alike) and a few
builtin containers can be loaded; any other global is refused with a one-line
:class:`~semnav.errors.SemMapFormatError` naming the file and the global, so a pickle from the internet
cannot run code.
"""

from __future__ import annotations

import bz2
import dataclasses
import gzip
import hashlib
import io
import json
import logging
import math
import pickle
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from semnav.datatypes import wrap_angle
from semnav.errors import ConfigError, EpisodeSamplingError, SemMapFormatError, SemNavError
from semnav.sim.episodes import EpisodeSpec, HouseTask
from semnav.sim.house import House, HouseObject, Room, Wall
from semnav.sim.occupancy import OccupancyConfig, OccupancyGrid, build_occupancy

log = logging.getLogger(__name__)

CELL_M = 0.05
"""Side of a map cell, metres (SemExp: 20 cells a metre)."""

N_CHANNELS = 16
"""Channels of a SemExp Gibson map: navigable floor + 6 goal + 9 other categories."""

SEMEXP_GOALS: tuple[str, ...] = ("chair", "couch", "potted plant", "bed", "toilet", "tv")
"""SemExp's goal names in its ``object_id`` order (channel = object_id + 1)."""

SEMEXP_OTHERS: tuple[str, ...] = ("dining table", "oven", "sink", "refrigerator", "book", "clock", "vase", "cup",
                                  "bottle")
"""SemExp's names of channels 7-15."""

GOAL_CATEGORY: Mapping[str, str] = MappingProxyType({
    "chair": "chair", "couch": "sofa", "potted plant": "plant", "bed": "bed", "toilet": "toilet", "tv": "tv_monitor",
})
"""SemExp goal name -> our target category (our goal ids differ: chair 0, bed 1, plant 2, toilet 3, tv 4, sofa 5)."""

CHANNEL_CATEGORY: tuple[str, ...] = (
    "", "chair", "sofa", "plant", "bed", "toilet", "tv_monitor",
    "table", "stove", "sink", "refrigerator", "book", "alarm_clock", "vase", "cup", "bottle",
)
"""Our category of each map channel (channel 0, the floor, has none). SemExp's "clock" becomes our nearest
category, ``alarm_clock``; its "oven" our ``stove``; "dining table" our ``table``."""

EDGE_PULL = 0.1 * CELL_M
"""Metres by which a wall's or object's box edge on a cell edge is pulled in, so that the occupancy grid's
rasteriser, which fills every cell a polygon touches, fills the map's cells and no more."""

SEMMAP_SUFFIX = "_info.pbz2"
CONTENT_DIR = "content"
EPISODES_SUFFIX = "_episodes.json.gz"


# ------------------------------------------------------------------------------------ restricted pickle
def _latin1_encode(text: Any, encoding: str = "latin1") -> bytes:
    """``_codecs.encode`` as protocol-2 pickles of ``bytes`` call it, and nothing else."""
    if not isinstance(text, str) or encoding.replace("-", "").lower() not in ("latin1", "iso88591"):
        raise pickle.UnpicklingError(f"_codecs.encode is only allowed as bytes' latin-1 helper, got {encoding!r}")
    return text.encode("latin-1")


def _numpy_globals() -> dict[tuple[str, str], Any]:
    """The globals numpy arrays and scalars pickle to, under numpy 1.x and 2.x module names, mapped to this
    numpy's own objects (found from its reduce methods, so no module path is imported)."""
    reconstruct = np.zeros(1).__reduce__()[0]
    scalar = np.float64(0.0).__reduce__()[0]
    frombuffer = np.zeros(1).__reduce_ex__(5)[0]  # protocol 5: numpy.(_)core.numeric._frombuffer
    out: dict[tuple[str, str], Any] = {("numpy", "ndarray"): np.ndarray, ("numpy", "dtype"): np.dtype}
    for core in ("numpy.core", "numpy._core"):
        for mod in ("multiarray", "_multiarray_umath"):
            out[(f"{core}.{mod}", "_reconstruct")] = reconstruct
            out[(f"{core}.{mod}", "scalar")] = scalar
        out[(f"{core}.numeric", "_frombuffer")] = frombuffer
    return out


_BUILTINS: dict[str, Any] = {"set": set, "frozenset": frozenset, "bytearray": bytearray, "complex": complex}


class RestrictedUnpickler(pickle.Unpickler):
    """An unpickler that loads numpy arrays, numpy scalars and plain containers, and nothing else.

    ``find_class`` answers only the globals of :func:`_numpy_globals` (numpy's array reconstructor, its
    scalar helper, ``ndarray``, ``dtype``, protocol 5's ``_frombuffer``), a few builtin types and a latin-1
    stand-in for ``_codecs.encode`` (protocol 2's ``bytes``); every other global (``os.system``,
    ``builtins.eval``, any class with a ``__reduce__``) raises :class:`~semnav.errors.SemMapFormatError`
    naming the file and the global. Strings of Python 2 pickles are read as latin-1 (numpy's advice).

    Args:
        file: a binary file object holding the pickle.
        source: what to call the file in error messages.
    """

    def __init__(self, file: Any, source: str) -> None:
        super().__init__(file, encoding="latin1")
        self.source = source
        self._allowed = _numpy_globals()

    def find_class(self, module: str, name: str) -> Any:  # noqa: D102 - documented on the class
        obj = self._allowed.get((module, name))
        if obj is None and module in ("builtins", "__builtin__"):
            obj = _BUILTINS.get(name)
        if obj is None and (module, name) == ("_codecs", "encode"):
            obj = _latin1_encode
        if obj is None:
            raise SemMapFormatError(f"{self.source}: refused to load the pickled global {module}.{name}: a semantic-map "
                                    "file may hold only numpy arrays, numbers and containers")
        return obj

    def persistent_load(self, pid: Any) -> Any:  # noqa: D102
        raise SemMapFormatError(f"{self.source}: refused a pickled persistent id: not a semantic-map file")


def restricted_loads(data: bytes, source: str = "<bytes>") -> Any:
    """Unpickle ``data`` with :class:`RestrictedUnpickler`.

    Raises:
        SemMapFormatError: a refused global, or bytes that are not a complete pickle.
    """
    try:
        return RestrictedUnpickler(io.BytesIO(data), source).load()
    except SemMapFormatError:
        raise
    except Exception as e:  # noqa: BLE001 - any failure of a malformed pickle is one line
        raise SemMapFormatError(f"{source}: not a readable pickle ({type(e).__name__}: {e})") from None


# ------------------------------------------------------------------------------------------ the maps
@dataclass(frozen=True, eq=False)
class FloorMap:
    """One floor of one scene as an info file holds it.

    Attributes:
        scene: the scene name (Gibson's, e.g. ``"Collierville"``).
        floor: the floor id (the episodes' ``floor_id``).
        floor_height: metres, habitat's y of the floor.
        sem_map: (16, H, W) bool, 5 cm cells; row r, column c covers world y in
            ``[origin[1] + r * 0.05, ...)`` and x in ``[origin[0] + c * 0.05, ...)`` (see :attr:`origin`).
        origin_cm: (2,) the file's ``origin`` in centimetres: ``[z0, x0]`` of habitat's frame.
        source: the info file.
    """

    scene: str
    floor: int
    floor_height: float
    sem_map: NDArray[np.bool_]
    origin_cm: tuple[float, float]
    source: str = ""

    @property
    def house_id(self) -> str:
        """``"<scene>#<floor>"``."""
        return house_id(self.scene, self.floor)

    @property
    def origin(self) -> tuple[float, float]:
        """World (x, y) metres of the lower-left corner of cell (0, 0): ``(origin[0] / 100, origin[1] / 100)``."""
        return self.origin_cm[0] / 100.0, self.origin_cm[1] / 100.0

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) cells."""
        return int(self.sem_map.shape[1]), int(self.sem_map.shape[2])

    def cell_of(self, xy: NDArray[np.floating]) -> NDArray[np.int64]:
        """World (..., 2) metres -> (..., 2) (row, col) of the map cells holding them (may lie off the map)."""
        a = np.asarray(xy, dtype=np.float64)
        ox, oy = self.origin
        per_m = 1.0 / CELL_M  # 20.0 exactly: the README's ``* 20`` (a division by 0.05 rounds differently on cell edges)
        return np.stack([np.floor((a[..., 1] - oy) * per_m), np.floor((a[..., 0] - ox) * per_m)], axis=-1).astype(np.int64)

    def cell_centres(self, cells: NDArray[np.integer]) -> NDArray[np.float64]:
        """(..., 2) (row, col) -> (..., 2) world (x, y) metres of the cell centres."""
        c = np.asarray(cells, dtype=np.float64)
        ox, oy = self.origin
        return np.stack([ox + (c[..., 1] + 0.5) * CELL_M, oy + (c[..., 0] + 0.5) * CELL_M], axis=-1)


def house_id(scene: str, floor: int) -> str:
    """The house id of a scene's floor.

    >>> house_id("Collierville", 1)
    'Collierville#1'
    """
    return f"{scene}#{floor}"


def habitat_to_world(position: Sequence[float]) -> tuple[float, float]:
    """Our world (x, y) metres of a habitat position (x, y, z) (y up): ``(z, x)``.

    >>> habitat_to_world([1.0, 0.2, -3.0])
    (-3.0, 1.0)
    """
    return float(position[2]), float(position[0])


def habitat_yaw(rotation_wxyz: Sequence[float]) -> float:
    """Our heading (radians, CCW from world +x) of a SemExp start rotation ``[w, x, y, z]``.

    The agent looks along its -z; the quaternion turns that into a habitat direction (dx, dy, dz), our
    (dz, dx). A rotation by θ about +y gives θ + π.

    >>> round(habitat_yaw([1.0, 0.0, 0.0, 0.0]), 6), round(habitat_yaw([math.cos(0.25 * math.pi), 0, math.sin(0.25 * math.pi), 0]), 6)
    (-3.141593, -1.570796)

    Raises:
        ValueError: not four finite numbers, a zero quaternion, or one that points the agent straight up or down.
    """
    q = np.asarray(rotation_wxyz, dtype=np.float64).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"start_rotation must be four finite numbers [w, x, y, z], got {list(rotation_wxyz)}")
    n = float(np.linalg.norm(q))
    if n < 1e-9:
        raise ValueError("start_rotation is a zero quaternion")
    w, v = q[0] / n, q[1:] / n
    fwd = np.array([0.0, 0.0, -1.0])
    t = 2.0 * np.cross(v, fwd)
    d = fwd + w * t + np.cross(v, t)
    if math.hypot(d[0], d[2]) < 1e-6:
        raise ValueError(f"start_rotation {list(rotation_wxyz)} points the agent straight up or down")
    return wrap_angle(math.atan2(float(d[0]), float(d[2])))


def _read_bytes(path: Path) -> bytes:
    try:
        with bz2.open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        raise SemMapFormatError(f"{path}: no such file") from None
    except (OSError, EOFError, ValueError) as e:
        raise SemMapFormatError(f"{path}: not a readable bz2 file ({type(e).__name__}: {e})") from None


def _floor_entry(path: Path, scene: str, floor: Any, entry: Any) -> FloorMap:
    where = f"{path}: scene {scene!r} floor {floor!r}"
    if isinstance(floor, bool) or not isinstance(floor, (int, np.integer)):
        raise SemMapFormatError(f"{path}: scene {scene!r}: floor id {floor!r} is not an integer")
    if not isinstance(entry, dict):
        raise SemMapFormatError(f"{where}: expected a dict with floor_height, sem_map and origin, got {type(entry).__name__}")
    missing = [k for k in ("floor_height", "sem_map", "origin") if k not in entry]
    if missing:
        raise SemMapFormatError(f"{where}: missing {', '.join(missing)}")
    sem = entry["sem_map"]
    if not isinstance(sem, np.ndarray) or sem.ndim != 3:
        raise SemMapFormatError(f"{where}: sem_map must be a (16, H, W) array, got "
                                f"{getattr(sem, 'shape', type(sem).__name__)}")
    if sem.shape[0] != N_CHANNELS:
        raise SemMapFormatError(f"{where}: sem_map has {sem.shape[0]} channels, expected {N_CHANNELS} (navigable floor, "
                                "6 goal and 9 other categories)")
    if sem.shape[1] < 2 or sem.shape[2] < 2:
        raise SemMapFormatError(f"{where}: sem_map is {sem.shape[1]} x {sem.shape[2]} cells")
    if sem.dtype.kind not in "biuf" or (sem.dtype.kind == "f" and not np.all(np.isfinite(sem))):
        raise SemMapFormatError(f"{where}: sem_map must hold finite numbers, got dtype {sem.dtype}")
    origin = np.asarray(entry["origin"]).reshape(-1) if isinstance(entry["origin"], (np.ndarray, list, tuple)) else None
    if origin is None or origin.shape != (2,) or origin.dtype.kind not in "iuf" or not np.all(np.isfinite(origin)):
        raise SemMapFormatError(f"{where}: origin must be two finite numbers (centimetres), got {entry['origin']!r}")
    fh = entry["floor_height"]
    if isinstance(fh, bool) or not isinstance(fh, (int, float, np.number)) or not math.isfinite(float(fh)):
        raise SemMapFormatError(f"{where}: floor_height must be a finite number of metres, got {fh!r}")
    if not np.any(sem[0] > 0):
        raise SemMapFormatError(f"{where}: channel 0 (navigable floor) is empty")
    return FloorMap(scene=scene, floor=int(floor), floor_height=float(fh), sem_map=np.asarray(sem > 0.5),
                    origin_cm=(float(origin[0]), float(origin[1])), source=str(path))


def load_info(path: str | Path, scenes: Iterable[str] | None = None) -> dict[str, FloorMap]:
    """Read a SemExp ``<split>_info.pbz2`` (with :class:`RestrictedUnpickler`).

    Args:
        path: the info file.
        scenes: keep only these scenes (all if None).

    Returns:
        House id (``"<scene>#<floor>"``) -> :class:`FloorMap`, scenes sorted by name, floors by id.

    Raises:
        SemMapFormatError: unreadable (missing, truncated, not bz2, not a pickle), a refused global, a wrong
            structure, a missing channel or field, an unknown scene in ``scenes``; one line naming the file.
    """
    p = Path(path)
    data = restricted_loads(_read_bytes(p), str(p))
    if not isinstance(data, dict) or not data:
        raise SemMapFormatError(f"{p}: expected a non-empty dict {{scene: {{floor_id: {{...}}}}}}, got "
                                f"{type(data).__name__}")
    wanted = list(dict.fromkeys(scenes)) if scenes is not None else None
    if wanted is not None:
        unknown = [s for s in wanted if s not in data]
        if unknown:
            have = ", ".join(sorted(map(str, data))[:8])
            raise SemMapFormatError(f"{p}: no scene {unknown[0]!r} (the file has {have}{', ...' if len(data) > 8 else ''})")
    out: dict[str, FloorMap] = {}
    for scene in sorted(data, key=str):
        if wanted is not None and scene not in wanted:
            continue
        if not isinstance(scene, str):
            raise SemMapFormatError(f"{p}: scene name {scene!r} is not a string")
        floors = data[scene]
        if not isinstance(floors, dict) or not floors:
            raise SemMapFormatError(f"{p}: scene {scene!r}: expected a non-empty dict of floors, got {type(floors).__name__}")
        for floor in sorted(floors, key=lambda f: (str(type(f)), f)):
            fm = _floor_entry(p, scene, floor, floors[floor])
            out[fm.house_id] = fm
    return out


# ---------------------------------------------------------------------------------------- conversion
@dataclass(frozen=True)
class Placement:
    """How objects of one category stand in the built world.

    Attributes:
        height: box height, metres.
        long_axis: ``"x"``: the box's longer side is its local x (bed, toilet: length from head to foot);
            ``"y"``: its local y (sofa, tv: the front is a long side); ``""``: either.
        faces_floor: the object has a front (local +x), turned towards the most open floor.
        on_top: stands on the highest object whose cells it shares (a book on a table), else on the floor.
        raised_bottom: when most of its cells are navigable in channel 0, its box bottom (metres) instead of
            the floor (a wall-mounted tv, which does not block the robot); None: never raised.
        raised_height: box height when raised, metres.
    """

    height: float
    long_axis: str = ""
    faces_floor: bool = False
    on_top: bool = False
    raised_bottom: float | None = None
    raised_height: float = 0.6


PLACEMENTS: Mapping[str, Placement] = MappingProxyType({
    "chair": Placement(0.9, "", faces_floor=True),
    "sofa": Placement(0.8, "y", faces_floor=True),
    "plant": Placement(0.9),
    "bed": Placement(0.6, "x", faces_floor=True),
    "toilet": Placement(0.7, "x", faces_floor=True),
    # a floor-standing tv: screen on a foot and post, top at 1.05 m (the renderer draws the foot and post
    # for a tv that reaches the floor); over navigable floor it hangs on the wall, 1.1 to 1.7 m
    "tv_monitor": Placement(1.05, "y", faces_floor=True, raised_bottom=1.1, raised_height=0.6),
    "table": Placement(0.75),
    "stove": Placement(0.9, faces_floor=True),
    "sink": Placement(0.9, faces_floor=True),
    "refrigerator": Placement(1.8, faces_floor=True),
    "book": Placement(0.25, on_top=True),
    "alarm_clock": Placement(0.3, on_top=True),
    "vase": Placement(0.35, on_top=True),
    "cup": Placement(0.12, on_top=True),
    "bottle": Placement(0.3, on_top=True),
})
"""Category -> :class:`Placement` (heights are typical sizes; the maps hold none)."""


@dataclass(frozen=True)
class SemMapConfig:
    """How a semantic map becomes a house, and how its episodes are imported.

    Attributes:
        agent_radius: metres; walls start where a cell centre is farther than this plus half a cell from the
            closed channel 0. Channel 0 already keeps the agent's clearance; our occupancy grid inflates
            every obstacle by ``sim.agent_radius`` again, so with the two equal the built world's navigable
            cells are channel 0's. Keep it equal to ``sim.agent_radius`` (0.18, Habitat's).
        object_clearance: metres around every object cell kept free of walls (less than ``agent_radius``,
            so that no navigable pocket opens behind an object).
        closing_cells: radius in cells of the square closing (dilation, then erosion) of channel 0's
            point sampling (2: SemExp's 2-cell dilation, followed by the matching erosion).
        min_object_cells: connected components of an object channel with fewer cells are noise, dropped.
        min_wall_cells: solid islands (8-connected) of fewer cells are not made walls (specks between
            objects and channel 0's clearance band).
        separator_dot: cosine below which the directions to the nearest floor of two neighbouring cells
            make them a separator (:func:`separators`), walled even when it lies nearer than a radius to
            channel 0 (thin walls, pillars).
        wall_height: metres; walls and the ceiling.
        margin: metres of solid border kept around the floor's cells.
        snap_start: metres; an episode start off our navigable cells moves to the nearest navigable cell
            centre within this distance (counted in ``import.json``), else the episode is skipped.
        floor_tolerance: metres; an episode whose start height differs from its floor's ``floor_height``
            by more is skipped.

    Raises:
        ConfigError: a negative distance, a non-positive height, an object clearance not below the radius.
    """

    agent_radius: float = 0.18
    object_clearance: float = 0.10
    closing_cells: int = 2
    min_object_cells: int = 4
    min_wall_cells: int = 4
    separator_dot: float = -0.5
    wall_height: float = 2.5
    margin: float = 0.5
    snap_start: float = 0.10
    floor_tolerance: float = 1.0

    def __post_init__(self) -> None:
        for name in ("agent_radius", "object_clearance", "margin", "snap_start", "floor_tolerance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"SemMapConfig.{name} must be a finite number >= 0 metres, got {v}")
        if not (math.isfinite(self.wall_height) and self.wall_height > 0):
            raise ConfigError(f"SemMapConfig.wall_height must be positive, got {self.wall_height}")
        if self.object_clearance >= self.agent_radius + CELL_M / 2 and self.agent_radius > 0:
            raise ConfigError(f"SemMapConfig.object_clearance ({self.object_clearance} m) must be less than agent_radius "
                              f"+ half a cell ({self.agent_radius + CELL_M / 2} m), or pockets open behind objects")
        if not -1.0 <= self.separator_dot <= 0.0:
            raise ConfigError(f"SemMapConfig.separator_dot must lie in [-1, 0], got {self.separator_dot}")
        if self.closing_cells < 0 or self.min_object_cells < 1 or self.min_wall_cells < 1:
            raise ConfigError("SemMapConfig: closing_cells must be >= 0, min_object_cells and min_wall_cells >= 1")


@dataclass(frozen=True, eq=False)
class FloorBuild:
    """A built floor and what it was built from.

    Attributes:
        house: the validated house.
        navigable: (H, W) bool, the closed channel 0 (the navigable reference), map cells.
        solid: (H, W) bool, the cells made walls (map cells; off-map border cells are solid too, not shown).
        object_cells: (H, W) bool, cells of the kept object components.
        dropped_components: object components dropped as smaller than ``min_object_cells``.
        build_s: seconds the conversion took.
    """

    house: House
    navigable: NDArray[np.bool_]
    solid: NDArray[np.bool_]
    object_cells: NDArray[np.bool_]
    dropped_components: int
    build_s: float


def closed_navigable(fm: FloorMap, closing_cells: int = 2) -> NDArray[np.bool_]:
    """(H, W) bool: channel 0 closed by a square of radius ``closing_cells`` (off-map cells count as empty)."""
    nav = fm.sem_map[0]
    if closing_cells <= 0:
        return nav.copy()
    k = closing_cells
    pad = np.pad(nav, 2 * k)
    st = np.ones((2 * k + 1, 2 * k + 1), dtype=bool)
    closed = ndimage.binary_erosion(ndimage.binary_dilation(pad, st), st, border_value=0)
    return np.asarray(closed[2 * k: -2 * k, 2 * k: -2 * k] | nav)


def solid_rectangles(mask: NDArray[np.bool_], uniform_far_sides: bool = False) -> list[tuple[int, int, int, int]]:
    """Cover a boolean grid's True cells with disjoint rectangles.

    Runs of each row are merged with the identical runs of the rows below, so straight walls (either
    direction) and empty regions become one rectangle each and a staircase one per step.

    Args:
        mask: (H, W) bool.
        uniform_far_sides: also split runs where the row above changes and keep rectangles apart whose
            next column differs, so that beyond each rectangle's far sides (row ``r1``, column ``c1``) the
            cells are all True or all False.

    Returns:
        ``(r0, r1, c0, c1)`` per rectangle: rows ``r0 <= r < r1``, columns ``c0 <= c < c1``.

    >>> solid_rectangles(np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1]], dtype=bool))
    [(0, 2, 0, 2), (2, 3, 1, 3)]
    >>> solid_rectangles(np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1]], dtype=bool), uniform_far_sides=True)
    [(0, 1, 0, 2), (1, 2, 0, 1), (1, 2, 1, 2), (2, 3, 1, 3)]
    """
    m = np.asarray(mask, dtype=bool)
    h, w = m.shape
    pad = np.zeros((h, w + 2), dtype=np.int8)
    pad[:, 1:-1] = m
    edges = np.diff(pad, axis=1)
    open_rects: dict[tuple[int, int, bool], int] = {}
    out: list[tuple[int, int, int, int]] = []
    for r in range(h):
        starts = np.flatnonzero(edges[r] == 1).tolist()
        ends = np.flatnonzero(edges[r] == -1).tolist()
        pieces: set[tuple[int, int, bool]] = set()
        above = m[r + 1] if r + 1 < h else np.zeros(w, dtype=bool)
        for s0, e0 in zip(starts, ends):
            cuts = [s0, e0]
            if uniform_far_sides:
                cuts[1:1] = (s0 + 1 + np.flatnonzero(above[s0 + 1: e0] != above[s0: e0 - 1])).tolist()
            for a0, b0 in zip(cuts[:-1], cuts[1:]):
                pieces.add((a0, b0, uniform_far_sides and b0 < w and bool(m[r, b0])))
        for key in [k for k in open_rects if k not in pieces]:
            out.append((open_rects.pop(key), r, key[0], key[1]))
        for key in pieces:
            open_rects.setdefault(key, r)
    for key, r0 in open_rects.items():
        out.append((r0, h, key[0], key[1]))
    return sorted(out)


def separators(navigable: NDArray[np.bool_], max_dot: float = -0.5) -> NDArray[np.bool_]:
    """(H, W) bool: the cells along the middle of every non-navigable strip that parts navigable floor.

    A cell off ``navigable`` is on a separator when the directions to the nearest navigable cell from it
    and from one of its eight neighbours point apart (cosine below ``max_dot``): the nearest floor
    switches sides there, as across a wall between two rooms or around a pillar, not along a wall's face
    or into a room's corner (90 degrees). Both cells of each such pair are marked, so a separator is a
    line two cells thick without gaps. Walls placed one agent radius beyond channel 0 leave a strip
    narrower than two radii empty; these cells wall it, so that the robot cannot walk through it.
    """
    nav = np.asarray(navigable, dtype=bool)
    if nav.all() or not nav.any():
        return np.zeros(nav.shape, dtype=bool)
    _, (ri, ci) = ndimage.distance_transform_edt(~nav, return_indices=True)
    rows, cols = np.indices(nav.shape)
    vr, vc = (ri - rows).astype(np.float64), (ci - cols).astype(np.float64)
    norm = np.hypot(vr, vc)
    off = norm > 0
    norm[~off] = 1.0
    ur, uc = vr / norm, vc / norm
    out = np.zeros(nav.shape, dtype=bool)
    h, w = nav.shape
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, h - dr), slice(max(-dc, 0), w - max(dc, 0)))
        b = (slice(dr, h), slice(max(dc, 0), w - max(-dc, 0)))
        apart = off[a] & off[b] & (ur[a] * ur[b] + uc[a] * uc[b] < max_dot)
        out[a] |= apart
        out[b] |= apart
    return out


def _front_score(nav: NDArray[np.bool_], fm: FloorMap, centre: NDArray[np.float64], ex: NDArray[np.float64],
                 hx: float, hy: float) -> int:
    """How many navigable cells lie in a 0.6 m strip beyond the box face that local +x = ``ex`` points out of."""
    ey = np.array([-ex[1], ex[0]])
    t = np.arange(0.1, 0.65, 0.1)
    s = np.linspace(-0.9, 0.9, 7) * hy
    pts = centre + ex * (hx + t[:, None, None]) + ey * s[None, :, None]
    cells = fm.cell_of(pts.reshape(-1, 2))
    h, w = nav.shape
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
    return int(nav[cells[ok, 0], cells[ok, 1]].sum())


def _box_of_cells(cells: NDArray[np.int64], fm: FloorMap) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """Minimum-area rectangle over the cells' corners: world centre (2,), unit side directions u (2,), and
    the metres along u and along its left normal v."""
    r, c = cells[:, 0].astype(np.float32), cells[:, 1].astype(np.float32)
    corners = np.concatenate([np.stack([c + dc, r + dr], axis=1) for dr in (0, 1) for dc in (0, 1)])
    (cx, cy), (w, h), angle = cv2.minAreaRect(corners)
    ox, oy = fm.origin
    a = math.radians(angle)
    u = np.array([math.cos(a), math.sin(a)])
    return np.array([ox + cx * CELL_M, oy + cy * CELL_M]), u, float(w) * CELL_M, float(h) * CELL_M


def _place(category: str, centre: NDArray[np.float64], u: NDArray[np.float64], a: float, b: float,
           nav: NDArray[np.bool_], fm: FloorMap, place: Placement) -> tuple[float, float, float]:
    """(length, width, yaw) of an object's box whose rectangle has side ``a`` along ``u`` and ``b`` along its normal."""
    v = np.array([-u[1], u[0]])
    cands = [(u, a, b), (v, b, a), (-u, a, b), (-v, b, a)]  # (local +x, length, width)
    if place.long_axis == "x":
        cands = [k for k in cands if k[1] >= k[2] - 1e-9]
    elif place.long_axis == "y":
        cands = [k for k in cands if k[1] <= k[2] + 1e-9]
    elif not place.faces_floor:
        cands = [k for k in cands if k[1] >= k[2] - 1e-9][:1]
    if place.faces_floor and len(cands) > 1:
        scores = [_front_score(nav, fm, centre, ex, length / 2.0, width / 2.0) for ex, length, width in cands]
        ex, length, width = cands[int(np.argmax(scores))]
    else:
        ex, length, width = cands[0]
    return length, width, wrap_angle(math.atan2(float(ex[1]), float(ex[0])))


def _objects(fm: FloorMap, nav: NDArray[np.bool_], config: SemMapConfig, room_id: str
             ) -> tuple[list[HouseObject], NDArray[np.bool_], int]:
    """The objects of a floor, the mask of their cells and the number of components dropped as noise."""
    objects: list[HouseObject] = []
    top = np.zeros(fm.shape)  # metres: the highest box top placed over each cell so far
    kept = np.zeros(fm.shape, dtype=bool)
    dropped = 0
    eight = np.ones((3, 3), dtype=bool)
    order = sorted(range(1, N_CHANNELS), key=lambda ch: PLACEMENTS[CHANNEL_CATEGORY[ch]].on_top)  # supports first
    for ch in order:
        category = CHANNEL_CATEGORY[ch]
        place = PLACEMENTS[category]
        labels, n = ndimage.label(fm.sem_map[ch], structure=eight)
        if n == 0:
            continue
        slices = ndimage.find_objects(labels)
        name = (SEMEXP_GOALS + SEMEXP_OTHERS)[ch - 1]
        for k, sl in enumerate(slices):
            if sl is None:
                continue
            local = labels[sl] == k + 1
            if int(local.sum()) < config.min_object_cells:
                dropped += 1
                continue
            cells = np.argwhere(local) + np.array([sl[0].start, sl[1].start])
            centre, u, a, b = _box_of_cells(cells, fm)
            length, width, yaw = _place(category, centre, u, a - 2 * EDGE_PULL, b - 2 * EDGE_PULL, nav, fm, place)
            bottom, height = 0.0, place.height
            if place.on_top:
                bottom = float(top[sl][local].max())
            elif place.raised_bottom is not None and nav[sl][local].mean() > 0.5:
                bottom, height = place.raised_bottom, place.raised_height
            objects.append(HouseObject(instance_id=len(objects) + 1, category=category,
                                       center=(float(centre[0]), float(centre[1]), bottom + height / 2.0),
                                       size=(length, width, height), yaw=yaw, room_id=room_id, name=f"{name}#{k}"))
            top[sl] = np.where(local, np.maximum(top[sl], bottom + height), top[sl])
            kept[sl] |= local
    return objects, kept, dropped


def _wall_boxes(solid: NDArray[np.bool_]) -> list[tuple[int, int, int, int, bool, bool]]:
    """Rectangles of the solid cells and which far sides to pull in: ``(r0, r1, c0, c1, pull_right, pull_top)``.

    The occupancy grid's rasteriser (OpenCV) also fills the cells a polygon's far edges (+x, +y) touch: a
    wall ending on a cell edge would take one more column or row. A far side is pulled in by
    :data:`EDGE_PULL` where the cells beyond it are free (all of them: the rectangles are split so), and
    left touching its neighbour where they are solid, so that no crack opens between two walls. A
    rectangle whose far corner touches a free cell diagonally (an inner corner) has its corner cell split
    off and pulled in on both sides: the slits that leaves end in solid walls, 5 cm deep.
    """
    h, w = solid.shape
    out: list[tuple[int, int, int, int, bool, bool]] = []
    for ra, rb, ca, cb in solid_rectangles(solid, uniform_far_sides=True):
        right = cb < w and not solid[ra, cb]
        top = rb < h and not solid[rb, ca]
        if right or top or rb >= h or cb >= w or solid[rb, cb]:
            out.append((ra, rb, ca, cb, right, top))
            continue
        if cb - 1 > ca:
            out.append((ra, rb, ca, cb - 1, False, False))
        if rb - 1 > ra:
            out.append((ra, rb - 1, cb - 1, cb, False, False))
        out.append((rb - 1, rb, cb - 1, cb, True, True))
    return out


def build_floor(fm: FloorMap, config: SemMapConfig = SemMapConfig()) -> FloorBuild:
    """Build the house of one floor (see the module docstring for the rules).

    Raises:
        HouseValidationError: the built house is invalid (should not happen for a map that loaded).
    """
    t0 = time.perf_counter()
    h, w = fm.shape
    nav = closed_navigable(fm, config.closing_cells)
    room_id = "floor"
    objects, obj_cells, dropped = _objects(fm, nav, config, room_id)
    reach = config.agent_radius + CELL_M / 2.0
    pad = int(math.ceil((reach + config.margin) / CELL_M)) + 1
    big_nav = np.pad(nav, pad)
    big_obj = np.pad(obj_cells, pad)
    d_nav = ndimage.distance_transform_edt(~big_nav) * CELL_M
    d_obj = ndimage.distance_transform_edt(~big_obj) * CELL_M if big_obj.any() else np.full(big_nav.shape, np.inf)
    solid_big = (d_nav > reach + 1e-9) & (d_obj > config.object_clearance + 1e-9)
    if config.min_wall_cells > 1:  # specks left between objects and the floor's clearance band are no walls
        labels, n = ndimage.label(solid_big, structure=np.ones((3, 3), dtype=bool))
        if n:
            sizes = np.bincount(labels.ravel())
            small = sizes < config.min_wall_cells
            small[0] = False
            solid_big &= ~small[labels]
    sep = separators(big_nav, config.separator_dot) & ~big_obj
    if sep.any():  # only the separators of strips our grid would let the robot through (not a gap between objects)
        clear = ndimage.distance_transform_edt(~(solid_big | big_obj)) * CELL_M
        labels, n = ndimage.label(sep, structure=np.ones((3, 3), dtype=bool))
        leaky = np.zeros(n + 1, dtype=bool)
        leaky[np.unique(labels[sep & (clear > reach)])] = True
        leaky[0] = False
        solid_big |= leaky[labels]
    # the room: the floor's cells (navigable or object) grown by the walls' reach and the margin
    rows, cols = np.nonzero(big_nav | big_obj)
    r0, r1 = max(int(rows.min()) - pad + 1, 0), min(int(rows.max()) + pad, big_nav.shape[0])
    c0, c1 = max(int(cols.min()) - pad + 1, 0), min(int(cols.max()) + pad, big_nav.shape[1])
    crop = solid_big[r0:r1, c0:c1]
    ox, oy = fm.origin
    x0, y0 = ox + (c0 - pad) * CELL_M, oy + (r0 - pad) * CELL_M
    x1, y1 = ox + (c1 - pad) * CELL_M, oy + (r1 - pad) * CELL_M
    room = Room(room_id, "living_room", ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
    walls: list[Wall] = []
    ch, cw = crop.shape
    for ra, rb, ca, cb, right, top in _wall_boxes(crop):
        xa, xb = x0 + ca * CELL_M, x0 + cb * CELL_M - (EDGE_PULL if right else 0.0)
        ya, yb = y0 + ra * CELL_M, y0 + rb * CELL_M - (EDGE_PULL if top else 0.0)
        if xb - xa >= yb - ya:
            ym = (ya + yb) / 2.0
            start, end, thick = (xa, ym), (xb, ym), yb - ya
        else:
            xm = (xa + xb) / 2.0
            start, end, thick = (xm, ya), (xm, yb), xb - xa
        walls.append(Wall(f"w{len(walls)}", start, end, thickness=thick, height=config.wall_height, rooms=(room_id,)))
    house = House(id=fm.house_id, rooms=(room,), walls=tuple(walls), objects=tuple(objects), agent_start=None,
                  source=f"{fm.source}:{fm.house_id}").validate()
    solid = solid_big[pad: pad + h, pad: pad + w]
    return FloorBuild(house, nav, solid, obj_cells, dropped, time.perf_counter() - t0)


def house_from_floor(fm: FloorMap, config: SemMapConfig = SemMapConfig()) -> House:
    """The :class:`House` of one floor (:func:`build_floor` without the masks)."""
    return build_floor(fm, config).house


@dataclass(frozen=True)
class Agreement:
    """How well our navigable cells match the closed channel 0, over the map's cells.

    Attributes:
        iou: |ours & map| / |ours | map|.
        precision: fraction of our navigable cells that are navigable in the map.
        recall: fraction of the map's navigable cells navigable in ours.
        raw_recall: fraction of channel 0's own (unclosed) cells navigable in ours.
        ours: our navigable cells; reference: the map's (closed).
    """

    iou: float
    precision: float
    recall: float
    raw_recall: float
    ours: int
    reference: int


def navigable_on_map(fm: FloorMap, grid: OccupancyGrid) -> NDArray[np.bool_]:
    """(H, W) bool: our grid's navigability at the centre of every map cell."""
    h, w = fm.shape
    rr, cc = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    return grid.is_navigable(fm.cell_centres(np.stack([rr, cc], axis=-1)))


def navigable_agreement(fm: FloorMap, house: House, occupancy: OccupancyConfig = OccupancyConfig(),
                        closing_cells: int = 2, grid: OccupancyGrid | None = None) -> Agreement:
    """Compare our simulator's navigable grid of ``house`` with the floor's closed channel 0."""
    g = grid if grid is not None else build_occupancy(house, occupancy)
    ours = navigable_on_map(fm, g)
    ref = closed_navigable(fm, closing_cells)
    inter, union = int((ours & ref).sum()), int((ours | ref).sum())
    raw = fm.sem_map[0]
    return Agreement(iou=inter / max(union, 1), precision=inter / max(int(ours.sum()), 1),
                     recall=inter / max(int(ref.sum()), 1), raw_recall=int((ours & raw).sum()) / max(int(raw.sum()), 1),
                     ours=int(ours.sum()), reference=int(ref.sum()))


# -------------------------------------------------------------------------------------------- source
class SemMapHouses:
    """The floors of a SemExp info file as a :class:`~semnav.sim.houses.HouseSource` (ids ``"<scene>#<floor>"``).

    The file is read on first use and each floor built on first :meth:`get` (then cached). Pickling (to
    the evaluation's worker processes) keeps the houses built so far and drops the maps, which a worker
    reads again only if it needs a floor not built yet.

    Args:
        info_path: the ``<split>_info.pbz2`` file.
        config: conversion settings.
        scenes: only these scenes (all if None).
    """

    def __init__(self, info_path: str | Path, config: SemMapConfig = SemMapConfig(),
                 scenes: Sequence[str] | None = None) -> None:
        self.path = Path(info_path)
        self.config = config
        self.scenes = tuple(scenes) if scenes else None
        self._maps: dict[str, FloorMap] | None = None
        self._builds: dict[str, FloorBuild] = {}
        self._houses: dict[str, House] = {}

    def maps(self) -> dict[str, FloorMap]:
        """House id -> :class:`FloorMap` (the file is read once)."""
        if self._maps is None:
            self._maps = load_info(self.path, self.scenes)
        return self._maps

    def house_ids(self) -> list[str]:
        """Every floor's house id, scenes by name, floors by id."""
        return list(self.maps())

    def floor_map(self, house_id: str) -> FloorMap:
        """The map of one floor (raises KeyError if unknown)."""
        maps = self.maps()
        if house_id not in maps:
            raise KeyError(f"{house_id!r} is not a floor of {self.path} (it has {', '.join(list(maps)[:6])}"
                           f"{', ...' if len(maps) > 6 else ''})")
        return maps[house_id]

    def build(self, house_id: str) -> FloorBuild:
        """The :class:`FloorBuild` of one floor (cached until pickled)."""
        if house_id not in self._builds:
            b = build_floor(self.floor_map(house_id), self.config)
            log.debug("built %s in %.2f s: %d walls, %d objects", house_id, b.build_s, len(b.house.walls),
                      len(b.house.objects))
            self._builds[house_id] = b
            self._houses[house_id] = b.house
        return self._builds[house_id]

    def get(self, house_id: str) -> House:
        """The house of a floor (raises KeyError if unknown)."""
        if house_id not in self._houses:
            self.build(house_id)
        return self._houses[house_id]

    def sample_ids(self, count: int, seed: int) -> list[str]:
        """``count`` floor ids cycling through a seeded permutation of all floors."""
        ids = self.house_ids()
        rng = np.random.default_rng(seed)
        order = [ids[i] for i in rng.permutation(len(ids))]
        return [order[i % len(order)] for i in range(count)]

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_maps"] = None
        state["_builds"] = {}
        return state


# ------------------------------------------------------------------------------------------ episodes
@dataclass(frozen=True)
class SkippedEpisode:
    """An episode of the files that was not imported, and why.

    Attributes:
        scene: the scene.
        floor: its floor id (None when the episode does not give a usable one).
        episode_id: the file's episode id.
        reason: one line.
    """

    scene: str
    floor: int | None
    episode_id: str
    reason: str

    def to_json(self) -> dict[str, Any]:
        """``{scene, floor, episode_id, reason}``."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ImportResult:
    """The episodes of a split, imported onto its houses.

    Attributes:
        episodes: the imported episodes, scenes by name, each file's episodes in file order.
        skipped: the episodes left out, each with its reason.
        total: episodes read from the files.
        snapped: imported episodes whose start was moved onto a navigable cell (at most ``snap_start`` metres).
        missing_files: scenes of the info file without an episode file.
        at_goal: ids of imported episodes whose start already lies in the success region (a STOP succeeds).
    """

    episodes: tuple[EpisodeSpec, ...]
    skipped: tuple[SkippedEpisode, ...]
    total: int
    snapped: int = 0
    missing_files: tuple[str, ...] = ()
    at_goal: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """``{"total", "imported", "skipped": [...], "skip_reasons", "snapped", "start_at_goal", "missing_episode_files"}``."""
        reasons: dict[str, int] = {}
        for s in self.skipped:
            key = s.reason.split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
        return {"total": self.total, "imported": len(self.episodes), "skipped": [s.to_json() for s in self.skipped],
                "skip_reasons": reasons, "snapped": self.snapped, "start_at_goal": list(self.at_goal),
                "missing_episode_files": list(self.missing_files)}


def read_episode_file(path: str | Path) -> list[Any]:
    """The raw episode list of one ``<scene>_episodes.json.gz`` (gzip or plain JSON ``{"episodes": [...]}``).

    Raises:
        SemMapFormatError: unreadable, not JSON, or no ``episodes`` list (one line naming the file).
    """
    p = Path(path)
    try:
        with p.open("rb") as f:
            head = f.read(2)
        opener: Callable[..., Any] = gzip.open if head == b"\x1f\x8b" else open
        with opener(p, "rt", encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise SemMapFormatError(f"{p}: cannot read ({type(e).__name__}: {e})") from None
    except json.JSONDecodeError as e:
        raise SemMapFormatError(f"{p}: line {e.lineno}: not valid JSON ({e.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise SemMapFormatError(f"{p}: expected {{\"episodes\": [...]}}")
    return list(data["episodes"])


def _number_list(v: Any, n: int) -> list[float] | None:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        return None
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
        return None
    return [float(x) for x in v]


def _episode_label(eid: Any) -> str:
    return f"{eid:04d}" if isinstance(eid, int) and not isinstance(eid, bool) and eid >= 0 else str(eid)


def _snap(grid: OccupancyGrid, xy: tuple[float, float], radius: float) -> tuple[float, float] | None:
    """The nearest navigable cell centre within ``radius`` metres of ``xy`` (None if there is none)."""
    cell = grid.to_cell(np.array(xy))
    k = int(math.ceil(radius / grid.resolution)) + 1
    h, w = grid.shape
    r0, r1 = max(int(cell[0]) - k, 0), min(int(cell[0]) + k + 1, h)
    c0, c1 = max(int(cell[1]) - k, 0), min(int(cell[1]) + k + 1, w)
    if r0 >= r1 or c0 >= c1:
        return None
    cells = np.argwhere(grid.navigable[r0:r1, c0:c1]) + np.array([r0, c0])
    if len(cells) == 0:
        return None
    centres = grid.to_world(cells)
    d = np.hypot(centres[:, 0] - xy[0], centres[:, 1] - xy[1])
    i = int(np.argmin(d))
    return (float(centres[i, 0]), float(centres[i, 1])) if d[i] <= radius + 1e-9 else None


def import_episodes(houses: SemMapHouses, content_dir: str | Path, occupancy: OccupancyConfig = OccupancyConfig(),
                    camera_height: float = 0.88, success_distance: float = 1.0) -> ImportResult:
    """Read every scene's episode file and turn its episodes into :class:`EpisodeSpec` s on our houses.

    Each start goes through the frame map of :func:`habitat_to_world` and :func:`habitat_yaw`; its
    geodesic distance is measured by our simulator, as for every house. An episode is skipped, with its
    reason, when a field is missing or malformed, its category is not one of SemExp's six (or disagrees
    with its ``object_id``), its floor has no map, its start height is off its floor, its start is not
    navigable (after a snap of at most ``snap_start``), its target has no view point on the floor, the
    target is unreachable from the start, or its id repeats. An episode whose start already lies in the
    success region is imported (geodesic distance 0) and listed in :attr:`ImportResult.at_goal`.

    Args:
        houses: the split's houses.
        content_dir: the folder of ``<scene>_episodes.json.gz`` files.
        occupancy: the simulator's occupancy settings (``SimConfig.occupancy``).
        camera_height: metres (view points are tested from it).
        success_distance: metres (view points lie within it of an instance).

    Returns:
        The :class:`ImportResult`; episode ids are ``"<scene>-<episode_id>"`` (numbers 4 digits wide).

    Raises:
        SemMapFormatError: ``content_dir`` missing or holding no episode file of the info file's scenes, or
            an episode file that cannot be read at all.
    """
    folder = Path(content_dir)
    if not folder.is_dir():
        raise SemMapFormatError(f"{folder}: no such folder (the episodes, content/<scene>{EPISODES_SUFFIX}, go beside "
                                f"the info file)")
    maps = houses.maps()
    scenes = list(dict.fromkeys(m.scene for m in maps.values()))
    floors_of: dict[str, dict[int, FloorMap]] = {}
    for m in maps.values():
        floors_of.setdefault(m.scene, {})[m.floor] = m
    episodes: list[EpisodeSpec] = []
    skipped: list[SkippedEpisode] = []
    missing: list[str] = []
    total = snapped = 0
    at_goal: list[str] = []
    tasks: dict[str, HouseTask] = {}
    seen: set[str] = set()
    for scene in scenes:
        path = folder / f"{scene}{EPISODES_SUFFIX}"
        if not path.is_file():
            missing.append(scene)
            log.warning("%s: no episode file for scene %s", path, scene)
            continue
        for i, ep in enumerate(read_episode_file(path)):
            total += 1
            eid = ep.get("episode_id", f"#{i}") if isinstance(ep, dict) else f"#{i}"
            floors = floors_of[scene]
            raw_floor = ep.get("floor_id") if isinstance(ep, dict) else None
            floor = raw_floor if isinstance(raw_floor, int) and not isinstance(raw_floor, bool) else None

            def skip(reason: str, floor: int | None = floor, eid: Any = eid, scene: str = scene) -> None:
                skipped.append(SkippedEpisode(scene, floor, str(eid), reason))

            if not isinstance(ep, dict):
                skip(f"malformed: expected an object, got {type(ep).__name__}")
                continue
            if floor is None:
                if raw_floor is None and len(floors) == 1:
                    floor = next(iter(floors))
                else:
                    skip(f"malformed: floor_id {raw_floor!r} is not an integer")
                    continue
            pos = _number_list(ep.get("start_position"), 3)
            rot = _number_list(ep.get("start_rotation"), 4)
            cat_name = ep.get("object_category")
            if pos is None:
                skip(f"malformed: start_position {ep.get('start_position')!r} is not three numbers", floor)
                continue
            if rot is None:
                skip(f"malformed: start_rotation {ep.get('start_rotation')!r} is not four numbers [w, x, y, z]", floor)
                continue
            if cat_name not in GOAL_CATEGORY:
                skip(f"unknown category: {cat_name!r} is not one of {', '.join(SEMEXP_GOALS)}", floor)
                continue
            oid = ep.get("object_id")
            if oid is not None and (not isinstance(oid, int) or isinstance(oid, bool) or not 0 <= oid < len(SEMEXP_GOALS)
                                    or SEMEXP_GOALS[oid] != cat_name):
                skip(f"inconsistent target: object_id {oid!r} is not {cat_name!r} (SemExp's order: "
                     f"{', '.join(SEMEXP_GOALS)})", floor)
                continue
            fm = floors.get(floor)
            if fm is None:
                skip(f"no map: scene {scene} has no floor {floor} (it has {sorted(floors)})", floor)
                continue
            if abs(pos[1] - fm.floor_height) > houses.config.floor_tolerance:
                skip(f"off its floor: start height {pos[1]:.2f} m is {abs(pos[1] - fm.floor_height):.2f} m from floor "
                     f"{floor}'s floor_height {fm.floor_height:.2f} m", floor)
                continue
            label = f"{scene}-{_episode_label(eid)}"
            if label in seen:
                skip(f"duplicate: episode id {eid!r} repeats in {path.name}", floor)
                continue
            try:
                yaw = habitat_yaw(rot)
            except ValueError as e:
                skip(f"malformed: {e}", floor)
                continue
            hid = fm.house_id
            if hid not in tasks:
                tasks[hid] = HouseTask(houses.get(hid), occupancy, camera_height, success_distance)
            task = tasks[hid]
            xy = habitat_to_world(pos)
            if not bool(task.grid.is_navigable(np.array(xy))):
                near = _snap(task.grid, xy, houses.config.snap_start)
                if near is None:
                    skip(f"start not navigable: ({xy[0]:.2f}, {xy[1]:.2f}) m has no navigable cell within "
                         f"{houses.config.snap_start} m", floor)
                    continue
                xy = near
                snapped += 1
            category = GOAL_CATEGORY[str(cat_name)]
            try:
                goal = task.goal(category)
            except EpisodeSamplingError:
                skip(f"no view point: no {category} on floor {floor} has a navigable view point", floor)
                continue
            dist = goal.distance_at(np.array(xy))
            if not math.isfinite(dist):
                skip(f"unreachable: no path from the start to a {category} view point", floor)
                continue
            if goal.is_success(np.array(xy)):
                at_goal.append(label)  # imported (STOP at once succeeds, SPL 1), and said in import.json
            seen.add(label)
            episodes.append(EpisodeSpec(label, hid, (float(xy[0]), float(xy[1])), yaw, category, float(dist)))
    if total == 0 and missing:
        raise SemMapFormatError(f"{folder}: no episode file of the info file's scenes (looked for "
                                f"{missing[0]}{EPISODES_SUFFIX}, ...)")
    for s in skipped:
        log.warning("skipped episode %s of %s floor %s: %s", s.episode_id, s.scene, s.floor, s.reason)
    if at_goal:
        log.warning("%d imported episode(s) start inside their target's success region (geodesic distance 0): %s",
                    len(at_goal), ", ".join(at_goal[:5]) + (", ..." if len(at_goal) > 5 else ""))
    log.info("imported %d of %d semantic-map episodes (%d skipped, %d starts snapped)", len(episodes), total,
             len(skipped), snapped)
    return ImportResult(tuple(episodes), tuple(skipped), total, snapped, tuple(missing), tuple(at_goal))


def floor_starts(content_dir: str | Path, fm: FloorMap) -> list[tuple[float, float, float, str]]:
    """The episode starts of one floor as the files give them, for pictures: (x, y, yaw, our category).

    World frame (:func:`habitat_to_world`, :func:`habitat_yaw`); no check beyond the fields' types (an
    episode :func:`import_episodes` would skip for its start or target is drawn all the same). A missing
    episode file gives no start.

    Raises:
        SemMapFormatError: the scene's episode file exists but cannot be read.
    """
    path = Path(content_dir) / f"{fm.scene}{EPISODES_SUFFIX}"
    if not path.is_file():
        return []
    out: list[tuple[float, float, float, str]] = []
    for ep in read_episode_file(path):
        if not isinstance(ep, dict) or ep.get("floor_id", fm.floor) != fm.floor:
            continue
        pos, rot = _number_list(ep.get("start_position"), 3), _number_list(ep.get("start_rotation"), 4)
        if pos is None or rot is None:
            continue
        try:
            yaw = habitat_yaw(rot)
        except ValueError:
            continue
        x, y = habitat_to_world(pos)
        out.append((x, y, yaw, GOAL_CATEGORY.get(str(ep.get("object_category")), "")))
    return out


# ------------------------------------------------------------------------------------ paths, identity
def resolve_semmap_path(path: str | Path) -> tuple[Path, Path]:
    """The info file and the episode folder named by ``--semmap PATH``.

    ``PATH`` is a split's ``<split>_info.pbz2`` (its episodes are in ``content/`` beside it) or the split's
    folder holding exactly one ``*_info.pbz2`` and ``content/`` (SemExp's ``.../objectnav/gibson/v1.1/val/``).

    Raises:
        SemMapFormatError: no such file or folder, a folder without (or with several) info files.
    """
    p = Path(path)
    if p.is_file():
        return p, p.parent / CONTENT_DIR
    if p.is_dir():
        found = sorted(p.glob(f"*{SEMMAP_SUFFIX}"))
        if not found:
            raise SemMapFormatError(f"--semmap {path}: the folder holds no *{SEMMAP_SUFFIX} (give the split's "
                                    "<split>_info.pbz2 or its folder)")
        if len(found) > 1:
            raise SemMapFormatError(f"--semmap {path}: the folder holds {len(found)} splits "
                                    f"({', '.join(f.name for f in found)}): give the file")
        return found[0], p / CONTENT_DIR
    raise SemMapFormatError(f"--semmap {path}: no such file or folder (give a split's <split>_info.pbz2 or its folder)")


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def semmap_source(path: str | Path, config: SemMapConfig = SemMapConfig(),
                  scenes: Sequence[str] | None = None) -> tuple[SemMapHouses, dict[str, Any], Path]:
    """The houses of ``--semmap PATH``, their identity (what a run folder keeps) and the episode folder.

    The identity ``{"semmap": info file, "semmap_episodes": folder, "semmap_sha256": ..., "semmap_config":
    {...}, "semmap_scenes": [...] | None}`` (absolute paths) lets :func:`source_from_identity` rebuild the
    same houses and a resume refuse a changed file.

    Raises:
        SemMapFormatError: see :func:`resolve_semmap_path` and :func:`load_info`.
    """
    info, content = resolve_semmap_path(path)
    houses = SemMapHouses(info, config, scenes)
    houses.maps()  # a malformed file is refused here, before anything is written
    ident = {"semmap": str(info.resolve()), "semmap_episodes": str(content.resolve()), "semmap_sha256": file_sha256(info),
             "semmap_config": dataclasses.asdict(config), "semmap_scenes": list(scenes) if scenes else None}
    return houses, ident, content


def source_from_identity(ident: Mapping[str, Any]) -> SemMapHouses:
    """Rebuild the houses of a run from the identity :func:`semmap_source` gave (``semnav report --topdown``).

    Raises:
        SemNavError: the info file is gone or its settings cannot be read.
    """
    info = Path(str(ident["semmap"]))
    if not info.is_file():
        raise SemNavError(f"this run's semantic-map file {info} is gone: its houses cannot be rebuilt")
    raw = ident.get("semmap_config") or {}
    names = {f.name for f in dataclasses.fields(SemMapConfig)}
    try:
        config = SemMapConfig(**{k: v for k, v in dict(raw).items() if k in names})
    except (TypeError, ConfigError) as e:
        raise SemNavError(f"this run's semantic-map settings cannot be read ({e})") from None
    sha = ident.get("semmap_sha256")
    if sha and file_sha256(info) != sha:
        log.warning("%s changed since the run (sha256 differs): its houses may differ from the run's", info)
    scenes = ident.get("semmap_scenes")
    return SemMapHouses(info, config, list(scenes) if scenes else None)


__all__ = [
    "CELL_M", "CHANNEL_CATEGORY", "GOAL_CATEGORY", "N_CHANNELS", "PLACEMENTS", "SEMEXP_GOALS", "SEMEXP_OTHERS",
    "Agreement", "FloorBuild", "FloorMap", "ImportResult", "Placement", "RestrictedUnpickler", "SemMapConfig",
    "SemMapHouses", "SkippedEpisode", "build_floor", "closed_navigable", "floor_starts", "separators", "habitat_to_world", "habitat_yaw",
    "house_from_floor", "house_id", "import_episodes", "load_info", "navigable_agreement", "navigable_on_map",
    "read_episode_file", "resolve_semmap_path", "restricted_loads", "semmap_source", "solid_rectangles",
    "source_from_identity",
]
