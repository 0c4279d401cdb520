"""House sources named on the command line (``procedural`` or a ProcTHOR file), with their identity.

The identity (a small JSON-able dict) is what a run folder remembers of where its houses came
from, so that a resume can refuse different houses and ``semnav report`` can rebuild them.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semnav.datasets.procthor.convert import ProcTHORConfig
from semnav.errors import SemNavError
from semnav.limits import LimitsConfig
from semnav.sim.houses import HouseSource

if TYPE_CHECKING:
    from semnav.sim.procedural import ProceduralConfig

log = logging.getLogger(__name__)


def _asset_sizes_path(houses: str, asset_sizes: str | None) -> Path:
    """``--asset-sizes``, else the asset database of an installed ``procthor`` package (semnav[procthor])."""
    from semnav.datasets.procthor.prior import default_asset_sizes

    if asset_sizes is None:
        found = default_asset_sizes()
        if found is None:
            raise SemNavError(f"--houses {houses} needs ProcTHOR asset sizes: pip install \"semnav[procthor]\" "
                              "(AI2's procthor package ships them) or give --asset-sizes PATH")
        return found.resolve()
    if not Path(asset_sizes).exists():
        raise SemNavError(f"--asset-sizes {asset_sizes!r}: no such file")
    return Path(asset_sizes).resolve()


def house_source(houses: str, asset_sizes: str | None = None, procedural: ProceduralConfig | None = None,
                 procthor: ProcTHORConfig | None = None,
                 limits: LimitsConfig = LimitsConfig()) -> tuple[HouseSource, dict[str, Any]]:
    """Build the house source named by ``--houses`` (and ``--asset-sizes``).

    Args:
        houses: ``"procedural"``; the path of a ProcTHOR ``.jsonl.gz`` / ``.jsonl`` / ``.json`` file, or a
            folder: every ``*.jsonl.gz`` and ``*.jsonl`` file in it, in name order; or
            ``"prior:procthor-10k/val"`` (``train``, ``test``): that split of ProcTHOR-10k, through AI2's
            ``prior`` package (:mod:`semnav.datasets.procthor.prior`).
        asset_sizes: ProcTHOR asset-sizes JSON, the reduced table or procthor's ``asset-database.json``.
            With ProcTHOR houses and no value, the asset database of an installed ``procthor`` package
            (``pip install "semnav[procthor]"``).
        procedural: the generator's settings for ``"procedural"`` (a run's ``RunConfig.procedural``, made
            for its ``sim.agent_radius``); default settings when None.
        procthor: the conversion settings of ProcTHOR houses (a run's ``RunConfig.procthor``); default when None.
        limits: the caps on reading the house and asset files (a run's ``RunConfig.limits``).

    Returns:
        The source and its identity ``{"houses": ..., "asset_sizes": ...}`` (absolute paths; the asset
        sizes file actually used, so that a resume or ``semnav report`` rebuilds the same houses).

    Raises:
        SemNavError: a missing file, no asset sizes, no ``prior`` package, or no loadable house; a file
            beyond ``limits`` (:class:`~semnav.errors.LimitExceeded`).
    """
    from semnav.datasets.procthor.prior import is_prior, load_prior_houses, parse_prior, require_prior
    from semnav.sim.houses import HouseList, ProceduralHouses

    if houses == "procedural":
        return ProceduralHouses(procedural), {"houses": "procedural", "asset_sizes": None}
    if is_prior(houses):
        split = parse_prior(houses)
        require_prior(houses)
        sizes = _asset_sizes_path(houses, asset_sizes)
        from semnav.datasets.procthor.assets import load_asset_sizes

        loaded = load_prior_houses(split, load_asset_sizes(sizes, limits), procthor or ProcTHORConfig())
        return HouseList(loaded), {"houses": split.name, "asset_sizes": str(sizes)}
    path = Path(houses)
    if not path.exists():
        raise SemNavError(f"--houses {houses!r}: no such file (use 'procedural', a ProcTHOR .jsonl.gz/.json "
                          "or prior:procthor-10k/SPLIT)")
    sizes = _asset_sizes_path("PATH", asset_sizes)
    from semnav.datasets.procthor.load import load_houses

    files = sorted([*path.glob("*.jsonl.gz"), *path.glob("*.jsonl")]) if path.is_dir() else [path]
    if not files:
        raise SemNavError(f"--houses {houses!r}: the folder holds no .jsonl.gz / .jsonl house file")
    from semnav.datasets.procthor.assets import load_asset_sizes

    assets = load_asset_sizes(sizes, limits)  # once for every file
    loaded = []
    for f in files:
        result = load_houses(f, assets, procthor or ProcTHORConfig(), limits=limits)
        for p in result.problems:
            log.warning("%s", p)
        loaded += list(result.houses)
    if not loaded:
        raise SemNavError(f"no house could be loaded from {houses}")
    ident = {"houses": str(path.resolve()), "asset_sizes": str(sizes)}
    return HouseList(loaded), ident


def house_source_from_identity(ident: dict[str, Any], procedural: ProceduralConfig | None = None,
                               procthor: ProcTHORConfig | None = None,
                               limits: LimitsConfig = LimitsConfig()) -> HouseSource:
    """Rebuild a source from the identity :func:`house_source` returned (with the run's ``procedural``,
    ``procthor`` and ``limits`` settings, as :func:`house_source` takes them).

    A ``semnav eval --env habitat`` run (``{"env": "habitat", "habitat_config": ...}``) on a dataset of
    ``semnav export-habitat-dataset`` is rebuilt from the scene files beside its config; a ``--semmap``
    run (``{"semmap": ...}``) from its semantic-map file (:func:`semnav.datasets.semmap.source.source_from_identity`).

    Raises:
        SemNavError: a habitat run on scenes that are not ours (HM3D, MP3D: semnav cannot draw them).
    """
    if ident.get("semmap"):
        from semnav.datasets.semmap.source import source_from_identity

        return source_from_identity(ident, limits)
    if ident.get("env") == "habitat":
        from semnav.datasets.habitat.objectnav import SCENE_SUFFIX, SCENES_DIR, SceneFile

        scenes = sorted((Path(str(ident.get("habitat_config", ""))).parent / SCENES_DIR).glob(f"*{SCENE_SUFFIX}"))
        if not scenes:
            raise SemNavError("this habitat run's scenes are not semnav houses (no scenes/*.semnav.json beside "
                              f"{ident.get('habitat_config')}): semnav draws top-down pictures of its own houses only")
        scene = SceneFile.read(scenes[0])
        return house_source(scene.houses, scene.asset_sizes, procedural, procthor, limits)[0]
    return house_source(str(ident.get("houses", "procedural")), ident.get("asset_sizes"), procedural, procthor,
                        limits)[0]


__all__ = ["house_source", "house_source_from_identity"]
