"""What a run's scorer calls cost: a price table the user sets, applied to the recorded usage.

A price table maps a model name (the scorer's ``model``, e.g. ``"gpt-4o"``; records keep it as
``extra["vlm_model"]``) to its prices, in any one currency; the entry ``"*"`` prices every model the
table does not name (and scorers that have no model, such as the simulator stand-in)::

    {"currency": "USD",
     "gpt-4o": {"prompt_per_mtok": 2.5, "completion_per_mtok": 10.0},
     "*": {"per_call": 0.002}}

``prompt_per_mtok`` / ``completion_per_mtok`` are per million tokens the endpoint reported;
``per_call`` is per call not answered from the cache (endpoints billed per request, or an estimate
for a stand-in that reports no tokens). With no table (the default) the summary shows tokens only.

``semnav eval --prices FILE`` (JSON or YAML) keeps the table in the run folder as ``prices.json``;
``semnav report DIR --prices FILE`` replaces it and rebuilds the summary.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from semnav.config import from_mapping, read_config_file
from semnav.errors import ConfigError

PRICES_JSON = "prices.json"
"""The run folder's price table."""
ANY_MODEL = "*"
"""The price-table entry for models it does not name."""


@dataclass(frozen=True)
class Price:
    """The prices of one model, in the table's currency.

    Attributes:
        prompt_per_mtok: per million prompt tokens.
        completion_per_mtok: per million completion tokens.
        per_call: per call not answered from the cache.
    """

    prompt_per_mtok: float = 0.0
    completion_per_mtok: float = 0.0
    per_call: float = 0.0

    def __post_init__(self) -> None:
        for name, v in (("prompt_per_mtok", self.prompt_per_mtok), ("completion_per_mtok", self.completion_per_mtok),
                        ("per_call", self.per_call)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be a number >= 0, got {v}")

    def cost(self, usage: Mapping[str, Any]) -> float:
        """The cost of usage counters (:meth:`semnav.vlm.usage.VLMUsage.as_dict` keys)."""
        def n(key: str) -> int:
            return int(usage.get(key, 0) or 0)

        return (n("prompt_tokens") * self.prompt_per_mtok + n("completion_tokens") * self.completion_per_mtok) / 1e6 \
            + max(n("calls") - n("cache_hits"), 0) * self.per_call


@dataclass(frozen=True)
class PriceTable:
    """Model name -> :class:`Price`, and the currency they are in."""

    prices: Mapping[str, Price]
    currency: str = "USD"

    def price_of(self, model: str | None) -> Price | None:
        """The model's price, else the ``"*"`` entry, else None (no estimate)."""
        if model is not None and model in self.prices:
            return self.prices[model]
        return self.prices.get(ANY_MODEL)

    def as_dict(self) -> dict[str, Any]:
        """The table as written to ``prices.json`` (and read back by :meth:`from_mapping`)."""
        out: dict[str, Any] = {"currency": self.currency}
        for model, p in self.prices.items():
            out[model] = {"prompt_per_mtok": p.prompt_per_mtok, "completion_per_mtok": p.completion_per_mtok,
                          "per_call": p.per_call}
        return out

    @staticmethod
    def from_mapping(data: Mapping[str, Any], where: str = "prices") -> PriceTable:
        """Parse a table (module docstring); unknown keys and negative prices raise ConfigError."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where}: a price table is a mapping of model name -> prices, got {type(data).__name__}")
        currency = data.get("currency", "USD")
        if not isinstance(currency, str) or not currency:
            raise ConfigError(f"{where}.currency must be a non-empty string, got {currency!r}")
        prices: dict[str, Price] = {}
        for m, p in data.items():
            if m == "currency":
                continue
            if not isinstance(p, Mapping):
                raise ConfigError(f"{where}.{m}: expected a mapping with prompt_per_mtok, completion_per_mtok "
                                  f"and/or per_call, got {p!r}")
            prices[str(m)] = from_mapping(Price, p, f"{where}.{m}")
        if not prices:
            raise ConfigError(f"{where}: no model is priced (give e.g. {{\"gpt-4o\": {{\"prompt_per_mtok\": 2.5}}}})")
        return PriceTable(prices, currency)


def load_prices(path: str | Path) -> PriceTable:
    """Read a price table from a JSON or YAML file.

    Raises:
        ConfigError: no such file, unreadable, or not a valid table.
    """
    data = read_config_file(path, "price table")
    return PriceTable.from_mapping(data if data is not None else {}, f"--prices {path}")


def run_prices(run_dir: Path) -> PriceTable | None:
    """The price table kept in a run folder, or None."""
    path = Path(run_dir) / PRICES_JSON
    if not path.is_file():
        return None
    return PriceTable.from_mapping(json.loads(path.read_text(encoding="utf-8")), str(path))
