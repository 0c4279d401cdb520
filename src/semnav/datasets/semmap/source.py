"""The floors of a SemExp info file as a house source, with the identity a run folder keeps."""

from __future__ import annotations

import dataclasses
import hashlib
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semnav.datasets.semmap.build import FloorBuild, SemMapConfig, build_floor
from semnav.datasets.semmap.maps import CONTENT_DIR, SEMMAP_SUFFIX, FloorMap, load_info
from semnav.errors import ConfigError, SemMapFormatError, SemNavError
from semnav.limits import LimitsConfig
from semnav.sim.house import House

log = logging.getLogger(__name__)

# -------------------------------------------------------------------------------------------- source
class SemMapHouses:
    """The floors of a SemExp info file as a :class:`~semnav.sim.houses.HouseSource` (ids ``"<scene>#<floor>"``).

    The file is read on first use and each floor built on first :meth:`get` (then cached). Pickling (to
    the evaluation's worker processes) keeps the houses built so far and drops the maps, which a worker
    reads again only if it needs a floor not built yet.

    Args:
        info_path: the ``<split>_info.pbz2`` file.
        config: conversion settings.
        scenes: only these scenes (all if None).
        limits: the caps on reading the file (:func:`~semnav.datasets.semmap.maps.load_info`).
    """

    def __init__(self, info_path: str | Path, config: SemMapConfig = SemMapConfig(),
                 scenes: Sequence[str] | None = None, limits: LimitsConfig = LimitsConfig()) -> None:
        self.path = Path(info_path)
        self.config = config
        self.scenes = tuple(scenes) if scenes else None
        self.limits = limits
        self._maps: dict[str, FloorMap] | None = None
        self._builds: dict[str, FloorBuild] = {}
        self._houses: dict[str, House] = {}

    def maps(self) -> dict[str, FloorMap]:
        """House id -> :class:`FloorMap` (the file is read once)."""
        if self._maps is None:
            self._maps = load_info(self.path, self.scenes, self.limits)
        return self._maps

    def house_ids(self) -> list[str]:
        """Every floor's house id, scenes by name, floors by id."""
        return list(self.maps())

    def floor_map(self, house_id: str) -> FloorMap:
        """The map of one floor (raises KeyError if unknown)."""
        maps = self.maps()
        if house_id not in maps:
            raise KeyError(f"{house_id!r} is not a floor of {self.path} (it has {', '.join(list(maps)[:6])}"
                           f"{', ...' if len(maps) > 6 else ''})")
        return maps[house_id]

    def build(self, house_id: str) -> FloorBuild:
        """The :class:`FloorBuild` of one floor (cached until pickled)."""
        if house_id not in self._builds:
            b = build_floor(self.floor_map(house_id), self.config)
            log.debug("built %s in %.2f s: %d walls, %d objects", house_id, b.build_s, len(b.house.walls),
                      len(b.house.objects))
            self._builds[house_id] = b
            self._houses[house_id] = b.house
        return self._builds[house_id]

    def get(self, house_id: str) -> House:
        """The house of a floor (raises KeyError if unknown)."""
        if house_id not in self._houses:
            self.build(house_id)
        return self._houses[house_id]

    def sample_ids(self, count: int, seed: int) -> list[str]:
        """``count`` floor ids cycling through a seeded permutation of all floors."""
        ids = self.house_ids()
        rng = np.random.default_rng(seed)
        order = [ids[i] for i in rng.permutation(len(ids))]
        return [order[i % len(order)] for i in range(count)]

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_maps"] = None
        state["_builds"] = {}
        return state




# ------------------------------------------------------------------------------------ paths, identity
def resolve_semmap_path(path: str | Path) -> tuple[Path, Path]:
    """The info file and the episode folder named by ``--semmap PATH``.

    ``PATH`` is a split's ``<split>_info.pbz2`` (its episodes are in ``content/`` beside it) or the split's
    folder holding exactly one ``*_info.pbz2`` and ``content/`` (SemExp's ``.../objectnav/gibson/v1.1/val/``).

    Raises:
        SemMapFormatError: no such file or folder, a folder without (or with several) info files.
    """
    p = Path(path)
    if p.is_file():
        return p, p.parent / CONTENT_DIR
    if p.is_dir():
        found = sorted(p.glob(f"*{SEMMAP_SUFFIX}"))
        if not found:
            raise SemMapFormatError(f"--semmap {path}: the folder holds no *{SEMMAP_SUFFIX} (give the split's "
                                    "<split>_info.pbz2 or its folder)")
        if len(found) > 1:
            raise SemMapFormatError(f"--semmap {path}: the folder holds {len(found)} splits "
                                    f"({', '.join(f.name for f in found)}): give the file")
        return found[0], p / CONTENT_DIR
    raise SemMapFormatError(f"--semmap {path}: no such file or folder (give a split's <split>_info.pbz2 or its folder)")


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def semmap_source(path: str | Path, config: SemMapConfig = SemMapConfig(), scenes: Sequence[str] | None = None,
                  limits: LimitsConfig = LimitsConfig()) -> tuple[SemMapHouses, dict[str, Any], Path]:
    """The houses of ``--semmap PATH``, their identity (what a run folder keeps) and the episode folder.

    The identity ``{"semmap": info file, "semmap_episodes": folder, "semmap_sha256": ..., "semmap_config":
    {...}, "semmap_scenes": [...] | None}`` (absolute paths) lets :func:`source_from_identity` rebuild the
    same houses and a resume refuse a changed file.

    Raises:
        SemMapFormatError: see :func:`resolve_semmap_path` and :func:`load_info`.
        LimitExceeded: the file is beyond ``limits``.
    """
    info, content = resolve_semmap_path(path)
    houses = SemMapHouses(info, config, scenes, limits)
    houses.maps()  # a malformed file is refused here, before anything is written
    ident = {"semmap": str(info.resolve()), "semmap_episodes": str(content.resolve()), "semmap_sha256": file_sha256(info),
             "semmap_config": dataclasses.asdict(config), "semmap_scenes": list(scenes) if scenes else None}
    return houses, ident, content


def source_from_identity(ident: Mapping[str, Any], limits: LimitsConfig = LimitsConfig()) -> SemMapHouses:
    """Rebuild the houses of a run from the identity :func:`semmap_source` gave (``semnav report --topdown``).

    Raises:
        SemNavError: the info file is gone or its settings cannot be read.
    """
    info = Path(str(ident["semmap"]))
    if not info.is_file():
        raise SemNavError(f"this run's semantic-map file {info} is gone: its houses cannot be rebuilt")
    raw = ident.get("semmap_config") or {}
    names = {f.name for f in dataclasses.fields(SemMapConfig)}
    try:
        config = SemMapConfig(**{k: v for k, v in dict(raw).items() if k in names})
    except (TypeError, ConfigError) as e:
        raise SemNavError(f"this run's semantic-map settings cannot be read ({e})") from None
    sha = ident.get("semmap_sha256")
    if sha and file_sha256(info) != sha:
        log.warning("%s changed since the run (sha256 differs): its houses may differ from the run's", info)
    scenes = ident.get("semmap_scenes")
    return SemMapHouses(info, config, list(scenes) if scenes else None, limits)

