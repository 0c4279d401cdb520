"""Import habitat-lab with one-line errors for the known pitfalls (the only place that imports it first).

* habitat-lab absent: :class:`~semnav.errors.DependencyNotInstalled` (``pip install "semnav[habitat]"``);
* habitat-lab present, habitat-sim absent (habitat-sim is not on PyPI: conda or a source build);
* habitat-lab and habitat-sim of different minor versions (habitat-lab 0.3.x runs with habitat-sim 0.3.x);
* ``opencv-python`` (habitat-lab's) and ``opencv-python-headless`` (ours) both installed at different
  versions: they install the same ``cv2`` package over each other.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import re
from typing import Any

from semnav.errors import DependencyNotInstalled, SemNavError

HABITAT_SIM_INSTALL = ("conda install -c conda-forge -c aihabitat habitat-sim=0.3.3 headless "
                       "(habitat-sim is not on PyPI; see docs/habitat.md)")
COMPILED = ("habitat_sim", "magnum", "corrade")


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def check_cv2() -> None:
    """Refuse two OpenCV distributions of different versions over one ``cv2``."""
    gui, headless = _version("opencv-python"), _version("opencv-python-headless")
    if gui and headless and gui.split(".")[:3] != headless.split(".")[:3]:
        raise SemNavError(f"opencv-python {gui} (habitat-lab's) and opencv-python-headless {headless} (semnav's) "
                          f"are both installed and overwrite each other's cv2: pip install "
                          f"opencv-python-headless=={gui}")


def minor(version: str) -> tuple[int, ...]:
    """``(major, minor)`` of a version string ("0.3.320250127" -> (0, 3)).

    >>> minor("0.3.320250127"), minor("0.2.5")
    ((0, 3), (0, 2))
    """
    parts = []
    for p in version.split(".")[:2]:
        m = re.match(r"\d+", p)
        parts.append(int(m.group()) if m else 0)
    return tuple(parts)


def check_versions(lab: str, sim: str) -> None:
    """Refuse habitat-lab and habitat-sim of different major.minor versions."""
    if minor(lab) != minor(sim):
        raise SemNavError(f"habitat-lab {lab} does not run with habitat-sim {sim}: install the same minor version of "
                          f"both (e.g. habitat-lab 0.3.3 with habitat-sim 0.3.3; docs/habitat.md)")


def require_habitat() -> Any:
    """Import and return the ``habitat`` package after the checks in the module docstring.

    Raises:
        DependencyNotInstalled: habitat-lab or habitat-sim is missing.
        SemNavError: a version mismatch or fighting OpenCV packages.
    """
    try:
        habitat = importlib.import_module("habitat")
    except ImportError as e:
        name = (e.name or "").split(".")[0]
        if name in COMPILED:
            raise DependencyNotInstalled(f"habitat-lab is installed but its compiled module {name!r} is not; "
                                         f"{HABITAT_SIM_INSTALL}; semnav's habitat support", "habitat",
                                         "habitat-sim") from None
        if name == "habitat":
            raise DependencyNotInstalled("semnav.envs.habitat", "habitat", "habitat-lab") from None
        raise
    check_cv2()
    sim = importlib.import_module("habitat_sim")
    lab_version = str(getattr(habitat, "__version__", "0"))
    sim_version = str(getattr(sim, "__version__", lab_version))
    check_versions(lab_version, sim_version)
    return habitat


__all__ = ["check_cv2", "check_versions", "minor", "require_habitat"]
