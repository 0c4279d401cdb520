"""ProcTHOR house files (``.jsonl.gz``, ``.jsonl``, ``.json``) as validated houses, with what was skipped and why."""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from semnav.bounded import json_lines, read_document
from semnav.datasets.procthor.assets import AssetTable, load_asset_sizes
from semnav.datasets.procthor.convert import GEOMETRY_ERRORS, FieldError, ProcTHORConfig, convert_house
from semnav.errors import HouseValidationError, ProcTHORFormatError
from semnav.limits import LimitsConfig
from semnav.sim.house import House

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class LoadResult:
    """What :func:`load_houses` read.

    Attributes:
        houses: the houses that loaded and validated, in file order.
        problems: readable messages ``"<file>:<line>: ..."`` for houses skipped (malformed or
            invalid) and for notes on loaded houses (objects dropped, fallbacks taken).
        skipped_unknown_assets: objects skipped because their assetId is not in the asset table.
        skipped_small: objects skipped as smaller than :attr:`ProcTHORConfig.min_object_size`.
        unknown_asset_ids: the distinct unknown assetIds, sorted.
        skipped_bad_objects: objects skipped as malformed or invalid (each also in ``problems``,
            with its source index and id, and logged as a warning).
    """

    houses: tuple[House, ...]
    problems: tuple[str, ...] = ()
    skipped_unknown_assets: int = 0
    skipped_small: int = 0
    unknown_asset_ids: tuple[str, ...] = ()
    skipped_bad_objects: int = 0




# ------------------------------------------------------------------------------------- loading
def _house_lines(path: Path, limits: LimitsConfig) -> Iterator[tuple[str, int | None, str]]:
    """(label for messages, line number or None, JSON text) per house in ``path``, within ``limits``: one
    line of a JSON-lines file at a time (``limits.line_mb``), a JSON file whole (``limits.document_mb``)."""
    if path.name.endswith((".jsonl", ".jsonl.gz")):
        for lineno, line in json_lines(path, limits):
            yield f"{path}:{lineno}", lineno, line
    else:
        yield str(path), None, read_document(path, limits).decode("utf-8")


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".jsonl.gz", ".json.gz", ".jsonl", ".json", ".gz"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


class _Loader:
    """The houses of one file as they are read, with what was skipped (scratch for :func:`load_houses`)."""

    def __init__(self, assets: AssetTable, config: ProcTHORConfig, strict: bool) -> None:
        self.assets = assets
        self.config = config
        self.strict = strict
        self.houses: list[House] = []
        self.problems: list[str] = []
        self.unknown: list[str] = []
        self.small = 0
        self.bad_objects = 0

    def fail(self, msg: str) -> None:
        """A house skipped: raise (``strict``) or warn and note it."""
        if self.strict:
            raise ProcTHORFormatError(msg)
        logger.warning("%s", msg)
        self.problems.append(msg)

    def take(self, label: str, hid: str, data: Any) -> None:
        """Convert and validate one parsed house; keep it, or :meth:`fail` with the reason."""
        try:
            house, counters = convert_house(data, self.assets, hid, self.config, label)
            house.validate()
        except FieldError as e:
            self.fail(f"{label}: {e}")
            return
        except HouseValidationError as e:
            self.fail(f"{label}: invalid after conversion: {e}")
            return
        except GEOMETRY_ERRORS as e:
            self.fail(f"{label}: cannot be converted ({type(e).__name__}: {e})")
            return
        self.houses.append(house)
        self.unknown.extend(counters.unknown)
        self.small += counters.small
        self.bad_objects += len(counters.bad_objects)
        for msg in counters.bad_objects:
            logger.warning("%s: %s", label, msg)
        self.problems.extend(f"{label}: {n}" for n in counters.bad_objects)
        self.problems.extend(f"{label}: {n}" for n in counters.notes)

    def result(self, p: Path) -> LoadResult:
        """The :class:`LoadResult` of file ``p`` (one warning for its unknown assetIds).

        Raises:
            ProcTHORFormatError: no house loaded.
        """
        unknown = self.unknown
        if unknown:
            distinct = sorted(set(unknown))
            logger.warning(
                "%s: skipped %d objects whose assetId is not in the asset table %s (%d distinct, e.g. %s)",
                p, len(unknown), self.assets.source or "(given)", len(distinct), ", ".join(distinct[:5]),
            )
        if not self.houses:
            detail = f"; first problem: {self.problems[0]}" if self.problems else ""
            raise ProcTHORFormatError(f"{p}: no house loaded ({len(self.problems)} problems){detail}")
        return LoadResult(
            houses=tuple(self.houses),
            problems=tuple(self.problems),
            skipped_unknown_assets=len(unknown),
            skipped_small=self.small,
            unknown_asset_ids=tuple(sorted(set(unknown))),
            skipped_bad_objects=self.bad_objects,
        )


def load_houses(
    path: str | os.PathLike[str],
    asset_sizes: AssetTable | str | os.PathLike[str],
    config: ProcTHORConfig = ProcTHORConfig(),
    strict: bool = False,
    limits: LimitsConfig = LimitsConfig(),
) -> LoadResult:
    """Load every ProcTHOR house in a file.

    Args:
        path: ``.jsonl.gz`` or ``.jsonl`` (one house per line), or ``.json`` / ``.json.gz`` holding
            one house (or a JSON list of houses).
        asset_sizes: an :class:`AssetTable` or the path of one (see :func:`load_asset_sizes`).
        config: conversion options.
        strict: raise on the first malformed or invalid house instead of skipping it.
        limits: the caps on reading the files (:mod:`semnav.bounded`); the asset table's too.

    Returns:
        A :class:`LoadResult`. House ids are ``"<file stem>#<line>"`` for JSON-lines files (the
        1-based line number), ``"<file stem>"`` for a single house and ``"<file stem>#<index>"``
        (0-based) for a JSON list.

    Raises:
        ProcTHORFormatError: the file cannot be read; no house loaded; or (``strict``) any house
            is malformed or invalid. Messages name the file, the line and the field.
        LimitExceeded: a line or the file is beyond ``limits`` (one line naming the limit).
    """
    p = Path(path)
    assets = asset_sizes if isinstance(asset_sizes, AssetTable) else load_asset_sizes(asset_sizes, limits)
    loader = _Loader(assets, config, strict)
    stem = _stem(p)
    try:
        for label, lineno, text in _house_lines(p, limits):
            try:
                data = json.loads(text)
            except json.JSONDecodeError as e:
                loader.fail(f"{label}: not valid JSON ({e.msg} at column {e.colno})")
                continue
            if lineno is None and isinstance(data, list):
                for k, item in enumerate(data):
                    loader.take(f"{label}[{k}]", f"{stem}#{k}", item)
            else:
                loader.take(label, stem if lineno is None else f"{stem}#{lineno}", data)
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise ProcTHORFormatError(f"{p}: cannot read ({e})") from e
    return loader.result(p)
