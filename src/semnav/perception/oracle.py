"""``GroundTruthDetector``: detections read from the simulator's semantic/instance frames.

A stand-in for YOLO + MobileSAM on the embedded simulator. It sees exactly what the camera sees:
each visible instance of the target whose mask covers at least ``min_area_frac`` of the image and
whose median depth is within ``max_range_m`` is detected. ``miss_rate`` drops true detections at
random; ``false_positive_rate`` reports, at random, the largest visible non-target object as the
target, so that stop logic meets wrong detections. Randomness is seeded per instance.

Persistent confusions (``confusion_prob`` > 0, off by default). A real detector's mistakes are not
independent per frame: the same armchair is called a sofa from every similar view. ``confusions``
names, per target, the distractor categories it is mistaken for (``sofa:chair,tv_monitor:cabinet``
or a mapping ``{"sofa": ["chair"], "tv_monitor": ["cabinet"]}``). Each instance of a distractor
category of the current target is drawn, once per episode, *confused* with probability
``confusion_prob`` or not; a confused instance is reported as the target in every frame it is
visible (its own mask and box, score ``confusion_score``; the same ``min_area_frac`` and
``max_range_m`` as true detections, never dropped by ``miss_rate``), a non-confused one never.

The draw is a pure function of (``seed``, the episode key, the instance id): ``u`` is a 64-bit hash
of the three read as a fraction in [0, 1), and the instance is confused when ``u < confusion_prob``
(so an instance confused at 0.3 is confused at 0.5 too). The episode key is the ``episode`` given to
:meth:`GroundTruthDetector.reset`, or else a digest of the first label frame after the reset (the
episode's first view, which the episode alone fixes): draws do not depend on which worker ran an
episode or in which order. No draw touches the miss / false-positive random stream, so with
``confusion_prob=0`` (the default) every detection is what it was without the mode.

:attr:`GroundTruthDetector.confusion_draws`, :attr:`~GroundTruthDetector.confused_instances` and
:attr:`~GroundTruthDetector.reported_confusions` record, for the episode so far, which distractor
instances were seen, which were drawn confused and which were reported as the target, for an
evaluation of how often an agent is led to a wrong object.
"""

from __future__ import annotations

import difflib
import hashlib
import types
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from semnav.categories import SEMANTIC_ID, STRUCTURE_CATEGORIES, lookup
from semnav.config import suggest
from semnav.datatypes import Detection, LabelFrames
from semnav.interfaces import DetectorBase

_NON_OBJECT = {SEMANTIC_ID[c] for c in ("wall", "floor", "ceiling", "door_frame", "window")}

_OBJECT_NAMES: tuple[str, ...] = tuple(c for c in SEMANTIC_ID if c not in STRUCTURE_CATEGORIES)
"""Category names a confusion may name: every simulator category but walls, floors, ceilings, door frames, windows."""

DEFAULT_CONFUSIONS = "chair:stool,chair:footstool,bed:sofa,bed:dog_bed,plant:vase,toilet:sink," \
                     "tv_monitor:painting,tv_monitor:cabinet,sofa:chair,sofa:ottoman"
"""Default table (target:distractor pairs). Armchairs are ``chair`` in both worlds (the procedural
``armchair``, ProcTHOR's ``ArmChair``), hence ``sofa:chair``; ``stool``, ``footstool``, ``dog_bed``,
``vase``, ``painting`` and ``ottoman`` occur in ProcTHOR houses only."""

_MASK64 = (1 << 64) - 1


def parse_confusions(value: str | Mapping[str, Any] | None) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The confusion table ``target -> distractor categories`` of a config value, checked.

    Args:
        value: ``"target:distractor,target:distractor,..."`` (a target may repeat; ``;`` also
            separates pairs; ``""`` or None: no confusions) or a mapping target -> a distractor
            name or a list of them.

    Returns:
        ``((target, (distractor, ...)), ...)`` in the order given, duplicates dropped.

    Raises:
        ValueError: a malformed pair, a name that is no simulator object category (the message
            names the key ``confusions`` and the nearest valid name), a target given as its own
            distractor.

    >>> parse_confusions("sofa:chair,sofa:ottoman,tv_monitor:cabinet")
    (('sofa', ('chair', 'ottoman')), ('tv_monitor', ('cabinet',)))
    >>> parse_confusions({"chair": "stool"})
    (('chair', ('stool',)),)
    """
    pairs: list[tuple[str, str]] = []
    if value is None:
        return ()
    if isinstance(value, str):
        for item in value.replace(";", ",").split(","):
            item = item.strip()
            if not item:
                continue
            target, sep, distractor = item.partition(":")
            if not sep or not target.strip() or not distractor.strip():
                raise ValueError(f"confusions: {item!r} is not TARGET:DISTRACTOR (e.g. 'sofa:chair')")
            pairs.append((target.strip(), distractor.strip()))
    elif isinstance(value, Mapping):
        for target, ds in value.items():
            names = [ds] if isinstance(ds, str) else ds
            if not isinstance(target, str) or not isinstance(names, (list, tuple)) or \
                    not all(isinstance(d, str) for d in names):
                raise ValueError(f"confusions: {target!r}: expected a distractor name or a list of names, got {ds!r}")
            pairs.extend((target.strip(), str(d).strip()) for d in names)
    else:
        raise ValueError(f"confusions: expected 'target:distractor,...' or a mapping, got {value!r}")
    table: dict[str, list[str]] = {}
    for target, distractor in pairs:
        for role, name in (("target", target), ("distractor", distractor)):
            if name not in _OBJECT_NAMES:
                raise ValueError(f"confusions: unknown {role} category {name!r}{_nearest(name)}")
        if distractor == target:
            raise ValueError(f"confusions: {target!r} cannot be its own distractor")
        ds = table.setdefault(target, [])
        if distractor not in ds:
            ds.append(distractor)
    return tuple((t, tuple(ds)) for t, ds in table.items())


def _nearest(name: str) -> str:
    """``"; did you mean 'x'?"`` naming the nearest object category (:func:`semnav.config.suggest`,
    and the closest name at all where it finds none close enough)."""
    named = lookup(name)  # "couch" -> "sofa", "tv" -> "tv_monitor" (the vocabulary)
    if named is not None and named != name:
        return f"; did you mean {named!r}?"
    if name in STRUCTURE_CATEGORIES:
        return f" ({name!r} is structure, not an object)"
    hint = suggest(name, list(_OBJECT_NAMES))
    if hint.startswith("; did you mean"):
        return hint
    close = difflib.get_close_matches(name, _OBJECT_NAMES, n=1, cutoff=0.0)
    return f"; did you mean {close[0]!r}?" if close else ""


def _format_confusions(table: tuple[tuple[str, tuple[str, ...]], ...]) -> str:
    return ",".join(f"{t}:{d}" for t, ds in table for d in ds)


@dataclass(frozen=True)
class GroundTruthDetectorConfig:
    """Knobs of the ground-truth detector.

    Attributes:
        min_area_frac: smallest mask, as a fraction of the image's pixels.
        max_range_m: farthest detection (median depth of the mask), metres.
        miss_rate: probability of dropping each true detection, per frame.
        false_positive_rate: probability, per frame, of reporting a non-target object as the target.
        seed: RNG seed for misses and false positives, and for the confusion draws.
        confusions: target -> distractor categories it is mistaken for: ``"sofa:chair,tv_monitor:cabinet"``
            (pairs; a target may repeat) or a mapping ``{"sofa": ["chair"], ...}``; stored as the
            canonical pair string. Names are simulator categories (:data:`semnav.categories.SEMANTIC_ID`).
            Used only when ``confusion_prob`` > 0; default :data:`DEFAULT_CONFUSIONS`.
        confusion_prob: probability that an instance of a distractor category is confused, drawn
            once per instance and episode (0: the mode is off).
        confusion_score: the score of a confused instance's detections (true ones score 1.0).
    """

    min_area_frac: float = 0.0015
    max_range_m: float = 5.0
    miss_rate: float = 0.0
    false_positive_rate: float = 0.0
    seed: int = 0
    confusions: str | Mapping[str, Any] | None = DEFAULT_CONFUSIONS
    confusion_prob: float = 0.0
    confusion_score: float = 0.7

    def __post_init__(self) -> None:
        for name, v in (("miss_rate", self.miss_rate), ("false_positive_rate", self.false_positive_rate),
                        ("confusion_prob", self.confusion_prob), ("confusion_score", self.confusion_score)):
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        object.__setattr__(self, "confusions", _format_confusions(parse_confusions(self.confusions)))

    @property
    def confusion_table(self) -> dict[str, tuple[str, ...]]:
        """``confusions`` as target -> distractor category names."""
        return dict(parse_confusions(self.confusions))


def _box(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def confusion_draw(seed: int, episode: str, instance_id: int) -> float:
    """The uniform number in [0, 1) that decides whether ``instance_id`` is confused in ``episode``.

    A 64-bit BLAKE2b hash of ``(seed, episode, instance_id)``: the same on every platform and
    Python; an instance is confused when the number is below ``confusion_prob``.
    """
    key = f"{int(seed) & _MASK64}|{episode}|{int(instance_id)}".encode()
    return int.from_bytes(hashlib.blake2b(key, digest_size=8, person=b"semnav-confuse").digest(), "big") / 2.0**64


class GroundTruthDetector(DetectorBase):
    """Detector from simulator labels (see module docstring)."""

    config_cls = GroundTruthDetectorConfig
    needs_labels = True  # reads Privileged.labels: simulator only

    def __init__(self, config: GroundTruthDetectorConfig = GroundTruthDetectorConfig()) -> None:
        self.config = config
        self._rng = np.random.default_rng(config.seed)
        self._table = config.confusion_table if config.confusion_prob > 0 else {}
        self._episode: str | None = None
        self._draws: dict[int, bool] = {}
        self._reported: set[int] = set()

    @classmethod
    def from_config(cls, config: GroundTruthDetectorConfig) -> GroundTruthDetector:
        """Build from its config (the registry's constructor)."""
        return cls(config)

    def reset(self, episode: int | str | None = None) -> None:
        """Restart the random stream (call at each episode start for reproducible episodes).

        Args:
            episode: the episode's key for the confusion draws (an episode id or seed); None: a
                digest of the first label frame seen after this reset.
        """
        self._rng = np.random.default_rng(self.config.seed)
        self._episode = None if episode is None else f"e:{episode}"
        self._draws = {}
        self._reported = set()

    @property
    def confusion_draws(self) -> Mapping[int, bool]:
        """Instance id -> drawn confused, for every distractor instance visible this episode so far (read-only)."""
        return types.MappingProxyType(self._draws)

    @property
    def confused_instances(self) -> frozenset[int]:
        """Ids of the distractor instances visible this episode so far that were drawn confused."""
        return frozenset(i for i, c in self._draws.items() if c)

    @property
    def reported_confusions(self) -> frozenset[int]:
        """Ids of the confused instances reported as the target at least once this episode."""
        return frozenset(self._reported)

    def detect(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> list[Detection]:
        """Detections of ``target`` in this frame; ``labels`` are required (simulator only).

        ``target`` is a name as typed: the vocabulary gives its category (:func:`semnav.categories.lookup`:
        "couch" is a sofa, "Television" a tv_monitor); detections carry ``target`` as given.
        """
        if labels is None:
            raise ValueError("GroundTruthDetector needs the simulator's label frames (info['labels'])")
        category = lookup(target)
        if category is None:  # a name no category of our worlds has: nothing to see
            return []
        cfg = self.config
        sem, inst = labels.semantic, labels.instance
        min_px = cfg.min_area_frac * sem.size
        out: list[Detection] = []
        tid = SEMANTIC_ID[category]
        ids = np.unique(inst[(sem == tid) & (inst > 0)])
        for i in ids:
            mask = (inst == i) & (sem == tid)
            if mask.sum() < min_px or not self._in_range(mask, labels):
                continue
            if cfg.miss_rate > 0 and self._rng.random() < cfg.miss_rate:
                continue
            out.append(Detection(target, 1.0, mask, _box(mask)))
        confused = self._confusions(target, category, labels, min_px) if category in self._table else []
        out.extend(confused)
        if cfg.false_positive_rate > 0 and self._rng.random() < cfg.false_positive_rate:
            others = (inst > 0) & (sem != tid) & ~np.isin(sem, list(_NON_OBJECT))
            for d in confused:  # already reported as the target: not again
                others &= ~d.mask
            if others.any():
                vals, counts = np.unique(inst[others], return_counts=True)
                j = int(vals[np.argmax(counts)])
                mask = (inst == j) & others
                if mask.sum() >= min_px and self._in_range(mask, labels):
                    out.append(Detection(target, 0.6, mask, _box(mask)))
        return out

    def _confusions(self, target: str, category: str, labels: LabelFrames, min_px: float) -> list[Detection]:
        """Detections of the confused distractor instances of ``category`` in this frame (named ``target``)."""
        sem, inst = labels.semantic, labels.instance
        if self._episode is None:
            h = hashlib.blake2b(digest_size=8, person=b"semnav-episode")
            for a in (sem, inst):
                h.update(str(a.shape).encode())
                h.update(np.ascontiguousarray(a, dtype="<i4").tobytes())
            self._episode = f"v:{h.hexdigest()}"
        cfg = self.config
        out: list[Detection] = []
        for name in self._table[category]:
            did = SEMANTIC_ID[name]
            of_cat = (sem == did) & (inst > 0)
            if not of_cat.any():
                continue
            for i in np.unique(inst[of_cat]):
                iid = int(i)
                if iid not in self._draws:
                    self._draws[iid] = confusion_draw(cfg.seed, self._episode, iid) < cfg.confusion_prob
                if not self._draws[iid]:
                    continue
                mask = (inst == i) & (sem == did)
                if mask.sum() < min_px or not self._in_range(mask, labels):
                    continue
                self._reported.add(iid)
                out.append(Detection(target, cfg.confusion_score, mask, _box(mask)))
        return out

    def _in_range(self, mask: NDArray[np.bool_], labels: LabelFrames) -> bool:
        if labels.depth_m is None:
            return True
        d = labels.depth_m[mask]
        d = d[np.isfinite(d)]
        return d.size > 0 and float(np.median(d)) <= self.config.max_range_m
