"""Seeded procedural houses: a rectilinear floor plan, doors, windows and furniture by room-type priors.

:func:`generate_house` turns a seed into a validated :class:`~semnav.sim.house.House` with id
``proc-<seed>``. Every random draw comes from one ``numpy.random.Generator(PCG64(seed))``; nothing
iterates over a set or dict whose order could change, so the same seed gives an equal house.

The generator, one job per module (all lengths in metres; everything is built in a canonical frame
and turned into the world frame at the end):

* :mod:`~semnav.sim.procedural.config`: :class:`ProceduralConfig`, the parameters;
* :mod:`~semnav.sim.procedural.geometry`: the canonical frame, the 5 cm layout lattice, rectangles;
* :mod:`~semnav.sim.procedural.layout`: room types and the hallway-spine floor plan, boundary segments;
* :mod:`~semnav.sim.procedural.openings`: doors and archways connecting rooms, windows;
* :mod:`~semnav.sim.procedural.catalogue`: furniture items, their categories and size ranges;
* :mod:`~semnav.sim.procedural.room`: a room being furnished and its placement primitives;
* :mod:`~semnav.sim.procedural.groups`: furniture groups (bed and nightstands, table and chairs, ...);
* :mod:`~semnav.sim.procedural.furnishing`: the per-room-type furniture rules (data tables) and
  their application;
* :mod:`~semnav.sim.procedural.navigability`: the per-room navigability rule and its repair;
* :mod:`~semnav.sim.procedural.generate`: assembly into a :class:`~semnav.sim.house.House`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from semnav.sim.procedural.config import ProceduralConfig

if TYPE_CHECKING:
    from semnav.sim.procedural.generate import generate_house

__all__ = ["ProceduralConfig", "generate_house"]


def __getattr__(name: str) -> Any:
    """``generate_house`` on first use: the generator pulls scipy.cluster and shapely (about 0.5 s), which a
    command that only reads :class:`ProceduralConfig` (every CLI start) should not pay."""
    if name == "generate_house":
        from semnav.sim.procedural.generate import generate_house

        return generate_house
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
