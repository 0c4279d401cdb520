"""semnav in habitat-lab: agents behind habitat's ``Agent`` API, our worlds behind its ``Simulator`` API.

Nothing here imports habitat until a name is used (``semnav.envs.habitat.HabitatAgent``, ...); without
habitat-lab that raises :class:`~semnav.errors.DependencyNotInstalled` (``pip install "semnav[habitat]"``).
Modules:

* :mod:`~semnav.envs.habitat.agent`: :class:`HabitatAgent` (imports habitat);
* :mod:`~semnav.envs.habitat.simulator`: the ``Semnav-v0`` simulator, registered on import (imports habitat);
* :mod:`~semnav.envs.habitat.env`: habitat.Env episodes for our runner (``semnav eval --env habitat``);
* :mod:`~semnav.envs.habitat.embodiment`: a habitat config's robot as our SimConfig (no habitat).

The ObjectNav-v1 export and import and the frame conversions (no habitat) are in
:mod:`semnav.datasets.habitat`.

See ``docs/habitat.md``.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "HabitatAgent": "semnav.envs.habitat.agent",
    "SemnavSim": "semnav.envs.habitat.simulator",
    "HabitatObjectNavEnv": "semnav.envs.habitat.env",
    "habitat_config": "semnav.envs.habitat.env",
    "sim_config_from_habitat": "semnav.envs.habitat.embodiment",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'semnav.envs.habitat' has no attribute {name!r}")


__all__ = sorted(_LAZY)
