"""Configuration helpers: frozen dataclass configs built from plain mappings.

Every component defines its own frozen dataclass config beside it. This module turns nested
mappings (from YAML or ``--set key=value`` overrides) into those dataclasses. Every bad input is a
:class:`~semnav.errors.ConfigError` whose message names the dotted key:

* an unknown key names the nearest valid key;
* a value of the wrong type (``sim.width=abc``, a mapping where a number is expected);
* a non-finite number (``.nan``, ``.inf``, ``1e999``) anywhere, typed fields and free-form
  sections (``agent.*``) alike: no config holds NaN or infinity;
* a value a config's own ``__post_init__`` refuses (a range check): its ValueError is re-raised
  as a ConfigError prefixed with the key path (``sim.hfov_deg must be in (0, 180) degrees ...``).

:func:`to_dict` is what run configs are stored with: it strips credentials from every URL
(:func:`semnav.vlm.redact.redact_url`), so ``http://user:secret@host/v1`` never reaches a file.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import numbers
import os
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import yaml

from semnav._compat import type_hints
from semnav.errors import ConfigError
from semnav.vlm.redact import redact_url

T = TypeVar("T")

_UNIONS: tuple[Any, ...] = tuple(u for u in (typing.Union, getattr(types, "UnionType", None)) if u is not None)
"""The origins of a union: ``typing.Union`` (what :func:`~semnav._compat.type_hints` gives, on every
Python) and, on 3.10+, ``types.UnionType`` (an ``int | None`` object handed to :func:`_coerce` as such)."""


@dataclass(frozen=True)
class Choice:
    """A part chosen by name from a registry, with that part's own frozen config.

    Written ``{"name": NAME, <fields of NAME's config>...}`` in mappings and ``--set``
    (``agent.scorer.name=openai``, ``agent.scorer.model=gpt-4o``); see :func:`semnav.registry.choice_field`.

    Attributes:
        name: the registered name.
        config: the part's config (an instance of its class's ``config_cls``).
    """

    name: str
    config: Any


NOT_SETTINGS: dict[str, str] = {
    "sampler.success_distance": "the success distance is one setting, sim.success_distance (episodes are sampled "
                                "for the view points they are scored against)",
    "procedural.agent_radius": "generated houses are made for the robot's radius, sim.agent_radius",
    "semmap.agent_radius": "walls are placed for the robot's radius, sim.agent_radius",
}
"""Dotted keys that name no setting of their own, with what to set instead: values derived from another key."""


def suggest(key: str, valid: list[str]) -> str:
    """``"; did you mean 'x'?"`` for the nearest valid key, else the list of valid keys."""
    return _suggest(key, valid)


def _suggest(key: str, valid: list[str]) -> str:
    close = difflib.get_close_matches(key, valid, n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(sorted(valid))}"


def _finite(value: Any, where: str, what: str = "a number") -> float:
    """``value`` as a finite float, or a ConfigError naming ``where``."""
    if isinstance(value, bool):
        raise ConfigError(f"{where}: expected {what}, got {value!r}")
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"{where}: expected {what}, got {value!r}") from None
    if not math.isfinite(f):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return f


def _coerce_int(value: Any, where: str) -> int:
    if isinstance(value, bool):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            pass  # "1e3", "2.0": through float below
    f = _finite(value, where, "an integer")
    if f != int(f):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    return int(f)


def check_finite(value: Any, where: str) -> None:
    """Raise ConfigError if a float anywhere in ``value`` (nested mappings and lists) is NaN or infinite.

    Used for the free-form sections (``agent.*`` overrides, typed ``Any`` or ``dict``), so that
    a non-finite number is refused when the run config is read, not when an agent is built or
    the config is written as JSON.

    >>> check_finite({"planner": {"success_cost": 2.0}}, "agent")
    >>> check_finite({"planner": {"success_cost": float("nan")}}, "agent")
    Traceback (most recent call last):
    ...
    semnav.errors.ConfigError: agent.planner.success_cost: expected a finite number, got nan
    """
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if isinstance(value, Mapping):
        for k, v in value.items():
            check_finite(v, f"{where}.{k}" if where else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            check_finite(v, f"{where}[{i}]")


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        return from_mapping(tp, value, where)
    if origin in _UNIONS:
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        last: Exception | None = None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, where)
            except ConfigError as e:
                last = e
        raise last or ConfigError(f"{where}: cannot use {value!r}")
    if origin is typing.Literal:
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        try:
            ok = value in typing.get_args(tp)
        except (TypeError, ValueError):  # e.g. an array, whose truth value is ambiguous
            ok = False
        if not ok:
            raise ConfigError(f"{where}: {value!r} is not one of {typing.get_args(tp)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if origin in (dict, Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        check_finite(value, where)
        return value
    if origin is list or tp is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        check_finite(value, where)
        return value
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "yes", "no"):
            return value.lower() in ("true", "1", "yes")
        raise ConfigError(f"{where}: expected true/false, got {value!r}")
    if tp is int:
        return _coerce_int(value, where)
    if tp is float:
        return _finite(value, where)
    if tp is str:
        if value is None or isinstance(value, (Mapping, list, tuple, set, frozenset, bytes)):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return str(value)
    check_finite(value, where)  # Any and other free-form types
    return value


def _wrap_post_init(error: Exception, where: str, fields: Mapping[str, Any]) -> ConfigError:
    """A dataclass's own ValueError as a ConfigError naming the key path.

    ``"hfov_deg must be ..."`` raised by the config at ``sim`` becomes ``"sim.hfov_deg must be
    ..."``; a message that does not start with a field name becomes ``"sim: <message>"``.
    """
    msg = str(error) or type(error).__name__
    head = msg.split(" ", 1)[0].rstrip(":,")
    if where and head in fields:
        return ConfigError(f"{where}.{msg}")
    return ConfigError(f"{where}: {msg}")


def from_mapping(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``, rejecting unknown keys.

    Raises:
        ConfigError: an unknown key, a value of the wrong type, a non-finite number, or a value
            the dataclass's own checks refuse; the message names the dotted key (``where`` first).

    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class C:
    ...     a: int = 1
    >>> from_mapping(C, {"a": "3"})
    C(a=3)
    """
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise TypeError(f"{cls!r} is not a dataclass type")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or cls.__name__}: expected a mapping of settings, got {data!r}")
    hints = type_hints(cls)  # not typing.get_type_hints: on Python 3.9 it cannot evaluate "int | None"
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{where}.{key}" if where else str(key)
        if name in NOT_SETTINGS:
            raise ConfigError(f"{name} is not a setting: {NOT_SETTINGS[name]}")
        if key not in fields:
            raise ConfigError(f"unknown config key {name!r}{_suggest(str(key), list(fields))}")
        choose = fields[key].metadata.get("choose")
        if choose is not None:  # a part chosen by name (semnav.registry.choice_field)
            kwargs[key] = choose(value, name)
        else:
            kwargs[key] = _coerce(value, hints[key], name)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError, ArithmeticError) as e:  # the config's own checks (ConfigError included)
        raise _wrap_post_init(e, where or cls.__name__, fields) from e


def read_config_file(path: str | os.PathLike[str], what: str) -> Any:
    """The parsed contents of a settings file: JSON for a ``.json`` name, YAML otherwise (None when empty).

    Args:
        path: the file.
        what: what the file is, for messages (``"agents file"``, ``"price table"``).

    Raises:
        ConfigError: ``"<path>: cannot read the <what> (<reason>)"`` or ``"<path>: not valid JSON|YAML (<reason>)"``.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError(f"{p}: cannot read the {what} ({e.strerror or e})") from None
    as_json = p.suffix == ".json"
    try:
        return json.loads(text) if as_json else yaml.safe_load(text)
    except (ValueError, yaml.YAMLError) as e:
        raise ConfigError(f"{p}: not valid {'JSON' if as_json else 'YAML'} ({str(e).splitlines()[0]})") from None


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """Turn ``["sim.width=160", "agent.lsp.success_cost=2"]`` into a nested dict (values YAML-parsed)."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not key=value")
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        if not all(parts):
            raise ConfigError(f"override {item!r} has an empty key part")
        node = out
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise ConfigError(f"override {item!r} conflicts with an earlier value for {p!r}")
            node = nxt
        node[parts[-1]] = yaml.safe_load(raw) if raw.strip() else ""
    return out


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Deep-merge two nested mappings; ``over`` wins.

    A section that names a part (``{"name": ...}``, see :class:`Choice`) is replaced, not merged,
    when ``over`` names a different part: the old part's fields do not apply to the new one.

    >>> merge({"scorer": {"name": "sim", "noise_sigma": 0.1}}, {"scorer": {"name": "openai"}})
    {'scorer': {'name': 'openai'}}
    >>> merge({"scorer": {"name": "sim"}}, {"scorer": {"noise_sigma": 0.2}})
    {'scorer': {'name': 'sim', 'noise_sigma': 0.2}}
    """
    out = dict(base)
    for k, v in over.items():
        old = out.get(k)
        if isinstance(v, Mapping) and isinstance(old, Mapping):
            if "name" in v and "name" in old and v["name"] != old["name"]:
                out[k] = dict(v)
            else:
                out[k] = merge(old, v)
        else:
            out[k] = v
    return out


def to_dict(cfg: Any, *, redact: bool = True) -> Any:
    """A config as plain nested dicts/lists (for writing resolved configs).

    Dataclasses, :class:`Choice` values and mappings become dicts, tuples become lists.

    Args:
        cfg: a dataclass config, a mapping (e.g. ``RunConfig.agent``) or a plain value.
        redact: strip the credentials from every string holding a URL
            (:func:`semnav.vlm.redact.redact_url`: ``http://user:secret@host/v1`` ->
            ``http://host/v1``), as anything written to disk or shown must. Pass False only to
            hand the config on to code that needs the credentials.

    >>> to_dict({"scorer": {"name": "openai", "base_url": "http://user:secret@host:8000/v1"}})
    {'scorer': {'name': 'openai', 'base_url': 'http://host:8000/v1'}}
    """
    if isinstance(cfg, Choice):
        return {"name": cfg.name, **to_dict(cfg.config, redact=redact)}
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name), redact=redact) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, Mapping):
        return {k: to_dict(v, redact=redact) for k, v in cfg.items()}
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v, redact=redact) for v in cfg]
    if redact and isinstance(cfg, str):
        return redact_url(cfg)
    return cfg

