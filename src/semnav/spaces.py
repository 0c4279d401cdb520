"""Plain descriptions of observation and action spaces (no gymnasium needed).

An env declares what it observes and what it accepts with these; an adapter turns them into a
framework's own spaces (:func:`semnav.envs.gymnasium.observation_space` into ``gymnasium.spaces``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from semnav.categories import TARGET_CATEGORIES
from semnav.datatypes import Action, CameraSpec


@dataclass(frozen=True)
class BoxSpace:
    """An array of one shape and dtype with elementwise bounds.

    Attributes:
        low: lower bound of every element (in ``dtype``).
        high: upper bound of every element (in ``dtype``).
        shape: the array's shape.
        dtype: numpy dtype name (``"uint8"``, ``"float32"``, ``"int64"``).
    """

    low: float
    high: float
    shape: tuple[int, ...]
    dtype: str


@dataclass(frozen=True)
class DiscreteSpace:
    """The integers ``0 .. n - 1``; ``names[i]`` says what ``i`` does."""

    n: int
    names: tuple[str, ...] = ()


ObservationSpace = Mapping[str, BoxSpace]
"""Observation key -> its box."""


def objectnav_observation_space(camera: CameraSpec, max_goal: int | None = None) -> dict[str, BoxSpace]:
    """Habitat's ObjectNav observations of a camera (``max_goal``: the largest ``objectgoal`` id the
    episodes may carry; None: HM3D's six targets, 5; open-vocabulary episodes carry semantic ids above).

    * ``rgb``: [0, 255], (H, W, 3) uint8;
    * ``depth``: [0, 1], (H, W, 1) float32, normalised over [min_depth, max_depth];
    * ``gps``: all finite float32, (2,), [forward, right] metres from the start;
    * ``compass``: [-pi, pi] rounded to float32, (1,) float32, radians, left positive;
    * ``objectgoal``: [0, 5] (or [0, ``max_goal``]), (1,) int64, the goal id (index in
      ``TARGET_CATEGORIES``; :func:`semnav.categories.object_goal` for any other category).
    """
    top = len(TARGET_CATEGORIES) - 1 if max_goal is None else max(int(max_goal), len(TARGET_CATEGORIES) - 1)
    h, w = camera.height, camera.width
    f32 = np.finfo(np.float32)
    pi = float(np.float32(math.pi))
    return {
        "rgb": BoxSpace(0, 255, (h, w, 3), "uint8"),
        "depth": BoxSpace(0.0, 1.0, (h, w, 1), "float32"),
        "gps": BoxSpace(float(f32.min), float(f32.max), (2,), "float32"),
        "compass": BoxSpace(-pi, pi, (1,), "float32"),
        "objectgoal": BoxSpace(0, top, (1,), "int64"),
    }


ACTION_SPACE = DiscreteSpace(len(Action), tuple(a.name for a in Action))
"""Habitat-lab's discrete ObjectNav actions (:class:`~semnav.datatypes.Action`: 0 STOP ... 3 TURN_RIGHT)."""


__all__ = ["ACTION_SPACE", "BoxSpace", "DiscreteSpace", "ObservationSpace", "objectnav_observation_space"]
