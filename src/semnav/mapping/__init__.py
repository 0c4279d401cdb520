"""The agent's map, built from depth and pose only (episode frame, x forward, y left, metres).

* :mod:`~semnav.mapping.grid`: :class:`GridFrame`, the one owner of world <-> cell transforms.
* :mod:`~semnav.mapping.projection`: depth image -> episode-frame points (and metres -> normalised depth).
* :mod:`~semnav.mapping.obstacle`: obstacle cells (height band) and navigability (agent radius).
* :mod:`~semnav.mapping.explored`: the visible wedge of a view (per-column ranges).
* :mod:`~semnav.mapping.frontiers`: frontier segments, midpoints and persistent ids.
* :mod:`~semnav.mapping.value`: value map V / C with the paper's confidence-weighted fusion (VLFM's
  cos^2 confidence; ``docs/fidelity.md``).
* :mod:`~semnav.mapping.episode_map`: :class:`EpisodeMap`, all layers of one episode.
"""

from __future__ import annotations

from semnav.mapping.episode_map import EpisodeMap, MapConfig
from semnav.mapping.explored import ExploredConfig, ViewWedge
from semnav.mapping.frontiers import FrontierConfig, FrontierTracker
from semnav.mapping.grid import GridFrame, Padding, Window
from semnav.mapping.obstacle import ObstacleConfig, ObstacleMap
from semnav.mapping.projection import DepthProjector, ProjectedDepth
from semnav.mapping.value import ValueMap, ValueMapConfig

__all__ = [
    "DepthProjector",
    "EpisodeMap",
    "ExploredConfig",
    "FrontierConfig",
    "FrontierTracker",
    "GridFrame",
    "MapConfig",
    "ObstacleConfig",
    "ObstacleMap",
    "Padding",
    "ProjectedDepth",
    "ValueMap",
    "ValueMapConfig",
    "ViewWedge",
    "Window",
]
