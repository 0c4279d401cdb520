"""ProcTHOR from AI2's own packages: ``procthor``'s asset database and ``prior``'s ProcTHOR-10k.

* **Asset sizes.** AI2's ``procthor`` package (``pip install "semnav[procthor]"``) ships
  ``procthor/databases/asset-database.json``, every asset's objectType and bounding box.
  :func:`default_asset_sizes` finds that file with :func:`importlib.util.find_spec`, which locates a
  top-level package without running its ``__init__`` (``procthor.databases`` would import ai2thor
  and pandas); nothing is imported. :func:`~semnav.datasets.procthor.assets.load_asset_sizes` reads it as well as
  the reduced table.
* **ProcTHOR-10k.** ``--houses prior:procthor-10k/val`` (or ``train``, ``test``) loads that split with
  AI2's ``prior`` package, ``prior.load_dataset("procthor-10k")[split]``: prior downloads the
  dataset (a git clone from GitHub) into ``~/.prior`` on first use and checks GitHub on each load;
  semnav itself fetches nothing. Each house dict goes through
  :func:`~semnav.datasets.procthor.convert.house_from_procthor`, like a house of a ProcTHOR file. House ids are
  ``procthor-10k-val#<index>``, the 0-based index in the split.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import logging
from dataclasses import dataclass
from importlib.machinery import ModuleSpec
from pathlib import Path
from typing import Any

from semnav.datasets.procthor.assets import AssetTable
from semnav.datasets.procthor.convert import ProcTHORConfig, house_from_procthor
from semnav.errors import DependencyNotInstalled, HouseValidationError, ProcTHORFormatError, SemNavError
from semnav.sim.house import House

log = logging.getLogger(__name__)

ASSET_DATABASE = ("databases", "asset-database.json")
"""Where the asset database lies inside the ``procthor`` package."""

PRIOR_PREFIX = "prior:"
PRIOR_DATASETS: dict[str, tuple[str, ...]] = {"procthor-10k": ("train", "val", "test")}
"""The prior datasets ``--houses prior:NAME/SPLIT`` accepts, with their splits."""


class PriorNotInstalled(DependencyNotInstalled):
    """``--houses prior:...`` without AI2's ``prior`` package (not a semnav extra: ``pip install prior``)."""

    def __init__(self, what: str) -> None:
        SemNavError.__init__(self, f"{what} needs AI2's prior package, which downloads ProcTHOR-10k: pip install prior")
        self.extra = ""


def _find_spec(name: str) -> ModuleSpec | None:
    """The spec of a top-level package, without importing it (None if absent or unusable)."""
    try:
        return importlib.util.find_spec(name)
    except (ImportError, ValueError):  # ValueError: in sys.modules with no __spec__
        return None


def default_asset_sizes() -> Path | None:
    """``procthor/databases/asset-database.json`` of an installed ``procthor`` package, or None.

    The package is located, never imported.
    """
    spec = _find_spec("procthor")
    if spec is None:
        return None
    places = list(spec.submodule_search_locations or [])
    if not places and spec.origin:
        places = [str(Path(spec.origin).parent)]
    for place in places:
        path = Path(place).joinpath(*ASSET_DATABASE)
        if path.is_file():
            return path
    return None


@dataclass(frozen=True)
class PriorSplit:
    """One split of a prior dataset, e.g. ``PriorSplit("procthor-10k", "val")``."""

    dataset: str
    split: str

    @property
    def name(self) -> str:
        """The ``--houses`` value: ``prior:procthor-10k/val``."""
        return f"{PRIOR_PREFIX}{self.dataset}/{self.split}"


def is_prior(houses: str) -> bool:
    """Whether a ``--houses`` value names a prior dataset (``prior:...``)."""
    return houses.startswith(PRIOR_PREFIX)


def parse_prior(houses: str) -> PriorSplit:
    """``prior:DATASET/SPLIT`` as a :class:`PriorSplit`.

    Raises:
        SemNavError: not of that form, or a dataset or split semnav does not know.
    """
    rest = houses[len(PRIOR_PREFIX):] if is_prior(houses) else ""
    dataset, _, split = rest.partition("/")
    choices = ", ".join(f"{PRIOR_PREFIX}{d}/{s}" for d, splits in PRIOR_DATASETS.items() for s in splits)
    if dataset not in PRIOR_DATASETS or split not in PRIOR_DATASETS[dataset]:
        raise SemNavError(f"--houses {houses!r}: not a prior dataset split semnav reads (use one of {choices})")
    return PriorSplit(dataset, split)


def require_prior(houses: str) -> None:
    """Raise :class:`PriorNotInstalled` unless the ``prior`` package can be imported."""
    if _find_spec("prior") is None:
        raise PriorNotInstalled(f"--houses {houses}")


def _fetch_split(split: PriorSplit) -> Any:
    """The split's sequence of house dicts, from ``prior.load_dataset`` (imported here, lazily)."""
    require_prior(split.name)
    try:
        prior = importlib.import_module("prior")
        dataset = prior.load_dataset(split.dataset)
    except Exception as e:  # prior clones with git and asserts; any failure is one line for the user
        detail = " ".join(str(e).split()) or type(e).__name__
        raise SemNavError(f"--houses {split.name}: prior could not load {split.dataset} ({detail})") from e
    try:
        return dataset[split.split]
    except (KeyError, TypeError, AttributeError):
        raise SemNavError(f"--houses {split.name}: prior's {split.dataset} has no split {split.split!r}") from None


def load_prior_houses(split: PriorSplit, assets: AssetTable, config: ProcTHORConfig = ProcTHORConfig()) -> list[House]:
    """Every house of a prior split that converts and validates, in split order.

    A house that does not (malformed or invalid) is skipped with a warning naming its index.

    Raises:
        PriorNotInstalled: no ``prior`` package.
        SemNavError: prior cannot load the dataset, or no house of the split loads.
    """
    items = _fetch_split(split)
    stem = f"{split.dataset}-{split.split}"
    houses: list[House] = []
    problems: list[str] = []
    for i, data in enumerate(items):
        label = f"{split.name}[{i}]"
        try:
            if isinstance(data, (str, bytes)):
                data = json.loads(data)
            houses.append(house_from_procthor(data, assets, f"{stem}#{i}", config, source=label))
        except (ProcTHORFormatError, HouseValidationError, json.JSONDecodeError) as e:
            problems.append(f"{label}: {e}")
            log.warning("%s: skipped: %s", label, e)
    if not houses:
        first = f"; first problem: {problems[0]}" if problems else ""
        raise SemNavError(f"--houses {split.name}: no house loaded ({len(problems)} problems){first}")
    return houses


__all__ = [
    "ASSET_DATABASE",
    "PRIOR_DATASETS",
    "PRIOR_PREFIX",
    "PriorNotInstalled",
    "PriorSplit",
    "default_asset_sizes",
    "is_prior",
    "load_prior_houses",
    "parse_prior",
    "require_prior",
]
