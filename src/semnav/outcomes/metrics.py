"""ObjectNav metrics as pure functions over an episode record.

Definitions follow habitat-lab (``Success``, ``SPL``, ``SoftSPL``, ``DistanceToGoal``):

* success: the agent called STOP inside the success region (a view point of a target instance).
* SPL = S * l / max(p, l), l = geodesic start -> nearest view point, p = path length walked.
* SoftSPL = max(0, 1 - d_T / l) * l / max(p, l), d_T = final geodesic distance to the goal.

:class:`EpisodeRecord` is the one schema of an episode record: :func:`record_of` makes one,
:meth:`EpisodeRecord.to_json` writes it and :meth:`EpisodeRecord.from_json` reads it back with every
field checked against its annotation and its metadata (:func:`fields_from_json`), so a record edited by
hand or written by another tool is refused with the field, its value and what is wanted, never
misread (``"success": "false"`` is not a success).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any, Protocol, TypeVar

DISTANCE: Mapping[str, Any] = {"min": 0.0, "null": math.inf, "unit": "metres"}
"""Field metadata of a distance: a finite number of metres >= 0; JSON null stands for infinity
(unreachable, or not measured) and is read back as ``math.inf``."""
COUNT: Mapping[str, Any] = {"min": 0}
"""Field metadata of a count: a whole number >= 0."""

_T = TypeVar("_T")


class RecordFieldError(ValueError):
    """A record field that is missing or does not hold what its annotation and metadata say (one line)."""


def _json_kind(v: Any) -> str:
    """How a JSON value is named in messages."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    return "a list" if isinstance(v, list) else "an object" if isinstance(v, dict) else type(v).__name__


def _check_number(name: str, v: Any, meta: Mapping[str, Any], whole: bool) -> Any:
    """``v`` as the field's value, or :class:`RecordFieldError` naming what is wanted."""
    low = meta.get("min")
    want = ("a whole number" if whole else f"a number of {meta.get('unit', 'units')}") + (
        f" >= {low:g}" if low is not None else "") + (", or null" if "null" in meta else "")
    if v is None and "null" in meta:
        return meta["null"]
    ok = isinstance(v, int) if whole else isinstance(v, (int, float))
    if not ok or isinstance(v, bool) or not math.isfinite(v) or (low is not None and v < low):
        raise RecordFieldError(f"'{name}' is {json.dumps(v)[:40]} ({_json_kind(v)}): want {want}")
    return int(v) if whole else float(v)


def _check_value(name: str, annotation: str, v: Any, meta: Mapping[str, Any]) -> Any:
    """The value of field ``name`` (annotated ``annotation``) read from JSON, checked."""
    optional = annotation.endswith(" | None")
    base = annotation[: -len(" | None")] if optional else annotation
    if optional and v is None:
        return None
    if base in ("float", "int"):
        return _check_number(name, v, meta if not optional else {**meta, "null": None}, whole=base == "int")
    checks: dict[str, tuple[type, str]] = {"str": (str, "a string"), "bool": (bool, "true or false"),
                                           "Mapping[str, Any]": (dict, "an object")}
    if base not in checks:
        raise TypeError(f"no JSON check for the annotation {annotation!r} of field {name!r}")
    cls, want = checks[base]
    if not isinstance(v, cls):
        raise RecordFieldError(f"'{name}' is {json.dumps(v)[:40]} ({_json_kind(v)}): want {want}"
                               + (" or null" if optional else ""))
    return v


def fields_from_json(cls: type[_T], d: Mapping[str, Any]) -> dict[str, Any]:
    """The keyword arguments of the dataclass ``cls`` from a JSON object, each field checked.

    The checks come from the dataclass itself: a field without a default is required; its annotation
    (``str``, ``bool``, ``int``, ``float``, ``Mapping[str, Any]``, each optionally ``| None``) is the JSON
    type wanted (a boolean is not a number, a number is not a boolean); a number must be finite and at
    least the ``"min"`` of its metadata (:data:`DISTANCE`, :data:`COUNT`), and JSON null is read as the
    metadata's ``"null"`` value. Keys that are not fields are ignored.

    Raises:
        RecordFieldError: a required field is missing, or a value is not what its field holds (one line:
            the field, its value and what is wanted).
    """
    if not isinstance(d, Mapping):
        raise RecordFieldError(f"not a JSON object ({_json_kind(d)})")
    fs = fields(cls)  # type: ignore[arg-type]
    missing = [f.name for f in fs if f.name not in d and f.default is MISSING and f.default_factory is MISSING]
    if missing:
        raise RecordFieldError(f"a record without {', '.join(missing)}")
    return {f.name: _check_value(f.name, str(f.type), d[f.name], f.metadata) for f in fs if f.name in d}


@dataclass(frozen=True)
class EpisodeRecord:
    """The outcome of one episode, as written to ``episodes.jsonl``.

    Attributes:
        episode_id: episode id.
        house_id: house id.
        object_category: target category.
        agent: agent name.
        geodesic_distance: l, metres from the start to the nearest view point.
        path_length: p, metres walked.
        distance_to_goal: d_T, final geodesic distance in metres to the nearest view point.
        success: STOP inside the success region.
        stopped: the agent called STOP (False: ran out of steps).
        steps: actions taken (STOP included).
        collisions: blocked moves.
        extra: free-form agent/runner details (failure mode, VLM usage, timings, ...).
    """

    episode_id: str
    house_id: str
    object_category: str
    agent: str
    geodesic_distance: float = field(metadata=DISTANCE)
    path_length: float = field(metadata=DISTANCE)
    distance_to_goal: float = field(metadata=DISTANCE)
    success: bool
    stopped: bool
    steps: int = field(metadata=COUNT)
    collisions: int = field(metadata=COUNT)
    extra: Mapping[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """JSON-safe dict (non-finite distances become None)."""
        d = asdict(self)
        for k in ("geodesic_distance", "path_length", "distance_to_goal"):
            if not math.isfinite(d[k]):
                d[k] = None
        d["spl"] = spl(self)
        d["soft_spl"] = soft_spl(self)
        return d

    @staticmethod
    def from_json(d: Mapping[str, Any]) -> EpisodeRecord:
        """Inverse of :meth:`to_json`, every field checked (:func:`fields_from_json`); the derived keys
        (``spl``, ``soft_spl``) are ignored: they are recomputed from the fields.

        Raises:
            RecordFieldError: a missing field or a value of the wrong type or range (one line).
        """
        return EpisodeRecord(**fields_from_json(EpisodeRecord, d))


class EpisodeLike(Protocol):
    """What a record needs of an episode (:class:`~semnav.sim.episodes.EpisodeSpec` is one)."""

    @property
    def episode_id(self) -> str: ...

    @property
    def house_id(self) -> str: ...

    @property
    def object_category(self) -> str: ...

    @property
    def geodesic_distance(self) -> float: ...


def record_of(spec: EpisodeLike, agent_name: str, info: Mapping[str, Any],
              extra: dict[str, Any] | None = None) -> EpisodeRecord:
    """The :class:`EpisodeRecord` of an episode as an env's ``info`` describes it (so far, or at its end).

    Args:
        spec: the episode.
        agent_name: written into the record.
        info: an env info with ``path_length`` (metres), ``distance_to_goal`` (metres),
            ``success``, ``stopped``, ``steps`` and ``collisions``.
        extra: the record's ``extra``.
    """
    return EpisodeRecord(
        episode_id=spec.episode_id,
        house_id=spec.house_id,
        object_category=spec.object_category,
        agent=agent_name,
        geodesic_distance=spec.geodesic_distance,
        path_length=float(info["path_length"]),
        distance_to_goal=float(info["distance_to_goal"]),
        success=bool(info["success"]),
        stopped=bool(info["stopped"]),
        steps=int(info["steps"]),
        collisions=int(info["collisions"]),
        extra=extra,
    )


def success(rec: EpisodeRecord) -> float:
    """1.0 for a success, else 0.0."""
    return 1.0 if rec.success else 0.0


def spl(rec: EpisodeRecord) -> float:
    """Success weighted by path length, in [0, 1].

    >>> r = EpisodeRecord("e", "h", "bed", "a", 4.0, 5.0, 0.0, True, True, 30, 0)
    >>> spl(r)
    0.8
    """
    if not rec.success:
        return 0.0
    geo, p = rec.geodesic_distance, rec.path_length
    if geo <= 0:
        return 1.0
    return float(geo / max(p, geo))


def soft_spl(rec: EpisodeRecord) -> float:
    """Habitat's SoftSPL: progress toward the goal weighted by path efficiency, in [0, 1]."""
    geo, p, d = rec.geodesic_distance, rec.path_length, rec.distance_to_goal
    if geo <= 0:
        return 1.0
    if not math.isfinite(d):
        return 0.0
    progress = max(0.0, 1.0 - d / geo)
    return float(progress * geo / max(p, geo))


def distance_to_goal(rec: EpisodeRecord) -> float:
    """Final geodesic distance to the nearest view point, metres."""
    return rec.distance_to_goal


def path_length(rec: EpisodeRecord) -> float:
    """Metres walked."""
    return rec.path_length


def steps(rec: EpisodeRecord) -> int:
    """Actions taken."""
    return rec.steps


def collisions(rec: EpisodeRecord) -> int:
    """Blocked moves."""
    return rec.collisions


def summarize(records: Iterable[EpisodeRecord]) -> dict[str, Any]:
    """Means over episodes: success_rate, spl, soft_spl, distance_to_goal, path_length, steps, collisions."""
    recs = list(records)
    n = len(recs)
    if n == 0:
        return {"episodes": 0, "success_rate": float("nan"), "spl": float("nan"), "soft_spl": float("nan")}

    def mean(xs: list[float]) -> float:
        xs = [x for x in xs if math.isfinite(x)]
        return float(sum(xs) / len(xs)) if xs else float("nan")

    return {
        "episodes": n,
        "success_rate": mean([success(r) for r in recs]),
        "spl": mean([spl(r) for r in recs]),
        "soft_spl": mean([soft_spl(r) for r in recs]),
        "distance_to_goal": mean([r.distance_to_goal for r in recs]),
        "path_length": mean([r.path_length for r in recs]),
        "steps": mean([float(r.steps) for r in recs]),
        "collisions": mean([float(r.collisions) for r in recs]),
    }


__all__ = [
    "COUNT",
    "DISTANCE",
    "EpisodeLike",
    "EpisodeRecord",
    "RecordFieldError",
    "collisions",
    "distance_to_goal",
    "fields_from_json",
    "path_length",
    "record_of",
    "soft_spl",
    "spl",
    "steps",
    "success",
    "summarize",
]
