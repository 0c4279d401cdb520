"""SemExp's info file: the restricted unpickler, the floors' maps (:class:`FloorMap`) and habitat's frame as ours."""

from __future__ import annotations

import io
import math
import pickle
import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.bounded import BoundedReader, compression
from semnav.datatypes import wrap_angle
from semnav.errors import LimitExceeded, SemMapFormatError
from semnav.limits import MIB, LimitsConfig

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


_BUILTINS: dict[str, Any] = {"set": set, "frozenset": frozenset, "complex": complex}


def _bytearray(*args: Any) -> bytearray:
    """``bytearray`` as pickles call it (from bytes, or a string and its encoding), never ``bytearray(n)``:
    a count would make a zero-filled buffer of any size out of a few bytes of pickle."""
    if args and not isinstance(args[0], (bytes, bytearray, str)):
        raise pickle.UnpicklingError("bytearray is only allowed from bytes or a string")
    return bytearray(*args)


class RestrictedUnpickler(pickle._Unpickler):
    """An unpickler that loads numpy arrays, numpy scalars and plain containers, and nothing else.

    ``find_class`` answers only the globals of :func:`_numpy_globals` (numpy's array reconstructor, its
    scalar helper, ``ndarray``, ``dtype``, protocol 5's ``_frombuffer``), a few builtin types and a latin-1
    stand-in for ``_codecs.encode`` (protocol 2's ``bytes``); every other global (``os.system``,
    ``builtins.eval``, any class with a ``__reduce__``) raises :class:`~semnav.errors.SemMapFormatError`
    naming the file and the global. Strings of Python 2 pickles are read as latin-1 (numpy's advice).

    Nothing a few bytes of pickle declare is allocated before it is checked. It is the standard library's
    own pure-Python unpickler (``pickle._Unpickler``: the C one allocates a counted object, such as an
    array's 2 GiB of data, before it reads a byte of it): each counted object is read with one
    ``read(n)`` of the file, which :class:`~semnav.bounded.BoundedReader` refuses above ``limits.array_mb``
    (:func:`load_info`), and protocol 5's bytearrays are read before they are made. Of the globals,
    ``numpy.ndarray`` may only be named as the reconstructor's subtype (calling it would allocate any
    shape it is given), the reconstructor refuses a shape above ``limits.array_mb`` and ``bytearray`` a
    count.

    Args:
        file: a binary file object holding the pickle.
        source: what to call the file in error messages.
        limits: ``array_mb`` caps one array.
    """

    dispatch = dict(pickle._Unpickler.dispatch)

    def _load_bytearray8(self) -> None:
        """``BYTEARRAY8``: its bytes read (and so checked by the file) before the bytearray is made."""
        read: Any = getattr(self, "read")  # noqa: B009 - bound by load()
        (n,) = struct.unpack("<Q", read(8))
        data = read(n)
        if len(data) != n:
            raise pickle.UnpicklingError("pickle data was truncated")
        getattr(self, "append")(bytearray(data))  # noqa: B009

    dispatch[pickle.BYTEARRAY8[0]] = _load_bytearray8  # type: ignore[assignment]

    def __init__(self, file: Any, source: str, limits: LimitsConfig = LimitsConfig()) -> None:
        super().__init__(file, encoding="latin1")
        self.source = source
        self.limits = limits
        self._allowed = _numpy_globals()
        self._real_reconstruct = self._allowed[("numpy.core.multiarray", "_reconstruct")]
        for key, obj in list(self._allowed.items()):
            if obj is self._real_reconstruct:
                self._allowed[key] = self._reconstruct
        self._token = self._ndarray  # one bound method: the reconstructor knows its subtype by identity
        self._allowed[("numpy", "ndarray")] = self._token

    def _ndarray(self, *args: Any) -> Any:
        """What ``numpy.ndarray`` unpickles to: a token the reconstructor takes as its subtype, refused as a call."""
        raise SemMapFormatError(f"{self.source}: refused a call of numpy.ndarray (a semantic-map file names it only "
                                "as the subtype of numpy's array reconstructor)")

    def _reconstruct(self, subtype: Any, shape: Any, dtype: Any) -> Any:
        """numpy's ``_reconstruct(ndarray, shape, dtype)``, refusing another subtype and an absurd shape."""
        if subtype is not self._token:
            raise SemMapFormatError(f"{self.source}: refused an array of subtype {subtype!r}: a semantic-map file "
                                    "holds plain numpy arrays")
        dims = (shape,) if isinstance(shape, int) else tuple(shape)
        try:
            size = math.prod(int(d) for d in dims) * np.dtype(dtype).itemsize
        except (TypeError, ValueError) as e:
            raise SemMapFormatError(f"{self.source}: an array with shape {shape!r} and dtype {dtype!r} ({e})") from None
        if size > self.limits.bytes_of("array_mb"):
            raise self.limits.refusal("array_mb", f"{self.source}: declares an array of {size / MIB:.0f} MiB, more "
                                                  "than one array of a semantic map may hold")
        return self._real_reconstruct(np.ndarray, shape, dtype)

    def find_class(self, module: str, name: str) -> Any:  # noqa: D102 - documented on the class
        obj = self._allowed.get((module, name))
        if obj is None and module in ("builtins", "__builtin__"):
            obj = _bytearray if name == "bytearray" else _BUILTINS.get(name)
        if obj is None and (module, name) == ("_codecs", "encode"):
            obj = _latin1_encode
        if obj is None:
            raise SemMapFormatError(f"{self.source}: refused to load the pickled global {module}.{name}: a semantic-map "
                                    "file may hold only numpy arrays, numbers and containers")
        return obj

    def persistent_load(self, pid: Any) -> Any:  # noqa: D102
        raise SemMapFormatError(f"{self.source}: refused a pickled persistent id: not a semantic-map file")


def _load(file: Any, source: str, limits: LimitsConfig) -> Any:
    """Unpickle ``file`` with :class:`RestrictedUnpickler`; every failure as one line naming ``source``."""
    try:
        return RestrictedUnpickler(file, source, limits).load()
    except (SemMapFormatError, LimitExceeded):
        raise
    except FileNotFoundError:
        raise SemMapFormatError(f"{source}: no such file") from None
    except (OSError, EOFError) as e:  # the bz2 stream (corrupt, cut short), or the file system
        raise SemMapFormatError(f"{source}: not a readable bz2 file ({type(e).__name__}: {e})") from None
    except Exception as e:  # noqa: BLE001 - any failure of a malformed pickle is one line
        raise SemMapFormatError(f"{source}: not a readable pickle ({type(e).__name__}: {e})") from None


def restricted_loads(data: bytes, source: str = "<bytes>", limits: LimitsConfig = LimitsConfig()) -> Any:
    """Unpickle ``data`` with :class:`RestrictedUnpickler`.

    Raises:
        SemMapFormatError: a refused global, or bytes that are not a complete pickle.
        LimitExceeded: an array above ``limits.array_mb``.
    """
    return _load(io.BytesIO(data), source, limits)


def read_info(path: Path, limits: LimitsConfig = LimitsConfig()) -> Any:
    """The unpickled content of a ``<split>_info.pbz2``, streamed from the bz2 file through a
    :class:`~semnav.bounded.BoundedReader` (``limits.array_mb`` a declared array, ``limits.input_mb`` the whole).

    Raises:
        SemMapFormatError: missing, not bz2, corrupt, not a pickle, a refused global.
        LimitExceeded: beyond a limit (the message names it and how to raise it).
    """
    try:
        kind = compression(path)
    except FileNotFoundError:
        raise SemMapFormatError(f"{path}: no such file") from None
    except OSError as e:
        raise SemMapFormatError(f"{path}: cannot be read ({e.strerror or e})") from None
    if kind != "bz2":
        raise SemMapFormatError(f"{path}: not a readable bz2 file (it does not start with bz2's 'BZh')")
    with BoundedReader(path, limits, piece="array_mb", piece_what="one array of a semantic map",
                       line="array_mb") as f:
        return _load(f, str(path), limits)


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
                                f"{sem.shape if isinstance(sem, np.ndarray) else type(sem).__name__}")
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


def load_info(path: str | Path, scenes: Iterable[str] | None = None,
              limits: LimitsConfig = LimitsConfig()) -> dict[str, FloorMap]:
    """Read a SemExp ``<split>_info.pbz2`` (with :class:`RestrictedUnpickler`, through :func:`read_info`).

    Args:
        path: the info file.
        scenes: keep only these scenes (all if None).
        limits: the caps on the file (``array_mb`` one array, ``input_mb`` the whole).

    Returns:
        House id (``"<scene>#<floor>"``) -> :class:`FloorMap`, scenes sorted by name, floors by id.

    Raises:
        SemMapFormatError: unreadable (missing, truncated, not bz2, not a pickle), a refused global, a wrong
            structure, a missing channel or field, an unknown scene in ``scenes``; one line naming the file.
        LimitExceeded: an array or the whole file beyond ``limits`` (one line naming the limit).
    """
    p = Path(path)
    data = read_info(p, limits)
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

