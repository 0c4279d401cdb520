"""Configuration helpers: frozen dataclass configs built from plain mappings.

Every component defines its own frozen dataclass config beside it. This module turns nested
mappings (from YAML or ``--set key=value`` overrides) into those dataclasses; an unknown key is a
:class:`~semnav.errors.ConfigError` naming the nearest valid key.
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import yaml

from semnav.errors import ConfigError

T = TypeVar("T")


@dataclass(frozen=True)
class Choice:
    """A part chosen by name from a registry, with that part's own frozen config.

    Written ``{"name": NAME, <fields of NAME's config>...}`` in mappings and ``--set``
    (``agent.scorer.name=openai``, ``agent.scorer.model=gpt-4o``); see :func:`choice_field`.

    Attributes:
        name: the registered name.
        config: the part's config (an instance of its class's ``config_cls``).
    """

    name: str
    config: Any


def choice_field(table: str, what: str, default: str) -> Any:
    """A dataclass field holding a :class:`Choice` from the registry ``table``.

    Args:
        table: ``"module:ATTR"`` of a name -> ``"module:Class"`` registry whose classes have a
            ``config_cls`` frozen dataclass.
        what: the kind of part, for messages (``"scorer"``).
        default: the default name (built with its config's defaults).
    """
    return dataclasses.field(default_factory=lambda: build_choice(table, what, {"name": default}, what),
                             metadata={"choice": (table, what, default)})


def choice_config_class(table: str, what: str, name: str) -> type:
    """The ``config_cls`` of ``name`` in the registry ``table`` (imports that part's module only)."""
    from semnav.registry import load_attr, lookup

    cls = lookup(load_attr(table), name, what)
    cfg_cls = getattr(cls, "config_cls", None)
    if cfg_cls is None:
        raise TypeError(f"{what} {name!r} ({cls.__name__}) has no config_cls")
    return cast(type, cfg_cls)


def build_choice(table: str, what: str, value: Any, where: str, default: str | None = None) -> Choice:
    """A :class:`Choice` from a mapping ``{"name": ..., **fields}`` (or a bare name string).

    Raises:
        ConfigError: unknown name (naming the nearest), unknown field or bad value.
    """
    if isinstance(value, Choice):
        return value
    if isinstance(value, str):
        value = {"name": value}
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected a name or a mapping with 'name', got {value!r}")
    data = dict(value)
    name = data.pop("name", default)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}: needs a 'name' (a registered {what})")
    cfg_cls = choice_config_class(table, what, name)
    return Choice(name, from_mapping(cfg_cls, data, where))


def suggest(key: str, valid: list[str]) -> str:
    """``"; did you mean 'x'?"`` for the nearest valid key, else the list of valid keys."""
    return _suggest(key, valid)


def _suggest(key: str, valid: list[str]) -> str:
    close = difflib.get_close_matches(key, valid, n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(sorted(valid))}"


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        return from_mapping(tp, value, where)
    if origin in (typing.Union, types.UnionType):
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
        if value not in typing.get_args(tp):
            raise ConfigError(f"{where}: {value!r} is not one of {typing.get_args(tp)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], where) for v in value)
        if len(args) != len(value):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(v, a, where) for v, a in zip(value, args, strict=True))
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "yes", "no"):
            return value.lower() in ("true", "1", "yes")
        raise ConfigError(f"{where}: expected true/false, got {value!r}")
    if tp is int:
        if isinstance(value, bool):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        try:
            f = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: expected an integer, got {value!r}") from None
        if f != int(f):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return int(f)
    if tp is float:
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: expected a number, got {value!r}") from None
    if tp is str:
        return str(value)
    return value


def from_mapping(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``, rejecting unknown keys.

    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class C:
    ...     a: int = 1
    >>> from_mapping(C, {"a": "3"})
    C(a=3)
    """
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise TypeError(f"{cls!r} is not a dataclass type")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{where}.{key}" if where else str(key)
        if key not in fields:
            raise ConfigError(f"unknown config key {name!r}{_suggest(str(key), list(fields))}")
        spec = fields[key].metadata.get("choice")
        if spec is not None:
            kwargs[key] = build_choice(spec[0], spec[1], value, name, spec[2])
        else:
            kwargs[key] = _coerce(value, hints[key], name)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{where or cls.__name__}: {e}") from e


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


def to_dict(cfg: Any) -> Any:
    """A dataclass config as plain nested dicts/lists (for writing resolved configs)."""
    if isinstance(cfg, Choice):
        return {"name": cfg.name, **to_dict(cfg.config)}
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v) for v in cfg]
    return cfg
