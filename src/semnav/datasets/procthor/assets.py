"""ProcTHOR asset sizes: the reduced table or ProcTHOR's own ``asset-database.json``."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from semnav.bounded import read_json
from semnav.datasets.procthor.categories import XYZ
from semnav.errors import ProcTHORFormatError
from semnav.limits import LimitsConfig


@dataclass(frozen=True)
class AssetInfo:
    """Size and type of one ProcTHOR asset.

    Attributes:
        object_type: ProcTHOR objectType (e.g. ``"Bed"``).
        bbox: (x, y, z) extents in metres in the asset's own Unity frame (y is the height).
    """

    object_type: str
    bbox: XYZ


@dataclass(frozen=True)
class AssetTable:
    """assetId -> :class:`AssetInfo` (read-only mapping), with the file it came from."""

    assets: Mapping[str, AssetInfo]
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "assets", MappingProxyType(dict(self.assets)))

    def __len__(self) -> int:
        return len(self.assets)

    def __contains__(self, asset_id: object) -> bool:
        return asset_id in self.assets

    def __getitem__(self, asset_id: str) -> AssetInfo:
        return self.assets[asset_id]


def _positive_xyz(values: Any) -> XYZ | None:
    """Three finite positive numbers as a tuple, or None if ``values`` is not that."""
    if not isinstance(values, (list, tuple)) or len(values) != 3:
        return None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return None
    xyz = (float(values[0]), float(values[1]), float(values[2]))
    if not all(math.isfinite(v) and v > 0 for v in xyz):
        return None
    return xyz


_ASSET_FORMATS = ("the reduced table {assetId: {objectType, bbox_xyz_m: [x, y, z]}} or procthor's "
                  "asset-database.json {objectType: [{assetId, boundingBox: {x, y, z}}, ...]}")


def load_asset_sizes(path: str | os.PathLike[str], limits: LimitsConfig = LimitsConfig()) -> AssetTable:
    """Read an asset-size table (read whole, within ``limits.document_mb``: :func:`semnav.bounded.read_json`).

    Two layouts are accepted (optionally gzipped):

    * the reduced table, ``{assetId: {"objectType": str, "bbox_xyz_m": [x, y, z]}}``
      (``shared/data/procthor/asset_sizes.json``);
    * ProcTHOR's own ``asset-database.json``, ``{objectType: [{"assetId": str,
      "boundingBox": {"x", "y", "z"}, ...}, ...]}``, as shipped in AI2's ``procthor`` package
      (``procthor/databases/``; found by :func:`semnav.datasets.procthor.prior.default_asset_sizes`).
      Its other keys (materials, scenes, split, states, ...) are ignored.

    The layout is told by the values: all lists (asset database) or all objects (reduced table).

    Extents are metres in the asset frame, y up.

    Raises:
        ProcTHORFormatError: the file cannot be read, is in neither layout, or an entry is malformed (names
            the entry and field).
        LimitExceeded: the file is beyond ``limits`` (one line naming the limit).
    """
    p = Path(path)
    try:
        data = read_json(p, limits)
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise ProcTHORFormatError(f"{p}: cannot read the asset table ({e})") from e
    except json.JSONDecodeError as e:
        raise ProcTHORFormatError(f"{p}: line {e.lineno}: not valid JSON ({e.msg})") from e
    if not isinstance(data, dict) or not data:
        raise ProcTHORFormatError(f"{p}: not an asset table: expected a non-empty JSON object, {_ASSET_FORMATS}")
    layout = list if isinstance(next(iter(data.values())), list) else dict
    odd = next((k for k, v in data.items() if not isinstance(v, layout)), None)
    if odd is not None:
        want = "a list" if layout is list else "an object"
        raise ProcTHORFormatError(f"{p}: not an asset table: {odd!r} holds a {type(data[odd]).__name__}, not {want} "
                                  f"(expected {_ASSET_FORMATS})")
    assets: dict[str, AssetInfo] = {}
    if layout is list:  # ProcTHOR asset-database.json
        for otype, entries in data.items():
            for i, entry in enumerate(entries):
                where = f"{p}: {otype}[{i}]"
                if not isinstance(entry, dict) or not isinstance(entry.get("assetId"), str):
                    raise ProcTHORFormatError(f"{where}.assetId: missing or not a string")
                bb = entry.get("boundingBox")
                xyz = _positive_xyz([bb.get(k) for k in "xyz"]) if isinstance(bb, dict) else None
                if xyz is None:
                    raise ProcTHORFormatError(f"{where}.boundingBox: needs positive numbers x, y, z, got {bb!r}")
                assets[entry["assetId"]] = AssetInfo(str(entry.get("objectType", otype)), xyz)
    else:
        for aid, entry in data.items():
            if not isinstance(entry, dict) or not isinstance(entry.get("objectType"), str):
                raise ProcTHORFormatError(f"{p}: {aid}.objectType: missing or not a string")
            xyz = _positive_xyz(entry.get("bbox_xyz_m"))
            if xyz is None:
                raise ProcTHORFormatError(
                    f"{p}: {aid}.bbox_xyz_m: needs three positive numbers [x, y, z], got {entry.get('bbox_xyz_m')!r}"
                )
            assets[aid] = AssetInfo(entry["objectType"], xyz)
    return AssetTable(assets, source=str(p))


