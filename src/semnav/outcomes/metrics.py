"""ObjectNav metrics as pure functions over an episode record.

Definitions follow habitat-lab (``Success``, ``SPL``, ``SoftSPL``, ``DistanceToGoal``):

* success: the agent called STOP inside the success region (a view point of a target instance).
* SPL = S * l / max(p, l), l = geodesic start -> nearest view point, p = path length walked.
* SoftSPL = max(0, 1 - d_T / l) * l / max(p, l), d_T = final geodesic distance to the goal.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, Protocol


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
    geodesic_distance: float
    path_length: float
    distance_to_goal: float
    success: bool
    stopped: bool
    steps: int
    collisions: int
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
        """Inverse of :meth:`to_json` (derived keys ignored)."""
        names = {f.name for f in fields(EpisodeRecord)}
        kw = {k: v for k, v in d.items() if k in names}
        for k in ("geodesic_distance", "path_length", "distance_to_goal"):
            if kw.get(k) is None:
                kw[k] = math.inf
        return EpisodeRecord(**kw)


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
    "EpisodeLike",
    "EpisodeRecord",
    "collisions",
    "distance_to_goal",
    "path_length",
    "record_of",
    "soft_spl",
    "spl",
    "steps",
    "success",
    "summarize",
]
