"""Where houses come from: a seeded procedural stream or a list loaded from files.

Episodes name their house by id; a :class:`HouseSource` turns the id back into a :class:`House`.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from semnav.errors import ConfigError
from semnav.sim.house import House

if TYPE_CHECKING:
    from semnav.sim.procedural import ProceduralConfig


@runtime_checkable
class HouseSource(Protocol):
    """Resolves house ids and proposes houses for sampling."""

    def get(self, house_id: str) -> House:
        """The house with this id (raises KeyError if unknown)."""
        ...

    def sample_ids(self, count: int, seed: int) -> list[str]:
        """``count`` house ids for episode sampling, deterministic in ``seed``."""
        ...


class ProceduralHouses:
    """Procedural houses: id ``proc-<seed>`` regenerates the same house anywhere.

    Args:
        config: a :class:`~semnav.sim.procedural.ProceduralConfig` (default if None).
        cache_size: how many generated houses to keep in memory.
    """

    def __init__(self, config: ProceduralConfig | None = None, cache_size: int = 8) -> None:
        from semnav.sim.procedural import ProceduralConfig

        self.config: ProceduralConfig = config if config is not None else ProceduralConfig()
        self._cache: OrderedDict[str, House] = OrderedDict()
        self._cache_size = cache_size

    @classmethod
    def for_agent(cls, agent_radius: float, config: ProceduralConfig | None = None) -> ProceduralHouses:
        """Houses generated for a robot of ``agent_radius`` metres (``sim.agent_radius``): its radius is the
        generator's (door widths, the navigability check), whatever ``config`` (default settings) says."""
        from dataclasses import replace

        from semnav.sim.procedural import ProceduralConfig

        return cls(replace(config if config is not None else ProceduralConfig(), agent_radius=agent_radius))

    def get(self, house_id: str) -> House:
        from semnav.sim.procedural import generate_house

        if house_id in self._cache:
            self._cache.move_to_end(house_id)
            return self._cache[house_id]
        if not house_id.startswith("proc-"):
            raise KeyError(f"{house_id!r} is not a procedural house id (expected 'proc-<seed>')")
        try:
            seed = int(house_id[len("proc-") :])
        except ValueError:
            raise KeyError(f"{house_id!r} is not a procedural house id (expected 'proc-<seed>')") from None
        house = generate_house(seed, self.config)
        self._cache[house_id] = house
        while len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return house

    def sample_ids(self, count: int, seed: int) -> list[str]:
        # House seeds are a deterministic function of the episode seed; disjoint per seed.
        return [f"proc-{seed * 100_003 + i}" for i in range(count)]


class HouseList:
    """A fixed list of houses (e.g. loaded from ProcTHOR files); sampling cycles through them."""

    def __init__(self, houses: Sequence[House]) -> None:
        if not houses:
            raise ConfigError("HouseList needs at least one house")
        self._houses = {h.id: h for h in houses}
        if len(self._houses) != len(houses):
            raise ConfigError("HouseList: duplicate house ids")
        self._order = [h.id for h in houses]

    def get(self, house_id: str) -> House:
        return self._houses[house_id]

    def sample_ids(self, count: int, seed: int) -> list[str]:
        import numpy as np

        rng = np.random.default_rng(seed)
        order = [self._order[i] for i in rng.permutation(len(self._order))]
        return [order[i % len(order)] for i in range(count)]

    def __len__(self) -> int:
        return len(self._order)
