"""The root of a run's settings, :class:`RunConfig`: the tree every ``--set KEY=VALUE`` key lives in.

It sits in ``semnav.eval`` because its sections come from both stacks below (the world's simulator,
sampler and house generator, and the agents'), which :mod:`semnav.config` (the mapping -> dataclass
helpers every layer uses) may not import.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from semnav.config import NOT_SETTINGS, from_mapping
from semnav.datasets.procthor.convert import ProcTHORConfig
from semnav.datasets.semmap.build import SemMapConfig
from semnav.datatypes import Embodiment
from semnav.errors import ConfigError
from semnav.limits import LimitsConfig
from semnav.sim.env import SimConfig
from semnav.sim.episodes import SamplerConfig
from semnav.sim.procedural.config import ProceduralConfig


@dataclass(frozen=True)
class RunConfig:
    """The root of a run's settings: everything ``--set KEY=VALUE`` can change, plus the run's agents.

    Sections (each key of a section is a ``--set`` key under its name):

    * ``sim``: :class:`~semnav.sim.env.SimConfig`, the simulator and the robot. Its ``agent_radius`` and
      ``success_distance`` are the only copies of those numbers: the occupancy grid, generated houses, view
      points, episode sampling, scoring and the agent's :class:`~semnav.datatypes.Embodiment` all take them
      from here (see :data:`semnav.config.NOT_SETTINGS` for the keys refused because they are derived).
    * ``sampler``: :class:`~semnav.sim.episodes.SamplerConfig`, how episodes are drawn.
    * ``procedural``: :class:`~semnav.sim.procedural.config.ProceduralConfig`, the generator of
      ``--houses procedural``; its ``agent_radius`` is always ``sim.agent_radius``.
    * ``procthor``: :class:`~semnav.datasets.procthor.convert.ProcTHORConfig`, how ProcTHOR houses
      (``--houses PATH`` or ``prior:...``) are converted.
    * ``semmap``: :class:`~semnav.datasets.semmap.build.SemMapConfig`, how ``--semmap`` maps become houses;
      its ``agent_radius`` is always ``sim.agent_radius``.
    * ``limits``: :class:`~semnav.limits.LimitsConfig`, how much an input file may hold (decompressed) and
      how big a run may be; they change no result, so a resume may change them (see
      :data:`semnav.eval.evaluate.UNCOMPARED`).
    * ``agent``: overrides of the agents' own configs (e.g. ``agent.planner.name=greedy``,
      ``agent.planner.success_cost=2``, ``agent.detector.false_positive_rate=0.1``), applied to every
      agent that has the key and checked against its config class when it is built (unknown keys are
      an error naming the nearest).
    * ``agents``: each label's variant and own overrides (``--agent VARIANT@LABEL:KEY=VALUE`` or
      ``--agents FILE``; see :mod:`semnav.eval.agents`); not a ``--set`` section.
    """

    sim: SimConfig = dataclasses.field(default_factory=SimConfig)
    sampler: SamplerConfig = dataclasses.field(default_factory=SamplerConfig)
    procedural: ProceduralConfig = dataclasses.field(default_factory=ProceduralConfig)
    procthor: ProcTHORConfig = dataclasses.field(default_factory=ProcTHORConfig)
    semmap: SemMapConfig = dataclasses.field(default_factory=SemMapConfig)
    limits: LimitsConfig = dataclasses.field(default_factory=LimitsConfig)
    agent: dict[str, Any] = dataclasses.field(default_factory=dict)
    agents: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.procedural.agent_radius != self.sim.agent_radius:  # derived: the robot's radius, one owner
            object.__setattr__(self, "procedural", dataclasses.replace(self.procedural, agent_radius=self.sim.agent_radius))
        if self.semmap.agent_radius != self.sim.agent_radius:
            object.__setattr__(self, "semmap", dataclasses.replace(self.semmap, agent_radius=self.sim.agent_radius))

    @classmethod
    def from_overrides(cls, overrides: Mapping[str, Any]) -> RunConfig:
        """The run config of nested ``--set`` overrides (:func:`semnav.config.parse_overrides`).

        Raises:
            ConfigError: an unknown or derived key, a bad value, or an ``agents.*`` key (agents are
                given with ``--agent`` or ``--agents FILE``).
        """
        if "agents" in overrides:
            raise ConfigError("--set agents.* is not a setting: give agents with --agent or --agents FILE")
        return from_mapping(cls, overrides)

    @property
    def embodiment(self) -> Embodiment:
        """The robot of the run's simulator (what its agents are built with)."""
        return self.sim.embodiment


__all__ = ["NOT_SETTINGS", "RunConfig"]
