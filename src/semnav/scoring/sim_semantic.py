"""A stand-in for a VLM on the embedded simulator: likelihoods from what the camera sees.

:class:`SimSemanticScorer` is the default frontier scorer on the embedded simulator, where no VLM
is at hand. It imitates what a VLM would judge from one frame, using only the ground-truth
:class:`~semnav.datatypes.LabelFrames` rendered for that frame (the pixels the camera sees, nothing
behind walls, no map, no episode goal position).

The formula
-----------
Let ``N = H * W`` and, for a pixel set ``S``, its view fraction ``f(S) = |S| / N``. A fraction
becomes a strength through the saturating ``g(f; s) = 1 - exp(-f / s)`` (``s`` is the fraction at
which a cue counts for 63 %). Each cue gives an independent chance ``e`` of finding the target
this way, combined by a noisy-OR::

    raw = 1 - (1 - base) * (1 - e_target) * prod_rooms (1 - e_room) * prod_objects (1 - e_obj) * (1 - e_open)

* ``e_target = target_visible * g(f(target pixels); target_scale)``: the target itself in view.
* ``e_room = room_prior[target][type] * g(f(pixels of that room); room_scale)`` for every room
  index visible (floor, walls, furniture; a room seen through a doorway counts by its pixels).
* ``e_obj = object_prior[target][c] * g(f(pixels of category c); object_scale)`` for every other
  visible category (a nightstand suggests a bed).
* ``e_open = beyond_weight * generic_room_prior(target) * O``, the chance that rooms not yet seen
  hold the target, scaled by how much the view leads on:
  ``O = 1 - (1 - g(f(door_frame); door_scale)) (1 - g(f(hallway rooms); hall_scale)) (1 - g(f(depth >= far_depth_m)); far_scale))``.

The priors are the tables of :mod:`semnav.scoring.priors` (``priors``: ``hand``, the hand-written tables
for the six ObjectNav targets and the ones derived from house data for every other category, or
``derived`` for all). ``target`` is a name as typed: the vocabulary gives its category
(:func:`semnav.categories.lookup`: "couch" is scored as a sofa), so every object category has priors.

Imperfect-VLM knobs (applied in this order to ``raw``)
------------------------------------------------------
``p = sigmoid(logit(raw) / temperature + bias)`` (temperature > 1 flattens towards 0.5, < 1
sharpens; bias > 0 is over-optimistic); ``invert`` returns ``1 - p``; with probability
``flip_prob`` a call returns ``1 - p``; Gaussian noise of std ``noise_sigma`` is added; the result
is clipped to [0, 1]. Randomness is seeded by ``seed``; with ``noise_per_view`` (default) it is
drawn from a hash of (seed, target, label frames), so the same view always gets the same answer
regardless of call order (like a temperature-0 VLM behind a cache); otherwise one seeded stream
per scorer instance is used, in call order.

With ``labels=None`` (or a name that is no category) the scorer returns ``neutral`` and counts a failure.
"""

from __future__ import annotations

import hashlib
import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from semnav.categories import ALL_CATEGORIES, SEMANTIC_ID, lookup
from semnav.datatypes import Fallback, LabelFrames
from semnav.errors import ConfigError
from semnav.interfaces import ScorerBase
from semnav.scoring.priors import (
    PRIOR_SOURCES,
    generic_room_prior,
    normalize_room_type,
    object_prior_vector,
    room_prior_vector,
)
from semnav.vlm.image import check_rgb
from semnav.vlm.usage import UsageCounter, VLMUsage

log = logging.getLogger(__name__)

_EPS = 1e-6
_DOOR_ID = SEMANTIC_ID["door_frame"]


@dataclass(frozen=True)
class SimSemanticConfig:
    """Settings of :class:`SimSemanticScorer` (see the module docstring for the formula).

    Attributes:
        neutral: likelihood returned without labels or for an unknown target.
        base: likelihood of a view with no cue at all (a blank wall).
        target_visible: likelihood when the target fills a good part of the view.
        target_scale: view fraction at which the target's own pixels count for 63 %.
        room_scale: view fraction at which a room's pixels count for 63 %.
        object_scale: view fraction at which an object category counts for 63 %.
        door_scale: view fraction of door-frame pixels counting for 63 % of "leads on".
        hall_scale: view fraction of hallway pixels counting for 63 % of "leads on".
        far_depth_m: depth in metres from which a pixel counts as a long line of sight.
        far_scale: view fraction of far pixels counting for 63 % of "leads on".
        beyond_weight: weight of the unseen-rooms term ``e_open``.
        temperature: logit temperature (> 0); 1 keeps the estimate.
        bias: logit offset; 0 keeps the estimate.
        invert: return ``1 - p`` always (an adversarial VLM).
        flip_prob: probability in [0, 1] that a call returns ``1 - p``.
        noise_sigma: std of Gaussian noise added to the likelihood (probability units).
        noise_per_view: draw noise/flips from a hash of the view (True) or one stream (False).
        seed: seed of the noise and flips.
        priors: where the co-occurrence priors come from: ``hand`` (the hand-written tables for the six
            ObjectNav targets, derived ones for every other category) or ``derived`` (derived for all);
            see :mod:`semnav.scoring.priors`.
    """

    neutral: float = 0.5
    base: float = 0.02
    target_visible: float = 0.98
    target_scale: float = 0.002
    room_scale: float = 0.05
    object_scale: float = 0.02
    door_scale: float = 0.01
    hall_scale: float = 0.1
    far_depth_m: float = 3.5
    far_scale: float = 0.1
    beyond_weight: float = 0.5
    temperature: float = 1.0
    bias: float = 0.0
    invert: bool = False
    flip_prob: float = 0.0
    noise_sigma: float = 0.0
    noise_per_view: bool = True
    seed: int = 0
    priors: str = "hand"

    def __post_init__(self) -> None:
        if self.priors not in PRIOR_SOURCES:
            raise ConfigError(f"priors must be one of {', '.join(PRIOR_SOURCES)}, got {self.priors!r}")
        shares = {"neutral": self.neutral, "base": self.base, "target_visible": self.target_visible,
                  "beyond_weight": self.beyond_weight, "flip_prob": self.flip_prob}
        for name, v in shares.items():
            if not 0.0 <= v <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {v}")
        scales = {"target_scale": self.target_scale, "room_scale": self.room_scale, "object_scale": self.object_scale,
                  "door_scale": self.door_scale, "hall_scale": self.hall_scale, "far_scale": self.far_scale}
        for name, v in scales.items():
            if not v > 0.0:
                raise ConfigError(f"{name} must be > 0, got {v}")
        if not self.temperature > 0.0:
            raise ConfigError(f"temperature must be > 0, got {self.temperature}")
        if self.noise_sigma < 0.0:
            raise ConfigError(f"noise_sigma must be >= 0, got {self.noise_sigma}")
        if self.far_depth_m <= 0.0:
            raise ConfigError(f"far_depth_m must be > 0 metres, got {self.far_depth_m}")


@dataclass(frozen=True)
class SimSemanticEvidence:
    """The cues behind one estimate (for plots and debugging).

    Attributes:
        target_fraction: view fraction of the target's pixels.
        rooms: (room type, view fraction, prior) per visible room index.
        objects: (category, view fraction, prior) per visible category with a non-zero prior.
        openness: ``O`` in [0, 1], how much the view leads on.
        raw: the noisy-OR estimate in [0, 1] before the imperfect-VLM knobs.
    """

    target_fraction: float
    rooms: tuple[tuple[str, float, float], ...]
    objects: tuple[tuple[str, float, float], ...]
    openness: float
    raw: float


def _g(f: NDArray[np.float64] | float, scale: float) -> NDArray[np.float64]:
    return 1.0 - np.exp(-np.asarray(f, dtype=np.float64) / scale)


def estimate(labels: LabelFrames, target: str, config: SimSemanticConfig) -> SimSemanticEvidence:
    """The noiseless estimate for one view (pure; the formula of the module docstring).

    Args:
        labels: the view's label frames; semantic/room/instance (H, W) int32, depth_m (H, W)
            metres or None (then no far-depth cue).
        target: an object category, or a name of one (:func:`semnav.categories.lookup`).
        config: coefficients.

    Raises:
        KeyError: for a name that is no object category.
        ValueError: for label frames of mismatched shapes or out-of-range room indices.
    """
    c = config
    category = lookup(target)
    if category is None:
        raise KeyError(target)
    target = category
    sem = np.asarray(labels.semantic)
    room = np.asarray(labels.room)
    if sem.ndim != 2 or room.shape != sem.shape:
        raise ValueError(f"semantic and room frames must be equal (H, W), got {sem.shape} and {room.shape}")
    n = float(sem.size)
    n_types = len(labels.room_types)

    sem_flat = sem.ravel()
    sem_counts = np.bincount(sem_flat[sem_flat >= 0], minlength=len(ALL_CATEGORIES))[: len(ALL_CATEGORIES)]
    sem_frac = sem_counts / n
    room_flat = room.ravel()
    room_valid = room_flat[room_flat >= 0]
    if room_valid.size and int(room_valid.max()) >= n_types:
        raise ValueError(f"room index {int(room_valid.max())} out of range for {n_types} room types")
    room_frac = np.bincount(room_valid, minlength=n_types)[:n_types] / n

    f_target = float(sem_frac[SEMANTIC_ID[target]])
    e_target = c.target_visible * float(_g(f_target, c.target_scale))

    room_p = room_prior_vector(target, tuple(labels.room_types), c.priors)
    e_rooms = room_p * _g(room_frac, c.room_scale)

    obj_p = object_prior_vector(target, c.priors)
    e_objs = obj_p * _g(sem_frac, c.object_scale)

    hall = np.array([normalize_room_type(t) == "hallway" for t in labels.room_types], dtype=bool)
    f_hall = float(room_frac[hall].sum()) if n_types else 0.0
    f_door = float(sem_frac[_DOOR_ID])
    f_far = 0.0
    if labels.depth_m is not None:
        d = np.asarray(labels.depth_m)
        if d.shape != sem.shape:
            raise ValueError(f"depth_m must be (H, W) like semantic, got {d.shape}")
        f_far = float(np.count_nonzero(np.isfinite(d) & (d >= c.far_depth_m))) / n
    openness = 1.0 - float(
        (1.0 - _g(f_door, c.door_scale)) * (1.0 - _g(f_hall, c.hall_scale)) * (1.0 - _g(f_far, c.far_scale))
    )
    e_open = c.beyond_weight * generic_room_prior(target, c.priors) * openness

    miss = (1.0 - c.base) * (1.0 - e_target) * float(np.prod(1.0 - e_rooms)) * float(np.prod(1.0 - e_objs))
    miss *= 1.0 - e_open
    raw = min(1.0, max(0.0, 1.0 - miss))

    seen_rooms = np.flatnonzero(room_frac > 0)
    rooms = tuple((labels.room_types[i], float(room_frac[i]), float(room_p[i])) for i in seen_rooms)
    seen_objs = np.flatnonzero((sem_frac > 0) & (obj_p > 0))
    objects = tuple((ALL_CATEGORIES[i], float(sem_frac[i]), float(obj_p[i])) for i in seen_objs)
    return SimSemanticEvidence(f_target, rooms, objects, openness, raw)


def miscalibrate(raw: float, config: SimSemanticConfig) -> float:
    """Apply temperature, bias and ``invert`` (deterministic knobs) to a likelihood in [0, 1].

    >>> miscalibrate(0.8, SimSemanticConfig())
    0.8
    >>> round(miscalibrate(0.8, SimSemanticConfig(temperature=1e9)), 6)
    0.5
    """
    p = raw
    if config.temperature != 1.0 or config.bias != 0.0:
        q = min(1.0 - _EPS, max(_EPS, raw))
        z = math.log(q / (1.0 - q)) / config.temperature + config.bias
        p = 1.0 / (1.0 + math.exp(-z))
    if config.invert:
        p = 1.0 - p
    return p


class SimSemanticScorer(ScorerBase):
    """:class:`~semnav.interfaces.FrontierScorer` stand-in for a VLM on the embedded simulator.

    Args:
        config: coefficients and imperfect-VLM knobs; None uses the defaults.
    """

    config_cls = SimSemanticConfig

    needs_labels = True  # reads Privileged.labels: simulator only

    def __init__(self, config: SimSemanticConfig | None = None) -> None:
        self.config = config if config is not None else SimSemanticConfig()
        self._usage = UsageCounter()
        self._rng = np.random.default_rng(int(self.config.seed) & 0xFFFFFFFFFFFFFFFF)
        self._warned: set[str] = set()

    @classmethod
    def from_config(cls, config: SimSemanticConfig) -> SimSemanticScorer:
        """Build from a :class:`SimSemanticConfig`."""
        return cls(config)

    def __repr__(self) -> str:
        return f"SimSemanticScorer({self.config!r})"

    def usage(self) -> VLMUsage:
        """A frozen snapshot of the usage counters (``calls`` and ``failures`` only)."""
        return self._usage.snapshot()

    def explain(self, labels: LabelFrames, target: str) -> SimSemanticEvidence:
        """The cues and noiseless estimate for one view (no counters, no noise)."""
        return estimate(labels, target, self.config)

    def score(self, rgb: NDArray[np.uint8], target: str, labels: LabelFrames | None = None) -> float:
        """Likelihood in [0, 1] of finding ``target`` by moving in the direction of this view.

        Args:
            rgb: (H, W, 3) uint8 frame (only its shape is used: it must match the labels).
            target: a target category name.
            labels: the frame's ground-truth label frames; None returns ``neutral`` (a
                :class:`~semnav.datatypes.Fallback`, as for a target without a prior).

        Raises:
            ValueError: for a malformed ``rgb`` or labels not aligned with it (a caller bug).
        """
        check_rgb(rgb)
        self._usage.add(calls=1)
        c = self.config
        if labels is None:
            self._usage.add(failures=1)
            return Fallback(c.neutral)
        if np.shape(labels.semantic) != rgb.shape[:2]:
            raise ValueError(
                f"labels are {np.shape(labels.semantic)}, rgb is {rgb.shape[:2]}; they must align"
            )
        category = lookup(target)
        if category is None:
            self._usage.add(failures=1)
            if target not in self._warned:
                self._warned.add(target)
                log.warning(
                    "SimSemanticScorer has no prior for %r; returning neutral %.3f", target, c.neutral
                )
            return Fallback(c.neutral)
        p = miscalibrate(estimate(labels, category, c).raw, c)
        if c.flip_prob > 0.0 or c.noise_sigma > 0.0:
            rng = self._view_rng(labels, category) if c.noise_per_view else self._rng
            if c.flip_prob > 0.0 and rng.random() < c.flip_prob:
                p = 1.0 - p
            if c.noise_sigma > 0.0:
                p += float(rng.normal(0.0, c.noise_sigma))
        return min(1.0, max(0.0, p))

    def _view_rng(self, labels: LabelFrames, target: str) -> np.random.Generator:
        h = hashlib.blake2b(digest_size=16)
        h.update(target.encode())
        for a in (labels.semantic, labels.room):
            arr = np.ascontiguousarray(a)
            h.update(str(arr.shape).encode())
            h.update(arr.tobytes())
        words = np.frombuffer(h.digest(), dtype=np.uint32).tolist()
        return np.random.default_rng(np.random.SeedSequence([int(self.config.seed) & 0xFFFFFFFF, *words]))
