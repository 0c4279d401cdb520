"""Shared pieces of the evaluation integration tests (import as ``tests.integration.eval_helpers``)."""

from __future__ import annotations

import functools
import json
from dataclasses import replace
from pathlib import Path

import pytest
from tests.integration.eval_agents import factory

from semnav.eval.evaluate import EvalPlan
from semnav.eval.run_config import RunConfig
from semnav.eval.runner import TIMING_KEYS
from semnav.sim.env import SimConfig
from semnav.sim.episodes import EpisodeSpec, sample_episodes
from semnav.sim.houses import ProceduralHouses

SMALL = RunConfig(sim=replace(SimConfig(), width=64, height=48))
"""A 64 x 48 render: fast, and enough for the oracle and the map of the test agents."""


def plan(out: Path, eps, agents=("oracle",), cfg=SMALL, **kw) -> EvalPlan:
    """A plan on procedural houses with the test agents' factory, no progress bar."""
    return EvalPlan(agents=tuple(agents), episodes=tuple(eps), out_dir=out, run_config=cfg, houses=ProceduralHouses(),
                    source={"houses": "procedural", "asset_sizes": None}, seed=0, progress=False,
                    agent_factory=factory, **kw)


def lines(out: Path) -> list[dict]:
    """Every line of ``out/episodes.jsonl`` as a dict, in file order."""
    return [json.loads(s) for s in (out / "episodes.jsonl").read_text().splitlines()]


def without_timing(rows: list[dict]) -> list[dict]:
    """Records sorted by (agent, episode) with the timing entries of ``extra`` removed."""
    out = []
    for d in sorted(rows, key=lambda d: (d["agent"], d["episode_id"])):
        out.append(dict(d, extra={k: v for k, v in (d.get("extra") or {}).items() if k not in TIMING_KEYS}))
    return out


@functools.cache  # a skip raises, so only a found EGL and its episodes are kept
def six_episodes() -> tuple[EpisodeSpec, ...]:
    """Six seeded episodes (ids ``s0-00000`` ... ``s0-00005``); skips the test without headless GL.

    Sampled once per process (about 1 s; many tests ask): the episodes are frozen values.
    """
    pytest.importorskip("moderngl")
    from semnav.sim.render import create_egl_context

    try:
        create_egl_context().release()
    except Exception as e:  # noqa: BLE001 - any failure means no headless GL here
        pytest.skip(f"no EGL: {e}")
    return tuple(sample_episodes(ProceduralHouses(), 6, 0, SMALL.sampler, SMALL.sim.occupancy, SMALL.sim.camera_height))
